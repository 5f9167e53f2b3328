"""The FallingBall artefacts (§6.3–6.4.2; :mod:`thesis_lib.experiments.artefact`). Those
that train declare their models as training runs (``ch6_falling_ball.runs_of``)."""

from __future__ import annotations

from thesis_lib.experiments import ch6_falling_ball as study
from thesis_lib.experiments.artefact import THESIS, Artefact
from thesis_lib.foundation.params import Param

_FB_MODELS = ("lstm", "gru", "transformer", "cglstm", "cglstm_cell")  # next_state.MODELS
_FB_DATASETS = ("balanced", "unbalanced", "full")
_FB_MODELS_PARAM = Param("models", "str_list", list(_FB_MODELS[:4]),
                         "FallingBall predictors: the Table 6.3 four, and 'cglstm_cell' (the "
                         "causal cell, an extra row).", choices=_FB_MODELS)
_FB_MODELS_ALL = Param("models", "str_list", list(_FB_MODELS),
                       "FallingBall predictors: the Table 6.3 four and 'cglstm_cell' (the "
                       "causal cell, an extra row).", choices=_FB_MODELS)
_FB_DATASETS_PARAM = Param("datasets", "str_list", list(_FB_DATASETS),
                           "Training sets to compare.", choices=_FB_DATASETS)
_BALANCE = Param("balance_by", "str", "bounce",
                 "How the balanced set is balanced: 'bounce' (windows with / without a "
                 "bounce, our reading) or 'velocity_sign' (the thesis' wording).",
                 choices=("bounce", "velocity_sign"))
_STUDY = "ch6_falling_ball"

ARTEFACTS = (
    Artefact(
        "fig_6_2", "ch6_fig_6_2_falling_ball_data.ipynb",
        "FallingBall trajectories from the full and the balanced datasets", "§6.3",
        params=(_BALANCE,),
        settings=study.ONE_SEED, experiment=_STUDY,
    ),
    Artefact(
        "table_6_3", "ch6_table_6_3_prediction_time.ipynb",
        "FallingBall predictors: time per prediction and trainable parameters", "§6.4.1",
        data=(THESIS + "table_6_3.csv",), params=(_FB_MODELS_ALL,),
        settings=study.ONE_SEED, experiment=_STUDY,
    ),
    Artefact(
        "tables_6_4_6_5", "ch6_tables_6_4_6_5_k_step_errors.ipynb",
        "FallingBall k-step prediction errors (MAE, MSE at k = 1, 3, 5, 10)", "§6.4.1",
        data=(THESIS + "table_6_4.csv", THESIS + "table_6_5.csv"),
        params=(_FB_MODELS_ALL, _BALANCE,
                Param("dataset", "str", "balanced", "Which training set the tables use.",
                      choices=_FB_DATASETS)),
        settings=study.SEEDED, experiment=_STUDY,
        runs=study.runs_of("tables_6_4_6_5"),
    ),
    Artefact(
        "figs_6_3_6_8", "ch6_figs_6_3_6_8_visual_comparison.ipynb",
        "FallingBall: current, true and predicted state 10 steps ahead, per model and dataset",
        "§6.4.1", params=(_FB_MODELS_PARAM, _FB_DATASETS_PARAM, _BALANCE),
        settings=study.ONE_SEED, experiment=_STUDY,
        runs=study.runs_of("figs_6_3_6_8"),
    ),
    Artefact(
        "fig_6_9", "ch6_fig_6_9_training_curves.ipynb",
        "FallingBall training and validation losses per model and dataset", "§6.4.1",
        data=(THESIS + "prose_fallingball_long_run.csv",),
        params=(_FB_MODELS_PARAM, _FB_DATASETS_PARAM, _BALANCE),
        settings=study.SEEDED, experiment=_STUDY,
        runs=study.runs_of("fig_6_9"),
    ),
    Artefact(
        "table_6_6", "ch6_table_6_6_long_run.ipynb",
        "FallingBall long run without early stopping: final loss and wall-clock (Table 6.6), "
        "loss curves against epoch and wall-clock (Figs 6.10-6.12)", "§6.4.2",
        data=(THESIS + "table_6_6.csv", THESIS + "prose_fallingball_long_run.csv"),
        params=(_FB_MODELS_PARAM, _BALANCE),
        settings=study.LONG_RUN, experiment=_STUDY,
        runs=study.runs_of("table_6_6"),
    ),
)
