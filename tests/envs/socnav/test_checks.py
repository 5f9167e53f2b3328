"""Every environment setting and action is checked: SocNavConfig's fields (each on its own
and across fields), misspelt field names, SocNav actions, and FallingBall's ``size`` and
episode end (issue 20)."""

from __future__ import annotations

import math
import re
import typing
from dataclasses import asdict, fields, replace

import gymnasium as gym
import numpy as np
import pytest

import thesis_lib.envs  # noqa: F401  (registers the envs)
from thesis_lib.envs import FallingBallEnv
from thesis_lib.envs.falling_ball import EPISODE_STEPS
from thesis_lib.envs.socnav import LITE, SOCNAV_V1, SocNavConfig, SocNavEnv
from thesis_lib.envs.socnav import config as sc

ANY_SIGN, CHOICES, INT_MINIMUM = sc.ANY_SIGN, sc.CHOICES, sc.INT_MINIMUM
NON_NEGATIVE, POSITIVE, PROBABILITIES = sc.NON_NEGATIVE, sc.POSITIVE, sc.PROBABILITIES
NAN, INF = float("nan"), float("inf")
#: Values no field of a kind accepts.
BAD_BY_KIND = {
    "float": [NAN, INF, -INF, True, "x", None, 1 + 0j],
    "int": [2.5, 2.0, True, "x", None, NAN],
    "bool": [1, 0, "yes", None, NAN],
    "str": ["nope", 1, None, True],
    "int pair": [(1,), (1, 2, 3), (1.5, 2), (True, 2), "x", 3, None, (NAN, 2)],
    "size pair": [(1.0,), (1.0, 0.5, 0.2), (0.0, 0.5), (-1.0, 0.5), (NAN, 0.5),
                  (INF, 0.5), ("x", 0.5), (True, 0.5), 1.0, None],
    "dict": [[], None, "x"],
}


def _bad_values(name: str, kind: str) -> list:
    """What ``name`` must refuse: its kind's bad values and those outside its range."""
    bad = list(BAD_BY_KIND[kind])
    if name in POSITIVE:
        bad += [0.0, 0, -1.0, -1e-12]
    if name in NON_NEGATIVE:
        bad += [-1.0, -1e-12]
    if name in PROBABILITIES:
        bad += [-0.1, 1.5]
    if kind == "int":
        bad += [INT_MINIMUM.get(name, 0) - 1]
    if name == "n_humans":
        bad += [(-1, 2), (2, 1), (0, LITE.max_humans + 1)]
    return bad


FIELDS = [f.name for f in fields(SocNavConfig)]
_HINTS = typing.get_type_hints(SocNavConfig)
KINDS = {name: {float: "float", int: "int", bool: "bool", str: "str",
                tuple[int, int]: "int pair", tuple[float, float]: "size pair",
                dict[str, typing.Any]: "dict"}[_HINTS[name]] for name in FIELDS}


# ----- SocNavConfig: each field ---------------------------------------------------------
def test_every_field_has_a_kind_and_every_float_one_range_rule():
    assert set(KINDS) == set(FIELDS)
    floats = {n for n, k in KINDS.items() if k == "float"}
    groups = [POSITIVE, NON_NEGATIVE, PROBABILITIES, ANY_SIGN]
    assert sorted(n for g in groups for n in g) == sorted(floats)  # each exactly once
    assert set(CHOICES) == {n for n, k in KINDS.items() if k == "str"}


@pytest.mark.parametrize("name", FIELDS)
def test_every_field_refuses_its_bad_values(name):
    """Iterates all the fields: each has bad values, each is refused naming the field."""
    bad = _bad_values(name, KINDS[name])
    assert bad, name
    for value in bad:
        with pytest.raises(ValueError, match=rf"invalid SocNavConfig: .*\b{name}\b") as e:
            replace(LITE, **{name: value})
        assert "Traceback" not in str(e.value), (name, value)


@pytest.mark.parametrize("name", sorted(NON_NEGATIVE))
def test_fields_that_may_be_zero_accept_zero(name):
    assert getattr(replace(LITE, **{name: 0.0}), name) == 0.0


@pytest.mark.parametrize("name", sorted(ANY_SIGN))
def test_reward_coefficients_take_either_sign(name):
    for value in (-2.5, 0.0, 2.5, -3):
        assert getattr(replace(LITE, **{name: value}), name) == value


@pytest.mark.parametrize("name", sorted(PROBABILITIES))
def test_probabilities_accept_zero_to_one(name):
    for value in (0.0, 0.5, 1.0, 1):
        replace(LITE, **{name: value})


def test_numbers_of_any_numeric_type_are_accepted_and_stored_as_given():
    cfg = replace(LITE, dt=np.float64(0.1), v_max=1, max_steps=np.int64(20), walls=np.True_,
                  n_humans=(np.int64(1), 2), table_size=(1, np.float32(0.5)))
    assert cfg.dt == 0.1 and cfg.max_steps == 20 and cfg.walls
    assert cfg.n_humans == (1, 2)


def test_lists_for_the_pairs_become_tuples():
    cfg = replace(LITE, n_humans=[1, 2], table_size=[1.0, 0.5])
    assert cfg.n_humans == (1, 2) and isinstance(cfg.n_humans, tuple)
    assert cfg.table_size == (1.0, 0.5) and isinstance(cfg.table_size, tuple)
    assert cfg == replace(LITE, n_humans=(1, 2), table_size=(1.0, 0.5))


@pytest.mark.parametrize(("kwargs", "names"), [
    # the failures of issue 20: crashes at reset, NaN/inf observations or rewards, or
    # nonsense passing silently
    ({"n_tables": -1}, ["n_tables"]),
    ({"n_humans": (-2, -1)}, ["n_humans"]),
    ({"half_size": -4.0, "spawn_half": -3.5}, ["half_size", "spawn_half"]),
    ({"dt": INF}, ["dt"]),
    ({"human_speed": INF, "v_max": INF}, ["human_speed", "v_max"]),
    ({"goal_reward": NAN, "alive_reward": NAN}, ["goal_reward", "alive_reward"]),
    ({"table_size": (0.0, 0.0), "plant_size": (-0.4, 0.4)}, ["table_size", "plant_size"]),
    ({"max_steps": 2.5}, ["max_steps"]),
    ({"personal_space": NAN}, ["personal_space"]),
], ids=["negative-count", "negative-humans", "negative-half-size", "infinite-dt",
        "infinite-speeds", "nan-rewards", "zero-sizes", "float-max-steps", "nan-personal-space"])
def test_the_reported_bad_configs_are_refused_at_construction(kwargs, names):
    with pytest.raises(ValueError, match="invalid SocNavConfig") as e:
        replace(LITE, **kwargs)
    for name in names:
        assert name in str(e.value)


def test_all_problems_are_listed_at_once():
    bad = {"dt": NAN, "max_steps": 0, "walls": "yes", "n_humans": (1,), "reward": "x",
           "sfm_avoid_robot": 2.0, "timeout_reward": INF, "table_size": (1.0,)}
    with pytest.raises(ValueError) as e:
        replace(LITE, **bad)
    message = str(e.value)
    assert message.startswith("invalid SocNavConfig: ")
    for name in bad:
        assert re.search(rf"\b{name}\b", message), name
    assert message.count("; ") == len(bad) - 1  # one problem each, no follow-on crash


# ----- SocNavConfig: across fields ------------------------------------------------------
@pytest.mark.parametrize(("kwargs", "message"), [
    ({"walls": True, "wall_thickness": 0.0}, "wall_thickness must be positive with walls"),
    ({"walls": True, "wall_thickness": 3.9}, "walls leave the robot no room"),
    ({"reward": "discomfort", "discomfort_distance": 0.0}, 'reward="discomfort"'),
    ({"table_size": (8.0, 0.6)}, "table_size .* does not fit"),
    ({"object_spawn": "inset", "table_size": (4.0, 0.6)}, "table_size .* does not fit"),
    ({"n_plants": 1, "plant_size": (7.5, 0.4)}, "plant_size .* does not fit"),
    ({"spawn_half": 4.0}, "spawn_half must be inside the map"),
    ({"n_humans": (2, 4)}, "max_humans"),
    ({"observation": "author"}, "no object slots"),
], ids=["walls-zero-thick", "walls-no-room", "discomfort-zero", "table-too-big",
        "table-too-big-inset", "plant-too-big", "spawn-outside", "humans-over-slots",
        "author-with-table"])
def test_cross_field_checks(kwargs, message):
    with pytest.raises(ValueError, match=message):
        replace(LITE, **kwargs)


def test_cross_field_checks_keep_what_is_valid():
    replace(LITE, walls=True)  # LITE's 0.2 m walls
    replace(LITE, reward="discomfort")
    replace(LITE, n_tables=0, table_size=(100.0, 100.0))  # no table: its size is unused
    replace(LITE, wall_thickness=0.0)  # no walls: the thickness is unused


# ----- every configuration the library uses ---------------------------------------------
def _library_configs() -> dict[str, SocNavConfig]:
    from thesis_lib.envs.socnav.config import REWARDS
    from thesis_lib.experiments import ch2_sac_frames, ch2_timestep_window

    configs = {"LITE": LITE, "SOCNAV_V1": SOCNAV_V1}
    configs.update({f"ch2_sac_frames {k}": v for k, v in ch2_sac_frames.FRAMES.items()})
    configs.update({f"ch2_timestep_window dt={dt}": ch2_timestep_window.config(dt)
                    for dt in ch2_timestep_window.TIMESTEPS})
    # built in notebooks, benchmarks/socnav.py and the docstrings (copied here)
    chapter6 = replace(SOCNAV_V1, n_humans=(4, 4), max_humans=4, n_tables=1, n_plants=1,
                       observation="workbook")
    configs["ch6 Table 6.9 / ch2 snapshots"] = chapter6
    configs["socnav_rollouts docstring"] = replace(SOCNAV_V1, n_humans=(4, 4), max_humans=4)
    configs["thesis 1-4 humans"] = replace(LITE, n_humans=(1, 4), max_humans=4)
    joystick = replace(SOCNAV_V1, n_humans=(2, 2), max_humans=2)
    configs.update({f"ch2 joystick reward={r}": replace(joystick, reward=r) for r in REWARDS})
    for model in ("linear", "sfm", "orca", "random"):
        for n in (1, 4, 10, 20):
            configs[f"benchmark {model} {n}"] = replace(
                LITE, n_humans=(n, n), max_humans=n, human_model=model,
                spawn_half=3.5 if n <= 10 else 3.9, max_steps=5001)
    for model in ("linear", "sfm", "orca", "random"):  # tests/envs/socnav/test_core.py's
        for base in (LITE, SOCNAV_V1):
            configs[f"{model} on {base.reward}"] = replace(
                base, human_model=model, n_humans=(0, base.max_humans))
    return configs


def test_every_configuration_the_library_uses_still_validates(tmp_path):
    import yaml

    for label, cfg in _library_configs().items():
        assert SocNavConfig(**cfg.as_dict()) == cfg, label  # validated again
        path = tmp_path / "cfg.yaml"
        raw = {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(cfg).items()}
        path.write_text(yaml.safe_dump(raw))
        assert SocNavConfig.from_yaml(path) == cfg, label
    for env_id in ("LiteSocNavGym-v0", "SocNavGym-v1", "FallingBall-v0"):
        gym.make(env_id).reset(seed=0)


# ----- misspelt fields ------------------------------------------------------------------
def _assert_names_the_field(error: pytest.ExceptionInfo) -> None:
    message = str(error.value)
    assert "unknown SocNavConfig fields" in message and "'n_humanz'" in message
    assert "did you mean 'n_humans'" in message
    assert "SocNavConfig(" not in message and "half_size" not in message  # no config dump


@pytest.mark.parametrize("make", [
    lambda: SocNavEnv(n_humanz=3),
    lambda: SocNavEnv(SOCNAV_V1, n_humanz=3),
    lambda: gym.make("LiteSocNavGym-v0", n_humanz=3),
    lambda: gym.make("SocNavGym-v1", n_humanz=3),
    lambda: SocNavConfig(n_humanz=3),
    lambda: replace(LITE, n_humanz=3),
], ids=["env", "env-v1", "make-lite", "make-v1", "config", "replace"])
def test_a_misspelt_field_is_named_with_its_closest_spellings(make):
    with pytest.raises(ValueError) as e:
        make()
    _assert_names_the_field(e)


def test_a_misspelt_field_in_yaml_is_named_with_its_closest_spellings(tmp_path):
    path = tmp_path / "typo.yaml"
    path.write_text("n_humanz: [1, 2]\nmax_humans: 3\n")
    with pytest.raises(ValueError) as e:
        SocNavConfig.from_yaml(path)
    _assert_names_the_field(e)
    assert str(path) in str(e.value)
    path.write_text("- n_humans\n")
    with pytest.raises(ValueError, match="mapping"):
        SocNavConfig.from_yaml(path)


def test_a_name_far_from_every_field_says_so():
    with pytest.raises(ValueError, match="'zzzz' \\(no field is close"):
        SocNavEnv(zzzz=1)


def test_config_must_be_a_socnav_config():
    with pytest.raises(ValueError, match="config must be a SocNavConfig"):
        SocNavEnv({"n_humans": (1, 2)})


# ----- SocNav actions -------------------------------------------------------------------
@pytest.mark.parametrize(("config", "n"), [(SOCNAV_V1, 4), (replace(LITE, action="discrete"),
                                                            25)], ids=["four", "grid"])
def test_bad_discrete_actions_raise_the_documented_error(config, n):
    env = SocNavEnv(config)
    env.reset(seed=0)
    for bad in (INF, -INF, NAN, np.float32(NAN), np.complex128(2 + 0j), 2 + 0j, 1j, "2",
                None, [2], np.array([2]), n, -1, 1.5):
        with pytest.raises(ValueError, match=f"0..{n - 1}"):
            env.step(bad)


@pytest.mark.parametrize("bad", [np.array([0.1 + 1j, 0.2]), np.array([0.5, 0.5], complex),
                                 [0.1j, 0.2], ["0.5", "0.2"], [[1.0], [1.0, 2.0]],
                                 [None, 0.2], "ab"])
def test_non_real_continuous_actions_are_refused(bad):
    env = SocNavEnv(LITE)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="continuous SocNav actions"):
        env.step(bad)


def test_non_finite_continuous_actions_keep_their_message():
    env = SocNavEnv(LITE)
    env.reset(seed=0)
    for bad in ([NAN, 0.0], [0.0, INF], np.array([-INF, 0.0], np.float32)):
        with pytest.raises(ValueError, match="not finite"):
            env.step(bad)


@pytest.mark.parametrize("same", [2, np.int64(2), 2.0, np.float32(2.0), np.array(2)])
def test_equal_discrete_actions_still_do_the_same(same):
    def after(action):
        env = SocNavEnv(SOCNAV_V1)
        env.reset(seed=3)
        obs, r, *_ = env.step(action)
        return obs, r, env.robot.copy(), env.theta

    ref, got = after(2), after(same)
    np.testing.assert_array_equal(ref[0], got[0])
    assert ref[1:2] == got[1:2] and ref[3] == got[3]
    np.testing.assert_array_equal(ref[2], got[2])


# ----- FallingBall ----------------------------------------------------------------------
def test_falling_ball_refuses_a_step_after_truncation():
    env = FallingBallEnv()
    env.reset(seed=0)
    for _ in range(EPISODE_STEPS):
        *_, truncated, _ = env.step(0)
    assert truncated
    with pytest.raises(RuntimeError, match=re.escape("the episode has ended: call reset() "
                                                     "first")):
        env.step(0)
    obs, _ = env.reset(seed=1)  # and a reset starts the next one
    assert env.step(0)[0].shape == (3,)


def test_falling_ball_vector_envs_still_autoreset():
    envs = gym.vector.SyncVectorEnv([lambda: gym.make("FallingBall-v0") for _ in range(2)])
    envs.reset(seed=0)
    truncations = 0
    for _ in range(2 * EPISODE_STEPS + 2):
        *_, truncated, _ = envs.step(np.zeros(2, int))
        truncations += int(truncated.sum())
    assert truncations == 4
    envs.close()


@pytest.mark.parametrize("size", [0, -1, 2.5, 96.0, True, "96", None, NAN])
def test_falling_ball_refuses_a_bad_size(size):
    with pytest.raises(ValueError, match="size"):
        FallingBallEnv(render_mode="rgb_array", size=size)
    with pytest.raises(ValueError, match="size"):
        gym.make("FallingBall-v0", render_mode="rgb_array", size=size)


@pytest.mark.parametrize("size", [1, 2, 17, np.int64(32)])
def test_falling_ball_renders_any_positive_size(size):
    env = FallingBallEnv(render_mode="rgb_array", size=size)
    env.reset(seed=0)
    assert env.render().shape == (int(size), int(size), 3)
    assert math.isfinite(env.step(0)[0][1])
