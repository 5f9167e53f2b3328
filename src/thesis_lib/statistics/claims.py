"""The thesis' claims, stated as checks on our own results.

A notebook writes each claim in its own words with the section it comes from and a
function that decides it from the notebook's results, e.g.::

    Claim("CGLSTM has the lowest MAE at every k", "§6.3.3",
          lambda: evidence.best(mae_per_seed, "CGLSTM", lower=True),
          kind="finding",
          gate=Gate("every model's validation loss has stopped improving",
                    lambda: converged, lambda: f"{n_still_falling} still falling"))

Every claim states its kind (``kind=`` is required):

- a **finding** (``kind="finding"``) says something about the world the thesis
  studies — a model is better, a cost is lower — and is what the workbook tests;
- a **consistency** check (``kind="consistency"``) says that our setup matches the thesis
  (a count, a mapping, a transcribed table). It is reported apart and never counted as the
  thesis holding up.

A check returns a bool (holds / fails) or an :class:`~thesis_lib.statistics.evidence.Outcome`,
which may also be *inconclusive* (the seeds do not separate what the claim compares).
:func:`evaluate` turns claims into verdicts. The verdict is *not comparable* when our
results cannot speak to the claim: below ``min_budget`` (the data are too small by design),
with ``comparable=False`` (e.g. a row trained on a stand-in dataset), or when the claim's
:class:`Gate` — the competence its comparison needs, measured on the run's own results — is
not met. What the check gave is still shown.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, field

from thesis_lib.foundation.params import BUDGETS
from thesis_lib.statistics.evidence import FAILS, HOLDS, INCONCLUSIVE, Outcome

NOT_COMPARABLE = "not comparable"
VERDICTS = (HOLDS, FAILS, INCONCLUSIVE, NOT_COMPARABLE)
FINDING, CONSISTENCY = "finding", "consistency"
KINDS = (FINDING, CONSISTENCY)

__all__ = ["CONSISTENCY", "FAILS", "FINDING", "HOLDS", "INCONCLUSIVE", "KINDS",
           "NOT_COMPARABLE", "VERDICTS", "Claim", "Gate", "Outcome", "Verdict", "evaluate",
           "to_markdown"]


@dataclass(frozen=True)
class Gate:
    """The competence a comparison needs before it means anything (e.g. "the best baseline
    lands in at least half of the test episodes"), measured on the run's own results."""

    text: str  # what is required, in words
    passed: Callable[[], bool]  # True when the run meets it
    shown: Callable[[], str]  # the numbers, e.g. "SAC lands 0 % < 50 %"


@dataclass(frozen=True)
class Claim:
    text: str  # the claim, in our words (with its tolerance where the thesis is approximate)
    source: str  # thesis section, e.g. "§7.3.2"
    check: Callable[[], bool | Outcome]  # our results' verdict on the claim
    min_budget: str = "full"  # least budget whose data can decide it at all
    detail: Callable[[], str] | None = None  # the numbers behind the verdict
    comparable: bool = True  # False when our data cannot speak to it (e.g. a stand-in set)
    #: "finding" or "consistency", always stated (keyword only)
    kind: str = field(kw_only=True)
    gate: Gate | None = None

    def __post_init__(self) -> None:
        if self.min_budget not in BUDGETS:
            raise ValueError(f"min_budget must be one of {BUDGETS}, not {self.min_budget!r}")
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, not {self.kind!r}")


@dataclass(frozen=True)
class Verdict:
    claim: str
    source: str
    budget: str
    verdict: str  # holds / fails / inconclusive / not comparable
    check_result: str | bool  # what the check gave on our results, whatever the gate
    detail: str
    kind: str = FINDING
    gate: str = ""  # the gate's requirement and numbers, where the claim has one
    why_not: str = ""  # with "not comparable": "budget", "data" or "gate"

    def as_dict(self) -> dict:
        return asdict(self)

    @property
    def outcome(self) -> str:
        """What the check gave: holds / fails / inconclusive."""
        if isinstance(self.check_result, bool):
            return HOLDS if self.check_result else FAILS
        return self.check_result


def _outcome(result: bool | Outcome) -> Outcome:
    if isinstance(result, Outcome):
        return result
    return Outcome(HOLDS if bool(result) else FAILS)


def evaluate(claims: Iterable[Claim], budget: str) -> list[Verdict]:
    """Decide every claim on our results at ``budget``."""
    if budget not in BUDGETS:
        raise ValueError(f"unknown budget {budget!r}; valid: {', '.join(BUDGETS)}")
    out = []
    for c in claims:
        outcome = _outcome(c.check())
        detail = "; ".join(d for d in (c.detail() if c.detail else "", outcome.detail) if d)
        gate_met, gate = True, ""
        if c.gate is not None:
            gate_met = bool(c.gate.passed())
            gate = f"{c.gate.text}: {'met' if gate_met else 'not met'} ({c.gate.shown()})"
        why_not = ("data" if not c.comparable else "gate" if not gate_met
                   else "budget" if BUDGETS.index(budget) < BUDGETS.index(c.min_budget)
                   else "")
        verdict = NOT_COMPARABLE if why_not else outcome.verdict
        out.append(Verdict(c.text, c.source, budget, verdict, outcome.verdict, detail,
                           c.kind, gate, why_not))
    return out


def _row(v: Verdict) -> str:
    shown = v.verdict
    if v.verdict == NOT_COMPARABLE:
        why = {"gate": ": gate not met", "data": ": other data"}.get(v.why_not,
                                                                    f" at {v.budget}")
        shown += f"{why} ({v.outcome} here)"
    gate = f" Gate: {v.gate}." if v.gate else ""
    return f"| {v.claim} | {v.source} | **{shown}** | {v.detail}{gate} |"


def to_markdown(verdicts: Iterable[Verdict]) -> str:
    """Markdown tables: the findings (claim | section | verdict | what our results show),
    then, apart, the consistency checks of our setup."""
    verdicts = list(verdicts)
    head = ["| claim | thesis | verdict | our result |", "| --- | --- | --- | --- |"]
    findings = [_row(v) for v in verdicts if v.kind == FINDING]
    checks = [_row(v) for v in verdicts if v.kind == CONSISTENCY]
    parts = ["\n".join(head + findings)] if findings else []
    if checks:
        parts.append("Consistency checks of our setup (not findings; they do not count as "
                     "the thesis holding up):\n\n" + "\n".join(head + checks))
    return "\n\n".join(parts)
