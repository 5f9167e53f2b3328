"""The manifest: ``<out>/<budget>/manifest.json``, one record per artefact's last run.

Each record holds the parameters, budget, seeds, git commit and dirty flag, package
versions, device, start/end time, duration, status, cache key and, for failures, the
cell and error; and, under ``training``, one record per training run the runner trained
(its worker and host, seconds, the step a resumed run started from, the error of a failed
one). The runner is its only writer and rewrites it atomically after every
finished notebook, so a killed batch leaves a manifest that is true of what completed.

A successful record also holds the size and sha256 of every output it swapped in
(``digests``): a result counts as cached only while each output is still whole, so a
truncated ``table.csv`` or an emptied ``table.md`` reruns its notebook. A manifest that cannot
be read at all is moved aside (``manifest.json.unreadable``); a single record that is not
what the runner writes (not an object, a field missing or of the wrong type) is moved to
``manifest.damaged.json`` with the reason, and only its artefact (or training run) reruns.

The manifest names its schema (``"schema"``, :data:`SCHEMA`). One written by a newer
workbook (a higher schema) is refused, untouched, with a message naming both versions;
top-level keys this version does not know are kept as they are at every save. A manifest
that cannot be written (a full disk) raises :class:`ManifestUnwritable`, naming the file
and the cause; the file on disk stays as it was (each save is atomic).
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import warnings
from pathlib import Path
from typing import Any

from thesis_lib.foundation.cache_damage import file_digest
from thesis_lib.foundation.outputs import write_json
from thesis_lib.foundation.paths import REPO_ROOT

MANIFEST = "manifest.json"
DAMAGED = "manifest.damaged.json"
#: The manifest's schema: raise it when a change would mislead an older reader.
SCHEMA = 1
_NUMBER = (int, float)
#: What each record must hold, and of which type (``None`` allowed where listed).
_RUN_FIELDS: dict[str, tuple[type, ...]] = {
    "artefact": (str,), "status": (str,), "cache_key": (str,), "params": (dict,),
    "seconds": _NUMBER,
}
_RUN_OPTIONAL: dict[str, tuple[type, ...]] = {
    "seeds": (list,), "outputs": (list,), "digests": (dict,), "claims": (dict, type(None)),
    "error": (dict, type(None)), "executed_notebook": (str,), "log": (str,),
}
_TRAINING_FIELDS: dict[str, tuple[type, ...]] = {"run": (str,), "status": (str,),
                                                 "seconds": _NUMBER}
_TRAINING_OPTIONAL: dict[str, tuple[type, ...]] = {"error": (dict, type(None)),
                                                   "cpu_seconds": (*_NUMBER, type(None))}


def digest(path: Path) -> dict[str, Any]:
    """Size and sha256 of an output: a file's bytes, or a folder's files (relative path
    and bytes, in sorted order)."""
    path = Path(path)
    if path.is_file():
        return file_digest(path)
    h, size = hashlib.sha256(), 0
    for f in sorted(p for p in path.rglob("*") if p.is_file()):
        data = f.read_bytes()
        size += len(data)
        h.update(str(f.relative_to(path)).encode() + b"\0")
        h.update(data)
    return {"size": size, "sha256": h.hexdigest()}


def record_problem(key: str, rec: Any, training: bool = False) -> str | None:
    """Why ``rec`` (filed under ``key``) is not a record the runner writes, or ``None``."""
    fields, optional = ((_TRAINING_FIELDS, _TRAINING_OPTIONAL) if training
                        else (_RUN_FIELDS, _RUN_OPTIONAL))
    if not isinstance(rec, dict):
        return f"not an object but {type(rec).__name__}"
    for name, types in (*fields.items(), *optional.items()):
        if name not in rec:
            if name in fields:
                return f"no field {name!r}"
            continue
        value = rec[name]
        if not isinstance(value, types) or isinstance(value, bool) and bool not in types:
            return f"field {name!r} is {type(value).__name__}, not {types[0].__name__}"
    if rec[("run" if training else "artefact")] != key:
        return f"filed under {key!r} but names {rec['run' if training else 'artefact']!r}"
    if rec["status"] not in ("ok", "failed"):
        return f"status {rec['status']!r} is neither 'ok' nor 'failed'"
    return None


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


class ManifestUnwritable(RuntimeError):
    """The manifest could not be saved (a full disk, a read-only folder): the batch stops."""


class ManifestTooNew(RuntimeError):
    """The manifest was written by a newer workbook (a higher :data:`SCHEMA`)."""


class Manifest:
    def __init__(self, budget_dir: Path):
        self.path = Path(budget_dir) / MANIFEST
        self.runs: dict[str, dict[str, Any]] = {}
        #: The training stage's record of each training run it trained, by run name.
        self.training: dict[str, dict[str, Any]] = {}
        #: Top-level keys this version does not know, kept as they are.
        self.extra: dict[str, Any] = {}
        if self.path.exists():
            try:
                data = json.loads(self.path.read_text())
                self._check_schema(data)
                runs = data.get("runs")
                if not isinstance(runs, dict):
                    raise ValueError("no 'runs' mapping")
                training = data.get("training") or {}
                if not isinstance(training, dict):
                    raise ValueError("'training' is not a mapping")
                self.runs = self._whole(runs, training=False)
                self.training = self._whole(training, training=True)
                self.extra = {k: v for k, v in data.items()
                              if k not in ("runs", "training", "schema")}
            except (ValueError, AttributeError) as e:  # edited by hand or another tool
                kept = self.path.with_suffix(".json.unreadable")
                os.replace(self.path, kept)
                warnings.warn(f"{self.path} was unreadable ({e}); moved it to {kept.name} "
                              "and starting a fresh manifest: every notebook reruns",
                              stacklevel=2)

    def _check_schema(self, data: Any) -> None:
        """:class:`ManifestTooNew` when ``data`` names a schema above :data:`SCHEMA`;
        ValueError (unreadable) when it names no whole number."""
        if not isinstance(data, dict):
            return  # unreadable: the caller says so
        schema = data.get("schema", 1)
        if not isinstance(schema, int) or isinstance(schema, bool) or schema < 1:
            raise ValueError(f"'schema' is {schema!r}, not a version number")
        if schema > SCHEMA:
            raise ManifestTooNew(
                f"{self.path} has schema {schema}, written by a newer thesis-workbook (this one "
                f"reads schema {SCHEMA} and would lose what it does not know): run this batch "
                "with that newer version, or pass another --out; nothing was changed")

    def _whole(self, records: dict[str, Any], training: bool) -> dict[str, dict[str, Any]]:
        """``records`` less the damaged ones, which go to :data:`DAMAGED` with a warning."""
        bad = {k: why for k, rec in records.items()
               if (why := record_problem(k, rec, training))}
        if bad:
            kept_path = self.path.with_name(DAMAGED)
            try:
                kept = json.loads(kept_path.read_text()) if kept_path.exists() else []
                kept = kept if isinstance(kept, list) else []
            except ValueError:
                kept = []
            kept += [{"section": "training" if training else "runs", "key": k, "problem": why,
                      "record": records[k]} for k, why in bad.items()]
            write_json(kept_path, kept)
            warnings.warn(f"{self.path}: {len(bad)} damaged record(s) moved to {DAMAGED} and "
                          f"run again: " + "; ".join(f"{k}: {w}" for k, w in bad.items()),
                          stacklevel=3)
        return {k: rec for k, rec in records.items() if k not in bad}

    def is_cached(self, artefact: str, cache_key: str, final_dir: Path) -> bool:
        """Same key as the last successful run, and every output that run swapped in still
        there and whole (its size and sha256 as recorded)."""
        r = self.runs.get(artefact)
        digests = (r or {}).get("digests")
        if not (r and r["status"] == "ok" and r["cache_key"] == cache_key and final_dir.is_dir()
                and isinstance(digests, dict) and digests):
            return False
        return all((final_dir / name).exists() and digest(final_dir / name) == want
                   for name, want in digests.items())

    def record(self, rec: dict[str, Any]) -> None:
        self.runs[rec["artefact"]] = rec
        self.save()

    def record_training(self, rec: dict[str, Any]) -> None:
        self.training[rec["run"]] = rec
        self.save()

    def save(self) -> None:
        """Write the manifest atomically; :class:`ManifestUnwritable` when it cannot be."""
        try:
            write_json(self.path, {**self.extra, "schema": SCHEMA, "runs": self.runs,
                                   "training": self.training})
        except OSError as e:
            raise ManifestUnwritable(f"cannot write {self.path} ({e.strerror or e}"
                                     + (f", errno {e.errno}" if e.errno else "") + ")") from e
