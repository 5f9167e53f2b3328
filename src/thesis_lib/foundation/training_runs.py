"""Training runs: the unit of work the batch runner spreads over cores and cluster workers.

An experiment *declares* the runs a notebook needs, from its preset (model, environment,
seed, steps, settings), as :class:`TrainingRun` objects. The runner trains them first, as
independent tasks; then the notebooks call the same trainers, which find the runs finished
and load them. Each run lives in the budget's *store* (``<checkpoints>/runs``) at a path
that its name and settings decide (:func:`checkpoint_in`), so two notebooks that need the
same run name the same path and it trains once; the trainer's
:class:`~thesis_lib.foundation.cache.CachedRun` beside that path holds its key, its resumable parts
and a lock.

    run = TrainingRun("lunarlander-sac-s0", checkpoint, train_model,
                      {"key": "sac", ...}, steps=15_000, family="sac@lunarlander")
    run.status().state      # "done" | "partial" | "training" | "todo"
    run.train(device="cpu")  # what a worker does
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from thesis_lib.foundation.cache import jsonable, relocated, sources_hash
from thesis_lib.foundation.cache_damage import entry_damage, read_meta
from thesis_lib.foundation.locking import require_fcntl

fcntl = require_fcntl()  # Windows: UnsupportedPlatform, naming the fix

_PART = re.compile(r"part_(?:replay_buffer_)?(\d+)_steps")


def checkpoint_in(store: Path, name: str, settings: Any, suffix: str) -> Path:
    """``<store>/<name>-<digest of settings><suffix>``: one path per name and settings."""
    blob = json.dumps(settings, sort_keys=True, default=jsonable)
    return Path(store) / f"{name}-{hashlib.sha256(blob.encode()).hexdigest()[:10]}{suffix}"


@dataclass(frozen=True)
class RunStatus:
    """Where a run stands: ``done`` (finished with today's sources), ``training`` (its lock
    is held), ``partial`` (parts to resume from, ``steps`` of them) or ``todo``."""

    state: str
    steps: int = 0
    meta: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class TrainingRun:
    """One training run: ``fn(**kwargs, device=...)`` trains it (or loads it when finished)
    at ``checkpoint``. ``fn`` is a module-level function and ``kwargs`` plain values, so a run
    pickles to a worker. ``family`` names what its speed depends on (model, environment,
    sizes): the :func:`estimate` of unfinished runs uses the rate measured for it."""

    name: str
    checkpoint: Path
    fn: Callable[..., Any]
    kwargs: Mapping[str, Any]
    steps: int
    family: str

    @property
    def stem(self) -> Path:
        return self.checkpoint.with_suffix("")

    @property
    def progress_file(self) -> Path:
        return self.stem.with_name(self.stem.name + "_progress.json")

    def train(self, device: str = "cpu") -> Any:
        return self.fn(**dict(self.kwargs), device=device)

    def status(self) -> RunStatus:
        """Reads only: a damaged entry (an unreadable JSON, an output that fails its check,
        see :mod:`thesis_lib.foundation.cache_damage`) is not ``done``, so the training stage trains
        it and the trainer sets it aside."""
        meta, _ = read_meta(self.stem.with_suffix(".json"))
        if meta.get("finished") and current(meta) and entry_damage(self.stem, meta) is None:
            return RunStatus("done", self.steps, meta)
        lock = self.stem.with_suffix(".lock")
        if lock.exists():
            with open(lock) as fh:
                try:
                    fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    fcntl.flock(fh, fcntl.LOCK_UN)
                except BlockingIOError:
                    return RunStatus("training", _part_steps(self.stem), meta)
        steps = _part_steps(self.stem) if meta.get("key") and current(meta) else 0
        return RunStatus("partial" if steps else "todo", steps, meta)


def current(meta: Mapping[str, Any]) -> bool:
    """Whether a run's recorded sources are today's (an edit to what they compute retrains
    it; a move does not: a module found under another name by its content counts)."""
    modules = meta.get("modules")
    if not modules:
        return False
    recorded = meta.get("module_hashes") or {}
    now = [relocated(m, recorded.get(m)) for m in modules]
    if None in now:  # a module it depended on is gone
        return False
    try:
        return sources_hash(*now) == meta.get("sources")
    except ModuleNotFoundError:
        return False


def _part_steps(stem: Path) -> int:
    parts = stem.with_name(stem.name + "_parts")
    found = [int(m[1]) for p in parts.glob("*") if (m := _PART.search(p.name))] \
        if parts.is_dir() else []
    return max(found, default=0)


def unique(runs: Iterable[TrainingRun]) -> list[TrainingRun]:
    """``runs`` without repeats: one per checkpoint, the first declared."""
    seen: dict[Path, TrainingRun] = {}
    for r in runs:
        seen.setdefault(Path(r.checkpoint).resolve(), r)
    return list(seen.values())
