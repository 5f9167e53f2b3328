"""Whether our results separate two things: the statistics behind a claim's verdict.

A claim such as "A beats B" holds only when the seeds separate A from B, fails only when
they separate B from A, and is *inconclusive* otherwise. Each function here returns an
:class:`Outcome` (a verdict and the numbers behind it), so a notebook's claim reads::

    Claim("CGLSTM has a lower MAE than the GRU", "§6.4.9",
          lambda: evidence.better(mae["CGLSTM"], mae["GRU"], lower=True), kind="finding")

Decisions (ours; the thesis reports no tests except Table 6.7's p-values):

- **Separation** is a one-sided Welch t-test at ``alpha`` = 5 % on the per-seed values
  (:func:`better`). Fewer than two values on a side cannot separate anything.
- **"A is the best of several"** (:func:`best`) runs that test against every rival, Holm-
  corrected over the rivals: it holds when A is separated from all, fails when some rival
  is separated from A the other way, and is inconclusive otherwise.
- **Equality** ("practically the same time") is an equivalence test (two one-sided tests,
  TOST) on the ratio of means within a stated relative ``margin`` (:func:`equivalent`).
- **"About x"** (:func:`about`): an equivalence test, the 95 % interval of the quantity
  inside the claim's stated band around ``x`` (covering ``x`` is not enough when the
  interval also reaches beyond the band).
"""

from __future__ import annotations

import warnings
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

from thesis_lib.statistics.intervals import proportion_interval

HOLDS, FAILS, INCONCLUSIVE = "holds", "fails", "inconclusive"
ALPHA = 0.05


@dataclass(frozen=True)
class Outcome:
    """A finding's verdict on our results and the numbers that decided it."""

    verdict: str  # holds / fails / inconclusive
    detail: str = ""

    def __post_init__(self) -> None:
        if self.verdict not in (HOLDS, FAILS, INCONCLUSIVE):
            raise ValueError(f"an outcome is {HOLDS}, {FAILS} or {INCONCLUSIVE}, "
                             f"not {self.verdict!r}")


def _values(x: Sequence[float] | float) -> np.ndarray:
    a = np.atleast_1d(np.asarray(x, dtype=float))
    return a[~np.isnan(a)]


def welch_p(a: Sequence[float], b: Sequence[float]) -> float:
    """One-sided Welch p-value for mean(a) > mean(b); NaN with fewer than 2 values a side.
    Two constant samples give 0 or 1 (the means are separated exactly, or not at all)."""
    a, b = _values(a), _values(b)
    if len(a) < 2 or len(b) < 2:
        return float("nan")
    if a.std() == 0 and b.std() == 0:
        return 0.0 if a.mean() > b.mean() else 1.0
    with warnings.catch_warnings():  # one constant sample: scipy warns, the test is fine
        warnings.simplefilter("ignore", RuntimeWarning)
        return float(stats.ttest_ind(a, b, equal_var=False, alternative="greater").pvalue)


def holm(pvalues: Sequence[float], alpha: float = ALPHA) -> list[bool]:
    """Holm's step-down: which of ``pvalues`` are significant at family-wise ``alpha``
    (NaN is never significant)."""
    p = np.asarray(pvalues, dtype=float)
    order = np.argsort(np.where(np.isnan(p), np.inf, p))
    significant = [False] * len(p)
    for rank, i in enumerate(order):
        if np.isnan(p[i]) or p[i] > alpha / (len(p) - rank):
            break
        significant[i] = True
    return significant


def _names(names: Sequence[object]) -> str:
    """Group names joined for a detail; a name may be any hashable (a float timestep, say),
    so each is written with ``str``."""
    return ", ".join(map(str, names))


def _fmt(x: np.ndarray) -> str:
    return f"{x.mean():.4g} (n={len(x)})"


def better(a: Sequence[float], b: Sequence[float], *, lower: bool = False,
           alpha: float = ALPHA, names: tuple[str, str] = ("A", "B")) -> Outcome:
    """Whether ``a`` beats ``b`` (higher, or with ``lower=True`` lower) beyond the seeds'
    noise: one-sided Welch tests at ``alpha`` each way."""
    a, b = _values(a), _values(b)
    sign = -1.0 if lower else 1.0
    p_ab, p_ba = welch_p(sign * a, sign * b), welch_p(sign * b, sign * a)
    shown = f"{names[0]} {_fmt(a)} vs {names[1]} {_fmt(b)}"
    if np.isnan(p_ab):
        return Outcome(INCONCLUSIVE, f"{shown}: fewer than 2 seeds a side cannot separate them")
    if p_ab < alpha:
        return Outcome(HOLDS, f"{shown}; one-sided Welch p = {p_ab:.3g}")
    if p_ba < alpha:
        return Outcome(FAILS, f"{shown}; separated the other way, p = {p_ba:.3g}")
    return Outcome(INCONCLUSIVE, f"{shown}; inside the seeds' noise (p = {p_ab:.3g})")


def best(groups: Mapping[Hashable, Sequence[float]], claimed: Hashable, *,
         lower: bool = False, alpha: float = ALPHA) -> Outcome:
    """Whether ``claimed`` is the best of ``groups`` (name → per-seed values): separated
    from every rival (Holm over the rivals), or beaten by a rival that is separated from it
    the other way (also Holm), or neither."""
    if claimed not in groups:
        raise KeyError(f"{claimed!r} is not among the groups {list(groups)}")
    sign = -1.0 if lower else 1.0
    rivals = [g for g in groups if g != claimed]
    if not rivals:
        raise ValueError("'best' needs at least one rival")
    mine = sign * _values(groups[claimed])
    p_win = [welch_p(mine, sign * _values(groups[r])) for r in rivals]
    p_lose = [welch_p(sign * _values(groups[r]), mine) for r in rivals]
    means = ", ".join(f"{g} {_values(v).mean():.4g}" for g, v in groups.items())
    beaten_by = [r for r, s in zip(rivals, holm(p_lose, alpha), strict=True) if s]
    if beaten_by:
        return Outcome(FAILS, f"{_names(beaten_by)} separated ahead of {claimed} ({means})")
    if all(holm(p_win, alpha)):
        return Outcome(HOLDS, f"{claimed} separated from every rival, Holm-corrected ({means})")
    if any(np.isnan(p_win)):
        return Outcome(INCONCLUSIVE, f"fewer than 2 seeds a side ({means})")
    close = [r for r, s in zip(rivals, holm(p_win, alpha), strict=True) if not s]
    return Outcome(INCONCLUSIVE, f"not separated from {_names(close)} ({means})")


def ratio_interval(a: Sequence[float], b: Sequence[float], level: float = 0.90
                   ) -> tuple[float, float, float]:
    """mean(a) / mean(b) and a ``level`` interval by Fieller's delta approximation on the
    log scale (NaN ends with fewer than 2 values a side)."""
    a, b = _values(a), _values(b)
    r = float(a.mean() / b.mean())
    if len(a) < 2 or len(b) < 2:
        return r, float("nan"), float("nan")
    var = a.var(ddof=1) / (len(a) * a.mean() ** 2) + b.var(ddof=1) / (len(b) * b.mean() ** 2)
    dof = max(min(len(a), len(b)) - 1, 1)
    half = float(stats.t.ppf(0.5 + level / 2, dof) * np.sqrt(var))
    return r, r * float(np.exp(-half)), r * float(np.exp(half))


def equivalent(a: Sequence[float], b: Sequence[float], *, margin: float,
               names: tuple[str, str] = ("A", "B")) -> Outcome:
    """Whether mean(a) / mean(b) lies within ``1 ± margin`` (TOST at 5 %: the 90 % interval
    of the ratio inside the margin holds; entirely outside it fails; otherwise
    inconclusive). With one value a side, the ratio alone decides nothing."""
    r, lo, hi = ratio_interval(a, b)
    band = (1 - margin, 1 + margin)
    shown = f"{names[0]} / {names[1]} = {r:.3f}"
    if np.isnan(lo):
        return Outcome(INCONCLUSIVE, f"{shown}; fewer than 2 values a side give no interval "
                                     f"for the ±{100 * margin:g} % margin")
    shown += f" (90 % interval {lo:.3f}–{hi:.3f}; margin ±{100 * margin:g} %)"
    if band[0] <= lo and hi <= band[1]:
        return Outcome(HOLDS, shown)
    if hi < band[0] or lo > band[1]:
        return Outcome(FAILS, shown)
    return Outcome(INCONCLUSIVE, shown)


def about(estimate: float, low: float, high: float, target: float, *,
          band: tuple[float, float], what: str = "value") -> Outcome:
    """Whether a quantity is "about ``target``", an equivalence test against the claim's
    tolerance ``band`` (which contains ``target``): its 95 % interval ``[low, high]`` inside
    the band holds; entirely outside it fails; otherwise inconclusive. An interval that
    covers the target but reaches beyond the band is inconclusive: it cannot tell "about
    the target" from the values outside the tolerance (e.g. 1.85 with interval 0-7.25
    against "about 1.10 ± 0.05")."""
    lo_band, hi_band = band
    if not lo_band <= target <= hi_band:
        raise ValueError(f"the band {band} must contain the target {target}")
    shown = (f"{what} {estimate:.3g} (interval {low:.3g}–{high:.3g}; the thesis: {target:g}"
             f", band {lo_band:g}–{hi_band:g})")
    if np.isnan(low) or np.isnan(high):
        return Outcome(INCONCLUSIVE, f"{what} {estimate:.3g}: no interval (one seed), so no "
                                     f"verdict on 'about {target:g}'")
    if lo_band <= low and high <= hi_band:
        return Outcome(HOLDS, shown)
    if high < lo_band or low > hi_band:
        return Outcome(FAILS, shown)
    return Outcome(INCONCLUSIVE, shown)


def at_least(estimate: float, low: float, high: float, threshold: float, *,
             what: str = "value") -> Outcome:
    """Whether a quantity reaches ``threshold``: its whole interval at or above (holds),
    entirely below (fails), or straddling it (inconclusive)."""
    shown = f"{what} {estimate:.3g} (interval {low:.3g}–{high:.3g}; needs ≥ {threshold:g})"
    if np.isnan(low) or np.isnan(high):
        return Outcome(INCONCLUSIVE, f"{what} {estimate:.3g}: no interval, so no verdict")
    if low >= threshold:
        return Outcome(HOLDS, shown)
    if high < threshold:
        return Outcome(FAILS, shown)
    return Outcome(INCONCLUSIVE, shown)


def at_most(estimate: float, low: float, high: float, bound: float, *,
            what: str = "value") -> Outcome:
    """Whether a quantity stays at or below ``bound`` (a one-sided claim such as "at most
    about 2 % more"): its whole interval at or below (holds), entirely above (fails), or
    straddling it (inconclusive). A number without spread (a thesis' own table cell) is
    its own interval: ``at_most(x, x, x, bound)``."""
    shown = f"{what} {estimate:.3g} (interval {low:.3g}–{high:.3g}; at most {bound:g})"
    if np.isnan(low) or np.isnan(high):
        return Outcome(INCONCLUSIVE, f"{what} {estimate:.3g}: no interval, so no verdict")
    if high <= bound:
        return Outcome(HOLDS, shown)
    if low > bound:
        return Outcome(FAILS, shown)
    return Outcome(INCONCLUSIVE, shown)


def at_least_as_good(groups: Mapping[Hashable, Sequence[float]], claimed: Hashable, *,
                     lower: bool = False, alpha: float = ALPHA) -> Outcome:
    """Whether ``claimed`` does at least as well as every rival: it fails when a rival is
    separated ahead of it (Holm over the rivals), holds when every rival is separated
    behind it or matches it exactly on every seed (e.g. both land in 100 % of episodes),
    and is inconclusive otherwise."""
    if claimed not in groups:
        raise KeyError(f"{claimed!r} is not among the groups {list(groups)}")
    sign = -1.0 if lower else 1.0
    rivals = [g for g in groups if g != claimed]
    mine = sign * _values(groups[claimed])
    means = ", ".join(f"{g} {_values(v).mean():.4g}" for g, v in groups.items())
    p_lose = [welch_p(sign * _values(groups[r]), mine) for r in rivals]
    ahead = [r for r, s in zip(rivals, holm(p_lose, alpha), strict=True) if s]
    if ahead:
        return Outcome(FAILS, f"{_names(ahead)} separated ahead of {claimed} ({means})")
    behind = holm([welch_p(mine, sign * _values(groups[r])) for r in rivals], alpha)
    tied = [len(mine) > 0 and np.array_equal(np.unique(mine), np.unique(sign * _values(groups[r])))
            and len(np.unique(mine)) == 1 for r in rivals]
    if all(b or t for b, t in zip(behind, tied, strict=True)):
        return Outcome(HOLDS, f"every rival behind {claimed} or level with it ({means})")
    return Outcome(INCONCLUSIVE, f"not separated from every rival ({means})")


def all_of(outcomes: Sequence[Outcome]) -> Outcome:
    """A claim made of several: fails if one fails, holds if all hold, else inconclusive."""
    verdicts = {o.verdict for o in outcomes}
    verdict = FAILS if FAILS in verdicts else HOLDS if verdicts == {HOLDS} else INCONCLUSIVE
    return Outcome(verdict, "; ".join(o.detail for o in outcomes if o.detail))


def higher_share(k_a: int, n_a: int, k_b: int, n_b: int, *,
                 names: tuple[str, str] = ("A", "B")) -> Outcome:
    """Whether A's share of successes ``k_a / n_a`` is higher than B's, judged on pooled
    episodes: holds when their Wilson 95 % intervals lie apart with A above, fails when
    apart with B above, inconclusive when they overlap."""
    a, b = proportion_interval(k_a, n_a), proportion_interval(k_b, n_b)
    shown = (f"{names[0]} {a[0]:.0%} ({a[1]:.0%}–{a[2]:.0%} of {n_a}) vs {names[1]} "
             f"{b[0]:.0%} ({b[1]:.0%}–{b[2]:.0%} of {n_b}), Wilson 95 %")
    if a[1] > b[2]:
        return Outcome(HOLDS, shown)
    if a[2] < b[1]:
        return Outcome(FAILS, shown)
    return Outcome(INCONCLUSIVE, shown)


def equivalent_ratios(ratios: Sequence[float], *, margin: float, what: str = "ratio"
                      ) -> Outcome:
    """Whether paired ratios (e.g. CGLSTM's time / the LSTM's, one per task and seed) lie
    within ``1 ± margin``: TOST on their logarithms, the 90 % t-interval of the geometric
    mean inside the margin holds, entirely outside fails, otherwise inconclusive."""
    r = _values(ratios)
    if len(r) < 2 or (r <= 0).any():
        return Outcome(INCONCLUSIVE, f"{what} {r.mean() if len(r) else float('nan'):.3f}: "
                                     "fewer than 2 pairs give no interval")
    logs = np.log(r)
    half = float(stats.t.ppf(0.95, len(r) - 1) * logs.std(ddof=1) / np.sqrt(len(r)))
    g, lo, hi = (float(np.exp(logs.mean() + d)) for d in (0.0, -half, half))
    shown = (f"{what} {g:.3f} (geometric mean of {len(r)}; 90 % interval {lo:.3f}–{hi:.3f}; "
             f"margin ±{100 * margin:g} %)")
    if 1 - margin <= lo and hi <= 1 + margin:
        return Outcome(HOLDS, shown)
    if hi < 1 - margin or lo > 1 + margin:
        return Outcome(FAILS, shown)
    return Outcome(INCONCLUSIVE, shown)


def per_seed_groups(results, by: str, value: str, seed_col: str = "seed"
                    ) -> dict[str, np.ndarray]:
    """``{name: values over seeds}`` from tidy rows (a DataFrame with ``by``, ``seed_col``
    and ``value``), each seed's values averaged first."""
    means = results.groupby([by, seed_col], sort=False)[value].mean().reset_index()
    return {name: g[value].to_numpy(float) for name, g in means.groupby(by, sort=False)}


def best_at_every(results, claimed: Hashable, *, over: str, by: str, value: str,
                  lower: bool = False, seed_col: str = "seed") -> Outcome:
    """Whether ``claimed`` is the best (:func:`best`) at every value of ``over`` (e.g. every
    horizon k): fails if it is beaten at one, holds if it wins at all."""
    parts = []
    for key, rows in results.groupby(over, sort=True):
        o = best(per_seed_groups(rows, by, value, seed_col), claimed, lower=lower)
        parts.append(Outcome(o.verdict, f"{over}={key}: {o.verdict}"))
    return all_of(parts)


def ordered(values: Mapping[str, float], ranks: Sequence[Sequence[str]], *,
            tolerance: float = 0.10, what: str = "") -> Outcome:
    """Whether single measurements (e.g. timings) follow ``ranks`` (groups, smallest first;
    ``[["GRU", "LSTM"], ["CGLSTM"], ["Transformer"]]``: both of the first below the second,
    below the third). Without spread to judge by, a gap counts only beyond ``tolerance``
    (relative): holds when every step is at least that, fails when some later group is that
    much below an earlier one, inconclusive otherwise."""
    shown = ", ".join(f"{k} {v:.4g}" for k, v in values.items()) + (f" {what}" if what else "")
    steps = list(zip(ranks, ranks[1:], strict=False))
    if any(values[b] * (1 + tolerance) < values[a] for lo, hi in steps for a in lo for b in hi):
        return Outcome(FAILS, f"{shown}; out of order by more than {tolerance:.0%}")
    if all(values[a] * (1 + tolerance) <= values[b] for lo, hi in steps for a in lo for b in hi):
        return Outcome(HOLDS, f"{shown}; each step at least {tolerance:.0%}")
    return Outcome(INCONCLUSIVE, f"{shown}; a gap within {tolerance:.0%}")


def smallest_step(values: Mapping[str, float], ranks: Sequence[Sequence[str]]) -> float:
    """The smallest relative gap between consecutive groups of ``ranks`` in ``values``
    (``values[b] / values[a] - 1`` over every ``a`` of a group and ``b`` of the next): the
    largest tolerance of :func:`ordered` under which ``values`` still hold ``ranks``. Applied
    to the thesis' own numbers it bounds the tolerance a claim may use (e.g. Table 6.6:
    1.21 × and 1.32 × the GRU's wall-clock are 9.4 % apart)."""
    steps = list(zip(ranks, ranks[1:], strict=False))
    return min(values[b] / values[a] - 1 for lo, hi in steps for a in lo for b in hi)


def holm_adjusted(pvalues: Sequence[float]) -> list[float]:
    """Holm's adjusted p-values (compare each with the family-wise level directly); NaN
    stays NaN and does not count towards the family."""
    p = np.asarray(pvalues, dtype=float)
    ok = np.flatnonzero(~np.isnan(p))
    out = np.full(len(p), np.nan)
    order = ok[np.argsort(p[ok])]
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(order) - rank) * p[i]))
        out[i] = running
    return out.tolist()
