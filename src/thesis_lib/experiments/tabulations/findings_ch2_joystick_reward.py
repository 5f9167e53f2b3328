"""The claims of Fig 2.3 (§2.5; notebook ``ch2_fig_2_3_joystick_reward``), as checks on the
notebook's joystick *trace*: SocNavGym-v1 driven to the goal once per reward function, one
row per step with ``seed``, ``reward_fn``, ``step``, ``goal_distance``, ``reward`` and
``outcome``. They read our stand-in for the SNGNN reward the thesis drove (``discomfort``).
"""

from __future__ import annotations

import pandas as pd

STAND_IN = "discomfort"
"""our stand-in for the SNGNN-based reward the thesis drove (not available here)"""


def rises_by_half_way(trace: pd.DataFrame, reward_fn: str = STAND_IN) -> pd.Series:
    """Per episode (index: seed), whether ``reward_fn``'s cumulative reward half-way
    through the episode (step ``len // 2``) is above its value after the first step."""
    rows = trace[trace["reward_fn"] == reward_fn]
    return rows.groupby("seed").apply(
        lambda g: g["reward"].cumsum().iloc[len(g) // 2] > g["reward"].cumsum().iloc[0],
        include_groups=False)


def reward_rises_on_approach(trace: pd.DataFrame, reward_fn: str = STAND_IN) -> bool:
    """§2.5, Fig 2.3: driving to the goal raises the reward. Holds when the cumulative
    reward is up by half-way in *every* episode (:func:`rises_by_half_way`); an exact
    comparison, no tolerance."""
    return bool(rises_by_half_way(trace, reward_fn).all())


def reward_not_strictly_negative(trace: pd.DataFrame, reward_fn: str = STAND_IN) -> bool:
    """§2.5: the reward is not strictly negative. Holds when some step of ``reward_fn``
    pays more than zero; an exact comparison, no tolerance."""
    return bool((trace.loc[trace["reward_fn"] == reward_fn, "reward"] > 0).any())
