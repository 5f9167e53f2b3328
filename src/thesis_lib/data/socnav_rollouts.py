"""Random-policy episodes of a social-navigation configuration, the training data of the
world models (thesis §2.6, §5.2: 1,000 episodes of SocNavGym-v1) and of the Table 6.9
predictors (§6.4.8).

    spec = RolloutSpec(config=replace(SOCNAV_V1, n_humans=(4, 4), max_humans=4).as_dict(),
                       episodes=200)
    data = load(spec)          # built once into data/cache/socnav_rollouts/<key>.npz
    x, y = data.windows(16)    # [m, 16, obs + action] inputs, [m, 16, obs] next states

Episodes are stored flat (``obs[i]`` is the observation before ``actions[i]``, and
``next_obs[i]`` the one after), with ``episode[i]`` saying which episode a step belongs
to. The cache is a :class:`~thesis_lib.foundation.cache.CachedRun`: its key hashes the spec and the
sources this module imports (the env's included), so a changed config, seed or engine
rebuilds.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from thesis_lib.data._common import CACHE_DIR
from thesis_lib.envs.socnav import SocNavConfig, SocNavEnv
from thesis_lib.foundation.cache import CachedRun, run_key
from thesis_lib.foundation.outputs import atomic_write


@dataclass(frozen=True)
class RolloutSpec:
    """``episodes`` random-policy episodes of ``config`` (a :class:`SocNavConfig` as a
    dict of field values), seeded from ``seed``. The policy draws uniformly from the
    action space; a discrete action is held for ``hold`` steps so the robot covers ground
    (1: a fresh action every step)."""

    config: dict[str, Any] = field(default_factory=dict)
    episodes: int = 1_000
    seed: int = 0
    hold: int = 1

    def __post_init__(self) -> None:
        SocNavConfig(**self.config)  # refuses an invalid config before any compute
        if self.episodes < 1 or self.hold < 1:
            raise ValueError(f"episodes and hold must be >= 1, got {self.episodes}, "
                             f"{self.hold}")

    @property
    def socnav_config(self) -> SocNavConfig:
        return SocNavConfig(**self.config)

    def key(self) -> str:
        """The cache key: the spec's fields and the sources this module imports."""
        return run_key(asdict(self), [__name__])


@dataclass
class Rollouts:
    spec: RolloutSpec
    obs: np.ndarray       # [n, obs_size] float32, before the action
    actions: np.ndarray   # [n, action_size] float32 (discrete: one-hot of 4)
    next_obs: np.ndarray  # [n, obs_size] float32, after it
    episode: np.ndarray   # [n] int, the episode of each step
    outcomes: list[str]   # one per episode
    path: Path | None = None

    @property
    def n_episodes(self) -> int:
        return len(self.outcomes)

    def windows(self, length: int, episodes: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
        """Every run of ``length`` consecutive steps inside one episode: inputs
        ``[m, length, obs + action]`` (observation and the action taken from it) and
        targets ``[m, length, obs]`` (the observation after each step). ``episodes``
        restricts to those episode indices (for train/test splits)."""
        keep = np.ones(len(self.episode), bool) if episodes is None else np.isin(
            self.episode, episodes)
        x = np.concatenate([self.obs, self.actions], axis=1)
        starts = [i for i in range(len(self.episode) - length + 1)
                  if keep[i] and self.episode[i] == self.episode[i + length - 1]]
        idx = np.asarray(starts, int)[:, None] + np.arange(length)[None]
        if not len(starts):
            raise ValueError(f"no episode has {length} steps: use shorter windows or a "
                             "config whose episodes last longer")
        return x[idx], self.next_obs[idx]

    def split(self, test_share: float = 0.2, min_length: int = 1
              ) -> tuple[np.ndarray, np.ndarray]:
        """Episode indices for training and testing, split by episode (not by step). The
        test episodes are drawn among those of at least ``min_length`` steps (so a test
        set of windows that long is never empty by chance); the default takes any."""
        rng = np.random.default_rng([self.spec.seed, 2])
        order = rng.permutation(self.n_episodes)
        n_test = max(1, round(test_share * self.n_episodes))
        lengths = np.bincount(self.episode, minlength=self.n_episodes)
        eligible = order[lengths[order] >= min_length]
        if not len(eligible):
            raise ValueError(f"no episode has {min_length} steps: use shorter windows or "
                             "more episodes")
        test = eligible[:n_test]
        return np.sort(np.setdiff1d(order, test)), np.sort(test)


def one_hot(actions: np.ndarray, n: int = 4) -> np.ndarray:
    return np.eye(n, dtype=np.float32)[np.asarray(actions, int)]


def build(spec: RolloutSpec) -> Rollouts:
    env = SocNavEnv(spec.socnav_config)
    rng = np.random.default_rng([spec.seed, 1])
    discrete = env.cfg.action == "discrete"
    obs_l, act_l, next_l, ep_l, outcomes = [], [], [], [], []
    for e in range(spec.episodes):
        obs, _ = env.reset(seed=int(rng.integers(1 << 31)))
        t, done = 0, False
        while not done:
            if t % spec.hold == 0:
                a = rng.integers(4) if discrete else rng.uniform(-1, 1, 2).astype(np.float32)
            nxt, _, terminated, truncated, info = env.step(a)
            obs_l.append(obs)
            act_l.append(one_hot([a])[0] if discrete else a)
            next_l.append(nxt)
            ep_l.append(e)
            obs, t, done = nxt, t + 1, terminated or truncated
        outcomes.append(info["outcome"])
    return Rollouts(spec, np.asarray(obs_l, np.float32), np.asarray(act_l, np.float32),
                    np.asarray(next_l, np.float32), np.asarray(ep_l), outcomes)


def load(spec: RolloutSpec, cache_dir: Path | None = None) -> Rollouts:
    """The episodes of ``spec``, from the cache or simulated now (and cached)."""
    run = CachedRun(Path(cache_dir or CACHE_DIR / "socnav_rollouts") / spec.key(),
                    asdict(spec), [__name__])
    path = run.path(".npz")
    with run.locked():
        if run.finished(".npz"):
            z = np.load(path)
            return Rollouts(spec, z["obs"], z["actions"], z["next_obs"], z["episode"],
                            z["outcomes"].tolist(), path)
        run.begin((".npz",))
        data = build(spec)
        arrays = {"obs": data.obs, "actions": data.actions, "next_obs": data.next_obs,
                  "episode": data.episode, "outcomes": np.asarray(data.outcomes)}
        atomic_write(path, lambda p: np.savez_compressed(p.open("wb"), **arrays))
        run.finish()
    data.path = path
    return data
