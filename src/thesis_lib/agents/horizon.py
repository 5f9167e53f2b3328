"""Prediction-horizon rules (thesis §7.3.2, Eq. 7.2, Table 7.1).

The adaptive rule splits the entropy interval ``[0, e_max)`` into as many equal bins as
there are candidate horizons and picks the horizon of the bin the policy's entropy falls
in: confident policies (low entropy) look a short way ahead, uncertain ones further.
With the thesis' set B ``{1, 2, 4, 6, 8}`` and ``e_max = 2.5`` the bins are
``[0, 0.5) → 1, [0.5, 1) → 2, [1, 1.5) → 4, [1.5, 2) → 6, [2, 2.5) → 8`` (Table 7.1).

Entropies outside ``[0, e_max)`` are clipped: below 0 (possible for a differential
entropy) take the shortest horizon, ``e_max`` and above the longest. NaN is an error,
since it means the policy itself has broken.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

SET_A: tuple[int, ...] = (1, 2, 3, 4, 5)  # §7.4.1, Figure 7.7
SET_B: tuple[int, ...] = (1, 2, 4, 6, 8)  # the thesis' choice, Table 7.1
E_MAX = 2.5


@dataclass(frozen=True)
class FixedHorizon:
    """Always predict ``steps`` ahead (the thesis' fixed-8 baseline; DreamerV3's 15)."""

    steps: int
    method: ClassVar[str] = "Fixed"

    def __post_init__(self) -> None:
        if self.steps < 1:
            raise ValueError(f"a horizon must be at least 1 step, not {self.steps}")

    def __call__(self, entropy: float | np.ndarray) -> int | np.ndarray:
        e = np.asarray(entropy, dtype=float)
        if np.isnan(e).any():
            raise ValueError("entropy is NaN: the policy's distribution has broken")
        return self.steps if e.ndim == 0 else np.full(e.shape, self.steps)


@dataclass(frozen=True)
class AdaptiveHorizon:
    """Map a policy entropy to a horizon (Eq. 7.2). Callable on a float or an array."""

    horizons: Sequence[int] = SET_B
    e_max: float = E_MAX
    method: ClassVar[str] = "Adaptive"

    def __post_init__(self) -> None:
        h = tuple(int(x) for x in self.horizons)
        if not h or min(h) < 1 or list(h) != sorted(h):
            raise ValueError(f"horizons must be positive and non-decreasing, not {h}")
        if not self.e_max > 0:
            raise ValueError(f"e_max must be positive, not {self.e_max}")
        object.__setattr__(self, "horizons", h)

    @property
    def breaks(self) -> np.ndarray:
        """Inner bin edges, e.g. ``[0.5, 1.0, 1.5, 2.0]`` for set B."""
        n = len(self.horizons)
        return np.array([self.e_max * k / n for k in range(1, n)])

    def bins(self) -> list[tuple[float, float, int]]:
        """``(low, high, horizon)`` for each bin: the rows of Table 7.1."""
        edges = [0.0, *self.breaks.tolist(), self.e_max]
        return [(edges[i], edges[i + 1], h) for i, h in enumerate(self.horizons)]

    def __call__(self, entropy: float | np.ndarray) -> int | np.ndarray:
        e = np.asarray(entropy, dtype=float)
        if np.isnan(e).any():
            raise ValueError("entropy is NaN: the policy's distribution has broken")
        idx = np.searchsorted(self.breaks, e, side="right")  # clipping is implicit
        out = np.asarray(self.horizons)[idx]
        return int(out) if out.ndim == 0 else out
