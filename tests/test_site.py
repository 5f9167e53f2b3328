"""The site (``python -m thesis_lib.site``), built from the session's smoke run and looked at
in a real browser: Debian's headless Chromium, driven by selenium through Debian's
chromedriver (``make site-deps`` installs both), with no network."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

from thesis_lib import site
from thesis_lib.batch import report
from thesis_lib.batch.manifest import digest
from thesis_lib.workbook.registry import REGISTRY, Registry

CHROMIUM, CHROMEDRIVER = Path("/usr/bin/chromium"), Path("/usr/bin/chromedriver")
#: The artefact pages the browser looks at: Table 7.1 has math and a figure, Fig 3.2 a figure.
PAGES = ("table_7_1", "fig_3_2")
TIMEOUT_S = 30  # a page load or MathJax's typesetting, at most


@pytest.fixture(scope="module")
def budget_dir(smoke_run) -> Path:
    out, statuses = smoke_run
    assert all(statuses.get(a) == "ok" for a in (*PAGES, site.HEADLINE)), statuses
    return out / "smoke"


@pytest.fixture(scope="module")
def root(budget_dir, tmp_path_factory) -> Path:
    """The site of the smoke run, built apart (the run's own folders stay as it left them)."""
    root = tmp_path_factory.mktemp("site") / site.SITE
    assert site.build(budget_dir, root) == root / "index.html"
    return root


@pytest.fixture(scope="module")
def browser():
    """Headless Chromium; an error names the fix when it is not installed."""
    missing = [str(p) for p in (CHROMIUM, CHROMEDRIVER) if not p.exists()]
    if missing:
        pytest.fail(f"{', '.join(missing)} missing: `make site-deps` installs Debian's "
                    "chromium and chromium-driver")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--window-size=1280,1600"):
        options.add_argument(arg)
    # The driver is named, so Selenium Manager is never asked to download one.
    driver = webdriver.Chrome(options=options, service=Service(str(CHROMEDRIVER)))
    driver.set_page_load_timeout(TIMEOUT_S)
    driver.set_script_timeout(TIMEOUT_S)
    yield driver
    driver.quit()


def _open(browser, page: Path) -> dict:
    """Load ``page`` and report what it shows once MathJax (if any) has typeset it."""
    browser.get(page.as_uri())
    return browser.execute_async_script("""
        const done = arguments[arguments.length - 1];
        const report = () => done({
            text: document.body.innerText,
            images: Array.from(document.images).map(
                i => ({src: i.src, complete: i.complete, width: i.naturalWidth})),
            links: Array.from(document.querySelectorAll("a[href], link[href]")).map(a => a.href),
            sources: Array.from(document.querySelectorAll("[src]")).map(e => e.src),
            math: document.querySelectorAll(".MathJax_CHTML, .MathJax_Display").length,
            mathErrors: document.querySelectorAll(".MathJax_Error, .mjx-merror").length,
        });
        const ready = () => window.MathJax && MathJax.Hub
            ? MathJax.Hub.Queue(report) : report();
        document.readyState === "complete" ? ready() : window.addEventListener("load", ready);
    """)


def _local(url: str) -> Path | None:
    """The file a ``file://`` URL names (query and fragment dropped); None otherwise."""
    parsed = urlparse(url)
    return Path(unquote(parsed.path)) if parsed.scheme == "file" else None


def _check_page(shown: dict, root: Path) -> None:
    """Not blank; every image loaded; every local link and source a file inside the site;
    nothing loaded from a network."""
    assert len(shown["text"].strip()) > 200, shown["text"][:500]
    assert shown["images"], "no image on the page"
    broken = [i["src"][:120] for i in shown["images"] if not (i["complete"] and i["width"] > 0)]
    assert broken == []
    remote = [s for s in shown["sources"] if not s.startswith(("file:", "data:"))]
    assert remote == [], "the page loads from a network"
    for url in shown["links"] + shown["sources"]:
        path = _local(url)
        if path is not None:
            assert path.is_file(), f"{url} does not resolve"
            assert path.resolve().is_relative_to(root.resolve()), f"{url} leaves the site"


def test_landing_page_shows_headline_claims_and_every_artefact(budget_dir, root, browser):
    shown = _open(browser, root / "index.html")
    _check_page(shown, root)
    assert "The headline claims" in shown["text"]
    for claim in json.loads((budget_dir / site.HEADLINE / "claims.json").read_text()):
        assert claim["claim"] in shown["text"]
    pages = {p.name for url in shown["links"] if (p := _local(url)) and p.suffix == ".html"}
    runs = json.loads((budget_dir / "manifest.json").read_text())["runs"]
    assert {f"{a}.html" for a in runs} <= pages  # every artefact that ran is linked
    assert any("thumb.png" in i["src"] for i in shown["images"])


@pytest.mark.parametrize("artefact", PAGES)
def test_artefact_page_renders_offline(root, browser, artefact):
    shown = _open(browser, root / f"{artefact}.html")
    _check_page(shown, root)
    assert "The executed notebook" in shown["text"] and "Claims" in shown["text"]
    # papermill's injected cell and run.finish()'s value (the run.json record) are hidden
    assert "# Parameters" not in shown["text"]
    assert "'versions':" not in shown["text"]
    if artefact == "table_7_1":  # its Markdown has TeX ($E$, Eq. 7.2)
        assert shown["math"] > 0 and shown["mathErrors"] == 0


def test_site_marks_stale_results(budget_dir, tmp_path):
    """A result whose cache key no longer matches what the code gives is marked stale."""
    copy = tmp_path / "smoke"
    shutil.copytree(budget_dir, copy)
    manifest = copy / "manifest.json"
    data = json.loads(manifest.read_text())
    data["runs"]["fig_3_2"]["cache_key"] = "0" * 20  # as if the notebook had changed since
    manifest.write_text(json.dumps(data))
    few = Registry(tuple(REGISTRY.get(a) for a in (*PAGES, site.HEADLINE)))  # quicker
    site.build(copy, registry=few)
    pages = copy / site.SITE
    assert "Status: <strong>stale</strong>" in (pages / "fig_3_2.html").read_text()
    assert "Status: <strong>ok</strong>" in (pages / "table_7_1.html").read_text()
    assert (pages / "index.html").read_text().count("<strong>stale</strong>") == 1


def test_the_report_marks_stale_results_too(budget_dir, tmp_path):
    """The runner's Markdown report says stale where the site does, with the note."""
    copy = tmp_path / "smoke"
    shutil.copytree(budget_dir, copy)
    runs = json.loads((copy / "manifest.json").read_text())["runs"]
    runs["fig_3_2"]["cache_key"] = "0" * 20
    few = Registry(tuple(REGISTRY.get(a) for a in PAGES))
    text = report.build(copy, few, runs).read_text()
    rows = {line.split("|")[1].strip(): line.split("|")[4].strip()
            for line in text.splitlines() if line.startswith("| [")}
    assert rows["[fig_3_2](#fig_3_2)"] == "stale"
    assert rows["[table_7_1](#table_7_1)"] == "ok"
    assert text.count("⚠ **stale**") == 1
    assert "`make tables BUDGET=smoke OUT=<the folder holding smoke/> ONLY=fig_3_2`" in text


def test_no_results_is_refused_with_the_fix(tmp_path, capsys):
    assert site.main(["--budget", "smoke", "--out", str(tmp_path)]) == 2
    assert "make tables BUDGET=smoke" in capsys.readouterr().err
    assert not (tmp_path / "smoke").exists()


# ----- what the verdicts mean, once per page; a shared gate once --------------------------
GUIDE_MARK = "How to read the verdicts"


def _published_copy(tmp_path: Path, ids: tuple[str, ...]) -> tuple[Path, Registry, dict]:
    """A budget folder holding the published ``small`` results of ``ids`` (copied), with a
    constructed ``claims.json`` in the first: eight findings sharing one gate, not met."""
    from thesis_lib.foundation.paths import REPO_ROOT
    from thesis_lib.statistics import claims

    src = REPO_ROOT / "results" / "small"
    dst = tmp_path / "small"
    for a in ids:
        shutil.copytree(src / a, dst / a)
    runs = {a: r for a, r in json.loads((src / "manifest.json").read_text())["runs"].items()
            if a in ids}
    (dst / "manifest.json").write_text(json.dumps({"runs": runs, "training": {}}))
    gate = claims.Gate("plain SAC lands in half the noisy test episodes", lambda: False,
                       lambda: "SAC 4 %")
    constructed = [claims.Claim(f"claim {i}", "§7.4", lambda: True, min_budget="smoke",
                                kind="finding", gate=gate) for i in range(8)]
    (dst / ids[0] / "claims.json").write_text(json.dumps(
        [v.as_dict() for v in claims.evaluate(constructed, "small")]))
    # as if its run had written it (else the site and the report show it damaged)
    runs[ids[0]]["digests"]["claims.json"] = digest(dst / ids[0] / "claims.json")
    (dst / "manifest.json").write_text(json.dumps({"runs": runs, "training": {}}))
    return dst, Registry(tuple(REGISTRY.get(a) for a in ids)), runs


def test_every_site_page_with_verdicts_explains_them_once_and_shows_a_shared_gate_once(
        tmp_path):
    budget_dir, few, _ = _published_copy(tmp_path, ("table_7_1", "fig_3_2"))
    site.build(budget_dir, registry=few)
    pages = budget_dir / site.SITE
    for page in ("index", "table_7_1", "fig_3_2"):
        html = (pages / f"{page}.html").read_text()
        assert html.count(GUIDE_MARK) == 1, page
        assert "<strong>inconclusive</strong>" in html and "<strong>gate</strong>" in html
    shown = (pages / "table_7_1.html").read_text()
    assert shown.count("plain SAC lands in half the noisy test episodes") == 1
    assert shown.index(GUIDE_MARK) < shown.index("claim 0")  # above the first verdict


def test_the_report_explains_the_verdicts_once_above_the_first(tmp_path):
    budget_dir, few, runs = _published_copy(tmp_path, ("table_7_1", "fig_3_2"))
    text = report.build(budget_dir, few, runs).read_text()
    assert text.count(GUIDE_MARK) == 1
    assert text.index(GUIDE_MARK) < text.index("| artefact |") < text.index("**Claims**")
    assert text.count("plain SAC lands in half the noisy test episodes") == 1
    assert text.count("not comparable: gate not met (holds here)") == 8


# ----- damaged results, links, a stopped build (issue 36) -------------------------------------
def _built(budget_dir: Path, few: Registry) -> Path:
    """The site of ``budget_dir``, built; its folder."""
    assert site.build(budget_dir, registry=few) == budget_dir / site.SITE / "index.html"
    return budget_dir / site.SITE


@pytest.mark.parametrize("damage", ["unknown-field", "not-json"])
def test_the_site_builds_over_a_damaged_claims_json_and_names_it(tmp_path, damage):
    from damaged_results import BAD_CLAIMS, published_copy

    budget_dir, few, _ = published_copy(tmp_path, digests=False)
    (budget_dir / "fig_3_2" / "claims.json").write_bytes(BAD_CLAIMS[damage])
    pages = _built(budget_dir, few)
    page = (pages / "fig_3_2.html").read_text()
    assert "Status: <strong>damaged</strong>" in page and "fig_3_2/claims.json" in page
    assert "make tables BUDGET=small OUT=&lt;the folder holding small/&gt; ONLY=fig_3_2" in page
    assert "<strong>damaged</strong>" in (pages / "index.html").read_text()
    assert "Status: <strong>damaged</strong>" not in (pages / "table_7_1.html").read_text()


@pytest.mark.parametrize("digests", [True, False])
def test_the_site_builds_over_a_truncated_figure_and_names_it(tmp_path, digests):
    """Caught by its recorded digest, or, in a record without one, when it does not decode."""
    from damaged_results import published_copy, truncate

    budget_dir, few, _ = published_copy(tmp_path, digests=digests)
    truncate(budget_dir / "fig_3_2" / "gradient_descent.png")
    pages = _built(budget_dir, few)
    page = (pages / "fig_3_2.html").read_text()
    assert "Status: <strong>damaged</strong>" in page
    assert "fig_3_2/gradient_descent.png" in page
    assert not (pages / "fig_3_2" / "gradient_descent.png").exists()
    assert not (pages / "fig_3_2" / "thumb.png").exists()
    assert (pages / "table_7_1" / "thumb.png").is_file()


def test_a_figure_the_manifest_lists_that_is_missing_is_not_ok(tmp_path):
    from damaged_results import published_copy

    budget_dir, few, _ = published_copy(tmp_path)
    (budget_dir / "table_7_1" / "entropy_to_horizon.png").unlink()
    pages = _built(budget_dir, few)
    page = (pages / "table_7_1.html").read_text()
    assert "Status: <strong>damaged</strong>" in page
    assert "table_7_1/entropy_to_horizon.png</code> is missing" in page
    index = (pages / "index.html").read_text()
    assert index.count("<strong>damaged</strong>") == 1


def test_a_link_out_of_the_results_is_named_and_never_copied(tmp_path):
    from damaged_results import published_copy

    budget_dir, few, _ = published_copy(tmp_path, digests=False)
    outside = tmp_path / "outside.csv"
    outside.write_text("secret\n")
    table = budget_dir / "fig_3_2" / "table.csv"
    table.unlink()
    table.symlink_to(outside)
    pages = _built(budget_dir, few)
    copied = pages / "fig_3_2" / "table.csv"
    assert not copied.exists() and not copied.is_symlink()
    assert not [p for p in pages.rglob("*") if p.is_symlink()]
    page = (pages / "fig_3_2.html").read_text()
    assert "fig_3_2/table.csv</code> is a link" in page and "Status: <strong>damaged" in page
    with pytest.raises(ValueError, match="table.csv is a link"):
        site._link(table, tmp_path / "copy.csv")


def test_what_a_stopped_build_left_is_removed_once_its_process_is_gone(tmp_path):
    import subprocess
    import sys

    gone = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    dead = int(gone.stdout)
    final = tmp_path / site.SITE
    left = [tmp_path / f".site.building-{dead}", tmp_path / f".site.old-{dead}"]
    live = tmp_path / f".site.building-{os.getppid()}"  # a process that is still there
    other = tmp_path / f".elsewhere.building-{dead}"  # another site's
    for p in (*left, live, other):
        (p / "x").mkdir(parents=True)
    assert sorted(site.remove_left_over(final)) == sorted(left)
    assert live.is_dir() and other.is_dir() and not any(p.exists() for p in left)


def test_sigterm_during_make_site_leaves_no_hidden_folder(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    from damaged_results import published_copy

    budget_dir, _, _ = published_copy(tmp_path, ids=("table_7_1",))
    from thesis_lib.foundation.paths import SRC_DIR  # src/thesis_lib

    env = {**os.environ, "PYTHONPATH": str(SRC_DIR.parent)}
    proc = subprocess.Popen([sys.executable, "-m", "thesis_lib.site", "--budget", "small",
                             "--out", str(tmp_path)], env=env, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not list(budget_dir.glob(".site.building-*")):
        assert proc.poll() is None, proc.stderr.read()
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 128 + signal.SIGTERM
    assert [p.name for p in budget_dir.iterdir() if p.name.startswith(".")] == []
    assert not (budget_dir / site.SITE).exists()


# ----- what a reader sees of a published run (issue 35) -----------------------------------
def test_every_page_says_which_commit_made_it_and_a_stale_one_how_to_refresh_it(tmp_path):
    from damaged_results import published_copy

    budget_dir, few, runs = published_copy(tmp_path, ("table_6_7", "table_7_1"))
    runs["table_6_7"]["cache_key"] = "0" * 20  # stale, whatever the checkout
    (budget_dir / "manifest.json").write_text(json.dumps({"runs": runs, "training": {}}))
    pages = _built(budget_dir, few)
    commit = runs["table_6_7"]["git_commit"][:7]
    index = (pages / "index.html").read_text()
    assert f"Made by commit <code>{commit}</code>" in index
    for page in ("table_6_7", "table_7_1"):
        assert f"made by commit <code>{commit}</code> on " in (pages / f"{page}.html").read_text()
    stale = (pages / "table_6_7.html").read_text()
    assert "<strong>stale</strong> at this checkout" in stale
    assert ("make tables BUDGET=small OUT=&lt;the folder holding small/&gt; ONLY=table_6_7"
            in stale) and "its notebook took" in stale
    # the main table before the side tables
    assert stale.index("<strong>table</strong>") < stale.index("<strong>p_values</strong>")
    # the report as of this checkout, beside the pages
    written = (pages / site.REPORT).read_text()
    assert "⚠ **stale** at this checkout" in written.split("\n## table_6_7\n")[1]
    assert f'href="{site.REPORT}"' in index
