"""``show_source``: the library's code rendered in a notebook, whole or between markers."""

from __future__ import annotations

from pathlib import Path

import pytest

from thesis_lib.agents.dueling_dqn import double_dqn_target
from thesis_lib.workbook import show_source
from thesis_lib.workbook.source import source_lines, source_markdown


def _three_steps(x):
    a = x + 1
    b = a * 2
    return b - 3


class _Holder:
    def method(self, y):
        z = y * y
        return z


def test_renders_the_def_line_in_a_python_block():
    md = show_source(_three_steps)
    text = md.data
    assert "def _three_steps(x):" in text
    assert "```python\n" in text and text.rstrip().endswith("```")
    assert "tests/workbook/test_source.py" in text and "_three_steps" in text.splitlines()[0]


def test_a_library_function_names_its_module_and_file():
    text = source_markdown(double_dqn_target)
    assert "def double_dqn_target(" in text
    assert "thesis_lib.agents.dueling_dqn.double_dqn_target" in text
    assert "thesis_lib/agents/dueling_dqn.py" in text


def test_a_method_is_dedented():
    lines, _ = source_lines(_Holder.method)
    assert lines[0].startswith("def method(self, y):")


def test_markers_keep_the_lines_between_them_both_included():
    lines, first = source_lines(_three_steps, start="b = ", end="return")
    assert lines == ["b = a * 2", "return b - 3"]
    whole, whole_first = source_lines(_three_steps)
    assert first == whole_first + 2
    assert source_lines(_three_steps, start="a = ")[0][0] == "a = x + 1"
    assert source_lines(_three_steps, end="a = ")[0] == ["def _three_steps(x):",
                                                        "    a = x + 1"]
    assert "b = a * 2" in source_markdown(_three_steps, start="b = ", end="return")
    assert "def _three_steps" not in source_markdown(_three_steps, start="b = ")


def test_a_module_can_be_sliced_with_its_true_line_numbers():
    from thesis_lib.agents import horizon

    lines, first = source_lines(horizon, start="SET_A: tuple", end="E_MAX = ")
    assert lines[0].startswith("SET_A: tuple") and lines[-1] == "E_MAX = 2.5"
    text = Path(horizon.__file__).read_text().splitlines()
    assert text[first - 1] == lines[0]
    assert source_markdown(horizon).splitlines()[0].startswith("`thesis_lib.agents.horizon`")


def test_a_missing_marker_is_a_clear_error():
    with pytest.raises(ValueError, match=r"start marker 'nowhere' is not in the source of "
                                         r".*_three_steps"):
        show_source(_three_steps, start="nowhere")
    with pytest.raises(ValueError, match=r"end marker 'nowhere' is not in the source"):
        show_source(_three_steps, end="nowhere")
    with pytest.raises(ValueError, match=r"end marker 'a = ' .* after 'b = '"):
        source_lines(_three_steps, start="b = ", end="a = ")  # the end must follow the start


def test_a_claim_or_a_bound_check_shows_its_check_function():
    from functools import partial

    from thesis_lib.statistics.claims import Claim

    bound = partial(partial(_three_steps), 4)
    claim = Claim("four steps", "§0", bound, kind="finding")
    for obj in (bound, claim):
        text = source_markdown(obj)
        assert "def _three_steps(x):" in text
        assert "test_source._three_steps`" in text.splitlines()[0]
        assert source_lines(obj, start="b = ")[0][0] == "b = a * 2"
    assert "def _three_steps(x):" in show_source(claim).data


def test_a_decorated_check_shows_the_function_it_decorates():
    import functools

    @functools.wraps(_three_steps)
    def decorated(*args, **kwargs):  # e.g. the test session's verdict recorder
        return _three_steps(*args, **kwargs)

    text = source_markdown(functools.partial(decorated, 1))
    assert "def _three_steps(x):" in text and "tests/workbook/test_source.py" in text
    assert "decorated" not in text
