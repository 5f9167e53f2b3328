"""§3.2.2's artefact: Fig 3.2 (:mod:`thesis_lib.experiments.artefact`)."""

from __future__ import annotations

from thesis_lib.experiments import ch3_gradient_descent as study
from thesis_lib.experiments.artefact import Artefact
from thesis_lib.foundation.params import Param

ARTEFACTS = (
    Artefact(
        "fig_3_2", "ch3_fig_3_2_gradient_descent.ipynb",
        "Gradient descent on a one-dimensional loss (and Adam beside it)", "§3.2.2",
        params=(
            Param("learning_rates", "float_list", [0.05, 0.3, 0.9, 1.05],
                  "Plain gradient-descent step sizes to compare, e.g. [0.05, 0.3].",
                  check=lambda v: None if min(v) > 0 and len(set(v)) == len(v)
                  else "step sizes must be positive and distinct"),
            Param("adam_lr", "float", 0.3, "Adam's step size (Eq. 3.8-3.10).",
                  check=lambda v: None if v > 0 else "must be positive"),
        ),
        settings=study.SETTINGS, experiment="ch3_gradient_descent",
    ),
)
