"""What a published run cost, from its manifest: the README's measured totals.

    python scripts/published_costs.py results/small

Prints a Markdown table: the training runs (how many, their CPU-hours: user + system time of
each run's process, and the sum of their wall times) and the notebooks (how many, the sum of
their wall times), then the least wall time that work needs on the machine's cores: the
training's CPU-hours plus the notebooks' wall hours, over the cores. A run's wall time also
counts the time its batch was paused or shared its cores with other work, so the CPU-hours
are what the training cost. The
README pastes it between ``<!-- measured:<budget>:start -->`` and ``...:end -->``, and a test
keeps the two equal. The manifest records the last piece of a run that was resumed over
several batches, so such a run counts only that piece; the table says how many there were
and what share of their steps the recorded pieces trained.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def costs(budget_dir: Path, cores: int = 2) -> str:
    """The Markdown table of ``budget_dir``'s manifest."""
    manifest = json.loads((Path(budget_dir) / "manifest.json").read_text())
    runs = [r for r in manifest.get("training", {}).values() if r.get("status") == "ok"]
    notebooks = [r for r in manifest["runs"].values() if r.get("status") == "ok"]
    cpu_h = sum(r.get("cpu_seconds") or 0 for r in runs) / 3600
    train_h = sum(r.get("seconds") or 0 for r in runs) / 3600
    nb_h = sum(r.get("seconds") or 0 for r in notebooks) / 3600
    resumed = [r for r in runs if r.get("resumed_at")]
    share = (sum(r["steps"] - r["resumed_at"] for r in resumed)
             / max(1, sum(r["steps"] for r in resumed)))
    note = (f"{len(resumed)} of the runs were resumed from an earlier batch's part; their "
            f"recorded pieces trained {share:.0%} of their steps, and only those pieces are "
            "counted." if resumed else "No run was resumed: every run is counted whole.")
    return "\n".join([
        "| stage | tasks | CPU-hours | wall hours, summed |",
        "| --- | ---: | ---: | ---: |",
        f"| training runs | {len(runs)} | {cpu_h:.1f} | {train_h:.1f} |",
        f"| notebooks | {len(notebooks)} | — | {nb_h:.1f} |",
        f"| **least wall time on {cores} cores** (CPU-hours and notebooks over the cores) | | | "
        f"**{(cpu_h + nb_h) / cores:.1f}** |",
        "",
        note,
    ])


if __name__ == "__main__":
    if len(sys.argv) != 2 or not (Path(sys.argv[1]) / "manifest.json").is_file():
        sys.exit("usage: python scripts/published_costs.py <out>/<budget> (a folder with "
                 "the runner's manifest.json)")
    print(costs(Path(sys.argv[1])))
