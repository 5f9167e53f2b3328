"""The house: which floor may import which.

- science (``models``, ``envs``, ``data``, ``world_models``, ``agents``, ``training``) and the
  ``foundation`` import neither the workbook, nor the batch runner, nor the experiments;
- ``experiments`` import science, never the workbook or the batch runner (their trainers'
  cache keys cover only what they import, so the registry or the runner can change freely);
- a notebook imports ``thesis_lib.workbook``, the experiments and the science they name.
"""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from thesis_lib.foundation.paths import NOTEBOOKS_DIR, SRC_DIR

SCIENCE = ("models", "envs", "data", "world_models", "agents", "training")
FOUNDATION = ("foundation",)
UPPER = ("thesis_lib.batch", "thesis_lib.workbook", "thesis_lib.experiments", "thesis_lib.run",
         "thesis_lib.site")


def _files(*roots: str) -> list[Path]:
    out = []
    for root in roots:
        p = SRC_DIR / root
        out += [p.with_suffix(".py")] if p.with_suffix(".py").exists() else sorted(
            p.rglob("*.py"))
    return out


def _imported(file: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(file.read_text())):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
            names.update(f"{node.module}.{a.name}" for a in node.names)
    return {n for n in names if n.startswith("thesis_lib")}


def _upper(names: set[str], forbidden: tuple[str, ...]) -> list[str]:
    return sorted(n for n in names if any(n == f or n.startswith(f + ".") for f in forbidden))


@pytest.mark.parametrize("file", _files(*SCIENCE, *FOUNDATION),
                         ids=lambda p: str(p.relative_to(SRC_DIR)))
def test_science_names_no_upper_floor(file):
    """Every import statement, function-level ones included."""
    assert _upper(_imported(file), UPPER) == []


@pytest.mark.parametrize("file", _files("experiments"), ids=lambda p: p.name)
def test_experiments_never_import_the_runner_or_the_workbook(file):
    assert _upper(_imported(file), ("thesis_lib.batch", "thesis_lib.run", "thesis_lib.site",
                                    "thesis_lib.workbook")) == []


def _fresh_import(modules: list[str]) -> list[str]:
    """Import ``modules`` (and every submodule of a package) in a fresh interpreter; the
    upper-floor modules that got imported."""
    code = f"""
import importlib, pkgutil, sys
for name in {modules!r}:
    m = importlib.import_module(name)
    for info in pkgutil.walk_packages(getattr(m, "__path__", []), name + "."):
        if not info.name.endswith("__main__"):
            importlib.import_module(info.name)
print("\\n".join(k for k in sys.modules if k.startswith({UPPER!r})))
"""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(SRC_DIR.parent), os.environ.get("PYTHONPATH", "")])}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, timeout=300)
    assert out.returncode == 0, out.stderr
    return [line for line in out.stdout.splitlines() if line]


def test_science_imports_alone_in_a_fresh_interpreter():
    science = [f"thesis_lib.{p}" for p in (*SCIENCE, *FOUNDATION)]
    assert _fresh_import(science) == []


def test_experiments_import_without_the_runner_or_the_workbook():
    loaded = _fresh_import(["thesis_lib.experiments"])
    assert [m for m in loaded if not m.startswith("thesis_lib.experiments")] == []


def _notebook_imports(path: Path) -> set[str]:
    nb = json.loads(path.read_text())
    names = set()
    for cell in nb["cells"]:
        if cell["cell_type"] == "code":
            src = "".join(cell["source"])
            names |= _imported_source(src)
    return names


def _imported_source(src: str) -> set[str]:
    tree = ast.parse("\n".join(line for line in src.splitlines()
                               if not line.lstrip().startswith(("%", "!"))))
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module == "thesis_lib":
            out.update(f"thesis_lib.{a.name}" for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
    return {n for n in out if n.startswith("thesis_lib")}


ALLOWED_IN_NOTEBOOKS = ("thesis_lib.workbook", "thesis_lib.experiments",
                        *(f"thesis_lib.{p}" for p in SCIENCE))


@pytest.mark.parametrize("path", sorted(NOTEBOOKS_DIR.glob("*.ipynb")), ids=lambda p: p.stem)
def test_notebooks_import_the_workbook_experiments_and_science_only(path):
    bad = sorted(n for n in _notebook_imports(path)
                 if not any(n == a or n.startswith(a + ".") for a in ALLOWED_IN_NOTEBOOKS))
    assert bad == [], f"{path.name} imports {bad}"
