"""How a study says its finished runs are flown for an animation: a function
``(TrainingRun) -> Watchable`` per trainer, in the study's ``watch`` module, registered in its
``artefacts`` module (``WATCHERS``: trainer function -> that function). The workbook
(:func:`thesis_lib.workbook.animation.fly`) looks a run's trainer up there and flies it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import gymnasium as gym

    from thesis_lib.foundation.training_runs import TrainingRun

#: The seed the chapter-7 notebooks reset their first test episode with (their
#: ``TEST_SEED``; a test holds the two to the notebooks).
TEST_SEED = 10_000


@dataclass(frozen=True)
class Watchable:
    """What a finished run needs to be flown: its agent, an env maker taking the noise σ and
    the episode's reset seed (a hybrid's look-ahead draws its candidates from a generator
    seeded by the env's seed, as the tables' test does), the noise its chapter tests under
    and the seed of its notebook's first test episode (the Figs 7.5/7.6 behaviour SAC has
    no test of its own: the chapter-7 seed)."""

    agent: Any
    make_env: Callable[[float, int], gym.Env]
    test_noise: float = 0.0
    test_seed: int = TEST_SEED


#: A study's watchers: what trains a run -> how to fly it.
Watchers = dict[Callable[..., Any], Callable[["TrainingRun"], Watchable]]


def noisy(env: gym.Env, noise_std: float) -> gym.Env:
    """``env`` under observation noise σ ``noise_std`` (itself when σ is 0)."""
    from thesis_lib.agents.observation_noise import ObservationNoise

    return ObservationNoise(env, noise_std) if noise_std else env
