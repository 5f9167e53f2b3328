"""Epochs to convergence of chapter 6's next-state predictors: what sizes their ``medium``
budget (issue 35, part 1).

``benchmarks/epochs_to_convergence.py`` trains every predictor that the seeded FallingBall
study (Tables 6.4/6.5, Fig 6.9: ``ch6_falling_ball.SEEDED``) and the SocNavGym study
(Table 6.9: ``ch6_socnav_prediction.SETTINGS``) train, at a budget's data sizes, with a
high epoch cap and ``full``'s early-stopping patience, and writes one row per run to
:data:`EPOCHS_FILE`. :func:`medium_epochs` turns those rows into the epochs a study's
``medium`` needs: enough for every measured run to reach its best epoch *and* for early
stopping to fire after it, so the notebooks' convergence gate
(:func:`thesis_lib.training.stopped_improving`) is met by construction.

No study imports this module: a measurement read here keys no training run until a
study's settings take its number.
"""

from __future__ import annotations

import pandas as pd

from thesis_lib.foundation.paths import DATA_DIR

#: One row per measured training run, written by ``benchmarks/epochs_to_convergence.py``.
EPOCHS_FILE = DATA_DIR / "measured" / "epochs_to_convergence.csv"
#: What identifies one measured run (a second measurement of it replaces the first).
RUN_KEY = ("study", "dataset", "model", "k", "seed", "budget", "data_budget", "max_epochs",
           "patience")
COLUMNS = (*RUN_KEY, "artefacts", "train_windows", "epochs_run", "best_epoch",
           "best_val_loss", "best_val_mae", "stopped_early", "stopped_improving", "cpu_s",
           "cpu_s_per_epoch", "train_wall_s", "commit", "machine", "cpu", "cores", "measured")
#: The studies measured, by their package names under ``thesis_lib.experiments``.
STUDIES = ("ch6_falling_ball", "ch6_socnav_prediction")


def epochs_needed(best_epoch: int, patience: int) -> int:
    """Epochs a run whose best validation epoch is ``best_epoch`` (0-based, as
    :class:`~thesis_lib.training.History` counts) needs for early stopping with ``patience``
    to end it: its best epoch, then ``patience`` epochs without a better one."""
    if best_epoch < 0 or patience < 1:
        raise ValueError(f"need best_epoch >= 0 and patience >= 1, not {best_epoch}, "
                         f"{patience}")
    return best_epoch + 1 + patience


def _as_bool(column: pd.Series) -> pd.Series:
    """A CSV's ``True``/``False`` column as booleans (strings and booleans alike)."""
    return column.map(lambda v: str(v).strip().lower() in ("true", "1", "1.0"))


def medium_epochs(measured: pd.DataFrame, *, data_budget: str = "small",
                  patience: int = 10) -> dict[str, int | None]:
    """Per study of ``measured`` (rows of :data:`EPOCHS_FILE`): the epochs its ``medium``
    needs at ``data_budget``'s data sizes, with early stopping at ``patience``: the largest
    :func:`epochs_needed` over its runs (every model, dataset, ``k`` and seed measured).

    ``None`` for a study where a run hit its epoch cap before early stopping ended it
    (``stopped_early`` false): that run may still improve, so the cap says nothing about
    when it converges; measure it again with a higher ``max_epochs``. Only rows measured at
    ``data_budget`` with ``patience`` count; a study with none is left out."""
    rows = measured[(measured["data_budget"] == data_budget)
                    & (measured["patience"] == patience)]
    out: dict[str, int | None] = {}
    for study, g in rows.groupby("study", sort=True):
        if not _as_bool(g["stopped_early"]).all():
            out[str(study)] = None
            continue
        out[str(study)] = max(epochs_needed(int(b), patience) for b in g["best_epoch"])
    return out


def unconverged(measured: pd.DataFrame, study: str, *, data_budget: str = "small",
                patience: int = 10) -> pd.DataFrame:
    """The runs of ``study`` that :func:`medium_epochs` cannot size from: those that hit
    their epoch cap before early stopping ended them."""
    rows = measured[(measured["study"] == study) & (measured["data_budget"] == data_budget)
                    & (measured["patience"] == patience)]
    return rows[~_as_bool(rows["stopped_early"])]
