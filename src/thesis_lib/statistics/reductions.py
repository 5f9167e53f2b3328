"""How much lower one model's error is than another's: the size behind "up to x % lower".

The thesis states CGLSTM's error reduction as "up to x %" (abstract 30 %, §1.2.2 50 %,
§8.1.2 5 %). We read "up to x %" as: the *largest* reduction over the horizons k, against
each named baseline, is about x. Decisions (ours):

- the reduction at one k is ``100 (1 - mean(ours) / mean(theirs))`` over seeds, the thesis'
  own definition on its tables of means; its 95 % interval comes from the ratio's interval
  (:func:`~thesis_lib.statistics.evidence.ratio_interval`, delta method on the log scale);
- the largest reduction is the k whose estimate is largest; its interval is that k's;
- "about x" is :func:`~thesis_lib.statistics.evidence.about` against the band
  :func:`up_to_band`: within a fifth of x either way (:data:`UP_TO_SHARE`), so a 50 % figure
  admits 40–60 % (the thesis' own Table 6.9 gives 49 % and 55 % against the LSTM and the
  GRU) and a 5 % figure 4–6 %.

:func:`table_reductions` computes the same from a transcribed table of means (no seeds, no
interval), so the thesis' own numbers are checked by the same rule (:func:`table_up_to`).
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Mapping, Sequence
from functools import partial

import numpy as np
import pandas as pd

from thesis_lib.statistics import evidence
from thesis_lib.statistics.claims import Claim, Gate
from thesis_lib.statistics.evidence import Outcome

#: "Up to x %": the largest reduction within this share of x either way.
UP_TO_SHARE = 0.2
#: The rows of ``data/thesis/prose_headline_claims.csv`` that state CGLSTM's MAE reduction.
UP_TO_SUFFIX = "_cglstm_mae_reduction_up_to_pct"


def up_to_band(stated: float, share: float = UP_TO_SHARE) -> tuple[float, float]:
    """The band a largest reduction of "up to ``stated`` %" must lie in (``stated`` ±
    ``share`` of it)."""
    return stated * (1 - share), stated * (1 + share)


def up_to_figures(said: pd.DataFrame) -> dict[str, float]:
    """The stated "up to x %" MAE reductions, by the section that states them (e.g.
    ``{"abstract": 30.0, "1.2.2": 50.0, "8.1.2": 5.0}``), from the headline prose table
    (columns ``quantity``, ``value``, ``section``)."""
    rows = said[said["quantity"].str.endswith(UP_TO_SUFFIX)]
    return {str(r.section): float(r.value) for r in rows.itertuples()}


def mae_columns(table: pd.DataFrame) -> list[str]:
    """A transcribed table's MAE columns, one per k (``mae_k1``, ``mae_k3`` ...)."""
    return [c for c in table.columns if c.startswith("mae_k")]


def reduction_pct(ours: Sequence[float], theirs: Sequence[float], level: float = 0.95
                  ) -> tuple[float, float, float]:
    """``100 (1 - mean(ours) / mean(theirs))`` and its ``level`` interval (NaN ends with
    fewer than two values a side)."""
    r, lo, hi = evidence.ratio_interval(ours, theirs, level=level)
    return 100 * (1 - r), 100 * (1 - hi), 100 * (1 - lo)


def largest_reduction(results: pd.DataFrame, model: str, baseline: str, *, over: str = "k",
                      value: str = "mae", seed_col: str = "seed"
                      ) -> tuple[Hashable, float, float, float]:
    """The ``over`` (k) at which ``model``'s ``value`` is furthest below ``baseline``'s, the
    reduction there in % and its 95 % interval over seeds. ``results``: tidy rows with
    ``model``, ``seed_col``, ``over`` and ``value``."""
    best = None
    for key, rows in results.groupby(over, sort=True):
        groups = evidence.per_seed_groups(rows, "model", value, seed_col)
        if model not in groups or baseline not in groups:
            continue
        cut = reduction_pct(groups[model], groups[baseline])
        if best is None or cut[0] > best[1]:
            best = (key, *cut)
    if best is None:
        raise KeyError(f"no {over} with both {model!r} and {baseline!r}")
    return best


def up_to(results: pd.DataFrame, model: str, baselines: Sequence[str], stated: float, *,
          over: str = "k", value: str = "mae", share: float = UP_TO_SHARE) -> Outcome:
    """Whether ``model``'s ``value`` is "up to ``stated`` %" lower than each of
    ``baselines``: each baseline's largest reduction over ``over``
    (:func:`largest_reduction`) is about ``stated`` (:func:`~thesis_lib.statistics.evidence.
    about` in :func:`up_to_band`); fails if one fails, holds if all hold. A baseline or the
    model not run makes it inconclusive."""
    present = set(results["model"])
    absent = [m for m in (model, *baselines) if m not in present]
    if absent:
        return Outcome(evidence.INCONCLUSIVE, f"not run: {', '.join(absent)}")
    band = up_to_band(stated, share)
    parts = []
    for b in baselines:
        key, est, lo, hi = largest_reduction(results, model, b, over=over, value=value)
        o = evidence.about(est, lo, hi, stated, band=band,
                           what=f"largest reduction vs {b} (%, at {over}={key})")
        parts.append(o)
    return evidence.all_of(parts)


def table_reductions(table: pd.DataFrame, model: str, baselines: Sequence[str],
                     columns: Sequence[str] | None = None) -> dict[str, tuple[str, float]]:
    """From a table of means (``model`` column, one column per k in ``columns``, by default
    :func:`mae_columns`): for each baseline, the column where ``model`` is furthest below
    it and the reduction there in %."""
    t = table.set_index("model")[list(columns or mae_columns(table))].astype(float)
    out = {}
    for b in baselines:
        cut = 100 * (1 - t.loc[model] / t.loc[b])
        out[b] = (str(cut.idxmax()), float(cut.max()))
    return out


def table_up_to(table: pd.DataFrame, model: str, baselines: Sequence[str], stated: float,
                *, columns: Sequence[str] | None = None, share: float = UP_TO_SHARE) -> bool:
    """Whether a table of means bears out "up to ``stated`` %": every baseline's largest
    reduction (:func:`table_reductions`) inside :func:`up_to_band`."""
    lo, hi = up_to_band(stated, share)
    return all(lo <= pct <= hi
               for _, pct in table_reductions(table, model, baselines, columns).values())


def shown_reductions(reductions: Mapping[str, tuple[str, float]]) -> str:
    """``{baseline: (column, %)}`` in words, e.g. "GRU 55.3 % (mae_k1)"."""
    return ", ".join(f"{b} {pct:.1f} % ({col})" for b, (col, pct) in reductions.items()
                     if np.isfinite(pct))


def _where(section: str) -> str:
    return section if section == "abstract" else f"§{section}"


def up_to_claims(check: Callable[[float], Outcome], thesis_check: Callable[[float], bool],
                 stated: Mapping[str, float], *, table: str, baselines: str,
                 thesis_shown: Callable[[], str], gate: Gate | None = None) -> list[Claim]:
    """For each stated figure (section → x, :func:`up_to_figures`): the finding "CGLSTM's
    MAE is up to x % lower than ``baselines``" on our results (``check(x)``, gated on
    ``gate``), then the consistency check that the thesis' own ``table`` bears it out
    (``thesis_check(x)``; ``thesis_shown`` gives the table's largest reductions)."""
    out = []
    for section, x in stated.items():
        lo, hi = up_to_band(x)
        where = f"{_where(section).capitalize()}, {table}"
        out.append(Claim(
            f"CGLSTM's MAE is up to {x:g} % lower than {baselines} ({_where(section)}): the "
            f"largest reduction over k against each lies within {lo:g}–{hi:g} % (95 % "
            "interval over seeds)", where, partial(check, x), min_budget="smoke", gate=gate,
            kind="finding", tolerance=f"95 % interval within {lo:g}–{hi:g} % (a fifth of "
                                      f"{x:g} either way), against each baseline"))
        out.append(Claim(
            f"The thesis' own {table} bears out \"up to {x:g} % lower MAE\" "
            f"({_where(section)}): its largest reduction against {baselines} lies within "
            f"{lo:g}–{hi:g} %",
            where, partial(thesis_check, x), min_budget="smoke", kind="consistency",
            detail=lambda: f"{table} gives {thesis_shown()}",
            tolerance=f"each largest reduction within {lo:g}–{hi:g} %"))
    return out
