"""DreamerConfig: every size and rate of the DreamerV3 agent, in one place.

The defaults are sized for one CPU core: MLPs of 64 units (the imagination of 512 starts
× 15 steps is most of an update's cost), a train ratio of 128 and learning rates about
3-4 times the paper's, which learn CartPole-v1 in about 6k env steps
(``benchmarks/dreamer_cartpole.py``). Where they depart from the paper (Hafner et al.
2023, size S), the field's doc gives the paper's value.
"""

from __future__ import annotations

from dataclasses import dataclass

from thesis_lib.foundation.settings import Settings


@dataclass(frozen=True, kw_only=True)
class DreamerConfig(Settings):
    """Every size and rate of the agent."""

    deter: int = 128
    """hidden size H of the recurrent cell (paper: 512)"""
    classes: int = 8
    """classes of each categorical latent (paper: 32)"""
    groups: int = 8
    """categorical latents in the stochastic state (paper: 32)"""
    units: int = 64
    """width of every MLP (paper: 512)"""
    layers: int = 2
    """hidden layers of encoder, decoder, heads, actor and critic"""
    batch_size: int = 16
    """replayed sequences per update"""
    seq_len: int = 32
    """steps per replayed sequence (paper: 64)"""
    horizon: int = 15
    """imagined steps per actor-critic update"""
    gamma: float = 0.997
    """discount (paper: 1 - 1/333)"""
    lam: float = 0.95
    """lambda of the lambda-returns"""
    train_ratio: float = 128.0
    """replayed steps per env step (paper: 512 for control)"""
    learning_starts: int = 1000
    """env steps of random actions before the first update"""
    buffer_size: int = 1_000_000
    """env steps the replay holds"""
    model_lr: float = 4e-4
    """the world model's Adam learning rate (paper: 1e-4)"""
    actor_lr: float = 1e-4
    """the actor's Adam learning rate (paper: 3e-5)"""
    critic_lr: float = 1e-4
    """the critic's Adam learning rate (paper: 3e-5)"""
    model_eps: float = 1e-8
    """the world model's Adam epsilon"""
    ac_eps: float = 1e-5
    """the actor's and critic's Adam epsilon"""
    model_clip: float = 1000.0
    """gradient-norm clip of the world model"""
    ac_clip: float = 100.0
    """gradient-norm clip of the actor and the critic"""
    kl_dyn: float = 1.0
    """weight of the dynamics KL term (the prior towards the posterior)"""
    kl_rep: float = 0.1
    """weight of the representation KL term (the posterior towards the prior)"""
    free_bits: float = 1.0
    """nats below which a KL term is not penalised"""
    unimix: float = 0.01
    """share of the uniform distribution mixed into every categorical"""
    bins: int = 255
    """two-hot bins of the reward and critic heads"""
    entropy_coef: float = 3e-4
    """weight of the actor's entropy bonus"""
    slow_critic_fraction: float = 0.02
    """step of the slow critic towards the critic, per update"""
    slowreg: float = 1.0
    """weight of the critic's regulariser towards the slow critic"""
    return_ema: float = 0.01
    """rate of the return normaliser's percentile moving averages"""
    min_std: float = 0.1
    """lowest standard deviation of a continuous action"""
    max_std: float = 1.0
    """highest standard deviation of a continuous action"""
    actor_grad_cont: str = "backprop"
    """continuous actions' actor gradient: 'backprop' (the paper) or 'reinforce'"""
