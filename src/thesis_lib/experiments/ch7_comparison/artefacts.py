"""Tables 7.3–7.6 (§7.6) and how chapter 7's runs are flown
(:mod:`thesis_lib.experiments.artefact`)."""

from __future__ import annotations

from thesis_lib.agents.adaptive_sac import train_adaptive_sac
from thesis_lib.experiments import ch7_comparison as study
from thesis_lib.experiments.artefact import THESIS, Artefact
from thesis_lib.experiments.ch7_comparison import watch
from thesis_lib.experiments.watching import Watchers
from thesis_lib.foundation.params import Param

_CH7 = ("sac", "ppo", "td3", "ddpg", "dreamer_gru", "dreamer_cglstm", "sac_cglstm_fixed",
        "sac_cglstm_adaptive")
_CH7_MODELS = Param("models", "str_list", None,
                    "Chapter-7 models to train and test "
                    "(thesis_lib.experiments.ch7_comparison.MODELS); None: the budget's "
                    "(settings `models`: all but DreamerV3 at medium).",
                    choices=_CH7, optional=True)

ARTEFACTS = (
    Artefact(
        "tables_7_3_7_4", "ch7_tables_7_3_7_4_lunarlander.ipynb",
        "LunarLander (continuous, noisy test): success, return, path length, Eq. 7.6 score "
        "and timings of every model (Tables 7.3/7.4), training curves (Fig 7.12)", "§7.6",
        data=(THESIS + "table_7_3.csv", THESIS + "table_7_4.csv",
              THESIS + "prose_headline_claims.csv"),
        params=(_CH7_MODELS,),
        settings=study.LUNARLANDER, experiment="ch7_comparison", runs=study.lunarlander_runs,
        own_medium=True,
    ),
    Artefact(
        "tables_7_5_7_6", "ch7_tables_7_5_7_6_litesocnavgym.ipynb",
        "LiteSocNavGym: success, return, path length, Eq. 7.6 score and timings of every "
        "model (Tables 7.5/7.6), training curves (Fig 7.11)", "§7.6",
        data=(THESIS + "table_7_5.csv", THESIS + "table_7_6.csv",
              THESIS + "prose_headline_claims.csv"),
        params=(_CH7_MODELS,),
        settings=study.LITESOCNAVGYM, experiment="ch7_comparison", runs=study.litesocnav_runs,
    ),
)
#: The hybrids of Figs 7.7/7.8 (``ch7_adaptive_horizon``) are flown here too.
WATCHERS: Watchers = {study.train_baseline: watch.baseline, train_adaptive_sac: watch.hybrid}
