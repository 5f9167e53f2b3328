"""The report: ``<out>/<budget>/README.md``, every artefact with its tables, figures, claim
verdicts, seeds and run time, linking the executed notebook. Plain Markdown, so it reads
on GitHub as it is. What the verdicts and a gate mean is said once, above the first
verdict (:data:`~thesis_lib.statistics.claims.VERDICT_GUIDE`). An artefact whose record
was made by other code than today's (a batch ``--only`` others, or a commit since) is
marked *stale* as of the checkout that writes the report (the runner's, at batch time;
the site writes it again at the reader's, :data:`thesis_lib.site.REPORT`), with what
changed and the command that refreshes it (:mod:`thesis_lib.batch.freshness`). One whose
files are not what its run wrote (an output
its record lists missing or changed, an unreadable ``claims.json``, a link in its folder) is
marked *damaged*, each such file named and left out; the rest of the page is built
(:func:`examine`)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from thesis_lib.batch import freshness
from thesis_lib.batch.manifest import digest
from thesis_lib.batch.tasks import cache_key
from thesis_lib.experiments.artefact import Artefact
from thesis_lib.foundation.outputs import write_text
from thesis_lib.statistics import claims as claims_mod
from thesis_lib.workbook.registry import Registry

STALE = "stale"
DAMAGED = "damaged"
#: A damaged file's reason is cut to this many characters.
REASON_CHARS = 300
#: The files of an artefact shown as figures (a GIF is an episode of a trained agent).
FIGURE_SUFFIXES = (".png", ".gif")

_SMOKE = ("> ⚠ **smoke budget.** Rows marked ⚠ only show that the notebook runs end to end; "
          "they are not comparable with the thesis (use `BUDGET=small` or `full`). Tables of "
          "exact computations (counts, mappings, settings) carry no ⚠: they are the same at "
          "every budget.\n")


def status(artefact: Artefact, rec: dict[str, Any] | None) -> str:
    """``ok``, ``failed``, ``stale`` (ok, but its cache key is not what the current
    notebook, the library code it imports, its data and the environment give for the same
    parameters) or ``not run``."""
    if rec is None:
        return "not run"
    if rec["status"] == "ok" and cache_key(artefact, rec["params"]) != rec["cache_key"]:
        return STALE
    return rec["status"]


def stale_note(a: Artefact, rec: dict[str, Any], budget_dir: Path) -> str:
    """The note a stale artefact's section starts with: what made it, what changed since,
    and the exact command that refreshes it in ``budget_dir`` with its cost
    (:func:`thesis_lib.batch.freshness.stale_note`)."""
    return freshness.stale_note(a, rec, budget_dir)


def rerun_command(a: Artefact, rec: dict[str, Any] | None, budget_dir: Path) -> str:
    """The command that reruns ``a`` into ``budget_dir`` (its record's parameters when it
    has one, else the budget's)."""
    rec = rec if rec is not None else {"params": {"budget": Path(budget_dir).name}}
    return freshness.refresh_command(a, rec, budget_dir)


def table_order(path: Path) -> tuple[bool, str]:
    """How an artefact's tables are shown: its main table (``table.md``) first, then the
    side tables by name."""
    return (Path(path).stem != "table", Path(path).stem)


def made_line(runs: dict[str, dict[str, Any]]) -> str:
    """Which commits made the results of ``runs``, and when (first and last run)."""
    ok = [r for r in runs.values() if isinstance(r, dict)]
    commits = sorted({freshness.short(r.get("git_commit")) for r in ok})
    ends = sorted(r["ended"] for r in ok if isinstance(r.get("ended"), int | float))
    when = ""
    if ends:
        first, last = (freshness.made_by({"ended": e}).split(" on ")[1] for e in
                       (ends[0], ends[-1]))
        when = f", run from {first} to {last}" if first != last else f", run on {first}"
    dirty = sum(bool(r.get("git_dirty")) for r in ok)
    return (f"Made by commit{'s' if len(commits) > 1 else ''} "
            + ", ".join(f"`{c}`" for c in commits) + when
            + (f" ({dirty} from a tree with uncommitted changes)" if dirty else "") + ".")


class DamagedResult(ValueError):
    """A file of a result that does not read as the runner writes it; the message names it."""

    def __init__(self, path: Path, reason: str):
        super().__init__(f"{path} is damaged ({reason})")
        self.path, self.reason = Path(path), reason


#: The text fields of a verdict as ``claims.json`` holds them.
_TEXT_FIELDS = ("claim", "source", "budget", "verdict", "detail", "kind", "gate", "why_not")


def _verdict(i: int, v: Any) -> claims_mod.Verdict:
    if not isinstance(v, dict):
        raise ValueError(f"verdict {i} is a {type(v).__name__}, not an object")
    try:
        out = claims_mod.Verdict(**v)
    except TypeError as e:
        raise ValueError(f"verdict {i}: {e}") from None
    wrong = [f for f in _TEXT_FIELDS if not isinstance(getattr(out, f), str)]
    if not isinstance(out.check_result, str | bool):
        wrong.append("check_result")
    if not all(isinstance(m, str) for m in out.not_run):
        wrong.append("not_run")
    if wrong:
        raise ValueError(f"verdict {i}: {', '.join(wrong)} of the wrong type")
    if out.verdict not in claims_mod.VERDICTS or out.kind not in claims_mod.KINDS:
        raise ValueError(f"verdict {i}: verdict {out.verdict!r} or kind {out.kind!r} unknown")
    return out


def _cut(text: str, limit: int = REASON_CHARS) -> str:
    return text if len(text) <= limit else f"{text[:limit]}..."


def read_verdicts(folder: Path) -> list[claims_mod.Verdict]:
    """The claim verdicts an artefact's folder holds (``claims.json``; none without it).
    One that does not read as :meth:`~thesis_lib.statistics.claims.Verdict.as_dict` writes
    it (not JSON, not a list of verdicts, a field unknown, missing or of the wrong type):
    :class:`DamagedResult`, naming the file."""
    f = Path(folder) / "claims.json"
    if not f.exists():
        return []
    try:
        data = json.loads(f.read_text())
        if not isinstance(data, list):
            raise ValueError(f"a {type(data).__name__}, not a list of verdicts")
        return [_verdict(i, v) for i, v in enumerate(data)]
    except (OSError, ValueError) as e:  # UnicodeDecodeError and JSONDecodeError included
        raise DamagedResult(f, f"{type(e).__name__}: {_cut(str(e))}") from None


@dataclass(frozen=True)
class Examined:
    """What the report and the site show of one artefact: its state (:func:`status`, or
    :data:`DAMAGED`), its verdicts, and each damaged file (by name, with what is wrong)."""

    state: str
    verdicts: list[claims_mod.Verdict]
    damaged: dict[str, str]

    def shows(self, path: Path) -> bool:
        """Whether ``path``, a file of the artefact's folder, is whole enough to show."""
        return path.name not in self.damaged


def _damage(a: Artefact, rec: dict[str, Any], folder: Path) -> dict[str, str]:
    """Each file of an ok result that is not what its run wrote: an entry of the folder that
    is a link or no plain file or folder; an output its record lists (``outputs``,
    ``digests``) that is missing, or whose size or sha256 differ from the recorded ones."""
    out: dict[str, str] = {}
    if folder.is_dir():
        for p in sorted(folder.iterdir()):
            if p.is_symlink():
                out[p.name] = (f"`{a.id}/{p.name}` is a link (to {_cut(str(p.readlink()), 120)}),"
                               " not a file its run wrote")
            elif not (p.is_file() or p.is_dir()):
                out[p.name] = f"`{a.id}/{p.name}` is not a plain file"
    digests = rec.get("digests") or {}
    listed = [str(n) for n in rec.get("outputs") or []]
    for name in dict.fromkeys([*map(str, digests), *listed]):
        p = folder / name
        if name in out or not p.resolve().is_relative_to(folder.resolve()):
            continue
        if not p.exists():
            out[name] = f"`{a.id}/{name}` is missing (its record lists it)"
            continue
        try:
            same = name not in digests or digest(p) == digests[name]
        except OSError as e:
            out[name] = f"`{a.id}/{name}` cannot be read ({e.strerror or e})"
            continue
        if not same:
            out[name] = f"`{a.id}/{name}` is not what its run wrote (its size or sha256 differ)"
    return out


def examine(a: Artefact, rec: dict[str, Any] | None, folder: Path) -> Examined:
    """The state and verdicts of ``a``'s record ``rec`` and its folder, checked: an ok
    result with a damaged file (:func:`_damage`, an unreadable ``claims.json``) is
    :data:`DAMAGED`, the file named; it is never an error."""
    state = status(a, rec)
    if rec is None or rec["status"] != "ok":
        return Examined(state, [], {})
    damaged = _damage(a, rec, Path(folder))
    verdicts: list[claims_mod.Verdict] = []
    if "claims.json" not in damaged:
        try:
            verdicts = read_verdicts(folder)
        except DamagedResult as e:
            reason = e.reason.replace("`", "'")
            damaged["claims.json"] = f"`{a.id}/claims.json` does not read (`{reason}`)"
    return Examined(DAMAGED if damaged else state, verdicts, damaged)


def damaged_note(a: Artefact, seen: Examined, rec: dict[str, Any] | None,
                 budget_dir: Path) -> str:
    """The note a damaged artefact's section starts with: each damaged file, and the
    command that reruns it into ``budget_dir``."""
    return ("> ⚠ **damaged**: " + "; ".join(seen.damaged.values()) + ". Those files are left "
            f"out here; `{rerun_command(a, rec, budget_dir)}` reruns it.")


def read_table(path: Path) -> str:
    """A table's Markdown, as shown (bytes that are not UTF-8 replaced)."""
    return path.read_text(errors="replace").strip()


def claim_counts(verdicts: list[claims_mod.Verdict]) -> str:
    """"2 holds, 1 inconclusive" for the findings; consistency checks counted apart."""
    if not verdicts:
        return "—"
    findings = [v for v in verdicts if v.kind == claims_mod.FINDING]
    parts = [f"{sum(v.verdict == k for v in findings)} {k}" for k in claims_mod.VERDICTS
             if any(v.verdict == k for v in findings)]
    checks = [v for v in verdicts if v.kind == claims_mod.CONSISTENCY]
    if checks:
        ok = sum(v.verdict == claims_mod.HOLDS for v in checks)
        parts.append(f"{ok}/{len(checks)} setup checks pass")
    return ", ".join(parts)


def build(budget_dir: Path, registry: Registry, runs: dict[str, dict[str, Any]],
          dest: Path | None = None) -> Path:
    """Write the report for every artefact of ``registry`` that has a run record, to
    ``dest`` (default ``<budget_dir>/README.md``, where the runner writes it; the site
    writes one beside its pages, its links resolving there too). Each result's status is
    the one at this checkout when the report is written."""
    budget = budget_dir.name
    lines = [f"# Workbook report — budget `{budget}`\n",
             "Regenerated by `make tables` (`python -m thesis_lib.run`). "
             "Each artefact links its executed notebook. " + made_line(runs) + "\n",
             "Each status (*stale* included) is as of the checkout that wrote this report. "
             f"`make site BUDGET={budget} OUT={freshness.out_argument(budget_dir)}` "
             "rechecks every result against yours and writes the report again beside the "
             "site's pages, naming what changed.\n"]
    if budget == "smoke":
        lines.append(_SMOKE)
    lines.append(claims_mod.VERDICT_GUIDE + "\n")
    lines += ["| artefact | title | thesis | status | claims | seeds | seconds | made by "
              "| notebook |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    body: list[str] = []
    for a in registry:
        r = runs.get(a.id)
        if r is None:
            continue
        folder = budget_dir / a.id
        seen = examine(a, r, folder)
        state, verdicts = seen.state, seen.verdicts
        nb = r.get("executed_notebook")  # relative to the budget folder
        link = f"[{Path(nb).name}]({nb})" if nb and Path(nb).name not in seen.damaged else "—"
        seeds = ",".join(map(str, r.get("seeds", []))) or "—"
        lines.append(f"| [{a.id}](#{a.id}) | {a.title} | {a.section} | {state} | "
                     f"{claim_counts(verdicts)} | {seeds} | {r.get('seconds', '—')} | "
                     f"`{freshness.short(r.get('git_commit'))}` | {link} |")
        body.append(f"\n## {a.id}\n\n**{a.title}** (thesis {a.section}). Status: "
                    f"**{state}**, {r.get('seconds', '?')} s, device "
                    f"{r.get('device', '?')}; made by {freshness.made_by(r)}.\n")
        if status(a, r) == STALE:
            body.append(stale_note(a, r, budget_dir) + "\n")
        if seen.damaged:
            body.append(damaged_note(a, seen, r, budget_dir) + "\n")
        if r["status"] != "ok":
            err = r.get("error") or {}
            body.append(f"Failed in cell {err.get('cell')}: `{err.get('ename')}: "
                        f"{err.get('evalue')}`. The last good results, if any, are kept.\n")
            continue
        for md in sorted((p for p in folder.glob("*.md") if seen.shows(p)), key=table_order):
            body.append(f"**{md.stem}**\n\n{read_table(md)}\n")
        for fig in sorted(p for p in folder.glob("*") if p.suffix in FIGURE_SUFFIXES
                          and seen.shows(p)):
            body.append(f"![{a.id} {fig.stem}]({a.id}/{fig.name})\n")
        if verdicts:
            body.append("**Claims**\n\n" + claims_mod.to_markdown(verdicts) + "\n")
    return write_text(Path(dest) if dest is not None else budget_dir / "README.md",
                      "\n".join(lines + body) + "\n")
