"""A finding's verdict must be able to go either way: every function that a finding
``Claim`` binds as its check was seen, over this test session, returning at least two
different verdicts (holds, fails, inconclusive) on the inputs the tests constructed.

The functions are recorded by :mod:`verdict_rule` (installed by ``conftest.py``); this test
runs last, and only when the session ran every test of ``tests/experiments``,
``tests/statistics`` and ``tests/workbook`` (``make test``; or those three folders with this
file): a subset cannot tell a check that never fails from one whose tests were left out.
"""

from __future__ import annotations

import pytest
import verdict_rule

from thesis_lib.statistics.evidence import FAILS, HOLDS, INCONCLUSIVE

#: At least this many findings checks exist (about 70 at the time of writing): fewer means
#: the rule's scan went blind, not that the project lost its findings.
LEAST_CHECKS = 50


def test_every_finding_check_was_seen_returning_two_verdicts():
    if not verdict_rule.STATE["complete"]:
        pytest.skip("the verdict rule needs the whole findings suite (tests/experiments, "
                    f"tests/statistics, tests/workbook): {verdict_rule.STATE['why']}")
    checks = verdict_rule.finding_checks()
    checks.update({n: "a finding built in a test" for n in verdict_rule.BUILT - set(checks)})
    assert len(checks) >= LEAST_CHECKS, sorted(checks)
    assert sum(len(v) >= 2 for v in verdict_rule.SEEN.values()) >= LEAST_CHECKS
    one = verdict_rule.single_verdict(checks, verdict_rule.SEEN)
    assert one == {}, ("these findings' checks returned one verdict (or none) on every "
                       "input the tests built; add a test in tests/experiments/<study>/"
                       "test_findings.py that makes each hold and fail (or come out "
                       f"inconclusive): {one}")


# ----- the rule's own machinery, on constructed functions ------------------------------
def test_the_recorder_reads_bools_and_outcomes_and_nothing_else():
    from thesis_lib.statistics.evidence import Outcome

    assert verdict_rule.verdict_of(True) == HOLDS
    assert verdict_rule.verdict_of(False) == FAILS
    assert verdict_rule.verdict_of(Outcome(INCONCLUSIVE)) == INCONCLUSIVE
    assert verdict_rule.verdict_of(0.5) is None and verdict_rule.verdict_of(None) is None


def _constructed_check(x: float) -> bool:
    return x > 0


def test_a_wrapped_function_records_what_it_returns_and_every_findings_function_is_wrapped():
    from thesis_lib.experiments.ch6_parameters import findings
    from thesis_lib.statistics import claims

    fn = verdict_rule._recording(_constructed_check)
    name = f"{__name__}._constructed_check"
    assert fn.__verdict_rule__ == name and fn(1.0) is True and fn(-1.0) is False
    assert verdict_rule.SEEN.pop(name) == {HOLDS, FAILS}
    wrapped = findings.recurrent_cell  # not called here: its own tests decide its verdicts
    assert wrapped.__verdict_rule__.endswith("ch6_parameters.findings.recurrent_cell")
    assert claims.check_name(wrapped) == "findings.recurrent_cell"  # names read as before


def test_the_scan_finds_the_checks_of_finding_claims_only():
    checks = verdict_rule.finding_checks()
    prefix = "thesis_lib.experiments."
    assert f"{prefix}ch6_parameters.findings.recurrent_cell" in checks
    assert f"{prefix}ch2_sac_frames.findings.rarely_reaches_goal" in checks
    # consistency checks are not findings
    assert f"{prefix}ch6_parameters.findings.counts_exact" not in checks
    assert f"{prefix}ch6_parameters.findings.fewer_parameters_than_the_transformer" \
        not in checks
    assert f"{prefix}ch7_window_study.findings.costliest_update" not in checks


def test_a_check_seen_with_one_verdict_or_never_called_breaks_the_rule():
    checks = {"m.always_holds": "findings.py:10", "m.either": "findings.py:20",
              "m.never_called": "findings.py:30"}
    seen = {"m.always_holds": {HOLDS}, "m.either": {HOLDS, INCONCLUSIVE}}
    assert verdict_rule.single_verdict(checks, seen) == {
        "m.always_holds (findings.py:10)": [HOLDS], "m.never_called (findings.py:30)": []}
    assert verdict_rule.single_verdict({"m.either": "x"}, seen) == {}


def test_the_rule_is_judged_only_when_every_findings_test_ran(tmp_path, monkeypatch):
    from types import SimpleNamespace

    root = tmp_path / "tests"
    for f in ("experiments/a/test_findings.py", "statistics/test_claims.py",
              "workbook/test_x.py", "test_other.py"):
        (root / f).parent.mkdir(parents=True, exist_ok=True)
        (root / f).write_text("")

    def items(*names: str) -> list:
        return [SimpleNamespace(path=root / n.split("::")[0], nodeid=n) for n in names]

    every = ("experiments/a/test_findings.py::t1", "experiments/a/test_findings.py::t2",
             "statistics/test_claims.py::t", "workbook/test_x.py::t")
    for before, after, complete, why in (
            (every, every, True, ""),
            (every, every[1:], False, "1 findings tests deselected"),
            (every[2:], every[2:], False, "not every findings test file collected"),
            (("test_other.py::t",), ("test_other.py::t",), False, "not every")):
        monkeypatch.setattr(verdict_rule, "STATE", {"initial": None, "complete": False,
                                                    "why": ""})
        verdict_rule.collection_started(items(*before), root)
        verdict_rule.collection_finished(items(*after), root)
        assert verdict_rule.STATE["complete"] is complete
        assert verdict_rule.STATE["why"].startswith(why)
