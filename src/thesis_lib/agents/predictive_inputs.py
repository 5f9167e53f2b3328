"""What the chapter-5 Dueling DQN agents see: the observation, or features built from the
world model (thesis §5.2), as a gymnasium wrapper so SB3 sees a fixed observation space.

Each builder follows the algorithm as the thesis describes it (the workbook's reading). With
``z`` the VAE latent of the current observation, ``h`` the LSTM's hidden state after the
episode so far, ``a`` the action taken last (``stop`` at the start of an episode) and
``a_i`` each of the four actions:

=====================  ================================  =============================
builder                features                          size (latent 16, hidden 256)
=====================  ================================  =============================
``Vanilla``            the observation                   obs size
``WorldModelHidden``   ``[z | h]``                       272
``TwoStepAhead``       ``[z | h'']``, two LSTM steps     272
                       from ``(z, h)`` with ``a``
``MASPM``              ``[z | z'_0 | … | z'_3]``, one    80
                       step per ``a_i``
``TwoStepAheadMASPM``  ``[z | z''_0 | … | z''_3]``, two  80
                       steps per ``a_i``, the first
                       prediction fed back
=====================  ================================  =============================

Where the author's published code differs: it sampled ``z`` (we use the mean); its MASPM
compared actions with a test that copied the same state into every slot (ours runs the
four actions as a batch, and a test checks the four predictions differ); and its
"ADTSPM" (2StepAhead-MASPM) did not feed the first prediction back as the thesis' Eq.
for ``z_{t+2}`` says (ours does).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from torch import Tensor

from thesis_lib.world_models.latent import WorldModel
from thesis_lib.world_models.rnn import State

N_ACTIONS = 4
STOP = 3  # SocNav discrete actions: left, right, forward, stop
_EYE = torch.eye(N_ACTIONS)


def _hidden(state: State | None, wm: WorldModel, batch: int = 1) -> Tensor:
    return state[0][0] if state is not None else torch.zeros(batch, wm.hidden)


def _repeat(state: State | None, n: int) -> State | None:
    return None if state is None else (state[0].repeat(1, n, 1), state[1].repeat(1, n, 1))


class Vanilla:
    """The observation itself: the plain Dueling DQN baseline."""

    name = "Dueling DQN"
    uses_world_model = False

    def size(self, obs_size: int, wm: WorldModel | None) -> int:
        return obs_size

    def __call__(self, obs, z, state, last_action, wm) -> np.ndarray:
        return np.asarray(obs, np.float32)


class WorldModelHidden:
    """``[z | h]``: the latent and the LSTM's memory (Ha & Schmidhuber's controller input)."""

    name = "WM Dueling DQN"
    uses_world_model = True

    def size(self, obs_size: int, wm: WorldModel) -> int:
        return wm.latent + wm.hidden

    def __call__(self, obs, z: Tensor, state, last_action: int, wm: WorldModel) -> np.ndarray:
        return torch.cat([z, _hidden(state, wm)], -1)[0].numpy()


class TwoStepAhead:
    """``[z | h'']``: the LSTM stepped twice with the current action (§5.2.1)."""

    name = "2StepAhead"
    uses_world_model = True

    def size(self, obs_size: int, wm: WorldModel) -> int:
        return wm.latent + wm.hidden

    def __call__(self, obs, z: Tensor, state, last_action: int, wm: WorldModel) -> np.ndarray:
        a = _EYE[last_action][None]
        z1, s1 = wm.step(z, a, state)
        _, s2 = wm.step(z1, a, s1)
        return torch.cat([z, s2[0][0]], -1)[0].numpy()


class MASPM:
    """``[z | z'_0 … z'_3]``: one predicted next latent per action (§5.2.2)."""

    name = "MASPM"
    uses_world_model = True
    steps = 1

    def size(self, obs_size: int, wm: WorldModel) -> int:
        return wm.latent * (1 + N_ACTIONS)

    def __call__(self, obs, z: Tensor, state, last_action: int, wm: WorldModel) -> np.ndarray:
        zs, s = z.repeat(N_ACTIONS, 1), _repeat(state, N_ACTIONS)
        for _ in range(self.steps):  # the same action each step, the prediction fed back
            zs, s = wm.step(zs, _EYE, s)
        return torch.cat([z[0], zs.reshape(-1)]).numpy()


class TwoStepAheadMASPM(MASPM):
    """``[z | z''_0 … z''_3]``: two steps ahead for every action (§5.2.3)."""

    name = "2StepAhead-MASPM"
    steps = 2


BUILDERS = {"vanilla": Vanilla, "wm": WorldModelHidden, "2stepahead": TwoStepAhead,
            "maspm": MASPM, "2stepahead_maspm": TwoStepAheadMASPM}


class PredictiveObservation(gym.Wrapper):
    """Replaces a SocNav observation by ``builder``'s features. The world model's LSTM
    state follows the episode: after each step it takes in ``(z_t, a_t)``."""

    def __init__(self, env: gym.Env, builder: str, world_model: WorldModel | None = None):
        super().__init__(env)
        if builder not in BUILDERS:
            raise ValueError(f"unknown agent input {builder!r}; valid: {', '.join(BUILDERS)}")
        self.builder = BUILDERS[builder]()
        if self.builder.uses_world_model and world_model is None:
            raise ValueError(f"{self.builder.name} needs a trained world model "
                             "(thesis_lib.world_models.latent.fit)")
        if not isinstance(env.action_space, spaces.Discrete) or env.action_space.n != 4:
            raise ValueError("the chapter-5 agents need SocNav's 4 discrete actions "
                             "(config action='discrete')")
        self.wm = world_model
        size = self.builder.size(env.observation_space.shape[0], world_model)
        self.observation_space = spaces.Box(-np.inf, np.inf, (size,), np.float32)
        self._z = self._state = None
        self._last = STOP

    def _features(self, obs: np.ndarray) -> np.ndarray:
        if self.wm is not None:
            self._z = self.wm.encode(obs[None])
        return self.builder(obs, self._z, self._state, self._last, self.wm)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._state, self._last = None, STOP
        return self._features(obs), info

    def step(self, action: Any):
        obs, reward, terminated, truncated, info = self.env.step(action)
        a = int(action)
        if self.wm is not None:
            _, self._state = self.wm.step(self._z, _EYE[a][None], self._state)
        self._last = a
        return self._features(obs), reward, terminated, truncated, info
