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
with ``comparable=False`` (e.g. a row trained on a stand-in dataset), with ``not_run=``
naming the models the claim compares that did not run (e.g.
``not_run=("DreamerV3 (GRU)",)``; an empty tuple changes nothing), or when the claim's
:class:`Gate` — the competence its comparison needs, measured on the run's own results — is
not met. What the check gave is still shown. :data:`VERDICT_GUIDE` says all this in a
reader's words; the report and the site print it once per page.

A study's claims are built by its findings module (``thesis_lib.workbook.findings``), each
with a named check, so its notebook's verdict cell is short::

    claims = sequence_findings.table_6_7_claims(results, counts, speed, datasets)
    display(Markdown(claims_markdown(claims)))  # a check's code: show_source(claims[1])
    Markdown(run.check_claims(claims))

:func:`claims_table` (and :func:`claims_markdown`) lists what each claim tests: its check
function, the tolerance the check allows, the least budget it is decided at and its gate.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

from thesis_lib.foundation.params import BUDGETS
from thesis_lib.statistics.evidence import FAILS, HOLDS, INCONCLUSIVE, Outcome

if TYPE_CHECKING:
    import pandas as pd

NOT_COMPARABLE = "not comparable"
VERDICTS = (HOLDS, FAILS, INCONCLUSIVE, NOT_COMPARABLE)
FINDING, CONSISTENCY = "finding", "consistency"
KINDS = (FINDING, CONSISTENCY)

#: Why a verdict is *not comparable* (:attr:`Verdict.why_not`), checked in this order.
NOT_RUN, OTHER_DATA, GATE, BUDGET = "not run", "data", "gate", "budget"
WHY_NOT = (NOT_RUN, OTHER_DATA, GATE, BUDGET)

#: What the verdicts and a gate mean, for a reader (Markdown; printed once per page by the
#: report and the site, above the first claims table).
VERDICT_GUIDE = (
    "**How to read the verdicts.** Each claim of the thesis is checked on our own results:\n\n"
    "- **holds**: our results agree with the claim within its stated tolerance (a "
    "difference separated from the seeds' noise, an interval inside the band);\n"
    "- **fails**: they contradict it (separated the other way, or outside the band);\n"
    "- **inconclusive**: the seeds do not separate what the claim compares, so our results "
    "neither support nor contradict it;\n"
    "- **not comparable**: our results cannot speak to the claim, and the row says why: "
    "*not run* (a model the claim compares did not run; named), *other data* (e.g. a "
    "stand-in dataset), *gate not met* (see below) or *at* a budget below the least budget "
    "that can decide it. What the check alone gave follows in brackets (\"holds here\"); "
    "it does not count as a verdict.\n\n"
    "A **gate** is the competence a comparison needs before it means anything (e.g. \"plain "
    "SAC lands in at least half the test episodes\"), measured on the same results the "
    "claim reads; when it is not met, the claim is not comparable. A gate's requirement and "
    "numbers are shown beside its claim, or once under the table when several claims share "
    "it. **Consistency checks** test our set-up (a count, a mapping) and never count as the "
    "thesis holding up.")

__all__ = ["BUDGET", "CONSISTENCY", "FAILS", "FINDING", "GATE", "HOLDS", "INCONCLUSIVE",
           "KINDS", "NOT_COMPARABLE", "NOT_RUN", "OTHER_DATA", "VERDICTS", "VERDICT_GUIDE",
           "WHY_NOT", "Claim", "Gate", "Outcome", "Verdict", "check_function", "check_name",
           "claims_markdown", "claims_table", "evaluate", "to_markdown", "why_not_comparable"]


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
    #: what the check allows, in words (e.g. "95 % interval within ±10 points"); shown by
    #: :func:`claims_table`, never part of the verdict
    tolerance: str = field(default="", kw_only=True)
    #: the models (or runs) this claim compares that did not run, by name; any makes the
    #: claim *not comparable: not run*, whatever ``comparable`` says
    not_run: tuple[str, ...] = field(default=(), kw_only=True)

    def __post_init__(self) -> None:
        if isinstance(self.not_run, str):
            raise TypeError("not_run is a tuple of names, not one string: "
                            f"not_run=({self.not_run!r},)")
        object.__setattr__(self, "not_run", tuple(self.not_run))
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
    why_not: str = ""  # with "not comparable": one of WHY_NOT ("not run", "data", ...)
    not_run: tuple[str, ...] | list[str] = ()  # with why_not "not run": which models

    def __post_init__(self) -> None:
        object.__setattr__(self, "not_run", tuple(self.not_run))  # a list from claims.json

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
        why_not = (NOT_RUN if c.not_run else OTHER_DATA if not c.comparable
                   else GATE if not gate_met
                   else BUDGET if BUDGETS.index(budget) < BUDGETS.index(c.min_budget)
                   else "")
        verdict = NOT_COMPARABLE if why_not else outcome.verdict
        out.append(Verdict(c.text, c.source, budget, verdict, outcome.verdict, detail,
                           c.kind, gate, why_not, c.not_run))
    return out


def why_not_comparable(v: Verdict) -> str:
    """Why ``v`` is not comparable, in a reader's words ("" when it is comparable):
    "not run: DreamerV3 (GRU)", "other data", "gate not met" or "at smoke"."""
    if v.verdict != NOT_COMPARABLE:
        return ""
    if v.why_not == NOT_RUN:
        return f"not run: {', '.join(v.not_run)}" if v.not_run else "not run"
    return {OTHER_DATA: "other data", GATE: "gate not met"}.get(v.why_not,
                                                                 f"at {v.budget}")


def _row(v: Verdict, gate: str) -> str:
    shown = v.verdict
    if v.verdict == NOT_COMPARABLE:
        why = why_not_comparable(v)
        shown += f"{'' if why.startswith('at ') else ':'} {why} ({v.outcome} here)"
    return f"| {v.claim} | {v.source} | **{shown}** | {v.detail}{gate} |"


def _table(verdicts: list[Verdict]) -> str:
    """One table; a gate that several of its rows share is shown once, under it (the
    rows name it: "Gate (below)", or "Gate A (below)" when several gates are shared), a
    gate of one row in that row."""
    head = ["| claim | thesis | verdict | our result |", "| --- | --- | --- | --- |"]
    gates = [v.gate for v in verdicts]
    shared = list(dict.fromkeys(g for g in gates if g and gates.count(g) > 1))
    every = len(shared) == 1 and all(g == shared[0] for g in gates)
    names = {g: "" if len(shared) == 1 else f" {chr(ord('A') + i)}"
             for i, g in enumerate(shared)}
    rows = [_row(v, "" if not v.gate or every
                 else f" Gate{names[v.gate]} (below)." if v.gate in names
                 else f" Gate: {v.gate}.") for v in verdicts]
    notes = [f"**Gate{names[g]}** (of {'every claim above' if every else 'the claims naming it'}"
             f"): {g}." for g in shared]
    return "\n".join(head + rows) + ("\n\n" + "\n\n".join(notes) if notes else "")


def to_markdown(verdicts: Iterable[Verdict]) -> str:
    """Markdown tables: the findings (claim | section | verdict | what our results show),
    then, apart, the consistency checks of our setup. A gate several rows of a table share
    is printed once, under that table; :data:`VERDICT_GUIDE` explains the words."""
    verdicts = list(verdicts)
    findings = [v for v in verdicts if v.kind == FINDING]
    checks = [v for v in verdicts if v.kind == CONSISTENCY]
    parts = [_table(findings)] if findings else []
    if checks:
        parts.append("Consistency checks of our setup (not findings; they do not count as "
                     "the thesis holding up):\n\n" + _table(checks))
    return "\n\n".join(parts)


def check_function(check: Callable[..., Any]) -> Callable[..., Any]:
    """The function a claim's check calls: ``check`` itself, or, for a
    :func:`functools.partial` (how a findings module binds a check to its results), the
    function it wraps (nested partials unwrapped)."""
    while isinstance(check, functools.partial):
        check = check.func
    return check


def check_name(check: Callable[..., Any]) -> str:
    """A check's name as a reader finds it: ``<module>.<function>``, the module's last
    dotted part (e.g. ``ch6_sequence_tasks.practically_equal_accuracy``); a lambda reads
    ``<lambda>``."""
    fn = check_function(check)
    qualname = getattr(fn, "__qualname__", None) or getattr(fn, "__name__", repr(fn))
    if "<lambda>" in qualname:
        return "<lambda>"
    module = (getattr(fn, "__module__", None) or "").rpartition(".")[2]
    return f"{module}.{qualname}" if module else qualname


def claims_table(claims: Iterable[Claim]) -> pd.DataFrame:
    """What each claim tests, one row per claim in order (``#`` is its index, so
    ``show_source(claims[i])`` shows its check): the claim, the thesis' section, the kind,
    the check function, the tolerance it allows, the least budget that decides it, whether
    our data can speak to it (``comparable``: False too when a model it compares did not
    run), the gate's requirement and the models that did not run (``not_run``, joined)."""
    import pandas as pd

    return pd.DataFrame([
        {"#": i, "claim": c.text, "thesis": c.source, "kind": c.kind,
         "check": check_name(c.check), "tolerance": c.tolerance or "—",
         "min_budget": c.min_budget, "comparable": c.comparable and not c.not_run,
         "gate": c.gate.text if c.gate is not None else "—", "not_run": ", ".join(c.not_run)}
        for i, c in enumerate(claims)],
        columns=["#", "claim", "thesis", "kind", "check", "tolerance", "min_budget",
                 "comparable", "gate", "not_run"])


def _cell(value: object) -> str:
    return str(value).replace("|", "\\|").replace("\n", " ")


def claims_markdown(claims: Iterable[Claim]) -> str:
    """:func:`claims_table` as a Markdown table, the check names in code font, the least
    budget as "decided from" and ``comparable`` as "our data" (shown only when some claim
    is not comparable: "other data", or "not run: <models>")."""
    table = claims_table(claims)
    if table["comparable"].all():
        table = table.drop(columns="comparable")
    else:
        table["comparable"] = [
            "comparable" if ok else f"not run: {missing}" if missing else "other data"
            for ok, missing in zip(table["comparable"], table["not_run"], strict=True)]
    table = table.drop(columns="not_run")
    table["check"] = "`" + table["check"] + "`"
    table = table.rename(columns={"min_budget": "decided from", "comparable": "our data"})
    head = "| " + " | ".join(table.columns) + " |"
    rule = "| " + " | ".join("---" for _ in table.columns) + " |"
    rows = ["| " + " | ".join(_cell(v) for v in row) + " |"
            for row in table.itertuples(index=False)]
    return "\n".join([head, rule, *rows])
