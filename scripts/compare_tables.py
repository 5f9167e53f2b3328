"""Compare the tables of two batch runs, cell by cell, except timing columns.

    python scripts/compare_tables.py figures-before/smoke figures/smoke

Every ``<artefact>/*.csv`` of the first folder must exist in the second with the same
columns and rows, and every cell must be byte-identical (as written), except the cells of
the timing columns and timing rows named below (wall-clock measurements, which differ
between any two runs). Prints one line per table and exits 1 on any difference.
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

#: Columns that hold wall-clock measurements (or ratios of them).
TIMING_COLUMNS = frozenset({
    "seconds", "ms_per_update",  # figs_7_5_7_6
    "wall_time_s", "predictor_ms_per_step", "wall_ratio_vs_fixed",
    "predictor_ratio_vs_fixed",  # figs_7_7_7_8
    "seconds_per_episode", "ms_per_step", "extra_time_per_step_pct",  # sec_5_3
    "train_minutes",  # sec_7_3_4
    "wall_clock_s", "x_gru (ours)",  # table_6_6
    "fwd_bwd_ms", "x_first", "latency_ms",  # table_6_7/speed
})
#: Rows of the long tables (their ``metric`` column) that hold wall-clock measurements.
TIMING_METRICS = frozenset({
    "prediction_time_s", "ms_per_sample", "test_time_s", "train_time_s",
    "avg_inference_time_ms", "avg_simulation_time_ms", "computational_efficiency_h",
})


def _read(path: Path) -> list[list[str]]:
    with path.open(newline="") as f:
        return list(csv.reader(f))


def compare(before: Path, after: Path) -> list[str]:
    """Differences between the tables under two budget folders (empty: identical)."""
    problems = []
    tables = sorted(before.glob("*/*.csv"))
    if not tables:
        return [f"no tables under {before}"]
    for old in tables:
        rel = old.relative_to(before)
        new = after / rel
        if not new.exists():
            problems.append(f"{rel}: missing after")
            continue
        a, b = _read(old), _read(new)
        if a[:1] != b[:1] or len(a) != len(b):
            problems.append(f"{rel}: columns or row count differ "
                            f"({len(a)} vs {len(b)} rows)")
            continue
        header = a[0] if a else []
        timing = {i for i, name in enumerate(header) if name in TIMING_COLUMNS}
        metric = header.index("metric") if "metric" in header else None
        diffs = set()
        for ra, rb in zip(a[1:], b[1:], strict=True):
            timed_row = metric is not None and ra[metric] in TIMING_METRICS
            for i, (x, y) in enumerate(zip(ra, rb, strict=True)):
                if x != y and i not in timing and not timed_row:
                    diffs.add(header[i])
        skipped = ", ".join(header[i] for i in sorted(timing))
        if diffs:
            problems.append(f"{rel}: differs in {', '.join(sorted(diffs))}")
        else:
            print(f"same      {rel}" + (f"  (timing columns skipped: {skipped})"
                                        if skipped else ""))
    return problems


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__)
        return 2
    problems = compare(Path(argv[0]), Path(argv[1]))
    for p in problems:
        print(f"DIFFERS   {p}")
    print(f"{len(problems)} table(s) differ" if problems else "every table is the same")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
