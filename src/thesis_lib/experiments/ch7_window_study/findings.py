"""The window-slide claims of §7.4.1 (notebook ``ch7_figs_7_5_7_6_window_size``: Figs 7.5 /
7.6, :mod:`thesis_lib.experiments.ch7_window_study`) as checks on our results, one named
function per claim.

Each takes ``per_seed``, the notebook's table of
:func:`~thesis_lib.experiments.ch7_window_study.summary` rows with a ``seed`` column (one
row per window and seed), and returns an :class:`~thesis_lib.statistics.evidence.Outcome`.
The windows are compared over seeds: each seed's value is one sample
(:func:`~thesis_lib.statistics.evidence.per_seed_groups`). :func:`figs_7_5_7_6_claims`
states the notebook's claims with these checks.

The cost claim (window 64 costs the most per update, :func:`costliest_update`) is a
*consistency* check of our set-up, not a finding: the CGLSTM cell runs once per window
entry, so an update at window 64 does four times the recurrent steps of window 16 by
construction, and its timing can only confirm that our predictor reads the window it is
given. It says nothing about the thesis' world that could come out otherwise (memory, the
thesis' other cost, is not measured here); the loss rankings are the findings.
"""

from __future__ import annotations

from functools import partial

import numpy as np
import pandas as pd

from thesis_lib.statistics import evidence
from thesis_lib.statistics.claims import Claim, Gate
from thesis_lib.statistics.evidence import Outcome


def windows_over_seeds(per_seed: pd.DataFrame, column: str) -> dict[str, np.ndarray]:
    """``{window: column per seed}``, each window named as text (``"64"``):
    :func:`~thesis_lib.statistics.evidence.best` joins the names of the windows that beat or
    match the claimed one into its words, which integer names cannot be (the verdict would
    raise instead of failing); the words read the same."""
    groups = evidence.per_seed_groups(per_seed, "window", column)
    return {str(w): v for w, v in groups.items()}


def lower_loss(per_seed: pd.DataFrame, a: int, b: int, column: str) -> Outcome:
    """Window ``a`` has a lower ``column`` than window ``b``, separated over seeds
    (:func:`~thesis_lib.statistics.evidence.better`, one-sided Welch at 5 %)."""
    g = windows_over_seeds(per_seed, column)
    return evidence.better(g[str(a)], g[str(b)], lower=True, names=(f"window {a}", f"window {b}"))


def lowest_training_loss(per_seed: pd.DataFrame, window: int = 64) -> Outcome:
    """§7.4.1, Fig 7.5: ``window`` ends with the lowest final training loss, separated from
    every other window over seeds (:func:`~thesis_lib.statistics.evidence.best`: Welch at 5 %,
    Holm-corrected)."""
    return evidence.best(windows_over_seeds(per_seed, "final_train_loss"), str(window),
                         lower=True)


def training_loss_order(per_seed: pd.DataFrame) -> Outcome:
    """§7.4.1, Fig 7.5: window 32 has the second-lowest training loss, 64 < 32 < 16, each
    step separated over seeds (:func:`lower_loss`); fails if a step is separated the other
    way."""
    return evidence.all_of([lower_loss(per_seed, 64, 32, "final_train_loss"),
                            lower_loss(per_seed, 32, 16, "final_train_loss")])


def lowest_validation_loss(per_seed: pd.DataFrame, window: int = 64) -> Outcome:
    """§7.4.1, Fig 7.6: ``window`` has the lowest best validation loss (the loss early
    stopping keeps), the same test as :func:`lowest_training_loss`."""
    return evidence.best(windows_over_seeds(per_seed, "best_val_loss"), str(window),
                         lower=True)


def window_16_second_on_validation(per_seed: pd.DataFrame) -> Outcome:
    """§7.4.1, Fig 7.6: on validation, window 16 comes ahead of 32 (best validation loss
    lower, separated over seeds: :func:`lower_loss`)."""
    return lower_loss(per_seed, 16, 32, "best_val_loss")


def costliest_update(per_seed: pd.DataFrame, window: int = 64) -> Outcome:
    """§7.4.1: ``window`` costs the most milliseconds per update, separated from every other
    window over seeds (:func:`~thesis_lib.statistics.evidence.best`: Welch at 5 %, Holm)."""
    return evidence.best(windows_over_seeds(per_seed, "ms_per_update"), str(window))


def figs_7_5_7_6_claims(per_seed: pd.DataFrame, table: pd.DataFrame, updates: int
                        ) -> list[Claim]:
    """Figs 7.5/7.6's claims (§7.4.1) on the *per_seed* rows and their per-window means
    *table* (``final_train_loss``, ``best_val_loss``, ``ms_per_update``). The loss claims
    are gated on every run having stopped improving: early stopping (fewer than
    ``updates``), or a best evaluation before the last."""
    t, v, c = table["final_train_loss"], table["best_val_loss"], table["ms_per_update"]

    def order(s: pd.Series) -> str:
        return " < ".join(f"{w} ({s[w]:.3g})" for w in s.sort_values().index)

    done = ((per_seed["best_val_loss"] < per_seed["final_val_loss"])
            | (per_seed["updates"] < updates))
    trained = Gate("every window's validation loss had stopped improving (early stopping, or "
                   "a best evaluation before the last)", lambda: bool(done.all()),
                   lambda: f"{int((~done).sum())} of {len(done)} runs still improving")
    holm = "one-sided Welch over seeds at 5 %, Holm over the rivals"
    step = "one-sided Welch over seeds at 5 %, each step"
    return [
        Claim("Window 64 ends with the lowest training loss (separated over seeds, Holm)",
              "§7.4.1", partial(lowest_training_loss, per_seed), min_budget="smoke",
              gate=trained, detail=lambda: f"final training loss: {order(t)}", kind="finding",
              tolerance=holm),
        Claim("Window 32 has the second-lowest training loss (64 < 32 < 16, each step "
              "separated over seeds)", "§7.4.1", partial(training_loss_order, per_seed),
              min_budget="smoke", gate=trained,
              detail=lambda: f"final training loss: {order(t)}", kind="finding",
              tolerance=step),
        Claim("Window 64 has the lowest validation loss (separated over seeds, Holm)",
              "§7.4.1", partial(lowest_validation_loss, per_seed), min_budget="smoke",
              gate=trained, detail=lambda: f"best validation loss: {order(v)}",
              kind="finding", tolerance=holm),
        Claim("On validation, window 16 comes second, ahead of 32 (separated over seeds)",
              "§7.4.1", partial(window_16_second_on_validation, per_seed), min_budget="smoke",
              gate=trained, detail=lambda: f"best validation loss: {order(v)}",
              kind="finding", tolerance="one-sided Welch over seeds at 5 %"),
        Claim("Window 64 costs the most compute per update (separated over seeds, Holm)",
              "§7.4.1", partial(costliest_update, per_seed), min_budget="smoke",
              detail=lambda: f"ms per update: {order(c)}",
              kind="consistency",  # by construction: the cell runs once per window entry
              tolerance=holm),
    ]
