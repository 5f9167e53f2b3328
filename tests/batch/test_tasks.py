"""A notebook's cache key (thesis_lib.batch.tasks): the notebook, and the content of the
library code it imports, nothing else of the library."""

from __future__ import annotations

import json

import pytest

from thesis_lib.batch import tasks
from thesis_lib.foundation import cache


@pytest.fixture
def library(tmp_path, monkeypatch):
    """A throwaway ``thesis_lib``: a study the notebook imports, the runner it does not."""
    root = tmp_path / "thesis_lib"
    (root / "study").mkdir(parents=True)
    (root / "__init__.py").write_text("")
    (root / "study" / "__init__.py").write_text("from thesis_lib.study.math import twice\n")
    (root / "study" / "math.py").write_text("def twice(x):\n    return 2 * x\n")
    (root / "study" / "plots.py").write_text("def plot():\n    return None\n")
    (root / "runner.py").write_text("def run():\n    return 1\n")
    monkeypatch.setattr(cache, "SRC_DIR", root)
    yield root
    _clear()


def _clear() -> None:
    for f in (cache.module_sources, tasks.notebook_sources):
        f.cache_clear()


def _notebook(path, *cells: tuple[str, str]):
    path.write_text(json.dumps({"cells": [{"cell_type": kind, "source": src, "metadata": {}}
                                          for kind, src in cells]}))
    return path


def _hash(path) -> str:
    _clear()
    return tasks.notebook_hash(path)


def test_only_what_the_notebook_imports_is_in_its_key(library, tmp_path):
    nb = _notebook(tmp_path / "a.ipynb", ("markdown", "# Title"),
                   ("code", "%matplotlib inline\nfrom thesis_lib import study\nstudy.twice(2)"))
    key = _hash(nb)
    assert {p.name for p in tasks.notebook_sources(nb)} == {"__init__.py", "math.py"}
    (library / "runner.py").write_text("def run():\n    return 2\n")
    (library / "study" / "plots.py").write_text("def plot():\n    return 1\n")
    assert _hash(nb) == key  # the runner and a plot nobody imports
    (library / "study" / "math.py").write_text("def twice(x):\n    return x + x + 0\n")
    assert _hash(nb) != key


def test_a_move_keeps_the_key_an_edit_of_the_notebook_does_not(library, tmp_path):
    nb = tmp_path / "a.ipynb"
    key = _hash(_notebook(nb, ("code", "from thesis_lib.study.math import twice\ntwice(2)")))
    (library / "study" / "math.py").rename(library / "study" / "arithmetic.py")
    (library / "study" / "__init__.py").write_text(
        "from thesis_lib.study.arithmetic import twice\n")
    assert _hash(_notebook(nb, ("code", "from thesis_lib.study.arithmetic import twice\n"
                                        "twice(2)"))) == key
    assert _hash(_notebook(nb, ("code", "from thesis_lib.study.arithmetic import twice\n"
                                        "twice(3)"))) != key
    assert _hash(_notebook(nb, ("markdown", "prose"), ("code", "from thesis_lib.study."
                                "arithmetic import twice\ntwice(2)"))) != key


def test_a_docstring_a_notebook_may_show_is_in_its_key(library, tmp_path):
    nb = _notebook(tmp_path / "a.ipynb", ("code", "from thesis_lib.study.math import twice"))
    key = _hash(nb)
    (library / "study" / "math.py").write_text(
        'def twice(x):\n    """Twice x."""\n    return 2 * x\n')
    assert _hash(nb) != key


def test_a_cell_that_does_not_parse_is_keyed_by_its_text(library, tmp_path):
    nb = tmp_path / "a.ipynb"
    key = _hash(_notebook(nb, ("code", "def (")))
    assert tasks.notebook_imports(nb) == ()
    assert _hash(_notebook(nb, ("code", "def ( "))) != key
