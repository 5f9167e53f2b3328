"""The claims of §2.6 (notebook ``ch2_sec_2_6_timestep_window``: the LSTM world model's
timestep × window grid, :mod:`thesis_lib.experiments.ch2_timestep_window`), as checks on
the grid's scores: one row per timestep, window and seed
(:func:`~thesis_lib.experiments.ch2_timestep_window.grid`). Each judges the test MSE over
seeds (one-sided Welch at 5 %, :mod:`thesis_lib.statistics.evidence`).
:func:`sec_2_6_claims` states the notebook's claims with these checks.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import partial

import pandas as pd

from thesis_lib.experiments.ch2_timestep_window import TIMESTEPS
from thesis_lib.statistics import evidence
from thesis_lib.statistics.claims import Claim, Gate
from thesis_lib.statistics.evidence import Outcome


def smallest_timestep_best(scores: pd.DataFrame, timesteps: Sequence[float] = TIMESTEPS
                           ) -> Outcome:
    """§2.6: the smallest timestep (0.25) gives the lowest loss whatever the window. Holds
    when, at every window, it is separated below every other timestep (Holm over the
    rivals, :func:`evidence.best_at_every`), fails when beaten at some window, inconclusive
    otherwise."""
    return evidence.best_at_every(scores, min(timesteps), over="window", by="timestep",
                                  value="test_mse", lower=True)


def loss_rises_with_timestep(scores: pd.DataFrame, timesteps: Sequence[float] = TIMESTEPS
                             ) -> Outcome:
    """§2.6: the loss rises with the timestep. Each seed's loss per timestep (mean over
    windows); holds when every step up in ``timesteps`` is separated above the one below
    it, fails when one is separated the other way, inconclusive otherwise."""
    per_dt = scores.groupby(["seed", "timestep"])["test_mse"].mean().unstack("timestep")
    dts = sorted(timesteps)
    return evidence.all_of([evidence.better(per_dt[a], per_dt[b], lower=True,
                                            names=(f"dt {a}", f"dt {b}"))
                            for a, b in zip(dts, dts[1:], strict=False)])


def window_spread(scores: pd.DataFrame) -> pd.DataFrame:
    """Per seed (rows) and timestep (columns): the relative spread of the test MSE over
    windows, (max − min) / mean."""
    return (scores.groupby(["seed", "timestep"])["test_mse"]
            .agg(lambda s: (s.max() - s.min()) / s.mean()).unstack("timestep"))


def window_matters_less_at_small_timestep(scores: pd.DataFrame,
                                          timesteps: Sequence[float] = TIMESTEPS
                                          ) -> Outcome:
    """§2.6: the window matters less at small timesteps than at coarse ones. Holds when
    the smallest timestep's relative spread over windows (:func:`window_spread`) is
    separated below the largest's over seeds, fails when separated above it, inconclusive
    otherwise."""
    seed_spread = window_spread(scores)
    dts = sorted(timesteps)
    return evidence.better(seed_spread[dts[0]], seed_spread[dts[-1]], lower=True,
                           names=(f"dt {dts[0]}", f"dt {dts[-1]}"))


def window_gains_diminish(scores: pd.DataFrame, timestep: float = 1.0) -> Outcome:
    """§2.6: a longer window helps, with little gain beyond 8 steps. At ``timestep`` (the
    thesis' 1 s), per seed: holds when window 8 is separated below window 4 *and* the gain
    from 8 to 16 is separated below the gain from 4 to 8; fails when either is separated
    the other way; inconclusive otherwise."""
    cell = scores.pivot_table(index="seed", columns=["timestep", "window"], values="test_mse")
    gain_48 = cell[(timestep, 4)] - cell[(timestep, 8)]
    gain_816 = cell[(timestep, 8)] - cell[(timestep, 16)]
    return evidence.all_of([
        evidence.better(cell[(timestep, 8)], cell[(timestep, 4)], lower=True,
                        names=("window 8", "window 4")),
        evidence.better(gain_816, gain_48, lower=True, names=("gain 8→16", "gain 4→8"))])


def sec_2_6_claims(scores: pd.DataFrame) -> list[Claim]:
    """§2.6's claims on the grid's *scores*, each gated on every (timestep, window) cell's
    mean test MSE beating the persistence guess."""
    mean = scores.groupby(["timestep", "window"]).mean(numeric_only=True)
    by = mean["test_mse"].unstack("window")  # rows: timestep, columns: window
    spread = (by.max(axis=1) - by.min(axis=1)) / by.mean(axis=1)
    at1 = by.loc[1.0]
    beaten = bool((mean["test_mse"] < mean["persistence_mse"]).all())
    learned = Gate("every model beats the persistence guess ('the next observation is the "
                   "current one')", lambda: beaten,
                   lambda: f"{int((mean['test_mse'] >= mean['persistence_mse']).sum())} of "
                           f"{len(mean)} cells do not")
    over_seeds = "one-sided Welch over seeds at 5 %"
    return [
        Claim("The timestep 0.25 gives the lowest loss for every window (separated from every "
              "other timestep over seeds, at every window)", "§2.6",
              partial(smallest_timestep_best, scores), min_budget="smoke", gate=learned,
              detail=lambda: f"best timestep per window: {by.idxmin(axis=0).to_dict()}",
              kind="finding", tolerance=f"{over_seeds}, Holm over the rivals"),
        Claim("The loss rises with the timestep (each step up separated over seeds)", "§2.6",
              partial(loss_rises_with_timestep, scores), min_budget="smoke", gate=learned,
              detail=lambda: ", ".join(f"{dt}: {v:.4g}" for dt, v in by.mean(axis=1).items()),
              kind="finding", tolerance=over_seeds),
        Claim("The window matters less at the smallest timestep than at the largest (relative "
              "spread over windows, separated over seeds)", "§2.6",
              partial(window_matters_less_at_small_timestep, scores), min_budget="smoke",
              gate=learned,
              detail=lambda: f"relative spread over windows: {spread.round(3).to_dict()}",
              kind="finding", tolerance=over_seeds),
        Claim("A longer window helps, with diminishing gains beyond 8 (at dt = 1: 8 beats 4, "
              "and the gain from 8 to 16 is smaller than from 4 to 8, over seeds)", "§2.6",
              partial(window_gains_diminish, scores, timestep=1.0), min_budget="smoke",
              gate=learned,
              detail=lambda: f"loss by window: {at1.round(5).to_dict()}; gain 4→8: "
                             f"{at1[4] - at1[8]:.4g}, 8→16: {at1[8] - at1[16]:.4g}",
              kind="finding", tolerance=over_seeds),
    ]
