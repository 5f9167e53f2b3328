"""Training progress that a runner can watch from outside the process.

A trainer calls :meth:`Progress.update` with the env steps it has done; when the batch
runner has pointed the process at a file (:data:`PROGRESS_ENV`), the latest count, the total,
the start time and the recent steps per second are written there atomically, at most every
``every_s`` seconds. Without the variable every call is a no-op, so a notebook run by hand
pays nothing::

    progress = Progress(total=steps, done=model.num_timesteps)
    ...  progress.update(model.num_timesteps)  # every step is fine
    progress.close(model.num_timesteps)

A supervised trainer counts epochs instead (``unit="epochs"``): :func:`epoch_beats` wraps
its epoch loop (``thesis_lib.training.fit``'s ``progress``), so the runner's beats read
``12/100 epochs``.
"""

from __future__ import annotations

import json
import os
import socket
import time
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

from thesis_lib.foundation.outputs import write_json

#: The file the runner reads a training process's progress from.
PROGRESS_ENV = "THESIS_PROGRESS_FILE"
#: The rate is measured over about this many seconds of recent work.
RATE_WINDOW_S = 30.0


class Progress:
    """Steps done of ``total``, written to ``path`` (default: ``$THESIS_PROGRESS_FILE``);
    ``unit`` names what is counted (``"steps"``: env steps; ``"epochs"``)."""

    def __init__(self, total: int, done: int = 0, path: str | Path | None = None,
                 every_s: float = 2.0, phase: str = "training", unit: str = "steps"):
        path = path if path is not None else os.environ.get(PROGRESS_ENV)
        self.path = Path(path) if path else None
        self.total, self.every_s, self.phase = int(total), every_s, phase
        self.unit = unit
        now = time.time()
        self.started, self.first = now, int(done)
        self._last_write = 0.0
        self._window = (now, int(done))  # (time, steps) at the start of the rate window
        self.rate: float | None = None
        self.update(done, force=True)

    def update(self, steps: int, force: bool = False, **extra: Any) -> None:
        """Record ``steps`` done; write when ``every_s`` has passed (or ``force``)."""
        if self.path is None:
            return
        now = time.time()
        if not force and now - self._last_write < self.every_s:
            return
        t0, s0 = self._window
        if now - t0 > 0.5 and steps > s0:
            self.rate = (steps - s0) / (now - t0)
        if now - t0 > RATE_WINDOW_S:
            self._window = (now, int(steps))
        self._last_write = now
        write_json(self.path, {"steps": int(steps), "total": self.total, "first": self.first,
                               "started": self.started, "updated": now, "rate": self.rate,
                               "phase": self.phase, "unit": self.unit, "pid": os.getpid(),
                               "host": socket.gethostname(), **extra})

    def close(self, steps: int) -> None:
        self.update(steps, force=True)


def epoch_beats(total: int, inner: Callable[..., Iterable[int]] | None = None
                ) -> Callable[..., Iterator[int]]:
    """A ``progress`` wrapper for an epoch loop over ``range(start, total)`` (what
    ``thesis_lib.training.fit`` takes): each finished epoch is counted in a
    :class:`Progress` of ``total`` epochs (``unit="epochs"``; a no-op outside the runner),
    written at every epoch. A loop left early (early stopping ends ``fit``'s loop after an
    epoch) counts that epoch.
    ``inner``, another such wrapper (a notebook's bar, a benchmark's clock), wraps the loop
    first."""
    def wrap(epochs: range, desc: str = "") -> Iterator[int]:
        beats = Progress(total, done=getattr(epochs, "start", 0), unit="epochs")
        for epoch in inner(epochs, desc=desc) if inner is not None else epochs:
            try:
                yield epoch
            except GeneratorExit:  # the loop stopped after this epoch
                beats.close(epoch + 1)
                raise
            beats.update(epoch + 1, force=True)  # an epoch is rare: each one shows
        beats.close(total)
    return wrap


def read(path: str | Path) -> dict[str, Any] | None:
    """What a :class:`Progress` last wrote to ``path`` (None when nothing yet)."""
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None
