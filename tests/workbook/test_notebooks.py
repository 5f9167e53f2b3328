"""Every registered notebook follows the workbook's skeleton and matches the registry."""

from __future__ import annotations

import ast
import re

import nbformat
import pytest

from thesis_lib.foundation.params import CORE
from thesis_lib.foundation.paths import NOTEBOOKS_DIR
from thesis_lib.workbook.registry import REGISTRY

SKELETON = ("## The question", "## The thesis' claim", "## Setup", "## Run",
            "## Beside the thesis", "## Verdict")
ARTEFACTS = list(REGISTRY)
#: The module aliases a notebook may keep short: the community's own.
SHORT_ALIASES = {"np", "pd"}
#: The most lines of the cell that decides the claims: the claims themselves are built by
#: the study's findings module (``thesis_lib.workbook.findings``).
VERDICT_LINES = 15


def _load(a):
    return nbformat.read(a.path, as_version=4)


def test_every_notebook_is_registered():
    registered = {a.notebook for a in REGISTRY}
    on_disk = {p.name for p in NOTEBOOKS_DIR.glob("*.ipynb")}
    assert on_disk == registered


@pytest.mark.parametrize("a", ARTEFACTS, ids=lambda a: a.id)
def test_parameters_cell_matches_registry(a):
    nb = _load(a)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert "parameters" in code[0].metadata.get("tags", []), "first code cell must be tagged"
    tree = ast.parse(code[0].source)
    assigned = {}
    for node in tree.body:
        assert isinstance(node, ast.Assign), "the parameters cell holds assignments only"
        assigned[node.targets[0].id] = ast.literal_eval(node.value)
    declared = {p.name: p.default for p in (*CORE, *a.params)}
    assert assigned == declared
    assert f'workbook.start("{a.id}", globals())' in code[1].source


@pytest.mark.parametrize("a", ARTEFACTS, ids=lambda a: a.id)
def test_skeleton_no_outputs_no_classes(a):
    nb = _load(a)
    md = "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")
    assert not re.search(r"^#+ #", md, flags=re.M), "a heading with a literal '#'"
    positions = [next((m.start() for m in re.finditer(f"^{re.escape(h)}$", md, flags=re.M)),
                      -1) for h in SKELETON]
    assert -1 not in positions and positions == sorted(positions), "section skeleton"
    assert a.section in md, "cites its thesis section"
    for c in nb.cells:
        if c.cell_type == "code":
            assert not c.outputs and c.execution_count is None, "commit without outputs"
            assert not any(isinstance(n, ast.ClassDef) for n in ast.walk(ast.parse(c.source)))
    assert "run.finish()" in nb.cells[-1].source


@pytest.mark.parametrize("a", ARTEFACTS, ids=lambda a: a.id)
def test_imports_sit_in_the_setup_cell_with_descriptive_aliases(a):
    """Every import is in the second code cell, before ``workbook.start``, one statement a
    line; no other cell imports; no module gets a one- or two-letter alias."""
    code = [c for c in _load(a).cells if c.cell_type == "code"]
    setup = ast.parse(code[1].source).body
    imports = [n for n in setup if isinstance(n, ast.Import | ast.ImportFrom)]
    assert imports and setup[:len(imports)] == imports, "imports first, then workbook.start"
    for cell in code[2:]:
        assert not any(isinstance(n, ast.Import | ast.ImportFrom)
                       for n in ast.walk(ast.parse(cell.source))), cell.source[:80]
    for n in imports:
        assert n.lineno == n.end_lineno, f"one line per import: {ast.unparse(n)}"
        for alias in n.names:
            short = alias.asname is not None and len(alias.asname) <= 2
            assert not short or alias.asname in SHORT_ALIASES, ast.unparse(n)


@pytest.mark.parametrize("a", ARTEFACTS, ids=lambda a: a.id)
def test_no_trailing_semicolons_and_a_short_verdict_cell(a):
    """A cell hides its last value by assigning it (``_ = run.save_figure(...)``), not with
    IPython's trailing ``;`` (which ruff does not flag on a cell's last line), and the cell
    that decides the claims is short: the findings module builds them."""
    code = [c for c in _load(a).cells if c.cell_type == "code"]
    for cell in code:
        assert not [ln for ln in cell.source.splitlines() if ln.rstrip().endswith(";")]
    verdicts = [c.source for c in code if "run.check_claims(" in c.source]
    assert len(verdicts) == 1
    assert len(verdicts[0].splitlines()) <= VERDICT_LINES, verdicts[0]
    assert "Claim(" not in verdicts[0] and "lambda" not in verdicts[0]


def test_the_artefacts_page_is_the_registry():
    from doc_blocks import block

    from thesis_lib.workbook.registry import markdown_index

    shown = block("docs/artefacts.md", "registry")
    assert shown is not None, "docs/artefacts.md lacks the registry block"
    assert shown == markdown_index(), (
        "docs/artefacts.md's table is stale: paste `python -m thesis_lib.run --list --markdown`")


#: Prose that states a result of one budget as if it were every budget's (issue 35): "At
#: the smoke budget, one epoch on 1,000 images only shows ...", "every verdict is 'not
#: comparable'", advice to "Use `BUDGET=small`" read in the small run itself. A sentence
#: about one budget is conditional ("At `smoke` ...") and states no result; numbers of a
#: budget's settings are printed from them by a code cell.
ONE_BUDGETS_PROSE = re.compile(r"at\s+the\s+(smoke|small|medium)\s+budget,|every\s+verdict\s+is|"
                               r"\buse\s+`?BUDGET=", re.I)


def test_one_budgets_prose_is_caught():
    assert ONE_BUDGETS_PROSE.search("At the smoke budget, one epoch on 1,000 images only")
    assert ONE_BUDGETS_PROSE.search('trained briefly and every\nverdict is "not comparable"')
    assert ONE_BUDGETS_PROSE.search("Use `BUDGET=small`, or `full`")
    assert not ONE_BUDGETS_PROSE.search("At `smoke` the agents train for a few hundred steps "
                                        "only, too few for any comparison's gate.")


@pytest.mark.parametrize("a", ARTEFACTS, ids=lambda a: a.id)
def test_the_prose_reads_true_at_every_budget(a):
    md = "\n".join(c.source for c in _load(a).cells if c.cell_type == "markdown")
    assert [m.group(0) for m in ONE_BUDGETS_PROSE.finditer(md)] == []
