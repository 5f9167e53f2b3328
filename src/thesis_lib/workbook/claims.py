"""The thesis' qualitative claims, stated as checks on our own results.

A notebook writes each claim in its own words with the section it comes from and a
function that decides it from the notebook's results, e.g.::

    Claim("CGLSTM has the lowest MAE at every k", "§6.3.3",
          lambda: (mae.idxmin(axis=0) == "CGLSTM").all(), min_budget="small")

:func:`evaluate` turns claims into verdicts. Below ``min_budget`` our numbers cannot speak
to the claim, nor when ``comparable=False`` (e.g. a row trained on a stand-in dataset), so the
verdict is *not comparable*; what the check gave is still shown.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass

from thesis_lib.workbook.params import BUDGETS

HOLDS, FAILS, NOT_COMPARABLE = "holds", "fails", "not comparable"


@dataclass(frozen=True)
class Claim:
    text: str  # the claim, in our words
    source: str  # thesis section, e.g. "§7.3.2"
    check: Callable[[], bool]  # True when our results support the claim
    min_budget: str = "full"  # least budget at which our results can decide it
    detail: Callable[[], str] | None = None  # the numbers behind the verdict
    comparable: bool = True  # False when our data cannot speak to it (e.g. a stand-in set)

    def __post_init__(self) -> None:
        if self.min_budget not in BUDGETS:
            raise ValueError(f"min_budget must be one of {BUDGETS}, not {self.min_budget!r}")


@dataclass(frozen=True)
class Verdict:
    claim: str
    source: str
    budget: str
    verdict: str  # holds / fails / not comparable
    check_result: bool  # what the check gave on our results, whatever the budget
    detail: str

    def as_dict(self) -> dict:
        return asdict(self)


def evaluate(claims: Iterable[Claim], budget: str) -> list[Verdict]:
    """Decide every claim on our results at ``budget``."""
    if budget not in BUDGETS:
        raise ValueError(f"unknown budget {budget!r}; valid: {', '.join(BUDGETS)}")
    out = []
    for c in claims:
        result = bool(c.check())
        comparable = c.comparable and BUDGETS.index(budget) >= BUDGETS.index(c.min_budget)
        verdict = (HOLDS if result else FAILS) if comparable else NOT_COMPARABLE
        out.append(Verdict(c.text, c.source, budget, verdict, result,
                           c.detail() if c.detail else ""))
    return out


def to_markdown(verdicts: Iterable[Verdict]) -> str:
    """A Markdown table: claim | section | verdict | what our results show."""
    rows = ["| claim | thesis | verdict | our result |", "| --- | --- | --- | --- |"]
    for v in verdicts:
        shown = v.verdict
        if v.verdict == NOT_COMPARABLE:
            shown += f" at {v.budget} ({'holds' if v.check_result else 'fails'} here)"
        rows.append(f"| {v.claim} | {v.source} | **{shown}** | {v.detail} |")
    return "\n".join(rows)
