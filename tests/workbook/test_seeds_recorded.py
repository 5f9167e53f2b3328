"""Notebooks draw only from seeds, and record only the seeds they use (issue 20).

Table 6.1's future-leak probe repeats exactly with its seed (the weights were unseeded
before); Figure 6.2 draws nothing from a run seed, so its ``run.json`` says ``seeds: []``;
``Run.record_seeds`` refuses a seed that is not the run's. No notebook is executed here: the
notebooks' code is read as Python.
"""

from __future__ import annotations

import ast
import json

import nbformat
import numpy as np
import pytest
import torch

from thesis_lib import workbook
from thesis_lib.experiments import ch6_parameters as study
from thesis_lib.workbook.registry import REGISTRY

STEPS = 4  # the smallest probe that still has steps before the last


def _leaks(seed: int) -> dict[str, np.ndarray]:
    return study.future_leaks(study.probed_bodies(study.classifiers(seed), seed), seed,
                              steps=STEPS)


def test_the_future_leak_numbers_repeat_with_the_seed_and_change_with_another():
    first, again, other = _leaks(0), _leaks(0), _leaks(1)
    assert set(first) == {"LSTM", "GRU", "RAU", "Encoder Transformer", "CGLSTM (cell)",
                          study.PUBLISHED, study.FALLINGBALL}
    for label in first:
        assert first[label].shape == (STEPS,)
        np.testing.assert_array_equal(first[label], again[label], err_msg=label)
    # Every curve's last step moves with the seed (weights and inputs), and so do the
    # leaking layers' earlier steps, which the claim's detail reports.
    for label in first:
        assert first[label][-1] != other[label][-1], label
    assert not np.array_equal(first[study.PUBLISHED][:-1], other[study.PUBLISHED][:-1])


def test_building_from_a_seed_leaves_the_callers_random_state_alone():
    torch.manual_seed(123)
    expected = torch.rand(3)
    torch.manual_seed(123)
    study.classifiers(0)
    assert torch.equal(torch.rand(3), expected)


def test_one_models_weights_do_not_depend_on_the_others():
    lstm = study.seeded(7, lambda: study.classifiers(7)["LSTM"])
    alone = study.seeded(7, lambda: study.table_6_1("lstm", "published"))
    for a, b in zip(lstm.parameters(), alone.parameters(), strict=True):
        assert torch.equal(a, b)


# ----- what run.json records ---------------------------------------------------------------

def _start(artefact: str, tmp_path, monkeypatch, **params):
    monkeypatch.setenv("THESIS_OUTPUT_DIR", str(tmp_path / artefact))
    return workbook.start(artefact, {"budget": "smoke", "seeds": None, "device": "cpu",
                                     **params})


def test_run_json_records_the_seeds_declared_used(tmp_path, monkeypatch):
    run = _start("fig_6_2", tmp_path, monkeypatch, balance_by="bounce")
    assert run.seeds == [0]  # the budget's seeds ...
    run.record_seeds([], "none: the data have their own seed")
    run.finish()
    info = json.loads((tmp_path / "fig_6_2" / "run.json").read_text())
    assert info["seeds"] == [] and info["seeds_note"] == "none: the data have their own seed"


def test_record_seeds_refuses_seeds_the_run_does_not_have(tmp_path, monkeypatch):
    run = _start("table_6_1", tmp_path, monkeypatch)
    with pytest.raises(ValueError, match=r"seeds \[5\] are not this run's seeds \[0\]"):
        run.record_seeds([5], "a seed of its own")
    with pytest.raises(ValueError, match="say why"):
        run.record_seeds([0], " ")
    run.finish()
    info = json.loads((tmp_path / "table_6_1" / "run.json").read_text())
    assert info["seeds"] == [0] and "seeds_note" not in info  # nothing declared: all of them


# ----- the notebooks' code ------------------------------------------------------------------

def _code(artefact: str) -> ast.Module:
    nb = nbformat.read(REGISTRY.get(artefact).path, as_version=4)
    return ast.parse("\n".join(c.source for c in nb.cells if c.cell_type == "code"))


def _seed_reads(tree: ast.Module) -> list[str]:
    """Every expression that reads ``run.seeds``, as source text."""
    parents = {child: node for node in ast.walk(tree) for child in ast.iter_child_nodes(node)}
    reads = []
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and node.attr == "seeds"
                and isinstance(node.value, ast.Name) and node.value.id == "run"):
            outer = parents.get(node)
            reads.append(ast.unparse(outer if isinstance(outer, ast.Subscript) else node))
    return reads


def _recorded(tree: ast.Module) -> list[str]:
    """The first argument of every ``run.record_seeds(...)`` call, as source text."""
    return [ast.unparse(n.args[0]) for n in ast.walk(tree)
            if isinstance(n, ast.Call) and isinstance(n.func, ast.Attribute)
            and n.func.attr == "record_seeds"]


def _unseeded_draws(tree: ast.Module) -> list[str]:
    """Calls on a global random generator: ``np.random.*``, ``random.*``, ``torch.rand*``
    without a ``generator=``, except in a ``with`` block that seeds torch itself."""
    seeded_blocks = {id(n) for w in ast.walk(tree) if isinstance(w, ast.With)
                     and "torch.manual_seed(" in ast.unparse(w) for n in ast.walk(w)}
    found = []
    for n in ast.walk(tree):
        if id(n) in seeded_blocks:
            continue
        if not (isinstance(n, ast.Call) and isinstance(n.func, ast.Attribute)):
            continue
        text = ast.unparse(n.func)
        seeded = any(k.arg == "generator" for k in n.keywords)
        if (text.startswith(("np.random.", "random.")) or (
                text.startswith("torch.rand") and not seeded)):
            found.append(ast.unparse(n))
    return found


def test_fig_6_2_records_no_seed_and_uses_none():
    tree = _code("fig_6_2")
    assert _seed_reads(tree) == []
    assert _recorded(tree) == ["[]"]
    assert _unseeded_draws(tree) == []


def test_table_6_1_records_the_one_seed_it_uses():
    tree = _code("table_6_1")
    assert _seed_reads(tree) == ["run.seeds[0]"]
    assert _recorded(tree) == ["[seed]"]
    assert _unseeded_draws(tree) == []


@pytest.mark.parametrize("artefact", [a.id for a in REGISTRY])
def test_a_notebook_that_reads_no_run_seed_records_none(artefact):
    """The class behind fig_6_2: a notebook that never reads ``run.seeds`` (nor passes
    ``run`` on, which may read them) must say so, or ``run.json`` would claim its seeds."""
    tree = _code(artefact)
    if _seed_reads(tree) or _passes_run(tree):
        return
    assert _recorded(tree) == ["[]"], f"{artefact} uses no seed but records its seeds"


def _passes_run(tree: ast.Module) -> bool:
    """Whether ``run`` is handed to a function (which may read its seeds)."""
    return any(isinstance(n, ast.Call) and any(isinstance(a, ast.Name) and a.id == "run"
                                               for a in (*n.args, *(k.value for k in n.keywords)))
               for n in ast.walk(tree))


def test_finish_prints_one_line_and_returns_nothing(tmp_path, monkeypatch, capsys):
    """A notebook ends with ``run.finish()``: its page shows one line, not the record."""
    run = _start("table_7_1", tmp_path, monkeypatch)
    capsys.readouterr()  # start's own header
    assert run.finish() is None
    line, = capsys.readouterr().out.splitlines()
    assert line.startswith("table_7_1 finished at budget smoke in ")
    assert line.endswith("(seeds 0; no claims); recorded in run.json")
