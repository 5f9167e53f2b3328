"""The claims of §7.3.4 (notebook ``ch7_sec_7_3_4_dreamer_cglstm``: DreamerV3 with a CGLSTM
RSSM cell, :mod:`thesis_lib.experiments.ch7_dreamer_cell`) and the abstract's reward gain
as checks on our results.

Each takes ``per_seed``, the notebook's table of one row per cell and training seed
(``model`` named as in :data:`thesis_lib.experiments.ch7_dreamer_cell.CELLS`, ``seed``,
``test_return``, ``open_loop_mse_mean``), and returns an
:class:`~thesis_lib.statistics.evidence.Outcome`. :func:`sec_7_3_4_claims` states the
notebook's claims with them.
"""

from __future__ import annotations

from functools import partial

import pandas as pd

from thesis_lib.experiments.ch7_dreamer_cell import CELLS
from thesis_lib.statistics import evidence, intervals
from thesis_lib.statistics.claims import Claim, Gate
from thesis_lib.statistics.evidence import Outcome

#: Our reading of "about 5 % more reward" (abstract): within ±5 points of it.
GAIN_BAND = 5.0


def _by_cell(per_seed: pd.DataFrame) -> dict[str, pd.DataFrame]:
    return {m: g.set_index("seed") for m, g in per_seed.groupby("model")}


def predicts_better_open_loop(per_seed: pd.DataFrame) -> Outcome:
    """§7.3.4: with the CGLSTM cell the world model predicts better open loop: a lower mean
    MSE over the imagined steps than the GRU's, separated over seeds
    (:func:`~thesis_lib.statistics.evidence.better`, one-sided Welch at 5 %)."""
    by_cell = _by_cell(per_seed)
    return evidence.better(by_cell[CELLS["cglstm"]]["open_loop_mse_mean"],
                           by_cell[CELLS["gru"]]["open_loop_mse_mean"], lower=True,
                           names=("CGLSTM", "GRU"))


def reward_gain_about(per_seed: pd.DataFrame, claimed_gain_pct: float,
                      band: float = GAIN_BAND) -> Outcome:
    """Abstract, §7.3.4: DreamerV3 + CGLSTM collects about ``claimed_gain_pct`` % more test
    reward than DreamerV3 (GRU). The gain is taken seed by seed (the same training seed for
    both cells); its 95 % interval over seeds must lie within ``±band``
    points of the claim (:func:`~thesis_lib.statistics.evidence.about`; inconclusive with one
    seed)."""
    by_cell = _by_cell(per_seed)
    gains = 100 * (by_cell[CELLS["cglstm"]]["test_return"]
                   / by_cell[CELLS["gru"]]["test_return"] - 1)
    return evidence.about(*intervals.mean_interval(gains), claimed_gain_pct,
                          band=(claimed_gain_pct - band, claimed_gain_pct + band),
                          what="reward gain %")


def sec_7_3_4_claims(per_seed: pd.DataFrame, table: pd.DataFrame, random_return: float,
                     claimed_gain_pct: float, steps: int) -> list[Claim]:
    """§7.3.4's claims on the cells' *per_seed* rows, gated on both cells learning: each
    one's mean final training return in the notebook's *table* (index: model) at least twice
    a random policy's ``random_return`` after ``steps`` env steps. ``claimed_gain_pct``: the
    abstract's reward gain of the CGLSTM cell."""
    gru, cg = table.loc[CELLS["gru"]], table.loc[CELLS["cglstm"]]
    learned = Gate("both cells learn: each one's final training return is at least twice a "
                   "random policy's", lambda: bool(min(gru["final_training_return"],
                                                        cg["final_training_return"])
                                                    >= 2 * random_return),
                   lambda: f"GRU {gru['final_training_return']:.0f}, CGLSTM "
                           f"{cg['final_training_return']:.0f}, random {random_return:.0f} "
                           f"after {steps:,} steps")
    return [
        Claim("With the CGLSTM cell the world model predicts better open loop (lower mean MSE "
              "over the imagined steps, separated over seeds)", "§7.3.4",
              partial(predicts_better_open_loop, per_seed), min_budget="smoke", gate=learned,
              kind="finding", tolerance="one-sided Welch over seeds at 5 %"),
        Claim(f"DreamerV3 + CGLSTM collects about {claimed_gain_pct:g} % more test reward than "
              f"DreamerV3 (GRU) (its 95 % interval over seeds within ±{GAIN_BAND:g} "
              "points)", "Abstract, §7.3.4",
              partial(reward_gain_about, per_seed, claimed_gain_pct), min_budget="smoke",
              gate=learned, kind="finding",
              tolerance=f"95 % interval within ±{GAIN_BAND:g} points"),
    ]
