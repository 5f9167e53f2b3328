"""What a long batch shows while it works: a bar per training run and a heartbeat line.

:class:`Watch` polls the progress files of the runs in flight
(:mod:`thesis_lib.foundation.progress`)
from a thread of its own. On a terminal it draws one bar per running run (steps done of the
total, steps per second, time left); everywhere, also in a log file or with ``--quiet``, it
writes a heartbeat line at least every ``heartbeat_s`` seconds, so hours of training are
never hours of silence.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping
from typing import Any, TextIO

from thesis_lib.foundation import progress
from thesis_lib.foundation.training_runs import TrainingRun

#: Seconds between heartbeat lines (the runner's ``--heartbeat``).
HEARTBEAT_S = 60.0


def duration(seconds: float | None) -> str:
    """``1h02m``, ``4m05s``, ``12s``; ``?`` for unknown."""
    if seconds is None or seconds != seconds or seconds < 0:
        return "?"
    s = int(round(seconds))
    if s >= 3600:
        return f"{s // 3600}h{s % 3600 // 60:02d}m"
    return f"{s // 60}m{s % 60:02d}s" if s >= 60 else f"{s}s"


def per_second(rate: float) -> str:
    """A rate as text: ``1,702``, ``16``, ``0.31``."""
    return f"{rate:,.0f}" if rate >= 10 else f"{rate:.2g}"


def describe(name: str, p: Mapping[str, Any] | None) -> str:
    """``name 4,500/15,000 (120 steps/s, 1m27s left)`` from a progress record; a run that
    counts another unit names it: ``name 12/100 epochs (0.31 epochs/s, 4m44s left)``."""
    if not p:
        return f"{name} starting"
    rate, unit = p.get("rate"), p.get("unit", "steps")
    left = (p["total"] - p["steps"]) / rate if rate else None
    speed = f"{per_second(rate)} {unit}/s" if rate else "measuring"
    shown = "" if unit == "steps" else f" {unit}"
    return f"{name} {p['steps']:,}/{p['total']:,}{shown} ({speed}, {duration(left)} left)"


class Watch:
    """Watch a stage (``"training"`` or ``"notebooks"``) of ``total`` items."""

    def __init__(self, stage: str, total: int, out: TextIO, *, quiet: bool = False,
                 heartbeat_s: float = HEARTBEAT_S, poll_s: float = 1.0,
                 write: Callable[[str], None] | None = None):
        self.stage, self.total, self.out = stage, total, out
        self.heartbeat_s, self.poll_s = heartbeat_s, poll_s
        self.bars_on = not quiet and getattr(out, "isatty", lambda: False)()
        self.write = write or (lambda line: print(line, file=out, flush=True))
        self.runs: dict[str, TrainingRun] = {}  # in flight, with progress files
        self.busy: dict[str, float] = {}  # in flight without progress (notebooks): since
        self.done = self.failed = 0
        self.started = time.time()
        self._bars: dict[str, Any] = {}
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)

    def __enter__(self) -> Watch:
        self._thread.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        self._stop.set()
        self._thread.join()
        for bar in self._bars.values():
            bar.close()

    def begin(self, name: str, run: TrainingRun | None = None) -> None:
        with self._lock:
            if run is not None:
                self.runs[name] = run
            else:
                self.busy[name] = time.time()

    def end(self, name: str, ok: bool) -> None:
        with self._lock:
            self.runs.pop(name, None)
            self.busy.pop(name, None)
            self.done += ok
            self.failed += not ok
            bar = self._bars.pop(name, None)
        if bar is not None:
            bar.close()

    def line(self) -> str:
        """The heartbeat: the stage, the time, what is done and what is running."""
        with self._lock:
            runs, busy = dict(self.runs), dict(self.busy)
            done, failed = self.done, self.failed
        now = time.time()
        seen = {n: _fresh(r) for n, r in runs.items()}  # one read of each progress file
        parts = [describe(n, p) for n, p in seen.items() if p]
        parts += [f"{n} ({duration(now - t)})" for n, t in busy.items()]
        shown = "; ".join(parts[:4]) + (f"; +{len(parts) - 4} more" if len(parts) > 4 else "")
        head = (f"[{self.stage} {duration(now - self.started)}] {done}/{self.total} done"
                + (f", {failed} failed" if failed else ""))
        return f"{head}; running: {shown}" if shown else head

    def _loop(self) -> None:
        last = time.time()
        while not self._stop.wait(self.poll_s):
            if self.bars_on:
                self._draw()
            if time.time() - last >= self.heartbeat_s:
                last = time.time()
                self.write(self.line())

    def _draw(self) -> None:
        from tqdm import tqdm

        with self._lock:
            runs = dict(self.runs)
        for name, run in runs.items():
            p = _fresh(run)
            if not p:
                continue
            bar = self._bars.get(name)
            if bar is None:
                unit = p.get("unit", "steps").removesuffix("s")
                bar = self._bars[name] = tqdm(total=p["total"], desc=name, unit=unit,
                                              file=self.out, leave=False, dynamic_ncols=True)
            bar.n = p["steps"]
            bar.set_postfix_str(f"{per_second(p['rate'] or 0)}/s", refresh=False)
            bar.refresh()


def _fresh(run: TrainingRun) -> dict[str, Any] | None:
    return progress.read(run.progress_file)
