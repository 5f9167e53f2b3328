"""What the runner runs: a :class:`Task` per artefact and the key that decides caching.

A task is skipped when its cache key equals the key of its last successful run. The key
covers everything a result depends on: the notebook, its validated parameters, the content
of the library code the notebook imports (transitively: :func:`notebook_sources`), the
artefact's data files and the pinned environment. Code the notebook does not import (the
runner itself, the site, another study's plots) is not in it, and neither is where code
lives: moving a module keeps every key (:func:`thesis_lib.foundation.cache.content_hash`).
"""

from __future__ import annotations

import ast
import functools
import hashlib
import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from thesis_lib.experiments.artefact import Artefact
from thesis_lib.foundation.cache import (
    code_sources,
    content_hash,
    hash_files,
    imported_modules,
    source_digests,
)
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


def _cells(path: Path) -> list[tuple[str, str]]:
    """A notebook's cells as (type, source), IPython's ``%`` and ``!`` lines blanked."""
    nb = json.loads(Path(path).read_text())
    out = []
    for cell in nb["cells"]:
        src = "".join(cell["source"])
        if cell["cell_type"] == "code":
            src = "\n".join("" if line.lstrip().startswith(("%", "!")) else line
                            for line in src.splitlines())
        out.append((cell["cell_type"], src))
    return out


def notebook_imports(path: Path) -> tuple[str, ...]:
    """The library modules a notebook's code cells import (a cell that does not parse
    imports nothing; executing it fails anyway)."""
    names: set[str] = set()
    for kind, src in _cells(path):
        if kind == "code":
            try:
                names |= imported_modules(ast.parse(src))
            except SyntaxError:
                continue
    return tuple(sorted(names))


@functools.cache
def notebook_sources(path: Path) -> tuple[Path, ...]:
    """The library files a notebook's results depend on: those its imports execute, less
    the foundation's bookkeeping (:func:`~thesis_lib.foundation.cache.code_sources`)."""
    return code_sources(*notebook_imports(path))


def notebook_hash(path: Path) -> str:
    """What a notebook runs: its cells (code as syntax trees without the library's imports,
    so a module's move keeps it; text as written) and the content of the library code it
    imports, docstrings included (a notebook may show them)."""
    h = hashlib.sha256()
    for kind, src in _cells(path):
        h.update(kind.encode() + b"\0")
        try:
            digests = source_digests(src, docstrings=True) if kind == "code" else None
        except SyntaxError:
            digests = None
        h.update(json.dumps([list(digests[0]), sorted(digests[1])]).encode() if digests
                 else src.encode())
        h.update(b"\0")
    h.update(content_hash(notebook_sources(Path(path)), docstrings=True).encode())
    return h.hexdigest()


def cache_key(artefact: Artefact, params: dict[str, Any]) -> str:
    """The key of ``artefact``'s notebook run with validated ``params`` (module docstring)."""
    h = hashlib.sha256()
    h.update(json.dumps(params, sort_keys=True).encode())
    h.update(notebook_hash(artefact.path).encode())
    files = [REPO_ROOT / "environment.txt", *(REPO_ROOT / d for d in artefact.data)]
    hash_files(h, files, REPO_ROOT)
    return h.hexdigest()[:20]


def make_task(artefact: Artefact, params: dict[str, Any], out_root: Path,
              torch_threads: int = 1) -> Task:
    return Task(artefact.id, str(artefact.path), params, params["budget"],
                str(Path(out_root).resolve()), cache_key(artefact, params), torch_threads)
