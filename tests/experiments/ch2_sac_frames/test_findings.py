"""§2.5.1's findings (:mod:`thesis_lib.experiments.ch2_sac_frames.findings`): each check holds,
fails and, where Welch or Wilson allow, is inconclusive on small constructed test episodes;
the thesis' own numbers hold; the failure claims are gated on the runs' training length."""

from __future__ import annotations

import pandas as pd
import pytest

from thesis_lib.experiments.ch2_sac_frames import findings as frames
from thesis_lib.statistics import evidence
from thesis_lib.statistics.claims import NOT_COMPARABLE, evaluate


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


# ----- the gate: the runs trained as long as the thesis' world frame -------------------
def _curve(per_run: dict[tuple[str, int], int]) -> pd.DataFrame:
    """Training logs: ``per_run[(frame, seed)]`` finished training episodes."""
    return pd.DataFrame([{"frame": f, "train_seed": s, "step": i, "return": -1.0}
                         for (f, s), n in per_run.items() for i in range(n)])


def _thesis_like(n: int = 500) -> pd.DataFrame:
    """Test episodes as the thesis reports them: world under 10 % success (here 9 %) and
    mean return −0.65, robot about 15 % success and mean return −0.60 (the rest time out)."""
    world = _mix(int(0.09 * n), int(0.74 * n), 0, n - int(0.09 * n) - int(0.74 * n))
    robot = _mix(int(0.15 * n), int(0.75 * n), 0, n - int(0.15 * n) - int(0.75 * n))
    return _episodes({"world": {0: world}, "robot": {0: robot}})


def test_training_episodes_are_counted_per_run_with_zero_for_none():
    ep = _thesis_like(10)
    counted = frames.training_episodes(_curve({("world", 0): 3}), ep)
    assert counted.to_dict() == {("world", 0): 3, ("robot", 0): 0}
    assert frames.training_episodes(pd.DataFrame(), ep).tolist() == [0, 0]


def test_the_thesis_own_numbers_hold_both_claims_once_trained_as_long():
    ep = _thesis_like()
    assert [ep[ep["frame"] == f]["return"].mean() for f in ("world", "robot")] == \
        pytest.approx([-0.65, -0.60])
    assert frames.rarely_reaches_goal(ep).verdict == evidence.HOLDS
    assert frames.mostly_fails(ep).verdict == evidence.HOLDS
    long = _curve({("world", 0): 100_000, ("robot", 0): 120_000})
    verdicts = evaluate(frames.sec_2_5_1_claims(ep, long, 100_000), "full")
    assert [v.verdict for v in verdicts[1:]] == [evidence.HOLDS, evidence.HOLDS]
    assert "met (fewest: world frame, seed 0, 100,000 episodes)" in verdicts[1].gate


def test_a_run_trained_less_than_the_thesis_makes_its_failures_not_comparable():
    ep = _thesis_like()
    short = _curve({("world", 0): 100_000, ("robot", 0): 60})
    assert not frames.trained_as_long_as_the_thesis(short, ep, 100_000)
    verdicts = evaluate(frames.sec_2_5_1_claims(ep, short, 100_000), "full")
    assert [(v.verdict, v.why_not, v.outcome) for v in verdicts[1:]] == [
        (NOT_COMPARABLE, "gate", evidence.HOLDS)] * 2
    assert "not met (fewest: robot frame, seed 0, 60 episodes)" in verdicts[2].gate
    assert verdicts[0].why_not == ""  # the frames' comparison needs no gate
    untrained = evaluate(frames.sec_2_5_1_claims(ep, pd.DataFrame(), 100_000), "full")
    assert [v.why_not for v in untrained] == ["", "gate", "gate"]
