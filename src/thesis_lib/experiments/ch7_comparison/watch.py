"""How chapter 7's runs are flown for an animation: a baseline (SB3, DreamerV3 in the
comparison) in the env it trained in, and a SAC + CGLSTM hybrid through its predictive
wrapper, each under the chapter's test noise (:mod:`thesis_lib.experiments.watching`)."""

from __future__ import annotations

import dataclasses

from thesis_lib.experiments.watching import Watchable, noisy
from thesis_lib.foundation.training_runs import TrainingRun

RGB = {"render_mode": "rgb_array"}


def test_noise(env_id: str) -> float:
    """The observation noise chapter 7 tests ``env_id`` under (0 for an env it does not test)."""
    from thesis_lib.experiments.ch7_comparison import ENVIRONMENTS

    return next((e.test_noise for e in ENVIRONMENTS.values() if e.env_id == env_id), 0.0)


def baseline(run: TrainingRun) -> Watchable:
    """A :func:`~thesis_lib.experiments.ch7_comparison.train_baseline` run."""
    environment = dict(run.kwargs)["environment"]
    return Watchable(run.train(), lambda s, _: noisy(environment.make(**RGB), s),
                     environment.test_noise)


def hybrid(run: TrainingRun) -> Watchable:
    """A :func:`~thesis_lib.agents.adaptive_sac.train_adaptive_sac` run (Figs 7.7/7.8's and
    the comparison's hybrids): its look-ahead draws from the env's seed."""
    trained = run.train()
    flown = dataclasses.replace(trained, env_kwargs={**trained.env_kwargs, **RGB})
    return Watchable(flown.model, lambda s, seed: flown.test_env(s, seed=seed),
                     test_noise(dict(run.kwargs)["env_id"]))
