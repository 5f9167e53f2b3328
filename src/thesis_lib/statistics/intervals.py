"""Intervals that respect their quantity's range, and the RL summary rliable recommends.

- :func:`mean_interval`: the mean over seeds and a t-based 95 % interval, clipped to the
  quantity's range (a loss or a time cannot go below 0, a rate stays in [0, 1], an
  accuracy in [0, 100] %); NaN ends with one value, since one seed has no spread.
- :func:`proportion_interval`: Wilson's 95 % interval for a share of episodes (success,
  collisions): always inside [0, 1], sensible at 0 and at n.
- :func:`proportion_difference_interval`: Newcombe's 95 % interval for the difference of
  two such shares (e.g. adaptive minus fixed success), from the two Wilson intervals.
- :func:`iqm` and :func:`rl_summary`: the interquartile mean of episode returns and a
  stratified bootstrap 95 % interval (Agarwal et al. 2021, rliable): episodes are resampled
  within each seed, so every seed keeps its weight; one seed gives no interval.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy import stats

#: How each interval in a table was made, for its caption.
T_INTERVAL = "t-based 95 % interval over seeds, clipped to the quantity's range"
WILSON = "Wilson 95 % interval over episodes"
BOOTSTRAP = "stratified bootstrap 95 % interval (episodes resampled within each seed)"


def mean_interval(values: Sequence[float], low: float | None = None,
                  high: float | None = None) -> tuple[float, float, float]:
    """Mean and the ends of a t-based 95 % interval, clipped to ``[low, high]``. A value
    outside that range is a ValueError: the range given is not the quantity's."""
    x = np.asarray(values, dtype=float)
    x = x[~np.isnan(x)]
    if (low is not None and (x < low).any()) or (high is not None and (x > high).any()):
        raise ValueError(f"values {x.tolist()} leave the range [{low}, {high}] they were "
                         "said to lie in: give the quantity's own range")
    if x.size == 0:
        return (np.nan, np.nan, np.nan)
    m = float(x.mean())
    if x.size < 2:
        return (m, np.nan, np.nan)
    half = float(stats.t.ppf(0.975, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size))
    lo, hi = m - half, m + half
    if low is not None:
        lo = max(lo, low)
    if high is not None:
        hi = min(hi, high)
    return (m, lo, hi)


def proportion_interval(successes: int, n: int) -> tuple[float, float, float]:
    """The share ``successes / n`` and Wilson's 95 % interval (NaN for ``n = 0``)."""
    if n <= 0:
        return (np.nan, np.nan, np.nan)
    if not 0 <= successes <= n:
        raise ValueError(f"successes must be in [0, {n}], got {successes}")
    z = float(stats.norm.ppf(0.975))
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == n else min(1.0, centre + half)  # exact ends, no round-off
    return (p, lo, hi)


def proportion_difference_interval(k_a: int, n_a: int, k_b: int, n_b: int
                                   ) -> tuple[float, float, float]:
    """The difference of shares ``k_a / n_a - k_b / n_b`` and Newcombe's 95 % interval
    (his method 10, built from the two Wilson intervals; always inside [-1, 1]). NaN when
    either side has no episodes."""
    a, lo_a, hi_a = proportion_interval(k_a, n_a)
    b, lo_b, hi_b = proportion_interval(k_b, n_b)
    if np.isnan(a) or np.isnan(b):
        return (np.nan, np.nan, np.nan)
    d = a - b
    return (d, d - float(np.hypot(a - lo_a, hi_b - b)), d + float(np.hypot(hi_a - a, b - lo_b)))


def iqm(values: Sequence[float]) -> float:
    """The interquartile mean: the mean of the middle 50 % (robust to a few wild runs)."""
    x = np.asarray(values, dtype=float)
    return float(stats.trim_mean(x[~np.isnan(x)], 0.25))


def stratified_bootstrap(values: Sequence[float], strata: Sequence, statistic=iqm,
                         resamples: int = 2_000, seed: int = 0
                         ) -> tuple[float, float]:
    """A percentile 95 % interval of ``statistic`` when ``values`` are resampled with
    replacement within each stratum (each seed keeps its number of episodes). NaN ends with
    fewer than two strata."""
    x, s = np.asarray(values, dtype=float), np.asarray(strata)
    groups = [np.flatnonzero(s == k) for k in pd.unique(s)]
    if len(groups) < 2:
        return (np.nan, np.nan)
    rng = np.random.default_rng(seed)
    stats_ = np.empty(resamples)
    for r in range(resamples):
        idx = np.concatenate([g[rng.integers(0, len(g), len(g))] for g in groups])
        stats_[r] = statistic(x[idx])
    return float(np.quantile(stats_, 0.025)), float(np.quantile(stats_, 0.975))


def rl_summary(episodes: pd.DataFrame, value: str = "return", seed_col: str = "seed",
               by: Sequence[str] = ()) -> pd.DataFrame:
    """Per group of ``by``: the mean and the IQM of ``value`` over all test episodes of all
    seeds, the IQM's stratified bootstrap 95 % interval, and the seed and episode counts."""
    rows = []
    groups = episodes.groupby(list(by), sort=False) if by else [((), episodes)]
    for key, g in groups:
        key = key if isinstance(key, tuple) else (key,)
        lo, hi = stratified_bootstrap(g[value].to_numpy(), g[seed_col].to_numpy())
        rows.append({**dict(zip(by, key, strict=True)), "mean": float(g[value].mean()),
                     "iqm": iqm(g[value].to_numpy()), "iqm_ci95_low": lo,
                     "iqm_ci95_high": hi, "seeds": int(g[seed_col].nunique()),
                     "episodes": len(g)})
    return pd.DataFrame(rows)
