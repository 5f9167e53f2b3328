"""What a reader is told of a result's age (issue 35): the commit and date that made it; for
a stale one, what changed since and the exact command, with its budget, folder and cost,
that refreshes it in place."""

from __future__ import annotations

import json
import subprocess

import pytest

from thesis_lib.batch import freshness
from thesis_lib.foundation.paths import REPO_ROOT
from thesis_lib.workbook.registry import REGISTRY

SMALL = REPO_ROOT / "results" / "small"


def _git(*args: str) -> str:
    return subprocess.run(["git", *args], cwd=REPO_ROOT, capture_output=True, text=True,
                          check=True).stdout


def _record(artefact: str = "table_6_7", **changes) -> dict:
    rec = json.loads((SMALL / "manifest.json").read_text())["runs"][artefact]
    return {**rec, **changes}


def test_made_by_names_the_commit_and_the_date_in_utc():
    rec = {"git_commit": "54ed65244886b739e87f268ef1a07b3f773329b4", "git_dirty": False,
           "started": 0.0, "ended": 86400.0 * 365}
    assert freshness.made_by(rec) == "commit `54ed652` on 1971-01-01 00:00 UTC"
    assert "(with uncommitted changes)" in freshness.made_by({**rec, "git_dirty": True})
    assert freshness.made_by({}) == "commit `?` on an unrecorded date"


def test_what_changed_names_the_files_git_shows_changed_since_the_records_commit(monkeypatch):
    head = _git("rev-parse", "HEAD").strip()
    parent = _git("rev-parse", "HEAD~1").strip()
    touched = _git("diff", "--name-only", parent, head).split()
    monkeypatch.setattr(freshness, "key_files", lambda a: {"its notebook": touched[:1]})
    monkeypatch.setattr(freshness, "todays_params", lambda a, rec: rec["params"])
    a = REGISTRY.get("table_7_1")
    said = freshness.what_changed(a, {"git_commit": parent, "params": {"budget": "small"}})
    assert said == f"changed since commit `{parent[:7]}`: its notebook (`{touched[0]}`)"


def test_what_changed_says_when_git_shows_nothing_or_lacks_the_commit(monkeypatch):
    head = _git("rev-parse", "HEAD").strip()
    changed = set(_git("diff", "--name-only", "HEAD").split())
    quiet = next(f for f in _git("ls-files").split() if f not in changed)
    monkeypatch.setattr(freshness, "key_files", lambda a: {"its data": [quiet]})
    monkeypatch.setattr(freshness, "todays_params", lambda a, rec: rec["params"])
    a = REGISTRY.get("table_7_1")
    rec = {"git_commit": head, "git_dirty": True, "params": {"budget": "small"}}
    assert freshness.what_changed(a, rec) == (
        f"git shows no change since commit `{head[:7]}` in the files its key covers; it was "
        "made from a tree with uncommitted changes")
    lacking = freshness.what_changed(a, {**rec, "git_commit": "f" * 40})
    assert "this clone lacks its commit `fffffff`" in lacking


def test_what_changed_names_the_parameters_the_runner_would_give_today(monkeypatch):
    monkeypatch.setattr(freshness, "changed_files", lambda a, commit: {})
    monkeypatch.setattr(freshness, "todays_params",
                        lambda a, rec: {**rec["params"], "resolution": 0.01})
    rec = {"git_commit": "a" * 40, "params": {"budget": "small", "resolution": 0.001}}
    assert freshness.what_changed(REGISTRY.get("table_7_1"), rec) == (
        "changed since commit `aaaaaaa`: its parameters today: `resolution` (0.001 → 0.01)")


def test_a_real_stale_record_names_its_notebook_among_what_changed():
    """The published Table 6.7 record (made at 54ed652): its notebook changed since."""
    rec = _record()
    if subprocess.run(["git", "cat-file", "-e", f"{rec['git_commit']}^{{commit}}"],
                      cwd=REPO_ROOT).returncode != 0:
        pytest.skip("a shallow clone lacks the published run's commit")
    said = freshness.what_changed(REGISTRY.get("table_6_7"), rec)
    assert said.startswith(f"changed since commit `{rec['git_commit'][:7]}`: ")
    assert "its notebook (`notebooks/ch6_table_6_7_equal_capacity.ipynb`)" in said


@pytest.mark.parametrize(("folder", "out"), [
    (REPO_ROOT / "results" / "small", "results"),
    (REPO_ROOT / "figures" / "small", "figures"),
])
def test_the_refresh_command_reruns_the_records_budget_into_its_own_folder(folder, out):
    a = REGISTRY.get("table_6_7")
    command = freshness.refresh_command(a, _record(), folder)
    assert command == f"make tables BUDGET=small OUT={out} ONLY=table_6_7"
    seeded = _record(params={**_record()["params"], "seeds": [0, 1]})
    assert freshness.refresh_command(a, seeded, folder).endswith(" SEEDS=0,1")


def test_the_refresh_command_carries_a_non_default_parameter_and_no_machine_path(tmp_path):
    a = REGISTRY.get("table_6_7")
    own = _record(params={**_record()["params"], "readings": ["cell"], "device": "cpu"})
    assert freshness.refresh_command(a, own, REPO_ROOT / "results" / "small") == (
        ".venv/bin/python -m thesis_lib.run --budget small --out results --only table_6_7 "
        "--device cpu -p 'readings=[\"cell\"]'")
    outside = freshness.refresh_command(a, _record(), tmp_path / "small")
    assert outside == "make tables BUDGET=small OUT=<the folder holding small/> ONLY=table_6_7"
    assert str(tmp_path) not in outside


def test_the_refresh_cost_is_the_plans_training_hours_and_the_notebooks_seconds():
    rl = freshness.refresh_cost(REGISTRY.get("tables_7_3_7_4"), _record("tables_7_3_7_4"),
                                SMALL)
    assert rl.startswith("about ") and "CPU-hours of training" in rl and "`--plan`" in rl
    assert "its notebook took" in rl
    exact = freshness.refresh_cost(REGISTRY.get("table_7_1"), _record("table_7_1"), SMALL)
    assert exact.startswith("it trains nothing; its notebook took ")


def test_the_stale_note_holds_the_commit_what_changed_the_command_and_its_cost(monkeypatch):
    monkeypatch.setattr(freshness, "what_changed", lambda a, rec: "changed since X")
    note = freshness.stale_note(REGISTRY.get("table_6_7"), _record(), SMALL)
    assert note.startswith("> ⚠ **stale** at this checkout: made by commit `54ed652` on ")
    assert "changed since X. `make tables BUDGET=small OUT=results ONLY=table_6_7` " in note
    assert note.endswith("refreshes it (it trains nothing; its notebook took 1,944 s last time).")
