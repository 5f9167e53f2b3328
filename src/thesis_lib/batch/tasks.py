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

from thesis_lib.experiments.artefact import Artefact
from thesis_lib.foundation.cache import hash_files
from thesis_lib.foundation.paths import REPO_ROOT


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


def cache_key(artefact: Artefact, params: dict[str, Any], lib_hash: str) -> str:
    h = hashlib.sha256()
    h.update(json.dumps(params, sort_keys=True).encode())
    h.update(lib_hash.encode())
    files = [artefact.path, REPO_ROOT / "environment.txt",
             *(REPO_ROOT / d for d in artefact.data)]
    hash_files(h, files, REPO_ROOT)
    return h.hexdigest()[:20]


def make_task(artefact: Artefact, params: dict[str, Any], out_root: Path, lib_hash: str,
              torch_threads: int = 1) -> Task:
    return Task(artefact.id, str(artefact.path), params, params["budget"],
                str(Path(out_root).resolve()), cache_key(artefact, params, lib_hash),
                torch_threads)
