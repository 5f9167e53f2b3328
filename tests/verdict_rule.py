"""The rule "a finding's check can return more than one verdict", watched over a test session.

:func:`install` (called by ``conftest.py`` before any test module is imported) wraps every
function defined in a findings module (``thesis_lib.experiments.<study>.findings``,
``tabulations.findings_<name>``, and the two pages that read the workbook itself,
``workbook.headline`` and ``workbook.full_settings``) in one that records the verdict it
returns (a ``bool``: holds / fails; an :class:`~thesis_lib.statistics.evidence.Outcome`: its
verdict), wherever it is called from: a test calling it directly, a claims builder's
``partial``, :func:`~thesis_lib.statistics.claims.evaluate`. Names a findings module imported
from another are rebound to the wrapper too.

Which functions are a *finding's* check: every check a ``Claim(..., kind="finding")`` of a
findings module binds (read from the modules' source, so a builder no test calls counts
too: :func:`finding_checks`), and every check of a finding ``Claim`` built during the
session (its ``__post_init__`` is watched). ``tests/test_verdict_rule.py`` then asserts that
each was seen returning at least two verdicts.
"""

from __future__ import annotations

import ast
import functools
import importlib
import inspect
import pkgutil
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

#: function ("module.qualname") → the verdicts it returned during the session
SEEN: dict[str, set[str]] = {}
#: the checks of the finding claims built during the session ("module.qualname")
BUILT: set[str] = set()
#: the test files whose every test must run for the rule to be judged, and whether they did
SCOPE = ("experiments", "statistics", "workbook")
STATE: dict[str, Any] = {"installed": False, "initial": None, "complete": False, "why": ""}
_MARK = "__verdict_rule__"


def findings_modules() -> list[ModuleType]:
    """Every findings module, and the workbook's two pages that build claims."""
    from thesis_lib import experiments

    names = [info.name for info in pkgutil.walk_packages(experiments.__path__,
                                                         f"{experiments.__name__}.")
             if info.name.rpartition(".")[2].startswith("findings")]
    return [importlib.import_module(n) for n in
            (*names, "thesis_lib.workbook.headline", "thesis_lib.workbook.full_settings")]


def verdict_of(result: Any) -> str | None:
    """The verdict a check's return value reads as, or None for any other value."""
    from thesis_lib.statistics.evidence import FAILS, HOLDS, Outcome

    if isinstance(result, Outcome):
        return result.verdict
    if isinstance(result, (bool, np.bool_)):
        return HOLDS if result else FAILS
    return None


def _name(fn: Any) -> str:
    return f"{fn.__module__}.{fn.__qualname__}"


def _recording(fn: Any) -> Any:
    name = _name(fn)

    @functools.wraps(fn)
    def recording(*args: Any, **kwargs: Any) -> Any:
        result = fn(*args, **kwargs)
        verdict = verdict_of(result)
        if verdict is not None:
            SEEN.setdefault(name, set()).add(verdict)
        return result

    setattr(recording, _MARK, name)
    return recording


def install() -> None:
    """Wrap the findings modules' functions and watch the finding claims built (once)."""
    if STATE["installed"]:
        return
    from thesis_lib.statistics import claims

    modules = findings_modules()
    wrapped: dict[int, Any] = {}
    for m in modules:
        for attr, fn in list(vars(m).items()):
            if inspect.isfunction(fn) and fn.__module__ == m.__name__ and \
                    not hasattr(fn, _MARK):
                wrapped[id(fn)] = _recording(fn)
                setattr(m, attr, wrapped[id(fn)])
    for m in modules:  # a function one findings module imported from another
        for attr, value in list(vars(m).items()):
            if id(value) in wrapped:
                setattr(m, attr, wrapped[id(value)])
    watched = claims.Claim.__post_init__

    def post_init(self: Any) -> None:
        watched(self)
        fn = claims.check_function(self.check)
        if self.kind == claims.FINDING and hasattr(fn, _MARK):
            BUILT.add(getattr(fn, _MARK))

    claims.Claim.__post_init__ = post_init
    STATE["installed"] = True


def _kind(call: ast.Call) -> str | None:
    for k in call.keywords:
        if k.arg == "kind":
            if isinstance(k.value, ast.Constant):
                return k.value.value
            if isinstance(k.value, ast.Name):
                return {"FINDING": "finding", "CONSISTENCY": "consistency"}.get(k.value.id)
    return None


def _check(call: ast.Call) -> ast.expr | None:
    node = call.args[2] if len(call.args) > 2 else next(
        (k.value for k in call.keywords if k.arg == "check"), None)
    while isinstance(node, ast.Call) and (
            isinstance(node.func, ast.Name) and node.func.id == "partial"
            or isinstance(node.func, ast.Attribute) and node.func.attr == "partial") \
            and node.args:
        node = node.args[0]
    return node


def finding_checks() -> dict[str, str]:
    """``{"module.qualname": where}``: the function every ``Claim(..., kind="finding")`` in
    a findings module's source binds as its check (directly or through ``partial``), resolved
    in that module; ``where`` is the file and line of the claim."""
    found = {}
    for m in findings_modules():
        path = Path(m.__file__)
        for node in ast.walk(ast.parse(path.read_text())):
            if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                    and node.func.id == "Claim" and _kind(node) == "finding"):
                continue
            check = _check(node)
            target: Any = None
            if isinstance(check, ast.Name):
                target = getattr(m, check.id, None)
            elif isinstance(check, ast.Attribute) and isinstance(check.value, ast.Name):
                target = getattr(getattr(m, check.value.id, None), check.attr, None)
            if callable(target):
                fn = inspect.unwrap(target)
                found.setdefault(_name(fn), f"{path.name}:{node.lineno}")
    return found


def single_verdict(checks: dict[str, str], seen: dict[str, set[str]]) -> dict[str, list[str]]:
    """The ``checks`` (name → where) that ``seen`` (name → verdicts) never saw return two
    different verdicts, each with what it did return (``[]``: never called)."""
    return {f"{name} ({where})": sorted(seen.get(name, ())) for name, where in
            sorted(checks.items()) if len(seen.get(name, ())) < 2}


def collection_started(items: list[Any], tests_root: Path) -> None:
    """Before any deselection (``-k``, ``-m``, ``--deselect``, ``--lf``): the tests the
    session found under :data:`SCOPE` of ``tests_root``."""
    STATE["initial"] = {i.nodeid for i in items if _in_scope(i, tests_root)}


def collection_finished(items: list[Any], tests_root: Path) -> None:
    """After deselection: whether every test of every test file under :data:`SCOPE` is
    still there (else the rule is not judged: ``STATE['why']``)."""
    final = {i.nodeid for i in items if _in_scope(i, tests_root)}
    files = {Path(str(i.path)) for i in items}
    wanted = {p for d in SCOPE for p in (tests_root / d).rglob("test_*.py")}
    missing = sorted(str(p.relative_to(tests_root)) for p in wanted - files)
    dropped = (STATE["initial"] or set()) - final
    if missing:
        STATE["why"] = f"not every findings test file collected (e.g. {missing[0]})"
    elif dropped:
        STATE["why"] = f"{len(dropped)} findings tests deselected (-k, -m, --lf, --deselect)"
    else:
        STATE["complete"] = True


def _in_scope(item: Any, tests_root: Path) -> bool:
    path = Path(str(item.path))
    return path.is_relative_to(tests_root) and path.relative_to(tests_root).parts[0] in SCOPE
