"""Typed settings: each experiment's knobs as one frozen dataclass, one doc line a field.

Modelled on CleanRL's ``Args``: the class lists every setting with its type, its default
(the one place that default lives) and, on the line below, a one-line docstring::

    @dataclass(frozen=True)
    class FitSettings(Settings):
        epochs: int = 20
        \"\"\"passes over the training windows\"\"\"
        lr: float = 1e-3
        \"\"\"Adam's learning rate\"\"\"

An experiment states its values at each budget once, with :func:`per_budget`. A settings
object reads like a mapping too (``s["lr"]``, ``{**s}``), so it can be handed to code that
takes keyword arguments; :meth:`Settings.describe` lists the fields with their docs (what
``python -m thesis_lib.run --describe`` prints).
"""

from __future__ import annotations

import ast
import dataclasses
import functools
import inspect
import re
import textwrap
import typing
from collections.abc import Iterator, Mapping
from typing import Any, TypeVar

#: The budgets, from the cheapest: every experiment gives its settings at each of them.
BUDGETS: tuple[str, ...] = ("smoke", "small", "medium", "full")
#: The budgets an experiment must state; one that leaves ``medium`` out runs it as ``small``.
REQUIRED_BUDGETS: tuple[str, ...] = ("smoke", "small", "full")

S = TypeVar("S", bound="Settings")


@dataclasses.dataclass(frozen=True)
class Settings(Mapping[str, Any]):
    """Base of every settings class: a frozen dataclass that reads like a mapping."""

    def __getitem__(self, name: str) -> Any:
        if name not in self.keys():
            raise KeyError(f"{type(self).__name__} has no setting {name!r}; it has "
                           f"{', '.join(self.keys())}")
        return getattr(self, name)

    def __iter__(self) -> Iterator[str]:
        return iter(self.keys())

    def __len__(self) -> int:
        return len(self.keys())

    def keys(self) -> tuple[str, ...]:  # type: ignore[override]
        return tuple(f.name for f in dataclasses.fields(self))

    @classmethod
    def of(cls: type[S], value: Mapping[str, Any] | None = None, **changes: Any) -> S:
        """``value`` as this class: an instance (or a subclass's) as it is, a mapping of some
        fields (the others keep their defaults), or ``None`` for all defaults; then
        ``changes``. An unknown name is an error that lists the known ones."""
        if isinstance(value, cls):
            return value.replace(**changes) if changes else value
        if value is not None and not isinstance(value, Mapping):
            raise TypeError(f"{cls.__name__}.of takes a mapping, not {type(value).__name__}")
        given = {**dict(value or {}), **changes}
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(given) - names)
        if unknown:
            raise TypeError(f"{cls.__name__} has no setting {', '.join(unknown)}; it has "
                            f"{', '.join(sorted(names))}")
        return cls(**given)

    def replace(self: S, **changes: Any) -> S:
        """A copy with ``changes`` (unknown names are an error)."""
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        """Plain values (nested settings as dicts, tuples as lists): JSON- and key-ready."""
        return {k: _plain(getattr(self, k)) for k in self.keys()}

    @classmethod
    def docs(cls) -> dict[str, str]:
        """Each field's one-line doc (its attribute docstring), inherited ones included."""
        out: dict[str, str] = {}
        for klass in reversed(cls.__mro__):
            if dataclasses.is_dataclass(klass) and klass is not Settings:
                out.update(_attribute_docs(klass))
        return out

    @classmethod
    def describe(cls, values: Settings | None = None, prefix: str = "") -> list[dict[str, str]]:
        """One row per field (nested settings flattened as ``outer.inner``): name, type,
        value (``values``' or the default) and doc."""
        docs, hints = cls.docs(), typing.get_type_hints(cls)
        rows = []
        for f in dataclasses.fields(cls):
            value = getattr(values, f.name) if values is not None else _default(f)
            if isinstance(value, Settings):
                rows.append({"name": prefix + f.name, "type": type(value).__name__,
                             "value": "", "doc": docs.get(f.name, "")})
                rows += type(value).describe(value, prefix=f"{prefix}{f.name}.")
                continue
            if isinstance(value, Mapping) and value and all(
                    isinstance(v, Settings) for v in value.values()):
                rows.append({"name": prefix + f.name, "type": _type_name(hints.get(f.name)),
                             "value": "", "doc": docs.get(f.name, "")})
                for key, v in value.items():
                    rows += type(v).describe(v, prefix=f"{prefix}{f.name}.{key}.")
                continue
            rows.append({"name": prefix + f.name, "type": _type_name(hints.get(f.name)),
                         "value": repr(_plain(value)), "doc": docs.get(f.name, "")})
        return rows


def _plain(value: Any) -> Any:
    if isinstance(value, Settings):
        return value.as_dict()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    return value


def _default(f: dataclasses.Field) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return "(required)"


def _type_name(hint: Any) -> str:
    if hint is None:
        return ""
    name = hint.__name__ if isinstance(hint, type) else str(hint)
    return re.sub(r"\b(?:\w+\.)+(\w+)", r"\1", name)  # module paths dropped


@functools.cache
def _attribute_docs(cls: type) -> dict[str, str]:
    """``{field: doc}`` from the string literal that follows each annotated field."""
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    except (OSError, TypeError):
        return {}
    body = tree.body[0].body if tree.body and isinstance(tree.body[0], ast.ClassDef) else []
    docs = {}
    for node, nxt in zip(body, body[1:], strict=False):
        if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant)
                and isinstance(nxt.value.value, str)):
            docs[node.target.id] = " ".join(nxt.value.value.split())
    return docs


def per_budget(**values: S) -> Mapping[str, S]:
    """An experiment's settings at every budget: ``per_budget(smoke=..., small=...,
    full=...)``, all of one class. ``medium=`` is optional: left out, ``medium`` is the very
    ``small`` object (:func:`medium_is_small` tells), for the experiments whose question a
    bigger run than ``small`` does not change."""
    missing = [b for b in REQUIRED_BUDGETS if b not in values]
    unknown = [b for b in values if b not in BUDGETS]
    if missing or unknown:
        raise ValueError(f"per_budget needs the budgets {', '.join(REQUIRED_BUDGETS)} and "
                         f"may take medium (missing: {missing or 'none'}, unknown: "
                         f"{unknown or 'none'})")
    classes = {type(v) for v in values.values()}
    if len(classes) != 1 or not issubclass(classes.pop(), Settings):
        raise TypeError("per_budget takes one Settings class for every budget")
    values.setdefault("medium", values["small"])
    return {b: values[b] for b in BUDGETS}


def medium_is_small(table: Mapping[str, Settings]) -> bool:
    """Whether an experiment's ``medium`` settings are its ``small`` ones (the same object:
    :func:`per_budget` without ``medium=``, or :func:`same_for_all`)."""
    return table["medium"] is table["small"]


def same_for_all(value: S) -> Mapping[str, S]:
    """The same settings at every budget (a computation that has no size)."""
    return {b: value for b in BUDGETS}


@dataclasses.dataclass(frozen=True, kw_only=True)
class ExperimentSettings(Settings):
    """The settings of one experiment at one budget (what a notebook reads as
    ``run.preset``): at least how many seeds it takes by default."""

    seeds: int
    """seeds a run takes by default (0 .. n-1); the notebook's ``seeds`` parameter overrides it"""
