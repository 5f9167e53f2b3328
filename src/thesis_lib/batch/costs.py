"""What a batch will cost before it starts: ``python -m thesis_lib.run --plan``.

Every training run the selected notebooks declare, whether it is done, partly done (the
steps of its latest part) or still to train, and the CPU-hours left, from measured steps
per second: first the rate of the same *family* (model, environment, sizes) among the runs
this store has finished, else the rate ``benchmarks/steps_per_second.py`` measured on a
reference machine (``data/measured/steps_per_second.csv``). A run trains on one core, so
its hours are CPU-hours; a run with neither rate is counted apart, never guessed.

A run counts env steps (the RL runs) or epochs (chapter 6's predictors, ``unit="epochs"``:
its steps are its epoch cap). Early stopping may end an epoch run before its cap, finished
all the same, so its estimate is an upper bound on what it will take.
"""

from __future__ import annotations

import statistics
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from thesis_lib.foundation.paths import DATA_DIR
from thesis_lib.foundation.training_runs import RunStatus, TrainingRun, unique

#: Steps per second measured per budget and family by ``benchmarks/steps_per_second.py``.
RATES_FILE = DATA_DIR / "measured" / "steps_per_second.csv"
RATE_COLUMNS = ("budget", "family", "steps_per_second", "machine", "measured")


def reference_rates(budget: str, path: Path = RATES_FILE) -> dict[str, float]:
    """The reference machine's steps per second at ``budget``, by family."""
    if not Path(path).exists():
        return {}
    table = pd.read_csv(path)
    rows = table[table["budget"] == budget]
    return {str(f): float(r) for f, r in zip(rows["family"], rows["steps_per_second"],
                                              strict=True) if r > 0}


def store_rates(runs: list[TrainingRun], statuses: list[RunStatus] | None = None
                ) -> dict[str, float]:
    """Steps per second of the finished ``runs`` (their ``statuses``, read when not given)
    that trained in one go (a resumed run's seconds cover only part of it in some
    trainers), the median per family. An epoch run counts the epochs it ran (its JSON's
    ``epochs_run``: early stopping may have ended it before its cap)."""
    seen: dict[str, list[float]] = {}
    for r, st in zip(runs, statuses or [r.status() for r in runs], strict=True):
        secs = st.meta.get("train_seconds")
        ran = st.meta.get(f"{r.unit}_run") or r.steps
        if st.state == "done" and secs and not st.meta.get("resumed_at"):
            seen.setdefault(r.family, []).append(ran / float(secs))
    return {f: statistics.median(v) for f, v in seen.items()}


@dataclass(frozen=True)
class Estimate:
    table: pd.DataFrame  # one row per run
    cpu_hours_left: float
    unknown: int  # runs left without a measured rate

    def lines(self, cores: int) -> list[str]:
        t = self.table
        out = [f"{'run':<48} {'notebooks':<28} {'state':<16} {'steps':>10} "
               f"{'steps/s':>8} {'rate from':<10} {'CPU-h left':>10}"]
        for _, r in t.iterrows():
            state = r.state if r.state != "partial" else f"partial {r.done_steps:,}"
            rate = _rate(r.rate)
            hours = f"{r.hours_left:.2f}" if r.hours_left == r.hours_left else "?"
            steps = f"{r.steps:,}" + ("" if r.unit == "steps" else f" {r.unit}")
            out.append(f"{r.run:<48} {r.notebooks:<28} {state:<16} {steps:>10} "
                       f"{rate:>8} {r.rate_source:<10} {hours:>10}")
        done = int((t["state"] == "done").sum())
        longest = t["hours_left"].max() if len(t) else 0.0
        longest = 0.0 if longest != longest else longest
        wall = max(self.cpu_hours_left / cores, longest)
        out.append(f"{len(t)} runs, {done} done; about {self.cpu_hours_left:,.1f} CPU-hours "
                   f"left" + (f" plus {self.unknown} run(s) without a measured rate"
                              if self.unknown else "")
                   + f"; on {cores} core(s) at least {wall:,.1f} h of wall time (the longest "
                     f"run alone: {longest:,.1f} h)")
        return out

    def markdown(self) -> str:
        """Per notebook: its runs, their env steps (or epochs, at most) and CPU-hours
        (shared runs count for every notebook that needs them, once in the total)."""
        t = self.table.assign(notebook=self.table["notebooks"].str.split(",")).explode(
            "notebook")
        lines = ["| notebook | training runs | env steps or epochs | CPU-hours |",
                 "| --- | ---: | ---: | ---: |"]
        for nb, g in t.groupby("notebook", sort=False):
            lines.append(f"| `{nb}` | {len(g)} | {_amounts(g)} | {_hours(g)} |")
        lines.append(f"| **all, each run once** | {len(self.table)} | "
                     f"{_amounts(self.table)} | {_hours(self.table)} |")
        return "\n".join(lines)


def _rate(rate: float) -> str:
    """Steps per second as text: ``1,702``, ``16``, ``0.42``; ``?`` unmeasured."""
    if rate != rate:
        return "?"
    return f"{rate:,.0f}" if rate >= 10 else f"{rate:.2g}"


def _amounts(rows: pd.DataFrame) -> str:
    """What ``rows`` train: ``1,800,000`` env steps, ``360 epochs``, or both."""
    steps = rows[rows["unit"] == "steps"]["steps"].sum()
    epochs = rows[rows["unit"] == "epochs"]["steps"].sum()
    shown = [f"{steps:,}"] if steps or not epochs else []
    return " + ".join(shown + ([f"{epochs:,} epochs"] if epochs else []))


def _hours(rows: pd.DataFrame) -> str:
    todo = rows[rows["state"] != "done"]
    unknown = int(todo["rate"].isna().sum())
    hours = f"{rows['hours_left'].sum(skipna=True):,.1f}"
    return hours + (f" + {unknown} unmeasured" if unknown else "")


def estimate(runs_by_artefact: Mapping[str, list[TrainingRun]], budget: str,
             rates_file: Path = RATES_FILE) -> Estimate:
    """The runs of ``runs_by_artefact`` (each once), where each stands, and the hours left."""
    runs = unique(r for rs in runs_by_artefact.values() for r in rs)
    users: dict[Path, list[str]] = {}
    for artefact, rs in runs_by_artefact.items():
        for r in rs:
            users.setdefault(Path(r.checkpoint).resolve(), []).append(artefact)
    statuses = [r.status() for r in runs]  # each run's files read once
    local, reference = store_rates(runs, statuses), reference_rates(budget, rates_file)
    rows = []
    for r, st in zip(runs, statuses, strict=True):
        rate, source = (local[r.family], "this store") if r.family in local else (
            (reference[r.family], "reference") if r.family in reference else (float("nan"), "-"))
        left = 0 if st.state == "done" else r.steps - st.steps
        rows.append({"run": r.name, "notebooks": ",".join(users[Path(r.checkpoint).resolve()]),
                     "family": r.family, "state": st.state, "steps": r.steps, "unit": r.unit,
                     "done_steps": st.steps, "rate": rate, "rate_source": source,
                     "hours_left": left / rate / 3600 if left else 0.0})
    table = pd.DataFrame(rows, columns=["run", "notebooks", "family", "state", "steps",
                                        "unit", "done_steps", "rate", "rate_source", "hours_left"])
    todo = table["state"] != "done"
    unknown = int((todo & table["rate"].isna()).sum())
    return Estimate(table, float(table["hours_left"].sum(skipna=True)), unknown)
