"""SAC + CGLSTM training with the horizon log (thesis_lib.agents.adaptive_sac)."""

from __future__ import annotations

import numpy as np

from thesis_lib.agents.adaptive_sac import train_adaptive_sac
from thesis_lib.agents.horizon import SET_A, AdaptiveHorizon

TINY = dict(predictor={"window": 8, "hidden": 8},
            trainer={"train_every": 20, "gradient_steps": 2, "batch_size": 16,
                     "learning_starts": 40},
            wrapper={"min_train_steps": 2},
            sac={"learning_starts": 40, "batch_size": 32, "policy_kwargs": {"net_arch": [16]}})


def test_tiny_run_records_horizons_and_reloads(tmp_path):
    rule = AdaptiveHorizon(SET_A)
    ckpt = tmp_path / "set_a_seed0.zip"
    first = train_adaptive_sac(rule, 250, 0, ckpt, **TINY)
    assert not first.loaded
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
