"""The headline-claims page: verdicts read from the artefacts of the same run."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from thesis_lib.batch import runner
from thesis_lib.foundation import paths
from thesis_lib.workbook import headline, thesis
from thesis_lib.workbook.headline import Headline


def _write(folder, artefact, verdicts):
    (folder / artefact).mkdir(parents=True)
    (folder / artefact / "claims.json").write_text(json.dumps(
        [{"claim": c, "verdict": v} for c, v in verdicts]))


def test_a_headline_combines_the_verdicts_of_the_claims_that_test_it(tmp_path):
    _write(tmp_path, "a", [("X beats Y", "holds"), ("Z is fast", "fails")])
    _write(tmp_path, "b", [("X beats Y too", "inconclusive")])
    q = thesis.load("prose_headline_claims")["quantity"].tolist()
    rows = headline.table(tmp_path, (
        Headline(q[0], (("a", "X beats"),)),
        Headline(q[1], (("a", "X beats"), ("a", "fast"))),
        Headline(q[2], (("a", "X beats"), ("b", "too"))),
        Headline(q[3], (("missing", "anything"),)),
        Headline(q[4], untested="no artefact"),
    ))
    assert rows["verdict"].tolist() == ["holds", "fails", "inconclusive", "not run",
                                        "not tested"]
    assert "X beats Y → **holds**" in rows["tested by"].iloc[0]
    with pytest.raises(KeyError, match="make the words name exactly one"):
        headline.table(tmp_path, (Headline(q[0], (("a", "s"),)),))  # matches both claims


def test_every_headline_claim_of_the_thesis_has_a_row():
    said = set(thesis.load("prose_headline_claims")["quantity"])
    assert {h.quantity for h in headline.HEADLINES
            if h.prose == "prose_headline_claims"} == said
    assert all(h.tested_by or h.untested for h in headline.HEADLINES)


def test_the_headline_page_reads_the_batch_folder_runs_last_and_is_never_cached(
        tmp_path, monkeypatch):
    monkeypatch.setenv(paths.OUTPUT_DIR_ENV, str(tmp_path / "smoke" / ".staging" / "x-1"))
    assert paths.published_dir("smoke") == (tmp_path / "smoke").resolve()
    monkeypatch.delenv(paths.OUTPUT_DIR_ENV)
    assert paths.published_dir("small") == paths.FIGURES_DIR / "small"
    ran = runner.execute_plan(runner.plan("smoke", tmp_path,
                                          only=["headline_claims", "table_7_1"]),
                              jobs=2, quiet=True)
    assert ran == {"headline_claims": "ok", "table_7_1": "ok"}
    runs = json.loads((tmp_path / "smoke" / "manifest.json").read_text())["runs"]
    assert runs["headline_claims"]["started"] >= runs["table_7_1"]["ended"]  # after it
    again = runner.plan("smoke", tmp_path, only=["headline_claims", "table_7_1"])
    assert [t.artefact for t in again.tasks] == ["headline_claims"]  # table_7_1 is cached


def test_the_return_gain_check_follows_table_7_3_both_ways():
    table = pd.DataFrame({"model": ["SAC", "SAC + CGLSTM (Adaptive Prediction Horizon)"],
                          "avg_return": [200.0, 219.0]})
    assert headline.return_gain_pct(table) == pytest.approx(9.5)
    assert headline.return_gain_follows_table(table, 9.5)
    assert not headline.return_gain_follows_table(table, 3.5)
    published = thesis.load("table_7_3")  # the thesis' own table: 3.5 %, not §8.2's 9.5 %
    assert headline.return_gain_pct(published) == pytest.approx(3.5, abs=0.1)


def test_at_medium_an_artefact_that_runs_small_there_is_read_from_small(tmp_path):
    """tables_7_5_7_6 has no medium of its own: its small results stand for it; tables_7_3_7_4
    has one, so its small results never stand in for the medium run."""
    words = (("tables_7_5_7_6", "high-entropy half"),)
    q = thesis.load("prose_headline_claims")["quantity"].tolist()
    _write(tmp_path / "small", "tables_7_5_7_6", [("the high-entropy half wins", "fails")])
    _write(tmp_path / "small", "tables_7_3_7_4", [("the high-entropy half wins", "holds")])
    (tmp_path / "medium").mkdir()
    assert headline.table(tmp_path / "medium", (Headline(q[0], words),))["verdict"].tolist() \
        == ["fails"]
    own = (("tables_7_3_7_4", "high-entropy half"),)
    assert headline.table(tmp_path / "medium", (Headline(q[0], own),))["verdict"].tolist() \
        == ["not run"]
    assert headline.table(tmp_path / "small", (Headline(q[0], own, on="X"),)
                          )["claim"].iloc[0].endswith("(tested here on X)")


def test_medium_runs_only_what_it_changes_unless_asked(tmp_path):
    ids = {t.artefact for t in runner.plan("medium", tmp_path).tasks}
    assert ids == {"figs_7_7_7_8", "tables_7_3_7_4", "headline_claims"}
    asked = runner.plan("medium", tmp_path, only=["table_7_1"])
    assert [t.artefact for t in asked.tasks] == ["table_7_1"]
