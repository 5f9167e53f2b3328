"""The adaptive horizon's two entropy claims (abstract, §1.2.3, §8.1.3): more successes in
*high-entropy scenarios*, at about 2 % more inference in *low-entropy situations*.

Both compare SAC + CGLSTM (adaptive) with SAC + CGLSTM (fixed) and read entropy on each
model's own scale (a percentile among that model's episodes or steps of the same training
seed), so neither policy's entropy scale dominates and a seed is compared with itself.

- **Scenarios** (:func:`entropy_scenarios`): a test episode (training seed, episode index)
  that both hybrids ran from the same reset; its rank is the mean of the two models'
  percentiles of that episode's mean entropy; the high-entropy half lies above the seed's
  median rank.
- **The success gain** (:func:`high_entropy_success_gain`) is decided within training
  seeds: each seed is a stratum, and a stratum whose success rates leave no room for the
  claimed gain (:func:`strata`: the fixed one above ``100 − gain`` %, or both at 0 % or at
  100 %) is not comparable; the gain must show in every comparable seed, not only pooled.
  :func:`room_for_gain` is the claim's gate on the same episodes.
- **The low-entropy cost** (:func:`low_entropy_inference`): per training seed, each
  hybrid's inference per step over the half of its own steps with the lowest entropy; the
  check is one-sided, "at most about x % more" (:func:`cost_bound`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from thesis_lib.experiments.ch7_comparison import MODELS
from thesis_lib.statistics import evidence
from thesis_lib.statistics.evidence import INCONCLUSIVE, Outcome
from thesis_lib.statistics.intervals import (
    mean_interval,
    proportion_difference_interval,
    proportion_interval,
)

ADAPTIVE = MODELS["sac_cglstm_adaptive"]
FIXED = MODELS["sac_cglstm_fixed"]
PAIR = (ADAPTIVE, FIXED)


def _missing(episodes: pd.DataFrame) -> list[str]:
    ran = set(episodes["model"]) if "model" in episodes else set()
    return [m for m in PAIR if m not in ran]


# ----- scenarios ---------------------------------------------------------------------------
def entropy_scenarios(episodes: pd.DataFrame, models: tuple[str, str] = PAIR) -> pd.DataFrame:
    """One row per scenario (``train_seed``, ``episode``) that both ``models`` ran with a
    recorded entropy: each model's ``entropy`` and ``success`` (suffixed ``_0`` and
    ``_1`` by the model's position), the scenario's entropy ``rank`` in (0, 1] within its
    training seed, and ``high`` (rank above that seed's median rank)."""
    keys = ["train_seed", "episode"]
    sides = []
    for i, model in enumerate(models):
        rows = episodes.loc[episodes["model"] == model, [*keys, "entropy", "success"]]
        rows = rows[np.isfinite(rows["entropy"].to_numpy(float))]
        rows = rows.assign(rank=rows.groupby("train_seed")["entropy"].rank(pct=True))
        sides.append(rows.set_index(keys).add_suffix(f"_{i}"))
    both = sides[0].join(sides[1], how="inner")
    both["rank"] = (both["rank_0"] + both["rank_1"]) / 2
    median = both.groupby(level="train_seed")["rank"].transform("median")
    both["high"] = both["rank"] > median
    return both.drop(columns=["rank_0", "rank_1"]).reset_index()


def success_by_entropy(scenarios: pd.DataFrame, models: tuple[str, str] = PAIR,
                       groups: int = 4) -> pd.DataFrame:
    """Success of each model per entropy group of the scenarios (quantiles of their rank,
    lowest first): the share in % with its Wilson 95 % interval, its episodes, and the
    group's rank range."""
    columns = ["entropy group", "model", "rank from", "rank to", "success_rate_pct",
               "success_rate_pct_ci95_low", "success_rate_pct_ci95_high", "episodes"]
    if scenarios.empty:
        return pd.DataFrame(columns=columns)
    q = pd.qcut(scenarios["rank"], min(groups, len(scenarios)), labels=False, duplicates="drop")
    rows = []
    for g, part in scenarios.groupby(q, sort=True):
        for i, model in enumerate(models):
            share, low, high = proportion_interval(int(part[f"success_{i}"].sum()), len(part))
            rows.append({"entropy group": int(g) + 1, "model": model,
                         "rank from": float(part["rank"].min()),
                         "rank to": float(part["rank"].max()), "success_rate_pct": 100 * share,
                         "success_rate_pct_ci95_low": 100 * low,
                         "success_rate_pct_ci95_high": 100 * high, "episodes": len(part)})
    return pd.DataFrame(rows, columns=columns)


# ----- the high-entropy success gain ---------------------------------------------------------
def strata(episodes: pd.DataFrame, gain_points: float) -> pd.DataFrame:
    """Per training seed, the high-entropy scenarios' count ``n``, each hybrid's successes
    (``adaptive``, ``fixed``), and whether the seed can show a gain of ``gain_points``
    (``room``; ``why`` when not: the fixed one above ``100 − gain`` %, or both at 0 % or
    both at 100 %)."""
    usable = not _missing(episodes) and "entropy" in episodes
    high = entropy_scenarios(episodes).query("high") if usable else None
    rows = []
    for seed, part in ([] if high is None else high.groupby("train_seed", sort=True)):
        n, k_a, k_f = len(part), int(part["success_0"].sum()), int(part["success_1"].sum())
        why = ("the fixed horizon succeeds in "
               f"{100 * k_f / n:.0f} %: no room for +{gain_points:g} points"
               if k_f / n > 1 - gain_points / 100 else
               "both at 0 %" if k_a == k_f == 0 else "both at 100 %" if k_a == k_f == n
               else "")
        rows.append({"train_seed": seed, "n": n, "adaptive": k_a, "fixed": k_f,
                     "room": not why, "why": why})
    return pd.DataFrame(rows, columns=["train_seed", "n", "adaptive", "fixed", "room", "why"])


def _stratum_text(r: pd.Series) -> str:
    shares = f"adaptive {r['adaptive']}/{r['n']}, fixed {r['fixed']}/{r['n']}"
    return f"seed {r['train_seed']}: {shares}" + (f" ({r['why']})" if r["why"] else "")


def room_for_gain(episodes: pd.DataFrame, gain_points: float) -> tuple[bool, str]:
    """The gain claim's gate: whether some training seed's high-entropy success rates leave
    room for a gain of ``gain_points`` (:func:`strata`), and the shares in words."""
    s = strata(episodes, gain_points)
    if s.empty:
        return False, "no high-entropy scenario of both hybrids"
    return bool(s["room"].any()), "; ".join(_stratum_text(r) for _, r in s.iterrows())


def high_entropy_success_gain(episodes: pd.DataFrame, target_points: float,
                              band: tuple[float, float]) -> Outcome:
    """On the high-entropy scenarios of the seeds with room for it (:func:`strata`) the
    adaptive horizon succeeds more often than the fixed one: pooled over those seeds, their
    Wilson intervals apart and the Newcombe 95 % interval of the gain in points inside
    ``band`` (about ``target_points``); and within every one of those seeds the gain is
    positive (a seed whose interval lies below 0 fails it, one that does not separate
    leaves it inconclusive). The abstract's, §1.2.3's and §8.1.3's 15 %, read as points."""
    if absent := _missing(episodes):
        return Outcome(INCONCLUSIVE, f"not run: {', '.join(absent)}")
    s = strata(episodes, target_points)
    if s.empty:
        return Outcome(INCONCLUSIVE, "no scenario with a recorded entropy for both hybrids")
    usable = s[s["room"]]
    if usable.empty:
        return Outcome(INCONCLUSIVE, "no seed with room for the gain: "
                       + "; ".join(_stratum_text(r) for _, r in s.iterrows()))
    n, k_a, k_f = (int(usable[c].sum()) for c in ("n", "adaptive", "fixed"))
    d, lo, hi = proportion_difference_interval(k_a, n, k_f, n)
    relative = f"{100 * d / (k_f / n):+.0f} % relative" if k_f else "fixed never succeeds"
    parts = [evidence.higher_share(k_a, n, k_f, n, names=("adaptive", "fixed")),
             evidence.about(100 * d, 100 * lo, 100 * hi, target_points, band=band,
                            what=f"gain in points over {len(usable)} seed(s) ({relative})")]
    for _, r in usable.iterrows():
        ds, los, his = proportion_difference_interval(r["adaptive"], r["n"], r["fixed"],
                                                      r["n"])
        verdict = evidence.HOLDS if ds > 0 else evidence.FAILS if his < 0 else INCONCLUSIVE
        parts.append(Outcome(verdict, f"seed {r['train_seed']}: {100 * ds:+.0f} points "
                                      f"({100 * los:+.0f} to {100 * his:+.0f})"))
    left_out = s[~s["room"]]
    out = evidence.all_of(parts)
    if left_out.empty:
        return out
    return Outcome(out.verdict, out.detail + "; not comparable: "
                   + "; ".join(_stratum_text(r) for _, r in left_out.iterrows()))


# ----- the low-entropy inference cost ----------------------------------------------------------
def cost_bound(increase_pct: float) -> float:
    """The ratio "at most about ``increase_pct`` % more" allows: the stated increase and as
    much again (2 % → 1.04), so "about" admits a little over the figure."""
    return 1 + 2 * increase_pct / 100


def low_entropy_inference(steps: pd.DataFrame, share: float = 0.5) -> pd.DataFrame:
    """Per training seed, each hybrid's mean inference ms per step over the ``share`` of
    its steps with the lowest entropy (ranked among that model's steps of that seed), and
    ``ratio`` adaptive / fixed. ``steps``: the per-step rows of
    :func:`thesis_lib.agents.evaluation.evaluate_steps` (``model``, ``train_seed``,
    ``entropy``, ``inference_ms``)."""
    out = {}
    for model in PAIR:
        rows = steps[(steps["model"] == model) & np.isfinite(steps["entropy"].to_numpy(float))]
        rank = rows.groupby("train_seed")["entropy"].rank(pct=True)
        out[model] = rows[rank <= share].groupby("train_seed")["inference_ms"].mean()
    table = pd.DataFrame({"adaptive_ms": out[ADAPTIVE], "fixed_ms": out[FIXED]}).dropna()
    table["ratio"] = table["adaptive_ms"] / table["fixed_ms"]
    return table.rename_axis("train_seed").reset_index()


def low_entropy_cost_at_most(steps: pd.DataFrame, increase_pct: float) -> Outcome:
    """On the low-entropy half of each hybrid's steps, the adaptive horizon's inference per
    step costs at most about ``increase_pct`` % more than the fixed one's: the 95 % interval
    over seeds of the ratio at or below :func:`cost_bound` (abstract: 2 % "in low-entropy
    situations")."""
    if absent := _missing(steps):
        return Outcome(INCONCLUSIVE, f"not run: {', '.join(absent)}")
    ratio = low_entropy_inference(steps)["ratio"]
    if ratio.empty:
        return Outcome(INCONCLUSIVE, "no step with a recorded entropy for both hybrids")
    return evidence.at_most(*mean_interval(ratio, low=0.0), cost_bound(increase_pct),
                            what=f"low-entropy inference ratio adaptive / fixed over "
                                 f"{len(ratio)} seed(s)")
