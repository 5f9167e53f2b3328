"""§2.5.1's findings (:mod:`thesis_lib.experiments.ch2_sac_frames.findings`): each check holds,
fails and, where Welch or Wilson allow, is inconclusive on small constructed test episodes."""

from __future__ import annotations

import pandas as pd

from thesis_lib.experiments.ch2_sac_frames import findings as frames
from thesis_lib.statistics import evidence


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
