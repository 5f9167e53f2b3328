"""Typed settings (thesis_lib.foundation.settings) and every experiment's values per budget."""

from __future__ import annotations

import ast
import dataclasses
import importlib
import typing
from collections.abc import Mapping
from pathlib import Path

import pytest

from thesis_lib.foundation.settings import (
    BUDGETS,
    ExperimentSettings,
    Settings,
    medium_is_small,
    per_budget,
)
from thesis_lib.training import FitSettings
from thesis_lib.workbook.budgets import preset, settings_table
from thesis_lib.workbook.registry import REGISTRY


def _settings_classes(value: Settings, seen: set[type] | None = None) -> set[type]:
    """``value``'s class and the classes of every settings object inside it."""
    seen = set() if seen is None else seen
    seen.add(type(value))
    for v in value.values():
        inner = v.values() if isinstance(v, Mapping) and not isinstance(v, Settings) else [v]
        for x in inner:
            if isinstance(x, Settings) and type(x) not in seen:
                _settings_classes(x, seen)
    return seen


@pytest.mark.parametrize("artefact", [a.id for a in REGISTRY])
def test_every_artefact_has_typed_settings_at_every_budget(artefact):
    table = settings_table(artefact)
    assert set(table) == set(BUDGETS)
    assert len({type(v) for v in table.values()}) == 1
    assert all(isinstance(v, ExperimentSettings) and v.seeds >= 1 for v in table.values())


def _all_classes() -> set[type]:
    out: set[type] = set()
    for a in REGISTRY:
        for v in settings_table(a.id).values():
            out |= _settings_classes(v)
    return out


@pytest.mark.parametrize("cls", sorted(_all_classes(), key=lambda c: c.__name__),
                         ids=lambda c: c.__name__)
def test_every_field_has_a_doc_line(cls):
    docs = cls.docs()
    missing = [f.name for f in dataclasses.fields(cls) if not docs.get(f.name)]
    assert missing == [], f"{cls.__name__}: fields without a doc line: {missing}"


def _experiment_modules() -> list[str]:
    """What holds the settings tables: every study, the tabulations and the shared
    declarations (``TABULATION``)."""
    return sorted({f"experiments.{a.experiment}" for a in REGISTRY if a.experiment}
                  | {"experiments.tabulations", "experiments.artefact"})


@pytest.mark.parametrize("module", _experiment_modules())
def test_no_budget_value_restates_a_default(module):
    """A default lives in its class alone: a settings constructor in a budget table never
    passes a field the value that field already defaults to."""
    mod = importlib.import_module(f"thesis_lib.{module}")
    tree = ast.parse(Path(mod.__file__).read_text())
    restated = []
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)):
            continue
        cls = getattr(mod, node.func.id, None)
        if not (isinstance(cls, type) and issubclass(cls, Settings)):
            continue
        defaults = {f.name: f.default for f in dataclasses.fields(cls)
                    if f.default is not dataclasses.MISSING}
        for kw in node.keywords:
            try:
                value = ast.literal_eval(kw.value)
            except ValueError:
                continue  # computed: not a restated literal
            if kw.arg in defaults and defaults[kw.arg] == value:
                restated.append(f"line {node.lineno}: {cls.__name__}({kw.arg}={value!r})")
    assert restated == []


def test_of_takes_an_instance_a_mapping_or_nothing():
    s = FitSettings(epochs=3)
    assert FitSettings.of(s) is s
    assert FitSettings.of({"epochs": 3}) == s
    assert FitSettings.of(None, epochs=3, lr=0.1).lr == 0.1
    assert FitSettings.of(s, patience=2).patience == 2
    with pytest.raises(TypeError, match="no setting learning_rate; it has batch_size"):
        FitSettings.of({"epochs": 3, "learning_rate": 0.1})


def test_settings_read_like_a_mapping():
    s = FitSettings(epochs=3)
    assert s["epochs"] == 3 and dict(s)["lr"] == 1e-3 and {**s}["batch_size"] == 128
    assert s.get("nope", 7) == 7
    with pytest.raises(KeyError, match="FitSettings has no setting 'nope'"):
        s["nope"]
    assert s.as_dict() == dict(s)


def test_describe_flattens_nested_settings():
    rows = type(preset("fig_6_9", "small")).describe(preset("fig_6_9", "small"))
    names = [r["name"] for r in rows]
    assert "train.epochs" in names and "data.subset" in names and "seeds" in names
    epochs = next(r for r in rows if r["name"] == "train.epochs")
    assert epochs["value"] == "20" and epochs["type"] == "int" and epochs["doc"]


def test_per_budget_needs_every_budget_and_one_class():
    with pytest.raises(ValueError, match="missing"):
        per_budget(smoke=FitSettings(epochs=1), small=FitSettings(epochs=2))
    with pytest.raises(TypeError, match="one Settings class"):
        per_budget(smoke=FitSettings(epochs=1), small=FitSettings(epochs=2),
                   full=ExperimentSettings(seeds=1))


def test_medium_is_small_unless_given():
    small, medium = FitSettings(epochs=2), FitSettings(epochs=5)
    table = per_budget(smoke=FitSettings(epochs=1), small=small, full=FitSettings(epochs=9))
    assert list(table) == list(BUDGETS) == ["smoke", "small", "medium", "full"]
    assert table["medium"] is small and medium_is_small(table)
    table = per_budget(smoke=FitSettings(epochs=1), small=small, medium=medium,
                       full=FitSettings(epochs=9))
    assert table["medium"] is medium and not medium_is_small(table)
    # equal values stated again are not "small's": the registry must say which it is
    assert not medium_is_small(per_budget(smoke=small, small=small, medium=FitSettings(epochs=2),
                                          full=small))
    with pytest.raises(ValueError, match="unknown: \\['huge'\\]"):
        per_budget(smoke=small, small=small, full=small, huge=small)


@pytest.mark.parametrize("artefact", [a.id for a in REGISTRY])
def test_the_registry_says_which_artefacts_have_a_medium_of_their_own(artefact):
    assert REGISTRY.get(artefact).own_medium != medium_is_small(settings_table(artefact))


def test_typed_fields_have_real_types():
    hints = typing.get_type_hints(FitSettings)
    assert hints["epochs"] is int and hints["lr"] is float


@pytest.mark.parametrize("artefact", [a.id for a in REGISTRY])
def test_describe_lists_every_parameter_and_setting(artefact, capsys):
    from thesis_lib.foundation.params import CORE
    from thesis_lib.run import main

    for budget in BUDGETS:
        assert main(["--describe", artefact, "--budget", budget]) == 0
        out = capsys.readouterr().out
        a = REGISTRY.get(artefact)
        for p in (*CORE, *a.params):
            assert f"  {p.name} " in out
        settings = preset(artefact, budget)
        for row in type(settings).describe(settings):
            assert f"  {row['name']} " in out and row["doc"] in out


def test_describe_refuses_an_unknown_artefact(capsys):
    from thesis_lib.run import main

    assert main(["--describe", "table_9_9"]) == 2
    assert "unknown artefact 'table_9_9'" in capsys.readouterr().err
