"""What the benchmarks share: the machine they measured on, the commit they measured, an
older commit's tree to measure beside it, and a worker process on either tree.

A side-by-side benchmark runs its own script again as a worker (``--worker SPEC``) with the
``src`` of the tree being measured first on ``PYTHONPATH``, one thread, alternating the trees
round by round; the worker prints its result as the last line of JSON.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
ONE_THREAD = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}


def git(*args: str, cwd: Path = REPO) -> str:
    """``git -C cwd args``' output, stripped; a failing command raises."""
    return subprocess.run(["git", "-C", str(cwd), *args], check=True, capture_output=True,
                          text=True).stdout.strip()


def commit(tree: Path = REPO, paths: Sequence[str] = ("src",)) -> str:
    """``tree``'s short commit, ``+dirty`` where ``paths`` have uncommitted changes."""
    dirty = git("status", "--porcelain", "--", *paths, cwd=tree)
    return git("rev-parse", "--short", "HEAD", cwd=tree) + ("+dirty" if dirty else "")


def worktree(rev: str, root: Path, prefix: str, repo: Path = REPO) -> Path:
    """A detached worktree of ``repo`` at ``rev``, ``root/<prefix>_<rev>``, made once and
    reused."""
    path = Path(root) / f"{prefix}_{rev}"
    if not (path / "src").is_dir():
        git("worktree", "add", "--detach", str(path), rev, cwd=repo)
    return path


def run_worker(script: str | Path, spec: Mapping[str, Any], tree: Path = REPO,
               python: str = sys.executable, env: Mapping[str, str] | None = None
               ) -> dict[str, Any]:
    """``python script --worker SPEC`` on ``tree``'s code, one thread (and ``env`` on top);
    its last line, read as JSON. The CGLSTM kernel is built once per kernel source (wherever
    the tree is), so trees whose kernels differ never rebuild each other's."""
    env = {**os.environ, **ONE_THREAD, **(env or {}), "PYTHONPATH": str(Path(tree) / "src")}
    out = subprocess.run([python, str(script), "--worker", json.dumps(spec)], env=env,
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``), else what :mod:`platform` knows."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> dict[str, Any]:
    """Where it was measured, as the side-by-side files record it: host and architecture,
    CPU model, cores."""
    return {"machine": f"{platform.node() or 'vm'} ({platform.machine()})",
            "cpu": cpu_model(), "cores": os.cpu_count()}


def machine_line() -> str:
    """Where it was measured in one field, as the steps-to-competence and rate files record
    it: ``host (N cores, arch)``."""
    return f"{platform.node() or 'vm'} ({os.cpu_count()} cores, {platform.machine()})"
