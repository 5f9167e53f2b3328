"""What the published runs found, from their committed results: the README's headline table
and the findings page's list of decided claims.

    python scripts/published_findings.py headline [results]   # README.md's block
    python scripts/published_findings.py decided [results]    # docs/findings.md's block

``headline`` prints one row per headline claim of the thesis (the ``headline_claims``
page's ``table.csv``) with its verdict at every published budget, the artefacts that test it
linked to their section of the report, and a tally of every finding's verdict per budget.
``decided`` prints every finding a published run decided (it holds or it fails, from each
artefact's ``claims.json``) with the result behind it. Links are relative to the page each
block lives on: the README at the repository root, the findings page in ``docs/``. Each page
pastes its block between ``<!-- findings:<block>:start -->`` and ``...:end -->``, and a test
keeps them equal to what this prints.
"""

from __future__ import annotations

import csv
import json
import re
import sys
from collections import Counter
from pathlib import Path

#: The published budgets, in the order their columns appear.
BUDGETS = ("small", "medium")
#: Where each block lives, relative to the repository root (its links start from there).
HOMES = {"headline": "", "decided": "../"}
DECIDED = ("holds", "fails")
#: The order verdicts are tallied in.
VERDICTS = ("holds", "fails", "inconclusive", "not comparable", "not run")


def _budgets(results: Path) -> list[str]:
    return [b for b in BUDGETS if (results / b / "manifest.json").is_file()]


def _report_order(budget_dir: Path) -> list[str]:
    """The artefacts in the order the run's report lists them."""
    return re.findall(r"^\| \[([a-z0-9_]+)\]\(#\1\) \|", (budget_dir / "README.md").read_text(),
                      flags=re.M)


def _section(results: Path, budget: str, artefact: str, root: str) -> str:
    """A link to ``artefact``'s section of the report it was decided in: ``budget``'s own, or
    ``small``'s where ``budget`` reused it (``medium (= small)``)."""
    b = budget if (results / budget / artefact).is_dir() else "small"
    return f"[{artefact}]({root}{results.name}/{b}/README.md#{artefact})"


def _cell(text: str) -> str:
    """``text`` as one Markdown table cell."""
    return " ".join(str(text).split()).replace("|", "\\|")


def _where(section: str) -> str:
    """A section number as the thesis writes it (``8.2`` -> ``§8.2``); ``abstract`` as is."""
    return f"§{section}" if section[:1].isdigit() else section


def _mark(verdict: str) -> str:
    return f"**{verdict}**" if verdict in DECIDED else verdict


def _findings(budget_dir: Path) -> list[tuple[str, dict]]:
    """Every finding (not a consistency check) of the run, as (artefact, claim)."""
    out = []
    for artefact in _report_order(budget_dir):
        f = budget_dir / artefact / "claims.json"
        if f.is_file():
            out += [(artefact, c) for c in json.loads(f.read_text()) if c["kind"] == "finding"]
    return out


def _tally(budget_dir: Path) -> str:
    counts = Counter(c["verdict"] for _, c in _findings(budget_dir))
    order = [v for v in VERDICTS if v in counts] + sorted(set(counts) - set(VERDICTS))
    return ", ".join(f"{counts[v]} {v}" for v in order) or "none"


def headline(results: Path, root: str = HOMES["headline"]) -> str:
    """The headline claims with their verdict at every published budget (README.md)."""
    results = Path(results)
    budgets = _budgets(results)
    tables = {b: list(csv.DictReader((results / b / "headline_claims" / "table.csv").open()))
              for b in budgets}
    first = tables[budgets[0]]
    for b in budgets[1:]:
        if [(r["claim"], r["where"]) for r in tables[b]] != [(r["claim"], r["where"])
                                                            for r in first]:
            raise ValueError(f"the {b} headline page lists other claims than {budgets[0]}'s")
    lines = [
        "| the thesis claims | where | tested by | " + " | ".join(
            f"[`{b}`]({root}{results.name}/{b}/headline_claims/table.md)" for b in budgets)
        + " |",
        "| --- | --- | --- |" + " --- |" * len(budgets),
    ]
    for i, row in enumerate(first):
        tested = re.findall(r"(?:^|; )([a-z0-9_]+): ", row["tested by"])
        links = ", ".join(_section(results, budgets[-1], a, root) for a in tested) or "—"
        lines.append(f"| {_cell(row['claim'])} | {_where(row['where'])} | {links} | "
                     + " | ".join(_mark(tables[b][i]["verdict"]) for b in budgets) + " |")
    lines += ["", "Every finding of the published runs, tested or not by a headline claim: "
              + "; ".join(f"`{b}`, {_tally(results / b)}" for b in budgets) + "."]
    return "\n".join(lines)


def decided(results: Path, root: str = HOMES["decided"]) -> str:
    """Every finding a published run decided, with the result behind it (docs/findings.md)."""
    results = Path(results)
    lines = ["| budget | artefact | the claim | verdict | our result |",
             "| --- | --- | --- | --- | --- |"]
    for b in _budgets(results):
        lines += [f"| `{b}` | {_section(results, b, a, root)} | {_cell(c['claim'])} | "
                  f"{_mark(c['verdict'])} | {_cell(c['detail'])} |"
                  for a, c in _findings(results / b) if c["verdict"] in DECIDED]
    return "\n".join(lines)


if __name__ == "__main__":
    blocks = {"headline": headline, "decided": decided}
    if len(sys.argv) not in (2, 3) or sys.argv[1] not in blocks:
        sys.exit("usage: python scripts/published_findings.py headline|decided [results]")
    folder = Path(sys.argv[2] if len(sys.argv) == 3 else "results")
    if not _budgets(folder):
        sys.exit(f"{folder} holds no published run (<budget>/manifest.json)")
    print(blocks[sys.argv[1]](folder))
