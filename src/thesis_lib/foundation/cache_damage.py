"""Damaged cache entries: found, named, set aside (kept) and rebuilt.

A :class:`~thesis_lib.foundation.cache.CachedRun` entry is *damaged* when its ``<stem>.json`` does
not parse (or holds no object), or, once finished, an output is gone, cut short or changed:

- outputs recorded with a digest (``"digests": {".zip": {"size": .., "sha256": ..}}``,
  written by :meth:`~thesis_lib.foundation.cache.CachedRun.finish`) must have that size and sha256;
- entries written before digests were recorded are checked as far as their files allow
  (:func:`file_damage`): a zip archive (SB3's ``.zip``, torch's ``.pt``, NumPy's ``.npz``)
  must open and pass its CRC check; other files are trusted, as before;
- resumable parts (``<stem>_parts/``) are checked by :func:`file_damage` before a run
  resumes from them: zip archives by their CRC, pickles (SB3's replay buffer) by their
  framing, which catches a cut-short buffer but not a flipped byte inside one;
- :func:`read_npz` also catches an archive that opens but lacks an array.

A damaged entry is never deleted: :func:`set_aside` moves its files into
``<stem>.damaged-<UTC time>/`` beside it (a parts folder becomes
``<stem>_parts.damaged-<UTC time>/``) and warns once (:class:`DamagedCache`), naming the
file, what was wrong and where it went; the caller then rebuilds, as for a missing entry.
:meth:`~thesis_lib.foundation.training_runs.TrainingRun.status` only reads: a damaged run is not
``done``, so the runner's training stage trains it. Each check reads its files whole (a
sha256 or a CRC pass: well under a second for the workbook's models). Not caught: a JSON
edited into other valid JSON (another key retrains, as other settings do), and an older
entry's damaged CSV. This is a bookkeeping module (:data:`thesis_lib.foundation.cache.BOOKKEEPING`):
no run's key depends on it.
"""

from __future__ import annotations

import glob
import hashlib
import json
import os
import time
import warnings
import zipfile
import zlib
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol

from thesis_lib.foundation.outputs import atomic_write


class Entry(Protocol):
    """What :func:`read_npz` needs of a cache entry: a
    :class:`~thesis_lib.foundation.cache.CachedRun` (named here by its methods alone, so this
    module does not import the cache that imports it)."""

    def path(self, suffix: str) -> Path: ...

    def set_aside(self, why: str, outputs: Sequence[str] = ()) -> Path: ...

ZIP_MAGIC = b"PK\x03\x04"
#: Suffixes whose files are always zip archives (SB3's models, NumPy's archives): one that
#: does not open as a zip is damaged. Other files (torch's ``.pt``) are checked as zips when
#: they start like one: torch's own older format is no zip, nor is a test's stand-in.
ZIP_SUFFIXES = frozenset({".zip", ".npz"})


class DamagedCache(UserWarning):
    """A cache entry was damaged: it was set aside (see :func:`set_aside`) to be rebuilt."""


def file_digest(path: Path) -> dict[str, Any]:
    """``{"size": bytes, "sha256": hex}`` of the file at ``path``."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        while chunk := fh.read(1 << 20):
            h.update(chunk)
    return {"size": Path(path).stat().st_size, "sha256": h.hexdigest()}


def file_damage(path: Path) -> str | None:
    """What is wrong with ``path`` as far as it can tell without a digest (None: nothing).
    A zip archive (by its first bytes, or a suffix of :data:`ZIP_SUFFIXES`) must open and
    pass its CRC check: cut short or a flipped byte is caught, a ``.pt`` whose first bytes
    were overwritten is not. A ``.pkl`` must be a whole pickle (its protocol header and
    closing STOP opcode). Other files are trusted."""
    path = Path(path)
    size = path.stat().st_size
    with open(path, "rb") as fh:
        head = fh.read(4)
        fh.seek(max(size - 1, 0))
        tail = fh.read(1)
    if path.suffix == ".pkl":
        return None if head[:1] == b"\x80" and tail == b"." else \
            f"is not a whole pickle ({size} bytes, cut short or overwritten)"
    if head != ZIP_MAGIC and path.suffix not in ZIP_SUFFIXES:
        return None
    try:
        with zipfile.ZipFile(path) as z:
            bad = z.testzip()
    except (zipfile.BadZipFile, zlib.error, OSError, EOFError, ValueError) as e:
        return f"is not a readable zip archive ({size} bytes; {type(e).__name__}: {e})"
    return None if bad is None else f"fails the CRC check of its member {bad!r}"


def parts_damage(parts: Path) -> str | None:
    """What is wrong with the first damaged file in a parts folder (see :func:`file_damage`),
    or None. An interrupted write's hidden ``.*.tmp`` file is no part and is skipped."""
    for f in sorted(Path(parts).rglob("*")):
        if f.is_file() and not (f.name.startswith(".") and f.name.endswith(".tmp")) \
                and (why := file_damage(f)) is not None:
            return f"{f.relative_to(parts)} in {Path(parts).name} {why}"
    return None


def read_meta(path: Path) -> tuple[dict[str, Any], str | None]:
    """An entry's JSON and what is wrong with it: ``({}, None)`` when there is none,
    ``({}, why)`` when it does not parse or holds no JSON object."""
    path = Path(path)
    if not path.exists():
        return {}, None
    try:
        meta = json.loads(path.read_text())
    except ValueError as e:  # JSONDecodeError, or bytes that are no UTF-8
        return {}, f"{path.name} is not valid JSON ({type(e).__name__}: {e})"
    if not isinstance(meta, dict):
        return {}, f"{path.name} holds a JSON {type(meta).__name__}, not an object"
    return meta, None


def entry_damage(stem: Path, meta: Mapping[str, Any], outputs: Sequence[str] | None = None
                 ) -> str | None:
    """What is wrong with the outputs of the finished entry at ``stem`` whose JSON says
    ``meta`` (None: nothing found). Each output it recorded must have its recorded size and
    sha256; each of ``outputs`` it did not record (all of them, for an entry written before
    digests were recorded) must pass :func:`file_damage`. ``outputs=None``: the recorded
    ones, or, for an older entry, the files beside the stem that :func:`file_damage` can
    check (zip suffixes, ``.pt``)."""
    stem, digests = Path(stem), meta.get("digests")
    if digests is not None and not (isinstance(digests, dict) and all(
            isinstance(d, dict) and {"size", "sha256"} <= d.keys() for d in digests.values())):
        return f"{stem.name}.json records malformed digests"
    digests = digests or {}
    for suffix, want in digests.items():
        p = stem.with_name(stem.name + suffix)
        if not p.is_file():
            return f"{p.name} is missing"
        if (size := p.stat().st_size) != want["size"]:
            return f"{p.name} has {size} bytes, not the {want['size']} it was written with"
        if file_digest(p)["sha256"] != want["sha256"]:
            return f"{p.name} differs from what was written (its sha256 changed)"
    if outputs is None:
        outputs = () if "digests" in meta else [
            p.name[len(stem.name):] for p in stem.parent.glob(f"{glob.escape(stem.name)}.*")
            if p.suffix in {*ZIP_SUFFIXES, ".pt"} and p.is_file()]
    for suffix in outputs:
        p = stem.with_name(stem.name + suffix)
        if suffix not in digests and p.is_file() and (why := file_damage(p)) is not None:
            return f"{p.name} {why}"
    return None


def set_aside(path: Path, why: str, files: Iterable[Path] | None = None) -> Path:
    """Keep a damaged cache entry for inspection, out of the cache's way, and say so:
    ``path`` itself (a file or a folder) is renamed ``<path>.damaged-<UTC time>``; given
    ``files``, those of them that exist move into a new folder of that name instead. One
    :class:`DamagedCache` warning names ``path``, ``why``, and where it went. Nothing is
    deleted (remove the folder once inspected). Returns the new path."""
    path = Path(path)
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    dest, n = path.with_name(f"{path.name}.damaged-{stamp}"), 1
    while dest.exists():  # a second one within the second
        n += 1
        dest = path.with_name(f"{path.name}.damaged-{stamp}-{n}")
    if files is None:
        os.replace(path, dest)
        what = path.name
    else:
        moved = [Path(f) for f in dict.fromkeys(map(Path, files)) if Path(f).is_file()]
        dest.mkdir(parents=True)
        for f in moved:
            os.replace(f, dest / f.name)
        what = ", ".join(f.name for f in moved) or "nothing"
    warnings.warn(f"damaged cache entry {path}: {why}; moved {what} to {dest} (kept for "
                  "inspection), so it will be rebuilt", DamagedCache, stacklevel=3)
    return dest


def read_npz(run: Entry, suffix: str, names: Sequence[str]) -> dict[str, Any] | None:
    """The arrays ``names`` of the run's NumPy archive ``<stem><suffix>``, read whole (so
    each member's CRC is checked), or None when it cannot be read or lacks one of them:
    then the run is set aside (``run.set_aside``) and the caller rebuilds it."""
    import numpy as np

    path = run.path(suffix)
    try:
        with np.load(path, allow_pickle=False) as z:
            return {name: z[name] for name in names}
    except (KeyError, zipfile.BadZipFile, zlib.error, OSError, EOFError, ValueError) as e:
        run.set_aside(f"{path.name} cannot be read ({type(e).__name__}: {e})", (suffix,))
        return None


def save_npz(path: Path, arrays: Mapping[str, Any]) -> Path:
    """Write ``arrays`` as a compressed NumPy archive at ``path``, atomically (closed and
    renamed into place whole)."""
    import numpy as np

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as fh:  # a file object: NumPy would append ".npz" to a name
            np.savez_compressed(fh, **arrays)
    return atomic_write(path, write)
