"""Chapter 2's findings as checks on results (§2.5 Fig 2.3, §2.5.1, §2.6): each check holds,
fails and, where its evidence allows, is inconclusive on small constructed results."""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
import pytest

from thesis_lib.experiments import ch2_joystick_reward as joystick
from thesis_lib.experiments import ch2_sac_frames as frames
from thesis_lib.experiments import ch2_timestep_window as grid
from thesis_lib.workbook import evidence


# ----- §2.5, Fig 2.3: the joystick trace -------------------------------------------------------
def _trace(rewards_by_seed: dict[int, list[float]], reward_fn: str = "discomfort"
           ) -> pd.DataFrame:
    """A joystick trace: one row per step of ``reward_fn``'s episodes, plus a `simple`
    episode per seed that pays nothing (it must not count)."""
    rows = []
    for seed, rewards in rewards_by_seed.items():
        for name, rs in ((reward_fn, rewards), ("simple", [0.0] * len(rewards))):
            rows += [{"seed": seed, "reward_fn": name, "step": t + 1,
                      "goal_distance": float(len(rs) - t), "reward": r, "outcome": None}
                     for t, r in enumerate(rs)]
    return pd.DataFrame(rows)


def test_the_reward_rises_on_approach_in_every_episode():
    trace = _trace({0: [-0.1, 0.2, 0.3, 0.3, 0.4], 1: [0.0, 0.1, 0.1, 0.2]})
    assert joystick.rises_by_half_way(trace).tolist() == [True, True]
    assert joystick.reward_rises_on_approach(trace) is True


def test_one_episode_whose_reward_falls_fails_the_rise():
    trace = _trace({0: [-0.1, 0.2, 0.3, 0.3, 0.4], 1: [0.0, -0.1, -0.1, 0.2]})
    assert joystick.rises_by_half_way(trace).tolist() == [True, False]
    assert joystick.reward_rises_on_approach(trace) is False


def test_a_flat_reward_does_not_rise():
    assert joystick.reward_rises_on_approach(_trace({0: [0.0, 0.0, 0.0, 0.0]})) is False


def test_a_single_positive_step_makes_the_reward_not_strictly_negative():
    trace = _trace({0: [-0.1, -0.1, 0.05], 1: [-0.2, -0.2, -0.2]})
    assert joystick.reward_not_strictly_negative(trace) is True


def test_a_reward_never_above_zero_is_strictly_negative_here():
    trace = _trace({0: [-0.1, -0.1, 0.0], 1: [-0.2, -0.2, -0.2]})
    assert joystick.reward_not_strictly_negative(trace) is False
    # another reward function's positive steps do not count
    other = pd.concat([trace, _trace({0: [1.0]}, reward_fn="lite")], ignore_index=True)
    assert joystick.reward_not_strictly_negative(other) is False


# ----- §2.5.1: SAC's greedy test episodes per frame --------------------------------------------
def _episodes(per_frame: dict[str, dict[int, list[str]]]) -> pd.DataFrame:
    """Test episodes from ``{frame: {train_seed: [how each ended]}}``, each end one of
    success / human / object / out / timeout, with the simple reward's return."""
    ret = {"success": 1.0, "human": -1.0, "object": -1.0, "out": -1.0, "timeout": 0.0}
    rows = [{"frame": f, "train_seed": s, "return": ret[end], "success": end == "success",
             "human_collision": end == "human", "object_collision": end == "object",
             "out_of_map": end == "out", "max_steps_reached": end == "timeout"}
            for f, seeds in per_frame.items() for s, ends in seeds.items() for end in ends]
    return pd.DataFrame(rows)


def _mix(n_success: int, n_human: int, n_out: int, n_timeout: int) -> list[str]:
    return (["success"] * n_success + ["human"] * n_human + ["out"] * n_out
            + ["timeout"] * n_timeout)


def test_failed_is_a_collision_or_off_the_map():
    ep = _episodes({"world": {0: ["success", "human", "object", "out", "timeout"]}})
    assert frames.failed(ep).tolist() == [False, True, True, True, False]


def test_the_robot_frame_separated_above_the_world_frame_holds():
    ep = _episodes({"world": {0: _mix(0, 9, 1, 0), 1: _mix(0, 8, 2, 0), 2: _mix(0, 10, 0, 0)},
                    "robot": {0: _mix(1, 3, 0, 6), 1: _mix(2, 2, 1, 5), 2: _mix(1, 4, 0, 5)}})
    assert frames.robot_frame_returns_higher(ep).verdict == evidence.HOLDS


def test_the_world_frame_separated_above_the_robot_frame_fails():
    ep = _episodes({"robot": {0: _mix(0, 9, 1, 0), 1: _mix(0, 8, 2, 0), 2: _mix(0, 10, 0, 0)},
                    "world": {0: _mix(1, 3, 0, 6), 1: _mix(2, 2, 1, 5), 2: _mix(1, 4, 0, 5)}})
    assert frames.robot_frame_returns_higher(ep).verdict == evidence.FAILS


def test_frames_within_the_seeds_noise_or_one_seed_a_frame_are_inconclusive():
    noisy = _episodes({"world": {0: _mix(0, 5, 0, 5), 1: _mix(0, 1, 0, 9)},
                       "robot": {0: _mix(0, 7, 0, 3), 1: _mix(0, 0, 0, 10)}})
    assert frames.robot_frame_returns_higher(noisy).verdict == evidence.INCONCLUSIVE
    one = _episodes({"world": {0: _mix(0, 10, 0, 0)}, "robot": {0: _mix(5, 0, 0, 5)}})
    outcome = frames.robot_frame_returns_higher(one)
    assert outcome.verdict == evidence.INCONCLUSIVE
    assert "fewer than 2 seeds" in outcome.detail


def test_rare_success_in_both_frames_holds():
    ep = _episodes({"world": {0: _mix(1, 60, 39, 0)}, "robot": {0: _mix(3, 50, 40, 7)}})
    assert frames.rarely_reaches_goal(ep).verdict == evidence.HOLDS


def test_one_frame_succeeding_often_fails_rare_success():
    ep = _episodes({"world": {0: _mix(1, 60, 39, 0)}, "robot": {0: _mix(60, 20, 10, 10)}})
    assert frames.rarely_reaches_goal(ep).verdict == evidence.FAILS


def test_too_few_episodes_leave_rare_success_inconclusive():
    ep = _episodes({"world": {0: _mix(0, 2, 1, 0)}, "robot": {0: _mix(0, 3, 0, 0)}})
    assert frames.rarely_reaches_goal(ep).verdict == evidence.INCONCLUSIVE


def test_most_episodes_failing_in_both_frames_holds():
    ep = _episodes({"world": {0: _mix(0, 60, 30, 10)}, "robot": {0: _mix(5, 50, 35, 10)}})
    assert frames.mostly_fails(ep).verdict == evidence.HOLDS


def test_one_frame_mostly_timing_out_fails_most_episodes_failing():
    ep = _episodes({"world": {0: _mix(0, 60, 30, 10)}, "robot": {0: _mix(5, 10, 5, 80)}})
    assert frames.mostly_fails(ep).verdict == evidence.FAILS


def test_failures_near_half_are_inconclusive():
    ep = _episodes({"world": {0: _mix(0, 60, 30, 10)}, "robot": {0: _mix(0, 5, 0, 5)}})
    assert frames.mostly_fails(ep).verdict == evidence.INCONCLUSIVE


def test_the_frames_are_judged_in_the_order_given():
    ep = _episodes({"world": {0: _mix(1, 60, 39, 0)}, "robot": {0: _mix(3, 50, 40, 7)}})
    detail = frames.rarely_reaches_goal(ep, ["robot", "world"]).detail
    assert detail.index("robot") < detail.index("world")


# ----- §2.6: the timestep-window grid ----------------------------------------------------------
def _scores(loss, seeds=(0, 1, 2), noise: float = 0.01) -> pd.DataFrame:
    """Grid scores: ``loss(dt, window)`` times a small seeded noise, one row per cell."""
    rng = np.random.default_rng(7)
    rows = [{"timestep": dt, "window": w, "seed": s,
             "test_mse": loss(dt, w) * (1 + noise * rng.standard_normal())}
            for dt, w, s in itertools.product(grid.TIMESTEPS, grid.WINDOWS, seeds)]
    return pd.DataFrame(rows)


def _thesis_like(dt: float, w: int) -> float:
    """Rises with dt, falls with the window with shrinking gains, more so at coarse dt."""
    return dt * (1 + dt / w)


def test_the_thesis_grid_makes_every_check_hold():
    scores = _scores(_thesis_like)
    for check in (grid.smallest_timestep_best, grid.loss_rises_with_timestep,
                  grid.window_matters_less_at_small_timestep, grid.window_gains_diminish):
        assert check(scores).verdict == evidence.HOLDS, check.__name__


def test_a_loss_falling_with_the_timestep_fails_the_timestep_checks():
    scores = _scores(lambda dt, w: _thesis_like(1 / dt, w))
    outcome = grid.smallest_timestep_best(scores)
    assert outcome.verdict == evidence.FAILS
    assert "window=16: fails" in outcome.detail
    assert grid.loss_rises_with_timestep(scores).verdict == evidence.FAILS


def test_one_level_step_leaves_the_rise_with_the_timestep_inconclusive():
    scores = _scores(lambda dt, w: min(dt, 1.0) * (1 + 1 / w), noise=0.05)
    outcome = grid.loss_rises_with_timestep(scores)
    assert outcome.verdict == evidence.INCONCLUSIVE
    assert grid.smallest_timestep_best(scores).verdict == evidence.HOLDS


def test_a_timestep_level_with_the_smallest_leaves_best_inconclusive():
    scores = _scores(lambda dt, w: max(dt, 0.5) * (1 + 1 / w), noise=0.05)
    outcome = grid.smallest_timestep_best(scores)
    assert outcome.verdict == evidence.INCONCLUSIVE
    assert "window=1: inconclusive" in outcome.detail


def test_one_seed_leaves_every_grid_check_inconclusive():
    scores = _scores(_thesis_like, seeds=(0,))
    for check in (grid.smallest_timestep_best, grid.loss_rises_with_timestep,
                  grid.window_matters_less_at_small_timestep, grid.window_gains_diminish):
        assert check(scores).verdict == evidence.INCONCLUSIVE, check.__name__


def test_the_window_mattering_more_at_small_timesteps_fails():
    scores = _scores(lambda dt, w: dt * (1 + 1 / (dt * w)))
    assert grid.window_matters_less_at_small_timestep(scores).verdict == evidence.FAILS


def test_the_same_window_effect_at_every_timestep_is_inconclusive():
    scores = _scores(lambda dt, w: dt * (1 + 1 / w), noise=0.02)
    outcome = grid.window_matters_less_at_small_timestep(scores)
    assert outcome.verdict == evidence.INCONCLUSIVE


def test_window_spread_is_relative_per_seed_and_timestep():
    scores = _scores(lambda dt, w: 1.0 + (w == 16), seeds=(0, 1), noise=0.0)
    assert grid.window_spread(scores).to_numpy() == pytest.approx(np.full((2, 4), 1 / 1.25))


def test_a_longer_window_hurting_fails_the_window_gains():
    scores = _scores(lambda dt, w: dt * (1 + w / 16))
    assert grid.window_gains_diminish(scores).verdict == evidence.FAILS


def test_gains_growing_beyond_8_fail_the_diminishing_gains():
    loss = {1: 1.0, 4: 0.99, 8: 0.98, 16: 0.5}  # 8 still beats 4, but 8→16 gains most
    scores = _scores(lambda dt, w: dt * loss[w], noise=0.001)
    outcome = grid.window_gains_diminish(scores)
    assert outcome.verdict == evidence.FAILS
    assert "gain 8→16" in outcome.detail


def test_the_window_gains_are_read_at_the_timestep_given():
    hurts_at_1 = _scores(lambda dt, w: dt * (1 + w / 16) if dt == 1.0 else _thesis_like(dt, w))
    assert grid.window_gains_diminish(hurts_at_1, timestep=2.0).verdict == evidence.HOLDS
    assert grid.window_gains_diminish(hurts_at_1, timestep=1.0).verdict == evidence.FAILS
