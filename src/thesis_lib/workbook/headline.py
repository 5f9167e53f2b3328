"""The thesis' headline claims on one page: each quantitative claim of the abstract, §1.2
and chapter 8, the artefact whose verdicts test it, and those verdicts, read from the same
output folder (the ``headline_claims`` notebook runs after the artefacts it reads).

A :class:`Headline` names its row of ``data/thesis/prose_headline_claims.csv`` and the
claims that test it: ``(artefact, words)`` pairs, each matching the one verdict of that
artefact whose claim text contains ``words``. Its verdict combines theirs as
:func:`~thesis_lib.statistics.evidence.all_of` does (a failed part fails it, all holding
holds it), with *not comparable* when a part is, and *not run* when an artefact has no
results in the folder. A claim no artefact tests says why. At ``medium``, an artefact whose
``medium`` is its ``small`` (:attr:`~thesis_lib.experiments.artefact.Artefact.own_medium`)
is read from the ``small`` folder beside it when the ``medium`` one lacks it: the same
settings, the same results.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import pandas as pd

from thesis_lib.foundation.paths import published_dir
from thesis_lib.statistics.claims import NOT_COMPARABLE, Claim
from thesis_lib.statistics.evidence import FAILS, HOLDS, INCONCLUSIVE
from thesis_lib.workbook import thesis
from thesis_lib.workbook.registry import REGISTRY

NOT_RUN, UNTESTED = "not run", "not tested"


@dataclass(frozen=True)
class Headline:
    quantity: str  # a row of ``prose`` (data/thesis/<prose>.csv)
    tested_by: tuple[tuple[str, str], ...] = ()  # (artefact, words of its claim)
    untested: str = ""  # why no artefact tests it
    prose: str = "prose_headline_claims"
    on: str = ""  # where we test it, when not where the thesis measured it


HEADLINES: tuple[Headline, ...] = (
    Headline("abstract_cglstm_mae_reduction_up_to_pct",
             (("tables_6_4_6_5", "lowest MAE"), ("table_6_9", "lowest MAE"))),
    Headline("contributions_cglstm_mae_reduction_up_to_pct",
             (("tables_6_4_6_5", "lowest MAE"), ("table_6_9", "lowest MAE"))),
    Headline("conclusions_cglstm_mae_reduction_up_to_pct",
             (("tables_6_4_6_5", "lowest MAE"), ("table_6_9", "lowest MAE"))),
    Headline("abstract_dreamer_cglstm_reward_gain_pct",
             (("sec_7_3_4", "more test reward"),)),
    Headline("abstract_adaptive_high_entropy_success_gain_pct",
             (("tables_7_5_7_6", "high-entropy half"),)),
    Headline("abstract_adaptive_high_entropy_success_gain_pct",
             (("tables_7_3_7_4", "high-entropy half"),), on="LunarLander, noisy test"),
    Headline("contributions_adaptive_high_entropy_success_gain_pct",
             (("tables_7_5_7_6", "high-entropy half"),)),
    Headline("conclusions_adaptive_high_entropy_success_gain_pct",
             (("tables_7_5_7_6", "high-entropy half"),)),
    Headline("conclusions_adaptive_success_gain_pct",
             (("tables_7_5_7_6", "reaches the goal more often than SAC"),)),
    Headline("abstract_adaptive_inference_increase_pct",
             (("tables_7_5_7_6", "inference per step costs about"),)),
    Headline("conclusions_adaptive_inference_increase_pct",
             (("tables_7_5_7_6", "inference per step costs about"),)),
    Headline("conclusions_adaptive_return_gain_vs_sac_pct",
             (("tables_7_3_7_4", "beats plain SAC"),)),
    Headline("fixed_horizon_wasted_compute_pct", prose="prose_horizon_motivation",
             untested="§7.1.1's motivating test (a fixed horizon of 8 in a simple scene) is "
                      "not described well enough to rerun; Figs 7.7/7.8 compare the "
                      "predictor's cost of adaptive and fixed horizons instead"),
    Headline("conclusions_fixed_horizon_overhead_steps",
             untested="no artefact runs a fixed horizon of 12; the workbook's fixed horizon "
                      "is §7.4.1's 8"),
)


def return_gain_pct(table_7_3: pd.DataFrame) -> float:
    """The adaptive-horizon agent's average return above SAC's in Table 7.3 (rows
    ``model``, column ``avg_return``), in %."""
    ret = table_7_3.set_index("model")["avg_return"]
    adaptive = next(m for m in ret.index if "Adaptive" in m)
    return float(100 * (ret[adaptive] / ret["SAC"] - 1))


def return_gain_follows_table(table_7_3: pd.DataFrame, said_pct: float,
                              tolerance_points: float = 0.5) -> bool:
    """Whether §8.2's return gain over SAC (``said_pct``) is what Table 7.3 gives, within
    ``tolerance_points`` percentage points: a check of the thesis' own numbers."""
    return abs(return_gain_pct(table_7_3) - said_pct) < tolerance_points


def folder(budget: str) -> Path:
    """Where this budget's results are read from: the batch's output folder when the runner
    executes the page, else ``figures/<budget>/``
    (:func:`thesis_lib.foundation.paths.published_dir`)."""
    return published_dir(budget)


def _claims_file(budget_dir: Path, artefact: str) -> Path:
    f = Path(budget_dir) / artefact / "claims.json"
    if not f.exists() and Path(budget_dir).name == "medium" and \
            not REGISTRY.get(artefact).own_medium:
        return Path(budget_dir).parent / "small" / artefact / "claims.json"
    return f


def _verdicts(budget_dir: Path, artefact: str) -> list[dict] | None:
    f = _claims_file(budget_dir, artefact)
    return json.loads(f.read_text()) if f.exists() else None


def _combine(parts: list[str]) -> str:
    if NOT_RUN in parts:
        return NOT_RUN
    if FAILS in parts:
        return FAILS
    if NOT_COMPARABLE in parts:
        return NOT_COMPARABLE
    return HOLDS if set(parts) == {HOLDS} else INCONCLUSIVE


def table(budget_dir: Path, headlines: tuple[Headline, ...] = HEADLINES) -> pd.DataFrame:
    """One row per headline claim: the thesis' words and number, the artefacts and claims
    that test it with their verdicts, and the combined verdict."""
    rows = []
    for h in headlines:
        said = thesis.load(h.prose).set_index("quantity").loc[h.quantity]
        parts, shown = [], []
        for artefact, words in h.tested_by:
            verdicts = _verdicts(budget_dir, artefact)
            if verdicts is None:
                parts.append(NOT_RUN)
                shown.append(f"{artefact}: not run")
                continue
            hits = [v for v in verdicts if words in v["claim"]]
            if len(hits) != 1:
                raise KeyError(f"{h.quantity}: {len(hits)} claims of {artefact} contain "
                               f"{words!r}; make the words name exactly one")
            parts.append(hits[0]["verdict"])
            shown.append(f"{artefact}: {hits[0]['claim']} → **{hits[0]['verdict']}**")
        claim = said["note"] + (f" (tested here on {h.on})" if h.on else "")
        rows.append({"claim": claim, "thesis": f"{said['value']:g} {said['unit']}",
                     "where": said["section"],
                     "tested by": "; ".join(shown) or h.untested,
                     "verdict": _combine(parts) if parts else UNTESTED})
    return pd.DataFrame(rows)


# ----- the page's own claims (its notebook's verdict cell) ------------------------------
#: §8.2's return gain of the adaptive agent over SAC on LunarLander, as transcribed.
RETURN_GAIN = "conclusions_adaptive_return_gain_vs_sac_pct"


def every_headline_has_a_row(said: pd.Series) -> bool:
    """Every transcribed headline number has a row in
    :data:`HEADLINES`; exact."""
    return set(said.index) <= {h.quantity for h in HEADLINES}


def headline_claims(rows: pd.DataFrame, said: pd.Series, table_7_3: pd.DataFrame
                    ) -> list[Claim]:
    """The headline page's own claims: every headline number has a row (*rows*), and §8.2's
    return gain follows from the thesis' *table_7_3* within half a point
    (:func:`return_gain_follows_table`)."""
    table_gain = return_gain_pct(table_7_3)
    return [
        Claim("Every quantitative headline claim of the abstract, §1.2 and chapter 8 has a row "
              "here", "abstract, §1.2, §8", partial(every_headline_has_a_row, said),
              min_budget="smoke", kind="consistency",
              detail=lambda: f"{len(rows)} rows for {len(said)} claims of the abstract, §1.2 "
                             "and §8, and §7.1.1's wasted compute", tolerance="exact"),
        Claim(f"§8.2's {said[RETURN_GAIN]:g} % return gain over SAC on LunarLander follows from "
              "Table 7.3 (within half a point)", "§8.2, Table 7.3",
              partial(return_gain_follows_table, table_7_3, said[RETURN_GAIN]),
              min_budget="smoke", detail=lambda: f"Table 7.3 gives {table_gain:.1f} %",
              kind="finding", tolerance="±0.5 percentage points"),
    ]
