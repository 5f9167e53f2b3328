"""The headline-claims page: verdicts read from the artefacts of the same run."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from thesis_lib.batch import runner
from thesis_lib.foundation import paths
from thesis_lib.workbook import headline, thesis
from thesis_lib.workbook.headline import Headline


def _write(folder, artefact, verdicts, commit=None, dirty=False):
    """``artefact``'s verdicts in ``folder`` (no budget field: the folder's name stands for
    it) and, with ``commit``, the runner's manifest record of the run."""
    (folder / artefact).mkdir(parents=True)
    (folder / artefact / "claims.json").write_text(json.dumps(
        [{"claim": c, "verdict": v} for c, v in verdicts]))
    if commit is not None:
        f = folder / "manifest.json"
        runs = json.loads(f.read_text())["runs"] if f.exists() else {}
        runs[artefact] = {"artefact": artefact, "git_commit": commit, "git_dirty": dirty}
        f.write_text(json.dumps({"runs": runs}))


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
    ), published=())
    assert rows["verdict"].tolist() == ["holds", "fails", "inconclusive", "not run",
                                        "not tested"]
    assert "X beats Y → **holds**" in rows["tested by"].iloc[0]
    with pytest.raises(KeyError, match="make the words name exactly one"):
        headline.table(tmp_path, (Headline(q[0], (("a", "s"),)),), published=())  # both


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


X, Y = "tables_7_3_7_4", "figs_7_7_7_8"  # artefacts with a medium of their own


def test_each_row_says_its_budget_and_commit_shows_the_highest_and_lists_the_others(tmp_path):
    """The run's own folder (smoke) and two published ones (small, medium): a part shows the
    highest budget's verdict with its commit and lists the others, decided ones in bold, so a
    decided verdict below a "not comparable" one is never hidden."""
    q = thesis.load("prose_headline_claims")["quantity"].tolist()
    own, small, medium = tmp_path / "out" / "smoke", tmp_path / "res" / "small", \
        tmp_path / "res" / "medium"
    _write(own, X, [("the gain is about 5 %", "inconclusive")], commit="c0ffee1234")
    _write(small, X, [("the gain is about 5 %", "fails")], commit="abcdef9999")
    _write(medium, X, [("the gain is about 5 %", "not comparable")], commit="1234567890",
           dirty=True)
    _write(small, Y, [("y holds", "holds")], commit="abcdef9999")
    rows = headline.table(own, (Headline(q[0], ((X, "about 5 %"),)),
                                Headline(q[1], ((X, "about 5 %"), (Y, "y holds")))),
                          published=(small, medium))
    first = rows.iloc[0]
    assert (first["verdict"], first["budget"], first["commit"]) == (
        "not comparable", "medium", "1234567 + local changes")
    assert first["other budgets"] == (f"{X} (about 5 %) at small (abcdef9): **fails**; "
                                      f"{X} (about 5 %) at smoke (c0ffee1): inconclusive")
    second = rows.iloc[1]
    assert (second["verdict"], second["budget"], second["commit"]) == (
        "not comparable", "medium, small", "1234567 + local changes, abcdef9")
    only_own = headline.table(own, (Headline(q[0], ((X, "about 5 %"),)),), published=())
    assert only_own[["budget", "commit", "other budgets"]].values.tolist() == [
        ["smoke", "c0ffee1", "—"]]


def test_a_published_folder_may_word_a_claim_otherwise_the_run_own_may_not(tmp_path):
    q = thesis.load("prose_headline_claims")["quantity"].tolist()
    own, old = tmp_path / "out" / "small", tmp_path / "res" / "medium"
    _write(own, X, [("inference costs at most about 2 % more", "holds")])
    _write(old, X, [("inference costs about 2 % more", "fails")])  # an older wording
    rows = headline.table(own, (Headline(q[0], ((X, "costs at most about"),)),),
                          published=(old,))
    assert rows[["verdict", "budget", "commit", "other budgets"]].values.tolist() == [
        ["holds", "small", "commit unknown", "—"]]
    with pytest.raises(KeyError, match="name exactly one"):
        headline.table(old, (Headline(q[0], ((X, "costs at most about"),)),), published=())


def test_the_page_prints_no_absolute_path(tmp_path):
    assert headline.shown_folder(paths.REPO_ROOT / "results" / "small") == "results/small"
    outside = headline.shown_folder(tmp_path / "figures" / "smoke")
    assert outside == "…/figures/smoke" and str(tmp_path) not in outside
    said = headline.read_from(tmp_path / "figures" / "smoke",
                              (paths.REPO_ROOT / "results" / "medium",))
    assert str(tmp_path) not in said and str(paths.REPO_ROOT) not in said
    assert said.endswith("and the published results/medium")
    nb = (paths.NOTEBOOKS_DIR / "headline_claims.ipynb").read_text()
    assert "headline.read_from(folder)" in nb and 'read from {folder}' not in nb


def test_the_lunarlander_row_is_our_extension_apart_from_the_thesis_claim(tmp_path):
    ext = [h for h in headline.HEADLINES if h.extension]
    assert [(h.quantity, h.on) for h in ext] == [
        ("abstract_adaptive_high_entropy_success_gain_pct", "LunarLander, noisy test")]
    _write(tmp_path, "tables_7_3_7_4", [("on the high-entropy half it lands more", "fails")])
    _write(tmp_path, "tables_7_5_7_6", [("on the high-entropy half it wins", "holds")])
    rows = headline.table(tmp_path, tuple(h for h in headline.HEADLINES
                                          if h.quantity == ext[0].quantity), published=())
    assert rows[["scope", "verdict"]].values.tolist() == [
        [headline.THESIS, "holds"], [headline.EXTENSION, "fails"]]


def test_the_headline_words_name_the_claims_the_studies_state():
    """The MAE rows read the magnitude claims as the ch6 builders word them, the DreamerV3
    row says where it was tested, the inference rows read the one-sided wording."""
    from thesis_lib.statistics.reductions import up_to_claims

    built = [c.text for c in up_to_claims(lambda x: True, lambda x: True,
                                          {"abstract": 30.0, "1.2.2": 50.0, "8.1.2": 5.0},
                                          table="T", baselines="B", thesis_shown=str)]
    for h in headline.HEADLINES[:3]:
        for _, words in h.tested_by:
            if "up to" in words:
                assert sum(words in t for t in built) == 1, words
    dreamer = next(h for h in headline.HEADLINES if "dreamer" in h.quantity)
    assert "LunarLander" in dreamer.on and "CartPole-v1" in dreamer.on  # where it is tested
    assert ("sec_7_3_4", "CartPole-v1, DreamerV3 + CGLSTM collects about") in dreamer.tested_by
    # every chapter-7 fragment names exactly one claim its builder states
    from thesis_lib.experiments.ch7_comparison import findings as comparison

    empty = pd.DataFrame({"model": [], "seed": [], "avg_return": []})
    stated = {a: [c.text for c in build(empty, pd.DataFrame({"model": []}), pd.DataFrame(),
                                        {}, 2.0, 15.0, dreamer_gain_pct=5.0)]
              for a, build in (("tables_7_3_7_4", comparison.tables_7_3_7_4_claims),
                               ("tables_7_5_7_6", comparison.tables_7_5_7_6_claims))}
    for h in headline.HEADLINES:
        for artefact, words in h.tested_by:
            if artefact in stated:
                assert sum(words in t for t in stated[artefact]) == 1, (artefact, words)


def test_section_8_2_figures_against_tables_7_5_and_7_6_hold_and_fail():
    t75, t76 = thesis.load("table_7_5"), thesis.load("table_7_6")
    assert headline.success_gain_points(t75) == pytest.approx(5.0)
    assert not headline.success_gain_follows_table(t75, 15.0)  # §8.2's 15 %
    assert headline.success_gain_follows_table(t75, 5.0)
    assert headline.inference_increase_pct(t76) == pytest.approx(-7.9, abs=0.05)
    assert not headline.inference_increase_follows_table(t76, 2.0)  # §8.2's 2 %
    faster = t76.assign(avg_inference_time_ms=t76["avg_inference_time_ms"].where(
        ~t76["model"].str.contains("Adaptive"), 1.6728))  # 1.64 × 1.02
    assert headline.inference_increase_follows_table(faster, 2.0)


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
    read = headline.table(tmp_path / "medium", (Headline(q[0], words),), published=())
    assert read[["verdict", "budget"]].values.tolist() == [["fails", "small"]]  # labelled small
    own = (("tables_7_3_7_4", "high-entropy half"),)
    assert headline.table(tmp_path / "medium", (Headline(q[0], own),), published=()
                          )["verdict"].tolist() == ["not run"]
    assert headline.table(tmp_path / "small", (Headline(q[0], own, on="X"),), published=()
                          )["claim"].iloc[0].endswith("(tested here on X)")


def test_medium_runs_only_what_it_changes_unless_asked(tmp_path):
    ids = {t.artefact for t in runner.plan("medium", tmp_path).tasks}
    assert ids == {"figs_7_7_7_8", "tables_7_3_7_4", "headline_claims"}
    asked = runner.plan("medium", tmp_path, only=["table_7_1"])
    assert [t.artefact for t in asked.tasks] == ["table_7_1"]
