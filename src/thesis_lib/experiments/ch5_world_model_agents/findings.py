"""The claims of chapter 5 (:mod:`thesis_lib.experiments.ch5_world_model_agents`) as
checks on our results, one named function per claim of its three notebooks: Fig 5.5's
training curves (``ch5_fig_5_5_training_curves``, §5.3.1), Figs 5.6 / 5.7's test metrics
(``ch5_figs_5_6_5_7_test_metrics``, §5.3.2) and §5.3's trunk comparison
(``ch5_sec_5_3_trunk_comparison``).

Each takes the table its notebook already has and returns an
:class:`~thesis_lib.statistics.evidence.Outcome` (or a bool for an exact comparison):

- ``per_seed`` of Fig 5.5: one row per agent and seed with ``final`` (the mean return of
  the last tenth of the training episodes), ``solved_at`` (NaN when never solved) and
  ``episodes``;
- ``episodes`` of Figs 5.6/5.7: one row per test episode with ``agent``, ``seed_run`` and
  the nine metrics;
- ``per_seed`` of §5.3's trunks: one row per trunk and seed with ``final`` and
  ``ms_per_step``.

:func:`fig_5_5_claims`, :func:`figs_5_6_5_7_claims` and :func:`sec_5_3_claims` state each
notebook's claims with these checks and their competence gates.
"""

from __future__ import annotations

from functools import partial

import numpy as np
import pandas as pd

from thesis_lib.envs.socnav.metrics import dominated_by
from thesis_lib.experiments.ch5_world_model_agents import CONTROLLERS, LEARNED_MARGIN, learned
from thesis_lib.statistics import evidence, intervals
from thesis_lib.statistics.claims import Claim, Gate
from thesis_lib.statistics.evidence import FAILS, INCONCLUSIVE, Outcome

#: The agent §5.3.1 and §5.3.2 put first.
BEST_AGENT = "2StepAhead-MASPM"
#: The agent without a world model.
PLAIN_AGENT = "Dueling DQN"
#: §5.3.1: 2StepAhead "solves the task in about 3,200 episodes".
SOLVED_IN = 3_200
#: Our reading of "about" for the episode count: within ±25 % of it.
SOLVED_BAND = 0.25
#: Our reading of "about 10 % more time" (§5.3): within ±5 points of the ratio 1.10.
TIME_BAND = 0.05


def final_rewards(per_seed: pd.DataFrame) -> dict[str, np.ndarray]:
    """``{agent: final reward per seed}``, the agents in the order of ``per_seed``."""
    return {a: g["final"].to_numpy() for a, g in per_seed.groupby("agent", sort=False)}


def highest_final_reward(per_seed: pd.DataFrame, claimed: str = BEST_AGENT) -> Outcome:
    """§5.3.1, Fig 5.5: ``claimed`` reaches the highest final training reward, judged by
    :func:`~thesis_lib.statistics.evidence.best` over seeds (one-sided Welch at 5 % against
    every other agent, Holm-corrected)."""
    return evidence.best(final_rewards(per_seed), claimed)


def world_models_beat_plain(per_seed: pd.DataFrame, plain: str = PLAIN_AGENT) -> Outcome:
    """§5.3.1: every world-model agent ends with a higher final reward than ``plain``, each
    separated from it over seeds (:func:`~thesis_lib.statistics.evidence.better`, Welch at
    5 %); fails if one is separated below it."""
    finals = final_rewards(per_seed)
    return evidence.all_of([evidence.better(v, finals[plain], names=(a, plain))
                            for a, v in finals.items() if a != plain])


def solves_in_about(per_seed: pd.DataFrame, agent: str = "2StepAhead",
                    episodes: float = SOLVED_IN, band: float = SOLVED_BAND) -> Outcome:
    """§5.3.1: ``agent`` solves the task in about ``episodes`` training episodes. When every
    seed solved it, the 95 % interval of the episode count over seeds lies within
    ``±band`` of ``episodes`` (:func:`~thesis_lib.statistics.evidence.about`). When a
    seed never solved it, the claim fails if every run lasted past the band's upper end,
    and is inconclusive if some run ended before it."""
    rows = per_seed[per_seed["agent"] == agent]
    solved = rows["solved_at"]
    if solved.notna().all() and len(solved):
        return evidence.about(*intervals.mean_interval(solved, low=0.0), episodes,
                              band=(episodes * (1 - band), episodes * (1 + band)),
                              what="episodes to solve")
    long_enough = bool((rows["episodes"] >= episodes * (1 + band)).all())
    return Outcome(FAILS if long_enough else INCONCLUSIVE, "not solved in every seed's run"
                   + ("" if long_enough else ", which ended too soon to tell"))


def per_seed_test_metric(episodes: pd.DataFrame, metric: str) -> dict[str, np.ndarray]:
    """``{learned agent: mean of metric per seed}`` from the test episodes, the scripted
    robots left out, the agents in alphabetical order."""
    learned = episodes[~episodes["agent"].isin(list(CONTROLLERS))]
    per_seed = learned.groupby(["agent", "seed_run"])[metric].mean().reset_index()
    return {a: g[metric].to_numpy(float) for a, g in per_seed.groupby("agent")}


def highest_test_reward(episodes: pd.DataFrame, claimed: str = BEST_AGENT) -> Outcome:
    """§5.3.2: ``claimed`` has the highest average cumulative reward on the test episodes
    of every learned agent (:func:`~thesis_lib.statistics.evidence.best` over seeds: Welch at
    5 %, Holm-corrected)."""
    return evidence.best(per_seed_test_metric(episodes, "cumulative_reward"), claimed)


def highest_success_rate(episodes: pd.DataFrame, claimed: str = BEST_AGENT) -> Outcome:
    """§5.3.2: ``claimed`` has the highest test success rate (the same test as
    :func:`highest_test_reward`)."""
    return evidence.best(per_seed_test_metric(episodes, "success"), claimed)


def fewest_human_collisions(episodes: pd.DataFrame, claimed: str = BEST_AGENT) -> Outcome:
    """§5.3.2: ``claimed`` has the fewest human collisions on test (the same test as
    :func:`highest_test_reward`, lower is better)."""
    return evidence.best(per_seed_test_metric(episodes, "human_collision"), claimed,
                         lower=True)


def pareto_non_dominated(means: pd.DataFrame, claimed: str = BEST_AGENT) -> bool:
    """§5.3.2: no method of ``means`` (one row per method, the nine metrics' means over
    episodes and seeds) is at least as good as ``claimed`` on every metric and better on
    one (:func:`~thesis_lib.envs.socnav.metrics.dominated_by`; exact, no tolerance)."""
    return not dominated_by(means)[claimed]


def successes(rows: pd.DataFrame) -> tuple[int, int]:
    """The successful episodes of ``rows`` and how many episodes there are."""
    return int(rows["success"].sum()), len(rows)


def best_learned_agent(episodes: pd.DataFrame) -> str:
    """The learned agent (not a scripted robot) with the highest test success rate; the
    first in alphabetical order on a tie."""
    success = episodes.groupby("agent")["success"].mean().astype(float)
    return success[[a for a in success.index if a not in CONTROLLERS]].idxmax()


def beats_scripted_robots(episodes: pd.DataFrame) -> Outcome:
    """(ours, §5.3.2) The best learned agent (:func:`best_learned_agent`) succeeds more
    often than each scripted robot, judged on pooled episodes
    (:func:`~thesis_lib.statistics.evidence.higher_share`: Wilson 95 % intervals apart); fails
    if a robot's interval lies above the agent's."""
    top = best_learned_agent(episodes)
    mine = successes(episodes[episodes["agent"] == top])
    return evidence.all_of([
        evidence.higher_share(*mine, *successes(episodes[episodes["agent"] == c]),
                              names=(top, c)) for c in CONTROLLERS])


def _by_trunk(per_seed: pd.DataFrame) -> dict[str, pd.DataFrame]:
    return {t: g.set_index("seed") for t, g in per_seed.groupby("trunk")}


def wider_trunk_higher_reward(per_seed: pd.DataFrame) -> Outcome:
    """§5.3: the 512-128 trunk reaches a higher final reward than 128-128, separated over
    seeds (:func:`~thesis_lib.statistics.evidence.better`, one-sided Welch at 5 %)."""
    trunk = _by_trunk(per_seed)
    return evidence.better(trunk["512-128"]["final"], trunk["128-128"]["final"],
                           names=("512-128", "128-128"))


def wider_trunk_extra_time(per_seed: pd.DataFrame, claimed_extra_pct: float,
                           band: float = TIME_BAND) -> Outcome:
    """§5.3: the 512-128 trunk costs about ``claimed_extra_pct`` % more time. The ratio of
    the two trunks' ms per step, seed by seed, has a 95 % interval over seeds that lies
    within ``±band`` of ``1 + claimed_extra_pct / 100``
    (:func:`~thesis_lib.statistics.evidence.about`; inconclusive with one seed)."""
    trunk = _by_trunk(per_seed)
    ratio = intervals.mean_interval(trunk["512-128"]["ms_per_step"]
                                    / trunk["128-128"]["ms_per_step"], low=0.0)
    target = 1 + claimed_extra_pct / 100
    return evidence.about(*ratio, target, band=(target - band, target + band),
                          what="time per step, 512-128 / 128-128")


# ----- each notebook's claims ----------------------------------------------------------
def _learned_gate(finals: dict[str, float], random_return: float, what: str) -> Gate:
    """The gate of Fig 5.5 and §5.3: the best of ``finals`` (agent or trunk → mean final
    return) ends at least :data:`~thesis_lib.experiments.ch5_world_model_agents.LEARNED_MARGIN`
    above a random policy's ``random_return``."""
    gate_ok, gate_shown = learned(finals, random_return)
    return Gate(f"the {what} final return ends at least {LEARNED_MARGIN:g} above a random "
                "policy's", lambda: gate_ok, lambda: gate_shown)


def fig_5_5_claims(per_seed: pd.DataFrame, table: pd.DataFrame, random_return: float, *,
                   solved: float) -> list[Claim]:
    """Fig 5.5's claims (§5.3.1) on the training curves' *per_seed* rows and the notebook's
    *table* (one row per agent with its ``final_reward``), gated on the best agent ending
    above a random policy's ``random_return``; ``solved`` is the smoothed return at which
    the notebook calls the task solved."""
    fin = table.set_index("agent")["final_reward"]
    gate = _learned_gate(fin.to_dict(), random_return, "best agent's")
    over_seeds = "one-sided Welch over seeds at 5 %"
    return [
        Claim("2StepAhead-MASPM reaches the highest final reward (separated from every agent "
              "over seeds, Holm-corrected)", "§5.3.1, Fig 5.5",
              partial(highest_final_reward, per_seed), min_budget="smoke", gate=gate,
              detail=lambda: f"highest mean: {fin.idxmax()} ({fin.max():.3f})",
              kind="finding", tolerance=f"{over_seeds}, Holm over the rivals"),
        Claim("Every world-model agent ends above the plain Dueling DQN (each separated over "
              "seeds)", "§5.3.1", partial(world_models_beat_plain, per_seed),
              min_budget="smoke", gate=gate, kind="finding", tolerance=over_seeds),
        Claim(f"2StepAhead solves the task in about {SOLVED_IN:,} episodes (within "
              f"±{SOLVED_BAND:.0%}; solved: smoothed return ≥ {solved})", "§5.3.1",
              partial(solves_in_about, per_seed), min_budget="full", gate=gate,
              kind="finding", tolerance=f"95 % interval within ±{100 * SOLVED_BAND:g} %"),
    ]


def figs_5_6_5_7_claims(episodes: pd.DataFrame, means: pd.DataFrame,
                        random_policy: pd.DataFrame) -> list[Claim]:
    """Figs 5.6/5.7's claims (§5.3.2) on the test *episodes* of every agent and scripted
    robot and their *means* per method (the nine metrics), gated on the best learned
    agent's success beating a random policy's (its test episodes: *random_policy*)."""
    top = best_learned_agent(episodes)
    beats_random = evidence.higher_share(*successes(episodes[episodes["agent"] == top]),
                                         *successes(random_policy),
                                         names=(top, "random policy"))
    gate = Gate("the best agent's test success beats a random policy's clearly (Wilson 95 % "
                "intervals apart)", lambda: beats_random.verdict == evidence.HOLDS,
                lambda: beats_random.detail)
    best = "one-sided Welch over seeds at 5 %, Holm over the rivals"
    return [
        Claim("2StepAhead-MASPM has the highest average cumulative reward (separated from "
              "every agent over seeds, Holm-corrected)", "§5.3.2",
              partial(highest_test_reward, episodes), min_budget="smoke", gate=gate,
              kind="finding", tolerance=best),
        Claim("2StepAhead-MASPM has the highest success rate (same test)", "§5.3.2",
              partial(highest_success_rate, episodes), min_budget="smoke", gate=gate,
              kind="finding", tolerance=best),
        Claim("2StepAhead-MASPM has the fewest human collisions (same test)", "§5.3.2",
              partial(fewest_human_collisions, episodes), min_budget="smoke", gate=gate,
              kind="finding", tolerance=best),
        Claim("2StepAhead-MASPM is Pareto non-dominated on the means of the nine metrics",
              "§5.3.2", partial(pareto_non_dominated, means), min_budget="smoke", gate=gate,
              detail=lambda: "dominated by: "
                             + (", ".join(dominated_by(means)[BEST_AGENT]) or "none"),
              kind="finding", tolerance="exact, on the means"),
        Claim("(ours) The best learned agent beats both scripted robots on success (Wilson "
              "95 % intervals apart)", "§5.3.2", partial(beats_scripted_robots, episodes),
              min_budget="smoke", gate=gate, kind="finding",
              tolerance="Wilson 95 % intervals apart"),
    ]


def sec_5_3_claims(per_seed: pd.DataFrame, table: pd.DataFrame, random_return: float,
                   claimed_extra_pct: float) -> list[Claim]:
    """§5.3's claims on the trunks' *per_seed* rows and the notebook's *table* (one row per
    trunk, index ``trunk``, with its ``final_reward``): the reward claim gated on the
    better trunk ending above a random policy's ``random_return``, and the time claim
    against the thesis' ``claimed_extra_pct``."""
    gate = _learned_gate(table["final_reward"].to_dict(), random_return, "better trunk's")
    return [
        Claim("The 512-128 trunk reaches a higher reward than 128-128 (separated over seeds)",
              "§5.3", partial(wider_trunk_higher_reward, per_seed), min_budget="smoke",
              gate=gate, kind="finding", tolerance="one-sided Welch over seeds at 5 %"),
        Claim(f"The 512-128 trunk costs about {claimed_extra_pct:.0f} % more time (ratio "
              f"{1 + claimed_extra_pct / 100:.2f}: its 95 % interval over seeds within ±5 "
              "points; per step here, per episode in the thesis)", "§5.3",
              partial(wider_trunk_extra_time, per_seed, claimed_extra_pct),
              min_budget="smoke", kind="finding",
              tolerance=f"95 % interval within ±{100 * TIME_BAND:g} points"),
    ]
