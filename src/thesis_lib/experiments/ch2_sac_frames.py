"""SAC with the simple reward in the world frame and in the robot frame (thesis §2.5.1).

Both frames train SB3's SAC (:mod:`thesis_lib.agents.sb3_runs`) on SocNavGym-v1 with the
same steps and seeds, then drive greedy test episodes; only the observation's frame
differs. The thesis' claims are decided from the test episodes (one row per episode, with
``frame``, ``train_seed``, ``return``, ``success`` and how it ended).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import pandas as pd

from thesis_lib.settings import ExperimentSettings, per_budget
from thesis_lib.workbook import evidence, intervals
from thesis_lib.workbook.evidence import Outcome

FRAME_NAMES = ("world", "robot")
"""the two frames of the observation, in the notebook's order"""


@dataclass(frozen=True, kw_only=True)
class SacFramesSettings(ExperimentSettings):
    """How long SAC trains in each frame, and how it is tested. The thesis counted episodes
    (100,000 and 3.5 million), out of reach here at about 50 steps a second."""

    steps: int
    """SAC env steps per frame and seed (the same for both frames)"""
    learning_starts: int = 100
    """env steps of random actions before SAC's first update (SB3's ``learning_starts``)"""
    test_episodes: int
    """greedy test episodes per trained model"""
    save_every: int
    """env steps between resumable checkpoints"""


SETTINGS = per_budget(
    smoke=SacFramesSettings(seeds=1, steps=200, test_episodes=3, save_every=100),
    small=SacFramesSettings(seeds=2, steps=12_000, test_episodes=50, save_every=2_000),
    full=SacFramesSettings(seeds=3, steps=1_000_000, test_episodes=500, save_every=50_000),
)


# ----- the thesis' claims, as checks on results ----
def episode_share(episodes: pd.DataFrame, frame: str, column: str
                  ) -> tuple[float, float, float]:
    """The share of ``frame``'s test episodes where ``column`` is true, with its Wilson
    95 % interval: (share, low, high)."""
    rows = episodes[episodes["frame"] == frame]
    return intervals.proportion_interval(int(rows[column].sum()), len(rows))


def failed(episodes: pd.DataFrame) -> pd.Series:
    """Per test episode, whether it ended in a collision (with a human or an object) or
    off the map."""
    return episodes["human_collision"] | episodes["object_collision"] | episodes["out_of_map"]


def robot_frame_returns_higher(episodes: pd.DataFrame) -> Outcome:
    """§2.5.1: the robot frame reaches a higher mean test return than the world frame.
    Each training seed's mean return over its test episodes; holds when the seeds separate
    robot above world (one-sided Welch at 5 %, :func:`evidence.better`), fails when they
    separate it the other way, inconclusive otherwise (or with one seed a frame)."""
    returns = evidence.per_seed_groups(episodes, "frame", "return", seed_col="train_seed")
    return evidence.better(returns["robot"], returns["world"], names=("robot", "world"))


def rarely_reaches_goal(episodes: pd.DataFrame, frames: Iterable[str] = FRAME_NAMES,
                        bound: float = 0.2) -> Outcome:
    """§2.5.1: neither frame learns to reach the goal often. Holds when every frame's
    Wilson 95 % interval of its success share lies below ``bound`` (20 %), fails when one
    lies entirely above it, inconclusive otherwise."""
    return evidence.all_of([
        evidence.at_least(-s[0], -s[2], -s[1], -bound, what=f"{f}: −share")
        for f, s in ((f, episode_share(episodes, f, "success")) for f in frames)])


def mostly_fails(episodes: pd.DataFrame, frames: Iterable[str] = FRAME_NAMES,
                 bound: float = 0.5) -> Outcome:
    """§2.5.1: most test episodes end in a collision or off the map (:func:`failed`).
    Holds when every frame's Wilson 95 % interval of that share lies at or above ``bound``
    (half), fails when one lies entirely below it, inconclusive otherwise."""
    episodes = episodes.assign(failed=failed(episodes))
    return evidence.all_of([evidence.at_least(*episode_share(episodes, f, "failed"), bound,
                                              what=f"{f}: share") for f in frames])
