"""The world-model pieces of §2.6 and chapter 5: rollout data, VAE, LSTM world model."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch

from thesis_lib.data.socnav_rollouts import RolloutSpec, load
from thesis_lib.envs.socnav import SOCNAV_V1
from thesis_lib.experiments.ch2_timestep_window import config as grid_config
from thesis_lib.world_models import VAE, LSTMWorldModel, vae_loss
from thesis_lib.world_models import train as wm_train


@pytest.fixture(scope="module")
def rollouts(tmp_path_factory):
    spec = RolloutSpec(config=SOCNAV_V1.as_dict(), episodes=6, seed=3)
    return load(spec, tmp_path_factory.mktemp("rollouts"))


def test_rollouts_are_consecutive_steps_of_whole_episodes(rollouts):
    same = rollouts.episode[1:] == rollouts.episode[:-1]
    np.testing.assert_array_equal(rollouts.next_obs[:-1][same], rollouts.obs[1:][same])
    assert rollouts.n_episodes == 6 and set(rollouts.episode) == set(range(6))
    assert (rollouts.actions.sum(axis=1) == 1).all()  # one-hot discrete actions
    x, y = rollouts.windows(5)
    assert x.shape[1:] == (5, rollouts.obs.shape[1] + 4) and y.shape[1:] == (5, SOCNAV_V1.obs_size)
    # a window never crosses an episode boundary: its steps chain obs -> next_obs
    np.testing.assert_array_equal(x[:, 1:, :-4], y[:, :-1])
    train, test = rollouts.split()
    assert not set(train) & set(test) and len(train) + len(test) == 6


def test_rollouts_cached_and_rebuilt_when_the_spec_changes(tmp_path):
    spec = RolloutSpec(config=SOCNAV_V1.as_dict(), episodes=2, seed=0)
    a = load(spec, tmp_path)
    b = load(spec, tmp_path)
    assert b.path == a.path and np.array_equal(a.obs, b.obs)
    c = load(replace(spec, seed=1), tmp_path)
    assert c.path != a.path and not np.array_equal(a.obs[:5], c.obs[:5])


def test_rollout_spec_refuses_a_bad_config_before_simulating():
    with pytest.raises(ValueError, match="n_humans"):
        RolloutSpec(config={**SOCNAV_V1.as_dict(), "n_humans": (5, 5)})
    with pytest.raises(ValueError, match="episodes"):
        RolloutSpec(config=SOCNAV_V1.as_dict(), episodes=0)


def test_timestep_grid_keeps_the_episode_duration():
    for dt in (0.25, 0.5, 1.0, 2.0):
        c = grid_config(dt)
        assert c.dt == dt and abs(c.max_steps * dt - 201) <= dt / 2  # 201 s, rounded
        assert c.v_max == SOCNAV_V1.v_max  # speeds are per second


def test_vae_loss_terms_and_deterministic_eval():
    obs = torch.randn(4, 19)
    zero = torch.zeros(4, 16)
    assert float(vae_loss((obs, zero, zero), obs)) == 0.0  # perfect recon, KL(N(0,1)||N(0,1))
    kl_only = float(vae_loss((obs, torch.ones(4, 16), zero), obs))
    assert kl_only == pytest.approx(0.5 * 16)
    vae = VAE(19).eval()
    a, b = vae(obs)[0], vae(obs)[0]
    assert torch.equal(a, b) and a.shape == obs.shape  # eval decodes the mean


def test_world_model_step_matches_the_sequence_forward():
    torch.manual_seed(0)
    wm = LSTMWorldModel(5, 4, hidden=8)
    x = torch.randn(2, 6, 9)
    full = wm(x)
    state = None
    for t in range(6):
        out, state = wm.step(x[:, t, :5], x[:, t, 5:], state)
        torch.testing.assert_close(out, full[:, t])
    assert state[0].shape == (1, 2, 8)


def test_world_model_learns_a_linear_system_and_round_trips(tmp_path, monkeypatch):
    rng = np.random.default_rng(0)
    a = rng.integers(4, size=(600, 4))
    s = np.zeros((600, 5, 3), np.float32)
    steps = np.eye(4, 3, dtype=np.float32) * 0.5  # action i moves component i (3: stop)
    s[:, 0] = rng.normal(size=(600, 3))
    for t in range(4):
        s[:, t + 1] = 0.9 * s[:, t] + steps[a[:, t]]
    onehot = np.eye(4, dtype=np.float32)[a]
    x = np.concatenate([s[:, :4], onehot], -1)
    y = s[:, 1:]
    settings = {"hidden": 32, "epochs": 60, "lr": 3e-3}
    trained = wm_train.train_world_model(x, y, seed=0, settings=settings,
                                         checkpoint_dir=tmp_path)
    with torch.no_grad():
        pred = trained.model(torch.from_numpy(x))[:, -1].numpy()
    persistence = np.abs(x[:, -1, :3] - y[:, -1]).mean()
    assert np.abs(pred - y[:, -1]).mean() < 0.25 * persistence

    def no_training(*args, **kwargs):
        raise AssertionError("a cached model must be loaded, not retrained")

    monkeypatch.setattr(wm_train, "fit", no_training)
    again = wm_train.train_world_model(x, y, seed=0, settings=settings,
                                       checkpoint_dir=tmp_path)
    for p, q in zip(trained.model.state_dict().values(), again.model.state_dict().values(),
                    strict=True):
        assert torch.equal(p, q)
    assert again.key == trained.key and again.history.val_loss == trained.history.val_loss


def test_vae_training_is_deterministic_and_reconstructs(tmp_path):
    obs = np.random.default_rng(0).normal(size=(512, 6)).astype(np.float32)
    a = wm_train.train_vae(obs, seed=1, settings={"epochs": 3, "latent": 4})
    b = wm_train.train_vae(obs, seed=1, settings={"epochs": 3, "latent": 4})
    assert a.history.val_loss == b.history.val_loss
    assert a.history.val_metric[-1] < a.history.val_metric[0]
