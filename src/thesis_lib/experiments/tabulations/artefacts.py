"""The artefacts without an experiment: the headline-claims page, the scripted and rendered
chapter-2 figures, the thesis' tables of algorithms, settings and models, and Eq. 7.6
checked on the thesis' own numbers (:mod:`thesis_lib.experiments.artefact`)."""

from __future__ import annotations

from thesis_lib.experiments import tabulations
from thesis_lib.experiments.artefact import THESIS, Artefact
from thesis_lib.foundation.params import Param

#: Table 7.1's notebook scans the entropies ``np.arange(-0.5, 3.0, resolution)``: at most
#: this many (1e-9 would be 3.5e9 of them, 28 GB for the grid alone); a second's work.
SCANNED_ENTROPIES = 1_000_000
MIN_RESOLUTION = 3.5 / SCANNED_ENTROPIES

HEADLINE_CLAIMS = Artefact(
    "headline_claims", "headline_claims.ipynb",
    "The thesis' headline claims (abstract, §1.2, chapter 8) and the verdicts that test "
    "them", "abstract, §1.2, §8",
    data=(THESIS + "prose_headline_claims.csv", THESIS + "prose_horizon_motivation.csv"),
    reads_results=True,
)
FIGS_2_1_7_10 = Artefact(
    "figs_2_1_7_10", "ch2_figs_2_1_7_10_socnav_snapshots.ipynb",
    "The two social-navigation worlds, rendered, and what the robot observes",
    "§2.4, §7.4.2",
)
FIG_2_3 = Artefact(
    "fig_2_3", "ch2_fig_2_3_joystick_reward.ipynb",
    "The reward along a scripted drive to the goal, for each reward function", "§2.5",
    settings=tabulations.SCRIPTED_DRIVES,
)
TABLE_4_1 = Artefact(
    "table_4_1", "ch4_table_4_1_algorithms.ipynb",
    "The RL algorithms of the thesis: model type and policy type", "§4.6",
    data=(THESIS + "table_4_1.csv",),
)
TABLE_6_2 = Artefact(
    "table_6_2", "ch6_table_6_2_hyperparameters.ipynb",
    "Training settings per benchmark task, from the full-budget presets", "§6.3",
    data=(THESIS + "table_6_2.csv",),
)
TABLE_7_1 = Artefact(
    "table_7_1", "ch7_table_7_1_entropy_horizon.ipynb",
    "Entropy ranges mapped to prediction horizons", "§7.3.2",
    data=(THESIS + "table_7_1.csv",),
    params=(
        Param("resolution", "float", 0.001,
              "Grid step used to scan entropies and recover the ranges.",
              check=lambda v: None if MIN_RESOLUTION <= v <= 0.05 else
              f"must be in [{MIN_RESOLUTION:g}, 0.05]: a finer step scans more than "
              f"{SCANNED_ENTROPIES:,} entropies (memory and time grow with them)"),
    ),
)
TABLE_7_2 = Artefact(
    "table_7_2", "ch7_table_7_2_compared_models.ipynb",
    "The models compared in chapter 7", "§7.4.1",
    data=(THESIS + "table_7_2.csv",),
)
FULL_SETTINGS = Artefact(
    "full_settings", "settings_full_budget.ipynb",
    "The full budget's settings beside those the thesis states, and why any differs",
    "§2.5.1–§7.4.3",
    data=tuple(THESIS + f"prose_{name}.csv" for name in (
        "sac_rewards", "timestep_window_loss", "world_model_rewards", "cglstm_benchmarks",
        "fallingball_long_run", "horizon_preliminary", "rl_setup")),
)
EQ_7_6 = Artefact(
    "eq_7_6", "ch7_eq_7_6_weighted_score.ipynb",
    "Eq. 7.6 (weighted success/efficiency) checked on the thesis' Tables 7.3–7.6", "§7.5",
    data=(*(THESIS + f"table_7_{i}.csv" for i in (3, 4, 5, 6)),
          THESIS + "prose_metric_weights.csv"),
    params=(
        Param("tolerance", "float", 0.005,
              "How far a recomputed score may be from the printed one and still match "
              "(0.005 = the printed rounding).",
              check=lambda v: None if v >= 0 else "must be non-negative"),
    ),
)

ARTEFACTS = (HEADLINE_CLAIMS, FIGS_2_1_7_10, FIG_2_3, TABLE_4_1, TABLE_6_2, TABLE_7_1,
             TABLE_7_2, FULL_SETTINGS, EQ_7_6)
