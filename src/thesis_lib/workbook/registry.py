"""The registry: every thesis artefact the workbook regenerates, and the notebook behind it.

This is the index the batch runner, the tests and the report are built from. Each study
declares its artefacts in its own ``artefacts`` module (``ARTEFACTS``, and ``WATCHERS``: how
its runs are flown); this module collects them in the thesis' order (:data:`ORDER`).
Adding a notebook = write it (copy the skeleton of an existing one), put its code and its
settings (a dataclass and its values per budget) in a study package under
:mod:`thesis_lib.experiments`, declare an :class:`~thesis_lib.experiments.artefact.Artefact`
in the study's ``artefacts`` module and add its id to :data:`ORDER`. The test suite then
executes it at the smoke budget and checks its ``parameters`` cell against ``params``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from types import ModuleType

from thesis_lib.experiments.artefact import Artefact
from thesis_lib.experiments.ch2_sac_frames import artefacts as ch2_sac_frames
from thesis_lib.experiments.ch2_timestep_window import artefacts as ch2_timestep_window
from thesis_lib.experiments.ch3_gradient_descent import artefacts as ch3_gradient_descent
from thesis_lib.experiments.ch5_world_model_agents import artefacts as ch5_world_model_agents
from thesis_lib.experiments.ch6_falling_ball import artefacts as ch6_falling_ball
from thesis_lib.experiments.ch6_parameters import artefacts as ch6_parameters
from thesis_lib.experiments.ch6_sequence_tasks import artefacts as ch6_sequence_tasks
from thesis_lib.experiments.ch6_socnav_prediction import artefacts as ch6_socnav_prediction
from thesis_lib.experiments.ch7_adaptive_horizon import artefacts as ch7_adaptive_horizon
from thesis_lib.experiments.ch7_comparison import artefacts as ch7_comparison
from thesis_lib.experiments.ch7_dreamer_cell import artefacts as ch7_dreamer_cell
from thesis_lib.experiments.ch7_window_study import artefacts as ch7_window_study
from thesis_lib.experiments.tabulations import artefacts as tabulations
from thesis_lib.experiments.watching import Watchable
from thesis_lib.foundation.params import ParameterError
from thesis_lib.foundation.training_runs import TrainingRun


@dataclass(frozen=True)
class Registry:
    artefacts: tuple[Artefact, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        ids = [a.id for a in self.artefacts]
        if len(ids) != len(set(ids)):
            raise ValueError(f"duplicate artefact ids in the registry: {ids}")

    def __iter__(self):
        return iter(self.artefacts)

    def __len__(self) -> int:
        return len(self.artefacts)

    def ids(self) -> list[str]:
        return [a.id for a in self.artefacts]

    def get(self, artefact_id: str) -> Artefact:
        for a in self.artefacts:
            if a.id == artefact_id:
                return a
        raise ParameterError(
            f"unknown artefact {artefact_id!r}; registered: {', '.join(self.ids())}. "
            "List them with `python -m thesis_lib.run --list`."
        )

    def select(self, only: list[str] | None = None, budget: str | None = None) -> list[Artefact]:
        """The artefacts named in ``only`` (all when empty) that support ``budget``."""
        chosen = [self.get(i) for i in only] if only else list(self.artefacts)
        return [a for a in chosen if budget is None or budget in a.budgets]

    def batch(self, budget: str, only: list[str] | None = None) -> list[Artefact]:
        """What a batch at ``budget`` runs: the artefacts named in ``only``; without it all,
        except at ``medium``, where only those with settings of their own there
        (:attr:`Artefact.own_medium`) and the pages that read results run (the others'
        ``medium`` is their ``small``)."""
        chosen = self.select(only)
        if budget == "medium" and not only:
            chosen = [a for a in chosen if a.own_medium or a.reads_results]
        return chosen


#: Every study's ``artefacts`` module.
STUDIES: tuple[ModuleType, ...] = (
    tabulations, ch2_sac_frames, ch2_timestep_window, ch3_gradient_descent,
    ch5_world_model_agents, ch6_parameters, ch6_sequence_tasks, ch6_falling_ball,
    ch6_socnav_prediction, ch7_window_study, ch7_adaptive_horizon, ch7_comparison,
    ch7_dreamer_cell,
)
#: The order of the index, of ``--list`` and of a batch: the headline page, then the thesis'
#: chapters (the tabulations of chapter 7 last).
ORDER: tuple[str, ...] = (
    "headline_claims", "fig_3_2", "figs_2_1_7_10", "fig_2_3", "sec_2_5_1", "sec_2_6",
    "table_4_1", "sec_5_3", "fig_5_5", "figs_5_6_5_7", "table_6_1", "table_6_2", "table_6_7",
    "table_6_8", "fig_6_2", "table_6_3", "tables_6_4_6_5", "figs_6_3_6_8", "fig_6_9",
    "table_6_6", "table_6_9", "figs_7_5_7_6", "figs_7_7_7_8", "tables_7_3_7_4",
    "tables_7_5_7_6", "sec_7_3_4", "table_7_1", "table_7_2", "full_settings", "eq_7_6",
)


def collect(studies: Iterable[ModuleType], order: Iterable[str]) -> tuple[Artefact, ...]:
    """The ``ARTEFACTS`` of ``studies``, in ``order``; an artefact missing from it, or an id
    in it that no study declares, is an error."""
    found = [a for s in studies for a in s.ARTEFACTS]
    by_id = {a.id: a for a in found}
    order = list(order)
    if len(by_id) != len(found) or sorted(by_id) != sorted(order):
        raise ValueError(f"the studies declare {sorted(a.id for a in found)}, "
                         f"the registry's order names {sorted(order)}")
    return tuple(by_id[i] for i in order)


def watchers(studies: Iterable[ModuleType]
             ) -> Mapping[Callable, Callable[[TrainingRun], Watchable]]:
    """What trains a run -> how it is flown, from the studies' ``WATCHERS``; a trainer two
    studies claim is an error."""
    out: dict[Callable, Callable[[TrainingRun], Watchable]] = {}
    for s in studies:
        for fn, watch in getattr(s, "WATCHERS", {}).items():
            if out.setdefault(fn, watch) is not watch:
                raise ValueError(f"two studies say how to fly runs of {fn.__qualname__}")
    return out


REGISTRY = Registry(collect(STUDIES, ORDER))
WATCHERS = watchers(STUDIES)


def _budgets_shown(a: Artefact) -> str:
    return ", ".join(b if b != "medium" or a.own_medium else "medium (= small)"
                     for b in a.budgets)


def markdown_index(registry: Registry = REGISTRY, root: str = "../") -> str:
    """The registry as the Markdown table ``docs/artefacts.md`` shows (kept equal by a test);
    its links start from ``root``, the repository root seen from that page."""
    rows = ["| artefact | thesis | what it shows | budgets | notebook | experiment |",
            "| --- | --- | --- | --- | --- | --- |"]
    rows += [f"| `{a.id}` | {a.section} | {a.title} | {_budgets_shown(a)} | "
             f"[{a.notebook}]({root}notebooks/{a.notebook}) | "
             + (f"[`{a.experiment}`]({root}src/thesis_lib/experiments/{a.experiment}/)"
                if a.experiment else "(tabulation)") + " |" for a in registry]
    return "\n".join(rows)
