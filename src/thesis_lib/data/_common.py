"""What the dataset modules share: the cache root, checksums, atomic copies, short-timeout
downloads, and the error a failed fetch raises (which lists every source it tried)."""

from __future__ import annotations

import hashlib
import os
import shutil
import urllib.request
from pathlib import Path

from thesis_lib.foundation.paths import DATA_DIR, REPO_ROOT

#: Downloads and fetched datasets live here (git-ignored).
CACHE_DIR = DATA_DIR / "cache"
#: Seconds a download may wait for a host; offline, name lookup fails at once anyway.
URL_TIMEOUT = 5.0


class FetchError(RuntimeError):
    """No source could provide a dataset; the message says what was tried and the fix."""


def shown(path: Path) -> str:
    """A path as a person would type it: relative to the repository when inside it, as
    written or once its links are followed (``data/cache`` may be a link out of the
    checkout: it is still shown as ``data/cache/...``, never as the machine's path)."""
    for p in (Path(path).absolute(), Path(path).resolve()):
        try:
            return str(p.relative_to(REPO_ROOT))
        except ValueError:
            continue
    return str(path)


def sha256_bytes(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def copy_atomic(src: Path, dst: Path) -> None:
    """Copy so that a reader never sees half a file (an interrupted fetch leaves none)."""
    dst.parent.mkdir(parents=True, exist_ok=True)
    part = dst.with_name(dst.name + ".part")
    shutil.copyfile(src, part)
    os.replace(part, dst)


def download(url: str, dst: Path, timeout: float = URL_TIMEOUT) -> Path:
    """Fetch ``url`` into ``dst``; raises ``OSError`` (URLError, timeout) on failure."""
    dst.parent.mkdir(parents=True, exist_ok=True)
    part = dst.with_name(dst.name + ".part")
    with urllib.request.urlopen(url, timeout=timeout) as resp, open(part, "wb") as out:
        shutil.copyfileobj(resp, out, length=1 << 20)
    os.replace(part, dst)
    return dst


def tried_message(what: str, tried: list[tuple[str, str]], fix: str) -> str:
    lines = [f"could not obtain {what}. Tried, in order:"]
    lines += [f"  - {source}: {reason}" for source, reason in tried]
    lines.append(f"Fix: {fix}")
    return "\n".join(lines)
