"""§7.3.4's artefact and how its DreamerV3 runs are flown
(:mod:`thesis_lib.experiments.artefact`)."""

from __future__ import annotations

from thesis_lib.experiments import ch7_dreamer_cell as study
from thesis_lib.experiments.artefact import THESIS, Artefact
from thesis_lib.experiments.ch7_dreamer_cell import watch
from thesis_lib.experiments.watching import Watchers

ARTEFACTS = (
    Artefact(
        "sec_7_3_4", "ch7_sec_7_3_4_dreamer_cglstm.ipynb",
        "DreamerV3 with a GRU or a CGLSTM RSSM cell (Fig 7.4) on CartPole: learning curves, "
        "open-loop imagination error, test return", "§7.3.4",
        data=(THESIS + "prose_headline_claims.csv",),
        settings=study.SETTINGS, experiment="ch7_dreamer_cell", runs=study.training_runs,
    ),
)
WATCHERS: Watchers = {study.train: watch.dreamer}
