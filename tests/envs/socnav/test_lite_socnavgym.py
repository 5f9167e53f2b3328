"""LiteSocNavGym-v0 as the author's env (``socnav_env.py`` of
github:goodluckoguzie/LiteSocNavGym): each fact where our first reading differed, and the
option that keeps that reading."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from thesis_lib.envs.socnav import LITE, SocNavEnv
from thesis_lib.envs.socnav import humans as hm

STAY = np.array([-1.0, 0.0], np.float32)  # v = 0, ω = 0: the robot stays where it is
FAR_TABLE = [[3.0, 3.0, 1.0, 0.6]]


def _env(**overrides) -> SocNavEnv:
    """A LiteSocNavGym env after reset; ``overrides`` replace config fields."""
    env = SocNavEnv(replace(LITE, **overrides))
    env.reset(seed=0)
    return env


@pytest.mark.parametrize(("centres", "collides"), [(0.299, True), (0.31, False)])
def test_a_human_collision_is_under_0_3_m_between_centres(centres, collides):
    env = _env(n_humans=(1, 1), human_speed=1e-6)  # the human all but stands still
    env.place(robot=[0.0, 0.0], theta=0.0, goal=[-3.0, -3.0], humans=[[centres, 0.0]],
              headings=[np.pi / 2], human_goals=[[centres, 3.5]], objects=FAR_TABLE)
    *_, info = env.step(STAY)
    assert (info["outcome"] == "human_collision") == collides


def test_the_discomfort_zone_reaches_0_8_m_between_centres():
    env = _env(n_humans=(1, 1), human_speed=1e-6)
    rewards = {}
    for centres in (0.79, 0.81):
        env.reset(seed=0)
        env.place(robot=[0.0, 0.0], theta=0.0, goal=[-3.0, -3.0], humans=[[centres, 0.0]],
                  headings=[np.pi / 2], human_goals=[[centres, 3.5]], objects=FAR_TABLE)
        _, rewards[centres], *_ = env.step(STAY)
    assert rewards[0.81] == pytest.approx(LITE.alive_reward)
    assert rewards[0.79] < LITE.alive_reward


def test_the_episode_times_out_after_step_251():
    env = _env(n_humans=(0, 0))
    env.place(robot=[0.0, 0.0], goal=[-3.0, -3.0], objects=FAR_TABLE)
    for step in range(1, 252):
        _, reward, terminated, truncated, info = env.step(STAY)
        assert not terminated and truncated == (step == 251), step
    assert info["outcome"] == "timeout" and reward == LITE.timeout_reward
    assert info["metrics"]["path_length"] == 251


@pytest.mark.parametrize(("rule", "point", "collides"), [
    ("box", [1.1, 0.9], True),  # 0.85 m from the corner, but inside the enlarged box
    ("box", [1.2, 0.0], False),  # 0.7 m from the long side
    ("contact", [1.1, 0.9], False),
    ("contact", [0.6, 0.0], True),  # 0.1 m from the short side: the robot touches it
])
def test_the_table_collision_is_a_square_box_around_the_table(rule, point, collides):
    env = _env(n_humans=(0, 0), table_collision=rule)
    env.place(robot=point, goal=[-3.0, -3.0], objects=[[0.0, 0.0, 1.0, 0.6]])
    *_, info = env.step(STAY)
    assert (info["outcome"] == "object_collision") == collides


def test_nothing_spawns_inside_the_enlarged_table_box():
    env = SocNavEnv(LITE)
    for seed in range(200):
        env.reset(seed=seed)
        (cx, cy, w, h), = env._boxes
        points = np.concatenate([[env.robot, env.goal], env.P, env.G])
        inside = ((np.abs(points[:, 0] - cx) < w / 2 + 0.65)
                  & (np.abs(points[:, 1] - cy) < h / 2 + 0.65))
        assert not inside.any(), seed


def _two_humans(update: str, second: list[float], heading: float) -> np.ndarray:
    """Human 0 at the origin walks +x; human 1 at ``second`` walks along ``heading``. The
    humans' places after one step."""
    env = _env(n_humans=(2, 2), human_update=update)
    ahead = np.add(second, 3 * np.array([np.cos(heading), np.sin(heading)]))
    env.place(robot=[-3.0, -3.0], goal=[-3.0, 3.0], objects=FAR_TABLE,
              humans=[[0.0, 0.0], second], headings=[0.0, heading],
              human_goals=[[3.0, 0.0], ahead])
    env.step(STAY)
    return env.P


def test_a_move_that_would_end_within_0_55_m_of_another_human_is_cancelled():
    # human 0 would end 0.54 m from human 1: it stays; human 1 steps sideways, 0.57 m away
    P = _two_humans("sequential", [0.57, 0.0], np.pi / 2)
    np.testing.assert_allclose(P, [[0.0, 0.0], [0.57, 0.03]], atol=1e-12)
    P = _two_humans("simultaneous", [0.57, 0.0], np.pi / 2)  # our earlier reading
    np.testing.assert_allclose(P, [[0.03, 0.0], [0.57, 0.03]], atol=1e-12)


def test_humans_move_one_at_a_time():
    # human 0 moves first, to 0.57 m from human 1; human 1, walking toward it, would end
    # 0.54 m from human 0's new place (0.57 m from its old one): it stays
    P = _two_humans("sequential", [0.6, 0.0], np.pi)
    np.testing.assert_allclose(P, [[0.03, 0.0], [0.6, 0.0]], atol=1e-12)


def test_a_move_that_would_end_within_0_65_m_of_the_table_is_cancelled():
    env = _env(n_humans=(1, 1))
    env.place(robot=[-3.0, -3.0], goal=[-3.0, 3.0], objects=[[0.0, 0.0, 1.0, 0.6]],
              humans=[[1.17, 0.0]], headings=[np.pi], human_goals=[[-3.0, 0.0]])
    env.step(STAY)  # it would end 0.64 m from the table's right side
    np.testing.assert_allclose(env.P, [[1.17, 0.0]], atol=1e-12)
    assert np.cos(env.H[0]) == pytest.approx(-1.0)  # facing the goal, it did not turn


def test_the_in_turn_rule_is_the_linear_rule_for_a_lone_human():
    rng = np.random.default_rng(0)
    bounds = hm.box_bounds(np.array(FAR_TABLE))
    for _ in range(50):
        P, G, th = rng.uniform(-2, 2, (1, 2)), rng.uniform(-2, 2, (1, 2)), rng.uniform(-3, 3, 1)
        a = hm.linear_step(P, th, G, bounds, LITE)
        b = hm.linear_step_in_turn(P, th, G, bounds, LITE)
        for x, y in zip(a, b, strict=True):
            np.testing.assert_allclose(x, y, atol=1e-12)


def test_the_world_frame_observation_starts_with_the_robot_position():
    env = SocNavEnv(replace(LITE, robot_view=False))
    assert env.observation_space.shape == (26,)  # 3 human slots, one table
    obs, _ = env.reset(seed=3)
    np.testing.assert_allclose(obs[:2], env.robot, atol=1e-6)
    np.testing.assert_allclose(obs[2:4], [np.cos(env.theta), np.sin(env.theta)], atol=1e-6)
    np.testing.assert_allclose(obs[4:6], env.goal, atol=1e-6)
    np.testing.assert_allclose(obs[6:8], env.P[0], atol=1e-6)  # the first human slot
    np.testing.assert_allclose(obs[-4:], [1, len(env.P) > 1, len(env.P) > 2, 1])
    ours = SocNavEnv(replace(LITE, robot_view=False, world_position=False))
    obs, _ = ours.reset(seed=3)  # our earlier reading: no position, 24-D
    assert obs.shape == (24,)
    np.testing.assert_allclose(obs[2:4], ours.goal, atol=1e-6)


def test_the_table_centre_is_drawn_within_3_0_by_3_2_m():
    env = SocNavEnv(replace(LITE, robot_view=False))
    centres = []
    for seed in range(400):
        obs, _ = env.reset(seed=seed)
        centres.append(obs[6 + 4 * LITE.max_humans:8 + 4 * LITE.max_humans])  # table x, y
    reach = np.abs(centres).max(axis=0)
    assert (reach <= [3.0, 3.2]).all() and (reach > [2.9, 3.1]).all(), reach
    inset = SocNavEnv(replace(LITE, object_spawn="inset"))  # our earlier ±2.5 m
    for seed in range(50):
        inset.reset(seed=seed)
        assert (np.abs(inset._boxes[0, :2]) <= 2.5).all()


def test_the_discrete_variant_is_the_author_5_by_5_grid():
    env = _env(action="discrete", n_humans=(0, 0))
    assert env.action_space.n == 25
    for action, (v, w) in {0: (0.0, -np.pi / 2), 4: (1.4, -np.pi / 2), 12: (0.7, 0.0),
                           13: (1.05, 0.0), 21: (0.35, np.pi / 2), 24: (1.4, np.pi / 2)}.items():
        env.place(robot=[0.0, 0.0], theta=0.0, goal=[-3.0, -3.0], objects=FAR_TABLE)
        env.step(action)
        np.testing.assert_allclose(env.robot, [v * 0.1, 0.0], atol=1e-12)
        assert env.theta == pytest.approx(w * 0.1)
    with pytest.raises(ValueError, match="0..24"):
        env.step(25)
    assert SocNavEnv(replace(LITE, action="discrete", discrete_set="four")).action_space.n == 4


def test_controllers_drive_the_grid_too():
    from thesis_lib.envs.socnav.controllers import ORCARobot, SFMRobot, go_to_goal

    env = _env(action="discrete")
    for controller in (go_to_goal, ORCARobot(), SFMRobot()):
        assert env.action_space.contains(controller(env))
    env.place(robot=[0.0, 0.0], theta=0.0, goal=[3.0, 0.0], objects=FAR_TABLE)
    assert go_to_goal(env) == 14  # straight ahead at full speed: (a0, a1) = (1, 0)


def test_no_minimum_start_goal_distance_by_default():
    def distances(cfg):
        env = SocNavEnv(cfg)
        return [np.linalg.norm(env.reset(seed=s)[0][2:4]) for s in range(300)]

    assert min(distances(LITE)) < 1.0  # the author's: none (0.17 m seen in his env)
    assert min(distances(replace(LITE, min_start_goal=2.0))) >= 2.0  # ours, an option


def test_three_humans_by_default_and_one_to_four_as_an_option():
    assert (LITE.n_humans, LITE.max_humans, LITE.obs_size) == ((1, 3), 3, 24)
    four = replace(LITE, n_humans=(1, 4), max_humans=4)
    env = SocNavEnv(four)
    counts = {env.reset(seed=seed)[1]["n_humans"] for seed in range(100)}
    assert counts == {1, 2, 3, 4} and env.observation_space.shape == (29,)
    assert SocNavEnv(replace(four, robot_view=False)).observation_space.shape == (31,)
