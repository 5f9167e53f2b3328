"""``scripts/published_findings.py``: the README's headline verdicts and the findings page's
decided claims, read from published results (constructed here)."""

from __future__ import annotations

import csv
import json

import pytest
import repo_scripts

HEADLINE_FIELDS = ("claim", "thesis", "where", "tested by", "verdict", "budget")


def _script():
    return repo_scripts.load("scripts/published_findings.py")


def _claim(text, verdict, kind="finding", detail="d"):
    return {"claim": text, "verdict": verdict, "kind": kind, "detail": detail}


def _publish(results, budget, headline_rows, claims):
    """A published run at ``budget``: its manifest, its report's index, its headline page's
    table and each artefact's ``claims.json``."""
    folder = results / budget
    (folder / "headline_claims").mkdir(parents=True)
    (folder / "manifest.json").write_text(json.dumps({"runs": {}, "training": {}}))
    order = ["headline_claims", *claims]
    (folder / "README.md").write_text("| artefact |\n" + "".join(
        f"| [{a}](#{a}) | x |\n" for a in order))
    with (folder / "headline_claims" / "table.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, HEADLINE_FIELDS)
        w.writeheader()
        w.writerows({**r, "thesis": "5 %", "budget": budget} for r in headline_rows)
    for artefact, cs in claims.items():
        (folder / artefact).mkdir()
        (folder / artefact / "claims.json").write_text(json.dumps(cs))


def _rows(verdicts):
    return [
        {"claim": "CGLSTM: 5 % lower MAE", "where": "8.1.2", "verdict": verdicts[0],
         "tested by": "table_6_9: lowest MAE → **x**; tables_7_3_7_4: y → **x**"},
        {"claim": "a horizon of 12 was wasteful", "where": "abstract", "verdict": "not tested",
         "tested by": "no artefact runs a fixed horizon of 12; ours is 8"},
    ]


@pytest.fixture
def results(tmp_path):
    root = tmp_path / "results"
    _publish(root, "small", _rows(["not comparable"]), {
        "table_6_9": [_claim("lowest MAE", "not comparable"),
                      _claim("counts match", "holds", kind="consistency")],
        "tables_7_3_7_4": [_claim("lands more often", "inconclusive")],
        "eq_7_6": [_claim("scores follow | Eq. 7.6", "fails", detail="median |r| 27")],
    })
    _publish(root, "medium", _rows(["fails"]), {
        "tables_7_3_7_4": [_claim("lands more often", "fails", detail="4 % vs 27 %")],
    })
    return root


def test_the_headline_shows_every_budget_and_links_where_each_verdict_was_decided(results):
    lines = _script().headline(results).splitlines()
    assert lines[0] == ("| the thesis claims | where | tested by | "
                        "[`small`](results/small/headline_claims/table.md) | "
                        "[`medium`](results/medium/headline_claims/table.md) |")
    # medium reused small's table_6_9, and ran tables_7_3_7_4 itself
    assert lines[2] == ("| CGLSTM: 5 % lower MAE | §8.1.2 | "
                        "[table_6_9](results/small/README.md#table_6_9), "
                        "[tables_7_3_7_4](results/medium/README.md#tables_7_3_7_4) | "
                        "not comparable | **fails** |")
    assert lines[3] == "| a horizon of 12 was wasteful | abstract | — | not tested | not tested |"
    # the tally counts findings only, not the consistency check
    assert lines[-1] == ("Every finding of the published runs, tested or not by a headline "
                         "claim: `small`, 1 fails, 1 inconclusive, 1 not comparable; "
                         "`medium`, 1 fails.")


def test_the_decided_findings_are_those_that_hold_or_fail_in_report_order(results):
    lines = _script().decided(results).splitlines()
    assert lines[2:] == [
        "| `small` | [eq_7_6](../results/small/README.md#eq_7_6) | scores follow \\| Eq. 7.6 | "
        "**fails** | median \\|r\\| 27 |",
        "| `medium` | [tables_7_3_7_4](../results/medium/README.md#tables_7_3_7_4) | "
        "lands more often | **fails** | 4 % vs 27 % |",
    ]


def test_a_budget_not_published_has_no_column(results):
    import shutil

    shutil.rmtree(results / "medium")
    head = _script().headline(results).splitlines()[0]
    assert "small" in head and "medium" not in head


def test_budgets_whose_headline_pages_differ_are_refused(results):
    rows = _rows(["fails"])
    rows[0]["claim"] = "another claim"
    with (results / "medium" / "headline_claims" / "table.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, HEADLINE_FIELDS)
        w.writeheader()
        w.writerows({**r, "thesis": "5 %", "budget": "medium"} for r in rows)
    with pytest.raises(ValueError, match="other claims"):
        _script().headline(results)
