"""The published reference runs under ``results/`` (``small``, and ``medium`` for chapter 7's
LunarLander runs): complete, whole and made by an ancestor of this commit, so a reader knows
what the committed numbers come from; and no interval in their tables with its low end
above its high end."""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import pandas as pd
import pytest

from thesis_lib.batch import report
from thesis_lib.batch.manifest import digest, record_problem
from thesis_lib.foundation.paths import REPO_ROOT
from thesis_lib.workbook.registry import REGISTRY, Registry

PUBLISHED = REPO_ROOT / "results"
#: What the committed runs may weigh, all budgets together (figures at 120 dpi, GIFs at
#: 320 px wide): enough for every artefact, small enough for a clone.
MAX_MB = 40
#: The budgets published, each a complete batch of what ``python -m thesis_lib.run --budget
#: <budget>`` runs by default.
BUDGETS = ("small", "medium")


def _wanted(budget: str) -> list[str]:
    """What the runner's batch at ``budget`` holds."""
    return [a.id for a in REGISTRY.batch(budget) if budget in a.budgets]


@pytest.fixture(scope="module", params=BUDGETS)
def published(request) -> tuple[str, dict]:
    budget = request.param
    f = PUBLISHED / budget / "manifest.json"
    assert f.is_file(), f"{f} is missing: copy the runner's {budget} out folder there"
    return budget, json.loads(f.read_text())


def test_every_artefact_is_published_ok(published):
    budget, manifest = published
    runs = manifest["runs"]
    wanted = _wanted(budget)
    assert sorted(wanted) == sorted(k for k in runs if k in wanted), "artefacts missing"
    assert {k: r["status"] for k, r in runs.items() if r["status"] != "ok"} == {}
    assert {k: p for k, r in runs.items() if (p := record_problem(k, r))} == {}


def test_its_files_are_whole_and_its_notebooks_have_their_figures(published):
    budget, manifest = published
    for artefact, r in manifest["runs"].items():
        folder = PUBLISHED / budget / artefact
        bad = [n for n, want in r["digests"].items()
               if not (folder / n).is_file() or digest(folder / n) != want]
        assert bad == [], f"{artefact}: {bad} differ from what the runner recorded"
        saved = [n for n in r["outputs"] if n.endswith(".png")]
        cells = json.loads((folder / f"{artefact}.ipynb").read_text())["cells"]
        shown = sum("image/png" in o.get("data", {}) for c in cells for o in c.get("outputs", []))
        assert shown >= bool(saved), f"{artefact} saves {saved} but its notebook shows none"


def test_it_was_made_by_an_ancestor_of_head_from_a_clean_tree(published):
    _, manifest = published
    commits = {r["git_commit"] for r in manifest["runs"].values()}
    assert all(r["git_dirty"] is False for r in manifest["runs"].values())
    shallow = subprocess.run(["git", "rev-parse", "--is-shallow-repository"],
                             cwd=REPO_ROOT, capture_output=True, text=True).stdout.strip()
    for c in commits:
        known = subprocess.run(["git", "cat-file", "-e", f"{c}^{{commit}}"], cwd=REPO_ROOT,
                               capture_output=True).returncode == 0
        if not known and shallow == "true":
            pytest.skip(f"a shallow clone lacks {c}: `git fetch --unshallow` to check it")
        ok = subprocess.run(["git", "merge-base", "--is-ancestor", c, "HEAD"], cwd=REPO_ROOT,
                            capture_output=True).returncode == 0
        assert ok, f"{c} is not an ancestor of HEAD"


def test_the_report_lists_every_artefact(published):
    budget, manifest = published
    text = (PUBLISHED / budget / "README.md").read_text()
    assert all(f"| [{a}](#{a}) |" in text for a in manifest["runs"])


def test_the_published_runs_are_lean():
    files = [p for p in PUBLISHED.rglob("*") if p.is_file() and ".checkpoints" not in p.parts
             and "site" not in p.parts]
    assert sum(p.stat().st_size for p in files) < MAX_MB * 2**20


def test_make_site_renders_it_with_every_local_link_resolving(published, tmp_path):
    from html.parser import HTMLParser
    from urllib.parse import unquote, urlparse

    from thesis_lib import site

    budget, manifest = published
    root = tmp_path / site.SITE
    assert site.build(PUBLISHED / budget, root) == root / "index.html"

    class Links(HTMLParser):
        def __init__(self) -> None:
            super().__init__()
            self.found: list[str] = []

        def handle_starttag(self, tag, attrs):
            self.found += [v for k, v in attrs if k in ("href", "src") and v]

    pages = sorted(root.glob("*.html"))
    assert {p.stem for p in pages} >= set(manifest["runs"]) | {"index"}
    broken = []
    for page in pages:
        parser = Links()
        parser.feed(page.read_text())
        for link in parser.found:
            url = urlparse(link)
            if url.scheme or link.startswith("#") or not url.path:
                continue  # a data: image, an anchor, or an address outside
            if not (page.parent / unquote(url.path)).exists():
                broken.append(f"{page.name}: {link}")
    assert broken == []


def test_the_costs_page_states_what_the_published_run_cost(published):
    """The costs page's measured totals are what ``scripts/published_costs.py`` reads from
    the committed manifest."""
    import repo_scripts
    from doc_blocks import block

    budget, _ = published
    module = repo_scripts.load("scripts/published_costs.py")
    shown = block("docs/costs.md", f"measured:{budget}")
    assert shown is not None, f"docs/costs.md lacks the published {budget} run's measured totals"
    assert shown == module.costs(PUBLISHED / budget), (
        "docs/costs.md's measured totals are stale: paste `python scripts/published_costs.py "
        f"results/{budget}`")


@pytest.mark.parametrize(("page", "name"), [("README.md", "headline"),
                                            ("docs/findings.md", "decided")])
def test_what_the_published_runs_found_is_what_they_hold(page, name):
    """The README's headline verdicts and the findings page's decided claims are what
    ``scripts/published_findings.py`` reads from the committed results."""
    import repo_scripts
    from doc_blocks import block

    module = repo_scripts.load("scripts/published_findings.py")
    shown = block(page, f"findings:{name}")
    assert shown is not None, f"{page} lacks the findings:{name} block"
    assert shown == getattr(module, name)(PUBLISHED), (
        f"{page}'s findings are stale: paste `python scripts/published_findings.py {name}`")


# ----- intervals with crossed ends ---------------------------------------------------------
#: An interval as a Markdown table prints it: "[low, high]".
_BRACKETED = re.compile(r"\[\s*(-?[\d.]+(?:e[-+]?\d+)?),\s*(-?[\d.]+(?:e[-+]?\d+)?)\s*\]", re.I)


def table_intervals(folder: Path) -> list[tuple[str, float, float]]:
    """Every interval the tables of an artefact's ``folder`` hold, as ``(where, low, high)``:
    in each CSV, every pair of columns ``<x>low`` / ``<x>high`` (``ci95_low`` /
    ``ci95_high``, ``iqm_ci95_low`` / ``iqm_ci95_high``, ``ours_low`` / ``ours_high``, ...);
    in each Markdown table, every "[a, b]" cell of a column headed as an interval ("CI",
    "interval")."""
    found = []
    for f in sorted(folder.glob("*.csv")):
        table = pd.read_csv(f, comment="#")
        for low in (c for c in table.columns if c.endswith("low")):
            high = low.removesuffix("low") + "high"
            if high not in table.columns:
                continue
            lo = pd.to_numeric(table[low], errors="coerce")
            hi = pd.to_numeric(table[high], errors="coerce")
            found += [(f"{f.name} row {i} {low}/{high}", lo[i], hi[i]) for i in table.index
                      if lo[i] == lo[i] and hi[i] == hi[i]]  # both ends given
    for f in sorted(folder.glob("*.md")):
        head: list[str] = []
        for n, line in enumerate(f.read_text().splitlines()):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if not line.lstrip().startswith("|"):
                head = []
            elif not head:
                head = cells
            elif len(cells) == len(head):
                found += [(f"{f.name} line {n + 1} {h!r}", float(m[1]), float(m[2]))
                          for h, c in zip(head, cells, strict=True)
                          if re.search(r"\bCI\b|interval", h, re.I)
                          for m in [_BRACKETED.fullmatch(c)] if m]
    return found


def crossed_intervals(budget_dir: Path, registry: Registry = REGISTRY
                      ) -> list[tuple[str, str, str]]:
    """``(artefact, status, where)`` for every interval of a budget folder's tables whose low
    end lies above its high end; ``status`` is the report's (``ok``: made by today's code;
    ``stale``: made by older code, :func:`thesis_lib.batch.report.status`)."""
    runs = json.loads((budget_dir / "manifest.json").read_text())["runs"]
    out = []
    for a, rec in runs.items():
        state = report.status(registry.get(a), rec)
        out += [(a, state, f"{where}: [{lo:g}, {hi:g}]")
                for where, lo, hi in table_intervals(budget_dir / a) if lo > hi]
    return out


def test_no_published_interval_made_by_todays_code_has_crossed_ends(published):
    """An interval whose low end is above its high end is a bug in the code that made it.
    A record made by today's code (fresh) must have none; a stale one was made by code that
    has changed since (e.g. the Eq. 7.6 interval fixed at 6b0b43f) and is regenerated by the
    next publication: the next test names what it still holds."""
    budget, manifest = published
    checked = sum(len(table_intervals(PUBLISHED / budget / a)) for a in manifest["runs"])
    assert checked >= 20  # the scan reads the published tables' intervals at all
    fresh = [c for c in crossed_intervals(PUBLISHED / budget) if c[1] != report.STALE]
    assert fresh == []


def test_the_stale_records_crossed_intervals_are_named(published):
    """Crossed intervals of stale records: an expected failure, named, until republished."""
    budget, _ = published
    stale = [f"{a}/{where}" for a, state, where in crossed_intervals(PUBLISHED / budget)
             if state == report.STALE]
    if stale:
        pytest.xfail(f"{len(stale)} crossed intervals in stale {budget} records (made by "
                     f"code that has changed since; republishing regenerates them): "
                     f"{'; '.join(stale)}")


def _constructed_budget(tmp_path: Path, low: float, high: float, fresh: bool) -> Path:
    """A published budget folder of one artefact (Table 7.1) whose table holds one
    interval, its record made by today's code (``fresh``) or not."""
    a = REGISTRY.get("table_7_1")
    budget = tmp_path / "small"
    (budget / a.id).mkdir(parents=True)
    pd.DataFrame({"metric": ["success_rate_pct"], "ours": [50.0], "ci95_low": [low],
                  "ci95_high": [high]}).to_csv(budget / a.id / "table.csv", index=False)
    (budget / a.id / "table.md").write_text(
        "| metric | ours (mean) | 95% CI |\n| --- | --- | --- |\n"
        f"| success_rate_pct | 50 | [{low:g}, {high:g}] |\n")
    params = {"budget": "small", "device": "auto", "resolution": 0.001, "seeds": None}
    key = report.cache_key(a, params) if fresh else "0" * 20
    record = {"artefact": a.id, "status": "ok", "params": params, "cache_key": key}
    (budget / "manifest.json").write_text(json.dumps({"runs": {a.id: record}}))
    return budget


def test_a_crossed_interval_of_a_fresh_record_is_caught_in_csv_and_markdown(tmp_path):
    budget = _constructed_budget(tmp_path, 2.7993, 1.0, fresh=True)
    crossed = crossed_intervals(budget)
    assert [(a, state) for a, state, _ in crossed] == [("table_7_1", "ok")] * 2
    assert "table.csv row 0 ci95_low/ci95_high: [2.7993, 1]" in crossed[0][2]
    assert "table.md line 3 '95% CI': [2.7993, 1]" in crossed[1][2]


def test_a_stale_record_or_a_proper_interval_is_not_a_fresh_crossing(tmp_path):
    stale = crossed_intervals(_constructed_budget(tmp_path / "a", 2.7993, 1.0, fresh=False))
    assert {state for _, state, _ in stale} == {report.STALE}
    assert crossed_intervals(_constructed_budget(tmp_path / "b", 0.5, 1.0, fresh=True)) == []
    assert table_intervals(tmp_path / "b" / "small" / "table_7_1") == [
        ("table.csv row 0 ci95_low/ci95_high", 0.5, 1.0),
        ("table.md line 3 '95% CI'", 0.5, 1.0)]


# ----- paths of the machine that made a file (issue 35) -----------------------------------
#: What a path of one machine starts with: a home or work folder, a temporary one, a file
#: URL; a match inside a longer word or a relative path (``docs/tmp/``) is not one.
_MACHINE = re.compile(r"(?<![\w.\-])(?:/work/|/home/|/tmp/|/Users/|/root/|/var/folders/)"
                      r"|file://|\b[A-Z]:\\\\?Users\\")
#: The text files a published run holds.
TEXT_SUFFIXES = (".md", ".csv", ".json", ".ipynb", ".html", ".svg")
#: The published files that carry such a path today: every executed notebook (papermill's
#: ``input_path`` / ``output_path``, the headline's "results read from ..." line, Table
#: 6.8's stand-in note), all made before the runner made them relative. The next
#: publication clears them; the test below fails once an entry is no longer true, so the
#: list only shrinks.
KNOWN_MACHINE_PATHS: tuple[str, ...] = (
    "medium/figs_7_7_7_8/figs_7_7_7_8.ipynb",
    "medium/headline_claims/headline_claims.ipynb",
    "medium/tables_7_3_7_4/tables_7_3_7_4.ipynb",
    "small/eq_7_6/eq_7_6.ipynb",
    "small/fig_2_3/fig_2_3.ipynb",
    "small/fig_3_2/fig_3_2.ipynb",
    "small/fig_5_5/fig_5_5.ipynb",
    "small/fig_6_2/fig_6_2.ipynb",
    "small/fig_6_9/fig_6_9.ipynb",
    "small/figs_2_1_7_10/figs_2_1_7_10.ipynb",
    "small/figs_5_6_5_7/figs_5_6_5_7.ipynb",
    "small/figs_6_3_6_8/figs_6_3_6_8.ipynb",
    "small/figs_7_5_7_6/figs_7_5_7_6.ipynb",
    "small/figs_7_7_7_8/figs_7_7_7_8.ipynb",
    "small/full_settings/full_settings.ipynb",
    "small/headline_claims/headline_claims.ipynb",
    "small/sec_2_5_1/sec_2_5_1.ipynb",
    "small/sec_2_6/sec_2_6.ipynb",
    "small/sec_5_3/sec_5_3.ipynb",
    "small/sec_7_3_4/sec_7_3_4.ipynb",
    "small/table_4_1/table_4_1.ipynb",
    "small/table_6_1/table_6_1.ipynb",
    "small/table_6_2/table_6_2.ipynb",
    "small/table_6_3/table_6_3.ipynb",
    "small/table_6_6/table_6_6.ipynb",
    "small/table_6_7/table_6_7.ipynb",
    "small/table_6_8/table_6_8.ipynb",
    "small/table_6_9/table_6_9.ipynb",
    "small/table_7_1/table_7_1.ipynb",
    "small/table_7_2/table_7_2.ipynb",
    "small/tables_6_4_6_5/tables_6_4_6_5.ipynb",
    "small/tables_7_3_7_4/tables_7_3_7_4.ipynb",
    "small/tables_7_5_7_6/tables_7_5_7_6.ipynb",
)


def machine_paths(folder: Path, repo: Path = REPO_ROOT, suffixes: tuple[str, ...] =
                  TEXT_SUFFIXES) -> dict[str, list[str]]:
    """Each text file under ``folder`` (by its path relative to it) that holds an absolute
    path of the machine that made it (:data:`_MACHINE`, or ``repo``'s own absolute path),
    with the first few such paths as found; a built site or a training store is not
    searched."""
    own = str(Path(repo).resolve())
    found: dict[str, list[str]] = {}
    for p in sorted(Path(folder).rglob("*")):
        rel = p.relative_to(folder)
        if not p.is_file() or p.suffix not in suffixes or {"site", ".checkpoints"} & set(
                rel.parts):
            continue
        text = p.read_text(errors="replace")
        hits = [re.split(r"[\s\"'<>)]|\\n", text[m.start():m.start() + 80])[0]
                for m in _MACHINE.finditer(text)]
        hits += [own] * (own in text and not any(h.startswith(own) for h in hits))
        if hits:
            found[rel.as_posix()] = hits[:3]
    return found


def test_a_machine_path_is_found_in_every_kind_of_text_file_and_a_relative_one_is_not(
        tmp_path):
    repo = Path("/srv/checkout")  # the repository's own path, wherever it lies
    bad = {"a.md": "results read from /work/results_small18/small", "b.csv": "x\n/tmp/y\n",
           "c.json": '{"p": "/home/me/x"}', "d.ipynb": '{"input_path": "/Users/me/nb"}',
           "e.html": '<img src="file:///x.png">', "f.svg": f"<text>{repo}/figures</text>",
           "g.md": r"C:\Users\me\x"}
    good = {"h.md": "results read from results/small; see docs/tmp/x and "
                    "https://example.org/home/x", "i.png": "/work/not text"}
    for name, text in {**bad, **good}.items():
        (tmp_path / "run" / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / "run" / name).write_text(text)
    (tmp_path / "run" / "site").mkdir()
    (tmp_path / "run" / "site" / "x.md").write_text("/work/built, not published")
    found = machine_paths(tmp_path / "run", repo)
    assert sorted(found) == sorted(bad)
    assert found["a.md"] == ["/work/results_small18/small"]
    assert found["f.svg"] == [str(repo.resolve())]
    assert found["c.json"] == ["/home/me/x"] and found["b.csv"] == ["/tmp/y"]


def test_no_published_file_carries_a_path_of_the_machine_that_made_it():
    """Every offender is named; the known ones (made before the fix, cleared by the next
    publication) are listed, and the list must stay true: a fixed file's entry is removed."""
    found = machine_paths(PUBLISHED)
    assert len(list(PUBLISHED.rglob("*.ipynb"))) >= 20  # it searched the published runs
    new = {f: hits for f, hits in found.items() if f not in KNOWN_MACHINE_PATHS}
    assert new == {}, f"published files with a path of the machine that made them: {new}"
    fixed = [f for f in KNOWN_MACHINE_PATHS if f not in found]
    assert fixed == [], f"no longer offenders: remove them from KNOWN_MACHINE_PATHS: {fixed}"
    if found:
        pytest.xfail(f"{len(found)} published files made before the fix still carry a "
                     f"machine path (the next publication clears them): {sorted(found)}")


def test_an_executed_notebook_keeps_papermills_paths_relative(tmp_path):
    """What the runner does to the notebook papermill wrote: its metadata's input and
    output paths become repository- and budget-relative."""
    import nbformat

    from thesis_lib.batch.execute import relative_paths
    from thesis_lib.batch.tasks import Task

    a = REGISTRY.get("table_7_1")
    nb = nbformat.v4.new_notebook()
    nb.metadata["papermill"] = {"input_path": str(a.path),
                                "output_path": str(tmp_path / "x" / "table_7_1.ipynb")}
    executed = tmp_path / "run" / "table_7_1" / "table_7_1.ipynb"
    executed.parent.mkdir(parents=True)
    nbformat.write(nb, executed)
    assert machine_paths(tmp_path / "run", REPO_ROOT) != {}
    task = Task("table_7_1", str(a.path), {"budget": "small"}, "small", str(tmp_path), "k")
    relative_paths(executed, task)
    meta = nbformat.read(executed, as_version=4).metadata["papermill"]
    assert meta["input_path"] == f"notebooks/{a.notebook}"
    assert meta["output_path"] == "table_7_1/table_7_1.ipynb"
    assert machine_paths(tmp_path / "run", REPO_ROOT) == {}
