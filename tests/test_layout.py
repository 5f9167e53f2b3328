"""The house: which floor may import which, and no import circles.

Floors, bottom up; a library module imports only from its own floor and those below it,
every import statement counted (function-level and ``TYPE_CHECKING`` ones included):

- ``foundation`` (and the package root), then science (``models``, ``envs``, ``data``,
  ``world_models``, ``agents``, ``training``), then ``statistics``;
- ``experiments``: the studies (their trainers' cache keys cover what they import, so the
  registry, the runner or a plot can change freely) and their shared declarations;
- ``workbook`` (what a notebook calls at run time), then ``batch`` (the runner), then the
  command line (``run``, ``site``, ``animate``).

No two library modules import each other, directly or round a circle. A study imports no
other study's plots, and a study's trainers reach none of its plots, findings, declarations
or watch functions. A notebook imports the floors below the runner (and the runner's cost
estimate).
"""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from thesis_lib.foundation.cache import module_sources
from thesis_lib.foundation.paths import NOTEBOOKS_DIR, SRC_DIR

SCIENCE = ("models", "envs", "data", "world_models", "agents", "training")
#: Bottom up: a floor's name and the packages or modules (under ``thesis_lib``) on it.
FLOORS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("foundation", ("", "foundation")),  # "": the package root, thesis_lib/__init__.py
    ("science", SCIENCE),
    ("statistics", ("statistics",)),
    ("experiments", ("experiments",)),
    ("workbook", ("workbook",)),
    ("batch", ("batch",)),
    ("command line", ("run", "site", "animate")),
)
#: What a study's trainers never import: the study modules that only notebooks, the
#: registry and the animation read, and the declarations they are written in.
NOT_TRAINING = ("plots", "findings", "artefacts", "watch", "artefact", "watching")
UPPER = ("thesis_lib.batch", "thesis_lib.workbook", "thesis_lib.experiments", "thesis_lib.run",
         "thesis_lib.site", "thesis_lib.animate")


# ----- the import graph of a source tree ---------------------------------------------------
def library_modules(src: Path = SRC_DIR) -> dict[str, Path]:
    """Every module of the ``thesis_lib`` tree at ``src`` (a package by its ``__init__``)."""
    out = {}
    for f in sorted(src.rglob("*.py")):
        if "__pycache__" in f.parts:
            continue
        parts = list(f.relative_to(src).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(["thesis_lib", *parts])] = f
    return out


def _module_of(name: str, modules: dict[str, Path]) -> str | None:
    """The longest prefix of dotted ``name`` that is a library module."""
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        if ".".join(parts[:i]) in modules:
            return ".".join(parts[:i])
    return None


def imported(name: str, file: Path, modules: dict[str, Path]) -> set[str]:
    """The library modules ``file`` (module ``name``) imports, anywhere in it: ``from P
    import n`` imports module ``P.n`` when there is one, else ``P``."""
    pkg = name.split(".") if file.name == "__init__.py" else name.split(".")[:-1]
    out: set[str] = set()
    for node in ast.walk(ast.parse(file.read_text(), str(file))):
        if isinstance(node, ast.Import):
            out.update(m for a in node.names if (m := _module_of(a.name, modules)))
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join([*pkg[: len(pkg) - node.level + 1], *([base] if base else [])])
            if not base.startswith("thesis_lib"):
                continue
            for a in node.names:
                target = f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base
                if m := _module_of(target, modules):
                    out.add(m)
    out.discard(name)
    return out


def import_graph(src: Path = SRC_DIR) -> dict[str, set[str]]:
    modules = library_modules(src)
    return {name: imported(name, f, modules) for name, f in modules.items()}


def floor(name: str, floors=FLOORS) -> int | None:
    rel = name.removeprefix("thesis_lib").removeprefix(".")
    for i, (_, members) in enumerate(floors):
        if any(rel == m or (m and rel.startswith(m + ".")) for m in members):
            return i
    return None


def upward(graph: dict[str, set[str]], floors=FLOORS) -> list[str]:
    """``a -> b`` for every import of a module ``b`` on a floor above ``a``'s."""
    return sorted(f"{a} ({floors[floor(a, floors)][0]}) -> {b} ({floors[floor(b, floors)][0]})"
                  for a, targets in graph.items() for b in targets
                  if floor(a, floors) is not None and floor(b, floors) is not None
                  and floor(b, floors) > floor(a, floors))


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import circles: each strongly connected set of two or more modules (Tarjan),
    sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            scc = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                scc.append(w)
                if w == v:
                    break
            if len(scc) > 1:
                found.append(sorted(scc))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10_000))
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found)


def study_of(name: str) -> str | None:
    """The study package ``name`` belongs to (``thesis_lib.experiments.<study>``), if any."""
    parts = name.split(".")
    if len(parts) >= 3 and parts[1] == "experiments" and (
            SRC_DIR / "experiments" / parts[2]).is_dir():
        return ".".join(parts[:3])
    return None


GRAPH = import_graph()
STUDIES = sorted({s for m in GRAPH if (s := study_of(m))})


# ----- the library ---------------------------------------------------------------------------
def test_every_module_has_a_floor():
    assert [m for m in GRAPH if floor(m) is None] == []


def test_no_module_imports_a_floor_above_its_own():
    """Function-level and ``TYPE_CHECKING`` imports included."""
    assert upward(GRAPH) == []


def test_no_import_circles():
    """Not even through a function-level or type-only import."""
    assert circles(GRAPH) == []


def test_the_checks_catch_what_they_forbid():
    graph = {"thesis_lib.foundation.a": {"thesis_lib.workbook.b"},
             "thesis_lib.workbook.b": {"thesis_lib.foundation.a"},
             "thesis_lib.models.c": set()}
    assert upward(graph) == ["thesis_lib.foundation.a (foundation) -> thesis_lib.workbook.b "
                             "(workbook)"]
    assert circles(graph) == [["thesis_lib.foundation.a", "thesis_lib.workbook.b"]]


def test_a_type_only_or_function_level_import_counts(tmp_path):
    root = tmp_path / "thesis_lib"
    (root / "foundation").mkdir(parents=True)
    (root / "__init__.py").write_text("")
    (root / "foundation" / "__init__.py").write_text("")
    (root / "foundation" / "a.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
        "    from thesis_lib.foundation.b import B\n")
    (root / "foundation" / "b.py").write_text(
        "def f():\n    from thesis_lib.foundation import a\n")
    assert circles(import_graph(root)) == [["thesis_lib.foundation.a",
                                            "thesis_lib.foundation.b"]]


@pytest.mark.parametrize("study", STUDIES, ids=lambda s: s.rsplit(".", 1)[1])
def test_a_study_imports_no_other_studys_plots(study):
    theirs = [f"{s}.plots" for s in STUDIES if s != study]
    assert sorted(f"{m} -> {t}" for m, ts in GRAPH.items() if study_of(m) == study
                  for t in ts if t in theirs) == []


@pytest.mark.parametrize("study", STUDIES, ids=lambda s: s.rsplit(".", 1)[1])
def test_a_studys_trainers_key_none_of_its_plots_findings_or_declarations(study):
    """What the study package's ``__init__`` (its settings and trainers) imports, and so
    what its runs' cache keys hash: no plot, finding, artefact entry or watch function of
    any study, so editing one retrains nothing."""
    keyed = {str(p.relative_to(SRC_DIR)) for p in module_sources(study)}
    assert sorted(k for k in keyed if Path(k).stem in NOT_TRAINING) == []


def test_the_shared_declarations_of_the_studies_import_no_study():
    shared = [m for m in GRAPH if m.startswith("thesis_lib.experiments") and not study_of(m)]
    assert sorted(f"{m} -> {t}" for m in shared for t in GRAPH[m] if study_of(t)) == []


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
    science = [f"thesis_lib.{p}" for p in (*SCIENCE, "foundation", "statistics")]
    assert _fresh_import(science) == []


def test_experiments_import_without_the_runner_or_the_workbook():
    loaded = _fresh_import(["thesis_lib.experiments"])
    assert [m for m in loaded if not m.startswith("thesis_lib.experiments")] == []


# ----- the notebooks -------------------------------------------------------------------------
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


#: What a notebook may import: every floor below the runner, and the runner's estimate of
#: what training costs (Tables 7.3/7.4 show it for the models they leave out).
ALLOWED_IN_NOTEBOOKS = ("thesis_lib.workbook", "thesis_lib.experiments",
                        "thesis_lib.statistics", "thesis_lib.foundation",
                        *(f"thesis_lib.{p}" for p in SCIENCE), "thesis_lib.batch.costs")


@pytest.mark.parametrize("path", sorted(NOTEBOOKS_DIR.glob("*.ipynb")), ids=lambda p: p.stem)
def test_notebooks_import_modules_that_exist(path):
    """A module a notebook imports from is one of the library (a moved module is renamed in
    the notebooks too)."""
    modules = library_modules()
    bad = sorted(n for n in _notebook_imports(path) if n not in modules)
    assert bad == [], f"{path.name} imports {bad}"


@pytest.mark.parametrize("path", sorted(NOTEBOOKS_DIR.glob("*.ipynb")), ids=lambda p: p.stem)
def test_notebooks_import_below_the_runner_only(path):
    bad = sorted(n for n in _notebook_imports(path)
                 if not any(n == a or n.startswith(a + ".") for a in ALLOWED_IN_NOTEBOOKS))
    assert bad == [], f"{path.name} imports {bad}"
