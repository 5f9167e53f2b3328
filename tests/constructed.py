"""Constructed results for the findings' tests: per-seed rows and seed values with a
known spread."""

from __future__ import annotations

import pandas as pd

THREE = (-1.0, 0.0, 1.0)  # a seed's offset from the mean, in units of the spread


def tidy(by: str, values: dict, column: str, **more: dict) -> pd.DataFrame:
    """One row per group and seed: ``values[group][seed]`` in ``column``, and the same for
    every other column in ``more``."""
    rows = [{by: g, "seed": s, column: v, **{c: more[c][g][s] for c in more}}
            for g, vs in values.items() for s, v in enumerate(vs)]
    return pd.DataFrame(rows)


def spread(centre: float, n: int = 3, step: float = 0.01) -> list[float]:
    """``n`` seed values ``step`` apart, centred on ``centre``."""
    return [centre + step * (i - (n - 1) / 2) for i in range(n)]


def spread_sd(mean: float, sd: float, offsets=THREE) -> list[float]:
    """Seed values at ``mean + sd * offset``."""
    return [mean + sd * o for o in offsets]


def seed_rows(values: dict[str, list[float]], column: str, **fixed) -> pd.DataFrame:
    """One row per model and seed: ``values`` maps a model to its per-seed ``column``."""
    return pd.DataFrame([{**fixed, "model": m, "seed": s, column: v}
                         for m, vs in values.items() for s, v in enumerate(vs)])
