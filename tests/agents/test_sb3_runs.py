"""thesis_lib.agents.sb3_runs: train once, load on the second call, resume after a kill."""

from __future__ import annotations

import json
from dataclasses import replace

import gymnasium as gym
import pandas as pd
import pytest
from stable_baselines3 import SAC

from thesis_lib.agents import sb3_runs
from thesis_lib.envs.socnav import SOCNAV_V1, SocNavEnv
from thesis_lib.envs.socnav.recorder import record_test_episodes
from thesis_lib.foundation import progress

CFG = replace(SOCNAV_V1, action="continuous", reward="simple", robot_view=False,
              n_humans=(2, 2), max_humans=2, observation="workbook",  # a world frame
              max_steps=100)  # episodes end within the tests' 200 training steps
TINY = {"learning_starts": 50, "batch_size": 32, "policy_kwargs": {"net_arch": [16, 16]}}


def make_env():
    return SocNavEnv(CFG)


def test_unknown_algorithm_lists_the_valid_ones(tmp_path):
    with pytest.raises(ValueError, match="valid: SAC, PPO, TD3, DDPG, DQN"):
        sb3_runs.train("SACX", make_env, 10, 0, tmp_path / "m.zip")


def monitor_rows(path):
    """A Monitor CSV's rows (after its JSON header line)."""
    return pd.read_csv(path, skiprows=1, keep_default_na=False)


def test_trains_saves_then_loads(tmp_path, monkeypatch):
    ckpt, watched = tmp_path / "sac.zip", tmp_path / "sac_progress.json"
    monkeypatch.setenv(progress.PROGRESS_ENV, str(watched))
    model = sb3_runs.train("SAC", make_env, 200, 0, ckpt, **TINY)
    assert ckpt.exists() and model.num_timesteps == 200
    meta = json.loads(ckpt.with_suffix(".json").read_text())
    assert meta["finished"] and meta["settings"]["algo_kwargs"]["learning_starts"] == 50
    assert not (tmp_path / "sac_parts").exists()  # intermediate parts cleaned up
    curve = sb3_runs.training_curve(ckpt)
    assert list(curve.columns) == ["step", "return", "length", "outcome"]
    assert len(curve) > 0 and curve["step"].max() <= 200
    rows = monitor_rows(tmp_path / "sac.monitor.csv")  # SB3's Monitor CSV, with the outcome
    assert list(rows.columns) == ["r", "l", "t", "outcome"] and len(rows) == len(curve)
    assert (rows["l"].cumsum() == curve["step"]).all() and (rows["r"] == curve["return"]).all()
    assert set(curve["outcome"]) <= {"success", "human_collision", "object_collision",
                                     "out_of_map", "timeout"}
    assert (curve["outcome"] != "").all()
    assert list((tmp_path / "sac_tb" / "SAC_1").glob("events.out.tfevents.*"))
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    logged = EventAccumulator(str(tmp_path / "sac_tb" / "SAC_1")).Reload()
    assert "train/actor_loss" in logged.Tags()["scalars"]  # written at the end of learn too
    state = progress.read(watched)
    assert state["steps"] == state["total"] == 200 and state["first"] == 0

    def no_training(*args, **kwargs):
        raise AssertionError("trained again instead of loading the checkpoint")

    monkeypatch.setattr(SAC, "learn", no_training)
    again = sb3_runs.train("SAC", make_env, 200, 0, ckpt, **TINY)
    assert again.num_timesteps == 200
    with pytest.raises(AssertionError, match="trained again"):  # other settings retrain
        sb3_runs.train("SAC", make_env, 200, 1, ckpt, **TINY)


class KilledAt(SocNavEnv):
    """The env of a run that is killed at its ``at``-th step."""

    def __init__(self, at: int, cfg=CFG):
        super().__init__(cfg)
        self.at, self.steps = at, 0

    def step(self, action):
        self.steps += 1
        if self.steps == self.at:
            raise KeyboardInterrupt("killed")
        return super().step(action)


def test_resumes_from_the_latest_part(tmp_path):
    ckpt, short = tmp_path / "sac.zip", replace(CFG, max_steps=40)  # episodes after the part
    with pytest.raises(KeyboardInterrupt):
        sb3_runs.train("SAC", lambda: KilledAt(150, short), 200, 0, ckpt, save_every=100,
                       **TINY)
    assert not ckpt.exists()
    parts = tmp_path / "sac_parts"
    assert sorted(p.name for p in parts.iterdir()) == [
        "part_100_steps.zip", "part_monitor_100_steps.csv", "part_replay_buffer_100_steps.pkl"]
    at_part = monitor_rows(parts / "part_monitor_100_steps.csv")
    killed = monitor_rows(tmp_path / "sac.monitor.csv")
    assert len(killed) > len(at_part) > 0  # the killed run finished episodes after the part
    model = sb3_runs.train("SAC", lambda: SocNavEnv(short), 200, 0, ckpt, save_every=100,
                           **TINY)
    assert model.num_timesteps == 200 and ckpt.exists()
    assert model.replay_buffer.size() == 200  # the buffer carried on from step 100
    meta = json.loads(ckpt.with_suffix(".json").read_text())
    assert meta["resumed_at"] == 100
    rows = monitor_rows(tmp_path / "sac.monitor.csv")  # cut back to the part, then appended
    assert rows.iloc[:len(at_part)].equals(at_part) and len(rows) > len(at_part)
    steps = sb3_runs.training_curve(ckpt)["step"]
    assert steps.is_monotonic_increasing and steps.max() <= 200
    assert [p.name for p in (tmp_path / "sac_tb").iterdir()] == ["SAC_1"]  # one log, continued


def test_an_env_without_outcome_leaves_it_empty(tmp_path):
    ckpt = tmp_path / "dqn.zip"
    sb3_runs.train("DQN", lambda: gym.make("CartPole-v1"), 150, 0, ckpt, learning_starts=50,
                   batch_size=16, policy_kwargs={"net_arch": [8]})
    curve = sb3_runs.training_curve(ckpt)
    assert len(curve) > 1 and (curve["outcome"] == "").all()
    assert curve["step"].max() <= 150 and (curve["length"] > 0).all()


def test_evaluate_one_row_per_episode_and_deterministic(tmp_path):
    """Same seeds, two separate trainings: the same evaluation table (on CPU)."""
    model = sb3_runs.train("SAC", make_env, 100, 0, tmp_path / "a.zip", **TINY)
    twin = sb3_runs.train("SAC", make_env, 100, 0, tmp_path / "b.zip", **TINY)
    a = record_test_episodes(model, make_env(), episodes=3, seed=7, frame="world")
    b = record_test_episodes(twin, make_env(), episodes=3, seed=7, frame="world")
    assert len(a) == 3 and list(a["episode"]) == [0, 1, 2] and set(a["frame"]) == {"world"}
    assert set(a["success"].astype(int)) <= {0, 1}
    assert (a["return"] == a["cumulative_reward"]).all()
    assert a.equals(b)


def test_evaluate_without_metrics_records_return_and_length():
    import gymnasium as gym

    model = SAC("MlpPolicy", gym.make("Pendulum-v1"), seed=0, **TINY)
    table = record_test_episodes(model, gym.make("Pendulum-v1"), episodes=2, seed=0)
    assert list(table.columns) == ["seed", "episode", "return", "length"]
    assert (table["length"] == 200).all()
