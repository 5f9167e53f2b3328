"""How Figs 7.5/7.6's behaviour SAC is flown for an animation: on continuous LunarLander,
without noise (it has no test of its own; :mod:`thesis_lib.experiments.watching`)."""

from __future__ import annotations

from thesis_lib.experiments.watching import Watchable, noisy
from thesis_lib.foundation.training_runs import TrainingRun


def behaviour(run: TrainingRun) -> Watchable:
    """A :func:`~thesis_lib.experiments.ch7_window_study.train_behaviour` run."""
    import gymnasium as gym

    return Watchable(run.train(), lambda s, _: noisy(
        gym.make("LunarLander-v3", continuous=True, render_mode="rgb_array"), s))
