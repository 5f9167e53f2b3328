"""The social-navigation engine: both registered configurations, every human model."""

from __future__ import annotations

from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st

import thesis_lib.envs  # noqa: F401  (registers the envs)
from thesis_lib.envs.socnav import LITE, OUTCOMES, SOCNAV_V1, SocNavConfig, SocNavEnv
from thesis_lib.envs.socnav import humans as hm

IDS = ("LiteSocNavGym-v0", "SocNavGym-v1")
MODELS = ("linear", "sfm", "orca", "random")
METRIC_RANGES = {"discomfort_rate": (0, 1), "personal_space_compliance": (0, 1),
                 "distance_travelled": (0, np.inf), "idle_time": (0, np.inf),
                 "simulation_time": (0, np.inf)}


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_and_render(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    check_env(env.unwrapped)
    env.reset(seed=0)
    img = env.render()
    assert img.ndim == 3 and img.shape[2] == 3 and img.dtype == np.uint8


def test_observation_sizes_match_the_author_env():
    assert LITE.obs_size == 24  # 3 human slots, one table
    assert replace(LITE, n_humans=(1, 4), max_humans=4).obs_size == 29
    assert SocNavEnv(SOCNAV_V1).observation_space.shape == (SOCNAV_V1.obs_size,)


def _episodes(env: SocNavEnv, n_steps: int, rng: np.random.Generator):
    """Random actions for ``n_steps``; yields each finished episode's final info."""
    env.reset(seed=int(rng.integers(1 << 30)))
    ended = 0
    for _ in range(n_steps):
        obs, r, terminated, truncated, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs) and np.isfinite(r)
        assert terminated + truncated <= 1
        if terminated or truncated:
            assert info["outcome"] in OUTCOMES and truncated == (info["outcome"] == "timeout")
            ended += 1
            yield info
            env.reset()
        else:
            assert info["outcome"] is None
    assert ended > 0


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("config", [LITE, SOCNAV_V1], ids=["lite", "v1"])
def test_random_actions_one_outcome_per_episode_and_metrics_in_range(config, model):
    env = SocNavEnv(replace(config, human_model=model, n_humans=(0, config.max_humans)))
    env.action_space.seed(1)
    for info in _episodes(env, 12_500, np.random.default_rng(0)):  # 8 × 12.5k = 10⁵ steps
        m = info["metrics"]
        assert sum(m[k] for k in ("success", "human_collision", "object_collision",
                                  "out_of_map", "max_steps_reached")) == 1
        for key, (lo, hi) in METRIC_RANGES.items():
            assert lo <= m[key] <= hi, (key, m[key])
        assert m["simulation_time"] == pytest.approx(m["path_length"] * config.dt)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.floats(allow_nan=True, allow_infinity=True, width=32),
                          st.floats(allow_nan=True, allow_infinity=True, width=32)),
                min_size=1, max_size=20), st.integers(0, 1000))
def test_any_action_is_clipped_or_refused(actions, seed):
    env = SocNavEnv(LITE)
    env.reset(seed=seed)
    for a in actions:
        a = np.array(a, np.float32)
        if not np.isfinite(a).all():
            with pytest.raises(ValueError, match="not finite"):
                env.step(a)
            continue
        obs, *_, terminated, truncated, _ = env.step(a)  # out of range: clipped
        assert env.observation_space.contains(obs)
        if terminated or truncated:
            env.reset()


def test_discrete_actions_and_their_errors():
    env = SocNavEnv(SOCNAV_V1)
    env.reset(seed=0)
    x0, th0 = env.robot.copy(), env.theta
    env.step(2)  # forward: 0.14 m along the heading
    assert np.linalg.norm(env.robot - x0) == pytest.approx(0.14)
    env.step(0)  # rotate left
    assert env.theta == pytest.approx((th0 + 0.387596899 + np.pi) % (2 * np.pi) - np.pi)
    for bad in (4, -1, 1.5):
        with pytest.raises(ValueError, match="0..3"):
            env.step(bad)


def test_continuous_action_mapping_moves_then_turns():
    env = SocNavEnv(replace(LITE, n_humans=(0, 0)))
    env.reset(seed=0)
    x0, th0 = env.robot.copy(), env.theta
    env.step(np.array([1.0, 1.0], np.float32))  # full speed, full left turn
    step = 1.4 * 0.1 * np.array([np.cos(th0), np.sin(th0)])  # along the *old* heading
    np.testing.assert_allclose(env.robot, x0 + step)
    assert env.theta == pytest.approx((th0 + np.pi / 2 * 0.1 + np.pi) % (2 * np.pi) - np.pi)


@pytest.mark.parametrize("config", [LITE, SOCNAV_V1], ids=["lite", "v1"])
def test_seeding_reproducible_and_instances_independent(config):
    def roll(env, seed):
        obs = [env.reset(seed=seed)[0]]
        env.action_space.seed(seed)
        for _ in range(30):
            o, *_ , te, tr, _ = env.step(env.action_space.sample())
            obs.append(o)
            if te or tr:
                break
        return np.stack(obs)

    a, b = SocNavEnv(config), SocNavEnv(config)
    np.testing.assert_array_equal(roll(a, 7), roll(b, 7))
    assert not np.array_equal(roll(a, 7)[0], roll(a, 8)[0])
    a.reset(seed=1)
    b.reset(seed=2)
    before = a.P.copy()
    for _ in range(5):
        b.step(b.action_space.sample())
    np.testing.assert_array_equal(a.P, before)


def test_robot_and_world_frame_observations_agree():
    world = SocNavEnv(replace(LITE, robot_view=False))
    robot = SocNavEnv(LITE)
    ow, _ = world.reset(seed=3)
    orb, _ = robot.reset(seed=3)
    goal_world = ow[4:6] - world.robot  # the world frame starts with the robot's (x, y)
    dist = np.linalg.norm(goal_world)
    assert np.linalg.norm(orb[2:4]) == pytest.approx(dist, rel=1e-5)  # rotation keeps length
    c, s = np.cos(robot.theta), np.sin(robot.theta)
    np.testing.assert_allclose(orb[2:4], [c * goal_world[0] + s * goal_world[1],
                                          -s * goal_world[0] + c * goal_world[1]], atol=1e-5)


def test_orca_head_on_swap_keeps_two_humans_apart():
    cfg = replace(LITE, human_model="orca", n_tables=0, human_speed=0.5)
    P = np.array([[-2.0, 0.02], [2.0, -0.02]])  # exact symmetry stalls ORCA; 2 cm breaks it
    G = P[::-1].copy()
    crowd = hm.OrcaCrowd(P, np.zeros((0, 4)), cfg)
    closest = np.inf
    for _ in range(200):
        P, _ = crowd.step(P, G, np.arange(2))
        closest = min(closest, np.linalg.norm(P[0] - P[1]))
    assert closest >= 2 * cfg.human_radius - 1e-3  # they pass without touching
    assert np.linalg.norm(P - G, axis=1).max() < 0.5  # and they do get across


def test_lite_reward_order_and_values():
    from thesis_lib.envs.socnav.rewards import reward

    d = np.array([0.2, 3.0])
    assert reward(LITE, "out_of_map", d) == -0.5 and reward(LITE, "success", d) == 1.0
    assert reward(LITE, "human_collision", d) == -0.5 and reward(LITE, "timeout", d) == -0.3
    assert reward(LITE, None, d) == pytest.approx(-0.003 + 0.005 * (0.2 - 0.5))
    assert reward(LITE, None, np.array([0.9])) == pytest.approx(-0.003)
    v1 = SOCNAV_V1
    assert reward(v1, "timeout", d) == -1.0
    assert reward(v1, None, d) == pytest.approx(-0.0005 + 0.01 * (0.2 - 0.9999))
    simple = replace(v1, reward="simple")
    assert reward(simple, None, d) == 0.0 and reward(simple, "success", d) == 1.0


@pytest.mark.parametrize(("field", "value", "message"), [
    ("robot_radius", -0.1, "robot_radius must be positive"),
    ("n_humans", (2, 9), "max_humans"),
    ("human_model", "boids", "human_model must be one of"),
    ("max_humans", 400, "do not fit"),
])
def test_invalid_configs_are_refused(field, value, message):
    kwargs = {field: value}
    if field == "max_humans":
        kwargs["n_humans"] = (1, 400)
    with pytest.raises(ValueError, match=message):
        replace(LITE, **kwargs)


def test_config_from_yaml(tmp_path):
    path = tmp_path / "crowded.yaml"
    path.write_text("n_humans: [4, 4]\nmax_humans: 4\nhuman_model: sfm\n")
    cfg = SocNavConfig.from_yaml(path)
    assert cfg.n_humans == (4, 4) and cfg.obs_size == 29
    path.write_text("n_humanz: 3\n")
    with pytest.raises(ValueError, match="unknown SocNavConfig fields"):
        SocNavConfig.from_yaml(path)


def test_vector_envs():
    envs = gym.vector.SyncVectorEnv([lambda: gym.make("LiteSocNavGym-v0") for _ in range(3)])
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (3, 24)
    for _ in range(300):  # autoreset carries on through episode ends
        obs, *_ = envs.step(envs.action_space.sample())
    envs.close()
    envs = gym.vector.AsyncVectorEnv([lambda: gym.make("SocNavGym-v1") for _ in range(2)])
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (2, SOCNAV_V1.obs_size)
    for _ in range(50):
        envs.step(envs.action_space.sample())
    envs.close()
    from stable_baselines3.common.env_util import make_vec_env

    vec = make_vec_env("SocNavGym-v1", n_envs=2, seed=0)
    assert vec.reset().shape == (2, SOCNAV_V1.obs_size)
    vec.step(np.array([2, 3]))
    vec.close()


def _drive(cfg, controller, episodes=20):
    from thesis_lib.envs.socnav.recorder import EpisodeRecorder

    env = EpisodeRecorder(SocNavEnv(cfg), controller=type(controller).__name__)
    for ep in range(episodes):
        env.reset(seed=ep)
        while True:
            *_, terminated, truncated, _ = env.step(controller(env.unwrapped))
            if terminated or truncated:
                break
    return env.frame()


def test_baseline_controllers_reach_the_goal_and_avoid_humans_better_than_a_straight_line():
    from thesis_lib.envs.socnav.controllers import ORCARobot, SFMRobot, go_to_goal

    # The unicycle follows ORCA's velocity only once it has turned, so a robot that starts
    # next to the table can graze it or stall there; the author's box (0.65 m around the
    # table, square corners) makes that likelier than real contact.
    for rule in ("contact", "box"):
        empty = replace(LITE, n_humans=(0, 0), table_collision=rule)
        assert _drive(empty, ORCARobot())["success"].mean() >= 0.9
    crowd = replace(LITE, n_humans=(6, 6), max_humans=6)  # 0.15 m humans: fewer collisions
    straight = _drive(crowd, go_to_goal)
    for controller in (ORCARobot(), SFMRobot()):
        df = _drive(crowd, controller)
        assert len(df) == 20 and set(df["controller"]) == {type(controller).__name__}
        assert df["human_collision"].sum() < straight["human_collision"].sum()
        assert df["success"].sum() > straight["success"].sum()


def test_controllers_speak_the_discrete_action_space_too():
    from thesis_lib.envs.socnav.controllers import ORCARobot, go_to_goal

    env = SocNavEnv(SOCNAV_V1)
    env.reset(seed=0)
    for controller in (go_to_goal, ORCARobot()):
        assert env.action_space.contains(controller(env))


def test_author_metric_readings_differ_where_they_should():
    def metrics(variant):
        env = SocNavEnv(replace(SOCNAV_V1, metric_variant=variant, max_steps=40,
                                n_humans=(0, 0)))
        env.reset(seed=4)
        for t in range(40):  # turn on the spot, then stop: both idle, only one a "stop"
            *_, terminated, truncated, info = env.step(0 if t < 20 else 3)
            if terminated or truncated:
                return info["metrics"]
        raise AssertionError("episode did not end")

    thesis, author = metrics("thesis"), metrics("author")
    assert thesis["idle_time"] == 40.0 and author["idle_time"] == 20.0  # dt = 1 s
    with pytest.raises(ValueError, match="metric_variant"):
        replace(LITE, metric_variant="paper")


def test_episode_to_gif(tmp_path):
    from PIL import Image

    from thesis_lib.envs.socnav.render import save_gif

    env = SocNavEnv(LITE, render_mode="rgb_array")
    env.reset(seed=0)
    frames = [env.render()]
    for _ in range(2):
        env.step(np.array([0.0, 0.2], np.float32))
        frames.append(env.render())
    path = save_gif(frames, tmp_path / "episode.gif")
    with Image.open(path) as gif:
        assert gif.n_frames == 3 and gif.size == frames[0].shape[1::-1]


def test_discomfort_reward_pays_for_progress_and_charges_for_closeness():
    from thesis_lib.envs.socnav.rewards import reward

    c = replace(SOCNAV_V1, reward="discomfort")
    far = np.array([5.0])
    assert reward(c, None, far, progress=0.5) > reward(c, None, far, progress=0.0)
    assert reward(c, None, np.array([0.1]), 0.0) < reward(c, None, far, 0.0)
    assert reward(c, "human_collision", far) == -1.0


# ----- the fast paths compute the same floats as the numpy ones -------------------------
def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def test_abs_of_a_complex_is_np_hypot():
    """The float paths take np.hypot as abs(complex(x, y)): both are C's hypot."""
    rng = np.random.default_rng(0)
    x, y = (rng.standard_normal(20_000) * 10.0 ** rng.integers(-300, 300, 20_000)
            for _ in range(2))
    special = [0.0, -0.0, 5e-324, -1e-310, 1e308, np.inf, -np.inf, np.nan, 1.0, -2.5]
    x = np.concatenate([x, np.repeat(special, len(special))])
    y = np.concatenate([y, np.tile(special, len(special))])
    got = np.array([abs(complex(u, v)) for u, v in zip(x.tolist(), y.tolist(), strict=True)])
    assert _same_bits(got, np.hypot(x, y))


@pytest.mark.parametrize("n", range(1, 9))
def test_sfm_in_floats_is_the_arrays_bit_for_bit(n):
    rng = np.random.default_rng(n)
    for trial in range(40):
        cfg = (SOCNAV_V1, LITE)[trial % 2]
        P, G = rng.uniform(-5, 5, (n, 2)), rng.uniform(-5, 5, (n, 2))
        V = rng.uniform(-0.3, 0.3, (n, 2))
        if trial % 5 == 0:
            P[0] = G[0]  # at its goal
        if trial % 7 == 0 and n > 1:
            P[1] = P[0]  # two humans on one point
        k = trial % 3
        boxes = np.c_[rng.uniform(-3, 3, (k, 2)), rng.uniform(0.2, 1.0, (k, 2))]
        if k and trial % 4 == 0:
            P[-1] = boxes[0, :2]  # inside a box
        others = None if trial % 3 == 0 else rng.uniform(-5, 5, (trial % 3, 2))
        args = (P, V, G, hm.box_bounds(boxes), cfg, others, 1 + trial % 10)
        for a, b in zip(hm._sfm_floats(*args), hm._sfm_arrays(*args), strict=True):
            assert _same_bits(a, b), (n, trial)


def _walk(cfg: SocNavConfig, episodes: int = 3) -> list[np.ndarray]:
    """Everything seen in a few seeded episodes of random actions."""
    env, rng, seen = SocNavEnv(cfg), np.random.default_rng(0), []
    for ep in range(episodes):
        obs, _ = env.reset(seed=ep)
        seen.append(obs)
        done = False
        while not done:
            obs, r, terminated, truncated, _ = env.step(int(rng.integers(4)))
            seen += [obs, np.array([r]), env.P, env.V, env.H, env.G]
            done = terminated or truncated
    return seen


@pytest.mark.parametrize("overrides", [{"human_model": "sfm"}, {},
                                       {"human_model": "sfm", "humans_see_robot": True},
                                       {"human_model": "sfm", "n_humans": (7, 7),
                                        "max_humans": 7}])
def test_socnavgym_v1_walks_the_same_with_numpy_arrays(monkeypatch, overrides):
    cfg = replace(SOCNAV_V1, **overrides)
    fast = _walk(cfg)
    monkeypatch.setattr(hm, "SFM_FLOATS_MAX_AGENTS", 0)  # every SFM step by _sfm_arrays
    assert all(_same_bits(a, b) for a, b in zip(fast, _walk(cfg), strict=True))


@pytest.mark.parametrize("sees", [False, True])
def test_orca_reset_simulator_walks_as_a_fresh_one_each_step(monkeypatch, sees):
    cfg = replace(SOCNAV_V1, human_model="orca", humans_see_robot=sees)
    reused = _walk(cfg)
    monkeypatch.setattr(hm, "RVO_MAX_LEAF_SIZE", 0)  # a new simulator every step
    assert all(_same_bits(a, b) for a, b in zip(reused, _walk(cfg), strict=True))


def test_sfm_source_compiles_for_each_shape():
    for shape in [(1, 0, 0), (3, 0, 0), (2, 1, 0), (3, 1, 2), (6, 2, 1)]:
        compile(hm.sfm_source(*shape), "<test>", "exec")
