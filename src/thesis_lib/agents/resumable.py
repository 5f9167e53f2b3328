"""One resumable training run: the plumbing that every RL trainer of the workbook shares.

    model = train_resumable(_SB3(cls=SAC, env=env, ...), stem=checkpoint.with_suffix(""),
                            settings=settings, modules=[__name__, *class_modules(env)],
                            total_timesteps=20_000, save_every=2_000)

A trainer (``sb3_runs.train``, which chapter 5's Dueling DQN agents go through as well,
``adaptive_sac.train_adaptive_sac`` and ``dreamer.train_dreamer``) writes its method as a
:class:`Method`: how to build its model (fresh, or from a part), learn, save a part, save
its outputs and what to record. :func:`train_resumable` does the rest, for all of them:

1. the run is a :class:`~thesis_lib.foundation.cache.CachedRun` at ``stem``, keyed by ``settings``
   and the sources of ``modules``, held under its lock for the whole call;
2. finished with this key and intact (its outputs and the Monitor CSV): :meth:`Method.load`;
3. otherwise :meth:`~thesis_lib.foundation.cache.CachedRun.begin` (another key's run, or with
   ``force`` any run, is cleared), and the newest *complete* part in ``<stem>_parts/``
   (every file of :attr:`Method.part` and the Monitor CSV's copy there) is the resume point,
   ``resumed_at`` (None: from scratch);
4. the logs of :mod:`thesis_lib.agents.training_logs`: ``<stem>_tb/`` is emptied for a
   run from scratch and continued after a resume; :meth:`Session.monitored` wraps the env in
   the Monitor writing ``<stem>.monitor.csv``, cut back to the part's copy on a resume;
5. :meth:`Method.build`, then :meth:`Method.learn` for the steps left; through the
   :class:`Session` the method reports each step (:class:`thesis_lib.foundation.progress.Progress`)
   and, every ``save_every`` steps (default: a tenth of the run), a part is written: the
   Monitor CSV's copy, then :meth:`Method.save_part`'s files in their order (the last one
   written last), each atomically; the older parts are deleted;
6. the Monitor, the SB3 logger and the TensorBoard writer are closed, also when learning
   fails (a killed run resumes from its part next time);
7. :meth:`Method.save`'s outputs are written atomically, then
   :meth:`~thesis_lib.foundation.cache.CachedRun.finish` records :meth:`Method.meta` and
   ``resumed_at`` (and marks the run finished); the call returns :meth:`Method.result`.
"""

from __future__ import annotations

import re
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, ClassVar, Generic, Protocol, TypeVar

import gymnasium as gym
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.monitor import Monitor

from thesis_lib.agents.training_logs import (
    MONITOR,
    TENSORBOARD,
    close_logger,
    fresh_tensorboard,
    keep_monitor,
    monitor_part,
    monitored,
    stop_monitor,
)
from thesis_lib.foundation.cache import CachedRun
from thesis_lib.foundation.outputs import atomic_write
from thesis_lib.foundation.progress import Progress

#: Writes one file at the path it is given (``model.save``, ``lambda p: frame.to_csv(p)``).
Writer = Callable[[Path], None]


class Stepped(Protocol):
    """What the skeleton reads of a model: the env steps it has trained (SB3, DreamerV3)."""

    num_timesteps: int


ModelT = TypeVar("ModelT", bound=Stepped)
ResultT = TypeVar("ResultT")


class Method(ABC, Generic[ModelT, ResultT]):
    """A trainer's own part of a run, called by :func:`train_resumable` in this order:
    :meth:`load` (a finished run), or :meth:`build`, :meth:`learn` (which makes the
    :class:`Session` call :meth:`save_part`), :meth:`save`, :meth:`meta`, :meth:`result`."""

    #: The suffixes of the outputs :meth:`save` writes beside the stem (``".zip"``, ...);
    #: the Monitor CSV is added by the skeleton.
    outputs: ClassVar[tuple[str, ...]]
    #: The files of a part besides the Monitor CSV's copy, by name, in the order
    #: :meth:`save_part` writes them: ``{"model": "part_{steps}_steps.zip", ...}``.
    part: Mapping[str, str]

    @abstractmethod
    def load(self, run: CachedRun) -> ResultT:
        """The result of ``run``, finished: read its outputs (``run.path(suffix)``)."""

    @abstractmethod
    def build(self, session: Session) -> ModelT:
        """A fresh model on ``session.monitored(env)``, or (``session.part``, a mapping of
        :attr:`part`'s names to files) the one of the part at ``session.resumed_at`` steps."""

    @abstractmethod
    def learn(self, model: ModelT, steps: int, session: Session) -> None:
        """Train ``model`` ``steps`` more env steps, reporting them to ``session``
        (:meth:`Session.callback` for SB3, :meth:`Session.step` for a hand-written loop)."""

    @abstractmethod
    def save_part(self, model: ModelT) -> Mapping[str, Writer]:
        """The writers of a part's files, keyed and ordered as :attr:`part`."""

    @abstractmethod
    def save(self, model: ModelT) -> Mapping[str, Writer]:
        """The writers of the finished run's outputs, keyed by the suffixes of
        :attr:`outputs`."""

    @abstractmethod
    def meta(self, model: ModelT, seconds: float) -> dict[str, Any]:
        """What the run's JSON records (``train_seconds``, the device, ...) beside
        ``resumed_at``; ``seconds`` is the wall time of this call's :meth:`learn`."""

    def result(self, model: ModelT, run: CachedRun) -> ResultT:
        """What the trainer returns after training (default, for ``ResultT`` the model's
        type: the model)."""
        return model  # type: ignore[return-value]


def _pattern(template: str) -> re.Pattern[str]:
    prefix, suffix = template.split("{steps}")
    return re.compile(re.escape(prefix) + r"(\d+)" + re.escape(suffix))


def part_files(parts: Path, part: Mapping[str, str], steps: int | str) -> dict[str, Path]:
    """The files of the part at ``steps``: ``part``'s templates filled in, and the Monitor
    CSV's copy (``"monitor"``)."""
    files = {name: Path(parts) / template.format(steps=steps) for name, template in part.items()}
    return {**files, "monitor": monitor_part(parts, steps)}


def newest_part(parts: Path, part: Mapping[str, str]) -> int | None:
    """The step count of the newest complete part in ``parts`` (all of :func:`part_files`
    there), or None."""
    if not Path(parts).is_dir():
        return None
    patterns = [_pattern(t) for t in part.values()]
    found = {int(m[1]) for p in Path(parts).iterdir() for pattern in patterns
             if (m := pattern.fullmatch(p.name))}
    done = [s for s in found if all(f.exists() for f in part_files(parts, part, s).values())]
    return max(done, default=None)


class Session:
    """The run in progress, as :meth:`Method.build` and :meth:`Method.learn` see it.

    ``run`` the :class:`~thesis_lib.foundation.cache.CachedRun`; ``resumed_at`` the part's step
    count (None: from scratch); ``part`` its files by :attr:`Method.part` name (None: from
    scratch); ``tensorboard`` the TensorBoard folder (``<stem>_tb``)."""

    def __init__(self, run: CachedRun, method: Method[Any, Any], *, resumed_at: int | None,
                 total_timesteps: int, every: int):
        self.run, self.method, self.resumed_at = run, method, resumed_at
        self.total, self.every = int(total_timesteps), int(every)
        resumed = resumed_at is not None
        self.part = ({k: v for k, v in part_files(run.parts, method.part, resumed_at).items()
                      if k != "monitor"} if resumed else None)
        self.tensorboard = run.path(TENSORBOARD) if resumed else fresh_tensorboard(run)
        self.model: Any = None
        self._monitor: Monitor | None = None
        self._writer: Any = None
        self._progress: Progress | None = None
        self._last = 0

    def monitored(self, env: gym.Env) -> Monitor:
        """``env`` in the run's Monitor (``<stem>.monitor.csv``, see
        :func:`~thesis_lib.agents.training_logs.monitored`); the skeleton closes it."""
        resumed = self.resumed_at is not None
        copy = monitor_part(self.run.parts, self.resumed_at) if resumed else None
        self._monitor = monitored(env, self.run, copy)
        return self._monitor

    def writer(self) -> Any:
        """A TensorBoard ``SummaryWriter`` on :attr:`tensorboard`; after a resume the steps
        a killed run logged after its part are purged. The skeleton closes it."""
        from torch.utils.tensorboard import SummaryWriter

        self._writer = SummaryWriter(str(self.tensorboard), purge_step=self.resumed_at)
        return self._writer

    def callback(self) -> BaseCallback:
        """An SB3 callback: every step reported, a part due at the end of a rollout (the
        replay buffer and the other callbacks have seen every counted step); pass it after
        the method's own callbacks."""
        return _SessionCallback(self)

    def step(self, steps: int) -> None:
        """``steps`` env steps done: :meth:`progress`, then :meth:`checkpoint`."""
        self.progress(steps)
        self.checkpoint(steps)

    def progress(self, steps: int) -> None:
        """Report ``steps`` (of the run's total) to
        :class:`~thesis_lib.foundation.progress.Progress`."""
        self._progress.update(steps)

    def checkpoint(self, steps: int) -> None:
        """Write the part at ``steps`` when ``save_every`` steps have passed since the last
        one (or the start), and delete the older parts."""
        if steps - self._last < self.every:
            return
        self._last = steps
        keep = part_files(self.run.parts, self.method.part, steps)
        keep_monitor(self.run, keep["monitor"])
        writers = self.method.save_part(self.model)
        _check(writers, self.method.part, "save_part")
        for name, write in writers.items():
            atomic_write(keep[name], write)
        for old in self.run.parts.iterdir():
            if old not in keep.values():
                old.unlink()

    def _start(self, model: Stepped) -> None:
        self.model, self._last = model, model.num_timesteps
        self._progress = Progress(self.total, done=model.num_timesteps)

    def _stop(self) -> None:
        if self._monitor is not None:
            stop_monitor(self._monitor)
        close_logger(self.model)
        if self._writer is not None:
            self._writer.close()


class _SessionCallback(BaseCallback):
    def __init__(self, session: Session):
        super().__init__()
        self.session = session

    def _on_step(self) -> bool:
        self.session.progress(self.model.num_timesteps)
        return True

    def _on_rollout_end(self) -> None:
        self.session.checkpoint(self.model.num_timesteps)


def _check(writers: Mapping[str, Writer], names: Sequence[str] | Mapping[str, str],
           hook: str) -> None:
    if set(writers) != set(names):
        raise ValueError(f"{hook} wrote {sorted(writers)}, the method declares {sorted(names)}")


def train_resumable(method: Method[ModelT, ResultT], *, stem: Path, settings: Any,
                    modules: Sequence[str], total_timesteps: int, save_every: int | None = None,
                    force: bool = False) -> ResultT:
    """Load the finished run at ``stem`` or train ``method`` to ``total_timesteps`` env
    steps, resuming from its newest complete part (see the module docstring).

    ``settings`` and the sources of ``modules`` (the trainer's ``__name__`` and the env's
    :func:`~thesis_lib.foundation.cache.class_modules`) key the run; a part is saved every
    ``save_every`` steps (default: a tenth of the run); ``force`` retrains from scratch."""
    run = CachedRun(stem, settings, modules)
    outputs = (*method.outputs, MONITOR)
    with run.locked():
        if not force and run.finished(*outputs):
            return method.load(run)
        run.begin(outputs, fresh=force)
        resumed_at = newest_part(run.parts, method.part)
        session = Session(run, method, resumed_at=resumed_at, total_timesteps=total_timesteps,
                          every=save_every or max(total_timesteps // 10, 1))
        model = method.build(session)
        session._start(model)
        t0 = time.perf_counter()
        try:
            method.learn(model, total_timesteps - model.num_timesteps, session)
        finally:
            session._stop()
        seconds = time.perf_counter() - t0
        session._progress.close(model.num_timesteps)
        writers = method.save(model)
        _check(writers, method.outputs, "save")
        for suffix, write in writers.items():
            atomic_write(run.path(suffix), write)
        run.finish(**method.meta(model, seconds), resumed_at=resumed_at)  # last: finished
    return method.result(model, run)
