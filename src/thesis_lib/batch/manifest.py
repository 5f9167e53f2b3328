"""The manifest: ``<out>/<budget>/manifest.json``, one record per artefact's last run.

Each record holds the parameters, budget, seeds, git commit and dirty flag, package
versions, device, start/end time, duration, status, cache key and, for failures, the
cell and error; and, under ``training``, one record per training run the runner trained
(its worker and host, seconds, the step a resumed run started from, the error of a failed
one). The runner is its only writer and rewrites it atomically after every
finished notebook, so a killed batch leaves a manifest that is true of what completed.
"""

from __future__ import annotations

import json
import os
import subprocess
import warnings
from pathlib import Path
from typing import Any

from thesis_lib.outputs import write_json
from thesis_lib.paths import REPO_ROOT

MANIFEST = "manifest.json"


def git_state(root: Path = REPO_ROOT) -> dict[str, Any]:
    """The commit and whether the work tree differs from it (``None`` outside git)."""
    def git(*args: str) -> str | None:
        try:
            return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True,
                                  check=True, timeout=20).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return None

    commit = git("rev-parse", "HEAD")
    status = git("status", "--porcelain")
    return {"git_commit": commit, "git_dirty": None if status is None else bool(status)}


class Manifest:
    def __init__(self, budget_dir: Path):
        self.path = Path(budget_dir) / MANIFEST
        self.runs: dict[str, dict[str, Any]] = {}
        #: The training stage's record of each training run it trained, by run name.
        self.training: dict[str, dict[str, Any]] = {}
        if self.path.exists():
            try:
                data = json.loads(self.path.read_text())
                runs = data.get("runs")
                if not isinstance(runs, dict):
                    raise ValueError("no 'runs' mapping")
                self.runs = runs
                self.training = data.get("training") or {}
            except (ValueError, AttributeError) as e:  # edited by hand or another tool
                kept = self.path.with_suffix(".json.unreadable")
                os.replace(self.path, kept)
                warnings.warn(f"{self.path} was unreadable ({e}); moved it to {kept.name} "
                              "and starting a fresh manifest: every notebook reruns",
                              stacklevel=2)

    def is_cached(self, artefact: str, cache_key: str, final_dir: Path) -> bool:
        """Same key as the last successful run, and every file that run wrote still there."""
        r = self.runs.get(artefact)
        return bool(r and r.get("status") == "ok" and r.get("cache_key") == cache_key
                    and final_dir.is_dir()
                    and all((final_dir / f).exists() for f in r.get("outputs", [None])))

    def record(self, rec: dict[str, Any]) -> None:
        self.runs[rec["artefact"]] = rec
        self.save()

    def record_training(self, rec: dict[str, Any]) -> None:
        self.training[rec["run"]] = rec
        self.save()

    def save(self) -> None:
        write_json(self.path, {"runs": self.runs, "training": self.training})
