"""How §2.5.1's SAC runs are flown for an animation: in the frame they trained in, from the
notebook's first test episode (:mod:`thesis_lib.experiments.watching`)."""

from __future__ import annotations

from thesis_lib.experiments.watching import Watchable, noisy
from thesis_lib.foundation.training_runs import TrainingRun

#: The seed the §2.5.1 notebook resets its first test episode with (its ``TEST_SEED``; a
#: test holds the two to the notebook).
TEST_SEED = 100_000


def sac(run: TrainingRun) -> Watchable:
    """A :func:`~thesis_lib.experiments.ch2_sac_frames.train` run."""
    from thesis_lib.envs.socnav import SocNavEnv
    from thesis_lib.experiments.ch2_sac_frames import FRAMES

    cfg = FRAMES[dict(run.kwargs)["frame"]]
    return Watchable(run.train(), lambda s, _: noisy(SocNavEnv(cfg, render_mode="rgb_array"),
                                                     s), test_seed=TEST_SEED)
