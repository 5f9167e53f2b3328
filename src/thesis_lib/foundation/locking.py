"""POSIX file locks, or a clear refusal where there are none.

The cache (:mod:`thesis_lib.foundation.cache`), the declared training runs, the batch runner and its
lease all coordinate through ``fcntl.flock``: two notebooks train a shared model once, one
batch writes an output folder at a time, no task outlives its batch. Windows has no
``fcntl``, and a lock that silently does nothing there would let two processes write the
same run, so the workbook refuses that platform instead of emulating it. A module that locks
takes ``fcntl`` from :func:`require_fcntl`, so importing it on Windows raises
:class:`UnsupportedPlatform`, naming the platform and the fix (WSL), rather than a bare
``No module named 'fcntl'``.
"""

from __future__ import annotations

import sys
from types import ModuleType

try:
    import fcntl as _fcntl
except ImportError:  # Windows, or an interpreter built without it
    _fcntl = None


class UnsupportedPlatform(ImportError):
    """The platform lacks the POSIX file locks the workbook relies on. An ImportError, so
    code that probes an optional import sees it as one."""


def problem() -> str | None:
    """Why this platform cannot run the workbook (one line naming the fix), or None."""
    if _fcntl is not None:
        return None
    where = "Windows" if sys.platform in ("win32", "cygwin") else "this platform"
    return (f"thesis_lib needs POSIX file locks (fcntl.flock) to share its caches and to run "
            f"batches, and {where} ({sys.platform}) has none. Fix: run the workbook under "
            "WSL (Windows Subsystem for Linux: `wsl --install`, then clone the repository "
            "and run `make tables` inside it), on Linux or on macOS")


def require_fcntl() -> ModuleType:
    """The ``fcntl`` module; :class:`UnsupportedPlatform` where there is none."""
    if _fcntl is None:
        raise UnsupportedPlatform(problem())
    return _fcntl
