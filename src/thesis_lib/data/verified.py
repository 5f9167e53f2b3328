"""Is a cached dataset intact? MNIST and Fashion-MNIST checked against their pinned sha256
(:data:`thesis_lib.data.mnist.SHA256`) wherever they are used, cheaply enough to repeat.

:func:`check` is what the runner's pre-flight (``thesis_lib.workbook.registry``, so also
``workbook.start``) and ``python -m thesis_lib.data status`` ask: it names every file that
no longer matches, and :meth:`CacheState.problem` says so with the fix
(``python -m thesis_lib.data fetch <name>``, which replaces them).

Hashing a dataset in full (MNIST: 55 MB of decompressed IDX bytes) on every load and every
pre-flight check would be slow, and checking only that the files exist lets a bit-rotted
copy load silently. So a file whose content hash matched its pinned checksum, after a fetch
or after a full check, is remembered in ``<folder>/.verified.json`` by its size, its
``mtime_ns`` and that hash. A later check compares size and mtime with the memo and hashes
the file in full again only when either differs: any ordinary write to a file (an
overwrite, a partial copy, a new download) moves its mtime, so it is hashed again and a
damaged file is caught. A change that keeps both the size and the nanosecond mtime goes
unseen until a full check (``full=True``; ``python -m thesis_lib.data status --full``):
one restored with ``touch -r``, or decay on the medium itself, which no write caused.

The memo is an optimisation, never the authority: a folder where it cannot be written
(read-only) is hashed in full every time, and an unreadable or malformed memo is ignored.
Files that do not match are never remembered, so they are hashed again at every check.

IMDB and Penn Treebank have no pinned checksums (no copy was reachable here to compute one
from): for them only the layout is checked (:func:`thesis_lib.data.imdb.find_aclimdb`,
:func:`thesis_lib.data.ptb.find_ptb`), and a damaged file there goes unseen.

This module sits beside the loaders, not inside them, on purpose: every trained model's
cache key hashes the data modules it imports (:mod:`thesis_lib.foundation.cache`), so an edit to
``mnist.py`` would retrain them; a module they do not import changes no key.
"""

from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, NamedTuple

from thesis_lib.data import idx, mnist
from thesis_lib.data._common import shown
from thesis_lib.foundation.outputs import write_json

#: The memo's file name, inside the dataset's folder.
MEMO_NAME = ".verified.json"


def _stat(path: Path) -> tuple[int, int]:
    st = path.stat()
    return st.st_size, st.st_mtime_ns


def read_memo(folder: Path) -> dict[str, dict[str, Any]]:
    """File name -> {"size", "mtime_ns", "sha256"} for the files verified in ``folder``
    ({} when there is no memo, or one that cannot be read)."""
    try:
        memo = json.loads((Path(folder) / MEMO_NAME).read_text())
    except (OSError, ValueError):
        return {}
    return memo if isinstance(memo, dict) else {}


def _write_memo(folder: Path, memo: Mapping[str, Mapping[str, Any]]) -> None:
    # A read-only folder: every check hashes in full, which is slower, not wrong.
    with contextlib.suppress(OSError):
        write_json(Path(folder) / MEMO_NAME, dict(memo))


def _entry(path: Path, sha256: str) -> dict[str, Any]:
    size, mtime_ns = _stat(path)
    return {"size": size, "mtime_ns": mtime_ns, "sha256": sha256}


def remember(folder: Path, verified: Mapping[Path, str]) -> None:
    """Record the files of ``verified`` (path -> its verified content hash) as they are now,
    e.g. right after a fetch copied them in; the memo keeps only files still in ``folder``."""
    folder = Path(folder)
    memo = {name: e for name, e in read_memo(folder).items() if (folder / name).is_file()}
    memo.update({Path(p).name: _entry(Path(p), sha) for p, sha in verified.items()})
    _write_memo(folder, memo)


def mismatches(folder: Path, files: Mapping[str, Path], expected: Mapping[str, str],
               content_sha256: Callable[[Path], str], *, full: bool = False) -> list[Path]:
    """The files of ``files`` (key -> path in ``folder``) whose content hash is not
    ``expected[key]``, in the order given; [] when all match.

    A file is taken as verified without reading it when the memo of ``folder`` holds it with
    its current size and mtime and with the expected hash; any other file is hashed in full
    with ``content_sha256`` (one that cannot be read or decoded counts as a mismatch), and
    those that match are remembered. ``full`` hashes every file, whatever the memo says.
    """
    folder = Path(folder)
    memo = read_memo(folder)
    bad: list[Path] = []
    changed = False
    for key, path in files.items():
        path = Path(path)
        want = expected[key]
        seen = memo.get(path.name)
        try:
            size, mtime_ns = _stat(path)
        except OSError:
            bad.append(path)
            continue
        if (not full and isinstance(seen, dict) and seen.get("sha256") == want
                and seen.get("size") == size and seen.get("mtime_ns") == mtime_ns):
            continue
        try:
            ok = content_sha256(path) == want
        except (OSError, ValueError):  # unreadable, or not the format (idx.IDXError)
            ok = False
        if ok:
            memo[path.name] = {"size": size, "mtime_ns": mtime_ns, "sha256": want}
            changed = True
        else:
            bad.append(path)
            changed |= memo.pop(path.name, None) is not None
    if changed and os.path.isdir(folder):
        _write_memo(folder, memo)
    return bad


# ----- MNIST and Fashion-MNIST in the cache --------------------------------------------------
class CacheState(NamedTuple):
    """What :func:`check` found in the cache folder of one dataset."""

    name: str
    folder: Path
    files: dict[str, Path] | None  # the four files (stem -> path), None when some are missing
    damaged: tuple[str, ...]  # the names of those whose content does not match the pinned hash

    @property
    def ok(self) -> bool:
        return self.files is not None and not self.damaged

    def problem(self) -> str | None:
        """Why the dataset cannot be used, naming the files and the fix; None when ok."""
        fix = f"run `python -m thesis_lib.data fetch {self.name}`"
        if self.files is None:
            return (f"{self.name} is not in {shown(self.folder)}/ (need "
                    f"{', '.join(mnist.FILES.values())}, raw or .gz). Fix: {fix}")
        if self.damaged:
            return (f"{self.name} in {shown(self.folder)}/ is damaged: "
                    f"{', '.join(self.damaged)} {'does' if len(self.damaged) == 1 else 'do'} "
                    "not match the pinned sha256 (thesis_lib.data.mnist.SHA256). Fix: "
                    f"{fix}, which replaces the damaged files, or place verified copies there")
        return None

    def status_line(self) -> str:
        """One line of ``python -m thesis_lib.data status``."""
        folder = shown(self.folder)
        if self.files is None:
            return f"missing from {folder}/ (run `python -m thesis_lib.data fetch {self.name}`)"
        if self.damaged:
            return (f"checksum mismatch in {folder}/: {', '.join(self.damaged)} (run "
                    f"`python -m thesis_lib.data fetch {self.name}` to replace them)")
        return f"ok, verified in {folder}/"


def check(name: str, root: str | Path | None = None, *, full: bool = False) -> CacheState:
    """Whether ``root/<name>/`` (default ``data/cache``) holds the four files of ``mnist``
    or ``fashion_mnist`` with their pinned checksums: a file is hashed in full unless the
    memo remembers it verified at its current size and mtime, or always when ``full``."""
    files = mnist.cached_files(name, root)  # checks the name too
    folder = (Path(root) if root is not None else mnist.CACHE_DIR) / name
    if files is None:
        return CacheState(name, folder, None, ())
    bad = mismatches(folder, files, mnist.SHA256[name], idx.content_sha256, full=full)
    return CacheState(name, folder, files, tuple(p.name for p in bad))
