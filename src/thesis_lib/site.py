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
the folder works where it lies, copied or moved. Every page names the commit and date of
each result. One whose cache key no longer matches this checkout is marked *stale*, checked
when the site is built, with what changed and the command that refreshes it in place
(:mod:`thesis_lib.batch.freshness`); one with a damaged file is marked *damaged*, the file
named and neither shown nor copied (:func:`thesis_lib.batch.report.examine`). ``REPORT.md``
is the report as of this checkout. A stopped build's hidden folder is removed by the next.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import signal
import struct
import sys
from pathlib import Path
from typing import Any

import nbformat
from jinja2 import DictLoader
from nbconvert import HTMLExporter
from nbconvert.preprocessors import Preprocessor, TagRemovePreprocessor

from thesis_lib.batch import report
from thesis_lib.batch.freshness import made_by
from thesis_lib.batch.manifest import MANIFEST, record_problem
from thesis_lib.batch.report import (
    DAMAGED,
    FIGURE_SUFFIXES,
    STALE,
    Examined,
    claim_counts,
    damaged_note,
    examine,
    made_line,
    read_table,
    rerun_command,
    stale_note,
    status,
    table_order,
)
from thesis_lib.experiments.artefact import Artefact
from thesis_lib.foundation.params import BUDGETS
from thesis_lib.foundation.paths import FIGURES_DIR
from thesis_lib.statistics import claims as claims_mod
from thesis_lib.workbook.registry import REGISTRY, Registry

SITE = "site"
HEADLINE = "headline_claims"
#: The report (:func:`thesis_lib.batch.report.build`) as the site writes it, at read time.
REPORT = "REPORT.md"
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
    """``dst`` is ``src``: a hard link where the file system allows, else a copy. Plain
    files only: a link (which may point anywhere) is refused, named."""
    if src.is_symlink() or not src.is_file():
        raise ValueError(f"{src} is {'a link' if src.is_symlink() else 'no plain file'}: "
                         "the site copies plain files only")
    dst.parent.mkdir(parents=True, exist_ok=True)
    try:
        os.link(src, dst)
    except OSError:
        shutil.copy2(src, dst)


def _thumbnail(figure: Path, dst: Path) -> str | None:
    """Write ``figure``'s thumbnail at ``dst``; what is wrong with the figure when it does
    not decode (nothing written), else None."""
    from PIL import Image  # matplotlib's dependency

    try:
        with Image.open(figure) as im:  # a GIF's first frame
            im = im.convert("RGBA")
            im.thumbnail((THUMB_PX, THUMB_PX))
    except (OSError, ValueError, SyntaxError, struct.error, Image.DecompressionBombError) as e:
        return f"`{figure.parent.name}/{figure.name}` does not decode ({type(e).__name__}: {e})"
    dst.parent.mkdir(parents=True, exist_ok=True)
    im.save(dst)
    return None


def _figures(folder: Path, seen: Examined) -> list[Path]:
    return sorted(p for p in folder.glob("*") if p.suffix in FIGURE_SUFFIXES and seen.shows(p))


def _thumbnails(a: Artefact, seen: Examined, folder: Path, site: Path) -> Examined:
    """The thumbnail of ``a``'s first figure that decodes, at ``<site>/<a>/thumb.png``;
    ``seen`` with the figures that do not decode added to its damaged files."""
    damaged = dict(seen.damaged)
    for f in _figures(folder, seen):
        if (problem := _thumbnail(f, site / a.id / "thumb.png")) is None:
            break
        damaged[f.name] = problem
    return Examined(DAMAGED if damaged else seen.state, seen.verdicts, damaged)


def _params(params: dict[str, Any]) -> str:
    return ", ".join(f"`{k}={v!r}`" for k, v in params.items())


def _artefact_cells(a: Artefact, rec: dict[str, Any], seen: Examined, budget_dir: Path,
                    site: Path) -> list[Any]:
    """The header of an artefact's page (Markdown cells), linking what it copies to site."""
    md = nbformat.v4.new_markdown_cell
    folder, budget = budget_dir / a.id, budget_dir.name
    state = seen.state
    files = []
    for name in (f"{a.id}.ipynb", "table.csv"):
        if (folder / name).is_file() and seen.shows(folder / name):
            _link(folder / name, site / a.id / name)
            files.append(f"[{name}]({a.id}/{name})")
    seeds = ",".join(map(str, rec.get("seeds") or [])) or "—"
    head = [f"[← all artefacts](index.html) · budget `{budget}`",
            f"# {a.id}: {a.title}",
            f"Thesis {a.section}. Status: **{state}**, {rec.get('seconds', '?')} s, device "
            f"{rec.get('device', '?')}, seeds {seeds}; made by {made_by(rec)}. "
            f"Parameters: {_params(rec['params'])}."
            + (f" Files: {', '.join(files)}." if files else "")]
    if status(a, rec) == STALE:
        head.append(stale_note(a, rec, budget_dir))
    if seen.damaged:
        head.append(damaged_note(a, seen, rec, budget_dir))
    cells = [md("\n\n".join(head))]
    if rec["status"] != "ok":
        err = rec.get("error") or {}
        cells.append(md(f"**Failed** in cell {err.get('cell')}: `{err.get('ename')}: "
                        f"{err.get('evalue')}`. `{rerun_command(a, rec, budget_dir)}` "
                        "reruns it."))
        return cells
    tables = [f"**{t.stem}**\n\n{read_table(t)}"
              for t in sorted(folder.glob("*.md"), key=table_order) if seen.shows(t)]
    if tables:
        cells.append(md("## Tables\n\n" + "\n\n".join(tables)))
    figures = _figures(folder, seen)
    for f in figures:
        _link(f, site / a.id / f.name)
    if figures:
        cells.append(md("## Figures\n\n" + "\n\n".join(
            f"![{a.id} {f.stem}]({a.id}/{f.name})" for f in figures)))
    if verdicts := seen.verdicts:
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


def _index_cells(registry: Registry, seen: dict[str, Examined], budget_dir: Path,
                 site: Path, runs: dict[str, dict[str, Any]]) -> list[Any]:
    """The landing page: the headline claims, then every artefact (its thumbnail, written
    by :func:`_thumbnails`)."""
    budget = budget_dir.name
    text = [f"# Thesis workbook: budget `{budget}`",
            "Built by `make site` from the runner's results (`make tables`), nothing re-run. "
            "Each artefact's page has its tables, figures, claim verdicts and executed "
            f"notebook. {made_line(runs)} Every status, *stale* included, is checked at "
            f"this checkout when the site is built; [the report]({REPORT}) says the same "
            "in one Markdown page."]
    if budget == "smoke":
        text.append(_SMOKE)
    text += ["## The headline claims", claims_mod.VERDICT_GUIDE]
    head, shown_head = budget_dir / HEADLINE, seen.get(HEADLINE)
    if shown_head is not None and shown_head.state in ("ok", STALE):
        if shown_head.state == STALE:
            text.append(stale_note(registry.get(HEADLINE), runs[HEADLINE], budget_dir))
        if (head / "table.md").is_file():
            text.append(read_table(head / "table.md"))
        if (ext := head / "extensions.md").is_file():  # tested where the thesis did not
            text.append("Our extensions (a thesis claim tested where the thesis did not test "
                        "it; not a verdict on the thesis):\n\n" + read_table(ext))
        if verdicts := shown_head.verdicts:
            text.append("Checks of the page itself:\n\n" + claims_mod.to_markdown(verdicts))
        text.append(f"Details: [{HEADLINE}]({HEADLINE}.html).")
    else:
        state = shown_head.state if shown_head is not None else "not run"
        text.append(f"Not available: `{HEADLINE}` is {state} "
                    f"(`{rerun_command(REGISTRY.get(HEADLINE), runs.get(HEADLINE), budget_dir)}`)."
                    + (f" Details: [{HEADLINE}]({HEADLINE}.html)." if state == DAMAGED else ""))
    rows = ["| | artefact | thesis | status | claims |", "| --- | --- | --- | --- | --- |"]
    for a in registry:
        state = seen[a.id].state
        if state == "not run":
            rows.append(f"| | `{a.id}`: {a.title} | {a.section} | not run | — |")
            continue
        thumb = ""
        if (site / a.id / "thumb.png").is_file():
            thumb = f'<img class="thumb" src="{a.id}/thumb.png" alt="{a.id}">'
        counts = claim_counts(seen[a.id].verdicts) if state != "failed" else "—"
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


#: A hidden build folder (``.<site>.building-<pid>``) or old site (``.<site>.old-<pid>``).
_LEFT = re.compile(r"\.(?P<name>.+)\.(building|old)-(?P<pid>\d+)")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's
        return True
    return True


def remove_left_over(final: Path) -> list[Path]:
    """Remove the hidden build folders and old sites of ``final`` that a build stopped
    midway left (SIGTERM, kill -9, a crash): those whose process is gone. Returns them."""
    gone = []
    for p in final.parent.glob(f".{final.name}.*-*"):
        m = _LEFT.fullmatch(p.name)
        if m and m["name"] == final.name and p.is_dir() and not p.is_symlink() and (
                int(m["pid"]) == os.getpid() or not _alive(int(m["pid"]))):
            shutil.rmtree(p, ignore_errors=True)
            gone.append(p)
    return gone


def _artefact_page(ex: HTMLExporter, a: Artefact, rec: dict[str, Any], seen: Examined,
                   budget_dir: Path, site: Path) -> Examined:
    """Write ``<site>/<a>.html``; ``seen``, with the executed notebook among the damaged
    files when it does not render."""
    folder = budget_dir / a.id
    nb = folder / f"{a.id}.ipynb"
    shown = nb if rec["status"] == "ok" and nb.is_file() and seen.shows(nb) else None
    title = f"{a.id}: {a.title}"
    try:
        html = _page(ex, _artefact_cells(a, rec, seen, budget_dir, site), title, shown)
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as e:
        if shown is None:
            raise
        seen = Examined(DAMAGED, seen.verdicts, {
            **seen.damaged, nb.name: f"`{a.id}/{nb.name}` does not render "
                                     f"({type(e).__name__}: {str(e)[:200]})"})
        html = _page(ex, _artefact_cells(a, rec, seen, budget_dir, site), title, None)
    (site / f"{a.id}.html").write_text(html)
    return seen


def build(budget_dir: Path, dest: Path | None = None, registry: Registry = REGISTRY) -> Path:
    """Write the site of the runner's results in ``budget_dir`` to ``dest`` (default
    ``<budget_dir>/site/``); return its index. The new site replaces the old one whole (it
    is built beside it, then swapped in); what a stopped build left is removed first."""
    budget_dir = Path(budget_dir)
    runs = _runs(budget_dir)
    final = Path(dest) if dest is not None else budget_dir / SITE
    final.parent.mkdir(parents=True, exist_ok=True)
    remove_left_over(final)
    site = final.parent / f".{final.name}.building-{os.getpid()}"
    site.mkdir()
    try:
        ex = exporter()
        (site / STYLESHEET).write_text(_stylesheet(ex))
        _copy_mathjax(site / "mathjax")
        seen = {}
        for a in registry:
            rec = runs.get(a.id)
            seen[a.id] = examine(a, rec, budget_dir / a.id)
            if rec is None:
                continue
            if rec["status"] == "ok":
                seen[a.id] = _thumbnails(a, seen[a.id], budget_dir / a.id, site)
            seen[a.id] = _artefact_page(ex, a, rec, seen[a.id], budget_dir, site)
        index = _page(ex, _index_cells(registry, seen, budget_dir, site, runs),
                      f"Thesis workbook ({budget_dir.name})", None)
        (site / "index.html").write_text(index)
        report.build(budget_dir, registry, runs, dest=site / REPORT)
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
    # SIGTERM (make's, a scheduler's) unwinds like Ctrl-C: the half-built site is removed.
    signal.signal(signal.SIGTERM, lambda sig, _: sys.exit(128 + sig))
    try:
        index = build(args.out / args.budget)
    except (FileNotFoundError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"site: {index} ({size(index.parent) / 1e6:.1f} MB); open it in a browser")
    return 0


if __name__ == "__main__":
    sys.exit(main())
