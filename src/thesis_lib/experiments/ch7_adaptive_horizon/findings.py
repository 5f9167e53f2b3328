"""The claims of Figs 7.7/7.8 (§7.4.1, §8.2), as checks on the notebook's ``per_seed`` rows:
one row per horizon variant (``"set A"``, ``"set B"``, ``"fixed 8"``) and seed, with
``final_return``, ``wall_time_s`` and ``predictor_ms_per_step``."""

from __future__ import annotations

import pandas as pd

from thesis_lib.statistics import evidence
from thesis_lib.statistics.evidence import Outcome
from thesis_lib.statistics.intervals import mean_interval


def _column(per_seed: pd.DataFrame, variant: str, column: str) -> pd.Series:
    rows = per_seed[per_seed["variant"] == variant]
    if rows.empty:
        raise KeyError(f"no rows of variant {variant!r}; have {sorted(set(per_seed['variant']))}")
    return rows.set_index("seed")[column]


def learned(per_seed: pd.DataFrame, bar: float) -> tuple[bool, str]:
    """The gate: whether the best variant's mean final return reaches ``bar``, and the
    numbers in words."""
    best = float(per_seed.groupby("variant")["final_return"].mean().max())
    return best >= bar, f"best {best:.1f} {'≥' if best >= bar else '<'} {bar:.0f}"


def set_b_beats_set_a(per_seed: pd.DataFrame) -> Outcome:
    """Adaptive set B ends training with a higher return than set A, separated over seeds
    (§7.4.1, Fig 7.7)."""
    return evidence.better(_column(per_seed, "set B", "final_return"),
                           _column(per_seed, "set A", "final_return"), names=("B", "A"))


def set_b_trains_faster(per_seed: pd.DataFrame, fixed: str) -> Outcome:
    """Adaptive set B trains the same steps in less wall time than the ``fixed`` variant,
    separated over seeds (§7.4.1, Fig 7.8)."""
    return evidence.better(_column(per_seed, "set B", "wall_time_s"),
                           _column(per_seed, fixed, "wall_time_s"), lower=True,
                           names=("B", fixed))


def predictor_cost_about(per_seed: pd.DataFrame, fixed: str, increase_pct: float,
                         band_points: float = 0.02) -> Outcome:
    """Set B's predictor time per step is about ``increase_pct`` % above the ``fixed``
    variant's: the 95 % interval of the per-seed ratio lies within ± ``band_points`` of
    ``1 + increase_pct / 100`` (§8.2's 2 %)."""
    ratio = (_column(per_seed, "set B", "predictor_ms_per_step")
             / _column(per_seed, fixed, "predictor_ms_per_step")).dropna()
    target = 1 + increase_pct / 100
    return evidence.about(*mean_interval(ratio, low=0.0), target,
                          band=(target - band_points, target + band_points),
                          what="cost ratio B / fixed")
