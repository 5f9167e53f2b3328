"""Fig 2.3's findings (§2.5,
:mod:`thesis_lib.experiments.tabulations.findings_ch2_joystick_reward`): each
check holds and fails on small constructed joystick traces."""

from __future__ import annotations

import pandas as pd

from thesis_lib.experiments.tabulations import findings_ch2_joystick_reward as joystick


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
