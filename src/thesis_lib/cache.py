"""What the cached trainers share (FallingBall and Table 6.9 predictors, world models,
chapter-5 agents): a file lock, so two notebooks that need the same model train it once,
and a hash of the library modules a trained model depends on, for its cache key."""

from __future__ import annotations

import fcntl
import functools
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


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


@functools.cache
def sources_hash(*sources: str) -> str:
    """Hash of the library files under ``sources`` (paths relative to ``thesis_lib``),
    computed once per process: an edit mid-run must not change a running job's keys."""
    from thesis_lib.batch.tasks import library_hash

    return library_hash(*sources)
