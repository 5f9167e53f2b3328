"""DreamerV3 with the GRU or the CGLSTM as its RSSM cell (thesis §7.3.4, Fig 7.4), and the
DreamerV3 sizes of every budget, which the chapter-7 comparison shares.

Both cells train :func:`thesis_lib.agents.dreamer.train_dreamer` with the same config,
seeds and steps; the notebook compares their learning curves, their greedy test return and
how far their world models' open-loop imagination drifts from the real trajectory.
"""

from __future__ import annotations

from dataclasses import dataclass

from thesis_lib.agents.dreamer.config import DreamerConfig
from thesis_lib.settings import ExperimentSettings, per_budget

#: DreamerV3's sizes per budget: smoke takes seconds, small is the config's defaults (CPU
#: sized), full is the thesis' chapter-7 setting (§7.4.3: batch 64 and hidden 256 for all
#: models; the MLPs as wide as the recurrent state) with the paper's latents, rates and
#: train ratio.
DREAMER = per_budget(
    smoke=DreamerConfig(deter=32, classes=4, groups=4, units=32, layers=1, batch_size=4,
                        seq_len=16, train_ratio=32.0, learning_starts=64,
                        buffer_size=100_000),
    small=DreamerConfig(),
    full=DreamerConfig(deter=256, units=256, batch_size=64, classes=32, groups=32, seq_len=64,
                       train_ratio=512.0, learning_starts=5000, model_lr=1e-4, actor_lr=3e-5,
                       critic_lr=3e-5),
)


#: The two RSSM cells compared (the ``cell`` argument of ``train_dreamer``) and their names.
CELLS = {"gru": "DreamerV3 (GRU)", "cglstm": "DreamerV3 + CGLSTM"}


@dataclass(frozen=True, kw_only=True)
class DreamerCellSettings(ExperimentSettings):
    """§7.3.4: both cells on one environment."""

    env_id: str = "CartPole-v1"
    """the Gymnasium environment both agents learn"""
    steps: int
    """env steps per cell and seed"""
    config: DreamerConfig
    """the agents' sizes and rates (the same for both cells)"""
    test_episodes: int
    """greedy test episodes per agent"""
    smooth: int
    """episodes in the rolling mean of the curves"""
    quality_episodes: int
    """test trajectories per agent on which imagination is scored"""
    context: int
    """observed steps before the world model imagines on its own"""
    imagine: int
    """imagined steps scored against the real trajectory"""


SETTINGS = per_budget(
    smoke=DreamerCellSettings(seeds=1, steps=300, config=DREAMER["smoke"], test_episodes=2,
                              smooth=3, quality_episodes=3, context=3, imagine=4),
    small=DreamerCellSettings(seeds=1, steps=8_000, config=DREAMER["small"], test_episodes=10,
                              smooth=10, quality_episodes=10, context=15, imagine=30),
    full=DreamerCellSettings(seeds=3, steps=100_000, config=DREAMER["full"],
                             test_episodes=100, smooth=20, quality_episodes=50, context=25,
                             imagine=50),
)
