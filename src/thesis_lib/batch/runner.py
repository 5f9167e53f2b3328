"""Plan, skip what is cached, train the declared runs, execute the notebooks, record, report.

All parameters of all selected notebooks are validated before anything starts; one bad
value stops the batch with exit code 2 and touches nothing. Then two stages:

1. *training*: every training run the notebooks to execute declare
   (:mod:`thesis_lib.foundation.training_runs`), once each, unless finished, as independent tasks
   over the local cores (``--jobs``) or a Dask cluster (``--scheduler``); a bar per run and a
   heartbeat line show how far they are;
2. *notebooks*: the notebooks, which load the trained runs. A notebook whose run failed is
   failed with that run named, without executing; the others run.

A failing run or notebook does not stop the others: the batch ends with a summary and exit
code 1. A manifest that cannot be written (a full disk) does stop the batch, which ends with
its summary too, naming the cause and the command that resumes it. Where the tasks run, and
what happens when a cluster loses every worker, is :mod:`thesis_lib.batch.executors`.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from thesis_lib.batch import lease, report, training
from thesis_lib.batch.cluster import CONNECT_TIMEOUT_S, connect
from thesis_lib.batch.execute import STAGING, allow_children, execute, terminate_children
from thesis_lib.batch.executors import Executor, resume_command
from thesis_lib.batch.manifest import Manifest, ManifestUnwritable, git_state
from thesis_lib.batch.tasks import Task, make_task
from thesis_lib.batch.watch import HEARTBEAT_S, Watch
from thesis_lib.foundation.locking import require_fcntl
from thesis_lib.foundation.params import BUDGETS, ParameterError, device_problem
from thesis_lib.foundation.paths import not_a_checkout, training_store
from thesis_lib.foundation.training_runs import TrainingRun, unique
from thesis_lib.workbook.registry import REGISTRY, Registry

fcntl = require_fcntl()  # Windows: UnsupportedPlatform, naming the fix


@dataclass
class Plan:
    budget: str
    out_root: Path
    tasks: list[Task] = field(default_factory=list)
    cached: list[Task] = field(default_factory=list)
    #: Each artefact's declared training runs, and the device its notebook asks for.
    runs: dict[str, list[TrainingRun]] = field(default_factory=dict)
    devices: dict[str, str] = field(default_factory=dict)

    @property
    def store(self) -> Path:
        return training_store(self.out_root)

    def needed_runs(self, tasks: list[Task] | None = None) -> list[TrainingRun]:
        """The runs ``tasks`` (default: those to execute) declare, each once."""
        tasks = self.tasks if tasks is None else tasks
        return unique(r for t in tasks for r in self.runs.get(t.artefact, []))


def plan(budget: str, out_root: Path, *, only: list[str] | None = None,
         seeds: list[int] | None = None, device: str | None = None,
         extra: dict[str, Any] | None = None, force: bool = False,
         registry: Registry = REGISTRY, device_here: bool = True) -> Plan:
    """Validate every selected notebook's parameters and split into to-run and cached.
    Without ``only``, ``medium`` selects the artefacts with settings of their own there
    (:attr:`Artefact.own_medium`) and the pages that read results; the others would run
    their ``small`` settings again (name them in ``only`` to do so). With ``device_here``
    (not for a Dask cluster, whose workers may have accelerators this machine lacks) a
    ``device`` torch cannot use here is refused too. Outside a checkout (a non-editable
    install) there are no notebooks: RuntimeError, naming the fix. Writes nothing."""
    if problem := not_a_checkout():
        raise RuntimeError(problem)
    artefacts = registry.batch(budget, list(dict.fromkeys(only)) if only else None)
    if budget not in BUDGETS:
        raise ParameterError(f"unknown budget {budget!r}; valid: {', '.join(BUDGETS)}")
    if device is not None and device_here and (problem := device_problem(device)):
        raise ParameterError(f"nothing was run: --device: {problem}")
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
        p.tasks.append(make_task(a, params, p.out_root))
        try:
            p.runs[a.id] = a.training_runs(params, p.store)
        except (ValueError, TypeError) as e:
            problems.append(f"{a.id}: its training runs cannot be declared: {e}")
        p.devices[a.id] = params["device"]
    if problems:
        raise ParameterError("nothing was run:\n" + "\n".join(problems))
    manifest = Manifest(p.out_root / budget)
    if not force:
        readers = {a.id for a in artefacts if a.reads_results}
        p.cached = [t for t in p.tasks if t.artefact not in readers
                    and manifest.is_cached(t.artefact, t.cache_key, t.final_dir)]
        p.tasks = [t for t in p.tasks if t not in p.cached]
    return p


def check_out(out_root: Path | str) -> Path:
    """``out_root`` resolved, or :class:`ParameterError` when the batch could not write
    there: empty, a file, under a file, or not writable. Writes nothing."""
    text = str(out_root)
    if not text.strip():
        raise ParameterError("--out is empty; name an output folder (default: figures/)")
    path = Path(text).expanduser().resolve()
    first = next(p for p in (path, *path.parents) if p.exists())
    if not first.is_dir():
        what = "is a file" if first == path else f"is under a file ({first})"
        raise ParameterError(f"--out {text} {what}; name a folder")
    if not os.access(first, os.W_OK | os.X_OK):
        raise ParameterError(f"--out {text}: cannot write in {first} (permission denied); "
                             "name a folder you can write to")
    return path


def _status_line(status: str, artefact: str, seconds: float | str) -> str:
    mark = {"ok": "ok    ", "failed": "FAILED", "cached": "cached"}[status]
    took = f"(ran {seconds} s)" if status == "cached" else f"{seconds:>7} s"
    return f"  {mark}  {artefact:<14} {took}"


@contextlib.contextmanager
def _exclusive(budget_dir: Path) -> Iterator[lease.Lease]:
    """One batch at a time per output folder, and the lease of the tasks it sends;
    SIGTERM stops the notebooks it started."""
    budget_dir.mkdir(parents=True, exist_ok=True)
    with open(budget_dir / lease.LOCK, "a+") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise RuntimeError(f"another batch is writing {budget_dir} (pid "
                               f"{lease.holder(budget_dir)}); wait for it or pass another "
                               "--out") from None
        held = lease.hold(lock, budget_dir)

        def on_term(signum, frame):
            terminate_children()
            raise SystemExit(128 + signum)

        main = threading.current_thread() is threading.main_thread()  # signals: main only
        previous = signal.signal(signal.SIGTERM, on_term) if main else None
        try:
            yield held
        finally:
            lease.release(lock)
            if main:
                signal.signal(signal.SIGTERM, previous)


def execute_plan(p: Plan, *, jobs: int = 0, scheduler: str | None = None,
                 registry: Registry = REGISTRY, quiet: bool = False,
                 heartbeat_s: float = HEARTBEAT_S,
                 connect_timeout: float = CONNECT_TIMEOUT_S) -> dict[str, str]:
    """Run the plan; return ``{artefact: ok|failed|cached}``. Records and reports as it goes.
    A ``scheduler`` is reached (and has a worker) before anything is written, or
    :class:`~thesis_lib.batch.cluster.SchedulerError` within about twice
    ``connect_timeout`` seconds."""
    budget_dir = p.out_root / p.budget
    client = connect(scheduler, connect_timeout) if scheduler and p.tasks else None
    try:
        with _exclusive(budget_dir) as held:
            allow_children()  # a batch before this one, in this process, may have been stopped
            ex = Executor(jobs or os.cpu_count() or 1, held, scheduler, client,
                          connect_timeout)
            return _execute_locked(p, budget_dir, ex, registry, quiet, heartbeat_s)
    finally:
        if client is not None:
            with contextlib.suppress(Exception):
                client.close(timeout=10)


def _train_stage(p: Plan, manifest: Manifest, ex: Executor, quiet: bool,
                 heartbeat_s: float, out: Any) -> dict[Path, dict[str, Any]]:
    """Train every unfinished run the plan's notebooks need; their records, by checkpoint."""
    from tqdm import tqdm

    owner = {r.checkpoint: t.artefact for t in p.tasks for r in p.runs.get(t.artefact, [])}
    states = {r.checkpoint: r.status().state for r in p.needed_runs()}
    todo = [r for r in p.needed_runs() if states[r.checkpoint] != "done"]
    if not todo:
        return {}
    for r in todo:  # a stale file would show an old count (not one another batch writes)
        if states[r.checkpoint] != "training":
            r.progress_file.unlink(missing_ok=True)
    tasks = [training.RunTask(r, p.devices.get(owner[r.checkpoint], "auto")) for r in todo]
    by_name = {r.name: r for r in todo}
    records: dict[Path, dict[str, Any]] = {}
    where = ex.scheduler or f"{ex.jobs} local process(es)"
    tqdm.write(f"training {len(todo)} run(s) ({p.budget}) on {where}", file=out)
    with Watch("training", len(todo), out, quiet=quiet, heartbeat_s=heartbeat_s,
               write=lambda line: tqdm.write(line, file=out)) as watch:
        for r in todo:
            watch.begin(r.name, r)
        keys = [f"run-{r.checkpoint.stem}" for r in todo]
        with contextlib.closing(ex.map(training.train, tasks, keys, training.lost,
                                       "train")) as recs:
            for rec in recs:
                run = by_name[rec["run"]]
                records[run.checkpoint] = rec
                manifest.record_training(rec)
                watch.end(run.name, rec["status"] == "ok")
                tqdm.write(_trained_line(rec), file=out)
    return records


def _trained_line(rec: dict[str, Any]) -> str:
    """A training run's line: trained (resumed at which step), loaded (another batch sharing
    the store trained it meanwhile: who), or failed."""
    mark = "trained" if rec["status"] == "ok" else "FAILED "
    note = f", resumed at step {rec['resumed_at']:,}" if rec.get("resumed_at") else ""
    if rec.get("trained_elsewhere"):
        by = rec.get("trained_by") or {}
        mark, note = "loaded ", (", trained meanwhile by another batch sharing the store"
                                 + (f" (pid {by['pid']} on {by['host']})" if by else ""))
    return f"  {mark} {rec['run']:<44} {rec['seconds']:>8} s  on {rec['worker']}{note}"


def _unreturned(task: Task, error: BaseException) -> dict[str, Any]:
    """The record of a notebook whose task never came back from the cluster."""
    now = time.time()
    return {"artefact": task.artefact, "cache_key": task.cache_key, "params": task.params,
            "budget": task.budget, "status": "failed", "started": now, "ended": now,
            "seconds": 0.0, "error": {"cell": None, "ename": type(error).__name__,
                                      "evalue": str(error)}}


def _blocked(task: Task, failed: list[dict[str, Any]]) -> dict[str, Any]:
    """The record of a notebook not executed because training runs it needs failed."""
    first = failed[0]
    err = first.get("error") or {}
    now = time.time()
    return {"artefact": task.artefact, "cache_key": task.cache_key, "params": task.params,
            "budget": task.budget, "status": "failed", "started": now, "ended": now,
            "seconds": 0.0, "error": {
                "cell": None, "ename": "TrainingRunFailed",
                "evalue": f"training run {first['run']} failed ({err.get('ename')}: "
                          f"{err.get('evalue')})"
                          + (f"; log: {first['log']}" if first.get("log") else "")
                          + (f"; and {len(failed) - 1} more run(s)" if len(failed) > 1 else ""),
                "runs": [f["run"] for f in failed]}}


def _execute_locked(p: Plan, budget_dir: Path, ex: Executor, registry: Registry,
                    quiet: bool, heartbeat_s: float) -> dict[str, str]:
    """Both stages, then the report and the summary. A manifest that cannot be written (a
    full disk) stops the batch: what was recorded stays whole, and the summary names the
    cause and the command that resumes."""
    from tqdm import tqdm

    # Leftovers of a killed batch: never results, always safe to drop.
    shutil.rmtree(budget_dir / STAGING, ignore_errors=True)
    manifest = Manifest(budget_dir)
    statuses = {t.artefact: "cached" for t in p.cached}
    out = sys.stderr
    for t in p.cached:
        tqdm.write(_status_line("cached", t.artefact, manifest.runs[t.artefact]["seconds"]),
                   file=out)
    stopped: ManifestUnwritable | None = None
    if p.tasks:
        try:
            _stages(p, manifest, ex, registry, quiet, heartbeat_s, statuses, out)
        except ManifestUnwritable as e:
            stopped = e
    unrecorded = [t.artefact for t in p.tasks if t.artefact not in statuses]
    statuses.update(dict.fromkeys(unrecorded, "failed"))
    built = True
    try:
        report.build(budget_dir, registry, manifest.runs)
    except OSError:
        if stopped is None:
            raise
        built = False  # the same full disk: the summary says so
    _summary(statuses, manifest, budget_dir, out, unrecorded=unrecorded, stopped=stopped,
             report_built=built)
    return statuses


def _stages(p: Plan, manifest: Manifest, ex: Executor, registry: Registry, quiet: bool,
            heartbeat_s: float, statuses: dict[str, str], out: Any) -> None:
    """The training stage, then the notebooks whose runs trained; ``statuses`` as they
    are recorded."""
    from tqdm import tqdm

    git = git_state()
    trained = _train_stage(p, manifest, ex, quiet, heartbeat_s, out)
    runnable = []
    for t in p.tasks:
        failed = [rec for r in p.runs.get(t.artefact, [])
                  if (rec := trained.get(r.checkpoint)) and rec["status"] != "ok"]
        if failed:
            rec = {**_blocked(t, failed), **git, "executor": ex.name}
            manifest.record(rec)
            statuses[t.artefact] = "failed"
            tqdm.write(_status_line("failed", t.artefact, 0.0) + f"  (training run "
                       f"{failed[0]['run']} failed)", file=out)
        else:
            runnable.append(t)
    readers = {a.id for a in registry if a.reads_results}
    waves = [[t for t in runnable if t.artefact not in readers],  # the results first,
             [t for t in runnable if t.artefact in readers]]  # then what reads them
    runs = (rec for wave in waves if wave
            for rec in ex.map(execute, wave, on_error=_unreturned))
    with (tqdm(total=len(runnable), desc=f"notebooks ({p.budget})", unit="nb", file=out,
               disable=quiet, dynamic_ncols=True) as bar,
          Watch("notebooks", len(runnable), out, quiet=True, heartbeat_s=heartbeat_s,
                write=lambda line: tqdm.write(line, file=out)) as watch,
          contextlib.closing(runs)):
        for t in runnable:
            watch.begin(t.artefact)
        for rec in runs:
            rec.update(git)
            rec["executor"] = ex.name
            manifest.record(rec)
            statuses[rec["artefact"]] = rec["status"]
            watch.end(rec["artefact"], rec["status"] == "ok")
            tqdm.write(_status_line(rec["status"], rec["artefact"], rec["seconds"]),
                       file=out)
            bar.update()


def _summary(statuses: dict[str, str], manifest: Manifest, budget_dir: Path, out, *,
             unrecorded: list[str] = (), stopped: Exception | None = None,
             report_built: bool = True) -> None:
    """The table of what this batch did, each failure's cause, and (a batch stopped by an
    unwritable manifest) why it stopped and how to resume."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"thesis-workbook — {budget_dir.name}", title_justify="left")
    for col in ("artefact", "status", "seconds", "claims"):
        table.add_column(col)
    for artefact, status in statuses.items():
        rec = {} if artefact in unrecorded else manifest.runs.get(artefact, {})
        claims = ", ".join(f"{n} {k}" for k, n in (rec.get("claims") or {}).items()) or "—"
        style = {"ok": "green", "cached": "cyan", "failed": "bold red"}[status]
        table.add_row(artefact, f"[{style}]{status}[/]", str(rec.get("seconds", "—")), claims)
    console = Console(file=out, width=100)
    console.print(table)
    for artefact, status in statuses.items():
        if status == "failed" and artefact in unrecorded:
            console.print(f"[bold red]{artefact}[/] not recorded: the batch stopped first",
                          markup=True, highlight=False)
        elif status == "failed":
            rec = manifest.runs.get(artefact, {})
            err = rec.get("error") or {}
            where = (f"code cell {err['code_cell']} ({err.get('cell_source', '')!r})"
                     if err.get("code_cell") else f"cell {err.get('cell')}")
            kept = budget_dir / (rec.get("executed_notebook") or rec.get("log", ""))
            console.print(f"[bold red]{artefact}[/] failed in {where}: "
                          f"{err.get('ename')}: {err.get('evalue')}\n  kept for inspection: "
                          f"{kept}", markup=True, highlight=False)
    if stopped is not None:
        console.print(f"[bold red]the batch stopped early[/]: {stopped}. The manifest holds "
                      "what was recorded before (it is whole; finished training runs are "
                      "kept in the store). Once it can be written again (a full disk: free "
                      f"some space), run {resume_command()} to resume", markup=True,
                      highlight=False)
    console.print(f"report: {budget_dir / 'README.md'}" if report_built else
                  "report: not rebuilt (the same cause)", highlight=False)


def run(budget: str = "smoke", out_root: Path | str = "figures", **kwargs: Any) -> int:
    """Plan and execute; the process exit code (0 ok, 1 a notebook failed)."""
    jobs = kwargs.pop("jobs", 0)
    scheduler = kwargs.pop("scheduler", None)
    quiet = kwargs.pop("quiet", False)
    registry = kwargs.pop("registry", REGISTRY)
    heartbeat_s = kwargs.pop("heartbeat_s", HEARTBEAT_S)
    connect_timeout = kwargs.pop("connect_timeout", CONNECT_TIMEOUT_S)
    t0 = time.time()
    check_out(out_root)
    check_out(Path(out_root) / budget)  # an existing budget folder must be writable too
    p = plan(budget, Path(out_root), registry=registry, device_here=scheduler is None, **kwargs)
    if not p.tasks and not p.cached:
        print(f"no registered notebook supports the {budget!r} budget", file=sys.stderr)
    statuses = execute_plan(p, jobs=jobs, scheduler=scheduler, quiet=quiet, registry=registry,
                            heartbeat_s=heartbeat_s, connect_timeout=connect_timeout)
    print(f"{len(statuses)} notebooks in {time.time() - t0:.1f} s", file=sys.stderr)
    return 1 if "failed" in statuses.values() else 0
