"""Chapter 5's artefacts (§5.3) and how its agents are flown
(:mod:`thesis_lib.experiments.artefact`)."""

from __future__ import annotations

from thesis_lib.experiments import ch5_world_model_agents as study
from thesis_lib.experiments.artefact import THESIS, Artefact
from thesis_lib.experiments.ch5_world_model_agents import watch
from thesis_lib.experiments.watching import Watchers

_STUDY = {"settings": study.SETTINGS, "experiment": "ch5_world_model_agents"}

ARTEFACTS = (
    Artefact(
        "sec_5_3", "ch5_sec_5_3_trunk_comparison.ipynb",
        "Dueling DQN trunk 128-128 vs 512-128: final reward and time per episode", "§5.3",
        data=(THESIS + "prose_world_model_rewards.csv",), runs=study.trunk_runs, **_STUDY,
    ),
    Artefact(
        "fig_5_5", "ch5_fig_5_5_training_curves.ipynb",
        "Training curves of the five chapter-5 agents (Dueling DQN and world-model inputs)",
        "§5.3.1", data=(THESIS + "prose_world_model_rewards.csv",), runs=study.agents_runs,
        **_STUDY,
    ),
    Artefact(
        "figs_5_6_5_7", "ch5_figs_5_6_5_7_test_metrics.ipynb",
        "The nine test metrics of the agents and the scripted robots, and a Pareto check",
        "§5.3.2", runs=study.agents_runs, **_STUDY,
    ),
)
WATCHERS: Watchers = {study.train_declared: watch.agent}
