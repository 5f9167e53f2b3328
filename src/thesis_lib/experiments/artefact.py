"""What a study declares for each table or figure of the thesis it makes: an
:class:`Artefact`, in the study's ``artefacts`` module (its ``ARTEFACTS``), collected in the
thesis' order by :mod:`thesis_lib.workbook.registry`.

An artefact names its notebook, its parameters, the data files its cache key covers, its
settings table (values per budget, the object itself) and the function that declares its
training runs (the function itself). Nothing here runs a study: no trainer imports this
module, so editing a declaration keys no training run.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from thesis_lib.foundation.params import BUDGETS, Param, ParameterError, validate
from thesis_lib.foundation.paths import NOTEBOOKS_DIR, REPO_ROOT, not_a_checkout
from thesis_lib.foundation.settings import ExperimentSettings, same_for_all
from thesis_lib.foundation.training_runs import TrainingRun

#: Where the thesis' transcribed tables are, repo-relative (an artefact's ``data`` files).
THESIS = "data/thesis/"
#: Artefacts that only tabulate the library or the thesis: no compute, one "seed".
TABULATION = same_for_all(ExperimentSettings(seeds=1))

#: ``(params, preset, seeds, store) -> list[TrainingRun]``: what an artefact trains.
DeclareRuns = Callable[[dict, Any, list, Path], list[TrainingRun]]


@dataclass(frozen=True)
class Artefact:
    """One table or figure of the thesis, made by one notebook."""

    id: str  # e.g. "table_7_1"; also the output folder's name
    notebook: str  # file name under notebooks/
    title: str
    section: str  # where the thesis discusses it, e.g. "§7.3.2"
    budgets: tuple[str, ...] = BUDGETS
    params: tuple[Param, ...] = ()  # the notebook's own parameters, beside the core ones
    data: tuple[str, ...] = ()  # input files (repo-relative) that the cache key covers
    #: Its settings per budget (a study's table, e.g. ``ch7_comparison.LUNARLANDER``; one
    #: table may serve several artefacts). Not compared: the id tells artefacts apart.
    settings: Mapping[str, Any] = field(default_factory=lambda: TABULATION, compare=False)
    #: The study behind it (``chN_*``, its package under ``thesis_lib.experiments``), or ""
    #: for a tabulation.
    experiment: str = ""
    #: Fetched datasets it reads (thesis_lib.data names). Restricted to the notebook's own
    #: ``tasks`` or ``datasets`` parameter when it has one.
    datasets: tuple[str, ...] = ()
    #: It reads the other artefacts' published results (their ``claims.json``): the runner
    #: runs it after them, in the same batch, and never takes it from the cache.
    reads_results: bool = False
    #: Its declared training runs: a function ``(params, preset, seeds, store) ->
    #: list[TrainingRun]`` (:mod:`thesis_lib.foundation.training_runs`), or None. The runner
    #: trains them before the notebook runs.
    runs: DeclareRuns | None = None
    #: Whether it has settings of its own at ``medium``. Otherwise ``medium`` runs its
    #: ``small`` settings (the same training runs and tables): a study whose question a
    #: bigger run than ``small`` would not change. A test holds this to the settings table.
    own_medium: bool = False

    @property
    def path(self):
        return NOTEBOOKS_DIR / self.notebook

    def training_runs(self, params: dict, store: Path) -> list[TrainingRun]:
        """The runs this notebook trains with validated ``params``, in ``store``."""
        if self.runs is None:
            return []
        settings = self.settings[params["budget"]]
        seeds = params["seeds"] if params.get("seeds") is not None else range(settings.seeds)
        return self.runs(params, settings, list(seeds), Path(store))

    def validate(self, values: dict) -> dict:
        """Validate parameters for this artefact (see
        :func:`thesis_lib.foundation.params.validate`), check that its data files exist and
        that the fetched datasets it reads are in the cache with their pinned checksums
        (:func:`dataset_problem`)."""
        out = validate(values, self.params, where=f"{self.id} ({self.notebook})",
                       allowed_budgets=self.budgets)
        missing = [d for d in self.data if not (REPO_ROOT / d).exists()]
        if missing and (problem := not_a_checkout()):
            raise ParameterError(problem)
        if missing:
            raise ParameterError(
                f"{self.id} needs data files that are missing: {', '.join(missing)}. "
                "Restore them with `git checkout -- data/`."
            )
        wanted = out.get("tasks", out.get("datasets", self.datasets))
        problems = {d: dataset_problem(d) for d in self.datasets if d in wanted}
        unready = [d for d, problem in problems.items() if problem]
        if unready:
            raise ParameterError(
                f"{self.id} needs datasets that are not ready in data/cache: "
                f"{', '.join(unready)}.\n" + "".join(f"  {problems[d]}\n" for d in unready)
                + f"Fetch them with `python -m thesis_lib.data fetch {' '.join(unready)}` "
                "(or `make data`)."
            )
        return out


def dataset_problem(name: str) -> str | None:
    """Why a fetched dataset (``mnist`` or ``fashion_mnist``) cannot be used: its files are
    missing from the cache, or one no longer matches its pinned checksum (both messages name
    the files and the fix); None when it is ready. Cheap when nothing changed: a verified
    file is hashed again only when its size or mtime moved (:mod:`thesis_lib.data.verified`).
    """
    from thesis_lib.data import verified

    return verified.check(name).problem()
