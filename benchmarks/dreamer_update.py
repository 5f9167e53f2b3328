"""CPU seconds of one DreamerV3 update per budget and RSSM cell, side by side with an older
commit: the training-speed issue's target is an update at most half of the baseline's.

    PYTHONPATH=src .venv/bin/python benchmarks/dreamer_update.py --baseline a86ac66 \\
        --budgets medium full --updates 20 --repeat 3

Each measurement runs in a fresh subprocess with one torch thread on continuous
LunarLander (the comparison's setting), on the code of one tree (``PYTHONPATH``): the working
tree ("new") and a ``git worktree`` of ``--baseline`` ("old", made under ``--worktrees`` if
missing). Both time the same configuration, this tree's
``experiments.ch7_dreamer_cell.DREAMER[budget]``, handed to the worker as its fields (so a
budget the old tree sizes otherwise is still timed at the new sizes). A worker fills the
replay with 2,000 random steps, runs one update to warm up, then times ``--updates``
updates (``time.process_time``: on a shared machine the steadier clock; wall time beside
it). Old and new alternate ``--repeat`` rounds, which of them goes first alternating too.
Rows go to ``data/measured/dreamer_update.csv`` (one per budget and cell, replacing that
pair's old row and keeping the others), written here, never by hand.
"""

from __future__ import annotations

import argparse
import datetime
import json
import statistics
import sys
import tempfile
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

from bench_tools import REPO, commit, run_worker, worktree
from bench_tools import machine as where

OUT = REPO / "data" / "measured" / "dreamer_update.csv"
TARGET = 0.5  # an update at most half of the baseline's CPU time
COLUMNS = ["budget", "cell", "config", "updates", "rounds", "old_cpu_s", "new_cpu_s",
           "ratio", "target_met", "old_wall_s", "new_wall_s", "baseline", "commit",
           "machine", "cpu", "cores", "torch", "measured"]


# -- the measurement (in a worker subprocess, on whichever code PYTHONPATH names) ----------
def worker(spec: dict[str, Any]) -> dict[str, float]:
    """Median CPU and wall seconds of ``spec["updates"]`` updates at ``spec["config"]``."""
    import torch

    from thesis_lib.agents.dreamer import DreamerConfig, DreamerV3
    from thesis_lib.experiments import ch7_comparison as c

    torch.set_num_threads(1)
    config = DreamerConfig(**{**spec["config"], "learning_starts": 10**9})  # replay only
    agent = DreamerV3(c.ENVIRONMENTS["lunarlander"].make(), spec["cell"], config,
                      seed=spec["seed"], device="cpu")
    agent.learn(2_000)  # random steps into the replay; no update yet
    agent.train_step()  # warm-up
    cpu, wall = [], []
    for _ in range(spec["updates"]):
        t0, c0 = time.perf_counter(), time.process_time()
        agent.train_step()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return {"cpu_s": statistics.median(cpu), "wall_s": statistics.median(wall)}


# -- orchestration -------------------------------------------------------------------------
def describe(config: Any) -> str:
    """A configuration in a few words: sizes, batch, horizon, train ratio."""
    return (f"deter {config.deter}, units {config.units}, latents {config.groups}x"
            f"{config.classes}, batch {config.batch_size}x{config.seq_len}, horizon "
            f"{config.horizon}, train ratio {config.train_ratio:g}")


def machine() -> dict[str, Any]:
    """Where: host, CPU, cores (:func:`bench_tools.machine`) and torch's version."""
    import torch

    return {**where(), "torch": torch.__version__}


def row(budget: str, cell: str, config: Any, old: list[dict], new: list[dict], updates: int,
        baseline: str, head: str) -> dict[str, Any]:
    """One CSV row from the rounds of old and new (medians over rounds)."""
    o, n = (statistics.median(r["cpu_s"] for r in runs) for runs in (old, new))
    ow, nw = (statistics.median(r["wall_s"] for r in runs) for runs in (old, new))
    return {"budget": budget, "cell": cell, "config": describe(config), "updates": updates,
            "rounds": len(new), "old_cpu_s": round(o, 4), "new_cpu_s": round(n, 4),
            "ratio": round(n / o, 3), "target_met": n / o <= TARGET,
            "old_wall_s": round(ow, 4), "new_wall_s": round(nw, 4), "baseline": baseline,
            "commit": head, **machine(), "measured": datetime.date.today().isoformat()}


def save(rows: list[dict[str, Any]], out: Path) -> None:
    """Put ``rows`` into ``out``, replacing the rows of the same budget and cell."""
    import pandas as pd

    from thesis_lib.foundation.outputs import atomic_write

    new = pd.DataFrame(rows, columns=COLUMNS)
    old = pd.read_csv(out) if out.exists() else pd.DataFrame(columns=COLUMNS)
    keys = set(zip(new["budget"], new["cell"], strict=True))
    kept = old[[(b, c) not in keys for b, c in zip(old["budget"], old["cell"], strict=True)]]
    table = pd.concat([kept, new]) if len(kept) else new
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(out, lambda p: table.sort_values(["budget", "cell"]).to_csv(p, index=False))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--baseline", help="the git revision before the change (required)")
    ap.add_argument("--budgets", nargs="+", default=["medium", "full"])
    ap.add_argument("--cells", nargs="+", default=["gru", "cglstm"])
    ap.add_argument("--updates", type=int, default=20, help="timed updates per worker")
    ap.add_argument("--repeat", type=int, default=3, help="alternating rounds")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--worktrees", type=Path, default=Path(tempfile.gettempdir()))
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        print(json.dumps(worker(json.loads(a.worker))))
        return
    if not a.baseline:
        ap.error("--baseline REV is required: the commit before the change")
    from thesis_lib.experiments.ch7_dreamer_cell import DREAMER

    trees = {"new": REPO, "old": worktree(a.baseline, a.worktrees, "dreamer_update")}
    head, baseline = commit(REPO), commit(trees["old"])
    rows = []
    for budget in a.budgets:
        config = DREAMER[budget]
        for cell in a.cells:
            spec = {"config": asdict(config), "cell": cell, "updates": a.updates,
                    "seed": a.seed}
            runs: dict[str, list[dict]] = {"new": [], "old": []}
            for i in range(a.repeat):
                for name in (("old", "new") if i % 2 else ("new", "old")):
                    runs[name].append(run_worker(__file__, spec, trees[name]))
                    print(f"{budget} {cell} [{name}] {runs[name][-1]['cpu_s']:.3f} CPU s per "
                          "update", file=sys.stderr, flush=True)
            rows.append(row(budget, cell, config, runs["old"], runs["new"], a.updates,
                            baseline, head))
            r = rows[-1]
            print(f"{budget} {cell}: {r['old_cpu_s']} -> {r['new_cpu_s']} CPU s per update, "
                  f"new/old {r['ratio']} (target <= {TARGET}: "
                  f"{'met' if r['target_met'] else 'missed'})", flush=True)
            save(rows, a.out)  # each pair as it comes
    print(f"wrote {len(rows)} row(s) to {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
