"""SAC + CGLSTM training with the horizon log (thesis_lib.agents.adaptive_sac)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest

from thesis_lib.agents import adaptive_sac
from thesis_lib.agents.adaptive_sac import train_adaptive_sac, training_curve
from thesis_lib.agents.horizon import SET_A, AdaptiveHorizon
from thesis_lib.foundation import progress

TINY = dict(predictor={"window": 8, "hidden": 8},
            trainer={"train_every": 20, "gradient_steps": 2, "batch_size": 16,
                     "learning_starts": 40},
            wrapper={"min_train_steps": 2},
            sac={"learning_starts": 40, "batch_size": 32, "policy_kwargs": {"net_arch": [16]}})


def test_tiny_run_records_horizons_and_reloads(tmp_path, monkeypatch):
    rule = AdaptiveHorizon(SET_A)
    ckpt, watched = tmp_path / "set_a_seed0.zip", tmp_path / "set_a_seed0_progress.json"
    monkeypatch.setenv(progress.PROGRESS_ENV, str(watched))
    first = train_adaptive_sac(rule, 250, 0, ckpt, **TINY)
    assert not first.loaded and first.meta["resumed_at"] is None
    state = progress.read(watched)
    assert state["steps"] == state["total"] == 250
    assert list((tmp_path / "set_a_seed0_tb" / "SAC_1").glob("events.out.tfevents.*"))
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    logged = EventAccumulator(str(tmp_path / "set_a_seed0_tb" / "SAC_1")).Reload()
    assert {"predictor/loss", "train/actor_loss"} <= set(logged.Tags()["scalars"])
    curve = training_curve(ckpt)  # the Monitor CSV: one row per episode, as the recorder's
    rows = pd.read_csv(tmp_path / "set_a_seed0.monitor.csv", skiprows=1, keep_default_na=False)
    assert list(rows.columns) == ["r", "l", "t", "outcome"] and len(rows) == len(curve)
    assert (curve["outcome"] == "").all()  # LunarLander names no outcome
    assert list(curve["step"]) == list(first.episodes["step"])
    assert list(curve["length"]) == list(first.episodes["length"])
    assert np.allclose(curve["return"], first.episodes["return"], atol=1e-5)
    used = first.steps["horizon"]
    assert len(first.steps) == 250 and (used > 0).sum() > 100
    assert set(used[used > 0]) <= set(SET_A)
    assert abs(sum(first.horizon_usage().values()) - 1) < 1e-9
    assert first.predictor_ms_per_step > 0 and first.train_seconds > 0
    assert int(first.predictor.n_updates) > 0
    ep = first.episodes
    assert len(ep) >= 1 and np.all(np.diff(ep["wall_s"]) > 0)
    assert np.all(np.diff(first.steps["wall_s"]) >= 0)
    assert ckpt.exists() and (tmp_path / "set_a_seed0.predictor.pt").exists()

    again = train_adaptive_sac(rule, 250, 0, ckpt, **TINY)
    assert again.loaded and again.train_seconds == first.train_seconds
    assert again.episodes.equals(first.episodes)
    assert int(again.predictor.n_updates) == int(first.predictor.n_updates)
    assert again.model.num_timesteps == first.model.num_timesteps

    other = train_adaptive_sac(rule, 260, 0, ckpt, **TINY)  # other settings: retrain
    assert not other.loaded and len(other.steps) == 260


def test_a_run_depends_on_its_seed_not_on_what_ran_before(tmp_path):
    """The predictor's first weights come from the seed: a run after other torch work (or in
    a fresh process) gives the same episodes."""
    import torch

    rule, runs = AdaptiveHorizon(SET_A), []
    for i, state in enumerate((1, 2)):
        torch.manual_seed(state)  # whatever ran before in the process
        runs.append(train_adaptive_sac(rule, 150, 0, tmp_path / f"run{i}.zip", **TINY))
    a, b = (r.predictor.state_dict() for r in runs)
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert runs[0].steps["entropy"].equals(runs[1].steps["entropy"])


MAKE_ENV = adaptive_sac.make_env


class KilledAt(gym.Wrapper):
    """LunarLander (continuous), killed at its ``at``-th step: the key is the same (a
    wrapper from outside the library does not enter it)."""

    def __init__(self, at: int):
        super().__init__(MAKE_ENV())
        self.at, self.n = at, 0

    def step(self, action):
        self.n += 1
        if self.n == self.at:
            raise KeyboardInterrupt("killed")
        return super().step(action)


def test_a_killed_run_resumes_from_its_latest_part(tmp_path, monkeypatch):
    rule, ckpt = AdaptiveHorizon(SET_A), tmp_path / "run.zip"
    whole = train_adaptive_sac(rule, 250, 0, tmp_path / "whole.zip", save_every=100, **TINY)
    with monkeypatch.context() as m:
        m.setattr(adaptive_sac, "make_env", lambda *a, **k: KilledAt(150))
        with pytest.raises(KeyboardInterrupt):
            train_adaptive_sac(rule, 250, 0, ckpt, save_every=100, **TINY)
    parts = tmp_path / "run_parts"
    assert sorted(p.name for p in parts.iterdir()) == [
        "part_100_steps.pt", "part_100_steps.zip", "part_monitor_100_steps.csv",
        "part_replay_buffer_100_steps.pkl"]
    at_part = (parts / "part_monitor_100_steps.csv").read_text()
    resumed = train_adaptive_sac(rule, 250, 0, ckpt, save_every=100, **TINY)
    assert not resumed.loaded and resumed.meta["resumed_at"] == 100
    assert resumed.model.num_timesteps == 250 and resumed.model.replay_buffer.size() == 250
    assert not parts.exists()
    steps = resumed.steps  # continuous: every step once, the first 100 from the part
    assert list(steps["step"]) == list(range(1, 251))
    assert np.all(np.diff(steps["wall_s"]) >= 0)
    assert steps.iloc[:100][["step", "horizon"]].equals(whole.steps.iloc[:100][["step", "horizon"]])
    assert np.allclose(steps["entropy"][:100], whole.steps["entropy"][:100], equal_nan=True)
    ep = resumed.episodes
    assert list(ep["episode"]) == list(range(1, len(ep) + 1)) and len(ep) >= 2
    assert ep["step"].is_monotonic_increasing and np.all(np.diff(ep["wall_s"]) > 0)
    assert resumed.train_seconds > steps["wall_s"].iloc[99]  # the part's seconds added up
    # the predictor's trainer carried on its schedule: as many rounds as without the kill
    assert resumed.meta["predictor_updates"] == whole.meta["predictor_updates"] > 0
    assert sum(int(v) for v in resumed.meta["horizon_counts"].values()) >= 100
    monitor = (tmp_path / "run.monitor.csv").read_text()
    assert monitor.startswith(at_part)  # cut back to the part, then appended to
    curve = training_curve(ckpt)
    assert curve["step"].is_monotonic_increasing and curve["step"].max() <= 250
    assert [p.name for p in (tmp_path / "run_tb").iterdir()] == ["SAC_1"]

    again = train_adaptive_sac(rule, 250, 0, ckpt, save_every=100, **TINY)
    assert again.loaded and again.meta["resumed_at"] == 100
    fresh = train_adaptive_sac(rule, 250, 0, ckpt, save_every=100, force=True, **TINY)
    assert not fresh.loaded and fresh.meta["resumed_at"] is None
    assert fresh.steps.equals(whole.steps.assign(wall_s=fresh.steps["wall_s"]))
