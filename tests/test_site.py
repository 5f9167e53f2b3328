"""The site (``python -m thesis_lib.site``), built from the session's smoke run and looked at
in a real browser: Debian's headless Chromium, driven by selenium through Debian's
chromedriver (``make site-deps`` installs both), with no network."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

from thesis_lib import site
from thesis_lib.batch import report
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
    assert text.count("⚠ **stale**") == 1 and "make tables ONLY=fig_3_2" in text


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
