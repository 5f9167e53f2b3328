"""A compact DreamerV3 (Hafner et al. 2023) with an SB3-like face, GRU or CGLSTM in the RSSM.

    agent = DreamerV3(gym.make("CartPole-v1"), cell="cglstm",
                      config=DreamerConfig(), seed=0)
    agent.learn(20_000)
    action, state = agent.predict(obs, state, episode_start=done)

Each env step: act (random before ``learning_starts``, then the actor on the filtered
latent), store the step, and once learning has started run ``train_ratio / (batch_size ·
seq_len)`` updates per step on average (``train_ratio`` = replayed steps per env step).
One update: the world-model loss on a replayed batch, then actor and critic losses on
trajectories imagined from every posterior state of that batch, each module with its own
Adam and gradient clipping. On CPU, the same seed gives the same run bit for bit: every
random draw comes from the agent's own generators, whose states are checkpointed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from torch import Tensor, nn

from thesis_lib.agents.dreamer.behavior import ActorCritic
from thesis_lib.agents.dreamer.config import DreamerConfig
from thesis_lib.agents.dreamer.replay import SequenceReplay
from thesis_lib.agents.dreamer.world_model import WorldModel

#: ``callback(locals_dict)`` after every env step; returning ``False`` stops ``learn``.
Callback = Callable[[dict[str, Any]], bool | None]


def _resolve_device(device: str | torch.device) -> torch.device:
    if str(device) == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(device)


class DreamerV3:
    """DreamerV3 on a flat ``Box`` observation space, ``Box`` or ``Discrete`` actions.

    ``env`` may be ``None`` when ``observation_space`` and ``action_space`` are given (a
    loaded agent that only predicts). Continuous actions live in [-1, 1] inside the agent
    and are rescaled to the action space's (finite) bounds."""

    def __init__(self, env: gym.Env | None, cell: str = "gru",
                 config: DreamerConfig | None = None, seed: int = 0,
                 device: str | torch.device = "auto",
                 observation_space: spaces.Space | None = None,
                 action_space: spaces.Space | None = None):
        self.env, self.cell, self.seed = env, cell, seed
        self.config = cfg = config or DreamerConfig()
        self.observation_space = observation_space or env.observation_space
        self.action_space = action_space or env.action_space
        if not (isinstance(self.observation_space, spaces.Box)
                and len(self.observation_space.shape) == 1):
            raise ValueError(f"needs a flat Box observation space, got {self.observation_space}")
        self.discrete = isinstance(self.action_space, spaces.Discrete)
        if not self.discrete and not (isinstance(self.action_space, spaces.Box)
                                      and np.isfinite(self.action_space.low).all()
                                      and np.isfinite(self.action_space.high).all()):
            raise ValueError(f"needs Discrete or bounded Box actions, got {self.action_space}")
        self.obs_size = self.observation_space.shape[0]
        self.action_size = (int(self.action_space.n) if self.discrete
                            else int(np.prod(self.action_space.shape)))
        self.device = _resolve_device(device)
        with torch.random.fork_rng(devices=[]):  # seeded init; the caller's RNG is untouched
            torch.manual_seed(seed)
            self.world_model = WorldModel(self.obs_size, self.action_size, cell,
                                          cfg).to(self.device)
            self.behavior = ActorCritic(self.world_model.feat_size, self.action_size,
                                        self.discrete, cfg).to(self.device)
        b = self.behavior
        self.optimizers = {
            "world_model": torch.optim.Adam(self.world_model.parameters(), cfg.model_lr,
                                            eps=cfg.model_eps),
            "actor": torch.optim.Adam(b.actor.parameters(), cfg.actor_lr, eps=cfg.ac_eps),
            "critic": torch.optim.Adam(b.critic.parameters(), cfg.critic_lr, eps=cfg.ac_eps)}
        self.replay = SequenceReplay(cfg.buffer_size, self.obs_size, self.action_size)
        self.num_timesteps, self.num_updates, self._train_credit = 0, 0, 0.0
        self.episode_returns: list[float] = []
        self.episode_lengths: list[int] = []
        self.metrics: dict[str, float] = {}
        self.set_random_seed(seed)

    def set_random_seed(self, seed: int) -> None:
        """Reseed the agent's generators (torch: latents and actions; numpy: replay and
        random actions) and the next environment reset; the current episode is dropped."""
        self._gen = torch.Generator(self.device).manual_seed(seed)
        self._rng = np.random.default_rng(seed)
        self._reset_seed: int | None = seed
        self._episode: dict[str, Any] | None = None  # the env episode in progress

    # -- acting -----------------------------------------------------------------------
    def _initial(self, n: int) -> tuple[Tensor, Tensor, Tensor]:
        state, z = self.world_model.rssm.initial(n, self.device)
        return state, z, torch.zeros(n, self.action_size, device=self.device)

    @torch.no_grad()
    def _act(self, obs: np.ndarray, state: Tensor, z: Tensor, prev_action: Tensor,
             is_first: np.ndarray, deterministic: bool) -> tuple[Tensor, Tensor, Tensor]:
        """Filter ``obs [N, O]`` into the latent and pick actions ``[N, A]`` (agent space)."""
        obs_t = torch.as_tensor(obs, dtype=torch.float32, device=self.device)
        first = torch.as_tensor(is_first, dtype=torch.bool, device=self.device)
        out = self.world_model.rssm.obs_step(state, z, prev_action,
                                             self.world_model.embed(obs_t), first, self._gen,
                                             mode=deterministic)
        dist = self.behavior.dist(self.world_model.feat(out["deter"], out["z"]))
        action = dist.mode() if deterministic else dist.sample(self._gen)
        return action, out["state"], out["z"]

    def _to_env(self, action: Tensor) -> np.ndarray:
        a = action.cpu().numpy()
        if self.discrete:
            return a.argmax(-1) + int(self.action_space.start)
        low, high = self.action_space.low.ravel(), self.action_space.high.ravel()
        env_a = low + (np.clip(a, -1, 1) + 1) / 2 * (high - low)
        return env_a.reshape(-1, *self.action_space.shape).astype(self.action_space.dtype)

    def _random_action(self) -> Tensor:
        if self.discrete:
            a = np.eye(self.action_size, dtype=np.float32)[self._rng.integers(self.action_size)]
        else:
            a = self._rng.uniform(-1, 1, self.action_size).astype(np.float32)
        return torch.as_tensor(a, device=self.device).unsqueeze(0)

    def predict(self, observation: np.ndarray, state: tuple[np.ndarray, np.ndarray] | None = None,
                episode_start: np.ndarray | bool | None = None, deterministic: bool = False
                ) -> tuple[np.ndarray | int, tuple[np.ndarray, np.ndarray]]:
        """SB3's recurrent protocol. ``state`` is the ``(latent, previous action)`` pair
        returned by the previous call (latent = cell state and stochastic sample,
        concatenated); ``None``, or ``episode_start`` true for a row, starts afresh.
        ``observation`` is one observation (the action comes back with the action space's
        shape and dtype, an ``int`` for ``Discrete``) or a batch ``[N, O]``.
        ``deterministic`` takes the most likely latent and action."""
        obs = np.asarray(observation, dtype=np.float32)
        single = obs.shape == self.observation_space.shape
        obs = obs.reshape(-1, self.obs_size)
        n = obs.shape[0]
        if state is None:
            cell_state, z, prev = self._initial(n)
            first = np.ones(n, bool)
        else:
            latent, prev_np = (torch.as_tensor(s, dtype=torch.float32, device=self.device)
                               for s in state)
            cell_state, z = latent.split([self.world_model.rssm.state_size,
                                          self.world_model.rssm.stoch_size], -1)
            prev = prev_np
            first = np.zeros(n, bool)
        if episode_start is not None:
            first = first | np.broadcast_to(np.asarray(episode_start, bool).reshape(-1), n)
        action, cell_state, z = self._act(obs, cell_state, z, prev, first, deterministic)
        new_state = (torch.cat([cell_state, z], -1).cpu().numpy(), action.cpu().numpy())
        env_action = self._to_env(action)
        if single:
            return (int(env_action[0]) if self.discrete else env_action[0]), new_state
        return env_action, new_state

    def _from_env(self, actions: np.ndarray) -> np.ndarray:
        """Env-space actions ``[..., *action_shape]`` → the agent's encoding ``[..., A]``."""
        if self.discrete:
            index = np.asarray(actions, int) - int(self.action_space.start)
            return np.eye(self.action_size, dtype=np.float32)[index]
        low, high = self.action_space.low.ravel(), self.action_space.high.ravel()
        a = np.asarray(actions, np.float32).reshape(*np.shape(actions)[:-1], -1)
        return (2 * (a - low) / (high - low) - 1).astype(np.float32)

    def open_loop(self, obs: np.ndarray, actions: np.ndarray, context: int,
                  deterministic: bool = True) -> np.ndarray:
        """Imagined vs real: observe ``obs[:context]`` of a trajectory, then predict the
        rest open loop from its actions (``actions[t]`` taken at ``obs[t]``, env space).
        ``obs [T, O]`` or a batch ``[B, T, O]``; returns predictions of the same shape
        (reconstructions for the context steps). See ``WorldModel.open_loop``."""
        obs = np.asarray(obs, np.float32)
        single = obs.ndim == 2
        obs, actions = (obs[None], np.asarray(actions)[None]) if single else (obs, actions)
        enc = self._from_env(actions)
        prev = np.concatenate([np.zeros_like(enc[:, :1]), enc[:, :-1]], 1)  # replay layout
        first = np.zeros(obs.shape[:2], bool)
        pred = self.world_model.open_loop(
            *(torch.as_tensor(x, device=self.device) for x in (obs, prev, first)), context,
            self._gen, mode=deterministic).cpu().numpy()
        return pred[0] if single else pred

    # -- learning ---------------------------------------------------------------------
    def _start_episode(self) -> None:
        obs, _ = self.env.reset(seed=self._reset_seed)
        self._reset_seed = None
        self.replay.add(obs, np.zeros(self.action_size, np.float32), 0.0, True, False)
        self._episode = {"obs": obs, "latent": self._initial(1), "first": True,
                         "return": 0.0, "length": 0}

    def _batch(self) -> dict[str, Tensor]:
        data = self.replay.sample(self.config.batch_size, self.config.seq_len, self._rng)
        return {k: torch.as_tensor(v, device=self.device) for k, v in data.items()}

    def _grads(self, name: str, loss: Tensor, module: nn.Module, clip: float,
               retain_graph: bool = False) -> None:
        """The gradient of ``loss`` on ``module``'s parameters alone (``autograd.grad``:
        no other module's gradient is computed), clipped to norm ``clip``."""
        params = [p for p in module.parameters() if p.requires_grad]
        grads = torch.autograd.grad(loss, params, retain_graph=retain_graph, allow_unused=True)
        for p, g in zip(params, grads, strict=True):
            p.grad = g
        self.metrics[f"{name}_grad_norm"] = float(nn.utils.clip_grad_norm_(params, clip))

    def train_step(self) -> dict[str, float]:
        """One update of world model, actor and critic on a replayed batch."""
        cfg, wm, b = self.config, self.world_model, self.behavior
        batch = self._batch()
        wm_loss, post, metrics = wm.loss(batch, self._gen)
        self._grads("world_model", wm_loss, wm, cfg.model_clip)
        self.optimizers["world_model"].step()
        start = {k: post[k].detach().flatten(0, 1) for k in ("deter", "state", "z")}
        start_cont = 1.0 - batch["is_terminal"].flatten().float()
        actor_loss, critic_loss, ac_metrics = b.losses(wm, start, start_cont, self._gen)
        self._grads("actor", actor_loss, b.actor, cfg.ac_clip, retain_graph=True)
        self._grads("critic", critic_loss, b.critic, cfg.ac_clip)  # the losses share a graph
        self.optimizers["actor"].step()
        self.optimizers["critic"].step()
        b.update_slow_critic()
        self.num_updates += 1
        self.metrics.update(metrics | ac_metrics)
        return self.metrics

    def learn(self, total_timesteps: int, callback: Callback | None = None,
              progress_bar: bool = False) -> DreamerV3:
        """``total_timesteps`` more env steps (from ``num_timesteps``; an episode in progress
        carries on). ``callback(locals_dict)`` runs after every step with keys ``model``,
        ``num_timesteps``, ``obs``, ``reward``, ``terminated``, ``truncated``, ``info`` and
        ``episode`` (``{"r": return, "l": length}`` when an episode just ended, else
        ``None``); returning ``False`` stops training."""
        if self.env is None:
            raise ValueError("this agent has no environment: pass env= to load()")
        cfg, end = self.config, self.num_timesteps + total_timesteps
        per_step = cfg.train_ratio / (cfg.batch_size * cfg.seq_len)
        bar = None
        if progress_bar:
            from tqdm.auto import tqdm
            bar = tqdm(total=total_timesteps, desc=f"DreamerV3-{self.cell}")
        while self.num_timesteps < end:
            if self._episode is None:
                self._start_episode()
            ep = self._episode
            action, state, z = self._act(ep["obs"][None], *ep["latent"],
                                         np.array([ep["first"]]), deterministic=False)
            if self.num_timesteps < cfg.learning_starts:
                action = self._random_action()
            env_action = self._to_env(action)[0]
            obs, reward, terminated, truncated, info = self.env.step(
                int(env_action) if self.discrete else env_action)
            self.num_timesteps += 1
            ep["return"] += float(reward)
            ep["length"] += 1
            self.replay.add(obs, action[0].cpu().numpy(), float(reward), False, terminated)
            ep.update(obs=obs, latent=(state, z, action), first=False)
            episode = None
            if terminated or truncated:
                episode = {"r": ep["return"], "l": ep["length"]}
                self.episode_returns.append(ep["return"])
                self.episode_lengths.append(ep["length"])
                self._episode = None
            if self.num_timesteps >= cfg.learning_starts and len(self.replay) >= cfg.seq_len:
                self._train_credit += per_step
                while self._train_credit >= 1.0:
                    self.train_step()
                    self._train_credit -= 1.0
            if bar is not None:
                bar.update(1)
            keep_going = callback(dict(model=self, num_timesteps=self.num_timesteps, obs=obs,
                                       reward=reward, terminated=terminated,
                                       truncated=truncated, info=info, episode=episode)
                                  ) if callback is not None else None
            if keep_going is False:
                break
        if bar is not None:
            bar.close()
        return self

    # -- checkpoints ------------------------------------------------------------------
    def save(self, path: str | Path) -> None:
        """Weights, optimiser states, return normaliser, config, cell, counters and RNG
        states, to exactly ``path`` (``torch.save``). The replay buffer is separate."""
        torch.save({
            "cell": self.cell, "config": asdict(self.config), "seed": self.seed,
            "observation_space": self.observation_space, "action_space": self.action_space,
            "world_model": self.world_model.state_dict(), "behavior": self.behavior.state_dict(),
            "optimizers": {k: o.state_dict() for k, o in self.optimizers.items()},
            "num_timesteps": self.num_timesteps, "num_updates": self.num_updates,
            "train_credit": self._train_credit, "episode_returns": self.episode_returns,
            "episode_lengths": self.episode_lengths, "device_type": self.device.type,
            "torch_rng": self._gen.get_state(), "numpy_rng": self._rng.bit_generator.state,
        }, path)

    @classmethod
    def load(cls, path: str | Path, env: gym.Env | None = None,
             device: str | torch.device = "auto") -> DreamerV3:
        """The agent saved at ``path``, attached to ``env`` (needed to ``learn`` on). Its
        generators continue where they were, unless it moves between CPU and GPU (then
        they are reseeded from the seed and the step)."""
        data = torch.load(path, map_location="cpu", weights_only=False)
        names = {f.name for f in fields(DreamerConfig)}
        config = DreamerConfig(**{k: v for k, v in data["config"].items() if k in names})
        agent = cls(env, data["cell"], config, data["seed"], device,
                    observation_space=data["observation_space"],
                    action_space=data["action_space"])
        if env is not None and (env.observation_space.shape != agent.observation_space.shape
                                or env.action_space != agent.action_space):
            raise ValueError("env's spaces differ from the ones the agent was trained on")
        agent.world_model.load_state_dict(data["world_model"])
        agent.behavior.load_state_dict(data["behavior"])
        for k, opt in agent.optimizers.items():
            opt.load_state_dict(data["optimizers"][k])
        agent.num_timesteps, agent.num_updates = data["num_timesteps"], data["num_updates"]
        agent._train_credit = data["train_credit"]
        agent.episode_returns, agent.episode_lengths = (list(data["episode_returns"]),
                                                        list(data["episode_lengths"]))
        if data["device_type"] == agent.device.type:
            agent._gen.set_state(data["torch_rng"])
            agent._rng.bit_generator.state = data["numpy_rng"]
            agent._reset_seed = agent.seed + agent.num_timesteps  # the episode was not saved
        else:
            agent.set_random_seed(agent.seed + agent.num_timesteps)
        return agent

    def save_replay_buffer(self, path: str | Path) -> None:
        self.replay.save(Path(path))

    def load_replay_buffer(self, path: str | Path) -> None:
        self.replay.load(Path(path))
