"""The comparison's tables beside Tables 7.3–7.6 that are not the thesis' own columns:
the training curves on one step grid (Figs 7.11/7.12), what the test noise does to each
LunarLander success reading, and timings as ratios between models (which transfer from
the thesis' machine to ours, where milliseconds and hours do not)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from thesis_lib.agents.landing import READINGS
from thesis_lib.experiments.ch7_comparison import MODELS

#: Table 7.4/7.6 columns measured on the thesis' machine: no Δ against ours.
MACHINE_BOUND = ("avg_inference_time_ms", "avg_simulation_time_ms",
                 "computational_efficiency_h")
MACHINE_BOUND_WHY = "measured on the thesis' machine; the ratios between models compare"


def curve_band(curves: Sequence[pd.DataFrame], steps: int, smooth: int,
               points: int = 60) -> pd.DataFrame:
    """Training curves of several seeds on one step grid: each seed's episode return,
    rolling mean of ``smooth`` episodes, interpolated at ``points`` steps in ``(0, steps]``
    (NaN before the seed's first finished episode, held at its last value after its last
    one); then the mean, min and max over seeds."""
    grid = np.linspace(steps / points, steps, points)
    lines = []
    for c in curves:
        if len(c) == 0:
            lines.append(np.full(points, np.nan))
            continue
        y = c["return"].rolling(smooth, min_periods=1).mean().to_numpy()
        x = c["step"].to_numpy()
        lines.append(np.where(grid >= x[0], np.interp(grid, x, y), np.nan))
    seeds = pd.DataFrame(np.vstack(lines).T)  # NaN-skipping statistics over seeds
    return pd.DataFrame({"step": grid, "mean": seeds.mean(axis=1), "min": seeds.min(axis=1),
                         "max": seeds.max(axis=1)})


def machine_bound(models: Sequence[str]) -> dict[tuple[str, str], str]:
    """``other_basis`` for :func:`thesis_lib.workbook.tables.beside_thesis`: the timing
    rows of ``models`` get no Δ, and say why."""
    return {(m, c): MACHINE_BOUND_WHY for m in models for c in MACHINE_BOUND}


def timing_ratios(per_seed: pd.DataFrame, thesis: pd.DataFrame, reference: str = "SAC"
                  ) -> pd.DataFrame:
    """Each model's inference and simulation ms per step relative to ``reference``'s, ours
    (the mean over seeds, each seed's ratio to the same seed's reference) beside the
    thesis' (``thesis``: a Table 7.4/7.6 indexed by model, as
    :func:`~thesis_lib.experiments.ch7_comparison.thesis_rows` gives it)."""
    rows = []
    for column in ("avg_inference_time_ms", "avg_simulation_time_ms"):
        ours = per_seed.pivot_table(index="seed", columns="model", values=column)
        for model in dict.fromkeys([*per_seed["model"], *thesis.index]):
            mine = (ours[model] / ours[reference]).dropna() if {model, reference} <= set(
                ours.columns) else pd.Series(dtype=float)
            theirs = (thesis.loc[model, column] / thesis.loc[reference, column]
                      if {model, reference} <= set(thesis.index) else np.nan)
            rows.append({"model": model, "metric": f"{column} / {reference}'s",
                         "thesis": float(theirs),
                         "ours": float(mine.mean()) if len(mine) else np.nan,
                         "seeds": len(mine)})
    return pd.DataFrame(rows)


def readings_table(tests: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """What each LunarLander test (``{"noise-free": episodes, "noisy": episodes}``) does
    to each success reading (:mod:`thesis_lib.agents.landing`), one row per (model,
    test): the shares in % of episodes that landed, came to rest, crashed, timed out,
    touched down with both legs and did so inside the flags; the mean first-touchdown
    step of the landed ones, the mean episode length of the resting ones, and the mean
    return, over all training seeds' episodes."""
    order = {n: i for i, n in enumerate(MODELS.values())}
    rows = []
    for test, episodes in tests.items():
        for model, ep in episodes.groupby("model", sort=False):
            landed, rest = ep[READINGS["landed"].success], ep[READINGS["at_rest"].success]
            rows.append({
                "model": model, "test": test, "episodes": len(ep),
                **{f"{c} (%)": 100 * float(ep[c].mean())
                   for c in ("landed", "at_rest", "crashed", "timed_out", "touchdown",
                             "inside_flags")},
                "touchdown step (landed)": float(ep.loc[landed, "touchdown_step"].mean()),
                "length (at rest)": float(ep.loc[rest, "length"].mean()),
                "return": float(ep["return"].mean())})
    table = pd.DataFrame(rows)
    if table.empty:
        return table
    return table.sort_values(["model", "test"], key=lambda c: c.map(order) if c.name ==
                             "model" else c, kind="stable").reset_index(drop=True)



def noise_effect(readings: pd.DataFrame,
                 shares: Sequence[str] = ("landed", "at_rest", "crashed", "timed_out")
                 ) -> pd.DataFrame:
    """:func:`readings_table` as what the noise does: per model and reading, the share in %
    noise-free, noisy, and the change in points."""
    if readings.empty:
        return pd.DataFrame(columns=["model", "reading", "noise-free", "noisy", "change"])
    rows = []
    for model, r in readings.set_index("test").groupby("model", sort=False):
        for share in shares:
            clean, noisy = (float(r.loc[t, f"{share} (%)"]) if t in r.index else np.nan
                            for t in ("noise-free", "noisy"))
            rows.append({"model": model, "reading": share, "noise-free": clean,
                         "noisy": noisy, "change": noisy - clean})
    return pd.DataFrame(rows)
