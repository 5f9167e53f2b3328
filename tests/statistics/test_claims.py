"""What a study's claims test, listed: check names, tolerances, budgets and gates; why a
verdict is not comparable (not run, named); a shared gate shown once."""

from __future__ import annotations

import json
from functools import partial

import pytest

from thesis_lib.statistics import claims, evidence
from thesis_lib.statistics.claims import Claim, Gate


def _separated(values: list[float], band: float = 1.0) -> bool:
    return max(values) - min(values) > band


def _claims() -> list[Claim]:
    gate = Gate("the runs learned", lambda: True, lambda: "all did")
    return [
        Claim("A beats B", "§1.1", partial(_separated, [1.0, 3.0], band=1.0),
              min_budget="small", kind="finding", gate=gate, tolerance="more than 1 apart"),
        Claim("the counts | agree", "Table 1", lambda: True, min_budget="smoke",
              kind="consistency", comparable=False),
    ]


def test_check_name_unwraps_partials_and_names_the_module():
    check = partial(partial(_separated, [1.0]), band=2.0)
    assert claims.check_function(check) is _separated
    assert claims.check_name(check) == "test_claims._separated"
    assert claims.check_name(claims.evaluate) == "claims.evaluate"
    assert claims.check_name(lambda: True) == "<lambda>"


def test_claims_table_has_one_row_per_claim_in_order():
    table = claims.claims_table(_claims())
    assert list(table.columns) == ["#", "claim", "thesis", "kind", "check", "tolerance",
                                   "min_budget", "comparable", "gate", "not_run"]
    assert table["#"].tolist() == [0, 1]
    assert table["check"].tolist() == ["test_claims._separated", "<lambda>"]
    assert table["tolerance"].tolist() == ["more than 1 apart", "—"]
    assert table["gate"].tolist() == ["the runs learned", "—"]
    assert table["min_budget"].tolist() == ["small", "smoke"]
    assert table["comparable"].tolist() == [True, False]
    assert claims.claims_table([]).empty


def test_claims_markdown_escapes_pipes_and_drops_an_all_true_comparable_column():
    md = claims.claims_markdown(_claims())
    lines = md.splitlines()
    assert lines[0] == ("| # | claim | thesis | kind | check | tolerance | decided from "
                        "| our data | gate |")
    assert len(lines) == 4
    assert "the counts \\| agree" in lines[3] and "`<lambda>`" in lines[3]
    assert "| other data |" in lines[3] and "| comparable |" in lines[2]
    assert "`test_claims._separated`" in lines[2]
    assert "our data" not in claims.claims_markdown(_claims()[:1])


def test_the_tolerance_never_changes_the_verdict():
    with_tolerance, plain = _claims()[0], Claim("A beats B", "§1.1",
                                                partial(_separated, [1.0, 3.0], band=1.0),
                                                min_budget="small", kind="finding")
    assert [v.as_dict() for v in claims.evaluate([with_tolerance], "full")][0]["verdict"] \
        == claims.evaluate([plain], "full")[0].verdict == claims.HOLDS
    assert "tolerance" not in claims.evaluate([with_tolerance], "full")[0].as_dict()


# ----- "not run", its own reason, naming the models -----------------------------------
def _not_run_claim(**kw) -> Claim:
    return Claim("CGLSTM beats GRU", "§7.3", lambda: evidence.Outcome(claims.INCONCLUSIVE),
                 min_budget="smoke", kind="finding", tolerance="Welch", **kw)


def test_models_that_did_not_run_make_a_claim_not_comparable_not_run_naming_them():
    (v,) = claims.evaluate([_not_run_claim(not_run=("DreamerV3 (GRU)", "SAC"))], "full")
    assert v.verdict == claims.NOT_COMPARABLE and v.why_not == claims.NOT_RUN
    assert v.not_run == ("DreamerV3 (GRU)", "SAC")
    assert claims.why_not_comparable(v) == "not run: DreamerV3 (GRU), SAC"
    md = claims.to_markdown([v])
    assert "**not comparable: not run: DreamerV3 (GRU), SAC (inconclusive here)**" in md
    assert "other data" not in md
    # not run comes first, whatever else holds; the record survives claims.json
    (both,) = claims.evaluate([_not_run_claim(not_run=["GRU"], comparable=False)], "smoke")
    assert both.why_not == claims.NOT_RUN and both.not_run == ("GRU",)
    again = claims.Verdict(**json.loads(json.dumps(both.as_dict())))
    assert again == both
    with pytest.raises(TypeError, match="tuple of names"):
        _not_run_claim(not_run="GRU")


def test_no_model_missing_and_old_builders_read_as_before():
    (v,) = claims.evaluate([_not_run_claim(not_run=())], "full")
    assert v.verdict == claims.INCONCLUSIVE and v.why_not == "" and v.not_run == ()
    (old,) = claims.evaluate([_not_run_claim(comparable=False)], "full")
    assert old.why_not == claims.OTHER_DATA and "other data (inconclusive here)" in \
        claims.to_markdown([old])
    legacy = {k: val for k, val in old.as_dict().items() if k != "not_run"}  # claims.json
    assert claims.Verdict(**legacy).not_run == ()  # written before not_run existed
    listed = claims.claims_markdown([_not_run_claim(not_run=("GRU",)),
                                     Claim("x", "§", lambda: True, kind="finding",
                                           comparable=False)])
    assert "| not run: GRU |" in listed and "| other data |" in listed


# ----- a gate shown once ----------------------------------------------------------------
def _gated(n: int, gate: Gate, kind: str = "finding") -> list[Claim]:
    return [Claim(f"claim {i}", "§7", lambda: True, min_budget="smoke", kind=kind, gate=gate)
            for i in range(n)]


def test_a_gate_every_row_shares_is_shown_once_under_the_table():
    gate = Gate("SAC lands in at least half the episodes", lambda: False, lambda: "SAC 4 %")
    md = claims.to_markdown(claims.evaluate(_gated(8, gate), "full"))
    assert md.count("SAC lands in at least half") == 1
    assert md.count("not comparable: gate not met (holds here)") == 8
    table, note = md.split("\n\n")
    assert "Gate" not in table
    assert note == ("**Gate** (of every claim above): SAC lands in at least half the "
                    "episodes: not met (SAC 4 %).")


def test_shared_gates_are_named_and_a_single_one_stays_in_its_row():
    a = Gate("A converged", lambda: True, lambda: "all")
    b = Gate("B converged", lambda: True, lambda: "all")
    c = Gate("C converged", lambda: False, lambda: "none")
    cs = _gated(2, a) + _gated(3, b) + _gated(1, c) + [
        Claim("ungated", "§7", lambda: False, min_budget="smoke", kind="finding")]
    md = claims.to_markdown(claims.evaluate(cs, "full"))
    assert md.count("A converged") == 1 and md.count("B converged") == 1
    assert md.count("Gate A (below).") == 2 and md.count("Gate B (below).") == 3
    assert "Gate: C converged: not met (none). |" in md  # one row: in the row
    assert "**Gate A** (of the claims naming it): A converged: met (all)." in md
    assert md.index("**Gate A**") > md.index("| ungated |")  # under the table


def test_one_gate_shared_by_some_rows_is_named_without_a_letter():
    gate = Gate("the runs trained long enough", lambda: False, lambda: "0 episodes")
    cs = [Claim("ungated", "§2", lambda: True, min_budget="smoke", kind="finding"),
          *_gated(2, gate)]
    md = claims.to_markdown(claims.evaluate(cs, "full"))
    assert md.count("Gate (below).") == 2 and "Gate A" not in md
    assert md.endswith("**Gate** (of the claims naming it): the runs trained long enough: "
                       "not met (0 episodes).")


def test_consistency_checks_show_their_shared_gate_under_their_own_table():
    gate = Gate("the counts were read", lambda: True, lambda: "2 of 2")
    md = claims.to_markdown(claims.evaluate(_gated(1, Gate("g", lambda: True, lambda: ""))
                                            + _gated(2, gate, "consistency"), "full"))
    findings, checks = md.split("Consistency checks")
    assert "Gate: g: met ()." in findings and "the counts were read" not in findings
    assert checks.count("the counts were read") == 1


def test_the_verdict_guide_explains_every_verdict_reason_and_the_gate():
    guide = claims.VERDICT_GUIDE
    for word in (*claims.VERDICTS, "not run", "other data", "gate not met", "budget",
                 "**gate**", "here"):
        assert word in guide, word
