"""§2.6's artefact (:mod:`thesis_lib.experiments.artefact`)."""

from __future__ import annotations

from thesis_lib.experiments import ch2_timestep_window as study
from thesis_lib.experiments.artefact import THESIS, Artefact

ARTEFACTS = (
    Artefact(
        "sec_2_6", "ch2_sec_2_6_timestep_window.ipynb",
        "Timestep × window of the LSTM world model; the VAE (Fig 2.4) and a next state "
        "(Fig 2.5)", "§2.6", data=(THESIS + "prose_timestep_window_loss.csv",),
        settings=study.SETTINGS, experiment="ch2_timestep_window",
    ),
)
