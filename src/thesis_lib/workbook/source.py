"""The library's own code, shown in a notebook: a notebook explains an algorithm and then
renders the function that computes it, so the equations and the code sit side by side.

    from thesis_lib.workbook import show_source
    show_source(AdaptiveHorizon.__call__)
    show_source(CGLSTM._gated, start="im = ", end="return")   # only those lines
    show_source(claims[1])   # a claim's check (a findings function, partials unwrapped)
"""

from __future__ import annotations

import functools
import inspect
import textwrap
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from IPython.display import Markdown

_PACKAGE_ROOT = Path(__file__).resolve().parents[2]  # the folder that holds thesis_lib/


def _unwrap(obj: Any) -> Any:
    """What to show for ``obj``: a :class:`~thesis_lib.statistics.claims.Claim`'s check, and
    for a :func:`functools.partial` (a check bound to a notebook's results) the function it
    wraps, and for a decorated function (``functools.wraps``) the one it decorates; anything
    else as it is."""
    from thesis_lib.statistics.claims import Claim

    if isinstance(obj, Claim):
        obj = obj.check
    while isinstance(obj, functools.partial):
        obj = obj.func
    return inspect.unwrap(obj) if callable(obj) else obj


def _name(obj: Any) -> str:
    qualname = getattr(obj, "__qualname__", None) or getattr(obj, "__name__", repr(obj))
    module = getattr(obj, "__module__", None)
    return f"{module}.{qualname}" if module else qualname


def source_lines(obj: Any, *, start: str | None = None, end: str | None = None
                 ) -> tuple[list[str], int]:
    """The dedented source lines of ``obj`` (a function, method, class or module; a claim
    or a :func:`functools.partial` shows the check function it calls) and the file line
    number of the first one.

    ``start``: begin at the first line that contains this substring; ``end``: stop after
    the first line, from there on, that contains it (both lines included). A marker that
    is not found raises ``ValueError`` naming the marker and the object."""
    obj = _unwrap(obj)
    lines, first = inspect.getsourcelines(obj)
    first = max(first, 1)  # a module's source starts at line 1 (inspect says 0)
    lines = textwrap.dedent("".join(lines)).splitlines()
    lo, hi = 0, len(lines)
    if start is not None:
        lo = next((i for i, line in enumerate(lines) if start in line), -1)
        if lo < 0:
            raise ValueError(f"start marker {start!r} is not in the source of {_name(obj)}")
    if end is not None:
        stop = next((i for i in range(lo, len(lines)) if end in lines[i]), -1)
        if stop < 0:
            where = f" after {start!r}" if start is not None else ""
            raise ValueError(f"end marker {end!r} is not in the source of {_name(obj)}{where}")
        hi = stop + 1
    kept = lines[lo:hi]
    return textwrap.dedent("\n".join(kept)).splitlines(), first + lo


def source_markdown(obj: Any, *, start: str | None = None, end: str | None = None) -> str:
    """Markdown text: a caption (the object, its file and lines) and a python code block."""
    obj = _unwrap(obj)
    lines, first = source_lines(obj, start=start, end=end)
    path = Path(inspect.getsourcefile(obj) or "?").resolve()
    if path.is_relative_to(_PACKAGE_ROOT):
        path = path.relative_to(_PACKAGE_ROOT)
    fence = "````" if any("```" in line for line in lines) else "```"
    caption = (f"`{_name(obj)}` — `{path.as_posix()}`, "
               f"lines {first}–{first + len(lines) - 1}")
    return "\n".join([caption, "", f"{fence}python", *lines, fence])


def show_source(obj: Any, *, start: str | None = None, end: str | None = None) -> Markdown:
    """The source of a function, method or class, rendered in a notebook; a claim (or a
    check bound with :func:`functools.partial`) shows its check function (see
    :func:`source_lines` for ``start`` and ``end``)."""
    from IPython.display import Markdown

    return Markdown(source_markdown(obj, start=start, end=end))
