"""The claims of Fig 2.3 (§2.5; notebook ``ch2_fig_2_3_joystick_reward``), as checks on the
notebook's joystick *trace*: SocNavGym-v1 driven to the goal once per reward function, one
row per step with ``seed``, ``reward_fn``, ``step``, ``goal_distance``, ``reward`` and
``outcome``. They read our stand-in for the SNGNN reward the thesis drove (``discomfort``).
:func:`fig_2_3_claims` states the notebook's claims with these checks.
"""

from __future__ import annotations

from functools import partial

import pandas as pd

from thesis_lib.statistics.claims import Claim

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


def pays_for_progress(summary: pd.DataFrame, reward_fn: str = STAND_IN) -> bool:
    """Our stand-in pays for progress: on the notebook's *summary* (index: reward function,
    column ``corr_with_progress``, the correlation of the step reward with the progress made
    on that step) ``reward_fn``'s correlation is positive; an exact comparison."""
    return bool(summary.loc[reward_fn, "corr_with_progress"] > 0)


def fig_2_3_claims(trace: pd.DataFrame, summary: pd.DataFrame) -> list[Claim]:
    """Fig 2.3's claims (§2.5) on the joystick *trace* and its per-reward *summary*
    (:func:`pays_for_progress`). The SNGNN reward is not available, so the thesis' two claims
    are tested on our stand-in and are not comparable."""
    first_half = rises_by_half_way(trace, STAND_IN)  # per episode, for the detail
    progress_corr = summary.loc[STAND_IN, "corr_with_progress"]
    stand_in = "tested on our stand-in, not the SNGNN reward the thesis drove"
    return [
        Claim("Driving to the goal by joystick raises the SNGNN-based reward", "§2.5, Fig 2.3",
              partial(reward_rises_on_approach, trace), min_budget="smoke", comparable=False,
              detail=lambda: f"{stand_in}: cumulative `discomfort` reward up by half-way in "
                             f"{int(first_half.sum())} of {len(first_half)} episodes",
              kind="finding", tolerance="exact, in every episode"),
        Claim("The SNGNN-based reward is not strictly negative", "§2.5",
              partial(reward_not_strictly_negative, trace), min_budget="smoke",
              comparable=False, detail=lambda: stand_in, kind="finding",
              tolerance="exact: one step above 0"),
        Claim("Our stand-in (`discomfort`) pays for progress: its step reward correlates "
              "positively with the progress made on that step", "§2.5 (our stand-in)",
              partial(pays_for_progress, summary), min_budget="smoke", kind="consistency",
              detail=lambda: f"correlation {progress_corr:.2f}", tolerance="exact: above 0"),
    ]
