"""What the runner runs: a :class:`Task` per artefact and the key that decides caching.

A task is skipped when its cache key equals the key of its last successful run. The key
covers everything a result depends on: the notebook, its validated parameters, the
library's source, the artefact's data files and the pinned environment.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from thesis_lib.paths import REPO_ROOT, SRC_DIR
from thesis_lib.registry import Artefact


@dataclass(frozen=True)
class Task:
    artefact: str
    notebook: str  # absolute path of the source notebook
    params: dict[str, Any]  # validated, complete
    budget: str
    out_root: str  # absolute; results go to <out_root>/<budget>/<artefact>/
    cache_key: str
    torch_threads: int = 1

    @property
    def budget_dir(self) -> Path:
        return Path(self.out_root) / self.budget

    @property
    def final_dir(self) -> Path:
        return self.budget_dir / self.artefact

    @property
    def executed_notebook(self) -> Path:
        return self.final_dir / f"{self.artefact}.ipynb"

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _hash_files(h: hashlib._Hash, paths: list[Path], root: Path) -> None:
    for p in sorted(paths):
        h.update(str(p.relative_to(root) if p.is_relative_to(root) else p).encode())
        h.update(b"\0")
        h.update(p.read_bytes() if p.exists() else b"<missing>")
        h.update(b"\0")


def library_hash(*parts: str) -> str:
    """A digest of the library's source: every ``.py`` and C++ kernel under
    ``src/thesis_lib``, or only under ``parts`` (files or folders relative to it), for
    caches that depend on a few modules only."""
    h = hashlib.sha256()
    roots = [SRC_DIR / p for p in parts] or [SRC_DIR]
    files = [p for root in roots for p in
             ([root] if root.is_file() else
              [f for pattern in ("*.py", "*.cpp") for f in root.rglob(pattern)])
             if "__pycache__" not in p.parts]
    _hash_files(h, sorted(files), SRC_DIR)
    return h.hexdigest()


def cache_key(artefact: Artefact, params: dict[str, Any], lib_hash: str) -> str:
    h = hashlib.sha256()
    h.update(json.dumps(params, sort_keys=True).encode())
    h.update(lib_hash.encode())
    files = [artefact.path, REPO_ROOT / "environment.txt",
             *(REPO_ROOT / d for d in artefact.data)]
    _hash_files(h, files, REPO_ROOT)
    return h.hexdigest()[:20]


def make_task(artefact: Artefact, params: dict[str, Any], out_root: Path, lib_hash: str,
              torch_threads: int = 1) -> Task:
    return Task(artefact.id, str(artefact.path), params, params["budget"],
                str(Path(out_root).resolve()), cache_key(artefact, params, lib_hash),
                torch_threads)
