"""LunarLander's success readings: landed (the default) and at rest, read from the
simulator; each outcome column made true and false."""

from __future__ import annotations

from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest
from gymnasium.envs.box2d.lunar_lander import heuristic

from thesis_lib.agents import landing
from thesis_lib.agents.evaluation import evaluate, summarise


def fake_lander(x: float = 10.0) -> SimpleNamespace:
    """The parts of gymnasium's LunarLander that :class:`landing.LandingLog` reads."""
    legs = [SimpleNamespace(ground_contact=False), SimpleNamespace(ground_contact=False)]
    inner = SimpleNamespace(legs=legs, lander=SimpleNamespace(awake=True,
                                                              position=SimpleNamespace(x=x)),
                            helipad_x1=8.0, helipad_x2=12.0)
    return SimpleNamespace(unwrapped=inner)


def fly(env: SimpleNamespace, legs_by_step: list[tuple[bool, bool]], *, end: str
        ) -> dict:
    """Step a fake lander through leg contacts; ``end``: crash, rest, timeout, or none."""
    log = landing.LandingLog(env)
    for t, (left, right) in enumerate(legs_by_step, start=1):
        env.unwrapped.legs[0].ground_contact, env.unwrapped.legs[1].ground_contact = left, right
        last = t == len(legs_by_step)
        if last and end == "rest":
            env.unwrapped.lander.awake = False
        log.step(t, terminated=last and end in ("crash", "rest"),
                 truncated=last and end == "timeout")
    return log.outcome()


def test_landed_and_still_firing_counts_as_landed_not_at_rest():
    out = fly(fake_lander(), [(False, False), (True, False), (True, True), (True, True)],
              end="timeout")
    assert out["landed"] and out["touchdown"] and out["timed_out"] and out["inside_flags"]
    assert not out["at_rest"] and not out["crashed"] and out["touchdown_step"] == 3.0


def test_resting_landing_is_both():
    out = fly(fake_lander(), [(False, False), (True, True), (True, True)], end="rest")
    assert out["landed"] and out["at_rest"] and not out["timed_out"]
    assert out["touchdown_step"] == 2.0


def test_crash_after_touchdown_is_no_landing():
    out = fly(fake_lander(x=3.0), [(True, True), (True, False)], end="crash")
    assert out["crashed"] and not out["landed"] and not out["at_rest"]
    assert out["touchdown"] and not out["inside_flags"]  # touched down outside the flags


def test_hovering_at_the_time_limit_is_no_landing():
    out = fly(fake_lander(), [(False, False)] * 3, end="timeout")
    assert not out["landed"] and not out["touchdown"] and out["timed_out"]
    assert np.isnan(out["touchdown_step"])


def test_readings_swap_success_and_path_length():
    rows = pd.DataFrame({"return": [1.0, 2.0], "length": [300, 1000], "success": [True, True],
                         "landed": [True, True], "at_rest": [True, False],
                         "touchdown_step": [150.0, 140.0], "inference_ms": [1.0, 1.0],
                         "simulation_ms": [1.0, 1.0], "seconds": [1.0, 1.0]})
    landed = summarise(landing.with_reading(rows))
    rest = summarise(landing.with_reading(rows, "at_rest"))
    assert landed["success_rate"] == 100.0 and landed["average_successful_path_length"] == 145
    assert rest["success_rate"] == 50.0 and rest["average_successful_path_length"] == 300
    with pytest.raises(ValueError, match="unknown LunarLander reading 'rested'.*landed"):
        landing.with_reading(rows, "rested")
    plain = pd.DataFrame({"success": [True]})
    assert landing.with_reading(plain) is plain  # not LunarLander: left as it is


class Heuristic:
    """gymnasium's own hand-written lander controller (it lands noise-free)."""

    def __init__(self, env: gym.Env):
        self.env = env

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return heuristic(self.env.unwrapped, obs), None


def test_real_episodes_carry_every_reading():
    env = gym.make("LunarLander-v3", continuous=True)
    assert landing.is_lunar_lander(env) and not landing.is_lunar_lander(gym.make("CartPole-v1"))
    good = evaluate(Heuristic(env), env, 3, seed=0)
    assert good["landed"].all() and good["at_rest"].all() and not good["crashed"].any()
    assert (good["success"] == good["landed"]).all()
    assert (good["path_length"] == good["touchdown_step"]).all()
    assert (good["touchdown_step"] < good["length"]).all()
    falling = evaluate(SimpleNamespace(predict=lambda *a, **k: (np.zeros(2, np.float32), None)),
                       env, 3, seed=0)
    assert falling["crashed"].all() and not falling["landed"].any()
    assert not falling["success"].any()
