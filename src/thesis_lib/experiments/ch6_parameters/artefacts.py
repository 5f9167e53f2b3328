"""Table 6.1's artefact (:mod:`thesis_lib.experiments.artefact`): it tabulates the seeded
models of this study, with no training and no settings of its own."""

from __future__ import annotations

from thesis_lib.experiments.artefact import THESIS, Artefact

ARTEFACTS = (
    Artefact(
        "table_6_1", "ch6_table_6_1_parameters.ipynb",
        "Trainable parameters of the benchmark models, and which of them can see the future",
        "§6.3", data=(THESIS + "table_6_1.csv", THESIS + "prose_cglstm_overview.csv"),
    ),
)
