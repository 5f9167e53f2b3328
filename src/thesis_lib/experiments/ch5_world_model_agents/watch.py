"""How chapter 5's agents are flown for an animation: in SocNavGym-v1 behind the
observation their builder makes (with the world model it was trained with), from the
chapter's first test episode (:mod:`thesis_lib.experiments.watching`)."""

from __future__ import annotations

from thesis_lib.experiments.watching import Watchable, noisy
from thesis_lib.foundation.training_runs import TrainingRun


def agent(run: TrainingRun) -> Watchable:
    """A :func:`~thesis_lib.experiments.ch5_world_model_agents.train_declared` run."""
    from thesis_lib.envs.socnav import SOCNAV_V1, SocNavEnv
    from thesis_lib.experiments import ch5_world_model_agents as W

    kw = dict(run.kwargs)
    trained = run.train()
    wm = None
    if kw["world_model_settings"] is not None:
        wm = W.world_model({"world_model": kw["world_model_settings"]},
                           checkpoint_dir=W.world_model_dir(kw["store"]))
    return Watchable(trained, lambda s, _: noisy(W.PredictiveObservation(
        SocNavEnv(SOCNAV_V1, render_mode="rgb_array"), kw["builder"], wm), s),
        test_seed=W.TEST_SEED)
