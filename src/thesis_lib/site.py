"""The site: static HTML of one budget's results, ``<out>/<budget>/site/``.

``python -m thesis_lib.site --budget smoke --out figures`` (``make site``) reads what the
runner left in ``<out>/<budget>/`` (``manifest.json``, each artefact's folder with its
executed notebook, tables, figures and ``claims.json``) and executes nothing: the runner's
cache stays the one source of truth, and the site is rebuilt from it in seconds.

- ``index.html``: the thesis' headline claims and their verdicts (the artefact
  ``headline_claims``), then every artefact with its status, claims and a thumbnail;
- ``<artefact>.html``: its tables, figures and claim verdicts, then its executed notebook,
  without papermill's injected-parameters cell or the value of a bare ``run.finish()``;
- on every page that shows verdicts, once, above the first:
  what the verdicts and a gate mean (:data:`~thesis_lib.statistics.claims.VERDICT_GUIDE`);
- ``<artefact>/``: the figures, ``table.csv`` and executed notebook those pages link
  (hard links where the file system allows);
- ``mathjax/``: the part of Debian's MathJax 2.7 (``libjs-mathjax``) that typesets TeX as
  CommonHTML, so math renders without a network.

Every page is rendered by nbconvert's HTMLExporter (JupyterLab's template, one shared
stylesheet instead of one copy per page, no script from a CDN); every link is relative, so
the folder works where it lies, copied or moved. An artefact whose cache key no longer
matches the current notebook, parameters, library or data is marked *stale*: its results
are shown, with the note that ``make tables`` would rerun it.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
from pathlib import Path
from typing import Any

import nbformat
from jinja2 import DictLoader
from nbconvert import HTMLExporter
from nbconvert.preprocessors import Preprocessor, TagRemovePreprocessor

from thesis_lib.batch.manifest import MANIFEST, record_problem
from thesis_lib.batch.report import (
    FIGURE_SUFFIXES,
    STALE,
    claim_counts,
    read_verdicts,
    stale_note,
    status,
)
from thesis_lib.experiments.artefact import Artefact
from thesis_lib.foundation.params import BUDGETS
from thesis_lib.foundation.paths import FIGURES_DIR
from thesis_lib.statistics import claims as claims_mod
from thesis_lib.workbook.registry import REGISTRY, Registry

SITE = "site"
HEADLINE = "headline_claims"
#: Where Debian's ``libjs-mathjax`` puts MathJax 2.7.
MATHJAX_SRC = Path("/usr/share/javascript/mathjax")
#: What TeX -> CommonHTML needs of it (~1.3 MB of its 54 MB): the loader, the combined
#: configuration, the extensions it loads on demand, the TeX input, the CommonHTML output
#: and its web fonts, and the English messages.
MATHJAX_PARTS = ("MathJax.js", "config/TeX-AMS_CHTML.js", "config/Safe.js", "extensions",
                 "jax/input/TeX", "jax/element", "jax/output/CommonHTML",
                 "fonts/HTML-CSS/TeX/woff", "localization/en")
MATHJAX_URL = "mathjax/MathJax.js?config=TeX-AMS_CHTML,Safe"
STYLESHEET = "style.css"
THUMB_PX = 200

# JupyterLab's page, with the shared stylesheet linked and nothing loaded from a network
# (require.js, the widget manager and mermaid come from a CDN in the stock template).
_TEMPLATE = """{%- extends 'index.html.j2' -%}
{%- block html_head_js -%}{%- endblock html_head_js -%}
{%- block notebook_css -%}<link rel="stylesheet" href="style.css">{%- endblock notebook_css -%}
{%- block html_head_js_mermaidjs -%}{%- endblock html_head_js_mermaidjs -%}
"""
_SITE_CSS = """
a.anchor-link { display: none; }
.jp-InputArea, .jp-InputArea-editor { overflow: hidden; }
.jp-Collapser { display: none; }
.jp-RenderedText pre { color: var(--jp-content-font-color1); font-size: var(--jp-code-font-size); }
main { max-width: 1200px; margin: auto; padding: 1em; }
img.thumb { max-width: 200px; max-height: 140px; }
"""
_SMOKE = ("> ⚠ **smoke budget.** These results only show that every notebook runs end to "
          "end; they are not comparable with the thesis (`make tables BUDGET=small` or `full`). "
          "Tables of exact computations (counts, mappings, settings) are the same at every "
          "budget.")


class HideFinishValue(Preprocessor):
    """Drop the value a bare ``run.finish()`` cell shows (the ``run.json`` record, which
    the page's header already states); its printed output, if any, stays."""

    def preprocess_cell(self, cell: Any, resources: dict, index: int) -> tuple[Any, dict]:
        if cell.cell_type == "code" and cell.source.strip() == "run.finish()":
            cell.outputs = [o for o in cell.outputs if o.output_type != "execute_result"]
        return cell, resources


def exporter() -> HTMLExporter:
    """nbconvert's HTML exporter as the site uses it."""
    ex = HTMLExporter(template_name="lab", template_file="site.html.j2",
                      extra_loaders=[DictLoader({"site.html.j2": _TEMPLATE})],
                      mathjax_url=MATHJAX_URL, exclude_anchor_links=True)
    ex.register_preprocessor(TagRemovePreprocessor(remove_cell_tags={"injected-parameters"}),
                             enabled=True)
    ex.register_preprocessor(HideFinishValue(), enabled=True)
    return ex


def _stylesheet(ex: HTMLExporter) -> str:
    env = ex.environment
    return "\n".join(env.loader.get_source(env, name)[0]
                     for name in ("static/index.css", "static/theme-light.css")) + _SITE_CSS


def _runs(budget_dir: Path) -> dict[str, dict[str, Any]]:
    """The manifest's records, read only (the runner is its one writer): a record the runner
    would not have written is left out, as the runner would rerun it."""
    path = budget_dir / MANIFEST
    if not path.is_file():
        raise FileNotFoundError(f"no results in {budget_dir} ({MANIFEST} is missing): run "
                                f"`make tables BUDGET={budget_dir.name}` first")
    try:
        runs = json.loads(path.read_text()).get("runs")
    except (ValueError, AttributeError) as e:
        raise ValueError(f"{path} is unreadable ({e}); `make tables` rewrites it") from None
    if not isinstance(runs, dict):
        raise ValueError(f"{path} has no 'runs' mapping; `make tables` rewrites it")
    return {k: r for k, r in runs.items() if record_problem(k, r) is None}


def _link(src: Path, dst: Path) -> None:
    """``dst`` is ``src``: a hard link where the file system allows, else a copy."""
    dst.parent.mkdir(parents=True, exist_ok=True)
    try:
        os.link(src, dst)
    except OSError:
        shutil.copy2(src, dst)


def _thumbnail(figure: Path, dst: Path) -> None:
    from PIL import Image  # matplotlib's dependency

    with Image.open(figure) as im:  # a GIF's first frame
        im = im.convert("RGBA")
        im.thumbnail((THUMB_PX, THUMB_PX))
        dst.parent.mkdir(parents=True, exist_ok=True)
        im.save(dst)


def _figures(folder: Path) -> list[Path]:
    return sorted(p for p in folder.glob("*") if p.suffix in FIGURE_SUFFIXES)


def _params(params: dict[str, Any]) -> str:
    return ", ".join(f"`{k}={v!r}`" for k, v in params.items())


def _artefact_cells(a: Artefact, rec: dict[str, Any], state: str, folder: Path,
                    site: Path, budget: str) -> list[Any]:
    """The header of an artefact's page (Markdown cells), linking what it copies to site."""
    md = nbformat.v4.new_markdown_cell
    files = []
    for name in (f"{a.id}.ipynb", "table.csv"):
        if (folder / name).is_file():
            _link(folder / name, site / a.id / name)
            files.append(f"[{name}]({a.id}/{name})")
    seeds = ",".join(map(str, rec.get("seeds") or [])) or "—"
    head = [f"[← all artefacts](index.html) · budget `{budget}`",
            f"# {a.id}: {a.title}",
            f"Thesis {a.section}. Status: **{state}**, {rec.get('seconds', '?')} s, device "
            f"{rec.get('device', '?')}, seeds {seeds}. Parameters: {_params(rec['params'])}."
            + (f" Files: {', '.join(files)}." if files else "")]
    if state == STALE:
        head.append(stale_note(a))
    cells = [md("\n\n".join(head))]
    if rec["status"] != "ok":
        err = rec.get("error") or {}
        cells.append(md(f"**Failed** in cell {err.get('cell')}: `{err.get('ename')}: "
                        f"{err.get('evalue')}`. `make tables ONLY={a.id}` reruns it."))
        return cells
    tables = [f"**{t.stem}**\n\n{t.read_text().strip()}" for t in sorted(folder.glob("*.md"))]
    if tables:
        cells.append(md("## Tables\n\n" + "\n\n".join(tables)))
    figures = _figures(folder)
    for f in figures:
        _link(f, site / a.id / f.name)
    if figures:
        cells.append(md("## Figures\n\n" + "\n\n".join(
            f"![{a.id} {f.stem}]({a.id}/{f.name})" for f in figures)))
    if verdicts := read_verdicts(folder):
        cells.append(md("## Claims\n\n" + claims_mod.VERDICT_GUIDE + "\n\n"
                        + claims_mod.to_markdown(verdicts)))
    return cells


def _page(ex: HTMLExporter, cells: list[Any], title: str, notebook: Path | None) -> str:
    nb = nbformat.read(notebook, as_version=4) if notebook else nbformat.v4.new_notebook()
    if notebook:
        cells = [*cells, nbformat.v4.new_markdown_cell("## The executed notebook")]
    nb.cells = [*cells, *nb.cells]
    nb.metadata["title"] = title
    body, _ = ex.from_notebook_node(nb)
    return body


def _index_cells(registry: Registry, runs: dict[str, dict[str, Any]], states: dict[str, str],
                 budget_dir: Path, site: Path) -> list[Any]:
    budget = budget_dir.name
    text = [f"# Thesis workbook: budget `{budget}`",
            "Built by `make site` from the runner's results (`make tables`), nothing re-run. "
            "Each artefact's page has its tables, figures, claim verdicts and executed "
            "notebook."]
    if budget == "smoke":
        text.append(_SMOKE)
    text += ["## The headline claims", claims_mod.VERDICT_GUIDE]
    head = budget_dir / HEADLINE
    if states.get(HEADLINE) in ("ok", STALE):
        if states[HEADLINE] == STALE:
            text.append(stale_note(registry.get(HEADLINE)))
        if (head / "table.md").is_file():
            text.append((head / "table.md").read_text().strip())
        if (head / "extensions.md").is_file():  # the claims tested where the thesis did not
            text.append("Our extensions (a thesis claim tested where the thesis did not test "
                        "it; not a verdict on the thesis):\n\n"
                        + (head / "extensions.md").read_text().strip())
        if verdicts := read_verdicts(head):
            text.append("Checks of the page itself:\n\n" + claims_mod.to_markdown(verdicts))
        text.append(f"Details: [{HEADLINE}]({HEADLINE}.html).")
    else:
        text.append(f"Not available: `{HEADLINE}` is {states.get(HEADLINE, 'not run')} "
                    f"(`make tables ONLY={HEADLINE}`).")
    rows = ["| | artefact | thesis | status | claims |", "| --- | --- | --- | --- | --- |"]
    for a in registry:
        state = states[a.id]
        if state == "not run":
            rows.append(f"| | `{a.id}`: {a.title} | {a.section} | not run | — |")
            continue
        folder = budget_dir / a.id
        thumb = ""
        figures = _figures(folder) if runs[a.id]["status"] == "ok" else []
        if figures:
            _thumbnail(figures[0], site / a.id / "thumb.png")
            thumb = f'<img class="thumb" src="{a.id}/thumb.png" alt="{a.id}">'
        counts = claim_counts(read_verdicts(folder)) if runs[a.id]["status"] == "ok" else "—"
        shown = f"**{state}**" if state != "ok" else state
        rows.append(f"| {thumb} | [{a.id}]({a.id}.html): {a.title} | {a.section} | {shown} "
                    f"| {counts} |")
    text += ["## Every artefact", "\n".join(rows)]
    return [nbformat.v4.new_markdown_cell("\n\n".join(text))]


def _copy_mathjax(dst: Path, src: Path = MATHJAX_SRC) -> None:
    if not (src / "MathJax.js").is_file():
        raise FileNotFoundError(f"MathJax 2.7 is not in {src}: `make site-deps` installs it "
                                "(apt-get install libjs-mathjax)")
    for part in MATHJAX_PARTS:
        s, d = src / part, dst / part
        d.parent.mkdir(parents=True, exist_ok=True)
        # Debian's files are links into /usr/share/...: copy what they point to.
        if s.is_dir():
            shutil.copytree(s, d, symlinks=False)
        else:
            shutil.copy2(s, d)


def build(budget_dir: Path, dest: Path | None = None, registry: Registry = REGISTRY) -> Path:
    """Write the site of the runner's results in ``budget_dir`` to ``dest`` (default
    ``<budget_dir>/site/``); return its index. The new site replaces the old one whole (it
    is built beside it, then swapped in)."""
    budget_dir = Path(budget_dir)
    runs = _runs(budget_dir)
    states = {a.id: status(a, runs.get(a.id)) for a in registry}
    final = Path(dest) if dest is not None else budget_dir / SITE
    final.parent.mkdir(parents=True, exist_ok=True)
    site = final.parent / f".{final.name}.building-{os.getpid()}"
    shutil.rmtree(site, ignore_errors=True)
    site.mkdir()
    try:
        ex = exporter()
        (site / STYLESHEET).write_text(_stylesheet(ex))
        _copy_mathjax(site / "mathjax")
        for a in registry:
            rec = runs.get(a.id)
            if rec is None:
                continue
            folder = budget_dir / a.id
            cells = _artefact_cells(a, rec, states[a.id], folder, site, budget_dir.name)
            nb = folder / f"{a.id}.ipynb"
            shown = nb if rec["status"] == "ok" and nb.is_file() else None
            html = _page(ex, cells, f"{a.id}: {a.title}", shown)
            (site / f"{a.id}.html").write_text(html)
        index = _page(ex, _index_cells(registry, runs, states, budget_dir, site),
                      f"Thesis workbook ({budget_dir.name})", None)
        (site / "index.html").write_text(index)
    except BaseException:
        shutil.rmtree(site, ignore_errors=True)
        raise
    old = final.parent / f".{final.name}.old-{os.getpid()}"
    if final.exists():
        os.replace(final, old)
    os.replace(site, final)
    shutil.rmtree(old, ignore_errors=True)
    return final / "index.html"


def size(site: Path) -> int:
    """Bytes under ``site`` (hard-linked files counted in full)."""
    return sum(p.stat().st_size for p in Path(site).rglob("*") if p.is_file())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m thesis_lib.site", description=__doc__.split(
        "\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--budget", default="smoke", choices=BUDGETS)
    ap.add_argument("--out", type=Path, default=FIGURES_DIR,
                    help="the runner's output folder (default: figures/)")
    args = ap.parse_args(argv)
    try:
        index = build(args.out / args.budget)
    except (FileNotFoundError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"site: {index} ({size(index.parent) / 1e6:.1f} MB); open it in a browser")
    return 0


if __name__ == "__main__":
    sys.exit(main())
