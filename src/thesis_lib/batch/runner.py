"""Plan, skip what is cached, execute the rest in parallel, record and report.

All parameters of all selected notebooks are validated before the first notebook starts;
one bad value stops the batch with exit code 2 and touches nothing. A failing notebook
does not stop the others: the batch ends with a summary and exit code 1.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import signal
import sys
import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from concurrent.futures import as_completed as futures_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from thesis_lib.batch import report
from thesis_lib.batch.execute import STAGING, execute, terminate_children
from thesis_lib.batch.manifest import Manifest, git_state
from thesis_lib.batch.tasks import Task, make_task
from thesis_lib.cache import library_hash
from thesis_lib.workbook.params import ParameterError
from thesis_lib.workbook.registry import REGISTRY, Registry


@dataclass
class Plan:
    budget: str
    out_root: Path
    tasks: list[Task] = field(default_factory=list)
    cached: list[Task] = field(default_factory=list)


def plan(budget: str, out_root: Path, *, only: list[str] | None = None,
         seeds: list[int] | None = None, device: str | None = None,
         extra: dict[str, Any] | None = None, force: bool = False,
         registry: Registry = REGISTRY) -> Plan:
    """Validate every selected notebook's parameters and split into to-run and cached."""
    artefacts = registry.select(list(dict.fromkeys(only)) if only else None)
    if budget not in ("smoke", "small", "full"):
        raise ParameterError(f"unknown budget {budget!r}; valid: smoke, small, full")
    extra = dict(extra or {})
    core = sorted(set(extra) & {"budget", "seeds", "device"})
    if core:
        raise ParameterError(f"set {', '.join(core)} with --{core[0]} (-p is for a notebook's "
                             "own parameters)")
    known = {p.name for a in artefacts for p in a.params}
    unknown = sorted(set(extra) - known)
    if unknown:
        raise ParameterError(
            f"no selected notebook takes parameter(s) {', '.join(unknown)}; their own "
            f"parameters are: {', '.join(sorted(known)) or 'none'}"
        )
    lib = library_hash()
    p = Plan(budget, Path(out_root).resolve())
    problems = []
    for a in artefacts:
        if not a.path.exists():
            problems.append(f"{a.id}: its notebook {a.path} is missing (git checkout -- "
                            "notebooks/ restores it)")
            continue
        if budget not in a.budgets:
            if only:  # asked for by name: say so; otherwise quietly not part of this budget
                problems.append(f"{a.id} has no {budget!r} budget (it has {a.budgets})")
            continue
        values: dict[str, Any] = {"budget": budget}
        if seeds is not None:
            values["seeds"] = seeds
        if device is not None:
            values["device"] = device
        values.update({k: v for k, v in extra.items() if k in {q.name for q in a.params}})
        try:
            params = a.validate(values)
        except (ParameterError, FileNotFoundError) as e:
            problems.append(str(e))
            continue
        p.tasks.append(make_task(a, params, p.out_root, lib))
    if problems:
        raise ParameterError("nothing was run:\n" + "\n".join(problems))
    manifest = Manifest(p.out_root / budget)
    if not force:
        readers = {a.id for a in artefacts if a.reads_results}
        p.cached = [t for t in p.tasks if t.artefact not in readers
                    and manifest.is_cached(t.artefact, t.cache_key, t.final_dir)]
        p.tasks = [t for t in p.tasks if t not in p.cached]
    return p


def _local(tasks: list[Task], jobs: int) -> Iterator[dict[str, Any]]:
    # Threads suffice: each task runs its notebook in a process of its own.
    pool = ThreadPoolExecutor(max_workers=jobs)
    futures = [pool.submit(execute, t) for t in tasks]
    try:
        for f in futures_completed(futures):
            yield f.result()
    finally:
        for f in futures:
            f.cancel()
        terminate_children()
        pool.shutdown(wait=True)


def _dask(tasks: list[Task], scheduler: str) -> Iterator[dict[str, Any]]:
    from dask.distributed import Client
    from dask.distributed import as_completed as dask_completed

    try:
        client = Client(scheduler, timeout="10s")
    except (OSError, TimeoutError) as e:
        raise RuntimeError(f"cannot reach the Dask scheduler at {scheduler}: {e}. Is "
                           "`dask scheduler` running there, and the port open?") from None
    with client:
        futures = client.map(execute, tasks, pure=False, key=[f"nb-{t.artefact}-{t.cache_key}"
                                                              for t in tasks])
        for f in dask_completed(futures):
            yield f.result()


def _status_line(status: str, artefact: str, seconds: float | str) -> str:
    mark = {"ok": "ok    ", "failed": "FAILED", "cached": "cached"}[status]
    took = f"(ran {seconds} s)" if status == "cached" else f"{seconds:>7} s"
    return f"  {mark}  {artefact:<14} {took}"


@contextlib.contextmanager
def _exclusive(budget_dir: Path):
    """One batch at a time per output folder; SIGTERM stops the notebooks it started."""
    budget_dir.mkdir(parents=True, exist_ok=True)
    with open(budget_dir / ".lock", "a+") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            lock.seek(0)
            raise RuntimeError(f"another batch is writing {budget_dir} (pid "
                               f"{lock.read().strip() or '?'}); wait for it or pass another "
                               "--out") from None
        lock.seek(0)
        lock.truncate()
        lock.write(str(os.getpid()))
        lock.flush()

        def on_term(signum, frame):
            terminate_children()
            raise SystemExit(128 + signum)

        previous = signal.signal(signal.SIGTERM, on_term)
        try:
            yield
        finally:
            signal.signal(signal.SIGTERM, previous)


def execute_plan(p: Plan, *, jobs: int = 0, scheduler: str | None = None,
                 registry: Registry = REGISTRY, quiet: bool = False) -> dict[str, str]:
    """Run the plan; return ``{artefact: ok|failed|cached}``. Records and reports as it goes."""
    budget_dir = p.out_root / p.budget
    with _exclusive(budget_dir):
        return _execute_locked(p, budget_dir, jobs, scheduler, registry, quiet)


def _execute_locked(p: Plan, budget_dir: Path, jobs: int, scheduler: str | None,
                    registry: Registry, quiet: bool) -> dict[str, str]:
    from tqdm import tqdm

    # Leftovers of a killed batch: never results, always safe to drop.
    shutil.rmtree(budget_dir / STAGING, ignore_errors=True)
    manifest = Manifest(budget_dir)
    git = git_state()
    statuses = {t.artefact: "cached" for t in p.cached}
    out = sys.stderr
    for t in p.cached:
        tqdm.write(_status_line("cached", t.artefact, manifest.runs[t.artefact]["seconds"]),
                   file=out)
    if p.tasks:
        jobs = jobs or os.cpu_count() or 1
        readers = {a.id for a in registry if a.reads_results}
        waves = [[t for t in p.tasks if t.artefact not in readers],  # the results first,
                 [t for t in p.tasks if t.artefact in readers]]  # then what reads them
        runs = (rec for wave in waves if wave
                for rec in (_dask(wave, scheduler) if scheduler else _local(wave, jobs)))
        with tqdm(total=len(p.tasks), desc=f"notebooks ({p.budget})", unit="nb", file=out,
                  disable=quiet, dynamic_ncols=True) as bar:
            for rec in runs:
                rec.update(git)
                rec["executor"] = scheduler or f"local x{jobs}"
                manifest.record(rec)
                statuses[rec["artefact"]] = rec["status"]
                tqdm.write(_status_line(rec["status"], rec["artefact"], rec["seconds"]),
                           file=out)
                bar.update()
    report.build(budget_dir, registry, manifest.runs)
    _summary(statuses, manifest, budget_dir, out)
    return statuses


def _summary(statuses: dict[str, str], manifest: Manifest, budget_dir: Path, out) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"thesis-workbook — {budget_dir.name}", title_justify="left")
    for col in ("artefact", "status", "seconds", "claims"):
        table.add_column(col)
    for artefact, status in statuses.items():
        rec = manifest.runs.get(artefact, {})
        claims = ", ".join(f"{n} {k}" for k, n in (rec.get("claims") or {}).items()) or "—"
        style = {"ok": "green", "cached": "cyan", "failed": "bold red"}[status]
        table.add_row(artefact, f"[{style}]{status}[/]", str(rec.get("seconds", "—")), claims)
    console = Console(file=out, width=100)
    console.print(table)
    for artefact, status in statuses.items():
        if status == "failed":
            rec = manifest.runs[artefact]
            err = rec.get("error") or {}
            where = (f"code cell {err['code_cell']} ({err.get('cell_source', '')!r})"
                     if err.get("code_cell") else f"cell {err.get('cell')}")
            kept = budget_dir / (rec.get("executed_notebook") or rec.get("log", ""))
            console.print(f"[bold red]{artefact}[/] failed in {where}: "
                          f"{err.get('ename')}: {err.get('evalue')}\n  kept for inspection: "
                          f"{kept}", markup=True, highlight=False)
    console.print(f"report: {budget_dir / 'README.md'}", highlight=False)


def run(budget: str = "smoke", out_root: Path | str = "figures", **kwargs: Any) -> int:
    """Plan and execute; the process exit code (0 ok, 1 a notebook failed)."""
    jobs = kwargs.pop("jobs", 0)
    scheduler = kwargs.pop("scheduler", None)
    quiet = kwargs.pop("quiet", False)
    registry = kwargs.pop("registry", REGISTRY)
    t0 = time.time()
    p = plan(budget, Path(out_root), registry=registry, **kwargs)
    if not p.tasks and not p.cached:
        print(f"no registered notebook supports the {budget!r} budget", file=sys.stderr)
    statuses = execute_plan(p, jobs=jobs, scheduler=scheduler, quiet=quiet, registry=registry)
    print(f"{len(statuses)} notebooks in {time.time() - t0:.1f} s", file=sys.stderr)
    return 1 if "failed" in statuses.values() else 0
