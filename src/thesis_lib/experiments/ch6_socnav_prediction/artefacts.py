"""Table 6.9 and Fig 6.14 (§6.4.8–6.4.9; :mod:`thesis_lib.experiments.artefact`)."""

from __future__ import annotations

from thesis_lib.experiments import ch6_socnav_prediction as study
from thesis_lib.experiments.artefact import THESIS, Artefact
from thesis_lib.foundation.params import Param

ARTEFACTS = (
    Artefact(
        "table_6_9", "ch6_table_6_9_socnav_prediction.ipynb",
        "SocNavGym next-state prediction: MAE at k = 1, 3, 5, 10 and time per prediction "
        "(Table 6.9), and the overlay of Fig 6.14", "§6.4.8–6.4.9",
        data=(THESIS + "table_6_9.csv", THESIS + "prose_socnavgym_prediction.csv"),
        params=(Param("models", "str_list", ["lstm", "gru", "transformer", "cglstm",
                                             "cglstm_cell"],
                      "SocNavGym predictors: the Table 6.9 four and 'cglstm_cell' (the causal "
                      "cell, an extra row).",
                      choices=("lstm", "gru", "transformer", "cglstm", "cglstm_cell")),),
        settings=study.SETTINGS, experiment="ch6_socnav_prediction",
        runs=study.table_6_9_runs,
    ),
)
