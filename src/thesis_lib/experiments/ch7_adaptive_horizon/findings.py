"""The claims of Figs 7.7/7.8 (§7.4.1, §8.2), as checks on the notebook's ``per_seed`` rows:
one row per horizon variant (``"set A"``, ``"set B"``, ``"fixed 8"``) and seed, with
``final_return``, ``wall_time_s`` and ``predictor_ms_per_step``. :func:`figs_7_7_7_8_claims`
states the notebook's claims with these checks and the gate."""

from __future__ import annotations

from collections.abc import Mapping
from functools import partial

import pandas as pd

from thesis_lib.statistics import evidence
from thesis_lib.statistics.claims import Claim, Gate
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


def figs_7_7_7_8_claims(per_seed: pd.DataFrame, table: pd.DataFrame, fixed: str,
                        prose: Mapping[str, float], inference_increase_pct: float,
                        final_fraction: float) -> list[Claim]:
    """Figs 7.7/7.8's claims (§7.4.1, §8.2) on the variants' *per_seed* rows and their
    means *table* (index: variant, with ``wall_ratio_vs_fixed``); ``fixed``: the fixed
    variant's label; ``prose``: the thesis' preliminary numbers (its final returns and wall
    times); ``inference_increase_pct``: §8.2's extra inference cost; ``final_fraction``: the
    share of last episodes a final return averages. Every claim is gated on the best variant
    reaching half the lowest final return of Fig 7.7."""
    bar = prose["set_a_final_reward_low"] / 2
    gate_ok, gate_shown = learned(per_seed, bar)
    gate = Gate(f"the best variant's mean final return reaches {bar:.0f} (half the lowest "
                "final return of Fig 7.7)", lambda: gate_ok, lambda: gate_shown)
    thesis_ratio = prose["adaptive_time_to_500k_steps"] / prose["fixed_time_to_500k_steps"]
    target = 1 + inference_increase_pct / 100
    return [
        Claim("Adaptive set B ends with a higher return than adaptive set A (separated over "
              "seeds)", "§7.4.1", partial(set_b_beats_set_a, per_seed), min_budget="smoke",
              gate=gate,
              detail=lambda: f"mean final return over the last {final_fraction:.0%} of "
                             f"episodes (thesis: ≈{prose['set_b_final_reward']:.0f} vs "
                             f"{prose['set_a_final_reward_low']:.0f}–"
                             f"{prose['set_a_final_reward_high']:.0f})", kind="finding",
              tolerance="one-sided Welch over seeds at 5 %"),
        Claim(f"Adaptive set B trains the same steps in less wall time than {fixed} "
              "(separated over seeds)", "§7.4.1", partial(set_b_trains_faster, per_seed, fixed),
              min_budget="smoke", gate=gate,
              detail=lambda: f"wall-time ratio {table.loc['set B', 'wall_ratio_vs_fixed']:.2f} "
                             f"(thesis {thesis_ratio:.2f})", kind="finding",
              tolerance="one-sided Welch over seeds at 5 %"),
        Claim(f"Adaptive set B's predictor inference per step costs about "
              f"{inference_increase_pct:.0f} % more than the fixed horizon's (ratio "
              f"{target:.2f}: its 95 % interval over seeds within ±2 points)", "§8.2",
              partial(predictor_cost_about, per_seed, fixed, inference_increase_pct),
              min_budget="smoke", gate=gate, kind="finding",
              tolerance="95 % interval within ±2 points"),
    ]
