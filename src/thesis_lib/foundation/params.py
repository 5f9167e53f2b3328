"""The parameters every notebook takes, and their validation.

Papermill injects parameters as plain assignments and accepts *any* name with only a
warning, so a typo (``seed=3`` for ``seeds=[3]``) would silently run the defaults. Both the
batch runner and the notebook itself therefore check every value against a declared
:class:`Param` before any compute, and report all problems at once with the fix.

Every notebook shares the :data:`CORE` parameters (``budget``, ``seeds``, ``device``) and
declares its own extra ones in its artefact's entry (a study's ``artefacts`` module).
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from thesis_lib.foundation.settings import BUDGETS

DEVICE_PATTERN = re.compile(r"^(auto|cpu|cuda(:\d+)?|mps)$")
#: Seeds stay below this: the library derives per-episode and per-epoch seeds as
#: ``1000 * seed + i`` (and ``seed + step`` on resume), which NumPy's legacy seeding (SB3's
#: ``set_random_seed``) needs below 2**32.
SEED_LIMIT = 2**22
#: A value shown in an error message is cut to this many characters.
SHOWN_CHARS = 120


class ParameterError(ValueError):
    """Raised, before any compute, when a notebook's parameters are invalid."""


@dataclass(frozen=True)
class Param:
    """One declared parameter.

    ``kind`` is one of ``"str"``, ``"int"``, ``"float"``, ``"bool"``, ``"seeds"``,
    ``"int_list"``, ``"float_list"``, ``"str_list"``. ``choices`` restricts ``str`` values
    (or each item of ``str_list``); ``check`` returns an error message or ``None``.
    """

    name: str
    kind: str
    default: Any
    help: str
    choices: tuple[str, ...] | None = None
    optional: bool = False  # None is allowed (meaning "the budget's default")
    check: Callable[[Any], str | None] | None = None

    def problem(self, value: Any) -> str | None:
        """Return a message describing what is wrong with ``value``, or ``None``."""
        if value is None:
            return None if self.optional else f"`{self.name}` must not be None"
        msg = _kind_problem(self.kind, value)
        if msg is None and self.choices is not None:
            items = value if isinstance(value, list) else [value]
            bad = [v for v in items if v not in self.choices]
            if bad:
                msg = f"{bad[0]!r} is not a valid choice; valid: {', '.join(self.choices)}"
        if msg is None and self.check is not None:
            msg = self.check(value)
        return None if msg is None else f"`{self.name}`: {msg} (got {shown(value)}). {self.help}"


def shown(value: Any, limit: int = SHOWN_CHARS) -> str:
    """``repr(value)`` cut to ``limit`` characters: an error message stays short whatever
    was passed."""
    text = repr(value)
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text):,} characters)"


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_finite_number(v: Any) -> bool:
    return (_is_int(v) or isinstance(v, float)) and math.isfinite(v)


def _kind_problem(kind: str, v: Any) -> str | None:
    if kind == "str":
        return None if isinstance(v, str) else f"expected a string, not {type(v).__name__}"
    if kind == "bool":
        return None if isinstance(v, bool) else f"expected True or False, not {type(v).__name__}"
    if kind == "int":
        return None if _is_int(v) else f"expected an integer, not {type(v).__name__}"
    if kind == "float":
        if not (_is_int(v) or isinstance(v, float)):
            return f"expected a number, not {type(v).__name__}"
        return None if math.isfinite(v) else "expected a finite number"
    if kind in ("seeds", "int_list", "float_list", "str_list"):
        if not isinstance(v, list | tuple):
            return f"expected a list, not {type(v).__name__}"
        if not v:
            return "expected a non-empty list"
        item_ok = {
            "seeds": _is_int,
            "int_list": _is_int,
            "float_list": lambda x: _is_int(x) or isinstance(x, float),
            "str_list": lambda x: isinstance(x, str),
        }[kind]
        bad = [x for x in v if not item_ok(x)]
        if bad:
            return f"list item {shown(bad[0])} has the wrong type"
        if kind == "float_list" and not all(map(_is_finite_number, v)):
            return "every item must be a finite number"
        if kind == "seeds":
            if any(s < 0 for s in v):
                return "seeds must be non-negative integers"
            if any(s >= SEED_LIMIT for s in v):
                return (f"seeds must be below {SEED_LIMIT:,} (the library derives seeds "
                        "1000 * seed + i from them, which NumPy needs below 2**32)")
            if len(set(v)) != len(v):
                return "seeds must not repeat"
        return None
    raise ValueError(f"unknown parameter kind {kind!r}")


def _check_device(v: str) -> str | None:
    return None if DEVICE_PATTERN.match(v) else "use 'auto', 'cpu', 'cuda', 'cuda:N' or 'mps'"


def device_problem(device: str) -> str | None:
    """What stops torch from using ``device`` on this machine, or ``None`` (``auto`` and
    ``cpu`` always work). Imports torch only for an accelerator."""
    if device in ("auto", "cpu") or not DEVICE_PATTERN.match(device):
        return None
    import torch

    if device == "mps":
        ok = torch.backends.mps.is_available()
        return None if ok else "device 'mps' but torch sees no Apple GPU here; use 'cpu' or 'auto'"
    count = torch.cuda.device_count() if torch.cuda.is_available() else 0
    index = int(device.partition(":")[2] or 0)
    if index < count:
        return None
    seen = f"{count} CUDA device(s)" if count else "no CUDA device"
    return f"device {device!r} but torch sees {seen} here; use 'cpu' or 'auto'"


CORE: tuple[Param, ...] = (
    Param("budget", "str", "smoke", "One of smoke (CI), small (a laptop), medium (chapter 7 "
          "where the agents have learned; the others run small there), full (the thesis).",
          choices=BUDGETS),
    Param("seeds", "seeds", None, "A list such as [0, 1, 2]; None takes the budget's seeds.",
          optional=True),
    Param("device", "str", "auto", "Where torch runs: 'auto' picks CUDA when present.",
          check=_check_device),
)
CORE_NAMES = tuple(p.name for p in CORE)


def validate(
    values: Mapping[str, Any],
    extra: Iterable[Param] = (),
    *,
    where: str = "this notebook",
    allowed_budgets: Iterable[str] = BUDGETS,
) -> dict[str, Any]:
    """Check ``values`` against the core and ``extra`` parameters.

    Missing names take their defaults. Returns the complete, validated mapping, or raises
    :class:`ParameterError` listing every problem with how to fix it.
    """
    spec = {p.name: p for p in (*CORE, *extra)}
    problems: list[str] = []
    for name in values:
        if name not in spec:
            hint = difflib.get_close_matches(name, spec, n=1)
            did_you_mean = f" Did you mean `{hint[0]}`?" if hint else ""
            problems.append(
                f"unknown parameter `{name}`.{did_you_mean} Valid: {', '.join(spec)}."
            )
    out: dict[str, Any] = {}
    for name, p in spec.items():
        value = values.get(name, p.default)
        if isinstance(value, tuple):
            value = list(value)
        msg = p.problem(value)
        if msg:
            problems.append(msg)
        out[name] = value
    allowed = tuple(allowed_budgets)
    if not problems and out["budget"] not in allowed:
        problems.append(
            f"`budget`: {where} has no {out['budget']!r} budget; it supports {', '.join(allowed)}."
        )
    if problems:
        lines = "\n  - ".join(problems)
        raise ParameterError(f"invalid parameters for {where}:\n  - {lines}")
    return out
