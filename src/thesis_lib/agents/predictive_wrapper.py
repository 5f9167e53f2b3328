"""SAC's observation with the predictor's look-ahead appended (thesis §7.3, Algorithm 1).

:class:`PredictiveHorizonWrapper` keeps the last ``W`` entries ``(s, a, done)`` of the
episode. At every step (and at reset), for the current observation ``s_t``:

1. the policy gives an action ``a_t`` and its entropy ``E`` (``policy_fn``, set by
   :meth:`~PredictiveHorizonWrapper.attach` once the SAC model exists, since the model is
   built on this wrapper's observation space);
2. ``T = horizon_rule(E)`` (:class:`~thesis_lib.agents.horizon.AdaptiveHorizon` for the
   thesis' method, :class:`~thesis_lib.agents.horizon.FixedHorizon` for the baselines);
3. ``n_candidates`` actions ``a_t + N(0, noise_std²)``, clipped to the action space;
4. each candidate rolled ``T`` steps through the predictor, held constant over the horizon
   (``candidate_plan="hold"``, Algorithm 1's ``f(ŝ_{t+k-1}, a_i)``);
5. the observation becomes ``[s_t | ŝ^1_{t+T} | … | ŝ^n_{t+T}]``: its size does not depend on
   ``T``.

Decisions, each a named parameter:

- ``policy_input="previous"``: the policy in step 1 sees ``s_t`` with the *previous* step's
  predictions appended (the current ones do not exist yet); ``"repeat"`` appends ``s_t``
  repeated instead. At the start of an episode both use the repeat.
- ``deterministic=True``: the candidates are centred on the policy's mean action.
- ``noise_std=0.1`` in action units; ``n_candidates=4``; ``include_policy_action=False``
  (all candidates noisy, as the thesis' Fig 7.2 reads; ``True`` keeps candidate 1 exact).
- ``clip_predictions=True``: predicted states are clipped to the env's observation bounds,
  so every observation lies in ``observation_space``.
- Placeholder: until ``policy_fn`` is set and the predictor has made ``min_train_steps``
  gradient steps, the appended part is ``s_t`` repeated ``n_candidates`` times;
  ``info["horizon"]`` is then 0 (no prediction) and the step is not counted in
  ``horizon_counts``.

``info["horizon"]`` and ``info["entropy"]`` hold each step's horizon and entropy (the reset's
are in ``last_horizon`` / ``last_entropy``); ``horizon_counts`` counts the horizons used
(reset and step, for the horizon-usage figure); ``timing`` the wall time of the predictor
part (candidates + rollouts), per predicted step. ``agent_seconds`` adds up all the time
``step``/``reset`` spend acting for the agent (the policy call, the entropy and the
look-ahead), so that an evaluation can count it as inference, not simulation.
"""

from __future__ import annotations

import time
from collections import Counter, deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces

from thesis_lib.agents.entropy import act_with_entropy, actor_entropy, entropy_estimator
from thesis_lib.agents.horizon import SET_B, AdaptiveHorizon
from thesis_lib.agents.predictor import SequencePredictor

PolicyFn = Callable[[np.ndarray], tuple[np.ndarray, float]]
#: The thesis' rule: set B, Table 7.1.
DEFAULT_RULE = AdaptiveHorizon(SET_B)
POLICY_INPUTS = ("previous", "repeat")
CANDIDATE_PLANS = ("hold",)


@dataclass
class InferenceTiming:
    """Wall time of the predictor part of the wrapper (candidates and rollouts)."""

    total_s: float = 0.0
    steps: int = 0

    @property
    def per_step_s(self) -> float:
        return self.total_s / self.steps if self.steps else 0.0

    def reset(self) -> None:
        self.total_s, self.steps = 0.0, 0


class PredictiveHorizonWrapper(gym.Wrapper):
    """Append ``n_candidates`` predicted states at horizon ``T = horizon_rule(entropy)``."""

    def __init__(self, env: gym.Env, predictor: SequencePredictor,
                 horizon_rule: Callable[[float], int] = DEFAULT_RULE, *,
                 n_candidates: int = 4, noise_std: float = 0.1,
                 candidate_plan: str = "hold", include_policy_action: bool = False,
                 policy_input: str = "previous", deterministic: bool = True,
                 entropy_name: str = "gaussian", min_train_steps: int = 0,
                 clip_predictions: bool = True, policy_fn: PolicyFn | None = None,
                 seed: int | None = None):
        super().__init__(env)
        obs_sp, act_sp = env.observation_space, env.action_space
        if not (isinstance(obs_sp, spaces.Box) and len(obs_sp.shape) == 1):
            raise ValueError(f"needs a flat Box observation space, not {obs_sp}")
        if not (isinstance(act_sp, spaces.Box) and len(act_sp.shape) == 1):
            raise ValueError(f"needs a flat Box (continuous) action space, not {act_sp}")
        if (predictor.state_dim, predictor.action_dim) != (obs_sp.shape[0], act_sp.shape[0]):
            raise ValueError(f"predictor is for state {predictor.state_dim} / action "
                             f"{predictor.action_dim}, env has {obs_sp.shape[0]} / "
                             f"{act_sp.shape[0]}")
        if candidate_plan not in CANDIDATE_PLANS:
            raise ValueError(f"unknown candidate_plan {candidate_plan!r}; valid: "
                             f"{', '.join(CANDIDATE_PLANS)}")
        if policy_input not in POLICY_INPUTS:
            raise ValueError(f"unknown policy_input {policy_input!r}; valid: "
                             f"{', '.join(POLICY_INPUTS)}")
        if n_candidates < 1:
            raise ValueError(f"n_candidates must be at least 1, not {n_candidates}")
        entropy_estimator(entropy_name)  # fail early on an unknown name
        self.predictor, self.horizon_rule = predictor, horizon_rule
        self.n_candidates, self.noise_std = n_candidates, noise_std
        self.candidate_plan, self.include_policy_action = candidate_plan, include_policy_action
        self.policy_input, self.deterministic = policy_input, deterministic
        self.entropy_name, self.min_train_steps = entropy_name, min_train_steps
        self.clip_predictions, self.policy_fn = clip_predictions, policy_fn
        self.rng = np.random.default_rng(seed)
        n = 1 + n_candidates
        self.observation_space = spaces.Box(np.tile(obs_sp.low, n), np.tile(obs_sp.high, n),
                                            dtype=np.float32)
        self._history: deque[np.ndarray] = deque(maxlen=predictor.window - 1)
        self._obs: np.ndarray | None = None
        self._appended: np.ndarray | None = None
        self.horizon_counts: Counter[int] = Counter()
        self.timing = InferenceTiming()
        self.agent_seconds = 0.0
        self.last_horizon, self.last_entropy = 0, float("nan")

    # -- the policy ------------------------------------------------------------------------
    def attach(self, model: Any) -> PredictiveHorizonWrapper:
        """Use an SB3 SAC model (built on this wrapper) as ``policy_fn``: ``model.predict``
        for the action, the ``entropy_name`` estimator for the entropy."""
        estimate = entropy_estimator(self.entropy_name)

        def policy_fn(obs: np.ndarray) -> tuple[np.ndarray, float]:
            if estimate is actor_entropy:  # one actor pass for both (the same numbers)
                action, entropy = act_with_entropy(model, obs, self.deterministic)
            else:
                action, _ = model.predict(obs, deterministic=self.deterministic)
                entropy = estimate(model, obs)
            return np.asarray(action, dtype=np.float32), float(entropy)

        self.policy_fn = policy_fn
        return self

    @property
    def predicting(self) -> bool:
        return self.policy_fn is not None and \
            int(self.predictor.n_updates) >= self.min_train_steps

    # -- gym API ---------------------------------------------------------------------------
    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self._history.clear()
        self._appended = None
        out = self._observe(obs)
        info = {**info, "horizon": self.last_horizon, "entropy": self.last_entropy}
        return out, info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        a = np.asarray(action, dtype=np.float32).reshape(-1)
        self._history.append(np.concatenate([self._obs, a, [0.0]]).astype(np.float32))
        out = self._observe(obs)
        info = {**info, "horizon": self.last_horizon, "entropy": self.last_entropy}
        return out, reward, terminated, truncated, info

    # -- the look-ahead --------------------------------------------------------------------
    def _observe(self, obs: np.ndarray) -> np.ndarray:
        self._obs = np.asarray(obs, dtype=np.float32).reshape(-1)
        repeat = np.tile(self._obs, self.n_candidates)
        if not self.predicting:
            self.last_horizon, self.last_entropy = 0, float("nan")
            self._appended = repeat
            return np.concatenate([self._obs, repeat])
        start = time.perf_counter()
        prev = self._appended if self.policy_input == "previous" and \
            self._appended is not None else repeat
        action, entropy = self.policy_fn(np.concatenate([self._obs, prev]))
        horizon = int(self.horizon_rule(entropy))
        t0 = time.perf_counter()
        preds = self.predict_candidates(action, horizon)
        t1 = time.perf_counter()
        self.timing.total_s += t1 - t0
        self.timing.steps += 1
        self.agent_seconds += t1 - start
        self.horizon_counts[horizon] += 1
        self.last_horizon, self.last_entropy = horizon, float(entropy)
        self._appended = preds.reshape(-1)
        return np.concatenate([self._obs, self._appended])

    def candidates(self, action: np.ndarray) -> np.ndarray:
        """``[n_candidates, A]``: the action plus Gaussian noise, clipped to the space."""
        sp = self.env.action_space
        a = np.asarray(action, dtype=np.float32).reshape(1, -1)
        noise = self.rng.normal(0.0, self.noise_std, (self.n_candidates, a.shape[1]))
        if self.include_policy_action:
            noise[0] = 0.0
        return np.clip(a + noise, sp.low, sp.high).astype(np.float32)

    def predict_candidates(self, action: np.ndarray, horizon: int) -> np.ndarray:
        """``[n_candidates, S]``: ``ŝ_{t+T}`` for each candidate held for ``horizon`` steps."""
        cand = self.candidates(action)
        current = np.concatenate([self._obs, np.zeros(cand.shape[1] + 1, np.float32)])
        window = np.stack([*self._history, current])  # the current entry's action is set below
        w = torch.as_tensor(window).unsqueeze(0).expand(self.n_candidates, -1, -1)
        acts = torch.as_tensor(cand).unsqueeze(1).expand(-1, horizon, -1)
        if self.predictor.training:  # eval() walks every submodule: only when needed
            self.predictor.eval()
        preds = self.predictor.rollout(w, acts)[:, -1].numpy()
        if self.clip_predictions:
            sp = self.env.observation_space
            preds = np.clip(preds, sp.low, sp.high)
        return preds.astype(np.float32)

    def horizon_usage(self) -> dict[int, float]:
        """Fraction of predicted steps that used each horizon."""
        n = sum(self.horizon_counts.values())
        return {h: c / n for h, c in sorted(self.horizon_counts.items())} if n else {}
