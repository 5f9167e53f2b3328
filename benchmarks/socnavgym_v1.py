"""SocNavGym-v1 (``SOCNAV_V1``) steps per second, optionally beside an older commit.

    PYTHONPATH=src .venv/bin/python benchmarks/socnavgym_v1.py [--baseline da7e2a0] \\
        [--steps 300] [--rounds 15] [--humans default sfm sfm:10] [--csv PATH]

Each crowd runs in its own worker subprocess per code version — the working tree's
``src`` ("new") and, with ``--baseline REV``, ``git archive REV src`` unpacked in a temp
folder ("old", the repository itself untouched) — and the two alternate: ``--rounds``
rounds of ``--steps`` env steps each, both workers warm, the one that goes first
alternating. The robot takes seeded random actions (of SocNavGym-v1's four), an episode
that ends is reset and the resets are timed too, as in training. Both versions walk the
same steps; each round's observations, rewards and flags are hashed outside the clock, and
the hashes of old and new must agree (the speed-up keeps the trajectories bit for bit).

Crowds (``--humans``): ``default``, SocNavGym-v1's own mix (3 humans, each ORCA or social
force at random); ``sfm``, 3 social-force humans; ``MODEL:N`` N humans of one model.
Rates are per CPU second of the worker (``time.process_time``: on a machine that other
work shares, the steadier clock) and per wall second; each is the median over rounds, the
ratio new / old the median of the rounds' ratios. The target of the training-speed issue:
SocNavGym-v1 with social-force humans at least 3 × the baseline's rate.

Writes ``data/measured/socnav_speed.csv`` (``--csv``), one row per crowd, with the machine,
both commits and the date (see ``data/measured/README.md``). Not a test.
"""

from __future__ import annotations

import argparse
import datetime
import hashlib
import json
import os
import platform
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path
from typing import Any

import pandas as pd
from bench_tools import REPO, commit, git
from bench_tools import machine as where

CSV = REPO / "data" / "measured" / "socnav_speed.csv"
TARGET = 3.0  # SocNavGym-v1 with social-force humans: at least 3 x the baseline's steps/s


# -- the worker (a subprocess, on whichever code its PYTHONPATH names) ----------------------
def worker(spec: dict[str, Any]) -> None:
    """Build the env of ``spec``, then per line on stdin (a number of steps) walk that many
    steps and print one JSON line: CPU and wall seconds, and a hash of what it saw."""
    from dataclasses import replace

    import numpy as np

    from thesis_lib.envs.socnav import SOCNAV_V1, SocNavEnv

    cfg = SOCNAV_V1
    if spec["model"] != "default":
        n = spec["n"]
        cfg = replace(SOCNAV_V1, human_model=spec["model"], n_humans=(n, n), max_humans=n)
    env = SocNavEnv(cfg)
    env.reset(seed=spec["seed"])
    rng = np.random.default_rng(spec["seed"])
    n_actions = int(env.action_space.n)
    print(json.dumps({"ready": True}), flush=True)
    for line in sys.stdin:
        steps = int(line)
        actions = rng.integers(n_actions, size=steps).tolist()
        seen = []
        c0, t0 = time.process_time(), time.perf_counter()
        for a in actions:
            obs, r, terminated, truncated, _ = env.step(a)
            seen.append((obs, r, terminated, truncated))
            if terminated or truncated:
                env.reset()
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        h = hashlib.sha256()
        for obs, r, terminated, truncated in seen:
            h.update(obs.tobytes())
            h.update(np.float64(r).tobytes())
            h.update(bytes([terminated, truncated]))
        print(json.dumps({"cpu_s": cpu, "wall_s": wall, "hash": h.hexdigest()}), flush=True)


# -- orchestration ---------------------------------------------------------------------------
def _unpack(rev: str, root: Path) -> Path:
    """``src`` of ``rev`` in ``root`` (by ``git archive``: no worktree, no checkout)."""
    archive = root / "src.tar"
    with archive.open("wb") as f:
        subprocess.run(["git", "-C", str(REPO), "archive", rev, "src"], check=True, stdout=f)
    with tarfile.open(archive) as t:
        t.extractall(root, filter="data")
    return root / "src"


def machine() -> dict[str, Any]:
    """What the rates were measured on: host, CPU model, cores, Python and numpy."""
    import numpy as np

    return {**where(), "python": platform.python_version(), "numpy": np.__version__}


class Worker:
    """One worker subprocess on the code in ``src``."""

    def __init__(self, src: Path, spec: dict[str, Any]):
        env = {**os.environ, "PYTHONPATH": str(src), "OMP_NUM_THREADS": "1"}
        self.proc = subprocess.Popen([sys.executable, __file__, "--worker", json.dumps(spec)],
                                     env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     text=True)
        self._read()

    def _read(self) -> dict[str, Any]:
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"a worker died (exit {self.proc.wait()})")
        return json.loads(line)

    def run(self, steps: int) -> dict[str, Any]:
        self.proc.stdin.write(f"{steps}\n")
        self.proc.stdin.flush()
        return self._read()

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait()


def crowd(name: str) -> dict[str, Any]:
    """``default``, ``sfm`` (3 humans) or ``MODEL:N`` as a worker's spec."""
    model, _, n = name.partition(":")
    return {"name": name, "model": model, "n": int(n or 3)}


def measure(spec: dict[str, Any], trees: dict[str, Path], steps: int, rounds: int
            ) -> dict[str, Any]:
    workers = {k: Worker(src, spec) for k, src in trees.items()}
    runs: dict[str, list[dict[str, Any]]] = {k: [] for k in trees}
    try:
        for i in range(rounds):
            for k in (list(trees)[::-1] if i % 2 else list(trees)):
                runs[k].append(workers[k].run(steps))
    finally:
        for w in workers.values():
            w.close()
    row: dict[str, Any] = {"humans": spec["name"], "steps": steps, "rounds": rounds}
    for k, rs in runs.items():
        row[f"{k}_steps_per_s"] = statistics.median(steps / r["cpu_s"] for r in rs)
        row[f"{k}_wall_steps_per_s"] = statistics.median(steps / r["wall_s"] for r in rs)
    if "old" in runs:
        row["ratio"] = statistics.median(o["cpu_s"] / n["cpu_s"]
                                         for o, n in zip(runs["old"], runs["new"], strict=True))
        row["wall_ratio"] = statistics.median(
            o["wall_s"] / n["wall_s"] for o, n in zip(runs["old"], runs["new"], strict=True))
        row["identical"] = all(o["hash"] == n["hash"]
                               for o, n in zip(runs["old"], runs["new"], strict=True))
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--baseline", help="a git revision to measure beside the working tree")
    ap.add_argument("--steps", type=int, default=300, help="env steps per round")
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--humans", nargs="+", default=["default", "sfm", "sfm:10"],
                    help="crowds: default, sfm, or MODEL:N (e.g. orca:3, sfm:10)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--csv", type=Path, default=CSV, help="where to write the rows")
    ap.add_argument("--no-csv", action="store_true", help="print only")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        worker(json.loads(a.worker))
        return
    with tempfile.TemporaryDirectory() as tmp:
        trees = {"new": REPO / "src"}
        baseline = None
        if a.baseline:
            baseline = git("rev-parse", "--short", a.baseline)
            trees["old"] = _unpack(baseline, Path(tmp))
        rows = []
        for name in a.humans:
            row = measure({**crowd(name), "seed": a.seed}, trees, a.steps, a.rounds)
            rows.append(row)
            print(json.dumps(row), flush=True)
    where = machine()
    today = datetime.date.today().isoformat()
    df = pd.DataFrame([{**r, "baseline": baseline, "commit": commit(), **where,
                        "measured": today} for r in rows])
    rates = ["old_steps_per_s", "new_steps_per_s", "ratio", "old_wall_steps_per_s",
             "new_wall_steps_per_s", "wall_ratio", "identical"]
    df = df[["humans", "steps", "rounds", *[c for c in rates if c in df],
             "baseline", "commit", *where, "measured"]]
    print(df[["humans", *[c for c in rates if c in df]]].round(3).to_string(index=False))
    if a.baseline:
        for r in rows:
            if r["humans"] in ("default", "sfm"):
                met = "met" if r["ratio"] >= TARGET else "NOT met"
                print(f"  {r['humans']}: new / old {r['ratio']:.2f} per CPU second, "
                      f"{r['wall_ratio']:.2f} per wall second (target >= {TARGET}: {met}); "
                      f"trajectories {'identical' if r['identical'] else 'DIFFER'}")
    if not a.no_csv:
        a.csv.parent.mkdir(parents=True, exist_ok=True)
        df.round(3).to_csv(a.csv, index=False)
        print(f"wrote {a.csv}")


if __name__ == "__main__":
    main()
