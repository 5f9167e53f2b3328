"""§3.2.2's artefact: Fig 3.2 (:mod:`thesis_lib.experiments.artefact`)."""

from __future__ import annotations

from thesis_lib.experiments import ch3_gradient_descent as study
from thesis_lib.experiments.artefact import Artefact
from thesis_lib.foundation.params import Param

#: At most this many step sizes: each is a run per seed and a line per seed in the figure;
#: at the full budget (30 seeds of 500 steps) twelve take about two minutes on one core.
MAX_STEP_SIZES = 12
#: Step sizes above this are refused. From 1 on, plain gradient descent's error grows by
#: ``|1 − 2α|`` a step (a diverged run, read as such: ``diverged``, its losses infinite once
#: past 1e12, by the study's design); a larger one only overflows sooner. Adam's step is about
#: its ``lr`` whatever the gradient, so its results stay finite below :data:`MAX_ADAM_LR`.
MAX_STEP_SIZE, MAX_ADAM_LR = 2.0, 10.0


def _step_sizes_problem(v: list[float]) -> str | None:
    if len(v) > MAX_STEP_SIZES:
        return f"at most {MAX_STEP_SIZES} step sizes (each is a run per seed), not {len(v):,}"
    if min(v) <= 0 or len(set(v)) != len(v):
        return "step sizes must be positive and distinct"
    if max(v) > MAX_STEP_SIZE:
        return (f"step sizes must be at most {MAX_STEP_SIZE:g} (from 1 on the run diverges; "
                "a larger step only overflows sooner)")
    return None


def _adam_lr_problem(v: float) -> str | None:
    if v <= 0:
        return "must be positive"
    return None if v <= MAX_ADAM_LR else f"must be at most {MAX_ADAM_LR:g}"


ARTEFACTS = (
    Artefact(
        "fig_3_2", "ch3_fig_3_2_gradient_descent.ipynb",
        "Gradient descent on a one-dimensional loss (and Adam beside it)", "§3.2.2",
        params=(
            Param("learning_rates", "float_list", [0.05, 0.3, 0.9, 1.05],
                  f"Plain gradient-descent step sizes to compare, e.g. [0.05, 0.3]: at most "
                  f"{MAX_STEP_SIZES}, each in (0, {MAX_STEP_SIZE:g}] (from 1 on it diverges).",
                  check=_step_sizes_problem),
            Param("adam_lr", "float", 0.3, "Adam's step size (Eq. 3.8-3.10).",
                  check=_adam_lr_problem),
        ),
        settings=study.SETTINGS, experiment="ch3_gradient_descent",
    ),
)
