"""The thesis' headline claims on one page: each quantitative claim of the abstract, §1.2
and chapter 8, the artefact whose verdicts test it, and those verdicts, read from the output
folder of this run and from the published folders beside it (``results/<budget>``).

A :class:`Headline` names its row of ``data/thesis/prose_headline_claims.csv`` and the
claims that test it: ``(artefact, words)`` pairs, each matching the one verdict of that
artefact whose claim text contains ``words``. Its verdict combines theirs as
:func:`~thesis_lib.statistics.evidence.all_of` does (a failed part fails it, all holding
holds it), with *not comparable* when a part is, and *not run* when no folder has the
artefact's results. A claim no artefact tests says why. A row marked ``extension`` tests
the claim somewhere the thesis did not (our extension) and is shown apart.

Every folder read may hold a verdict of the same claim, at its own budget and commit (the
runner's ``manifest.json`` records each artefact's commit). A part shows the verdict of the
highest budget (the run's own folder first at a tie) and lists every other one, so a row
never hides a decided verdict: each row says the budget and the commit of what it shows. In
the run's own folder a claim the words do not name is an error; a published folder written
by an older commit may word its claims otherwise, and then has no verdict of this claim. At
``medium``, an artefact whose ``medium`` is its ``small``
(:attr:`~thesis_lib.experiments.artefact.Artefact.own_medium`) is read from the ``small``
folder beside it when the ``medium`` one lacks it, and labelled ``small``.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import pandas as pd

from thesis_lib.foundation.params import BUDGETS
from thesis_lib.foundation.paths import REPO_ROOT, published_dir
from thesis_lib.statistics.claims import CONSISTENCY, NOT_COMPARABLE, Claim
from thesis_lib.statistics.evidence import FAILS, HOLDS, INCONCLUSIVE
from thesis_lib.workbook import thesis
from thesis_lib.workbook.registry import REGISTRY

NOT_RUN, UNTESTED = "not run", "not tested"
#: The rows' ``scope``: the thesis' own claim, or our extension of it to another test.
THESIS, EXTENSION = "the thesis' claim", "our extension"
#: Where the runner publishes each budget's results (``results/<budget>``).
PUBLISHED = REPO_ROOT / "results"
DECIDED = (HOLDS, FAILS)


@dataclass(frozen=True)
class Headline:
    quantity: str  # a row of ``prose`` (data/thesis/<prose>.csv)
    tested_by: tuple[tuple[str, str], ...] = ()  # (artefact, words of its claim)
    untested: str = ""  # why no artefact tests it
    prose: str = "prose_headline_claims"
    on: str = ""  # where we test it, when not where the thesis measured it
    #: True when the row is our extension (another test than the thesis'), shown apart
    extension: bool = False


def _mae(figure: int) -> tuple[tuple[str, str], ...]:
    return tuple((a, w) for a in ("tables_6_4_6_5", "table_6_9")
                 for w in ("lowest MAE", f"CGLSTM's MAE is up to {figure} % lower"))


INFERENCE = (("tables_7_5_7_6", "inference per step costs at most about"),)
#: The abstract's wording: "in low-entropy situations"
LOW_ENTROPY_INFERENCE = (("tables_7_5_7_6", "low-entropy half of its own steps"),)
DREAMER_GAIN = "more average test return than DreamerV3 (GRU)"
HEADLINES: tuple[Headline, ...] = (
    Headline("abstract_cglstm_mae_reduction_up_to_pct", _mae(30)),
    Headline("contributions_cglstm_mae_reduction_up_to_pct", _mae(50)),
    Headline("conclusions_cglstm_mae_reduction_up_to_pct", _mae(5)),
    Headline("abstract_dreamer_cglstm_reward_gain_pct",
             (("tables_7_3_7_4", DREAMER_GAIN), ("tables_7_5_7_6", DREAMER_GAIN),
              ("sec_7_3_4", "CartPole-v1, DreamerV3 + CGLSTM collects about")),
             on="LunarLander and LiteSocNavGym (Tables 7.3/7.5), and CartPole-v1 (§7.3.4's "
                "cell swap)"),
    Headline("abstract_adaptive_high_entropy_success_gain_pct",
             (("tables_7_5_7_6", "high-entropy half"),)),
    Headline("abstract_adaptive_high_entropy_success_gain_pct",
             (("tables_7_3_7_4", "high-entropy half"),), on="LunarLander, noisy test",
             extension=True),
    Headline("contributions_adaptive_high_entropy_success_gain_pct",
             (("tables_7_5_7_6", "high-entropy half"),)),
    Headline("conclusions_adaptive_high_entropy_success_gain_pct",
             (("tables_7_5_7_6", "high-entropy half"),)),
    Headline("conclusions_adaptive_success_gain_pct",
             (("tables_7_5_7_6", "reaches the goal more often than SAC"),)),
    Headline("abstract_adaptive_inference_increase_pct", LOW_ENTROPY_INFERENCE),
    Headline("conclusions_adaptive_inference_increase_pct", INFERENCE),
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


def folder(budget: str) -> Path:
    """Where this budget's results are read from: the batch's output folder when the runner
    executes the page, else ``figures/<budget>/``
    (:func:`thesis_lib.foundation.paths.published_dir`)."""
    return published_dir(budget)


def published_folders(root: Path = PUBLISHED) -> tuple[Path, ...]:
    """The published budgets' folders under ``root`` (``results/small``, ``results/medium``
    ...), lowest budget first."""
    return tuple(root / b for b in BUDGETS if (root / b).is_dir())


def shown_folder(path: Path) -> str:
    """A folder as the page prints it: relative to the repository, else its last two parts
    (never an absolute path of the machine)."""
    path = Path(path).resolve()
    try:
        return str(path.relative_to(REPO_ROOT.resolve()))
    except ValueError:
        return f"…/{path.parent.name}/{path.name}"


def read_from(budget_dir: Path, published: Sequence[Path] | None = None) -> str:
    """Which folders the page reads, in words and without absolute paths."""
    others = [shown_folder(f) for f in (published_folders() if published is None
                                        else published)
              if Path(f).resolve() != Path(budget_dir).resolve()]
    return (f"results read from this run's folder {shown_folder(budget_dir)}"
            + (f" and the published {', '.join(others)}" if others else ""))


def _claims_file(budget_dir: Path, artefact: str) -> Path:
    f = Path(budget_dir) / artefact / "claims.json"
    if not f.exists() and Path(budget_dir).name == "medium" and \
            not REGISTRY.get(artefact).own_medium:
        return Path(budget_dir).parent / "small" / artefact / "claims.json"
    return f


@dataclass(frozen=True)
class Found:
    """One folder's verdict of a claim: its budget, the commit that ran it, where."""

    claim: str
    verdict: str
    budget: str
    commit: str
    where: str  # the folder, as :func:`shown_folder` prints it
    path: Path  # the claims file

    @property
    def rank(self) -> int:
        return BUDGETS.index(self.budget) if self.budget in BUDGETS else -1

    def shown(self) -> str:
        verdict = f"**{self.verdict}**" if self.verdict in DECIDED else self.verdict
        return f"{self.budget} ({self.commit}): {verdict}"


def _commit(budget_dir: Path, artefact: str) -> str:
    """The commit that ran ``artefact`` in ``budget_dir``, from the runner's manifest: its
    first 7 digits, "+ local changes" when the tree differed; "commit unknown" without a
    record."""
    f = budget_dir / "manifest.json"
    try:
        rec = json.loads(f.read_text())["runs"][artefact]
    except (OSError, ValueError, KeyError, TypeError):
        return "commit unknown"
    commit = rec.get("git_commit") or ""
    return (commit[:7] or "commit unknown") + (" + local changes" if rec.get("git_dirty")
                                              else "")


def find(budget_dir: Path, artefact: str, words: str, *, own: bool = False) -> Found | None:
    """The verdict of ``artefact``'s claim containing ``words`` in ``budget_dir``: None when
    the artefact has no results there, or (a published folder, not ``own``) no claim with
    those words. Several claims with the words, or none in the run's ``own`` folder, are a
    KeyError: the words must name exactly one."""
    f = _claims_file(budget_dir, artefact)
    if not f.exists():
        return None
    hits = [v for v in json.loads(f.read_text()) if words in v["claim"]]
    if len(hits) > 1 or (own and not hits):
        raise KeyError(f"{len(hits)} claims of {artefact} in {shown_folder(f.parent.parent)} "
                       f"contain {words!r}; make the words name exactly one")
    if not hits:
        return None
    v, where = hits[0], f.parent.parent
    return Found(v["claim"], v["verdict"], v.get("budget") or where.name,
                 _commit(where, artefact), shown_folder(where), f)


def found_everywhere(folders: Sequence[Path], artefact: str, words: str) -> list[Found]:
    """Every folder's verdict of the claim (the first folder is the run's own), highest
    budget first (the earlier folder first at a tie), each claims file once."""
    out, seen = [], set()
    for i, d in enumerate(folders):
        hit = find(Path(d), artefact, words, own=i == 0)
        if hit is not None and hit.path.resolve() not in seen:
            seen.add(hit.path.resolve())
            out.append((-hit.rank, i, hit))
    return [h for *_, h in sorted(out, key=lambda t: t[:2])]


def _combine(parts: list[str]) -> str:
    if NOT_RUN in parts:
        return NOT_RUN
    if FAILS in parts:
        return FAILS
    if NOT_COMPARABLE in parts:
        return NOT_COMPARABLE
    return HOLDS if set(parts) == {HOLDS} else INCONCLUSIVE


def _unique(values: list[str]) -> str:
    return ", ".join(dict.fromkeys(values)) or "—"


def table(budget_dir: Path, headlines: tuple[Headline, ...] = HEADLINES,
          published: Sequence[Path] | None = None) -> pd.DataFrame:
    """One row per headline claim: the thesis' words and number, whether it is the
    thesis' claim or our extension (``scope``), the claims that test it with their verdicts,
    the combined verdict, the budget and commit it comes from, and the verdicts of the same
    claims in the other folders (``other budgets``). ``budget_dir``: this run's folder;
    ``published``: the published folders beside it (default :func:`published_folders`)."""
    folders = [Path(budget_dir), *(published_folders() if published is None else published)]
    rows = []
    for h in headlines:
        said = thesis.load(h.prose).set_index("quantity").loc[h.quantity]
        parts, shown, budgets, commits, others = [], [], [], [], []
        for artefact, words in h.tested_by:
            found = found_everywhere(folders, artefact, words)
            if not found:
                parts.append(NOT_RUN)
                shown.append(f"{artefact}: not run")
                continue
            top = found[0]
            parts.append(top.verdict)
            shown.append(f"{artefact}: {top.claim} → **{top.verdict}**")
            budgets.append(top.budget)
            commits.append(top.commit)
            others += [f"{artefact} ({words}) at {f.shown()}" for f in found[1:]]
        claim = said["note"] + (f" (tested here on {h.on})" if h.on else "")
        rows.append({"claim": claim, "thesis": f"{said['value']:g} {said['unit']}",
                     "where": said["section"], "scope": EXTENSION if h.extension else THESIS,
                     "tested by": "; ".join(shown) or h.untested,
                     "verdict": _combine(parts) if parts else UNTESTED,
                     "budget": _unique(budgets), "commit": _unique(commits),
                     "other budgets": "; ".join(others) or "—"})
    return pd.DataFrame(rows)


# ----- the page's own claims (its notebook's verdict cell) ------------------------------
#: §8.2's figures, as transcribed: the return gain over SAC on LunarLander, the success
#: gain in SocNavGym, the extra inference time over the fixed horizon in SocNavGym.
RETURN_GAIN = "conclusions_adaptive_return_gain_vs_sac_pct"
SUCCESS_GAIN = "conclusions_adaptive_success_gain_pct"
INFERENCE_INCREASE = "conclusions_adaptive_inference_increase_pct"
#: How far a stated figure may sit from what its table gives (rounding), in points.
FOLLOWS_POINTS = 0.5


def _row(table: pd.DataFrame, words: str) -> str:
    return next(m for m in table["model"] if words in m)


def return_gain_pct(table_7_3: pd.DataFrame) -> float:
    """The adaptive-horizon agent's average return above SAC's in Table 7.3 (rows
    ``model``, column ``avg_return``), in %."""
    ret = table_7_3.set_index("model")["avg_return"]
    return float(100 * (ret[_row(table_7_3, "Adaptive")] / ret["SAC"] - 1))


def success_gain_points(table_7_5: pd.DataFrame) -> float:
    """The adaptive horizon's success rate above the fixed horizon's in Table 7.5 (column
    ``success_rate_pct``), in percentage points."""
    rate = table_7_5.set_index("model")["success_rate_pct"]
    return float(rate[_row(table_7_5, "Adaptive")] - rate[_row(table_7_5, "Fixed")])


def inference_increase_pct(table_7_6: pd.DataFrame) -> float:
    """The adaptive horizon's inference time per step over the fixed horizon's in Table 7.6
    (column ``avg_inference_time_ms``), in % (negative: less)."""
    ms = table_7_6.set_index("model")["avg_inference_time_ms"]
    return float(100 * (ms[_row(table_7_6, "Adaptive")] / ms[_row(table_7_6, "Fixed")] - 1))


def _follows(computed: float, said_pct: float, tolerance_points: float) -> bool:
    return abs(computed - said_pct) < tolerance_points


def return_gain_follows_table(table_7_3: pd.DataFrame, said_pct: float,
                              tolerance_points: float = FOLLOWS_POINTS) -> bool:
    """Whether §8.2's return gain over SAC (``said_pct``) is what Table 7.3 gives, within
    ``tolerance_points`` percentage points: a check of the thesis' own numbers."""
    return _follows(return_gain_pct(table_7_3), said_pct, tolerance_points)


def success_gain_follows_table(table_7_5: pd.DataFrame, said_pct: float,
                               tolerance_points: float = FOLLOWS_POINTS) -> bool:
    """Whether §8.2's success gain in SocNavGym (``said_pct``) is what Table 7.5 gives over
    the fixed horizon (:func:`success_gain_points`), within ``tolerance_points``."""
    return _follows(success_gain_points(table_7_5), said_pct, tolerance_points)


def inference_increase_follows_table(table_7_6: pd.DataFrame, said_pct: float,
                                     tolerance_points: float = FOLLOWS_POINTS) -> bool:
    """Whether §8.2's extra inference time over the fixed horizon (``said_pct``) is what
    Table 7.6 gives (:func:`inference_increase_pct`), within ``tolerance_points``."""
    return _follows(inference_increase_pct(table_7_6), said_pct, tolerance_points)


def every_headline_has_a_row(said: pd.Series) -> bool:
    """Every transcribed headline number has a row in
    :data:`HEADLINES`; exact."""
    return set(said.index) <= {h.quantity for h in HEADLINES}


def headline_claims(rows: pd.DataFrame, said: pd.Series, tables: Mapping[str, pd.DataFrame]
                    ) -> list[Claim]:
    """The headline page's own claims: every headline number has a row (*rows*), and each of
    §8.2's figures is what the thesis' own table gives within half a point: the return gain
    (Table 7.3), the success gain (Table 7.5, over the fixed horizon) and the extra
    inference time (Table 7.6). ``tables``: ``table_7_3``, ``table_7_5``, ``table_7_6``."""
    t73, t75, t76 = (tables[t] for t in ("table_7_3", "table_7_5", "table_7_6"))
    gain, points, extra = return_gain_pct(t73), success_gain_points(t75), \
        inference_increase_pct(t76)
    rate = t75.set_index("model")["success_rate_pct"]
    half = f"±{FOLLOWS_POINTS:g} percentage points"
    return [
        Claim("Every quantitative headline claim of the abstract, §1.2 and chapter 8 has a row "
              "here", "abstract, §1.2, §8", partial(every_headline_has_a_row, said),
              min_budget="smoke", kind=CONSISTENCY,
              detail=lambda: f"{len(rows)} rows for {len(said)} claims of the abstract, §1.2 "
                             "and §8, and §7.1.1's wasted compute", tolerance="exact"),
        Claim(f"§8.2's {said[RETURN_GAIN]:g} % return gain over SAC on LunarLander follows from "
              "Table 7.3 (within half a point)", "§8.2, Table 7.3",
              partial(return_gain_follows_table, t73, said[RETURN_GAIN]),
              min_budget="smoke", detail=lambda: f"Table 7.3 gives {gain:.1f} %",
              kind=CONSISTENCY, tolerance=half),
        Claim(f"§8.2's {said[SUCCESS_GAIN]:g} % higher success rate in SocNavGym follows from "
              "Table 7.5 (adaptive over fixed horizon, within half a point)", "§8.2, Table 7.5",
              partial(success_gain_follows_table, t75, said[SUCCESS_GAIN]),
              min_budget="smoke", kind=CONSISTENCY, tolerance=half,
              detail=lambda: f"Table 7.5 gives {points:+.1f} points over the fixed horizon "
                             f"({points / rate[_row(t75, 'Fixed')]:+.1%} relative; over "
                             f"SAC {rate[_row(t75, 'Adaptive')] - rate['SAC']:+.1f} points)"),
        Claim(f"§8.2's {said[INFERENCE_INCREASE]:g} % more inference time than the fixed "
              "horizon in SocNavGym follows from Table 7.6 (within half a point)",
              "§8.2, Table 7.6",
              partial(inference_increase_follows_table, t76, said[INFERENCE_INCREASE]),
              min_budget="smoke", kind=CONSISTENCY, tolerance=half,
              detail=lambda: f"Table 7.6 gives {extra:+.1f} % (less time, not more)"
              if extra < 0 else f"Table 7.6 gives {extra:+.1f} %"),
    ]
