"""The chapter-5 agent inputs: sizes, what each feature holds, and the wrapper's bookkeeping."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env

from thesis_lib.agents.predictive_inputs import BUILDERS, STOP, PredictiveObservation
from thesis_lib.data.socnav_rollouts import RolloutSpec, load
from thesis_lib.envs.socnav import LITE, SOCNAV_V1, SocNavEnv
from thesis_lib.world_models import VAE, LSTMWorldModel
from thesis_lib.world_models.latent import WorldModel, fit

OBS = SOCNAV_V1.obs_size


@pytest.fixture(scope="module")
def wm() -> WorldModel:
    torch.manual_seed(0)  # untrained but fixed weights: the arithmetic is what is tested
    return WorldModel(VAE(OBS, 16).eval(), LSTMWorldModel(16, 4, 256).eval())


@pytest.mark.parametrize("builder, size", [("vanilla", OBS), ("wm", 272), ("2stepahead", 272),
                                           ("maspm", 80), ("2stepahead_maspm", 80)])
def test_feature_sizes_and_spaces(wm, builder, size):
    env = PredictiveObservation(SocNavEnv(SOCNAV_V1), builder, wm)
    assert env.observation_space.shape == (size,)
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        assert obs.shape == (size,) and obs.dtype == np.float32
        assert env.observation_space.contains(obs)
        obs, *_ = env.step(env.action_space.sample())


def test_check_env_passes_for_a_world_model_input(wm):
    check_env(PredictiveObservation(SocNavEnv(SOCNAV_V1), "2stepahead_maspm", wm),
              skip_render_check=True)


@pytest.mark.parametrize("builder", ["maspm", "2stepahead_maspm"])
def test_maspm_predictions_differ_between_actions(wm, builder):
    env = PredictiveObservation(SocNavEnv(SOCNAV_V1), builder, wm)
    env.reset(seed=1)
    obs, *_ = env.step(2)
    per_action = obs[16:].reshape(4, 16)
    for i in range(4):
        for j in range(i + 1, 4):
            assert not np.allclose(per_action[i], per_action[j]), (i, j)
    z = wm.encode(env.unwrapped._obs()[None])
    np.testing.assert_allclose(obs[:16], z[0].numpy(), rtol=1e-6)  # the first slot is z


def test_two_step_ahead_features_follow_the_equations(wm):
    env = PredictiveObservation(SocNavEnv(SOCNAV_V1), "2stepahead", wm)
    raw, _ = env.unwrapped.reset(seed=2)
    env.reset(seed=2)
    obs, *_ = env.step(1)  # the current action is now "right"
    # by hand: update the memory with (z_0, a_0), then two steps with a_0 from z_1
    z0 = wm.encode(raw[None])
    a = torch.eye(4)[1][None]
    _, s = wm.step(z0, a, None)
    z1 = wm.encode(env.unwrapped._obs()[None])
    z1p, s1 = wm.step(z1, a, s)
    _, s2 = wm.step(z1p, a, s1)
    np.testing.assert_allclose(obs, torch.cat([z1, s2[0][0]], -1)[0].numpy(), rtol=1e-5,
                               atol=1e-6)
    # 2StepAhead-MASPM's slot for the same action is two fed-back steps from (z1, s)
    both = PredictiveObservation(SocNavEnv(SOCNAV_V1), "2stepahead_maspm", wm)
    both.reset(seed=2)
    obs2, *_ = both.step(1)
    z2 = wm.step(z1p, a, s1)[0]
    np.testing.assert_allclose(obs2[16 + 16:16 + 32], z2[0].numpy(), rtol=1e-5, atol=1e-6)


def test_memory_resets_with_the_episode(wm):
    env = PredictiveObservation(SocNavEnv(SOCNAV_V1), "wm", wm)
    first, _ = env.reset(seed=3)
    assert np.all(first[16:] == 0) and env._last == STOP  # no history yet: h = 0
    moved, *_ = env.step(2)
    assert np.any(moved[16:] != 0)
    again, _ = env.reset(seed=3)
    np.testing.assert_array_equal(first, again)


def test_bad_inputs_are_refused(wm):
    with pytest.raises(ValueError, match="unknown agent input"):
        PredictiveObservation(SocNavEnv(SOCNAV_V1), "three_step", wm)
    with pytest.raises(ValueError, match="needs a trained world model"):
        PredictiveObservation(SocNavEnv(SOCNAV_V1), "maspm", None)
    with pytest.raises(ValueError, match="discrete"):
        PredictiveObservation(SocNavEnv(LITE), "vanilla")


def test_fit_trains_a_world_model_whose_latent_step_beats_persistence(tmp_path):
    data = load(RolloutSpec(config=SOCNAV_V1.as_dict(), episodes=24, seed=0), tmp_path)
    wm = fit(data, vae_settings={"epochs": 4},
             lstm_settings={"epochs": 40, "lr": 3e-3, "hidden": 64}, checkpoint_dir=tmp_path)
    _, test = data.split()
    x, y = data.windows(16, test)
    z, zn = wm.encode(x[..., :OBS]), wm.encode(y)
    with torch.no_grad():
        pred = wm.lstm(torch.cat([z, torch.from_numpy(x[..., OBS:])], -1))
    assert float((pred - zn).abs().mean()) < float((z - zn).abs().mean())
    assert set(BUILDERS) == {"vanilla", "wm", "2stepahead", "maspm", "2stepahead_maspm"}
