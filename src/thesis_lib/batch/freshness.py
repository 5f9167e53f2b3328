"""What a reader is told about a result's age: which commit and when made it, and for a
*stale* one (:func:`thesis_lib.batch.report.status`) what has changed since and the exact
command that refreshes it, with what that costs.

A record keeps its cache key (a digest), its parameters and the commit (and dirty flag) of
the tree that made it, not the files it hashed. So *what changed* is read from git: the
files the key covers today (the notebook, the library files it imports, its data files,
``environment.txt``) and those that compute the key, as far as they differ between the
record's commit and the checkout; and the parameters the runner would give the artefact at
that budget today, beside the recorded ones. A clone without that commit says so.

The command names the record's budget and the folder that holds the budget's folder
(``make tables BUDGET=small OUT=results ONLY=table_6_7``; relative to the checkout, never a
path of one machine: :func:`out_argument`), so it refreshes that result in place, never
another budget or folder; its cost is ``--plan``'s estimate for the training
runs that artefact needs (:func:`thesis_lib.batch.costs.estimate`) and the seconds its
notebook took last time.
"""

from __future__ import annotations

import json
import subprocess
import time
from pathlib import Path
from typing import Any

from thesis_lib.batch.costs import estimate
from thesis_lib.batch.tasks import notebook_sources
from thesis_lib.experiments.artefact import Artefact
from thesis_lib.foundation.paths import REPO_ROOT, training_store

#: The files that compute a cache key (a change of the recipe changes every key).
KEY_RECIPE = ("src/thesis_lib/batch/tasks.py", "src/thesis_lib/foundation/cache.py")
#: How many changed files a note names before it counts the rest.
NAMED = 3
#: The record's parameters the runner's command line sets by flags, not ``-p``.
_FLAGS = ("budget", "seeds", "device")


def short(commit: str | None) -> str:
    """A commit as printed: its first 7 hex digits, ``?`` when unknown."""
    return commit[:7] if isinstance(commit, str) and commit else "?"


def made_by(rec: dict[str, Any]) -> str:
    """"commit `abc1234` on 2026-05-01 10:36 UTC" for the run of record ``rec`` (its end,
    else its start), noting a tree with uncommitted changes."""
    when = rec.get("ended") or rec.get("started")
    date = (time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(when))
            if isinstance(when, int | float) else "an unrecorded date")
    dirty = " (with uncommitted changes)" if rec.get("git_dirty") else ""
    return f"commit `{short(rec.get('git_commit'))}`{dirty} on {date}"


def _git(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["git", *args], cwd=REPO_ROOT, capture_output=True, text=True)


def _relative(paths: list[Path]) -> list[str]:
    out = []
    for p in paths:
        try:
            out.append(str(Path(p).resolve().relative_to(REPO_ROOT.resolve())))
        except ValueError:
            continue  # outside the checkout (an installed package): git does not track it
    return list(dict.fromkeys(out))


def key_files(a: Artefact) -> dict[str, list[str]]:
    """The checkout's files ``a``'s cache key covers, by what they are (repository paths)."""
    return {"its notebook": _relative([Path(a.path)]),
            "library": _relative(list(notebook_sources(Path(a.path)))),
            "its data": _relative([REPO_ROOT / d for d in a.data]),
            "the environment": ["environment.txt"], "the cache key's recipe": list(KEY_RECIPE)}


def _named(files: list[str]) -> str:
    shown = ", ".join(f"`{f}`" for f in files[:NAMED])
    return shown + (f" and {len(files) - NAMED} more" if len(files) > NAMED else "")


def changed_files(a: Artefact, commit: str | None) -> dict[str, list[str]] | None:
    """The files of :func:`key_files` that differ between ``commit`` and the checkout
    (working tree included), by what they are; None when this clone lacks ``commit``."""
    if not commit or _git("cat-file", "-e", f"{commit}^{{commit}}").returncode != 0:
        return None
    groups = key_files(a)
    every = [f for fs in groups.values() for f in fs]
    diff = _git("diff", "--name-only", commit, "--", *every)
    if diff.returncode != 0:
        return None
    changed = set(diff.stdout.split())
    return {what: [f for f in fs if f in changed] for what, fs in groups.items()
            if any(f in changed for f in fs)}


def todays_params(a: Artefact, rec: dict[str, Any]) -> dict[str, Any] | None:
    """The parameters the runner gives ``a`` today at the record's budget, seeds and
    device; None when they cannot be validated here (e.g. a dataset not fetched)."""
    rp = rec.get("params") or {}
    values = {k: rp[k] for k in _FLAGS if rp.get(k) is not None}
    try:
        return a.validate(values)
    except Exception:  # any refusal: the note then says nothing of them
        return None


def param_changes(recorded: dict[str, Any], today: dict[str, Any] | None) -> list[str]:
    """``name (recorded → today)`` for each parameter that differs."""
    if today is None:
        return []
    return [f"`{k}` ({recorded.get(k, '—')!r} → {today.get(k, '—')!r})"
            for k in sorted(set(recorded) | set(today)) if recorded.get(k) != today.get(k)]


def what_changed(a: Artefact, rec: dict[str, Any]) -> str:
    """In words, what differs from the tree that made ``rec``: the files its key covers
    (by what they are), and the parameters the runner would give it today."""
    commit = rec.get("git_commit")
    files = changed_files(a, commit)
    parts = []
    if files is None:
        parts.append(f"this clone lacks its commit `{short(commit)}`, so the files that "
                     "changed cannot be named (`git fetch --unshallow` gets it)")
    else:
        parts += [f"{what} ({_named(fs)})" for what, fs in files.items()]
    parts += [f"its parameters today: {', '.join(ch)}"
              for ch in [param_changes(rec.get("params") or {}, todays_params(a, rec))] if ch]
    if not parts:
        dirty = "; it was made from a tree with uncommitted changes" if rec.get(
            "git_dirty") else ""
        return (f"git shows no change since commit `{short(commit)}` in the files its key "
                f"covers{dirty}")
    return "changed since " + f"commit `{short(commit)}`: " + "; ".join(parts)


def out_argument(budget_dir: Path) -> str:
    """The ``OUT`` that makes the runner write ``budget_dir``: the folder that holds it,
    relative to the checkout (``results``, ``figures``). Outside the checkout it is a path
    of one machine, which a published file must not carry: ``<the folder holding small/>``
    (the reader knows where they copied it)."""
    budget_dir = Path(budget_dir).resolve()
    try:
        return str(budget_dir.parent.relative_to(REPO_ROOT.resolve())) or "."
    except ValueError:
        return f"<the folder holding {budget_dir.name}/>"


def refresh_command(a: Artefact, rec: dict[str, Any], budget_dir: Path) -> str:
    """The command that reruns ``a`` with the record's parameters into ``budget_dir``:
    ``make tables`` when its variables can say them, else ``python -m thesis_lib.run``."""
    params = rec.get("params") or {}
    budget = params.get("budget") or Path(budget_dir).name
    out = out_argument(budget_dir)
    today = todays_params(a, rec) or {}
    own = {k: v for k, v in params.items() if k not in _FLAGS and today.get(k, v) != v}
    seeds = params.get("seeds")
    device = params.get("device")
    if not own and device in (None, "auto"):
        return (f"make tables BUDGET={budget} OUT={out} ONLY={a.id}"
                + (f" SEEDS={','.join(map(str, seeds))}" if seeds else ""))
    words = [".venv/bin/python -m thesis_lib.run", f"--budget {budget}", f"--out {out}",
             f"--only {a.id}"]
    if seeds:
        words.append(f"--seeds {','.join(map(str, seeds))}")
    if device not in (None, "auto"):
        words.append(f"--device {device}")
    words += [f"-p '{k}={json.dumps(v)}'" for k, v in sorted(own.items())]  # JSON is YAML
    return " ".join(words)


def refresh_cost(a: Artefact, rec: dict[str, Any], budget_dir: Path) -> str:
    """What the refresh costs: ``--plan``'s CPU-hours of the training runs it needs that the
    output folder's store lacks, and its notebook's seconds last time."""
    secs = rec.get("seconds")
    notebook = (f"its notebook took {secs:,.0f} s last time" if isinstance(secs, int | float)
                else "its notebook's time is unrecorded")
    params = todays_params(a, rec)
    if params is None:
        return notebook
    try:
        runs = a.training_runs(params, training_store(Path(budget_dir).resolve().parent))
    except (ValueError, TypeError, KeyError):
        return notebook
    if not runs:
        return f"it trains nothing; {notebook}"
    est = estimate({a.id: runs}, params["budget"])
    left = int((est.table["state"] != "done").sum())
    unknown = f" plus {est.unknown} without a measured rate" if est.unknown else ""
    return (f"about {est.cpu_hours_left:,.1f} CPU-hours of training ({left} of its "
            f"{len(runs)} runs to train{unknown}, by `--plan`'s rates), then {notebook}")


def stale_note(a: Artefact, rec: dict[str, Any], budget_dir: Path) -> str:
    """The note a stale result starts with: what made it, what changed since, and the exact
    command that refreshes it in place with its cost."""
    return (f"> ⚠ **stale** at this checkout: made by {made_by(rec)}; "
            f"{what_changed(a, rec)}. `{refresh_command(a, rec, budget_dir)}` refreshes it "
            f"({refresh_cost(a, rec, budget_dir)}).")
