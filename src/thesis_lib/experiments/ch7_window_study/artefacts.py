"""Figs 7.5/7.6 (§7.4.1) and how its behaviour SAC is flown
(:mod:`thesis_lib.experiments.artefact`)."""

from __future__ import annotations

from thesis_lib.experiments import ch7_window_study as study
from thesis_lib.experiments.artefact import THESIS, Artefact
from thesis_lib.experiments.ch7_window_study import watch
from thesis_lib.experiments.watching import Watchers

ARTEFACTS = (
    Artefact(
        "figs_7_5_7_6", "ch7_figs_7_5_7_6_window_size.ipynb",
        "CGLSTM predictor training and validation loss for window slides 16, 32 and 64 "
        "(LunarLander)", "§7.4.1",
        data=(THESIS + "prose_horizon_preliminary.csv",),
        settings=study.SETTINGS, experiment="ch7_window_study", runs=study.training_runs,
    ),
)
WATCHERS: Watchers = {study.train_behaviour: watch.behaviour}
