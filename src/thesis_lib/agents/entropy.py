"""Entropy of a SAC actor at given observations (the input of the chapter-7 horizon rule).

Two estimators, chosen by name through :data:`ENTROPY_ESTIMATORS` /
:func:`entropy_estimator`:

- ``"gaussian"`` (the workbook's default, :func:`actor_entropy`): the closed-form entropy of
  the actor's diagonal Gaussian *before* the tanh squashing,
  ``Σ_i (log σ_i + ½ log 2πe)``, with ``log σ`` from ``actor.get_action_dist_params``
  (SB3 already clamps it to [-20, 2]). It can be negative; the horizon rule clips.
- ``"squashed_mc"`` (:func:`squashed_mc_entropy`): a Monte-Carlo estimate of the entropy of
  the tanh-squashed policy SAC actually samples from, ``-mean log π(a|s)`` over
  ``n_samples`` draws, with SB3's own squashed log-density (its ``epsilon`` included). It is
  the entropy in SB3's normalised action box [-1, 1]; an env whose actions span a wider
  box adds the constant ``Σ_i log(half-range_i)``, not included.

Both take one observation or a batch and return a NumPy array (0-d for one observation),
computed without gradients. Generalised state-dependent exploration (``use_sde``) is not
supported: its noise scale is not a per-state ``log σ``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import torch
from stable_baselines3 import SAC
from stable_baselines3.common.distributions import SquashedDiagGaussianDistribution

HALF_LOG_2PIE = 0.5 * math.log(2 * math.pi * math.e)
MC_SAMPLES = 64


def _dist_params(model: SAC, obs: np.ndarray) -> tuple[torch.Tensor, torch.Tensor, bool]:
    if model.use_sde:
        raise ValueError("entropy estimators do not support SAC with use_sde=True")
    obs_t, vectorized = model.policy.obs_to_tensor(obs)
    mean, log_std, _ = model.actor.get_action_dist_params(obs_t)
    return mean, log_std, vectorized


def _out(ent: torch.Tensor, vectorized: bool) -> np.ndarray:
    out = ent.detach().cpu().numpy().astype(np.float64)
    return out if vectorized else np.asarray(out[0])


@torch.no_grad()
def actor_entropy(model: SAC, obs: np.ndarray) -> np.ndarray:
    """Pre-squash diagonal Gaussian entropy ``Σ(log σ_i + ½ log 2πe)`` of SAC's actor."""
    _, log_std, vectorized = _dist_params(model, obs)
    return _out((log_std + HALF_LOG_2PIE).sum(dim=-1), vectorized)


@torch.no_grad()
def squashed_mc_entropy(model: SAC, obs: np.ndarray, n_samples: int = MC_SAMPLES) -> np.ndarray:
    """Monte-Carlo entropy of the tanh-squashed policy: ``-mean log π(a|s)``, ``n_samples``
    actions per observation (torch's global RNG; seed it for reproducibility)."""
    if n_samples < 1:
        raise ValueError(f"n_samples must be at least 1, not {n_samples}")
    mean, log_std, vectorized = _dist_params(model, obs)
    b, a = mean.shape
    dist = SquashedDiagGaussianDistribution(a)  # a fresh one: the actor's own is left alone
    dist.proba_distribution(mean.repeat(n_samples, 1), log_std.repeat(n_samples, 1))
    gauss = dist.distribution.sample()  # [k·B, A] pre-squash draws
    logp = dist.log_prob(torch.tanh(gauss), gaussian_actions=gauss)  # avoids atanh clipping
    return _out(-logp.view(n_samples, b).mean(dim=0), vectorized)


@torch.no_grad()
def act_with_entropy(model: SAC, obs: np.ndarray, deterministic: bool = True
                     ) -> tuple[np.ndarray, np.ndarray]:
    """``model.predict(obs, deterministic)[0]`` and :func:`actor_entropy` ``(model, obs)``
    from one actor pass: the same numbers, bit for bit, at half the cost (each of the two
    calls would convert the observation and run the actor on its own)."""
    policy = model.policy
    if policy.training:  # as predict does (it walks every submodule: only when needed)
        policy.set_training_mode(False)
    obs_t, vectorized = policy.obs_to_tensor(obs)
    if model.use_sde:
        raise ValueError("entropy estimators do not support SAC with use_sde=True")
    mean, log_std, kwargs = model.actor.get_action_dist_params(obs_t)
    actions = model.actor.action_dist.actions_from_params(mean, log_std,
                                                          deterministic=deterministic, **kwargs)
    actions = actions.cpu().numpy().reshape((-1, *policy.action_space.shape))
    if policy.squash_output:
        actions = policy.unscale_action(actions)
    else:
        actions = np.clip(actions, policy.action_space.low, policy.action_space.high)
    if not vectorized:
        actions = actions.squeeze(axis=0)
    return actions, _out((log_std + HALF_LOG_2PIE).sum(dim=-1), vectorized)


EntropyEstimator = Callable[[SAC, np.ndarray], np.ndarray]
ENTROPY_ESTIMATORS: dict[str, EntropyEstimator] = {
    "gaussian": actor_entropy,
    "squashed_mc": squashed_mc_entropy,
}


def entropy_estimator(name: str) -> EntropyEstimator:
    """The estimator registered as ``name``; ``ValueError`` naming the valid ones otherwise."""
    try:
        return ENTROPY_ESTIMATORS[name]
    except KeyError:
        raise ValueError(f"unknown entropy estimator {name!r}; valid: "
                         f"{', '.join(ENTROPY_ESTIMATORS)}") from None
