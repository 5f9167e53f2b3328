"""Budget presets: how much compute each experiment spends at ``smoke``, ``small``, ``full``.

- ``smoke``: the whole workbook in minutes on 2 CPU cores (CI). Numbers are *not* comparable
  with the thesis and every table says so.
- ``small``: a laptop in tens of minutes per notebook; trends become visible.
- ``full``: the thesis' own settings (episodes, steps, seeds); GPU-sized.

Notebooks read their settings here (``run.preset.steps``) so they stay short, and so that
Table 6.2-style tables of hyper-parameters can be generated from the ``full`` presets.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from thesis_lib.params import BUDGETS


@dataclass(frozen=True)
class Preset:
    """The settings of one experiment at one budget. ``seeds`` is the default seed count."""

    seeds: int
    settings: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "settings", MappingProxyType(dict(self.settings)))

    def __getattr__(self, name: str) -> Any:
        try:
            return self.settings[name]
        except KeyError:
            raise AttributeError(f"preset has no setting {name!r}") from None

    def __getitem__(self, name: str) -> Any:
        return self.settings[name]


def _same_for_all(preset: Preset) -> dict[str, Preset]:
    return {b: preset for b in BUDGETS}


#: Experiments that only tabulate the library or the thesis: no compute, one "seed".
TABULATION = _same_for_all(Preset(seeds=1))

PRESETS: dict[str, dict[str, Preset]] = {
    "table_4_1": TABULATION,
    "table_7_1": TABULATION,
    "table_7_2": TABULATION,
    "eq_7_6": TABULATION,
    # Figure 3.2: (stochastic) gradient descent on a one-dimensional loss.
    "fig_3_2": {
        "smoke": Preset(seeds=3, settings={"steps": 60, "grad_noise": 0.2}),
        "small": Preset(seeds=10, settings={"steps": 200, "grad_noise": 0.2}),
        "full": Preset(seeds=30, settings={"steps": 500, "grad_noise": 0.2}),
    },
}


def preset(experiment: str, budget: str) -> Preset:
    """The preset of ``experiment`` at ``budget``; a clear error names what exists."""
    if experiment not in PRESETS:
        raise KeyError(
            f"no budget presets for experiment {experiment!r}; known: {', '.join(PRESETS)}"
        )
    per_budget = PRESETS[experiment]
    if budget not in per_budget:
        raise KeyError(
            f"experiment {experiment!r} has no {budget!r} budget; it has {', '.join(per_budget)}"
        )
    return per_budget[budget]


def default_seeds(experiment: str, budget: str) -> list[int]:
    """Seeds ``0 .. n-1`` where ``n`` is the preset's seed count."""
    return list(range(preset(experiment, budget).seeds))
