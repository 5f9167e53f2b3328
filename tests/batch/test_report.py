"""The runner's report (``<out>/<budget>/README.md``) over damaged results (issue 36): a
damaged ``claims.json``, a missing or changed output, a link in an artefact's folder mark
that artefact *damaged*, naming the file; the rest of the report is built."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from damaged_results import BAD_CLAIMS, published_copy

from thesis_lib.batch import report
from thesis_lib.workbook.registry import REGISTRY


def _rows(text: str) -> dict[str, str]:
    """The report's table: artefact -> status."""
    return {line.split("|")[1].strip(): line.split("|")[4].strip()
            for line in text.splitlines() if line.startswith("| [")}


def _section(text: str, artefact: str) -> str:
    return text.split(f"\n## {artefact}\n")[1].split("\n## ")[0]


@pytest.mark.parametrize("damage", sorted(BAD_CLAIMS))
def test_a_damaged_claims_json_is_named_and_the_rest_of_the_report_is_built(tmp_path, damage):
    budget_dir, few, runs = published_copy(tmp_path, digests=False)  # what is in the file
    (budget_dir / "fig_3_2" / "claims.json").write_bytes(BAD_CLAIMS[damage])
    text = report.build(budget_dir, few, runs).read_text()
    assert _rows(text)["[fig_3_2](#fig_3_2)"] == report.DAMAGED
    assert _rows(text)["[table_7_1](#table_7_1)"] != report.DAMAGED
    damaged = _section(text, "fig_3_2")
    assert "⚠ **damaged**" in damaged and "`fig_3_2/claims.json` does not read" in damaged
    assert "`make tables BUDGET=small OUT=<the folder holding small/> ONLY=fig_3_2`" in damaged
    assert "**Claims**" not in damaged
    assert "gradient_descent.png" in damaged  # what is whole is shown
    assert "**Claims**" in _section(text, "table_7_1")


def test_a_changed_claims_json_is_damaged_by_its_recorded_digest(tmp_path):
    budget_dir, few, runs = published_copy(tmp_path)
    path = budget_dir / "fig_3_2" / "claims.json"
    path.write_text(path.read_text().replace("holds", "fails"))  # reads, but not as written
    text = report.build(budget_dir, few, runs).read_text()
    assert _rows(text)["[fig_3_2](#fig_3_2)"] == report.DAMAGED
    assert "`fig_3_2/claims.json` is not what its run wrote" in text


def test_read_verdicts_names_the_damaged_file(tmp_path):
    (tmp_path / "claims.json").write_bytes(BAD_CLAIMS["unknown-field"])
    with pytest.raises(report.DamagedResult, match="claims.json is damaged.*'foo'") as e:
        report.read_verdicts(tmp_path)
    assert e.value.path == tmp_path / "claims.json"
    assert report.read_verdicts(tmp_path / "nothing") == []


def test_a_missing_figure_is_named_and_not_shown(tmp_path):
    budget_dir, few, runs = published_copy(tmp_path)
    (budget_dir / "fig_3_2" / "gradient_descent.png").unlink()
    text = report.build(budget_dir, few, runs).read_text()
    assert _rows(text)["[fig_3_2](#fig_3_2)"] == report.DAMAGED
    damaged = _section(text, "fig_3_2")
    assert "`fig_3_2/gradient_descent.png` is missing (its record lists it)" in damaged
    assert "](fig_3_2/gradient_descent.png)" not in damaged
    assert "**Claims**" in damaged  # its claims.json is whole


def test_a_link_in_the_folder_is_named_and_not_read(tmp_path):
    budget_dir, few, runs = published_copy(tmp_path, digests=False)
    secret = tmp_path / "secret.md"
    secret.write_text("| the secret |")
    os.symlink(secret, budget_dir / "fig_3_2" / "extra.md")
    text = report.build(budget_dir, few, runs).read_text()
    assert _rows(text)["[fig_3_2](#fig_3_2)"] == report.DAMAGED
    assert "`fig_3_2/extra.md` is a link (to " in text and "the secret" not in text


def test_whole_results_are_not_damaged(tmp_path):
    budget_dir, few, runs = published_copy(tmp_path)
    for a in few:
        seen = report.examine(a, runs[a.id], budget_dir / a.id)
        assert seen.damaged == {} and seen.state == report.status(a, runs[a.id])
        assert seen.verdicts == report.read_verdicts(budget_dir / a.id) != []


def test_a_failed_or_missing_record_is_not_examined(tmp_path):
    a = REGISTRY.get("fig_3_2")
    assert report.examine(a, None, tmp_path).state == "not run"
    failed = {"status": "failed", "cache_key": "0", "params": {}, "digests": {"x.png": {}}}
    assert report.examine(a, failed, tmp_path) == report.Examined("failed", [], {})


def test_the_report_of_the_published_results_marks_nothing_damaged(tmp_path):
    """Every published record's files are what its run wrote."""
    from thesis_lib.foundation.paths import REPO_ROOT

    for budget in ("small", "medium"):
        folder = REPO_ROOT / "results" / budget
        runs = json.loads((folder / "manifest.json").read_text())["runs"]
        damaged = {a: seen.damaged for a, r in runs.items()
                   if (seen := report.examine(REGISTRY.get(a), r, folder / a)).damaged}
        assert damaged == {}, budget
        assert Path(folder).is_dir()


# ----- what a reader sees of a published run (issue 35) -----------------------------------
def test_the_report_says_which_commit_and_when_made_every_result(tmp_path):
    budget_dir, few, runs = published_copy(tmp_path)
    text = report.build(budget_dir, few, runs).read_text()
    rec = runs["fig_3_2"]
    assert f"made by commit `{rec['git_commit'][:7]}` on " in _section(text, "fig_3_2")
    assert f"| `{rec['git_commit'][:7]}` |" in _rows_lines(text)["[fig_3_2](#fig_3_2)"]
    assert f"Made by commit `{rec['git_commit'][:7]}`" in text.split("\n## ")[0]


def _rows_lines(text: str) -> dict[str, str]:
    return {line.split("|")[1].strip(): line for line in text.splitlines()
            if line.startswith("| [")}


def test_a_stale_result_says_what_changed_and_the_command_with_budget_folder_and_cost(
        tmp_path):
    budget_dir, few, runs = published_copy(tmp_path)
    runs["fig_3_2"] = {**runs["fig_3_2"], "cache_key": "0" * 20}
    text = report.build(budget_dir, few, runs).read_text()
    stale = _section(text, "fig_3_2")
    assert "> ⚠ **stale** at this checkout: made by commit " in stale
    assert "`make tables BUDGET=small OUT=<the folder holding small/> ONLY=fig_3_2`" in stale
    assert "its notebook took " in stale
    assert "`make tables ONLY=fig_3_2`" not in text  # the wrong budget into the wrong folder
    assert "Each status (*stale* included) is as of the checkout that wrote this report" in text


def test_the_main_table_comes_before_the_side_tables(tmp_path):
    budget_dir, few, runs = published_copy(tmp_path, ("table_6_7",))
    assert sorted((budget_dir / "table_6_7").glob("*.md"), key=report.table_order)[0].name == (
        "table.md")
    section = _section(report.build(budget_dir, few, runs).read_text(), "table_6_7")
    assert section.index("**table**") < min(section.index(f"**{side}**")
                                            for side in ("p_values", "readings", "speed"))
