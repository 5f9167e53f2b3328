"""§2.5.1's artefact and how its runs are flown (:mod:`thesis_lib.experiments.artefact`)."""

from __future__ import annotations

from thesis_lib.experiments import ch2_sac_frames as study
from thesis_lib.experiments.artefact import THESIS, Artefact
from thesis_lib.experiments.ch2_sac_frames import watch
from thesis_lib.experiments.watching import Watchers

ARTEFACTS = (
    Artefact(
        "sec_2_5_1", "ch2_sec_2_5_1_sac_frames.ipynb",
        "SAC with the simple reward: world-frame against robot-frame observations", "§2.5.1",
        data=(THESIS + "prose_sac_rewards.csv",),
        settings=study.SETTINGS, experiment="ch2_sac_frames", runs=study.training_runs,
    ),
)
WATCHERS: Watchers = {study.train: watch.sac}
