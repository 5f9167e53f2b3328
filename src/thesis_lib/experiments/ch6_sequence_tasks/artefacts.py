"""Tables 6.7 and 6.8 (§6.4.3–6.4.7; :mod:`thesis_lib.experiments.artefact`)."""

from __future__ import annotations

from thesis_lib.experiments import ch6_sequence_tasks as study
from thesis_lib.experiments.artefact import THESIS, Artefact
from thesis_lib.foundation.params import Param

_TASKS = ("mnist", "fashion_mnist", "imdb", "ptb", "adding")
_MODELS = ("lstm", "gru", "rau", "transformer", "cglstm")
_VARIANT = Param("cglstm_variant", "str", "published",
                 "CGLSTM form for the classification tasks: 'published' (the author's layer, "
                 "Table 6.1) or 'cell' (causal). Per-step tasks always use 'cell'.",
                 choices=("published", "cell"))

ARTEFACTS = (
    Artefact(
        "table_6_7", "ch6_table_6_7_equal_capacity.ipynb",
        "CGLSTM against an LSTM of equal capacity on row-wise MNIST and Fashion-MNIST",
        "§6.4.4", data=(THESIS + "table_6_7.csv", THESIS + "prose_cglstm_benchmarks.csv"),
        datasets=("mnist", "fashion_mnist"),
        params=(
            Param("datasets", "str_list", ["mnist", "fashion_mnist"],
                  "Which of the two image tasks to run.", choices=("mnist", "fashion_mnist")),
            _VARIANT,
            Param("readings", "str_list", ["cell", "feedback"],
                  "Readings of Eq. 6.8 to compare on the first dataset: 'cell' (the LSTM's "
                  "own state fed back, as the author's code) and 'feedback' (the gated state "
                  "fed back); [] skips the comparison.", choices=("cell", "feedback")),
        ),
        settings=study.TABLE_6_7, experiment="ch6_sequence_tasks",
    ),
    Artefact(
        "table_6_8", "ch6_table_6_8_benchmarks.ipynb",
        "Five models on five sequence tasks: score, time and t-tests against CGLSTM",
        "§6.4.3–6.4.7", data=(THESIS + "table_6_8.csv",),
        datasets=("mnist", "fashion_mnist"),
        params=(
            Param("tasks", "str_list", list(_TASKS), "Which tasks to run.", choices=_TASKS),
            Param("models", "str_list", list(_MODELS), "Which models to compare (CGLSTM is "
                  "the reference of the t-tests).", choices=_MODELS),
            _VARIANT,
        ),
        settings=study.TABLE_6_8, experiment="ch6_sequence_tasks",
    ),
)
