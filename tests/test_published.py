"""The published reference runs under ``results/`` (``small``, and ``medium`` for chapter 7's
LunarLander runs): complete, whole and made by an ancestor of this commit, so a reader knows
what the committed numbers come from."""

from __future__ import annotations

import json
import subprocess

import pytest

from thesis_lib.batch.manifest import digest, record_problem
from thesis_lib.foundation.paths import REPO_ROOT
from thesis_lib.workbook.registry import REGISTRY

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
