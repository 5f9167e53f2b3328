"""Train once, keep the result: the one cache every trainer of the workbook uses.

A trained model (or a finished table row) is kept under a *stem*, a path without suffix,
beside which live

- ``<stem>.json``: the run's key, its settings and, once finished, ``"finished": true``
  with whatever the trainer records (training time, the device, a result row);
- ``<stem>_parts/``: resumable pieces while it trains (the last epoch, the latest SB3 or
  DreamerV3 model and replay buffer), dropped when it finishes;
- ``<stem>.lock``: held while the run is checked or trained, so that two notebooks that
  need the same model train it once;
- the trainer's own outputs (``<stem>.pt``, ``<stem>.zip``, ...), written atomically
  *before* the JSON says ``finished``.

The key hashes the settings and the *content* of the library code the trainer really
depends on, which is derived from the imports of the trainer's module
(:func:`module_sources`), not typed by hand: an edit to what a module the trainer imports
computes retrains, an edit elsewhere (another chapter, the runner, a notebook) keeps the
model. Content, not files (:func:`code_digests`): each top-level statement's syntax tree,
without docstrings, comments or the imports of library modules, and without the file it
sits in, so moving or renaming a module, or a function from one module to another, keeps
every key. The foundation's bookkeeping modules
(:data:`BOOKKEEPING`: this cache and its damage checks, settings, paths, outputs, progress,
declarations, file locks) are left out of the hash: they record, locate and validate a run
but compute none of it, and the values they validate are in the key already. Without that,
adding a budget or a cache feature would retrain every model of the workbook.

    run = CachedRun.keyed(folder, "fallingball-cglstm-s0", settings, [__name__])
    with run.locked():
        if not run.finished():
            run.begin()
            ... train, resuming from run.parts ...
            atomic_write(run.path(".pt"), ...)
            run.finish(train_seconds=...)

Damaged entries heal (:mod:`thesis_lib.foundation.cache_damage`): :meth:`CachedRun.finish` records
each declared output's size and sha256 in the JSON, :meth:`CachedRun.finished` checks them
(older entries: zip outputs by their CRC), and :meth:`CachedRun.begin` checks the parts it
would resume from. A JSON that does not parse, or a file gone, cut short or changed, is set
aside into ``<stem>.damaged-<UTC time>/`` (``<stem>_parts.damaged-<UTC time>/``), kept for
inspection, with one :class:`~thesis_lib.foundation.cache_damage.DamagedCache` warning naming it,
and the run is rebuilt.
"""

from __future__ import annotations

import ast
import dataclasses
import functools
import hashlib
import json
import os
import shutil
import socket
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from thesis_lib.foundation.cache_damage import (
    entry_damage,
    file_digest,
    parts_damage,
    read_meta,
    set_aside,
)
from thesis_lib.foundation.locking import require_fcntl
from thesis_lib.foundation.outputs import write_json
from thesis_lib.foundation.paths import SRC_DIR

fcntl = require_fcntl()  # Windows: UnsupportedPlatform, naming the fix

PACKAGE = "thesis_lib"
#: Set by the batch runner for notebooks that run after its training stage: a folder under
#: which a run must already be trained. A run there that would start training raises
#: :class:`NotTrained` instead, naming it (a training run the notebook did not declare).
TRAINED_ONLY_ENV = "THESIS_TRAINED_ONLY"
#: Files that modules read besides their imports (the causal CGLSTM's C++ kernels); a test
#: checks that every listed path exists, so a rename cannot drop one from a key silently.
DATA_SOURCES: Mapping[str, tuple[str, ...]] = {
    "thesis_lib.models.cosine_gate": ("models/csrc/cosine_gate.cpp",),
}

#: Modules whose edits keep every trained model: they compute nothing a run's numbers depend
#: on (what they validate, the settings, is hashed as values). A test checks that they import
#: no science module, so leaving them out can hide no dependency.
BOOKKEEPING: frozenset[str] = frozenset({
    PACKAGE,
    "thesis_lib.foundation",
    "thesis_lib.foundation.cache",
    "thesis_lib.foundation.cache_damage",
    "thesis_lib.foundation.outputs",
    "thesis_lib.foundation.locking",
    "thesis_lib.foundation.paths",
    "thesis_lib.foundation.progress",
    "thesis_lib.foundation.settings",
    "thesis_lib.foundation.training_runs",
})


# ----- hashing files ------------------------------------------------------------------------
def hash_files(h: Any, paths: Iterable[Path], root: Path) -> None:
    """Feed each file's path (relative to ``root``) and bytes into the hash ``h``."""
    for p in sorted(paths):
        h.update(str(p.relative_to(root) if p.is_relative_to(root) else p).encode())
        h.update(b"\0")
        h.update(p.read_bytes() if p.exists() else b"<missing>")
        h.update(b"\0")


# ----- which files a module depends on --------------------------------------------------------
def module_file(name: str) -> Path | None:
    """The source file of library module ``name`` (a package's ``__init__.py``), or None
    when ``name`` is no module (e.g. a class imported with ``from pkg import Class``)."""
    parts = name.split(".")[1:]
    if not parts:  # the package itself
        return SRC_DIR / "__init__.py"
    rel = Path(*parts)
    for cand in (SRC_DIR / rel.with_suffix(".py"), SRC_DIR / rel / "__init__.py"):
        if cand.is_file():
            return cand
    return None


def _imports(name: str, file: Path) -> set[str]:
    """The library modules that ``file`` (module ``name``) imports, anywhere in it."""
    return imported_modules(ast.parse(file.read_text(), str(file)), name,
                            is_package=file.name == "__init__.py")


def imported_modules(tree: ast.AST, name: str = "__main__", is_package: bool = False
                     ) -> set[str]:
    """The library modules that the code ``tree`` (of module ``name``) imports, anywhere in
    it: ``import thesis_lib.x``, ``from thesis_lib.x import y`` (and ``thesis_lib.x.y`` when
    ``y`` is a module), relative imports resolved against ``name``."""
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.split(".")[0] == PACKAGE)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: resolve against this module's package
                pkg = name.split(".") if is_package else name.split(".")[:-1]
                pkg = pkg[: len(pkg) - node.level + 1]
                base = ".".join([*pkg, *([base] if base else [])])
            if base.split(".")[0] != PACKAGE:
                continue
            out.add(base)
            # `from thesis_lib.x import y`: y may be a submodule
            out.update(f"{base}.{a.name}" for a in node.names
                       if module_file(f"{base}.{a.name}") is not None)
    return out


@functools.cache
def module_sources(*modules: str) -> tuple[Path, ...]:
    """The library files that importing ``modules`` executes: each module, every library
    module it imports (transitively, function-level imports included), their packages'
    ``__init__.py``, and the files of :data:`DATA_SOURCES`. A name that resolves to no file
    is an error, so a renamed module cannot silently fall out of a key. Computed once per
    process."""
    seen: dict[str, Path] = {}
    todo = list(modules)
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        file = module_file(name)
        if file is None:
            raise ModuleNotFoundError(f"{name!r} is not a module of {PACKAGE} "
                                      f"(no file under {SRC_DIR})")
        seen[name] = file
        parts = name.split(".")
        todo.extend(".".join(parts[:i]) for i in range(1, len(parts)))  # parent packages
        todo.extend(_imports(name, file))
    files = set(seen.values())
    for name in seen:
        files.update(SRC_DIR / rel for rel in DATA_SOURCES.get(name, ()))
    return tuple(sorted(files))


def _is_library_import(node: ast.stmt) -> bool:
    if isinstance(node, ast.Import):
        return all(a.name.split(".")[0] == PACKAGE for a in node.names)
    if isinstance(node, ast.ImportFrom):
        return bool(node.level) or (node.module or "").split(".")[0] == PACKAGE
    return False


def _is_type_checking_block(node: ast.stmt) -> bool:
    test = node.test if isinstance(node, ast.If) else None
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _docstring(node: ast.AST) -> bool:
    return (isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)
            and isinstance(node.value.value, str))


def _normalised(tree: ast.Module, docstrings: bool) -> ast.Module:
    """``tree`` without the library's imports inside functions and classes (where code
    lives) and, unless ``docstrings``, without docstrings; a body left empty holds a pass."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Module):
            continue
        for attr in ("body", "orelse", "finalbody"):
            body = getattr(node, attr, None)
            if not isinstance(body, list) or not body or not isinstance(body[0], ast.AST):
                continue
            kept = [n for n in body if not _is_library_import(n)]
            if (not docstrings and kept and attr == "body" and _docstring(kept[0])
                    and isinstance(node, (ast.ClassDef, ast.FunctionDef,
                                          ast.AsyncFunctionDef))):
                kept = kept[1:]
            if len(kept) != len(body):
                setattr(node, attr, kept or [ast.Pass()])
    if not docstrings and tree.body and _docstring(tree.body[0]):
        tree.body = tree.body[1:]
    return tree


def code_digests(file: Path, docstrings: bool = False) -> tuple[tuple[str, ...], frozenset[str]]:
    """What a library file computes, apart from where it sits: the sha256 of each top-level
    statement's syntax tree (``ast.dump``: no comments, no layout, no line numbers; without
    docstrings unless ``docstrings``), and apart from them the file's imports of modules
    outside the library (a set: the same ``import numpy as np`` in two files is one).
    Imports of library modules, ``__all__`` and ``if TYPE_CHECKING:`` blocks are left out:
    they say where code lives, not what it computes, and the code they name is hashed where
    it is defined. A C++ kernel (not Python) is its bytes."""
    if file.suffix != ".py":
        return (hashlib.sha256(file.read_bytes()).hexdigest(),), frozenset()
    return source_digests(file.read_text(), docstrings, str(file))


@functools.lru_cache(maxsize=4096)
def source_digests(source: str, docstrings: bool = False, where: str = "<source>"
                   ) -> tuple[tuple[str, ...], frozenset[str]]:
    """:func:`code_digests` of Python ``source`` (cached by its text)."""
    tree = _normalised(ast.parse(source, where), docstrings)
    statements, external = [], set()
    for node in tree.body:
        if _is_library_import(node) or _is_type_checking_block(node):
            continue
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            external.add(ast.dump(node))
        elif not (isinstance(node, ast.Assign) and [ast.dump(t) for t in node.targets]
                  == [ast.dump(ast.Name("__all__", ast.Store()))]):
            statements.append(hashlib.sha256(ast.dump(node).encode()).hexdigest())
    return tuple(statements), frozenset(external)


def content_hash(files: Iterable[Path], docstrings: bool = False) -> str:
    """A digest of what ``files`` compute (:func:`code_digests`), independent of their paths
    and of how their statements are spread over them: the multiset of statement digests and
    the set of external imports, each sorted. A missing file hashes as missing."""
    statements: list[str] = []
    external: set[str] = set()
    for f in files:
        if not f.exists():
            statements.append(f"<missing {f.name}>")
            continue
        s, e = code_digests(f, docstrings)
        statements += s
        external |= e
    blob = json.dumps([sorted(statements), sorted(external)])
    return hashlib.sha256(blob.encode()).hexdigest()


def code_sources(*modules: str) -> tuple[Path, ...]:
    """:func:`module_sources` less the :data:`BOOKKEEPING` modules' files: the code whose
    content a key covers."""
    skip = {module_file(name) for name in BOOKKEEPING}
    return tuple(p for p in module_sources(*modules) if p not in skip)


@functools.cache
def sources_hash(*modules: str) -> str:
    """The :func:`content_hash` of :func:`code_sources`, once per process: an edit mid-run
    must not change a running job's keys."""
    return content_hash(code_sources(*modules))


def module_hashes(*modules: str) -> dict[str, str]:
    """Each module's own content (:func:`content_hash` of its file alone)."""
    return {m: content_hash([f]) for m in modules if (f := module_file(m)) is not None}


@functools.cache
def _by_content() -> dict[str, str]:
    """Every library module's name by its content, once per process."""
    names = [".".join([PACKAGE, *f.relative_to(SRC_DIR).with_suffix("").parts])
             .removesuffix(".__init__") for f in SRC_DIR.rglob("*.py")
             if "__pycache__" not in f.parts]
    return {h: m for m, h in module_hashes(*names).items()}


def relocated(module: str, content: str | None) -> str | None:
    """Where library ``module`` is now: itself when it exists, else the module whose content
    is ``content`` (a moved or renamed file), else None."""
    if module_file(module) is not None:
        return module
    return _by_content().get(content) if content else None


def class_modules(*objects: Any) -> tuple[str, ...]:
    """The library modules that define the classes of ``objects`` and of the environments
    they wrap (``.env`` chains of gymnasium wrappers), and of the classes those inherit
    from: what an env-trained model depends on beside its trainer. Classes from outside the
    library are left out (their versions are pinned in ``environment.txt``)."""
    names: set[str] = set()
    for obj in objects:
        while obj is not None:
            # the class and what it inherits: a subclass of a library env runs its code
            names.update(c.__module__ for c in type(obj).__mro__
                         if c.__module__.split(".")[0] == PACKAGE)
            obj = getattr(obj, "env", None)
    return tuple(sorted(names))


def jsonable(value: Any) -> Any:
    """JSON for what ``json`` cannot write itself: mappings (typed settings) as dicts,
    dataclasses as their fields, anything else as its ``str``."""
    if isinstance(value, Mapping):
        return dict(value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return dataclasses.asdict(value)
    return str(value)


def run_key(settings: Any, sources: Sequence[str]) -> str:
    """The key of a run: its settings (JSON, keys sorted) and its sources' hash."""
    blob = json.dumps([settings, sources_hash(*sorted(set(sources)))], sort_keys=True,
                      default=jsonable)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


class NotTrained(RuntimeError):
    """A run under :data:`TRAINED_ONLY_ENV` was not trained before the notebook needed it."""


# ----- one cached run ----------------------------------------------------------------------
@contextmanager
def locked(path: Path) -> Iterator[None]:
    """Hold an exclusive lock on ``path`` (created if missing) for the ``with`` block."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


class CachedRun:
    """One run kept under ``stem`` (see the module docstring), keyed by ``settings`` and
    the sources of ``modules``. A stem named by the caller holds one run at a time (other
    settings clear it); :meth:`keyed` puts the key in the name, so runs with different
    settings live side by side."""

    def __init__(self, stem: Path, settings: Any, modules: Sequence[str]):
        self.stem = Path(stem)
        self.settings = json.loads(json.dumps(settings, sort_keys=True, default=jsonable))
        self.modules = sorted(set(modules))
        self.key = run_key(self.settings, self.modules)
        self.meta_path = self.path(".json")
        self.parts = self.stem.with_name(self.stem.name + "_parts")
        self._outputs: tuple[str, ...] = ()  # declared by begin(), digested by finish()

    @classmethod
    def keyed(cls, folder: Path, name: str, settings: Any, modules: Sequence[str]
              ) -> CachedRun:
        """A run at ``<folder>/<name>-<key>``."""
        probe = cls(Path(folder) / name, settings, modules)
        return cls(Path(folder) / f"{name}-{probe.key}", settings, modules)

    def path(self, suffix: str) -> Path:
        """``<stem><suffix>``: ``path(".pt")``, ``path("_curve.csv")``."""
        return self.stem.with_name(self.stem.name + suffix)

    @contextmanager
    def locked(self) -> Iterator[CachedRun]:
        with locked(self.path(".lock")):
            yield self

    @property
    def meta(self) -> dict[str, Any]:
        """What ``<stem>.json`` records (empty when there is none, or it is damaged)."""
        return read_meta(self.meta_path)[0]

    def damage(self, *outputs: str) -> str | None:
        """What is wrong with this run's entry (None: nothing found): a JSON that does not
        parse, or, once finished with this key, an output that fails its check (see
        :func:`entry_damage`). Reads only; :meth:`finished` sets a damaged entry aside."""
        meta, wrong = read_meta(self.meta_path)
        if wrong is not None or meta.get("key") != self.key or not meta.get("finished"):
            return wrong
        return entry_damage(self.stem, meta, outputs)

    def finished(self, *outputs: str) -> bool:
        """Whether a run with this key finished here, intact, and its ``outputs`` suffixes
        exist. A damaged entry is set aside (:meth:`set_aside`) and is not finished."""
        if (why := self.damage(*outputs)) is not None:
            self.set_aside(why, outputs)
            return False
        meta = self.meta
        done = (meta.get("key") == self.key and bool(meta.get("finished"))
                and all(self.path(s).exists() for s in outputs))
        if done and meta.get("modules") != self.modules:  # its code moved: say where now
            write_json(self.meta_path, {**meta, **self._modules_record()})
        return done

    def set_aside(self, why: str, outputs: Sequence[str] = ()) -> Path:
        """Move the JSON, the ``outputs`` suffixes and the outputs it recorded into
        ``<stem>.damaged-<UTC time>/`` (see :func:`set_aside`); the folder is returned."""
        recorded = read_meta(self.meta_path)[0].get("digests")
        suffixes = [*outputs, *(recorded if isinstance(recorded, dict) else ())]
        return set_aside(self.stem, why, [self.meta_path, *map(self.path, suffixes)])

    def begin(self, outputs: Sequence[str] = (), fresh: bool = False) -> bool:
        """Start (or resume) the run: returns True when parts of a run with this key are
        there to resume from, and intact (damaged parts are set aside: start afresh). A
        run with another key (or any run, with ``fresh``) is cleared first: its ``outputs``
        suffixes and its parts. ``outputs`` are what :meth:`finish` records digests of."""
        guarded = os.environ.get(TRAINED_ONLY_ENV)
        if guarded and self.stem.resolve().is_relative_to(Path(guarded).resolve()):
            raise NotTrained(
                f"{self.stem.name} is not trained: the runner's training stage trains every "
                f"run a notebook declares before the notebook starts, and this one was not "
                f"declared (add it to the runs its study declares for the artefact)")
        self._outputs = tuple(outputs)
        meta, wrong = read_meta(self.meta_path)
        if wrong is not None:  # a damaged JSON is kept for inspection, not overwritten
            self.set_aside(wrong, outputs)
        if not fresh and meta.get("key") == self.key:
            if meta.get("finished"):  # trained again: no longer finished, nor intact
                write_json(self.meta_path, self._identity(finished=False))
            if not (self.parts.is_dir() and any(self.parts.iterdir())):
                return False
            if (why := parts_damage(self.parts)) is None:
                return True
            set_aside(self.parts, why)
            return False
        for suffix in outputs:
            self.path(suffix).unlink(missing_ok=True)
        shutil.rmtree(self.parts, ignore_errors=True)
        write_json(self.meta_path, self._identity(finished=False))
        return False

    def _identity(self, finished: bool) -> dict[str, Any]:
        return {"key": self.key, "settings": self.settings, "finished": finished,
                **self._modules_record()}

    def _modules_record(self) -> dict[str, Any]:
        """Which modules the key covers, and each one's content (:func:`module_hashes`), so
        that a reader finds them again after a move."""
        return {"modules": self.modules, "sources": sources_hash(*self.modules),
                "module_hashes": module_hashes(*self.modules)}

    def finish(self, *, outputs: Sequence[str] = (), **meta: Any) -> None:
        """Mark the run finished (call it after its outputs are written) and drop its
        parts. ``meta`` is recorded beside the key and settings, the size and sha256 of
        each output :meth:`begin` declared (and of ``outputs``) that is a file, and who
        finished it (``finished_by``: pid and host; the runner's training stage tells by it a
        run it trained from one another batch sharing the store trained meanwhile)."""
        suffixes = dict.fromkeys([*self._outputs, *outputs])
        digests = {s: file_digest(self.path(s)) for s in suffixes if self.path(s).is_file()}
        write_json(self.meta_path, {**self._identity(finished=True), **meta, "digests": digests,
                                    "finished_by": {"pid": os.getpid(),
                                                    "host": socket.gethostname()}})
        shutil.rmtree(self.parts, ignore_errors=True)
