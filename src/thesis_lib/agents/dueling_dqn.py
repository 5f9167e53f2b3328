"""Dueling Double DQN (chapter 5) as an extension of Stable-Baselines3's DQN.

    model = DuelingDoubleDQN("MlpPolicy", env, **THESIS_HYPERPARAMETERS, seed=0)
    model.learn(100_000)

What is added to SB3 and what is kept:

* ``DuelingQNetwork``: shared trunk (``net_arch``, LeakyReLU), a value and an advantage
  stream, ``Q = V + A - mean_a(A)``. SB3's features extractor is used unchanged.
* ``DuelingDoubleDQN.train``: the double-DQN target (online argmax, target-net value, see
  :func:`double_dqn_target`), MSE or Huber loss. Sampling, timeout handling (a truncated
  episode is bootstrapped, not treated as terminal), n-step discounts, gradient clipping by
  ``max_grad_norm``, the Polyak target update in ``_on_step`` and logging are SB3's.
* ε-greedy: SB3 anneals ε linearly over ``exploration_fraction`` of the run. The author
  multiplied ε by a factor after every episode down to a floor; ``epsilon_decay`` /
  ``epsilon_min`` reproduce that (``ε = max(ε_min, ε_0 · decay^episodes)``, ``ε_0`` being
  ``exploration_initial_eps``); with ``epsilon_decay=None`` SB3's linear schedule is used.

Where SB3's machinery differs from the author's loop (kept as SB3 does it): the Polyak
update runs after each environment step, before that step's gradient update; a time-limit
truncation bootstraps; ε also decays over the ``learning_starts`` warm-up episodes.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import DQN
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, create_mlp
from stable_baselines3.common.type_aliases import GymEnv, Schedule
from stable_baselines3.dqn.policies import DQNPolicy, QNetwork
from torch import nn
from torch.nn import functional as F

DEFAULT_NET_ARCH = (512, 128)  # §5.3's choice; (128, 128) is the comparison
LOSSES = {"mse": F.mse_loss, "huber": F.smooth_l1_loss}

#: The baseline's settings in the author's chapter-5 code. ``tau`` is SB3's
#: coefficient of the online net (the author's Polyak factor 0.995 on the target = 1 - tau).
#: ``train_freq``/``gradient_steps`` (one update per environment step) are our assumption;
#: the author's code sets no ``learning_starts`` (SB3's default, 100).
#: Copy before editing: ``dict(THESIS_HYPERPARAMETERS, gamma=0.98)``.
THESIS_HYPERPARAMETERS: dict[str, Any] = {
    "learning_rate": 1e-4, "batch_size": 64, "gamma": 0.99, "buffer_size": 200_000,
    "tau": 0.005, "target_update_interval": 1, "train_freq": 1, "gradient_steps": 1,
    "max_grad_norm": 0.5, "loss": "mse", "exploration_initial_eps": 1.0,
    "epsilon_decay": 0.995, "epsilon_min": 0.01, "policy_kwargs": {"net_arch": [512, 128]},
}
#: Per-model changes to the baseline in the author's code (spec); the rest is as above.
THESIS_MODEL_OVERRIDES: dict[str, dict[str, Any]] = {
    "2StepAhead": {"epsilon_decay": 0.9995, "epsilon_min": 0.1, "policy_kwargs": {
        "net_arch": [512, 128], "optimizer_class": th.optim.AdamW,
        "optimizer_kwargs": {"amsgrad": True}}},
    "MASPM": {"gamma": 0.98, "buffer_size": 1_000_000, "epsilon_decay": 0.998, "tau": 0.01},
    "2StepAhead-MASPM": {"gamma": 0.98, "buffer_size": 1_000_000, "epsilon_decay": 0.998,
                         "tau": 0.01},
}


class DuelingHead(nn.Module):
    """Trunk ``net_arch`` (each layer + activation), then value ``h → h → 1`` and advantage
    ``h → h → n_actions`` streams (``h = net_arch[-1]``) combined into Q-values."""

    def __init__(self, in_dim: int, n_actions: int, net_arch: list[int],
                 activation_fn: type[nn.Module]) -> None:
        super().__init__()
        if not net_arch:
            raise ValueError("a dueling network needs a non-empty net_arch")
        hidden = net_arch[-1]
        self.trunk = nn.Sequential(*create_mlp(in_dim, 0, net_arch, activation_fn))
        self.value = nn.Sequential(*create_mlp(hidden, 1, [hidden], activation_fn))
        self.advantage = nn.Sequential(*create_mlp(hidden, n_actions, [hidden], activation_fn))

    def forward(self, features: th.Tensor) -> th.Tensor:
        x = self.trunk(features)
        value, advantage = self.value(x), self.advantage(x)
        return value + advantage - advantage.mean(dim=1, keepdim=True)


class DuelingQNetwork(QNetwork):
    """SB3's ``QNetwork`` whose ``q_net`` (features → Q-values) is a :class:`DuelingHead`."""

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Discrete,
                 features_extractor: BaseFeaturesExtractor, features_dim: int,
                 net_arch: list[int] | None = None,
                 activation_fn: type[nn.Module] = nn.LeakyReLU,
                 normalize_images: bool = True) -> None:
        # QNetwork.__init__ builds a plain MLP as ``q_net``; ask for the smallest one (a
        # single Linear) and replace it, so that everything else of SB3 is kept.
        super().__init__(observation_space, action_space, features_extractor, features_dim,
                         [], activation_fn, normalize_images)
        self.net_arch = list(net_arch if net_arch is not None else DEFAULT_NET_ARCH)
        self.q_net = DuelingHead(features_dim, int(action_space.n), self.net_arch,
                                 activation_fn)


class DuelingDQNPolicy(DQNPolicy):
    """``DQNPolicy`` with dueling online and target networks; LeakyReLU, 512-128 by default."""

    q_net: DuelingQNetwork
    q_net_target: DuelingQNetwork

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Discrete,
                 lr_schedule: Schedule, net_arch: list[int] | None = None,
                 activation_fn: type[nn.Module] = nn.LeakyReLU, **kwargs: Any) -> None:
        net_arch = list(net_arch if net_arch is not None else DEFAULT_NET_ARCH)
        super().__init__(observation_space, action_space, lr_schedule, net_arch,
                         activation_fn, **kwargs)

    def make_q_net(self) -> DuelingQNetwork:
        # A separate features extractor per network, as in SB3
        net_args = self._update_features_extractor(self.net_args, features_extractor=None)
        return DuelingQNetwork(**net_args).to(self.device)


def double_dqn_target(q_online_next: th.Tensor, q_target_next: th.Tensor, rewards: th.Tensor,
                      dones: th.Tensor, gamma: float | th.Tensor) -> th.Tensor:
    """``y = r + γ (1 - done) Q_target(s', argmax_a Q_online(s', a))``, shape ``(batch, 1)``.

    ``q_*_next`` are ``(batch, n_actions)``; ``rewards``/``dones`` ``(batch, 1)``; ``gamma``
    a float or a ``(batch, 1)`` tensor (SB3's n-step discounts).
    """
    best = q_online_next.argmax(dim=1, keepdim=True)
    next_q = th.gather(q_target_next, dim=1, index=best)
    return rewards + (1 - dones) * gamma * next_q


def episodic_epsilon(episodes: int, initial: float, decay: float, minimum: float) -> float:
    """The author's ε after ``episodes`` finished episodes: ``max(min, ε_0 · decay^n)``."""
    return max(minimum, initial * decay ** episodes)


class DuelingDoubleDQN(DQN):
    """SB3 ``DQN`` with a dueling policy and the double-DQN target.

    :param loss: ``"mse"`` (the author's) or ``"huber"`` (SB3's ``smooth_l1_loss``)
    :param epsilon_decay: per-episode multiplicative ε decay, or ``None`` for SB3's linear
        schedule (``exploration_fraction``, ``exploration_final_eps``)
    :param epsilon_min: the floor of the per-episode decay
    The other parameters are SB3's ``DQN`` ones (defaults there, except those below).
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": DuelingDQNPolicy}
    policy: DuelingDQNPolicy

    def __init__(self, policy: str | type[DuelingDQNPolicy], env: GymEnv | str, *,
                 learning_rate: float | Schedule = 1e-4, buffer_size: int = 200_000,
                 batch_size: int = 64, tau: float = 0.005, gamma: float = 0.99,
                 target_update_interval: int = 1, max_grad_norm: float = 0.5,
                 loss: str = "mse", epsilon_decay: float | None = None,
                 epsilon_min: float = 0.01, **kwargs: Any) -> None:
        if loss not in LOSSES:
            raise ValueError(f"unknown loss {loss!r}; valid: {', '.join(LOSSES)}")
        if epsilon_decay is not None and not 0.0 < epsilon_decay <= 1.0:
            raise ValueError(f"epsilon_decay must be in (0, 1], got {epsilon_decay}")
        self.loss = loss
        self.epsilon_decay = epsilon_decay
        self.epsilon_min = epsilon_min
        super().__init__(policy, env, learning_rate=learning_rate, buffer_size=buffer_size,
                         batch_size=batch_size, tau=tau, gamma=gamma,
                         target_update_interval=target_update_interval,
                         max_grad_norm=max_grad_norm, **kwargs)

    def _episodic_epsilon(self) -> float:
        assert self.epsilon_decay is not None
        return episodic_epsilon(self._episode_num, self.exploration_initial_eps,
                                self.epsilon_decay, self.epsilon_min)

    def _on_step(self) -> None:
        super()._on_step()  # target-network update and SB3's linear ε
        if self.epsilon_decay is not None:
            self.exploration_rate = self._episodic_epsilon()
            self.logger.record("rollout/exploration_rate", self.exploration_rate)

    def _sample_action(self, learning_starts: int, action_noise: ActionNoise | None = None,
                       n_envs: int = 1) -> tuple[np.ndarray, np.ndarray]:
        # ``_on_step`` runs before the episode counter moves on; refresh ε so that the
        # first action of an episode already uses that episode's ε.
        if self.epsilon_decay is not None:
            self.exploration_rate = self._episodic_epsilon()
        return super()._sample_action(learning_starts, action_noise, n_envs)

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        """SB3's ``DQN.train`` with the double-DQN target and the chosen loss."""
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        loss_fn = LOSSES[self.loss]
        losses = []
        for _ in range(gradient_steps):
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
            # For n-step replay the discount is gamma ** n (when no early termination)
            discounts = data.discounts if data.discounts is not None else self.gamma
            with th.no_grad():
                target_q = double_dqn_target(self.q_net(data.next_observations),
                                             self.q_net_target(data.next_observations),
                                             data.rewards, data.dones, discounts)
            current_q = th.gather(self.q_net(data.observations), dim=1,
                                  index=data.actions.long())
            loss = loss_fn(current_q, target_q)
            losses.append(loss.item())

            self.policy.optimizer.zero_grad()
            loss.backward()
            th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
            self.policy.optimizer.step()

        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/loss", np.mean(losses))


def q_values(model: DuelingDoubleDQN, observations: np.ndarray) -> th.Tensor:
    """The online network's Q-values for a batch of observations (no gradient)."""
    obs, _ = model.policy.obs_to_tensor(observations)
    with th.no_grad():
        return model.q_net(obs)


__all__ = ["DEFAULT_NET_ARCH", "LOSSES", "THESIS_HYPERPARAMETERS", "THESIS_MODEL_OVERRIDES",
           "DuelingDQNPolicy", "DuelingDoubleDQN", "DuelingHead", "DuelingQNetwork",
           "double_dqn_target", "episodic_epsilon", "q_values"]
