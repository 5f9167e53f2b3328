"""The training-speed issue's targets, each met, missed or not yet measured, read from the
measurement files under ``data/measured/`` (never typed by hand).

    PYTHONPATH=src .venv/bin/python benchmarks/speed_targets.py --markdown

prints the block that ``docs/costs.md`` shows between its ``speed-targets`` markers; a test
keeps the two equal, so a new measurement file changes the page in the same commit.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import NamedTuple

import pandas as pd

REPO = Path(__file__).resolve().parents[1]
MEASURED = REPO / "data" / "measured"
SOCNAV_TARGET = 3.0  # SocNavGym-v1 with social-force humans: at least 3 x the old speed
HYBRID_TARGET = 2.0  # a hybrid's CPU time per env step at most 2 x plain SAC's, at full
DREAMER_TARGET = 0.5  # one DreamerV3 update at most half the CPU time of the old code's
COMPETENCE_CPU_H = 1.5  # one DreamerV3 run of each cell competent on LunarLander within this
FULL_CPU_H = 5_000.0  # `--plan --budget full` at most this many CPU-hours
WORKERS = 100  # the cluster the README prices `full` on
COMPETENCE_COMMAND = "python benchmarks/dreamer_steps_to_competence.py --jobs 2"


class Target(NamedTuple):
    """One target: what it asks, what was measured (in words, from the file) and whether it
    was met (``None``: not measured yet)."""

    target: str
    measured: str
    met: bool | None
    source: str

    @property
    def verdict(self) -> str:
        return {True: "met", False: "missed", None: "not measured yet"}[self.met]


def _read(name: str) -> pd.DataFrame | None:
    path = MEASURED / name
    return pd.read_csv(path) if path.exists() else None


def socnav(table: pd.DataFrame | None) -> Target:
    """SocNavGym-v1 at least 3 x faster with social-force humans, trajectories identical."""
    what = f"SocNavGym-v1 with social-force humans ≥ {SOCNAV_TARGET:g} × the old env steps/s"
    if table is None:
        return Target(what, "no socnav_speed.csv", None, "socnav_speed.csv")
    rows = table[table["humans"].isin(["default", "sfm"])]
    worst, same = float(rows["ratio"].min()), bool(rows["identical"].all())
    return Target(what, f"{worst:.2f} × (the slower of the default and social-force crowds); "
                  f"trajectories {'identical' if same else 'DIFFERENT'}",
                  worst >= SOCNAV_TARGET and same, "socnav_speed.csv")


def hybrids(table: pd.DataFrame | None) -> list[Target]:
    """Each hybrid's CPU seconds per env step over plain SAC's at ``full``."""
    what = "SAC + CGLSTM ({}) ≤ {:g} × plain SAC's CPU s per env step at `full`"
    out = []
    for key, name in (("sac_cglstm_fixed", "fixed 8"), ("sac_cglstm_adaptive", "adaptive")):
        row = None if table is None else table[(table["measurement"] == key)
                                              & (table["budget"] == "full")]
        if row is None or row.empty or pd.isna(row["hybrid_sac_ratio"].iloc[0]):
            out.append(Target(what.format(name, HYBRID_TARGET), "not in training_speed.csv",
                              None, "training_speed.csv"))
            continue
        ratio = float(row["hybrid_sac_ratio"].iloc[0])
        out.append(Target(what.format(name, HYBRID_TARGET),
                          f"{ratio:.2f} × (commit {row['commit'].iloc[0]}, "
                          f"{int(row['steps'].iloc[0])} timed steps)",
                          ratio <= HYBRID_TARGET, "training_speed.csv"))
    return out


def dreamer_updates(table: pd.DataFrame | None) -> list[Target]:
    """One DreamerV3 update's CPU seconds, new over old, per budget and cell."""
    if table is None:
        return [Target(f"DreamerV3 update ≤ {DREAMER_TARGET:g} × the old CPU s",
                       "no dreamer_update.csv", None, "dreamer_update.csv")]
    return [Target(f"DreamerV3 ({r.cell.upper()}) update at `{r.budget}` ≤ {DREAMER_TARGET:g}"
                   " × the old CPU s",
                   f"{r.ratio:.2f} × ({r.new_cpu_s:.2f} s against {r.old_cpu_s:.2f} s, "
                   f"{r.updates} updates × {r.rounds} rounds)",
                   bool(r.ratio <= DREAMER_TARGET), "dreamer_update.csv")
            for r in table.sort_values(["budget", "cell"], ascending=[False, True]).itertuples()]


def competence(table: pd.DataFrame | None) -> list[Target]:
    """Each cell's first competent test at ``medium`` within 1.5 CPU-hours of training."""
    out = []
    for cell in ("gru", "cglstm"):
        what = (f"DreamerV3 ({cell.upper()}) competent on LunarLander at `medium` within "
                f"{COMPETENCE_CPU_H:g} CPU-hours")
        rows = None if table is None else table[(table["env"] == "lunarlander")
                                               & (table["cell"] == cell)
                                               & (table["budget"] == "medium")]
        if rows is None or rows.empty:
            out.append(Target(what, f"not measured yet: `{COMPETENCE_COMMAND}`", None,
                              "dreamer_steps_to_competence.csv"))
            continue
        hit = rows[rows["success_rate"] >= 0.5].sort_values("step")
        if hit.empty:
            spent = float(rows["train_cpu_s"].max()) / 3600
            out.append(Target(what, f"not competent by step {int(rows['step'].max()):,} "
                              f"({spent:.2f} CPU-hours)",
                              False if spent >= COMPETENCE_CPU_H else None,
                              "dreamer_steps_to_competence.csv"))
            continue
        first = hit.iloc[0]
        hours = float(first["train_cpu_s"]) / 3600
        out.append(Target(what, f"step {int(first['step']):,}, {hours:.2f} CPU-hours",
                          hours <= COMPETENCE_CPU_H, "dreamer_steps_to_competence.csv"))
    return out


def full_plan(hours: float) -> Target:
    """`--plan --budget full` on an empty store, and what that is on 100 Dask workers."""
    days = hours / WORKERS / 24
    return Target(f"`--plan --budget full` ≤ {FULL_CPU_H:,.0f} CPU-hours",
                  f"{hours:,.0f} CPU-hours: {days:.1f} days on {WORKERS} workers",
                  hours <= FULL_CPU_H, "steps_per_second.csv")


def plan_hours(budget: str = "full") -> float:
    """The CPU-hours ``--plan --budget budget`` estimates on an empty store."""
    import tempfile

    from thesis_lib.batch.costs import estimate
    from thesis_lib.batch.runner import plan

    with tempfile.TemporaryDirectory() as folder:
        return float(estimate(plan(budget, Path(folder)).runs, budget).table["hours_left"].sum())


def targets(hours: float | None = None) -> list[Target]:
    """Every target, from the committed files (and the plan's total)."""
    hours = plan_hours() if hours is None else hours
    return [socnav(_read("socnav_speed.csv")), *hybrids(_read("training_speed.csv")),
            *dreamer_updates(_read("dreamer_update.csv")),
            *competence(_read("dreamer_steps_to_competence.csv")), full_plan(hours)]


def markdown(rows: list[Target]) -> str:
    """The docs block: one row per target."""
    lines = ["| target | measured | verdict | file |", "| --- | --- | --- | --- |"]
    lines += [f"| {t.target} | {t.measured} | **{t.verdict}** | `{t.source}` |" for t in rows]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--markdown", action="store_true", help="print the docs/costs.md block")
    ap.parse_args()
    print(markdown(targets()))


if __name__ == "__main__":
    main()
