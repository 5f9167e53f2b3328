"""Every experiment's settings at each budget, found through the registry.

- ``smoke``: the whole workbook in minutes on 2 CPU cores (CI). Numbers are *not* comparable
  with the thesis and every table says so.
- ``small``: a laptop in tens of minutes per notebook; trends become visible.
- ``full``: the thesis' own settings (episodes, steps, seeds) where they can be run; GPU
  sized.

Each study (``thesis_lib.experiments.chN_*``) states its settings as a frozen dataclass with
a doc line per field and its values per budget in one table; each artefact's registry entry
holds that table (:attr:`~thesis_lib.experiments.artefact.Artefact.settings`). A notebook
reads its settings as ``run.preset`` (``run.preset.steps``), the Table 6.2 notebook tabulates the
``full`` ones, and ``python -m thesis_lib.run --describe ARTEFACT`` prints them.
"""

from __future__ import annotations

from collections.abc import Mapping

from thesis_lib.foundation.settings import ExperimentSettings


def settings_table(artefact_id: str) -> Mapping[str, ExperimentSettings]:
    """The per-budget settings of an artefact (its registry entry's table)."""
    from thesis_lib.workbook.registry import REGISTRY

    return REGISTRY.get(artefact_id).settings


def preset(artefact_id: str, budget: str) -> ExperimentSettings:
    """The settings of ``artefact_id`` at ``budget``; a clear error names what exists."""
    table = settings_table(artefact_id)
    if budget not in table:
        raise KeyError(f"{artefact_id!r} has no {budget!r} budget; it has {', '.join(table)}")
    return table[budget]


def default_seeds(artefact_id: str, budget: str) -> list[int]:
    """Seeds ``0 .. n-1`` where ``n`` is the settings' seed count."""
    return list(range(preset(artefact_id, budget).seeds))
