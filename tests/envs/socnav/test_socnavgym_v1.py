"""SocNavGym-v1 as the env the author's chapter-5 code ran (github:robocomp/gsoc22-socnavenv
at 4d2cdb5 with ``env_timestep_1.yaml``): each fact where our first reading differed, and
the option that keeps that reading."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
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


def _one_human(**overrides) -> SocNavEnv:
    """One ORCA human at the origin walking along +x, the robot far away."""
    env = _env(n_humans=(1, 1), human_model="orca", **overrides)
    env.place(robot=[-4.0, -4.0], theta=0.0, goal=[-4.0, 4.0], humans=[[0.0, 0.0]],
              headings=[0.0], human_goals=[[3.0, 0.0]])
    return env


def test_a_human_is_0_36_m_in_radius():
    assert SOCNAV_V1.human_radius == 0.36  # the author's diameter 0.72


@pytest.mark.parametrize("model", ["orca", "sfm", "random"])
def test_humans_advance_at_most_0_14_m_per_step(model):
    env = SocNavEnv(replace(SOCNAV_V1, human_model=model))
    steps = []
    for seed in range(3):
        env.reset(seed=seed)
        for _ in range(60):
            before = env.P.copy()
            _, _, terminated, truncated, _ = env.step(STOP)
            steps.append(np.hypot(*(env.P - before).T))
            if terminated or truncated:
                break
    steps = np.concatenate(steps)
    assert steps.max() <= 0.14 + 1e-6 and steps.max() > 0.1  # RVO2 works in float32


@pytest.mark.parametrize(("threshold", "moves"), [(SOCNAV_V1.human_speed_threshold, False),
                                                  (0.0, True)])
def test_a_human_slower_than_0_05_stays_put(threshold, moves):
    env = _one_human(human_speed=0.04, human_speed_threshold=threshold)
    env.step(STOP)
    assert bool(env.P[0, 0] > 0.03) is moves and bool(np.all(env.V == 0)) is not moves


def test_humans_start_at_a_random_speed_up_to_0_14():
    speeds = []
    for seed in range(10):
        env = SocNavEnv(SOCNAV_V1)
        env.reset(seed=seed)
        np.testing.assert_allclose(np.arctan2(env.V[:, 1], env.V[:, 0]), env.H, atol=1e-9)
        speeds.append(np.hypot(*env.V.T))
    speeds = np.concatenate(speeds)
    assert speeds.min() > 0 and speeds.max() <= 0.14 and speeds.std() > 0.02
    env = _env(human_initial_speed="zero")
    assert np.all(env.V == 0)


@pytest.mark.parametrize(("goal_x", "radius", "new_goal"), [
    (0.74, SOCNAV_V1.human_goal_radius, True),  # 0.60 m left after the step: within 0.61
    (0.76, SOCNAV_V1.human_goal_radius, False),  # 0.62 m left
    (0.74, 0.5, False),  # our first reading: within 0.5
])
def test_a_human_takes_a_new_goal_within_0_61_m(goal_x, radius, new_goal):
    env = _one_human(human_goal_radius=radius)
    env.place(human_goals=[[goal_x, 0.0]])
    env.step(STOP)
    assert env.P[0, 0] == pytest.approx(0.14)
    assert bool(not np.allclose(env.G[0], [goal_x, 0.0])) is new_goal


def _reward_beside(centres: float, **overrides) -> float:
    """The step's reward with the robot stopped and one human ``centres`` m ahead of it,
    walking straight at it (ORCA, 0.14 m per step)."""
    env = _env(n_humans=(1, 1), human_model="orca", **overrides)
    env.place(robot=[0.0, 0.0], theta=0.0, goal=[-4.0, 4.0], humans=[[centres, 0.0]],
              headings=[np.pi], human_goals=[[-4.0, 0.0]])
    _, r, terminated, truncated, _ = env.step(STOP)
    assert not (terminated or truncated)
    return r


def test_alive_reward_only_with_a_human_in_the_discomfort_distance():
    far = _reward_beside(3.0)  # a surface distance over 2 m after the step
    assert far == 0.0
    assert _reward_beside(3.0, alive_in_discomfort_only=False) == -0.0005
    near = 0.66 + 0.5 + 0.14  # 0.5 m surface distance after the step, 0.36 m swept
    assert _reward_beside(near, discomfort_measure="current") == pytest.approx(
        -0.0005 + 0.01 * (0.5 - 0.9999))


def test_discomfort_is_measured_to_the_segment_the_human_sweeps_next():
    centres = 0.66 + 1.07 + 0.14  # 1.07 m surface distance after the step, 0.93 m swept
    assert _reward_beside(centres, discomfort_measure="current") == 0.0
    assert _reward_beside(centres) == pytest.approx(-0.0005 + 0.01 * (0.93 - 0.9999),
                                                    abs=1e-6)


@pytest.mark.parametrize(("x", "outcome"), [(4.49, None), (4.5, "object_collision"),
                                            (-4.5, "object_collision")])
def test_the_robot_hits_a_wall_at_4_5_m(x, outcome):
    for xy in ([x, 0.0], [0.0, x]):
        env = _env(n_humans=(0, 0))
        env.place(robot=xy, theta=0.0, goal=[-xy[0] / 2, -xy[1] / 2])
        _, r, terminated, _, info = env.step(STOP)
        assert info["outcome"] == outcome and terminated is (outcome is not None)
        assert r == (-1.0 if outcome else 0.0)


def test_without_walls_the_robot_leaves_the_map_at_5_m():
    env = _env(n_humans=(0, 0), walls=False)
    env.place(robot=[4.9, 0.0], theta=0.0, goal=[-3.0, 0.0])
    assert env.step(STOP)[-1]["outcome"] is None
    assert env.step(2)[-1]["outcome"] == "out_of_map"  # forward: 4.9 + 0.14 > 5.0


def _continuous(**overrides) -> SocNavEnv:
    env = _env(n_humans=(0, 0), action="continuous", **overrides)
    env.place(robot=[0.0, 0.0], theta=0.0, goal=[3.0, 3.0])
    return env


def test_a_zero_continuous_action_keeps_the_robot_still():
    env = _continuous()
    env.step(np.array([0.0, 0.0], np.float32))
    assert np.all(env.robot == 0.0) and env.theta == 0.0
    env = _continuous(speed_mapping="forward")  # our first reading: half speed
    env.step(np.array([0.0, 0.0], np.float32))
    assert env.robot[0] == pytest.approx(0.07)


def test_a_negative_a0_reverses_clipped_at_0_14():
    env = _continuous()
    env.step(np.array([-0.5, 0.0], np.float32))
    np.testing.assert_allclose(env.robot, [-0.07, 0.0])
    env.step(np.array([-3.0, 0.0], np.float32))  # out of range: clipped to -0.14 m
    np.testing.assert_allclose(env.robot, [-0.21, 0.0])


@pytest.mark.parametrize("order", ["turn_move", "move_turn"])
def test_the_robot_turns_first_then_moves(order):
    env = _continuous(robot_update=order)
    env.step(np.array([1.0, 1.0], np.float32))
    w = 0.387596899
    assert env.theta == pytest.approx(w)
    heading = w if order == "turn_move" else 0.0
    np.testing.assert_allclose(env.robot, [0.14 * np.cos(heading), 0.14 * np.sin(heading)])


def test_a_discrete_turn_is_0_387596899_rad():
    env = _env(n_humans=(0, 0))
    env.place(robot=[0.0, 0.0], theta=0.0, goal=[3.0, 3.0])
    env.step(0)  # left
    assert env.theta == pytest.approx(0.387596899, abs=1e-12)
    env.step(2)  # forward, along the new heading
    np.testing.assert_allclose(env.robot, 0.14 * np.array([np.cos(0.387596899),
                                                            np.sin(0.387596899)]))


def test_the_agents_observation_is_23_d():
    env = _env(n_humans=(1, 1), max_humans=3, human_model="orca")
    assert SOCNAV_V1.obs_size == 23 and env.observation_space.shape == (23,)
    env.place(robot=[1.0, 1.0], theta=np.pi / 2, goal=[1.0, 3.0], humans=[[3.0, 1.0]],
              headings=[np.pi], human_goals=[[-3.0, 1.0]])
    obs, *_ = env.step(0)  # turn left: the robot now faces −x; the human walks along −x
    theta, human = env.theta, env.P[0] - env.robot
    c, s = np.cos(theta), np.sin(theta)
    to_robot = np.array([[c, -s], [s, c]])
    np.testing.assert_allclose(obs[:2], (env.goal - env.robot) @ to_robot, atol=1e-6)
    dth = env.H[0] - theta
    relative = np.hypot(*env.V[0])  # the robot stood still: v = 0
    np.testing.assert_allclose(obs[2:9], [*(human @ to_robot), np.sin(dth), np.cos(dth), 0.36,
                                          relative, -0.387596899], atol=1e-6)
    assert relative == pytest.approx(0.14, abs=1e-6)
    assert np.all(obs[9:] == 0)  # two empty slots


def test_the_relative_speed_subtracts_the_robots_velocity():
    env = _env(n_humans=(1, 1), human_model="orca")
    env.place(robot=[0.0, -3.0], theta=0.0, goal=[4.0, -3.0], humans=[[0.0, 2.0]],
              headings=[0.0], human_goals=[[4.0, 2.0]])
    obs, *_ = env.step(2)  # both move along +x at 0.14 m per step
    assert obs[2 + 5] == pytest.approx(0.0, abs=1e-6) and obs[2 + 6] == 0.0


def test_the_workbook_observation_stays_an_option():
    env = _env(observation="workbook")
    assert env.observation_space.shape == (19,) and env._obs().shape == (19,)
    with pytest.raises(ValueError, match="no object slots"):
        replace(SOCNAV_V1, n_tables=1)


@pytest.mark.parametrize(("params", "straight"), [(SOCNAV_V1.orca_parameters, True),
                                                  ("crowdnav", False)])
def test_orca_humans_look_1_44_m_ahead(params, straight):
    env = _env(n_humans=(2, 2), human_model="orca", orca_parameters=params)
    env.place(robot=[-4.0, -4.0], theta=0.0, goal=[-4.0, 4.0], humans=[[-1.0, 0.0], [1.0, 0.0]],
              headings=[0.0, np.pi], human_goals=[[4.0, 0.0], [-4.0, 0.0]])
    env.step(STOP)  # 2 m apart: beyond 1.44 m, but a collision within ORCA's 5 s horizon
    ahead = np.allclose(env.P, [[-0.86, 0.0], [0.86, 0.0]], atol=1e-5)
    assert ahead is straight


@pytest.mark.parametrize(("rebuild", "same"), [(SOCNAV_V1.orca_rebuild, True), (False, False)])
def test_orca_is_rebuilt_every_step_so_only_the_positions_matter(rebuild, same):
    def step_from_the_same_state(history: int):
        env = _env(n_humans=(2, 2), human_model="orca", orca_rebuild=rebuild)
        env.place(robot=[-4.0, -4.0], theta=0.0, goal=[-4.0, 4.0],
                  humans=[[-2.0, -2.0], [2.0, 2.0]], headings=[0.0, 0.0],
                  human_goals=[[-2.0, 3.0], [2.0, -3.0]])
        for _ in range(history):  # the humans walk across, and ORCA's agents keep that
            env.step(STOP)
        env.place(robot=[-4.0, -4.0], theta=0.0, goal=[-4.0, 4.0],
                  humans=[[-0.6, 0.05], [0.6, 0.0]], headings=[0.0, np.pi],
                  human_goals=[[4.0, 0.0], [-4.0, 0.0]])
        env.step(STOP)
        return env.P.copy()

    moved = np.abs(step_from_the_same_state(0) - step_from_the_same_state(3)).max()
    assert bool(moved < 1e-9) is same
    assert SOCNAV_V1.orca_rebuild


@pytest.mark.parametrize(("walls", "stopped"), [(True, True), (False, False)])
def test_orca_humans_keep_out_of_the_walls(walls, stopped):
    env = _env(n_humans=(1, 1), human_model="orca", walls=walls)
    env.place(robot=[-4.0, -4.0], theta=0.0, goal=[-4.0, 4.0], humans=[[4.0, 0.0]],
              headings=[0.0], human_goals=[[5.5, 0.0]])
    for _ in range(4):
        env.step(STOP)
    assert bool(env.P[0, 0] <= 4.8 - 0.36 + 1e-6) is stopped


@pytest.mark.parametrize(("p", "sees"), [(1.0, True), (0.0, False)])
def test_sfm_humans_avoid_the_robot_with_a_probability(p, sees):
    def after_a_step(**overrides):
        env = _env(n_humans=(1, 1), human_model="sfm", **overrides)
        env.place(robot=[0.0, 0.0], theta=0.0, goal=[-4.0, 4.0], humans=[[0.8, -0.3]],
                  headings=[np.pi / 2], human_goals=[[0.8, 3.0]])
        env.step(STOP)
        return env.P.copy()
    np.testing.assert_array_equal(after_a_step(sfm_avoid_robot=p),
                                  after_a_step(humans_see_robot=sees, sfm_avoid_robot=0.0))
    assert not np.allclose(after_a_step(humans_see_robot=True), after_a_step(sfm_avoid_robot=0.0))
    assert SOCNAV_V1.sfm_avoid_robot == 0.05


@pytest.mark.parametrize(("centres", "collides"), [(0.65, True), (0.67, False)])
def test_a_human_collision_is_under_0_66_m_between_centres(centres, collides):
    env = _env(n_humans=(1, 1), human_model="orca", human_speed=0.01)  # under 0.05: stays
    env.place(robot=[0.0, 0.0], theta=0.0, goal=[-4.0, 4.0], humans=[[centres, 0.0]],
              headings=[0.0], human_goals=[[centres, 3.0]])
    *_, info = env.step(STOP)
    assert env.P[0, 0] == centres and (info["outcome"] == "human_collision") is collides


@pytest.mark.parametrize(("minimum", "closest"), [(SOCNAV_V1.min_start_goal, 0.8), (2.0, 2.0)])
def test_the_goal_starts_at_least_0_8_m_from_the_robot(minimum, closest):
    env = SocNavEnv(replace(SOCNAV_V1, min_start_goal=minimum))
    gaps = []
    for seed in range(300):
        env.reset(seed=seed)
        gaps.append(float(np.hypot(*(env.goal - env.robot))))
    assert min(gaps) >= closest and (min(gaps) < 2.0) is (closest < 2.0)
