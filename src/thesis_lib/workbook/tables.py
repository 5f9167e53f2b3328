"""Our results beside the thesis' numbers.

The common shape of every reproduced table is long: one row per (entity, metric) with

``thesis | ours (mean) | 95% CI over seeds | seeds | budget | Δ (ours − thesis)``

:func:`summarize_seeds` reduces per-seed results to means with t-based 95% intervals
that keep to the quantity's range; :func:`beside_thesis` joins them with the thesis' values;
:func:`to_markdown` renders the notebook's view (the CSV keeps full precision);
:func:`grid` lays a table out as the thesis prints it (e.g. models × k). At the smoke
budget every row is marked *not comparable*: those numbers only show that the pipeline runs.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from thesis_lib.statistics import intervals

SMOKE_NOTE = "smoke budget: not comparable"


def mean_ci95(values: Sequence[float]) -> tuple[float, float, float]:
    """Mean and the two ends of a t-based 95% CI (NaN ends for fewer than 2 values)."""
    return intervals.mean_interval(values)


_PERCENT = {"pct", "accuracy"}  # 0 … 100
_FRACTION = {"success", "collision", "compliance", "share", "iou", "out", "reached"}  # 0 … 1
_POSITIVE = {"mae", "mse", "loss", "time", "s", "ms", "h", "hours", "seconds", "params",
             "length", "episodes", "epochs", "ratio", "steps", "minutes", "perplexity", "rate",
             "distance", "travelled", "lr"}


#: Metrics whose name would mislead the rules below.
_RANGES = {"weighted_success_efficiency": (0.0, 100.0)}  # Eq. 7.6's score, not a share


def value_range(metric: str) -> tuple[float | None, float | None]:
    """The range a metric's values live in: a few named in ``_RANGES``; else read from its
    name: a percentage (``_pct``, ``accuracy``) in [0, 100]; a share of episodes
    (``success``, ``collision``, ``iou``…) in [0, 1]; an error, loss, time, count, rate or
    ratio in [0, ∞); anything else (a return, a difference) unbounded."""
    if metric in _RANGES:
        return _RANGES[metric]
    words = set(metric.lower().split("_"))
    if words & _PERCENT:
        return (0.0, 100.0)
    if words & _FRACTION:
        return (0.0, 1.0)
    if words & _POSITIVE:
        return (0.0, None)
    return (None, None)


def summarize_seeds(
    results: pd.DataFrame, by: Sequence[str], metrics: Sequence[str], seed_col: str = "seed"
) -> pd.DataFrame:
    """Per-seed rows → one row per (``by``…, metric) with the mean, a t-based 95 % interval
    over seeds kept inside the metric's range (:func:`value_range`; see
    :mod:`thesis_lib.statistics.intervals`) and the seed count. One seed gives no interval."""
    missing = [c for c in (*by, *metrics, seed_col) if c not in results.columns]
    if missing:
        raise KeyError(f"results lack columns {missing}; they have {list(results.columns)}")
    rows = []
    for key, group in results.groupby(list(by), sort=False):
        key = key if isinstance(key, tuple) else (key,)
        for metric in metrics:
            values = pd.to_numeric(group[metric], errors="coerce")
            m, lo, hi = intervals.mean_interval(values.to_numpy(), *value_range(metric))
            rows.append({**dict(zip(by, key, strict=True)), "metric": metric, "ours": m,
                         "ci95_low": lo, "ci95_high": hi,
                         # seeds behind the mean (a run with no value, e.g. never converged,
                         # is not counted)
                         "seeds": int(group.loc[values.notna(), seed_col].nunique())})
    return pd.DataFrame(rows)


def thesis_long(thesis: pd.DataFrame, id_cols: Sequence[str], metrics: Sequence[str]
                ) -> pd.DataFrame:
    """A wide thesis table → long (``id_cols``…, metric, thesis)."""
    return thesis.melt(id_vars=list(id_cols), value_vars=list(metrics), var_name="metric",
                       value_name="thesis")


def _outer_in_order(left: pd.DataFrame, right: pd.DataFrame, on: list[str], **kw
                    ) -> pd.DataFrame:
    """An outer merge that keeps the left table's row order (then right-only rows)."""
    left = left.assign(_l=np.arange(len(left)))
    right = right.assign(_r=np.arange(len(right)))
    merged = left.merge(right, on=on, how="outer", **kw)
    merged = merged.sort_values(["_l", "_r"], na_position="last", kind="stable")
    return merged.drop(columns=["_l", "_r"]).reset_index(drop=True)


def beside_thesis(ours: pd.DataFrame, thesis: pd.DataFrame, on: Sequence[str], budget: str,
                  *, budget_independent: bool = False,
                  other_basis: Mapping[tuple, str] | None = None) -> pd.DataFrame:
    """Join our summary with the thesis' numbers on ``on`` (which includes ``metric``).

    Rows present on one side only are kept (with NaN on the other) so that nothing the
    thesis reports silently disappears from our table. ``budget_independent`` marks a
    computation that gives the same result at every budget (no training, no sampling), so
    its smoke-budget rows are comparable. ``other_basis`` names the rows (a tuple of their
    ``on`` values) where the thesis' number is in another unit or on another basis, with
    why: those rows get no Δ, and the note says so.
    """
    merged = _outer_in_order(thesis, ours, list(on))
    merged["thesis"] = pd.to_numeric(merged["thesis"], errors="coerce")
    merged["delta"] = merged["ours"] - merged["thesis"]
    merged["budget"] = budget
    merged["note"] = SMOKE_NOTE if budget == "smoke" and not budget_independent else ""
    for key, why in (other_basis or {}).items():
        rows = np.logical_and.reduce([merged[c] == v for c, v in zip(on, key, strict=True)])
        if not rows.any():
            raise KeyError(f"other_basis names a row that is not in the table: {key}")
        merged.loc[rows, "delta"] = np.nan
        merged.loc[rows, "note"] = "; ".join(n for n in (merged.loc[rows, "note"].iloc[0],
                                                          f"no Δ: {why}") if n)
    cols = [*on, "thesis", "ours", "ci95_low", "ci95_high", "seeds", "budget", "delta", "note"]
    for c in cols:
        if c not in merged.columns:
            merged[c] = np.nan
    return merged[cols]


def grid(table: pd.DataFrame, row: str, columns: Mapping[str, str]) -> pd.DataFrame:
    """A :func:`beside_thesis` table (long) laid out as the thesis prints it: one row per
    value of ``row`` (in the table's order) and, for each metric of ``columns`` (metric →
    the heading the thesis gives it, e.g. ``{"mae_k1": "k = 1"}``), the thesis' value and
    our mean side by side, as ``"<heading> thesis"`` and ``"<heading> ours"``."""
    missing = [m for m in columns if m not in set(table["metric"])]
    if missing:
        raise KeyError(f"the table has no metric {missing}: it has "
                       f"{sorted(set(table['metric']))}; name those in `columns`")
    rows = list(dict.fromkeys(table[row]))
    by_cell = table.set_index([row, "metric"])
    out = pd.DataFrame({row: rows})
    for metric, heading in columns.items():
        for side in ("thesis", "ours"):
            out[f"{heading} {side}"] = by_cell[side].unstack("metric")[metric].reindex(
                rows).to_numpy(dtype=float)
    return out


def _fmt(x: float, digits: int) -> str:
    if pd.isna(x):
        return "—"
    if float(x).is_integer() and abs(x) < 1e15:
        return f"{x:.0f}"
    if 0 < abs(x) < 10.0 ** -(max(digits, 3) - 1):  # too few significant digits: magnitude
        return f"{x:.{max(digits - 1, 1)}e}"
    return f"{x:.{digits}f}"


def to_markdown(table: pd.DataFrame, digits: int = 3) -> str:
    """The notebook's view of a :func:`beside_thesis` table."""
    id_cols = [c for c in table.columns if c not in
               ("thesis", "ours", "ci95_low", "ci95_high", "seeds", "budget", "delta", "note")]
    header = [*id_cols, "thesis", "ours (mean)", "95% CI", "seeds", "budget", "Δ"]
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    for _, r in table.iterrows():
        ci = ("—" if pd.isna(r["ci95_low"])
              else f"[{_fmt(r['ci95_low'], digits)}, {_fmt(r['ci95_high'], digits)}]")
        seeds = "—" if pd.isna(r["seeds"]) else str(int(r["seeds"]))
        budget = f"{r['budget']} ⚠" if isinstance(r["note"], str) and r["note"] else r["budget"]
        cells = [*(str(r[c]) for c in id_cols), _fmt(r["thesis"], digits),
                 _fmt(r["ours"], digits), ci, seeds, budget, _fmt(r["delta"], digits)]
        lines.append("| " + " | ".join(cells) + " |")
    notes = [n for n in table["note"].dropna().unique() if n]
    if SMOKE_NOTE in notes:
        lines.append("\n⚠ smoke budget: these numbers only show that the pipeline runs; "
                     "they are not comparable with the thesis.")
    for n in notes:
        if n != SMOKE_NOTE:
            rows = table.loc[table["note"] == n, id_cols[0]].unique()
            lines.append(f"\n⚠ {n} ({', '.join(map(str, rows))}).")
    return "\n".join(lines)


def plain_markdown(table: pd.DataFrame, digits: int = 3) -> str:
    """Any other table as Markdown, floats rounded to ``digits`` decimals."""
    def cell(v) -> str:
        if isinstance(v, float):
            return _fmt(v, digits)
        return "" if v is None or (not isinstance(v, str) and pd.isna(v)) else str(v)

    header = "| " + " | ".join(map(str, table.columns)) + " |"
    sep = "|" + " --- |" * len(table.columns)
    body = ["| " + " | ".join(cell(v) for v in row) + " |"
            for row in table.itertuples(index=False)]
    return "\n".join([header, sep, *body])


def compare_text(ours: pd.DataFrame, thesis: pd.DataFrame, on: str, columns: Sequence[str]
                 ) -> pd.DataFrame:
    """Text tables (e.g. Table 4.1): ``<col> (thesis)`` beside ``<col> (ours)`` for every
    column, and ``agrees`` when all of them match. Rows on one side only are kept."""
    merged = _outer_in_order(thesis[[on, *columns]], ours, [on],
                             suffixes=(" (thesis)", " (ours)"))
    agree = pd.Series(True, index=merged.index)
    order = [on]
    for c in columns:
        agree &= merged[f"{c} (thesis)"] == merged[f"{c} (ours)"]
        order += [f"{c} (thesis)", f"{c} (ours)"]
    merged["agrees"] = agree
    rest = [c for c in merged.columns if c not in order and c != "agrees"]
    return merged[[*order, "agrees", *rest]]
