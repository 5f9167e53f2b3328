"""thesis_lib.agents.sb3_runs: train once, load on the second call, resume after a kill."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest
from stable_baselines3 import SAC

from thesis_lib.agents import sb3_runs
from thesis_lib.envs.socnav import SOCNAV_V1, SocNavEnv

CFG = replace(SOCNAV_V1, action="continuous", reward="simple", robot_view=False,
              n_humans=(2, 2), max_humans=2, observation="workbook",  # a world frame
              max_steps=100)  # episodes end within the tests' 200 training steps
TINY = {"learning_starts": 50, "batch_size": 32, "policy_kwargs": {"net_arch": [16, 16]}}


def make_env():
    return SocNavEnv(CFG)


def test_unknown_algorithm_lists_the_valid_ones(tmp_path):
    with pytest.raises(ValueError, match="valid: SAC, PPO, TD3, DDPG, DQN"):
        sb3_runs.train("SACX", make_env, 10, 0, tmp_path / "m.zip")


def test_trains_saves_then_loads(tmp_path, monkeypatch):
    ckpt = tmp_path / "sac.zip"
    model = sb3_runs.train("SAC", make_env, 200, 0, ckpt, **TINY)
    assert ckpt.exists() and model.num_timesteps == 200
    meta = json.loads(ckpt.with_suffix(".json").read_text())
    assert meta["finished"] and meta["settings"]["algo_kwargs"]["learning_starts"] == 50
    assert not (tmp_path / "sac_parts").exists()  # intermediate parts cleaned up
    curve = sb3_runs.training_curve(ckpt)
    assert len(curve) > 0 and curve["step"].max() <= 200

    def no_training(*args, **kwargs):
        raise AssertionError("trained again instead of loading the checkpoint")

    monkeypatch.setattr(SAC, "learn", no_training)
    again = sb3_runs.train("SAC", make_env, 200, 0, ckpt, **TINY)
    assert again.num_timesteps == 200
    with pytest.raises(AssertionError, match="trained again"):  # other settings retrain
        sb3_runs.train("SAC", make_env, 200, 1, ckpt, **TINY)


class KilledAt(SocNavEnv):
    """The env of a run that is killed at its ``at``-th step."""

    def __init__(self, at: int):
        super().__init__(CFG)
        self.at, self.steps = at, 0

    def step(self, action):
        self.steps += 1
        if self.steps == self.at:
            raise KeyboardInterrupt("killed")
        return super().step(action)


def test_resumes_from_the_latest_part(tmp_path):
    ckpt = tmp_path / "sac.zip"
    with pytest.raises(KeyboardInterrupt):
        sb3_runs.train("SAC", lambda: KilledAt(150), 200, 0, ckpt, save_every=100, **TINY)
    assert not ckpt.exists()
    assert sorted(p.name for p in (tmp_path / "sac_parts").iterdir()) == [
        "part_100_steps.zip", "part_replay_buffer_100_steps.pkl"]
    model = sb3_runs.train("SAC", make_env, 200, 0, ckpt, save_every=100, **TINY)
    assert model.num_timesteps == 200 and ckpt.exists()
    assert model.replay_buffer.size() == 200  # the buffer carried on from step 100
    steps = sb3_runs.training_curve(ckpt)["step"]
    assert steps.is_monotonic_increasing and steps.max() <= 200


def test_evaluate_one_row_per_episode_and_deterministic(tmp_path):
    """Same seeds, two separate trainings: the same evaluation table (on CPU)."""
    model = sb3_runs.train("SAC", make_env, 100, 0, tmp_path / "a.zip", **TINY)
    twin = sb3_runs.train("SAC", make_env, 100, 0, tmp_path / "b.zip", **TINY)
    a = sb3_runs.evaluate(model, make_env(), episodes=3, seed=7, frame="world")
    b = sb3_runs.evaluate(twin, make_env(), episodes=3, seed=7, frame="world")
    assert len(a) == 3 and list(a["episode"]) == [0, 1, 2] and set(a["frame"]) == {"world"}
    assert set(a["success"].astype(int)) <= {0, 1}
    assert (a["return"] == a["cumulative_reward"]).all()
    assert a.equals(b)


def test_evaluate_without_metrics_records_return_and_length():
    import gymnasium as gym

    model = SAC("MlpPolicy", gym.make("Pendulum-v1"), seed=0, **TINY)
    table = sb3_runs.evaluate(model, gym.make("Pendulum-v1"), episodes=2, seed=0)
    assert list(table.columns) == ["seed", "episode", "return", "length"]
    assert (table["length"] == 200).all()
