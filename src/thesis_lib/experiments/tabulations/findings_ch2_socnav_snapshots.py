"""The consistency checks of Figures 2.1 and 7.10 (§2.4, §7.4.2; notebook
``ch2_figs_2_1_7_10_socnav_snapshots``), as checks on the notebook's *table* of the two
worlds (one row per rendered world: ``world``, its title, and ``obs_size``, the length of
its observation) and on the SocNavGym configuration itself. They are exact comparisons.
"""

from __future__ import annotations

from functools import partial

import pandas as pd

from thesis_lib.envs.socnav import SOCNAV_V1, SocNavConfig, SocNavEnv
from thesis_lib.statistics.claims import Claim

#: The LiteSocNavGym row of the notebook's table.
LITE_WORLD = "LiteSocNavGym-v0 (chapter 7)"


def observation_size(table: pd.DataFrame, world: str = LITE_WORLD) -> int:
    """The observation length of ``world``'s row of the notebook's table."""
    return int(dict(zip(table["world"], table["obs_size"], strict=True))[world])


def observes(table: pd.DataFrame, size: int, world: str = LITE_WORLD) -> bool:
    """§7.4.2 (the author's code): ``world`` observes ``size`` numbers; exact."""
    return observation_size(table, world) == size


def discrete_actions(n: int, config: SocNavConfig = SOCNAV_V1) -> bool:
    """§2.4: the world of ``config`` has ``n`` discrete actions; exact."""
    return SocNavEnv(config).action_space.n == n


def figs_2_1_7_10_claims(table: pd.DataFrame) -> list[Claim]:
    """The two worlds' consistency checks: LiteSocNavGym's observation size, from the
    notebook's *table*, and SocNavGym's action count."""
    return [
        Claim("LiteSocNavGym observes 24 numbers: three human slots (the default of the "
              "author's code; the thesis says 1–4 humans) and one table",
              "§7.4.2 (author's code)", partial(observes, table, 24), min_budget="smoke",
              kind="consistency", detail=lambda: f"{observation_size(table)}-D",
              tolerance="exact"),
        Claim("SocNavGym has four discrete actions", "§2.4", partial(discrete_actions, 4),
              min_budget="smoke", kind="consistency", tolerance="exact"),
    ]
