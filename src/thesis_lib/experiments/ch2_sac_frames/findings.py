"""The claims of §2.5.1 (notebook ``ch2_sec_2_5_1_sac_frames``: SAC in the world frame
against the robot frame, :mod:`thesis_lib.experiments.ch2_sac_frames`), as checks on the
notebook's greedy test episodes: one row per episode, with ``frame``, ``train_seed``,
``return``, ``success`` and how it ended (``human_collision``, ``object_collision``,
``out_of_map``, ``max_steps_reached``). :func:`sec_2_5_1_claims` states the notebook's
claims with these checks.

"SAC rarely reaches the goal" and "most episodes end in failure" are claims about agents
trained as long as the thesis trained them: an agent that has hardly trained fails
trivially, and its failing says nothing about the thesis. They are therefore gated on the
training of the very runs whose test episodes they read
(:func:`trained_as_long_as_the_thesis`): every run must have finished at least the
thesis' shorter training, the world frame's 100,000 episodes (its robot frame trained
3.5 million; ours train both frames equally long), counted in the run's own training log.
Below it they are *not comparable: gate not met*, whatever the check gives.
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import partial

import pandas as pd

from thesis_lib.statistics import evidence, intervals
from thesis_lib.statistics.claims import Claim, Gate
from thesis_lib.statistics.evidence import Outcome

FRAME_NAMES = ("world", "robot")
"""the two frames of the observation, in the notebook's order"""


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


def training_episodes(curve: pd.DataFrame, episodes: pd.DataFrame) -> pd.Series:
    """How many training episodes each run of ``episodes`` (a ``frame`` and ``train_seed``)
    finished, from the runs' training logs ``curve`` (one row per finished training episode,
    with ``frame`` and ``train_seed``; :func:`thesis_lib.agents.sb3_runs.training_curve`); a
    run without a finished episode counts 0."""
    runs = pd.MultiIndex.from_frame(episodes[["frame", "train_seed"]].drop_duplicates())
    if curve.empty or not {"frame", "train_seed"} <= set(curve.columns):
        return pd.Series(0, index=runs, dtype=int)
    return curve.groupby(["frame", "train_seed"]).size().reindex(runs, fill_value=0)


def trained_as_long_as_the_thesis(curve: pd.DataFrame, episodes: pd.DataFrame,
                                  thesis_episodes: float) -> bool:
    """The gate of the "rarely reaches the goal" and "mostly fails" claims: every run whose
    test ``episodes`` they read finished at least ``thesis_episodes`` training episodes
    (:func:`training_episodes`)."""
    return bool((training_episodes(curve, episodes) >= thesis_episodes).all())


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


def sec_2_5_1_claims(episodes: pd.DataFrame, curve: pd.DataFrame, thesis_episodes: float,
                     frames: Iterable[str] = FRAME_NAMES) -> list[Claim]:
    """§2.5.1's claims on the greedy test *episodes* of every frame of ``frames`` and
    training seed: the robot frame's higher return (from ``smoke``), and rare successes and
    mostly failures, gated on every run having trained ``thesis_episodes`` episodes (the
    thesis' world frame: 100,000), counted in the runs' training logs *curve*
    (:func:`trained_as_long_as_the_thesis`): an agent that hardly trained fails trivially."""
    frames = tuple(frames)
    episodes = episodes.assign(failed=failed(episodes))
    trained = training_episodes(curve, episodes)
    fewest = trained.idxmin() if len(trained) else None
    gate = Gate(f"every run finished at least the thesis' {thesis_episodes:,.0f} training "
                "episodes (its world frame's training)",
                partial(trained_as_long_as_the_thesis, curve, episodes, thesis_episodes),
                lambda: (f"fewest: {fewest[0]} frame, seed {fewest[1]}, "
                         f"{trained[fewest]:,} episodes" if fewest is not None
                         else "no run"))
    mean = episodes.groupby("frame", sort=False)["return"].mean()
    per_seed = episodes.groupby(["frame", "train_seed"])["return"].mean()

    def shares(column: str) -> str:  # each frame's share of test episodes, for the details
        return ", ".join(f"{f} {100 * episode_share(episodes, f, column)[0]:.1f} %"
                         for f in frames)

    return [
        Claim("The robot frame reaches a higher mean test return than the world frame "
              "(separated over seeds)", "§2.5.1", partial(robot_frame_returns_higher, episodes),
              min_budget="smoke",
              detail=lambda: f"robot {mean['robot']:.3f}, world {mean['world']:.3f}; per seed: "
                             + ", ".join(f"{f} s{s} {v:.2f}" for (f, s), v in per_seed.items()),
              kind="finding", tolerance="one-sided Welch over seeds at 5 %"),
        Claim("Neither frame learns to reach the goal often (success under 20 %: every frame's "
              "Wilson interval below it)", "§2.5.1", partial(rarely_reaches_goal, episodes, frames),
              min_budget="small", detail=lambda: shares("success"), kind="finding",
              gate=gate, tolerance="Wilson 95 % interval below 20 %"),
        Claim("Most test episodes end in a collision or off the map (every frame's Wilson "
              "interval above half)", "§2.5.1", partial(mostly_fails, episodes, frames),
              min_budget="small", detail=lambda: shares("failed"), kind="finding",
              gate=gate, tolerance="Wilson 95 % interval above 50 %"),
    ]
