"""Whether the batch that sent a task is still there: no result outlives its runner.

A batch holds an exclusive ``flock`` on ``<out>/<budget>/.lock`` while it runs and writes
its pid and a fresh token into that file (:func:`hold`). Each task it sends, to a local
thread or a Dask worker, carries a :class:`Lease` naming the file and the token. The task
checks the lease before it writes anything, every few seconds while its child process runs,
and just before it swaps its result into the output folder. The lease has ended when
another batch has written its own token there, or when nobody holds the lock any more: a
runner stopped by a signal, Ctrl-C or ``kill -9`` loses its lock with its process, so a
notebook still running on a Dask worker, or queued there, is stopped and keeps nothing.
"""

from __future__ import annotations

import contextlib
import os
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from thesis_lib.foundation.locking import require_fcntl

fcntl = require_fcntl()  # Windows: UnsupportedPlatform, naming the fix

LOCK = ".lock"


@dataclass(frozen=True)
class Lease:
    """A task's tie to the batch that sent it (picklable, so it travels to Dask workers)."""

    lock: str  # <out>/<budget>/.lock
    token: str

    def _token_there(self) -> bool:
        try:
            return Path(self.lock).read_text().split()[1:2] == [self.token]
        except OSError:
            return False

    def alive(self) -> bool:
        """The batch still holds its lock and no other batch has replaced its token."""
        if not self._token_there():
            return False
        try:
            fh = open(self.lock)  # noqa: SIM115 - closed below
        except OSError:
            return False
        with fh:
            try:  # a shared lock is refused while the batch holds its exclusive one
                fcntl.flock(fh, fcntl.LOCK_SH | fcntl.LOCK_NB)
            except BlockingIOError:
                return self._token_there()  # held: by this batch, unless one just took over
            fcntl.flock(fh, fcntl.LOCK_UN)
            return False


def holder(budget_dir: Path) -> str:
    """The pid written in ``budget_dir``'s lock file, or ``?``."""
    with contextlib.suppress(OSError, IndexError):
        return (Path(budget_dir) / LOCK).read_text().split()[0]
    return "?"


def hold(lock: IO[str], budget_dir: Path) -> Lease:
    """Write this process's pid and a new token into ``lock`` (already ``flock``-ed) and
    return the lease of the tasks this batch sends."""
    token = uuid.uuid4().hex
    lock.seek(0)
    lock.truncate()
    lock.write(f"{os.getpid()} {token}\n")
    lock.flush()
    return Lease(str(Path(budget_dir).resolve() / LOCK), token)


def release(lock: IO[str]) -> None:
    """Clear the token (the batch is over), while the lock is still held."""
    with contextlib.suppress(OSError, ValueError):
        lock.seek(0)
        lock.truncate()
        lock.flush()
