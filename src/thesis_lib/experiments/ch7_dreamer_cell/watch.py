"""How §7.3.4's DreamerV3 runs are flown for an animation: in the env they trained in,
under chapter 7's test noise for it (:mod:`thesis_lib.experiments.watching`)."""

from __future__ import annotations

from thesis_lib.experiments.ch7_comparison.watch import RGB, test_noise
from thesis_lib.experiments.watching import Watchable, noisy
from thesis_lib.foundation.training_runs import TrainingRun


def dreamer(run: TrainingRun) -> Watchable:
    """A :func:`~thesis_lib.experiments.ch7_dreamer_cell.train` run."""
    from thesis_lib.experiments.ch7_dreamer_cell import make_env

    kw = dict(run.kwargs)
    return Watchable(run.train(), lambda s, _: noisy(
        make_env(kw["env_id"], {**kw["env_kwargs"], **RGB}), s), test_noise(kw["env_id"]))
