"""What a study's claims test, listed: check names, tolerances, budgets and gates."""

from __future__ import annotations

from functools import partial

from thesis_lib.statistics import claims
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
                                   "min_budget", "comparable", "gate"]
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
