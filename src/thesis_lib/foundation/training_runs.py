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
    TrainingRun("fallingball-gru-balanced-k1-s0", checkpoint, train_run, {...},
                steps=20, family="fallingball-gru@...", unit="epochs")  # an epoch cap
    run.status().state      # "done" | "partial" | "training" | "damaged" | "todo"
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
from thesis_lib.foundation.cache_damage import entry_damage, parts_damage, read_meta
from thesis_lib.foundation.locking import require_fcntl

fcntl = require_fcntl()  # Windows: UnsupportedPlatform, naming the fix

#: A resumable part's file (``agents.resumable``: the Monitor CSV's copy, the model, a replay
#: buffer, a trainer's state), its step count the one group; an interrupted write's hidden
#: ``.part_….tmp`` does not match.
_PART = re.compile(r"part_(?:(?:replay_buffer|monitor)_)?(\d+)_steps\.\w+")
_MONITOR = "part_monitor_{steps}_steps.csv"


def checkpoint_in(store: Path, name: str, settings: Any, suffix: str) -> Path:
    """``<store>/<name>-<digest of settings><suffix>``: one path per name and settings."""
    blob = json.dumps(settings, sort_keys=True, default=jsonable)
    return Path(store) / f"{name}-{hashlib.sha256(blob.encode()).hexdigest()[:10]}{suffix}"


@dataclass(frozen=True)
class RunStatus:
    """Where a run stands: ``done`` (finished with today's sources), ``training`` (its lock
    is held), ``partial`` (a complete part to resume from, ``steps`` of them), ``damaged``
    (its JSON, a finished output or a part fails its check: ``problem`` says which; training
    it sets the damage aside and trains again) or ``todo``."""

    state: str
    steps: int = 0
    meta: Mapping[str, Any] = field(default_factory=dict)
    problem: str | None = None


@dataclass(frozen=True)
class TrainingRun:
    """One training run: ``fn(**kwargs, device=...)`` trains it (or loads it when finished)
    at ``checkpoint``. ``fn`` is a module-level function and ``kwargs`` plain values, so a run
    pickles to a worker. ``family`` names what its speed depends on (model, environment,
    sizes): the :func:`estimate` of unfinished runs uses the rate measured for it. ``unit``
    says what ``steps`` counts: ``"steps"`` (env steps, the RL runs) or ``"epochs"`` (a
    supervised run's epoch cap; early stopping may end it sooner, finished all the same)."""

    name: str
    checkpoint: Path
    fn: Callable[..., Any]
    kwargs: Mapping[str, Any]
    steps: int
    family: str
    unit: str = "steps"

    @property
    def stem(self) -> Path:
        return self.checkpoint.with_suffix("")

    @property
    def progress_file(self) -> Path:
        return self.stem.with_name(self.stem.name + "_progress.json")

    def train(self, device: str = "cpu") -> Any:
        return self.fn(**dict(self.kwargs), device=device)

    def status(self) -> RunStatus:
        """Reads only: a damaged entry (an unreadable JSON, a finished output or a part
        that fails its check, see :mod:`thesis_lib.foundation.cache_damage`) is ``damaged``,
        not ``done``, so the training stage trains it and the trainer sets it aside."""
        meta, wrong = read_meta(self.stem.with_suffix(".json"))
        finished = bool(meta.get("finished")) and current(meta)
        damage = entry_damage(self.stem, meta) if finished else None
        if finished and damage is None:
            return RunStatus("done", self.steps, meta)
        lock = self.stem.with_suffix(".lock")
        if lock.exists():
            with open(lock) as fh:
                try:
                    fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    fcntl.flock(fh, fcntl.LOCK_UN)
                except BlockingIOError:
                    return RunStatus("training", _part_steps(self.stem), meta)
        if (problem := wrong or damage) is not None:
            return RunStatus("damaged", 0, meta, problem)
        steps = _part_steps(self.stem) if meta.get("key") and current(meta) else 0
        parts = self.stem.with_name(self.stem.name + "_parts")
        if steps and (problem := parts_damage(parts)) is not None:
            return RunStatus("damaged", 0, meta, problem)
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
    """The step count of the newest *complete* part beside ``stem`` (0: none), as
    ``agents.resumable.newest_part`` reads it without knowing the trainer: a part's files
    are written one by one (the Monitor CSV's copy first), so a part is complete when it
    has every kind of file that a part of this run has (the run's trainer writes the same
    kinds each time) and more than the Monitor CSV's copy. A disk that filled up while a
    part was written leaves that part short of a file: the one before it is the resume
    point."""
    parts = stem.with_name(stem.name + "_parts")
    if not parts.is_dir():
        return 0
    kinds: dict[int, set[str]] = {}
    for p in parts.iterdir():
        if (m := _PART.fullmatch(p.name)) and p.is_file():
            template = p.name[:m.start(1)] + "{steps}" + p.name[m.end(1):]
            kinds.setdefault(int(m[1]), set()).add(template)
    every = set().union(*kinds.values()) if kinds else set()
    complete = [s for s, have in kinds.items() if have == every and have - {_MONITOR}]
    return max(complete, default=0)


def unique(runs: Iterable[TrainingRun]) -> list[TrainingRun]:
    """``runs`` without repeats: one per checkpoint, the first declared."""
    seen: dict[Path, TrainingRun] = {}
    for r in runs:
        seen.setdefault(Path(r.checkpoint).resolve(), r)
    return list(seen.values())
