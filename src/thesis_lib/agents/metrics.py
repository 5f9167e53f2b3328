"""Evaluation metrics of chapter 7 (thesis §7.5, Eq. 7.3–7.6).

Each takes per-episode arrays so that the same code scores our agents and, where the
thesis prints the inputs, re-derives the thesis' own numbers.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

ALPHA, BETA = 0.7, 0.3  # Eq. 7.6 weights (§7.5)


def success_rate(successes: ArrayLike) -> float:
    """Eq. 7.3: successful episodes / all episodes × 100."""
    s = np.asarray(successes, dtype=bool)
    if s.size == 0:
        raise ValueError("success_rate needs at least one episode")
    return float(100.0 * s.mean())


def average_return(returns: ArrayLike) -> float:
    """Eq. 7.4: the mean episode return."""
    r = np.asarray(returns, dtype=float)
    if r.size == 0 or np.isnan(r).any():
        raise ValueError("average_return needs at least one episode and no NaN returns")
    return float(r.mean())


def average_successful_path_length(lengths: ArrayLike, successes: ArrayLike) -> float:
    """Eq. 7.5: steps in successful episodes / successful episodes (NaN if none)."""
    n = np.asarray(lengths, dtype=float)
    s = np.asarray(successes, dtype=bool)
    if n.shape != s.shape:
        raise ValueError(f"lengths {n.shape} and successes {s.shape} differ in shape")
    return float(n[s].mean()) if s.any() else float("nan")


def weighted_success_efficiency(success_rate_pct: ArrayLike, avg_path_length: ArrayLike,
                                alpha: float = ALPHA, beta: float = BETA) -> np.ndarray:
    """Eq. 7.6 as printed: ``alpha · success rate (%) + beta · 1 / path length``."""
    sr = np.asarray(success_rate_pct, dtype=float)
    length = np.asarray(avg_path_length, dtype=float)
    if (length <= 0).any():
        raise ValueError("path lengths must be positive")
    return alpha * sr + beta / length
