"""The claims of Figs 7.7/7.8 (§7.4.1, §8.2), as checks on the notebook's ``per_seed`` rows:
one row per horizon variant (``"set A"``, ``"set B"``, ``"fixed 8"``) and seed, with
``final_return``, ``wall_time_s``, ``cpu_time_s`` (the whole run's CPU seconds, NaN for a
run recorded before they were kept) and ``predictor_ms_per_step``. :func:`figs_7_7_7_8_claims`
states the notebook's claims with these checks and the gate."""

from __future__ import annotations

from collections.abc import Mapping
from functools import partial

import pandas as pd

from thesis_lib.experiments.ch7_comparison.findings_entropy import cost_bound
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


def time_column(per_seed: pd.DataFrame) -> str:
    """What the training-time claim reads: the whole runs' CPU seconds, or wall seconds
    where a run has none recorded."""
    column = "cpu_time_s"
    return column if column in per_seed and per_seed[column].notna().all() else "wall_time_s"


def time_ratio(per_seed: pd.DataFrame, fixed: str) -> str:
    """Set B's mean training time over ``fixed``'s, on :func:`time_column`, as text."""
    column = time_column(per_seed)
    ratio = _column(per_seed, "set B", column).mean() / _column(per_seed, fixed, column).mean()
    return f"{'CPU' if column == 'cpu_time_s' else 'wall'}-time ratio {ratio:.2f}"


def set_b_trains_faster(per_seed: pd.DataFrame, fixed: str) -> Outcome:
    """Adaptive set B trains the same steps for less than the ``fixed`` variant, separated
    over seeds (§7.4.1, Fig 7.8): on the whole runs' CPU seconds, which do not depend on
    what else shared the machine or on how a resumed run's pieces were timed; on wall time
    only where a run has no CPU seconds recorded (and the detail says so)."""
    column = time_column(per_seed)
    out = evidence.better(_column(per_seed, "set B", column), _column(per_seed, fixed, column),
                          lower=True, names=("B", fixed))
    return Outcome(out.verdict, f"{column}: {out.detail}")


def predictor_cost_at_most_about(per_seed: pd.DataFrame, fixed: str,
                                 increase_pct: float) -> Outcome:
    """Set B's predictor time per step is at most about ``increase_pct`` % above the
    ``fixed`` variant's: the 95 % interval over seeds of the per-seed ratio at or below
    :func:`~thesis_lib.experiments.ch7_comparison.findings_entropy.cost_bound` (§8.2's 2 %,
    one-sided as the thesis states it)."""
    ratio = (_column(per_seed, "set B", "predictor_ms_per_step")
             / _column(per_seed, fixed, "predictor_ms_per_step")).dropna()
    return evidence.at_most(*mean_interval(ratio, low=0.0), cost_bound(increase_pct),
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
    bound = cost_bound(inference_increase_pct)
    return [
        Claim("Adaptive set B ends with a higher return than adaptive set A (separated over "
              "seeds)", "§7.4.1", partial(set_b_beats_set_a, per_seed), min_budget="smoke",
              gate=gate,
              detail=lambda: f"mean final return over the last {final_fraction:.0%} of "
                             f"episodes (thesis: ≈{prose['set_b_final_reward']:.0f} vs "
                             f"{prose['set_a_final_reward_low']:.0f}–"
                             f"{prose['set_a_final_reward_high']:.0f})", kind="finding",
              tolerance="one-sided Welch over seeds at 5 %"),
        Claim(f"Adaptive set B trains the same steps for less than {fixed} (separated over "
              "seeds; on each whole run's CPU seconds, as the thesis' wall hours were timed "
              "on a machine of its own)", "§7.4.1",
              partial(set_b_trains_faster, per_seed, fixed), min_budget="smoke", gate=gate,
              detail=lambda: f"{time_ratio(per_seed, fixed)} (the thesis' wall-time ratio "
                             f"{thesis_ratio:.2f})", kind="finding",
              tolerance="one-sided Welch over seeds at 5 %"),
        Claim(f"Adaptive set B's predictor inference per step costs at most about "
              f"{inference_increase_pct:.0f} % more than the fixed horizon's (ratio B / fixed: "
              f"its 95 % interval over seeds at most {bound:.2f})", "§8.2",
              partial(predictor_cost_at_most_about, per_seed, fixed, inference_increase_pct),
              min_budget="smoke", gate=gate, kind="finding",
              tolerance=f"one-sided: 95 % interval ≤ {bound:.2f}"),
    ]
