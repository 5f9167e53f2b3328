"""SAC with the simple reward in the world frame and in the robot frame (thesis §2.5.1).

Both frames train SB3's SAC (:mod:`thesis_lib.agents.sb3_runs`) on SocNavGym-v1 with the
same steps and seeds, then drive greedy test episodes; only the observation's frame
differs.
"""

from __future__ import annotations

from dataclasses import dataclass

from thesis_lib.settings import ExperimentSettings, per_budget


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
