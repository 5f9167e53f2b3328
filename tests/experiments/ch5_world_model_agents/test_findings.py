"""Chapter 5's findings (:mod:`thesis_lib.experiments.ch5_world_model_agents.findings`: Fig 5.5,
Figs 5.6 / 5.7 and §5.3's trunks): each check holds, fails and, where its evidence function
allows, is inconclusive on small constructed results."""

from __future__ import annotations

import pandas as pd
from constructed import spread, tidy

from thesis_lib.envs.socnav.metrics import NINE_METRICS
from thesis_lib.experiments.ch5_world_model_agents import findings as C5
from thesis_lib.statistics.evidence import FAILS, HOLDS, INCONCLUSIVE

AGENTS = ("Dueling DQN", "WM Dueling DQN", "2StepAhead", "MASPM", "2StepAhead-MASPM")


# ----- Fig 5.5 (§5.3.1) ---------------------------------------------------------------------
def fig_5_5(finals: dict, solved_at: dict | None = None, episodes: dict | None = None):
    solved_at = solved_at or {a: [float("nan")] * len(v) for a, v in finals.items()}
    episodes = episodes or {a: [100] * len(v) for a, v in finals.items()}
    return tidy("agent", finals, "final", solved_at=solved_at, episodes=episodes)


def test_highest_final_reward_holds_fails_and_is_inconclusive():
    holds = fig_5_5({a: spread(0.9 if a == C5.BEST_AGENT else 0.5) for a in AGENTS})
    assert C5.highest_final_reward(holds).verdict == HOLDS
    fails = fig_5_5({a: spread(0.9 if a == "MASPM" else 0.5) for a in AGENTS})
    outcome = C5.highest_final_reward(fails)
    assert outcome.verdict == FAILS and "MASPM separated ahead" in outcome.detail
    one_seed = fig_5_5({a: [0.9 if a == C5.BEST_AGENT else 0.5] for a in AGENTS})
    assert C5.highest_final_reward(one_seed).verdict == INCONCLUSIVE
    close = fig_5_5({a: spread(0.5, step=0.2) for a in AGENTS})
    assert C5.highest_final_reward(close).verdict == INCONCLUSIVE


def test_world_models_beat_plain_needs_every_world_model_agent_above_it():
    above = fig_5_5({a: spread(0.2 if a == C5.PLAIN_AGENT else 0.6) for a in AGENTS})
    assert C5.world_models_beat_plain(above).verdict == HOLDS
    one_below = fig_5_5({a: spread({C5.PLAIN_AGENT: 0.4, "MASPM": 0.1}.get(a, 0.6))
                         for a in AGENTS})
    assert C5.world_models_beat_plain(one_below).verdict == FAILS
    one_seed = fig_5_5({a: [0.2 if a == C5.PLAIN_AGENT else 0.6] for a in AGENTS})
    outcome = C5.world_models_beat_plain(one_seed)
    assert outcome.verdict == INCONCLUSIVE and "fewer than 2 seeds" in outcome.detail


def test_solves_in_about_3200_episodes():
    finals = {"2StepAhead": [0.6, 0.6, 0.6]}
    near = fig_5_5(finals, solved_at={"2StepAhead": [3_000.0, 3_200.0, 3_400.0]})
    assert C5.solves_in_about(near).verdict == HOLDS
    late = fig_5_5(finals, solved_at={"2StepAhead": [9_900.0, 10_000.0, 10_100.0]})
    assert C5.solves_in_about(late).verdict == FAILS
    edge = fig_5_5(finals, solved_at={"2StepAhead": [4_100.0, 4_300.0, 4_500.0]})
    assert C5.solves_in_about(edge).verdict == INCONCLUSIVE  # across the band's end
    one = fig_5_5({"2StepAhead": [0.6]}, solved_at={"2StepAhead": [3_200.0]})
    assert C5.solves_in_about(one).verdict == INCONCLUSIVE


def test_solves_in_about_an_unsolved_run_fails_only_when_it_ran_long_enough():
    finals = {"2StepAhead": [0.1, 0.1]}
    unsolved = {"2StepAhead": [float("nan"), 3_100.0]}
    ran_long = fig_5_5(finals, solved_at=unsolved, episodes={"2StepAhead": [4_000, 4_000]})
    outcome = C5.solves_in_about(ran_long)
    assert outcome.verdict == FAILS and outcome.detail == "not solved in every seed's run"
    too_short = fig_5_5(finals, solved_at=unsolved, episodes={"2StepAhead": [4_000, 300]})
    outcome = C5.solves_in_about(too_short)
    assert outcome.verdict == INCONCLUSIVE and outcome.detail.endswith("too soon to tell")


# ----- Figs 5.6 / 5.7 (§5.3.2) --------------------------------------------------------------
def socnav_episodes(rewards: dict, success: dict | None = None,
                      collisions: dict | None = None, robots: dict | None = None
                    ) -> pd.DataFrame:
    """Two test episodes per agent and seed: ``rewards[agent][seed]`` is the seed's reward,
    split ±0.01 over its episodes; ``robots`` maps a scripted robot to its successes out of
    six episodes."""
    rows = []
    for a, per_seed in rewards.items():
        for s, r in enumerate(per_seed):
            for e, d in enumerate((-0.01, 0.01)):
                rows.append({"agent": a, "seed_run": s, "episode": e,
                             "cumulative_reward": r + d,
                             "success": (success or {}).get(a, [0] * len(per_seed))[s],
                             "human_collision": (collisions or {}).get(
                                 a, [0.5] * len(per_seed))[s] + d})
    for robot, k in (robots or {"RVO2": 0, "SFM": 0}).items():
        rows += [{"agent": robot, "seed_run": 0, "episode": e, "cumulative_reward": 5.0,
                  "success": int(e < k), "human_collision": 0.0} for e in range(6)]
    return pd.DataFrame(rows)


def test_highest_test_reward_leaves_the_scripted_robots_out():
    best = socnav_episodes({a: spread(0.9 if a == C5.BEST_AGENT else 0.2) for a in AGENTS})
    assert best.loc[best["agent"] == "RVO2", "cumulative_reward"].max() > 0.9  # robots ahead
    assert C5.highest_test_reward(best).verdict == HOLDS
    beaten = socnav_episodes({a: spread(0.9 if a == "2StepAhead" else 0.2) for a in AGENTS})
    assert C5.highest_test_reward(beaten).verdict == FAILS
    one_seed = socnav_episodes({a: [0.9 if a == C5.BEST_AGENT else 0.2] for a in AGENTS})
    assert C5.highest_test_reward(one_seed).verdict == INCONCLUSIVE


def test_highest_success_rate_and_fewest_human_collisions():
    rewards = {a: spread(0.0) for a in AGENTS}
    success = {a: [1, 1, 1] if a == C5.BEST_AGENT else [0, 0, 0] for a in AGENTS}
    assert C5.highest_success_rate(socnav_episodes(rewards, success)).verdict == HOLDS
    success = {a: [1, 1, 1] if a == "MASPM" else [0, 0, 0] for a in AGENTS}
    assert C5.highest_success_rate(socnav_episodes(rewards, success)).verdict == FAILS
    success = {a: [1, 1, 0] for a in AGENTS}
    assert C5.highest_success_rate(socnav_episodes(rewards, success)).verdict == INCONCLUSIVE

    few = {a: spread(0.1 if a == C5.BEST_AGENT else 0.8) for a in AGENTS}
    assert C5.fewest_human_collisions(socnav_episodes(rewards, collisions=few)).verdict == HOLDS
    many = {a: spread(0.8 if a == C5.BEST_AGENT else 0.1) for a in AGENTS}
    assert C5.fewest_human_collisions(socnav_episodes(rewards, collisions=many)).verdict == FAILS
    one = {a: [0.1 if a == C5.BEST_AGENT else 0.8] for a in AGENTS}
    assert C5.fewest_human_collisions(
        socnav_episodes({a: [0.0] for a in AGENTS}, collisions=one)).verdict == INCONCLUSIVE


def test_pareto_non_dominated_on_the_nine_means():
    means = pd.DataFrame([[0.5] * len(NINE_METRICS)] * 3, columns=list(NINE_METRICS),
                         index=[C5.BEST_AGENT, "SFM", "MASPM"])
    means.loc[C5.BEST_AGENT, "idle_time"] = 0.1  # the claimed agent idles least (↓)
    means.loc["SFM", "success"] = 0.9  # SFM succeeds more (↑) but idles more
    assert C5.pareto_non_dominated(means) is True
    means.loc["MASPM", ["idle_time", "success"]] = [0.1, 0.9]  # as good on all, better once
    assert C5.pareto_non_dominated(means) is False


def test_the_best_learned_agent_against_the_scripted_robots():
    rewards = {a: [0.0, 0.0, 0.0] for a in AGENTS}
    success = {a: [1, 1, 1] if a == "MASPM" else [0, 0, 0] for a in AGENTS}
    episodes = socnav_episodes(rewards, success, robots={"RVO2": 0, "SFM": 0})
    assert C5.best_learned_agent(episodes) == "MASPM"
    assert C5.successes(episodes[episodes["agent"] == "MASPM"]) == (6, 6)
    outcome = C5.beats_scripted_robots(episodes)
    assert outcome.verdict == HOLDS and outcome.detail.startswith("MASPM 100%")
    stronger = socnav_episodes(rewards, {a: [0, 0, 0] for a in AGENTS},
                             robots={"RVO2": 6, "SFM": 0})
    assert C5.beats_scripted_robots(stronger).verdict == FAILS
    level = socnav_episodes(rewards, success, robots={"RVO2": 6, "SFM": 0})
    assert C5.beats_scripted_robots(level).verdict == INCONCLUSIVE


def test_the_best_learned_agent_is_no_scripted_robot_and_ties_go_by_name():
    rewards = {a: [0.0] * 3 for a in AGENTS}
    only_wm = {a: [1, 1, 1] if a == "WM Dueling DQN" else [0, 0, 0] for a in AGENTS}
    episodes = socnav_episodes(rewards, only_wm, robots={"RVO2": 6, "SFM": 6})
    assert C5.best_learned_agent(episodes) == "WM Dueling DQN"  # RVO2 is as good, and first
    tie = {a: [1, 1, 1] if a in ("WM Dueling DQN", "MASPM") else [0, 0, 0] for a in AGENTS}
    assert C5.best_learned_agent(socnav_episodes(rewards, tie)) == "MASPM"


# ----- §5.3: the trunks ---------------------------------------------------------------------
def trunks(final: dict, ms: dict | None = None) -> pd.DataFrame:
    ms = ms or {t: [1.0] * len(v) for t, v in final.items()}
    return tidy("trunk", final, "final", ms_per_step=ms)


def test_wider_trunk_higher_reward():
    assert C5.wider_trunk_higher_reward(
        trunks({"128-128": spread(0.2), "512-128": spread(0.6)})).verdict == HOLDS
    assert C5.wider_trunk_higher_reward(
        trunks({"128-128": spread(0.6), "512-128": spread(0.2)})).verdict == FAILS
    assert C5.wider_trunk_higher_reward(
        trunks({"128-128": [0.2], "512-128": [0.6]})).verdict == INCONCLUSIVE


def test_wider_trunk_extra_time_pairs_the_seeds():
    final = {"128-128": [0.5] * 3, "512-128": [0.5] * 3}
    about = {"128-128": [1.0, 2.0, 3.0], "512-128": [1.1, 2.2, 3.3]}  # 1.10 on every seed
    assert C5.wider_trunk_extra_time(trunks(final, about), 10.0).verdict == HOLDS
    dear = {"128-128": [1.0, 2.0, 3.0], "512-128": [1.5, 3.02, 4.5]}
    assert C5.wider_trunk_extra_time(trunks(final, dear), 10.0).verdict == FAILS
    edge = {"128-128": [1.0, 1.0, 1.0], "512-128": [1.14, 1.16, 1.18]}  # across the band's end
    assert C5.wider_trunk_extra_time(trunks(final, edge), 10.0).verdict == INCONCLUSIVE
    one = trunks({"128-128": [0.5], "512-128": [0.5]}, {"128-128": [1.0], "512-128": [1.1]})
    outcome = C5.wider_trunk_extra_time(one, 10.0)
    assert outcome.verdict == INCONCLUSIVE and "no interval" in outcome.detail
