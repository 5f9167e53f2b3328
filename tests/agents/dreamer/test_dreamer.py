"""thesis_lib.agents.dreamer: each numeric piece, both cells, and the agent's SB3-like face."""

from __future__ import annotations

import dataclasses
import json
import math

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest
import torch
import torch.nn.functional as F
from torch import nn

from thesis_lib.agents.dreamer import (
    DreamerConfig,
    DreamerV3,
    LayerNormCGLSTMCell,
    LayerNormGRUCell,
    ReturnNormalizer,
    TwoHot,
    kl_loss,
    lambda_returns,
    make_cell,
    sample_onehot,
    symexp,
    symlog,
    train_dreamer,
    training_curve,
)
from thesis_lib.experiments.ch7_dreamer_cell import DREAMER
from thesis_lib.models import CGLSTM

TINY = DREAMER["smoke"]  # seconds per run


# -- numerics ---------------------------------------------------------------------------
def test_symlog_symexp_are_inverse():
    x = torch.tensor([-1e6, -300.0, -1.0, -1e-3, 0.0, 1e-3, 0.5, 7.0, 1e6], dtype=torch.float64)
    assert torch.allclose(symexp(symlog(x)), x, rtol=1e-12)
    assert symlog(torch.tensor(0.0)) == 0 and torch.isclose(symlog(torch.tensor(math.e - 1)),
                                                           torch.tensor(1.0))


def test_twohot_round_trip_inside_the_range():
    twohot = TwoHot()
    x = torch.tensor([-5000.0, -12.3, -1.0, 0.0, 0.37, 1.0, 22.0, 1e4])
    probs = twohot.encode(x)
    assert probs.shape == (8, 255) and torch.allclose(probs.sum(-1), torch.ones(8))
    assert ((probs > 0).sum(-1) <= 2).all()  # at most the two neighbouring bins
    assert torch.allclose(twohot.decode(probs.log()), x, rtol=1e-4, atol=1e-5)
    assert twohot.decode(torch.zeros(3, 255)).abs().max() < 1e-4  # zero-init head predicts 0
    logits = torch.zeros(8, 255, requires_grad=True)  # the loss is the two-hot cross-entropy
    assert torch.allclose(twohot.loss(logits, x), torch.full((8,), math.log(255)))


def test_kl_balancing_free_bits():
    logits = torch.randn(5, 4, 6)
    loss, kl = kl_loss(logits, logits.clone())
    assert torch.allclose(kl, torch.zeros(5), atol=1e-6)
    assert torch.allclose(loss, torch.full((5,), 1.0 * 1.0 + 0.1 * 1.0))  # both at the floor
    post = (logits + 0.01 * torch.randn(5, 4, 6)).requires_grad_()  # KL well below 1 nat
    prior = logits.clone().requires_grad_()
    loss, kl = kl_loss(post, prior, dyn=1.0, rep=0.1, free_bits=1.0)
    loss.sum().backward()
    assert (kl < 1).all() and post.grad.abs().max() == 0 and prior.grad.abs().max() == 0
    post = torch.randn(5, 4, 6, requires_grad=True)  # far apart: both terms have gradients
    prior = (5 * torch.randn(5, 4, 6)).requires_grad_()
    loss, kl = kl_loss(post, prior, dyn=1.0, rep=0.1, free_bits=1.0)
    expected = 1.1 * (F.softmax(post, -1) * (F.log_softmax(post, -1)
                                             - F.log_softmax(prior, -1))).sum((-2, -1))
    assert (kl > 1).all() and torch.allclose(loss, expected, rtol=1e-5)
    loss.sum().backward()
    assert post.grad.abs().max() > 0 and prior.grad.abs().max() > 0


def test_return_normalizer_percentile_ema_and_floor():
    norm = ReturnNormalizer(rate=0.01)
    data = torch.arange(0.0, 1001.0)  # P5 = 50, P95 = 950
    norm.update(data)
    assert torch.isclose(norm.low, torch.tensor(0.5)) and torch.isclose(norm.high,
                                                                        torch.tensor(9.5))
    assert torch.isclose(norm.scale(), torch.tensor(9.0))
    for _ in range(499):
        norm.update(data)
    assert torch.isclose(norm.scale(), torch.tensor(900.0 * (1 - 0.99**500)), rtol=1e-4)
    small = ReturnNormalizer()
    for _ in range(300):
        small.update(torch.linspace(0, 0.5, 11))
    assert 0.3 < small.high - small.low < 1 and small.scale() == 1.0  # never amplified
    assert set(small.state_dict()) == {"low", "high"}  # checkpointed with its owner


def test_lambda_returns_three_steps_by_hand():
    r, c, v = [1.0, 2.0, 3.0], [1.0, 0.5, 1.0], [10.0, 20.0, 30.0]
    boot, lam, g = 40.0, 0.9, 0.8
    r3 = boot
    r2 = r[2] + g * c[2] * ((1 - lam) * boot + lam * r3)
    r1 = r[1] + g * c[1] * ((1 - lam) * v[2] + lam * r2)
    r0 = r[0] + g * c[0] * ((1 - lam) * v[1] + lam * r1)
    out = lambda_returns(torch.tensor(r)[:, None], torch.tensor(c)[:, None],
                         torch.tensor(v)[:, None], torch.tensor([boot]), lam=lam, gamma=g)
    assert out.shape == (3, 1) and torch.allclose(out[:, 0], torch.tensor([r0, r1, r2]))
    one = lambda_returns(torch.tensor(r), torch.tensor(c), torch.tensor(v), torch.tensor(boot),
                         lam=0.0, gamma=g)  # λ = 0: one-step TD targets
    assert torch.allclose(one, torch.tensor([1 + g * 20, 2 + g * 0.5 * 30, 3 + g * 40]))


def test_straight_through_onehot_samples():
    logits = torch.randn(2000, 3, 5, requires_grad=True)
    sample = sample_onehot(logits, torch.Generator().manual_seed(0))
    assert torch.allclose(sample.detach().sum(-1), torch.ones(2000, 3))
    assert set(sample.detach().round().unique().tolist()) == {0.0, 1.0}
    (sample * torch.arange(5.0)).sum().backward()  # gradient is the probabilities'
    assert logits.grad.abs().sum() > 0
    freq = sample_onehot(torch.tensor([[0.0, math.log(3.0)]]).expand(20000, 2),
                         torch.Generator().manual_seed(1)).mean(0)
    assert torch.allclose(freq, torch.tensor([0.25, 0.75]), atol=0.015)


# -- cells ------------------------------------------------------------------------------
@pytest.mark.parametrize("name,cls,state", [("gru", LayerNormGRUCell, 8),
                                            ("cglstm", LayerNormCGLSTMCell, 16)])
def test_cells_shapes_state_changes_and_resets(name, cls, state):
    torch.manual_seed(0)
    cell = make_cell(name, 5, 8)
    assert isinstance(cell, cls) and cell.state_size == state and cell.output_size == 8
    s0 = cell.initial_state(3, "cpu")
    assert s0.shape == (3, state) and not s0.any()
    x = torch.randn(3, 5)
    y, s1 = cell(x, s0)
    assert y.shape == (3, 8) and s1.shape == (3, state) and not torch.allclose(s1, s0)
    _, s2 = cell(x, s1)
    assert not torch.allclose(s2, s1)
    y_again, _ = cell(x, cell.initial_state(3, "cpu"))  # a reset state repeats the first step
    assert torch.equal(y_again, y)


def test_make_cell_lists_valid_names():
    with pytest.raises(ValueError, match="valid: gru, cglstm"):
        make_cell("lstm", 3, 4)


def test_cglstm_cell_matches_the_formula_by_hand():
    torch.manual_seed(0)
    cell = LayerNormCGLSTMCell(5, 4)
    x, h0, c0 = torch.randn(2, 5), torch.randn(2, 4), torch.randn(2, 4)
    y, state = cell(x, torch.cat([h0, c0], -1))
    pre = cell.norm(torch.cat([x, h0], -1) @ cell.linear.weight.T)
    i, f, g, o = pre[:, :4], pre[:, 4:8] + 1.0, pre[:, 8:12], pre[:, 12:]
    c = torch.sigmoid(f) * c0 + torch.sigmoid(i) * torch.tanh(g)
    h = torch.sigmoid(o) * torch.tanh(c)
    im = x @ cell.input_map.weight.T + cell.input_map.bias

    def cos(a, b):
        return ((a * b).sum(-1) / (a.norm(dim=-1) * b.norm(dim=-1)))[:, None]

    g_ic, g_co = cos(im, h0), cos(im, h)
    h_tilde = (im * g_ic + h) * g_co
    expected = (torch.cat([h_tilde, h], -1) @ cell.out.weight.T + cell.out.bias) * g_co
    assert torch.allclose(y, expected, atol=1e-6)
    assert torch.allclose(state, torch.cat([h, c], -1), atol=1e-6)


def test_cglstm_cell_without_layernorm_is_the_workbook_cglstm():
    """Stepped through a sequence, the cell (no LayerNorm, no forget bias) reproduces
    ``thesis_lib.models.CGLSTM``: the same recurrence (the LSTM's own h, c) and output."""
    torch.manual_seed(0)
    ref = CGLSTM(3, 6)
    ref.fused = False
    cell = LayerNormCGLSTMCell(3, 6, forget_bias=0.0)
    cell.norm = nn.Identity()
    with torch.no_grad():
        cell.linear.weight.copy_(torch.cat([ref.lstm.weight_ih_l0, ref.lstm.weight_hh_l0], 1))
        ref.lstm.bias_ih_l0.zero_()
        ref.lstm.bias_hh_l0.zero_()
        cell.input_map.load_state_dict(ref.input_map.state_dict())
        cell.out.load_state_dict(ref.out.state_dict())
    x = torch.randn(2, 7, 3)
    y_ref, (h_n, c_n) = ref(x)
    state, ys = cell.initial_state(2, "cpu"), []
    for t in range(7):
        y, state = cell(x[:, t], state)
        ys.append(y)
    assert torch.allclose(torch.stack(ys, 1), y_ref, atol=1e-5)
    assert torch.allclose(state, torch.cat([h_n[0], c_n[0]], -1), atol=1e-6)


# -- the agent --------------------------------------------------------------------------
def _weights(agent: DreamerV3) -> dict[str, torch.Tensor]:
    return {**{f"wm.{k}": v for k, v in agent.world_model.state_dict().items()},
            **{f"ac.{k}": v for k, v in agent.behavior.state_dict().items()}}


def _rollout(agent: DreamerV3, env: gym.Env, steps: int, seed: int) -> list:
    obs, _ = env.reset(seed=seed)
    state, start, actions = None, True, []
    for _ in range(steps):
        action, state = agent.predict(obs, state, episode_start=start)
        obs, _, terminated, truncated, _ = env.step(action)
        start = terminated or truncated
        if start:
            obs, _ = env.reset()
        actions.append(np.asarray(action).tolist())
    return actions


@pytest.mark.parametrize("env_id,cell", [("CartPole-v1", "cglstm"), ("Pendulum-v1", "gru")])
def test_predict_sb3_recurrent_protocol(env_id, cell):
    env = gym.make(env_id)
    agent = DreamerV3(env, cell=cell, config=TINY.replace(learning_starts=40),
                      seed=0, device="cpu")
    agent.learn(50)  # a few updates on either action space
    assert agent.num_timesteps == 50 and agent.num_updates == 5
    obs, _ = env.reset(seed=0)
    action, state = agent.predict(obs)
    if env_id == "CartPole-v1":
        assert isinstance(action, int) and env.action_space.contains(action)
    else:
        assert action.shape == env.action_space.shape and action.dtype == env.action_space.dtype
        assert env.action_space.contains(action)
    latent, prev = state
    assert latent.shape == (1, agent.world_model.rssm.state_size
                            + agent.world_model.rssm.stoch_size)
    assert prev.shape == (1, agent.action_size)
    a1, s1 = agent.predict(obs, state, deterministic=True)
    a2, s2 = agent.predict(obs, state, deterministic=True)
    assert np.array_equal(a1, a2) and np.array_equal(s1[0], s2[0])  # a pure function of state
    a3, s3 = agent.predict(obs, s1, episode_start=True, deterministic=True)  # a reset
    a0, s0 = agent.predict(obs, None, deterministic=True)
    assert np.array_equal(s3[0], s0[0]) and np.array_equal(a3, a0)
    batch, bstate = agent.predict(np.stack([obs, obs]), deterministic=True)
    assert len(batch) == 2 and bstate[0].shape[0] == 2


def test_save_load_round_trip(tmp_path):
    env = gym.make("CartPole-v1")
    agent = DreamerV3(env, cell="cglstm", config=TINY, seed=3, device="cpu").learn(90)
    agent.save(tmp_path / "agent.pt")
    agent.save_replay_buffer(tmp_path / "replay.npz")
    loaded = DreamerV3.load(tmp_path / "agent.pt", env=gym.make("CartPole-v1"), device="cpu")
    loaded.load_replay_buffer(tmp_path / "replay.npz")
    assert loaded.cell == "cglstm" and loaded.config == TINY and loaded.num_timesteps == 90
    a, b = _weights(agent), _weights(loaded)
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    assert torch.equal(agent.behavior.retnorm.high, loaded.behavior.retnorm.high)
    assert len(loaded.replay) == len(agent.replay)
    for k in ("obs", "action", "is_first"):
        assert np.array_equal(loaded.replay._data[k][:len(agent.replay)],
                              agent.replay._data[k][:len(agent.replay)])
    # the same actions, deterministic and (same generator state) stochastic
    assert _rollout(agent, gym.make("CartPole-v1"), 30, 5) == _rollout(
        loaded, gym.make("CartPole-v1"), 30, 5)
    opt_a, opt_b = (x.optimizers["world_model"].state_dict() for x in (agent, loaded))
    assert all(torch.equal(opt_a["state"][0][k], opt_b["state"][0][k]) for k in ("exp_avg",))
    predictor = DreamerV3.load(tmp_path / "agent.pt", device="cpu")  # no env: predicts only
    assert isinstance(predictor.predict(np.zeros(4, np.float32))[0], int)
    with pytest.raises(ValueError, match="no environment"):
        predictor.learn(10)


def test_same_seed_same_run():
    config = TINY.replace(learning_starts=200)

    def run(seed, steps):
        return DreamerV3(gym.make("CartPole-v1"), cell="gru", config=config, seed=seed,
                         device="cpu").learn(steps)

    a, b = run(0, 300), run(0, 300)
    assert a.num_updates == b.num_updates == 50
    wa, wb = _weights(a), _weights(b)
    assert all(torch.equal(wa[k], wb[k]) for k in wa)
    assert a.episode_returns == b.episode_returns and a.metrics == b.metrics
    wc = _weights(run(1, 0))
    assert not all(torch.equal(wa[k], wc[k]) for k in wa)


def test_open_loop_shapes_and_context():
    agent = DreamerV3(gym.make("CartPole-v1"), cell="gru", config=TINY, seed=0,
                      device="cpu").learn(60)  # untrained: the shapes are the point
    data = agent.replay.sample(2, 12, np.random.default_rng(0))
    batch = {k: torch.as_tensor(v) for k, v in data.items()}
    pred = agent.world_model.open_loop(batch["obs"], batch["action"], batch["is_first"],
                                       context=5, mode=True)
    assert pred.shape == (2, 12, 4) and torch.isfinite(pred).all()
    again = agent.world_model.open_loop(batch["obs"], batch["action"], batch["is_first"],
                                        context=5, mode=True)
    assert torch.equal(pred, again)


def test_agent_open_loop_on_an_env_trajectory():
    env = gym.make("Pendulum-v1")
    agent = DreamerV3(env, cell="cglstm", config=TINY, seed=0, device="cpu")
    obs, _ = env.reset(seed=0)
    observations, actions, state = [], [], None
    for _ in range(10):
        action, state = agent.predict(obs, state)
        observations.append(obs)
        actions.append(action)
        obs, *_ = env.step(action)
    pred = agent.open_loop(np.array(observations), np.array(actions), context=4)
    assert pred.shape == (10, 3) and np.isfinite(pred).all()
    assert np.allclose(agent._from_env(np.array(actions)),
                       np.array(actions) / 2.0, atol=1e-6)  # Pendulum torque in [-2, 2]


def test_config_per_budget():
    assert set(DREAMER) == {"smoke", "small", "medium", "full"}
    full = DREAMER["full"]  # §7.4.3: batch 64 and hidden 256; the paper's latents and rates
    assert (full.deter, full.units, full.batch_size) == (256, 256, 64)
    assert (full.classes, full.groups) == (32, 32)
    assert (full.model_lr, full.actor_lr, full.critic_lr) == (1e-4, 3e-5, 3e-5)
    assert DREAMER["small"] == DreamerConfig()  # the CPU-sized defaults
    assert DreamerConfig.of({"seq_len": 8}).seq_len == 8
    with pytest.raises(TypeError, match="no setting seq_length"):
        DreamerConfig.of({"seq_length": 8})
    assert set(DreamerConfig.docs()) == {f.name for f in dataclasses.fields(DreamerConfig)}


# -- train_dreamer ----------------------------------------------------------------------
class KilledAt(gym.Wrapper):
    """CartPole, killed at its ``at``-th step."""

    def __init__(self, at: int):
        super().__init__(gym.make("CartPole-v1"))
        self.at, self.steps = at, 0

    def step(self, action):
        self.steps += 1
        if self.steps == self.at:
            raise KeyboardInterrupt("killed")
        return super().step(action)


def scalars(folder):
    """TensorBoard scalars under ``folder``: tag -> [(step, value)], as TensorBoard reads
    them (a resumed log's purged steps left out)."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(folder)).Reload()
    return {tag: [(e.step, e.value) for e in events.Scalars(tag)]
            for tag in events.Tags()["scalars"]}


def test_train_dreamer_loads_and_resumes(tmp_path, monkeypatch):
    ckpt, config = tmp_path / "dreamer.pt", TINY.replace(learning_starts=100)
    watched = tmp_path / "dreamer_progress.json"
    monkeypatch.setenv("THESIS_PROGRESS_FILE", str(watched))
    with pytest.raises(KeyboardInterrupt):
        train_dreamer(lambda: KilledAt(150), 200, 0, ckpt, "gru", config, save_every=100,
                      log_every=5)
    assert not ckpt.exists()
    parts = tmp_path / "dreamer_parts"
    assert sorted(p.name for p in parts.iterdir()) == [
        "part_100_steps.pt", "part_monitor_100_steps.csv", "part_replay_buffer_100_steps.npz"]
    at_part = (parts / "part_monitor_100_steps.csv").read_text()
    assert (tmp_path / "dreamer.monitor.csv").read_text().startswith(at_part)
    killed = scalars(tmp_path / "dreamer_tb")
    assert max(s for s, _ in killed["train/wm_loss"]) > 100  # logged after the part
    agent = train_dreamer(lambda: gym.make("CartPole-v1"), 200, 0, ckpt, "gru", config,
                          save_every=100, log_every=5)
    assert agent.num_timesteps == 200 and ckpt.exists()
    assert not (tmp_path / "dreamer_parts").exists()
    assert len(agent.replay) >= 200  # the buffer carried on from step 100
    meta = ckpt.with_suffix(".json").read_text()
    assert '"resumed_at": 100' in meta and '"train_seconds"' in meta
    curve = training_curve(ckpt)
    assert list(curve.columns) == ["step", "return", "length", "outcome"]
    assert curve["step"].is_monotonic_increasing and curve["step"].max() <= 200
    assert len(curve) >= 4 and (curve["outcome"] == "").all()  # CartPole names no outcome
    monitor = (tmp_path / "dreamer.monitor.csv").read_text()
    assert monitor.startswith(at_part) and len(monitor) > len(at_part)  # cut back, appended
    rows = pd.read_csv(tmp_path / "dreamer.monitor.csv", skiprows=1, keep_default_na=False)
    assert list(rows.columns) == ["r", "l", "t", "outcome"]
    assert (rows["l"].cumsum() == curve["step"]).all()
    logged = scalars(tmp_path / "dreamer_tb")  # one log, the killed run's tail purged
    assert {"train/wm_loss", "train/actor_loss", "episode/return"} <= set(logged)
    steps = [s for s, _ in logged["train/wm_loss"]]
    assert steps == sorted(steps) and len(set(steps)) == len(steps) and max(steps) <= 200
    assert [v for s, v in logged["episode/length"]] == list(rows["l"])
    state = json.loads(watched.read_text())
    assert state["steps"] == state["total"] == 200 and state["first"] == 100

    def no_training(*args, **kwargs):
        raise AssertionError("trained again instead of loading the checkpoint")

    monkeypatch.setattr(DreamerV3, "learn", no_training)
    again = train_dreamer(lambda: gym.make("CartPole-v1"), 200, 0, ckpt, "gru", config)
    assert again.num_timesteps == 200
    with pytest.raises(AssertionError, match="trained again"):  # other settings retrain
        train_dreamer(lambda: gym.make("CartPole-v1"), 200, 0, ckpt, "cglstm", config)
