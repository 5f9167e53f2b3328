"""SAC + CGLSTM with an adaptive or a fixed prediction horizon (thesis §7.3, §7.4.1, Figs
7.7 and 7.8), and the look-ahead settings the chapter-7 comparison shares.

Each variant trains :func:`thesis_lib.agents.adaptive_sac.train_adaptive_sac` on
LunarLander-v3 (continuous) with the same seeds and steps; only the horizon rule differs:
``AdaptiveHorizon(SET_A)``, ``AdaptiveHorizon(SET_B)`` or ``FixedHorizon(8)``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from thesis_lib.settings import ExperimentSettings, Settings, per_budget

#: SAC's hyper-parameters for LunarLanderContinuous from the rl-baselines3-zoo; the budgets
#: change ``learning_starts``, the batch and the network around them.
SAC_ZOO: Mapping[str, Any] = {"learning_rate": 7.3e-4, "batch_size": 256, "tau": 0.01,
                              "learning_starts": 1_000}


@dataclass(frozen=True, kw_only=True)
class LookAhead(Settings):
    """The CGLSTM look-ahead of a SAC + CGLSTM agent: keyword arguments of its three
    parts, whose own signatures hold the defaults of everything not named here."""

    predictor: Mapping[str, Any]
    """keyword arguments of ``SequencePredictor`` (window, hidden, cell, target)"""
    trainer: Mapping[str, Any]
    """keyword arguments of ``PredictorTrainer`` (its online training during SAC's)"""
    wrapper: Mapping[str, Any]
    """keyword arguments of ``PredictiveHorizonWrapper`` (candidates, noise, start)"""


#: One look-ahead per budget, for Figs 7.7/7.8 and the chapter-7 comparison alike.
LOOKAHEAD = per_budget(
    smoke=LookAhead(predictor={"window": 8, "hidden": 8},
                    trainer={"train_every": 20, "gradient_steps": 2, "batch_size": 16,
                             "learning_starts": 100},
                    wrapper={"min_train_steps": 2}),
    small=LookAhead(predictor={"window": 32, "hidden": 32},
                    trainer={"train_every": 10, "gradient_steps": 5, "batch_size": 64,
                             "learning_starts": 500},
                    wrapper={"min_train_steps": 20}),
    # §7.4.3: hidden 256 and batch 64 for every model
    full=LookAhead(predictor={"window": 32, "hidden": 256},
                   trainer={"train_every": 10, "gradient_steps": 10, "batch_size": 64,
                            "learning_starts": 10_000},
                   wrapper={"min_train_steps": 100}),
)


@dataclass(frozen=True, kw_only=True)
class AdaptiveHorizonSettings(ExperimentSettings, LookAhead):
    """Figs 7.7 / 7.8: one SAC + CGLSTM run per horizon rule."""

    steps: int
    """env steps per variant and seed (the thesis: 500,000)"""
    fixed_horizon: int = 8
    """the horizon of the fixed baseline"""
    smooth: int
    """episodes in the rolling mean of the curves"""
    sac: Mapping[str, Any]
    """keyword arguments of SB3's SAC"""


SETTINGS = per_budget(
    smoke=AdaptiveHorizonSettings(
        seeds=1, steps=300, smooth=2, **LOOKAHEAD["smoke"],
        sac={"learning_starts": 100, "batch_size": 32, "policy_kwargs": {"net_arch": [32, 32]}}),
    small=AdaptiveHorizonSettings(
        seeds=1, steps=5_000, smooth=5, **LOOKAHEAD["small"],
        sac={**SAC_ZOO, "learning_starts": 500, "policy_kwargs": {"net_arch": [64, 64]}}),
    full=AdaptiveHorizonSettings(
        seeds=1, steps=500_000, smooth=20, **LOOKAHEAD["full"],
        sac={**SAC_ZOO, "batch_size": 64, "learning_starts": 10_000,
             "policy_kwargs": {"net_arch": [256, 256]}}),
)
