"""Chapter 7: the sequence predictor, its buffer and SB3 callback, the entropy estimators
and the predictive-horizon wrapper (small sizes throughout: window 8, hidden 32)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import SAC

import thesis_lib.envs  # noqa: F401  (registers LiteSocNavGym-v0)
from thesis_lib.agents.entropy import (
    ENTROPY_ESTIMATORS,
    HALF_LOG_2PIE,
    act_with_entropy,
    actor_entropy,
    entropy_estimator,
    squashed_mc_entropy,
)
from thesis_lib.agents.horizon import SET_B, AdaptiveHorizon, FixedHorizon
from thesis_lib.agents.predictive_wrapper import PredictiveHorizonWrapper
from thesis_lib.agents.predictor import (
    PredictorTrainer,
    SequenceBuffer,
    SequencePredictor,
    predictor_path,
    train_predictor,
)

W, H = 8, 32


def _predictor(env: gym.Env, **kw) -> SequencePredictor:
    torch.manual_seed(0)
    return SequencePredictor(env.observation_space.shape[0], env.action_space.shape[0],
                             window=W, hidden=H, **kw)


def _cycling_policy(env: gym.Env):
    """A stand-in policy: random actions, entropies sweeping [0, 2.5) (every Table 7.1 bin)."""
    rng = np.random.default_rng(0)
    state = {"k": 0}

    def fn(obs):
        state["k"] += 1
        return rng.uniform(env.action_space.low, env.action_space.high), (state["k"] * 0.37) % 2.5

    return fn


@pytest.mark.parametrize("env_id", ["LunarLander-v3", "LiteSocNavGym-v0"])
@pytest.mark.parametrize("rule", [FixedHorizon(1), FixedHorizon(8), AdaptiveHorizon(SET_B)],
                         ids=["fixed1", "fixed8", "adaptiveB"])
def test_observation_size_constant_across_horizons(env_id, rule):
    kw = {"continuous": True} if env_id == "LunarLander-v3" else {}
    env = gym.make(env_id, **kw)
    base = env.observation_space.shape[0]
    wrapper = PredictiveHorizonWrapper(env, _predictor(env), rule,
                                       policy_fn=_cycling_policy(env), seed=0)
    assert wrapper.observation_space.shape == (5 * base,)
    obs, info = wrapper.reset(seed=0)
    seen = {info["horizon"]}
    for _ in range(12):
        assert obs.shape == (5 * base,) and wrapper.observation_space.contains(obs)
        obs, _, term, trunc, info = wrapper.step(wrapper.action_space.sample())
        seen.add(info["horizon"])
        assert np.isfinite(info["entropy"])
        if term or trunc:
            obs, info = wrapper.reset()
    allowed = set(rule.horizons) if isinstance(rule, AdaptiveHorizon) else {rule.steps}
    assert seen <= allowed
    if isinstance(rule, AdaptiveHorizon):
        assert len(seen) >= 3  # the sweep of entropies really changed the horizon
    assert sum(wrapper.horizon_counts.values()) == wrapper.timing.steps == 13


def test_placeholder_before_attach_is_obs_repeated():
    env = gym.make("Pendulum-v1")
    wrapper = PredictiveHorizonWrapper(env, _predictor(env), FixedHorizon(2))
    obs, info = wrapper.reset(seed=1)
    assert np.array_equal(obs, np.tile(obs[:3], 5)) and info["horizon"] == 0
    wrapper.policy_fn = _cycling_policy(env)
    obs, *_, info = wrapper.step(wrapper.action_space.sample())
    assert info["horizon"] == 2 and not np.allclose(obs[3:6], obs[:3])


def test_candidate_actions_give_different_predictions():
    env = gym.make("Pendulum-v1")
    pred = _predictor(env)
    for noise, distinct in ((0.5, True), (0.0, False)):
        wrapper = PredictiveHorizonWrapper(env, pred, FixedHorizon(3), noise_std=noise,
                                           policy_fn=lambda o: (np.zeros(1), 1.0), seed=0)
        obs, _ = wrapper.reset(seed=0)
        for _ in range(4):
            obs, *_ = wrapper.step(np.array([0.3], dtype=np.float32))
        preds = obs[3:].reshape(4, 3)
        gaps = [np.abs(preds[i] - preds[j]).max() for i in range(4) for j in range(i + 1, 4)]
        assert (min(gaps) > 1e-5) if distinct else (max(gaps) < 1e-6)


def test_rollout_shapes_and_autoregression():
    pred = SequencePredictor(3, 1, window=W, hidden=H).eval()
    window = torch.randn(2, 5, 5)
    acts = torch.randn(2, 4, 1)
    out = pred.rollout(window, acts)
    assert out.shape == (2, 4, 3)
    w = window.clone()
    w[:, -1, 3:4], w[:, -1, 4] = acts[:, 0], 0.0
    with torch.no_grad():
        first = pred(w)
        w2 = torch.cat([w, pred.entry(first, acts[:, 1]).unsqueeze(1)], 1)
        second = pred(w2)
    assert torch.allclose(out[:, 0], first) and torch.allclose(out[:, 1], second)


def _linear_buffer(seed: int, episodes: int = 30, length: int = 40) -> SequenceBuffer:
    rng = np.random.default_rng(seed)
    a_mat = np.array([[0.9, 0.2, 0.0], [-0.2, 0.9, 0.1], [0.0, -0.1, 0.95]])
    b_mat = np.array([[0.5], [0.0], [0.3]])
    buf = SequenceBuffer(3, 1, capacity=episodes * length, window=W)
    for _ in range(episodes):
        s = rng.normal(0, 1, 3)
        for t in range(length):
            a = rng.uniform(-1, 1, 1)
            buf.add(s, a, t == length - 1)
            s = a_mat @ s + b_mat @ a
    return buf


def test_predictor_learns_linear_system():
    torch.manual_seed(0)
    train, test = _linear_buffer(0), _linear_buffer(1)
    pred = SequencePredictor(3, 1, window=W, hidden=H, cell="cglstm")
    pred.set_normalisation(*train.transitions())
    opt = torch.optim.Adam(pred.parameters(), lr=3e-3)
    train_predictor(pred, train, opt, steps=300, batch_size=64, rng=np.random.default_rng(0))
    batch = torch.as_tensor(test.sample(512, np.random.default_rng(2)))
    with torch.no_grad():
        err = torch.mean((pred.eval()(batch[:, :-1]) - batch[:, -1, :3]) ** 2).item()
    persistence = torch.mean((batch[:, -2, :3] - batch[:, -1, :3]) ** 2).item()
    assert err < 0.1 * persistence, (err, persistence)


def test_sequence_buffer_never_crosses_done():
    rng = np.random.default_rng(0)
    buf = SequenceBuffer(2, 1, capacity=97, window=W)  # wraps several times
    for ep in range(40):
        n = int(rng.integers(1, 15))
        for t in range(n):
            buf.add([ep, t], [0.0], t == n - 1)
    assert buf.full and len(buf) == 97
    windows = buf.sample(500, rng)
    assert windows.shape == (500, W + 1, 4)
    assert not windows[:, :W, -1].any()
    ep, t = windows[..., 0], windows[..., 1]
    assert (ep == ep[:, :1]).all() and (np.diff(t, axis=1) == 1).all()


def _monkeypatch_log_std(model: SAC, log_std: float) -> None:
    def params(obs):
        b = obs.shape[0]
        a = model.action_space.shape[0]
        return torch.zeros(b, a), torch.full((b, a), log_std), {}

    model.actor.get_action_dist_params = params


def test_entropy_rises_with_sigma():
    env = gym.make("Pendulum-v1")
    model = SAC("MlpPolicy", env, policy_kwargs={"net_arch": [16]}, device="cpu", seed=0)
    obs = np.stack([env.observation_space.sample() for _ in range(3)])
    gauss, mc = [], []
    for ls in (-3.0, -2.0, -1.0, -0.5):
        _monkeypatch_log_std(model, ls)
        e = actor_entropy(model, obs)
        assert e.shape == (3,) and np.allclose(e, ls + HALF_LOG_2PIE)
        assert actor_entropy(model, obs[0]).shape == ()
        torch.manual_seed(0)
        gauss.append(float(e[0]))
        mc.append(float(squashed_mc_entropy(model, obs[0], n_samples=4000)))
    assert np.all(np.diff(gauss) > 0) and np.all(np.diff(mc) > 0), (gauss, mc)
    assert abs(mc[0] - gauss[0]) < 0.05  # tiny σ: the squashing barely changes the density
    assert mc[-1] < gauss[-1]  # wide σ: tanh piles mass near ±1, less entropy


def test_entropy_of_real_actor_follows_log_std_bias():
    env = gym.make("Pendulum-v1")
    model = SAC("MlpPolicy", env, policy_kwargs={"net_arch": [16]}, device="cpu", seed=0)
    obs = env.observation_space.sample()
    values = []
    for bias in (-2.0, -1.0, 0.0, 1.0):
        with torch.no_grad():
            model.actor.log_std.weight.zero_()
            model.actor.log_std.bias.fill_(bias)
        values.append(float(actor_entropy(model, obs)))
    assert np.allclose(np.diff(values), 1.0)


def test_callback_trains_predictor_during_sac_learn(tmp_path):
    env = gym.make("Pendulum-v1")
    pred = _predictor(env)
    wrapper = PredictiveHorizonWrapper(env, pred, FixedHorizon(1), min_train_steps=10, seed=0)
    model = SAC("MlpPolicy", wrapper, learning_starts=50, batch_size=32,
                policy_kwargs={"net_arch": [32, 32]}, device="cpu", seed=0)
    wrapper.attach(model)
    trainer = PredictorTrainer(pred, train_every=10, gradient_steps=5, batch_size=32,
                               learning_rate=3e-3, learning_starts=50, seed=0)
    model.learn(300, callback=trainer)
    assert len(trainer.losses) >= 20 and int(pred.n_updates) == 5 * len(trainer.losses)
    first, last = np.mean(trainer.losses[:3]), np.mean(trainer.losses[-3:])
    assert last < 0.7 * first, trainer.losses
    assert sum(wrapper.horizon_counts.values()) > 100 and set(wrapper.horizon_counts) == {1}
    assert len(trainer.buffer) >= 300  # every step (and the terminal observation) stored
    path = trainer.save(predictor_path(tmp_path / "sac.zip"))
    assert path.name == "sac.predictor.pt"


def test_save_load_round_trip(tmp_path):
    buf = _linear_buffer(0, episodes=4)
    pred = SequencePredictor(3, 1, window=W, hidden=H, cell="gru", target="state")
    pred.set_normalisation(*buf.transitions())
    train_predictor(pred, buf, torch.optim.Adam(pred.parameters()), steps=3)
    path = pred.save(tmp_path / "p.pt")
    again = SequencePredictor.load(path)
    assert again.cell == "gru" and again.target == "state" and int(again.n_updates) == 3
    window = torch.as_tensor(buf.sample(4, np.random.default_rng(0)))[:, :W]
    acts = torch.randn(4, 5, 1)
    assert torch.equal(pred.eval().rollout(window, acts), again.eval().rollout(window, acts))
    assert torch.equal(pred.s_std, again.s_std) and not torch.all(again.s_std == 1)


def test_inference_time_grows_with_horizon():
    env = gym.make("LunarLander-v3", continuous=True)
    pred = _predictor(env)
    per_step = {}
    for name, rule in (("fixed1", FixedHorizon(1)), ("fixed8", FixedHorizon(8)),
                       ("adaptive", AdaptiveHorizon(SET_B))):
        wrapper = PredictiveHorizonWrapper(env, pred, rule, policy_fn=_cycling_policy(env),
                                           seed=0)
        wrapper.reset(seed=0)
        for _ in range(10):
            *_, term, trunc, _ = wrapper.step(wrapper.action_space.sample())
            if term or trunc:
                wrapper.reset()
        per_step[name] = wrapper.timing.per_step_s
    assert all(v > 0 for v in per_step.values())
    assert per_step["fixed8"] >= per_step["fixed1"], per_step


def test_unknown_names_raise():
    with pytest.raises(ValueError, match="cglstm, gru, lstm"):
        SequencePredictor(3, 1, cell="rau")
    with pytest.raises(ValueError, match="gaussian, squashed_mc"):
        entropy_estimator("shannon")
    env = gym.make("Pendulum-v1")
    with pytest.raises(ValueError, match="gaussian, squashed_mc"):
        PredictiveHorizonWrapper(env, _predictor(env), entropy_name="nope")
    with pytest.raises(ValueError, match="hold"):
        PredictiveHorizonWrapper(env, _predictor(env), candidate_plan="replan")
    assert set(ENTROPY_ESTIMATORS) == {"gaussian", "squashed_mc"}


def _reference_rollout(pred: SequencePredictor, window: torch.Tensor, actions: torch.Tensor
                       ) -> torch.Tensor:
    """The rollout as first written: the whole window re-normalised and every step of the
    CGLSTM gated, at each predicted step."""
    def full(w):
        y, _ = pred.body(pred._inputs(w))
        out = pred.head(y[:, -1])
        if pred.target == "delta":
            return w[:, -1, :pred.state_dim] + out * pred.d_std + pred.d_mean
        return out * pred.s_std + pred.s_mean

    w = window[:, -pred.window:].clone()
    w[:, -1, pred.state_dim:] = pred.entry(w[:, -1, :pred.state_dim], actions[:, 0])[
        :, pred.state_dim:]
    out = []
    for k in range(actions.shape[1]):
        out.append(full(w))
        if k + 1 < actions.shape[1]:
            w = torch.cat([w, pred.entry(out[-1], actions[:, k + 1]).unsqueeze(1)], 1)
            w = w[:, -pred.window:]
    return torch.stack(out, 1)


@pytest.mark.parametrize("cell", ["cglstm", "gru"])
@pytest.mark.parametrize("target", ["delta", "state"])
def test_rollout_equals_the_reference_bit_for_bit(cell, target):
    torch.manual_seed(0)
    pred = SequencePredictor(8, 2, window=32, hidden=32, cell=cell, target=target).eval()
    with torch.no_grad():
        for buf in (pred.s_mean, pred.s_std, pred.a_mean, pred.a_std, pred.d_mean, pred.d_std):
            buf.copy_(torch.rand_like(buf) + 0.5)
        for b, length, horizon in ((4, 1, 8), (4, 31, 8), (4, 32, 8), (4, 40, 3), (1, 32, 8),
                                   (7, 5, 2)):
            window, acts = torch.randn(b, length, 11), torch.randn(b, horizon, 2)
            assert torch.equal(pred.rollout(window, acts), _reference_rollout(pred, window, acts))


def test_training_loss_and_gradients_equal_the_fully_gated_ones_bit_for_bit():
    buf = _linear_buffer(0)
    torch.manual_seed(0)
    pred = SequencePredictor(3, 1, window=W, hidden=H)
    pred.set_normalisation(*buf.transitions())
    batch = torch.as_tensor(buf.sample(64, np.random.default_rng(0)))
    inp, target = batch[:, :-1], batch[:, -1, :3]
    goal = (target - inp[:, -1, :3] - pred.d_mean) / pred.d_std
    ref = torch.nn.functional.mse_loss(pred._raw_out(inp), goal)  # every step gated
    loss = pred.loss(batch)
    assert torch.equal(loss, ref)
    params = list(pred.parameters())
    for a, b in zip(torch.autograd.grad(loss, params), torch.autograd.grad(ref, params),
                    strict=True):
        assert torch.equal(a, b)


def test_valid_starts_follow_every_add():
    buf = SequenceBuffer(3, 1, capacity=50, window=4)
    for _ in range(6):
        buf.add(np.zeros(3), np.zeros(1), False)
    assert buf.valid_starts().tolist() == [0, 1]
    buf.add(np.zeros(3), np.zeros(1), True)
    assert buf.valid_starts().tolist() == [0, 1, 2]
    buf.add(np.zeros(3), np.zeros(1), False)
    assert buf.valid_starts().tolist() == [0, 1, 2]  # a window may not cross the done


@pytest.mark.parametrize("deterministic", [True, False])
def test_act_with_entropy_equals_predict_and_actor_entropy(deterministic):
    env = gym.make("LunarLander-v3", continuous=True)
    model = SAC("MlpPolicy", env, policy_kwargs={"net_arch": [16]}, device="cpu", seed=0)
    for obs in (env.observation_space.sample(), np.stack([env.observation_space.sample()] * 3)):
        torch.manual_seed(1)
        action, entropy = act_with_entropy(model, obs, deterministic)
        torch.manual_seed(1)
        ref_action, _ = model.predict(obs, deterministic=deterministic)
        assert np.array_equal(action, ref_action) and action.dtype == ref_action.dtype
        assert np.array_equal(entropy, actor_entropy(model, obs))
