"""The GPU path (``--device cuda``): each kind of agent trains a few steps on CUDA and acts.
Skipped where torch sees no CUDA device (CI, this project's CPU machines); run them where
one is."""

from __future__ import annotations

import gymnasium as gym
import pytest
import torch

from thesis_lib.agents import sb3_runs
from thesis_lib.agents.adaptive_sac import train_adaptive_sac
from thesis_lib.agents.dreamer import train_dreamer
from thesis_lib.agents.horizon import SET_B, AdaptiveHorizon
from thesis_lib.envs.socnav.recorder import record_test_episodes
from thesis_lib.experiments.ch7_dreamer_cell import DREAMER
from thesis_lib.models import sequence_model

pytestmark = pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device")

TINY_HYBRID = dict(predictor={"window": 8, "hidden": 8},
                   trainer={"train_every": 20, "gradient_steps": 2, "batch_size": 16,
                            "learning_starts": 40},
                   wrapper={"min_train_steps": 2},
                   sac={"learning_starts": 40, "batch_size": 32,
                        "policy_kwargs": {"net_arch": [16]}})


def test_sb3_sac_trains_on_cuda(tmp_path):
    model = sb3_runs.train("SAC", lambda: gym.make("Pendulum-v1"), 120, 0,
                           tmp_path / "sac.zip", learning_starts=50, device="cuda")
    assert model.device.type == "cuda"
    assert record_test_episodes(model, gym.make("Pendulum-v1"), 1, 0)["length"].iloc[0] > 0


def test_hybrid_trains_on_cuda(tmp_path):
    run = train_adaptive_sac(AdaptiveHorizon(SET_B), 150, 0, tmp_path / "h.zip",
                             device="cuda", **TINY_HYBRID)
    assert run.model.device.type == "cuda" and len(run.steps) == 150


def test_dreamer_trains_on_cuda(tmp_path):
    agent = train_dreamer(lambda: gym.make("CartPole-v1"), 150, 0, tmp_path / "d.pt",
                          "cglstm", DREAMER["smoke"], device="cuda")
    assert str(agent.device).startswith("cuda")


@pytest.mark.parametrize("variant", ["cell", "published"])
def test_cglstm_runs_on_cuda(variant):
    model = sequence_model("cglstm", 3, 8, variant=variant).to("cuda")
    out = model(torch.randn(4, 5, 3, device="cuda"))
    out = out[0] if isinstance(out, tuple) else out
    assert out.is_cuda and torch.isfinite(out).all()
