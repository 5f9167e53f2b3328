"""The three FallingBall datasets of thesis §6.3: ``full``, ``balanced``, ``unbalanced``.

Free fall dominates raw trajectories, so the thesis rebalances them. The rules here are
**decisions of ours** (the author's code does not contain them), stated once:

- ``full``: every non-overlapping window of ``window`` = 17 observations of ``episodes``
  episodes (20,000 at the ``full`` budget; 29 windows per 501-observation episode).
- The two subsets are built, as §6.3 says, from ``subset`` **episodes** (14,700 at
  ``full``) drawn from the full set; both use the same episodes, so they differ only in
  the balancing:
  - ``unbalanced``: every window of those episodes — the control;
  - ``balanced``: as many *bounce* windows (the ball bounces at some step inside the
    window) as *free-fall* windows from those episodes: all of the rarer kind, and as many
    of the other drawn without replacement. So it is smaller than ``unbalanced`` (about
    half at these dynamics). ``balance_by="velocity_sign"`` splits by the sign of ``vy``
    at the window's start instead (the thesis' wording; it does not isolate bounces).
- ``subset_unit="windows"`` is our earlier reading: each subset holds ``subset`` windows
  (half bounce, half free fall in the balanced one) drawn from all the full set's windows.

A window's first ``window - 1`` observations are the input; the model predicts what comes
next (see :mod:`thesis_lib.experiments.ch6_falling_ball`). Evaluation uses separate
``test_episodes``.

Built once into ``data/cache/falling_ball/<key>.npz`` (a compressed NumPy archive) and
reused (a :class:`~thesis_lib.foundation.cache.CachedRun`); the key hashes the spec and the sources
this module imports (the simulation included), so changing either rebuilds.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from thesis_lib.data._common import CACHE_DIR
from thesis_lib.envs.falling_ball import EPISODE_STEPS, VY0, Y0_RANGE, X, step_dynamics
from thesis_lib.foundation.cache import CachedRun, run_key
from thesis_lib.foundation.outputs import atomic_write
from thesis_lib.foundation.settings import Settings

DATASETS = ("balanced", "unbalanced", "full")
BALANCE_RULES = ("bounce", "velocity_sign")
SUBSET_UNITS = ("episodes", "windows")


@dataclass(frozen=True)
class FallingBallSpec(Settings):
    """The FallingBall datasets (thesis §6.3); the defaults are the thesis' sizes."""

    episodes: int = 20_000
    """simulated episodes of the full set"""
    subset: int = 14_700
    """size of the balanced and the unbalanced subset, counted in ``subset_unit``"""
    subset_unit: str = "episodes"
    """'episodes' (§6.3: the subsets come from that many episodes) or 'windows' (our earlier
    reading: each subset holds that many windows)"""
    test_episodes: int = 1_000
    """simulated test episodes, apart from the training ones"""
    window: int = 17
    """observations per window: the context and the one to predict"""
    seed: int = 0
    """the data's seed (model seeds are separate)"""
    balance_by: str = "bounce"
    """how the balanced set is balanced: 'bounce' (our reading) or 'velocity_sign'"""

    def __post_init__(self):
        if self.balance_by not in BALANCE_RULES:
            raise ValueError(f"balance_by must be one of {BALANCE_RULES}, not "
                             f"{self.balance_by!r}")
        if self.subset_unit not in SUBSET_UNITS:
            raise ValueError(f"subset_unit must be one of {SUBSET_UNITS}, not "
                             f"{self.subset_unit!r}")
        if self.subset <= 0 or (self.subset_unit == "windows" and self.subset % 2):
            raise ValueError(f"subset must be a positive number (of windows: even, half "
                             f"bounce, half free fall), not {self.subset}")
        if self.subset_unit == "episodes" and self.subset > self.episodes:
            raise ValueError(f"subset {self.subset} exceeds the {self.episodes} episodes of "
                             "the full set. Fix: more episodes or a smaller subset.")
        if not 2 <= self.window <= EPISODE_STEPS + 1:
            raise ValueError(f"window must be in [2, {EPISODE_STEPS + 1}], not {self.window}")

    def key(self) -> str:
        """The cache key: the spec's fields and the sources this module imports."""
        return run_key(asdict(self), [__name__])


def simulate(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` episodes at once: observations ``[n, 501, 3]`` (float32, reset included) and
    ``bounced[n, 501]`` (True where the step *into* that observation bounced).

    Same numbers as stepping ``FallingBall-v0`` (tested): float64 state, float32 output,
    ``y0`` drawn as ``env.reset`` draws it."""
    rng = np.random.default_rng(seed)
    y = rng.uniform(*Y0_RANGE, size=n)
    vy = np.full(n, VY0)
    obs = np.empty((n, EPISODE_STEPS + 1, 3), np.float32)
    bounced = np.zeros((n, EPISODE_STEPS + 1), bool)
    obs[:, 0] = np.stack([np.full(n, X), y, vy], axis=1)
    for t in range(1, EPISODE_STEPS + 1):
        y, vy, bounced[:, t] = step_dynamics(y, vy)
        obs[:, t, 0], obs[:, t, 1], obs[:, t, 2] = X, y, vy
    return obs, bounced


def windows(obs: np.ndarray, bounced: np.ndarray, length: int
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Non-overlapping windows ``[m, length, 3]``; whether each contains a bounce (a
    bounce on a step between two of its observations); and ``vy`` at its start."""
    per = obs.shape[1] // length
    w = obs[:, :per * length].reshape(-1, length, 3)
    b = bounced[:, :per * length].reshape(-1, length)[:, 1:].any(axis=1)
    return w, b, w[:, 0, 2]


def balanced_indices(is_a: np.ndarray, size: int | None, rng: np.random.Generator
                     ) -> np.ndarray:
    """``size // 2`` indices where ``is_a`` and ``size // 2`` where not, shuffled
    (``size=None``: as many of each as the rarer kind has)."""
    a, b = np.flatnonzero(is_a), np.flatnonzero(~is_a)
    half = min(len(a), len(b)) if size is None else size // 2
    if min(len(a), len(b)) < half or half == 0:
        raise ValueError(f"cannot balance {size or 'these'} windows: {len(a)} of one kind "
                         f"and {len(b)} of the other. Fix: more episodes or a larger subset.")
    idx = np.concatenate([rng.choice(a, half, replace=False), rng.choice(b, half, replace=False)])
    return rng.permutation(idx)


@dataclass
class FallingBallData:
    spec: FallingBallSpec
    windows: np.ndarray      # [m, window, 3], every window of the full dataset
    has_bounce: np.ndarray   # [m]
    subsets: dict[str, np.ndarray]  # dataset name → indices into ``windows``
    test_obs: np.ndarray     # [test_episodes, 501, 3]
    test_bounced: np.ndarray  # [test_episodes, 501]
    path: Path | None = None

    def dataset(self, name: str) -> np.ndarray:
        """The windows of ``name`` (one of :data:`DATASETS`)."""
        if name not in DATASETS:
            raise ValueError(f"unknown FallingBall dataset {name!r}; choose from {DATASETS}")
        return self.windows[self.subsets[name]]

    def bounce_share(self, name: str) -> float:
        return float(self.has_bounce[self.subsets[name]].mean())


def build(spec: FallingBallSpec) -> FallingBallData:
    obs, bounced = simulate(spec.episodes, spec.seed)
    w, has_bounce, vy0 = windows(obs, bounced, spec.window)
    rng = np.random.default_rng([spec.seed, 1])
    kind = has_bounce if spec.balance_by == "bounce" else vy0 < 0
    if spec.subset_unit == "episodes":
        per = len(w) // spec.episodes
        chosen = np.sort(rng.choice(spec.episodes, spec.subset, replace=False))
        pool = (chosen[:, None] * per + np.arange(per)).ravel()  # their windows
        subsets = {"balanced": pool[balanced_indices(kind[pool], None, rng)],
                   "unbalanced": rng.permutation(pool)}
    else:
        if spec.subset > len(w):
            raise ValueError(f"subset {spec.subset} exceeds the {len(w)} windows of "
                             f"{spec.episodes} episodes. Fix: more episodes or a smaller "
                             "subset.")
        subsets = {"balanced": balanced_indices(kind, spec.subset, rng),
                   "unbalanced": rng.choice(len(w), spec.subset, replace=False)}
    subsets["full"] = rng.permutation(len(w))
    test_obs, test_bounced = simulate(spec.test_episodes, spec.seed + 1_000_003)
    return FallingBallData(spec, w, has_bounce, subsets, test_obs, test_bounced)


def load(spec: FallingBallSpec, cache_dir: Path | None = None) -> FallingBallData:
    """The datasets of ``spec``, from the cache or built now (and cached)."""
    run = CachedRun(Path(cache_dir or CACHE_DIR / "falling_ball") / spec.key(), asdict(spec),
                    [__name__])
    path = run.path(".npz")
    with run.locked():
        if run.finished(".npz"):
            z = np.load(path)
            subsets = {name: z[f"subset_{name}"] for name in DATASETS}
            return FallingBallData(spec, z["windows"], z["has_bounce"], subsets, z["test_obs"],
                                   z["test_bounced"], path)
        run.begin((".npz",))
        data = build(spec)
        arrays = {"windows": data.windows, "has_bounce": data.has_bounce,
                  "test_obs": data.test_obs, "test_bounced": data.test_bounced,
                  **{f"subset_{k}": v for k, v in data.subsets.items()}}
        atomic_write(path, lambda p: np.savez_compressed(p.open("wb"), **arrays))
        run.finish()
    data.path = path
    return data
