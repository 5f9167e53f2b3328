"""Load a script of the repository (``scripts/``, ``benchmarks/``), which is no package, as a
module, so tests can call its functions. Its folder joins ``sys.path``, as when it
runs as a script, so that it imports its siblings (``benchmarks/bench_tools.py``)."""

from __future__ import annotations

import importlib.util
import sys
from types import ModuleType

from thesis_lib.foundation.paths import REPO_ROOT


def load(path: str) -> ModuleType:
    """The module of the script at ``path``, relative to the repository root."""
    file = REPO_ROOT / path
    spec = importlib.util.spec_from_file_location(file.stem, file)
    module = importlib.util.module_from_spec(spec)
    folder = str(file.parent)
    if folder not in sys.path:
        sys.path.append(folder)
    spec.loader.exec_module(module)
    return module
