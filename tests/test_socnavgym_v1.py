"""SocNavGym-v1 as the env the author's chapter-5 code ran (github:robocomp/gsoc22-socnavenv
at 4d2cdb5 with ``env_timestep_1.yaml``): each fact where our first reading differed, and
the option that keeps that reading."""

from __future__ import annotations

from dataclasses import replace

import pytest

from thesis_lib.envs.socnav import SOCNAV_V1, SocNavEnv

STOP = 3  # the discrete "stop": the robot stays where it is


def _env(**overrides) -> SocNavEnv:
    """A SocNavGym-v1 env after reset; ``overrides`` replace config fields."""
    env = SocNavEnv(replace(SOCNAV_V1, **overrides))
    env.reset(seed=0)
    return env


@pytest.mark.parametrize(("distance", "succeeds"), [(0.79, True), (0.81, False)])
def test_success_within_robot_plus_goal_radius(distance, succeeds):
    env = _env(n_humans=(0, 0))
    env.place(robot=[0.0, 0.0], theta=0.0, goal=[distance, 0.0])
    *_, info = env.step(STOP)
    assert (info["outcome"] == "success") is succeeds


def test_success_radius_option_keeps_our_first_reading():
    env = _env(n_humans=(0, 0), goal_radius=0.5)
    env.place(robot=[0.0, 0.0], theta=0.0, goal=[0.79, 0.0])
    *_, info = env.step(STOP)
    assert info["outcome"] is None


@pytest.mark.parametrize(("max_steps", "last"), [(SOCNAV_V1.max_steps, 201), (200, 200)])
def test_the_episode_is_truncated_after_step_201(max_steps, last):
    env = _env(n_humans=(0, 0), max_steps=max_steps)
    env.place(robot=[0.0, 0.0], theta=0.0, goal=[3.0, 3.0])
    for t in range(1, last + 1):
        _, _, terminated, truncated, _ = env.step(STOP)
        assert not terminated and truncated is (t == last)
