"""Keys on the real library: a pure move keeps every key, an edit of a trainer's math
changes its key, an edit of the runner keeps every notebook's (foundation.cache, batch.tasks)."""

from __future__ import annotations

import re
import shutil

import pytest

from thesis_lib.batch import tasks
from thesis_lib.foundation import cache
from thesis_lib.foundation.paths import NOTEBOOKS_DIR, SRC_DIR

MOVED, TO = "thesis_lib.models.cglstm", "thesis_lib.models.cosine_gated_lstm"


def _modules(root) -> list[str]:
    return sorted(".".join(["thesis_lib", *f.relative_to(root).with_suffix("").parts])
                  .removesuffix(".__init__") for f in root.rglob("*.py")
                  if "__pycache__" not in f.parts)


@pytest.fixture
def tree(tmp_path, monkeypatch):
    """A copy of the library and the notebooks, keyed in place of the real ones."""
    root = tmp_path / "thesis_lib"
    shutil.copytree(SRC_DIR, root, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(NOTEBOOKS_DIR, tmp_path / "notebooks")
    monkeypatch.setattr(cache, "SRC_DIR", root)
    yield root
    _clear()


def _clear() -> None:
    for f in (cache.module_sources, cache.sources_hash, tasks.notebook_sources):
        f.cache_clear()


def _keys(root, notebooks, rename: dict[str, str] | None = None) -> dict[str, str]:
    """Every module's trainer key and every notebook's, by the module's name before a move."""
    _clear()
    back = {v: k for k, v in (rename or {}).items()}
    keys = {back.get(m, m): cache.sources_hash(m) for m in _modules(root)}
    keys |= {nb.name: tasks.notebook_hash(nb) for nb in sorted(notebooks.glob("*.ipynb"))}
    return keys


def _rewrite_imports(path, old: str, new: str) -> None:
    """``old`` → ``new`` on import lines only (in a notebook's JSON, the same lines)."""
    pattern = re.compile(rf"^(\s*\"?\s*(?:from|import) .*){re.escape(old)}\b", re.M)
    text = path.read_text()
    path.write_text(pattern.sub(lambda m: m[1] + new, text))


def test_a_pure_move_keeps_every_key(tree):
    notebooks = tree.parent / "notebooks"
    before = _keys(tree, notebooks)
    rel = lambda name: tree.joinpath(*name.split(".")[1:]).with_suffix(".py")  # noqa: E731
    rel(MOVED).rename(rel(TO))
    for f in [*tree.rglob("*.py"), *notebooks.glob("*.ipynb")]:
        _rewrite_imports(f, MOVED, TO)
    after = _keys(tree, notebooks, {MOVED: TO})
    assert MOVED not in _modules(tree)
    changed = sorted(k for k in before if before[k] != after.get(k))
    assert changed == []


def test_an_edit_of_a_trainers_math_changes_its_key(tree):
    notebooks = tree.parent / "notebooks"
    before = _keys(tree, notebooks)
    f = tree / "models" / "cglstm.py"
    text = f.read_text()
    assert text.count("torch.sigmoid(") >= 1
    f.write_text(text.replace("torch.sigmoid(", "torch.tanh(", 1))
    after = _keys(tree, notebooks)
    changed = {k for k in before if before[k] != after[k]}
    assert MOVED in changed and "thesis_lib.envs.falling_ball" not in changed
    assert "ch6_table_6_1_parameters.ipynb" in changed  # it imports the models
def test_an_edit_of_the_runner_keeps_every_notebook_key(tree):
    notebooks = tree.parent / "notebooks"
    before = _keys(tree, notebooks)
    for f in ("batch/runner.py", "site.py"):
        (tree / f).write_text((tree / f).read_text() + "\n\ndef _new() -> int:\n    return 1\n")
    after = _keys(tree, notebooks)
    assert [k for k in before if k.endswith(".ipynb") and before[k] != after[k]] == []


