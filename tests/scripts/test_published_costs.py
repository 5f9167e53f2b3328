"""``scripts/published_costs.py``: the README's measured totals of a published run, read from
its manifest."""

from __future__ import annotations

import json

import repo_scripts


def _script():
    return repo_scripts.load("scripts/published_costs.py")


def _manifest(tmp_path, training: dict, runs: dict):
    (tmp_path / "manifest.json").write_text(json.dumps({"training": training, "runs": runs}))
    return tmp_path


def test_it_counts_cpu_hours_and_notebooks_but_not_failures(tmp_path):
    folder = _manifest(tmp_path, training={
        "a": {"status": "ok", "cpu_seconds": 3600, "seconds": 7200, "steps": 100},
        "b": {"status": "ok", "cpu_seconds": 1800, "seconds": 1800, "steps": 100},
        "c": {"status": "failed", "cpu_seconds": 36000, "seconds": 36000, "steps": 100},
    }, runs={
        "nb1": {"status": "ok", "seconds": 1800},
        "nb2": {"status": "failed", "seconds": 36000},
    })
    lines = _script().costs(folder, cores=2).splitlines()
    assert lines[2] == "| training runs | 2 | 1.5 | 2.5 |"
    assert lines[3] == "| notebooks | 1 | — | 0.5 |"
    # the least wall time uses the CPU-hours (a paused batch's wall time is not its cost)
    assert lines[4].endswith("| | | **1.0** |")
    assert lines[-1].startswith("No run was resumed")


def test_it_says_what_share_of_resumed_runs_it_counts(tmp_path):
    folder = _manifest(tmp_path, training={
        "a": {"status": "ok", "cpu_seconds": 60, "seconds": 60, "steps": 1000,
              "resumed_at": 750},
        "b": {"status": "ok", "cpu_seconds": 60, "seconds": 60, "steps": 1000},
    }, runs={})
    text = _script().costs(folder)
    assert "1 of the runs were resumed" in text
    assert "trained 25% of their steps" in text
