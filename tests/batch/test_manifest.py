"""The manifest's schema and its saves: a newer schema is refused untouched, keys this version
does not know are kept, and a save that cannot be written names the file and the cause."""

from __future__ import annotations

import errno
import json
import os
from pathlib import Path

import pytest

from thesis_lib.batch import manifest as manifest_module
from thesis_lib.batch import runner
from thesis_lib.batch.manifest import (
    SCHEMA,
    Manifest,
    ManifestTooNew,
    ManifestUnwritable,
)
from thesis_lib.run import main


def _good(artefact: str) -> dict:
    return {"artefact": artefact, "status": "ok", "cache_key": "k", "params": {},
            "seconds": 1.0}


def test_a_newer_schema_is_refused_and_left_as_it_is(tmp_path):
    path = tmp_path / "manifest.json"
    text = json.dumps({"schema": SCHEMA + 1, "runs": {}, "training": {}, "lineage": [1]})
    path.write_text(text)
    with pytest.raises(ManifestTooNew, match=rf"schema {SCHEMA + 1}.*newer.*--out"):
        Manifest(tmp_path)
    assert path.read_text() == text and [p.name for p in tmp_path.iterdir()] == [path.name]


def test_the_cli_refuses_a_newer_manifest_in_one_line(tmp_path, capsys):
    budget = tmp_path / "smoke"
    budget.mkdir()
    text = json.dumps({"schema": SCHEMA + 1, "runs": {}})
    (budget / "manifest.json").write_text(text)
    assert main(["--only", "table_7_1", "--out", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "newer thesis-workbook" in err and "Traceback" not in err and len(err) < 1500
    assert (budget / "manifest.json").read_text() == text


def test_unknown_top_level_keys_are_kept_at_the_next_save(tmp_path):
    (tmp_path / "manifest.json").write_text(json.dumps(
        {"runs": {"a": _good("a")}, "training": {}, "lineage": {"from": "elsewhere"}}))
    m = Manifest(tmp_path)
    m.record(_good("b"))
    data = json.loads((tmp_path / "manifest.json").read_text())
    assert data["lineage"] == {"from": "elsewhere"} and set(data["runs"]) == {"a", "b"}
    assert data["schema"] == SCHEMA


@pytest.mark.parametrize("schema", ["2", 0, True, None])
def test_a_schema_that_is_no_version_is_unreadable(tmp_path, schema):
    (tmp_path / "manifest.json").write_text(json.dumps({"schema": schema, "runs": {}}))
    with pytest.warns(UserWarning, match="unreadable"):
        assert Manifest(tmp_path).runs == {}
    assert (tmp_path / "manifest.json.unreadable").exists()


def test_a_save_on_a_full_disk_names_the_file_and_leaves_it_whole(tmp_path, monkeypatch):
    m = Manifest(tmp_path)
    m.record(_good("a"))
    before = (tmp_path / "manifest.json").read_text()

    def full(path, obj):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(manifest_module, "write_json", full)
    with pytest.raises(ManifestUnwritable, match="manifest.json.*No space left on device"):
        m.record(_good("b"))
    assert (tmp_path / "manifest.json").read_text() == before


def test_a_full_disk_in_the_training_stage_ends_in_a_summary(tmp_path, monkeypatch, capsys):
    """The issue's case: a run fails, its record cannot be saved: no traceback, a summary
    naming the cause and how to resume, the manifest as it was."""
    from fake_notebooks import counter_artefact

    from thesis_lib.workbook.registry import Registry

    tests = Path(__file__).resolve().parents[1]  # the training children import fake_training
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(
        [str(tests), *filter(None, [os.environ.get("PYTHONPATH")])]))
    reg = Registry((counter_artefact(tmp_path),))
    out = tmp_path / "out"
    budget = out / "smoke"
    m = Manifest(budget)
    m.record(_good("older"))
    before = (budget / "manifest.json").read_text()
    real = manifest_module.write_json

    def full(path, obj):
        if path.name == "manifest.json":
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(path, obj)

    monkeypatch.setattr(manifest_module, "write_json", full)
    p = runner.plan("smoke", out, registry=reg, extra={"fail": True}, seeds=[0, 1])
    statuses = runner.execute_plan(p, jobs=1, quiet=True, registry=reg)
    assert statuses == {"counter": "failed"}
    err = " ".join(capsys.readouterr().err.split())  # the summary wraps its lines
    assert "Traceback" not in err
    assert "the batch stopped early" in err and "No space left on device" in err, err
    assert "manifest.json" in err and "to resume" in err
    assert "counter not recorded" in err
    assert (budget / "manifest.json").read_text() == before
