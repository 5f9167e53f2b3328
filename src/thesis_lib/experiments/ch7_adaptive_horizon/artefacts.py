"""Figs 7.7/7.8 (§7.4.1; :mod:`thesis_lib.experiments.artefact`). Its SAC + CGLSTM runs are
flown as the comparison's hybrids are (``ch7_comparison.artefacts.WATCHERS``)."""

from __future__ import annotations

from thesis_lib.experiments import ch7_adaptive_horizon as study
from thesis_lib.experiments.artefact import THESIS, Artefact

ARTEFACTS = (
    Artefact(
        "figs_7_7_7_8", "ch7_figs_7_7_7_8_adaptive_horizon.ipynb",
        "SAC + CGLSTM on LunarLander: adaptive horizon sets A vs B (Fig 7.7), adaptive B vs "
        "fixed 8 against wall time (Fig 7.8) and the horizons used", "§7.4.1",
        data=(THESIS + "prose_horizon_preliminary.csv", THESIS + "prose_headline_claims.csv"),
        settings=study.SETTINGS, experiment="ch7_adaptive_horizon", runs=study.training_runs,
        own_medium=True,
    ),
)
