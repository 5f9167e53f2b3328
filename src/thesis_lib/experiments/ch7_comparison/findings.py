"""The claims of Tables 7.3–7.6 and Figs 7.11/7.12 (§7.6, §8.2), as checks on results.

Each function takes what the comparison notebooks compute — ``per_seed`` rows of
:func:`~thesis_lib.experiments.ch7_comparison.per_seed_table`, the test ``episodes`` of
:meth:`~thesis_lib.experiments.ch7_comparison.TrainedModel.evaluate`, or the final training
returns per model — and returns an :class:`~thesis_lib.statistics.evidence.Outcome`: holds,
fails or inconclusive. A model that was not run makes its claim inconclusive, with the
missing names in the detail; the notebook also marks such a claim not comparable.

The entropy claims (the high-entropy success gain, the low-entropy inference cost) live in
:mod:`~thesis_lib.experiments.ch7_comparison.findings_entropy`.

Every claim is gated on the data it reads: the test episodes the tables summarise (noisy
on LunarLander), with LunarLander's default success reading, *landed*
(:mod:`thesis_lib.agents.landing`).

:func:`tables_7_3_7_4_claims` (LunarLander) and :func:`tables_7_5_7_6_claims`
(LiteSocNavGym) state each notebook's claims with these checks, its competence gate and,
for a claim on models that were not run, ``not_run`` naming them (*not comparable: not
run*).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import partial

import numpy as np
import pandas as pd

from thesis_lib.experiments.ch7_comparison import BASELINES, MODELS
from thesis_lib.experiments.ch7_comparison import findings_entropy as entropy
from thesis_lib.experiments.ch7_dreamer_cell.findings import dreamer_reward_gain_about, gain_band
from thesis_lib.statistics import evidence
from thesis_lib.statistics.claims import Claim, Gate
from thesis_lib.statistics.evidence import INCONCLUSIVE, Outcome
from thesis_lib.statistics.intervals import mean_interval

ADAPTIVE = MODELS["sac_cglstm_adaptive"]
FIXED = MODELS["sac_cglstm_fixed"]
SAC = MODELS["sac"]
GRU, CGLSTM = MODELS["dreamer_gru"], MODELS["dreamer_cglstm"]
MODEL_FREE = tuple(MODELS[k] for k in BASELINES)


# ----- the competence gates ------------------------------------------------------------
#: Share of the test episodes a baseline must succeed in before models are compared, on
#: the test the claims read: the thesis' baselines succeed in 66–100 % on the noisy
#: LunarLander test (Table 7.3) and in 61–88.8 % in LiteSocNavGym (Table 7.5, no noise),
#: so an agent below half has not learned the task.
COMPETENCE = 0.5
#: ... in at least this many test episodes (fewer say too little).
COMPETENCE_EPISODES = 20


def competent(test: pd.DataFrame) -> tuple[bool, str]:
    """The competence gate on the baselines' test episodes (those its claims read):
    whether the best one succeeds in at least :data:`COMPETENCE` of at least
    :data:`COMPETENCE_EPISODES` episodes, and the numbers in words."""
    model, share = best_success(test)
    n = int((test["model"] == model).sum()) if len(test) else 0
    ok = share >= COMPETENCE and n >= COMPETENCE_EPISODES
    return ok, (f"{model} succeeds in {100 * share:.0f} % of {n} episodes "
                f"({'≥' if ok else 'below'} {100 * COMPETENCE:.0f} % of ≥ "
                f"{COMPETENCE_EPISODES})")


def best_success(episodes: pd.DataFrame) -> tuple[str, float]:
    """The model with the highest share of successful episodes in ``episodes`` (rows with
    ``model`` and ``success``), and that share; ``("none", 0.0)`` for no episodes."""
    if episodes.empty:
        return "none", 0.0
    share = episodes.groupby("model", sort=False)["success"].mean()
    return str(share.idxmax()), float(share.max())


def by_model(per_seed: pd.DataFrame, column: str) -> dict[str, np.ndarray]:
    """``column`` per model over seeds, from :func:`per_seed_table` rows."""
    return {m: g[column].to_numpy(float) for m, g in per_seed.groupby("model", sort=False)}


def missing(*names: str) -> Outcome:
    """The outcome of a claim on models that were not run."""
    return Outcome(INCONCLUSIVE, f"not run: {', '.join(names)}")


def _absent(groups: Mapping[str, object], *names: str) -> list[str]:
    return [n for n in names if n not in groups]


# ----- Tables 7.3 and 7.5: success and return ----------------------------------------------
def highest_return(per_seed: pd.DataFrame, model: str = ADAPTIVE) -> Outcome:
    """``model`` has the highest average return of all models run, separated from each
    over seeds (Holm-corrected): §7.6.2, Table 7.3 (the adaptive horizon) and Table 7.5
    (DreamerV3 + CGLSTM)."""
    ret = by_model(per_seed, "avg_return")
    if _absent(ret, model) or len(ret) < 2:
        return missing(model, "a rival")
    return evidence.best(ret, model)


def adaptive_beats_fixed_on_return(per_seed: pd.DataFrame) -> Outcome:
    """The adaptive horizon's average return is above the fixed horizon's, separated over
    seeds (§7.6.2)."""
    ret = by_model(per_seed, "avg_return")
    if absent := _absent(ret, ADAPTIVE, FIXED):
        return missing(*absent)
    return evidence.better(ret[ADAPTIVE], ret[FIXED], names=("adaptive", "fixed"))


def adaptive_beats_sac_on_return(per_seed: pd.DataFrame) -> Outcome:
    """The adaptive horizon's average return is above plain SAC's, its base learner without
    the look-ahead, separated over seeds (§7.6.2, §8.2: +3.5 % in Table 7.3)."""
    ret = by_model(per_seed, "avg_return")
    if absent := _absent(ret, ADAPTIVE, SAC):
        return missing(*absent)
    return evidence.better(ret[ADAPTIVE], ret[SAC], names=("adaptive", "SAC"))


# ----- the competence gate: the hybrids' base learner has learned ----------------------------
def learned_every_seed(test: pd.DataFrame, model: str = SAC, share: float = COMPETENCE,
                       episodes: int = COMPETENCE_EPISODES) -> tuple[bool, str]:
    """Whether ``model`` succeeds in at least ``share`` of at least ``episodes`` test
    episodes (rows with ``model``, ``train_seed``, ``success``) on *every* training seed,
    and the shares in words. The chapter-7 hybrids are SAC with a look-ahead, so their
    comparisons mean something once plain SAC has learned the task on each seed; the gate
    reads the episodes its claims read (on LunarLander: the noisy test)."""
    rows = test[test["model"] == model] if len(test) else test
    if rows.empty:
        return False, f"{model} has no test episodes"
    per = rows.groupby("train_seed")["success"].agg(["mean", "size"])
    ok = bool(((per["mean"] >= share) & (per["size"] >= episodes)).all())
    shown = ", ".join(f"seed {s}: {100 * r['mean']:.0f} % of {int(r['size'])}"
                      for s, r in per.iterrows())
    return ok, f"{model} lands {shown} ({'all' if ok else 'not all'} ≥ {100 * share:.0f} % " \
               f"of ≥ {episodes})"


def succeeds_at_least_as_often(per_seed: pd.DataFrame, model: str,
                               rivals: Sequence[str] | None = None) -> Outcome:
    """No model of ``rivals`` (default: every other model run) is separated ahead of
    ``model`` on success rate over seeds (Holm-corrected): Table 7.3's adaptive horizon,
    and DreamerV3 + CGLSTM against DreamerV3 (GRU)."""
    succ = by_model(per_seed, "success_rate_pct")
    if rivals is not None:
        if absent := _absent(succ, model, *rivals):
            return missing(*absent)
        succ = {m: succ[m] for m in (model, *rivals)}
    if _absent(succ, model) or len(succ) < 2:
        return missing(model, "a rival")
    return evidence.at_least_as_good(succ, model)


def adaptive_most_successful(per_seed: pd.DataFrame) -> Outcome:
    """The adaptive horizon succeeds more often than SAC, PPO, TD3, DDPG and the fixed
    horizon, separated from each over seeds (Holm-corrected): §7.6.2, §7.7, Table 7.5."""
    succ = by_model(per_seed, "success_rate_pct")
    rivals = {m: v for m, v in succ.items() if m in (*MODEL_FREE, FIXED)}
    if ADAPTIVE not in succ or not rivals:
        return missing(ADAPTIVE, "its rivals")
    return evidence.best({ADAPTIVE: succ[ADAPTIVE], **rivals}, ADAPTIVE)


def dreamers_most_successful(per_seed: pd.DataFrame) -> Outcome:
    """Each DreamerV3 variant succeeds more often than every non-DreamerV3 model, separated
    from all of them (Holm-corrected per variant): §7.6.2, Table 7.5."""
    succ = by_model(per_seed, "success_rate_pct")
    others = {m: v for m, v in succ.items() if m not in (GRU, CGLSTM)}
    if _absent(succ, GRU, CGLSTM) or not others:
        return missing(GRU, CGLSTM, "the others")
    return evidence.all_of([evidence.best({d: succ[d], **others}, d) for d in (GRU, CGLSTM)])


def final_returns(curves: Mapping[tuple[str, int], pd.DataFrame], smooth: int
                  ) -> dict[str, list[float]]:
    """The end of each training curve (Figs 7.11/7.12): the mean return of the last
    ``smooth`` training episodes, per model name over its seeds, from ``{(key, seed):
    curve}``."""
    out: dict[str, list[float]] = {}
    for (key, _seed), curve in curves.items():
        out.setdefault(MODELS[key], []).append(float(curve["return"].tail(smooth).mean()))
    return out


def dreamers_end_above_baselines(final: Mapping[str, Sequence[float]]) -> Outcome:
    """Both DreamerV3 variants end training with a higher return than SAC, PPO, TD3 and
    DDPG, each separated from every baseline (Holm-corrected per variant): §7.6.1,
    Figs 7.11/7.12. ``final``: :func:`final_returns`."""
    model_free = {m: v for m, v in final.items() if m in MODEL_FREE}
    if _absent(final, GRU, CGLSTM) or not model_free:
        return missing(GRU, CGLSTM, "baselines")
    return evidence.all_of([evidence.best({d: final[d], **model_free}, d)
                            for d in (GRU, CGLSTM)])


# ----- Tables 7.4 and 7.6: the look-ahead's cost --------------------------------------------
def inference_ratio(per_seed: pd.DataFrame) -> pd.Series:
    """The adaptive horizon's inference time per step over the fixed one's, per seed."""
    ms = {m: g.set_index("seed")["avg_inference_time_ms"]
          for m, g in per_seed.groupby("model", sort=False)}
    if _absent(ms, ADAPTIVE, FIXED):
        return pd.Series(dtype=float)
    return (ms[ADAPTIVE] / ms[FIXED]).dropna()


def inference_cost_at_most_about(per_seed: pd.DataFrame, increase_pct: float) -> Outcome:
    """The adaptive horizon's inference per step costs at most about ``increase_pct`` %
    more than the fixed one's, over whole test episodes: the 95 % interval over seeds of
    the per-seed ratio at or below
    :func:`~thesis_lib.experiments.ch7_comparison.findings_entropy.cost_bound` (§8.2: 2 %;
    the thesis' own Tables 7.4/7.6 give 0.895 and 0.921, which hold)."""
    ratio = inference_ratio(per_seed)
    if ratio.empty:
        return missing(ADAPTIVE, FIXED)
    return evidence.at_most(*mean_interval(ratio, low=0.0), entropy.cost_bound(increase_pct),
                            what="inference ratio adaptive / fixed")


# ----- each notebook's claims ----------------------------------------------------------
def _not_run(ran: set[str], *needed: str, rivals: int = 0, any_of: Sequence[str] = ()
             ) -> tuple[str, ...]:
    """The models a claim needs that were not run: each of ``needed``; "a rival" when
    fewer than ``rivals`` others ran; "any of …" when none of ``any_of`` ran."""
    out = [m for m in needed if m not in ran]
    if len(ran - set(needed)) < rivals:
        out.append("a rival")
    if any_of and not set(any_of) & ran:
        out.append("any of " + ", ".join(any_of))
    return tuple(out)


#: The tolerances of the claims, in words.
_HOLM = "one-sided Welch over seeds at 5 %, Holm over the rivals"
_WELCH = "one-sided Welch over seeds at 5 %"


def _all_gates(*gates: Gate) -> Gate:
    """One gate that is met when every one of ``gates`` is."""
    return Gate("; and ".join(g.text for g in gates), lambda: all(g.passed() for g in gates),
                lambda: "; ".join(g.shown() for g in gates))


def _adaptive_rule_claims_of(per_seed: pd.DataFrame, episodes: pd.DataFrame, steps: pd.DataFrame,
                    increase: float, gain: float, gate: Gate, *, succeeds: str,
                    scenarios: str, table: str) -> list[Claim]:
    """The three claims on the adaptive rule both comparisons test: the high-entropy
    success gain (``succeeds``: "lands" or "reaches the goal"; ``scenarios``: which
    test), and the extra inference over whole episodes (``table``) and on low-entropy
    steps."""
    ran = set(per_seed["model"])
    bound, band = entropy.cost_bound(increase), (gain - 5, gain + 5)
    room = Gate(f"some training seed's high-entropy success rates leave room for "
                f"+{gain:.0f} points (the fixed horizon at most {100 - gain:.0f} %, the two "
                "not both at 0 % or 100 %)",
                lambda: entropy.room_for_gain(episodes, gain)[0],
                lambda: entropy.room_for_gain(episodes, gain)[1])
    return [
        Claim(f"On the high-entropy half of the {scenarios} the adaptive horizon {succeeds} "
              f"more often than the fixed one, by about {gain:.0f} percentage points: pooled "
              f"over the seeds with room for it (Wilson intervals apart, Newcombe 95 % "
              f"interval within {band[0]:.0f}–{band[1]:.0f}) and positive within each of "
              "those seeds", "abstract, §1.2.3, §8.1.3",
              partial(entropy.high_entropy_success_gain, episodes, gain, band=band),
              min_budget="smoke", not_run=_not_run(ran, ADAPTIVE, FIXED),
              gate=_all_gates(gate, room),
              kind="finding", tolerance=f"Wilson intervals apart; Newcombe 95 % interval "
                                        f"within {band[0]:.0f}–{band[1]:.0f}; every seed "
                                        "with room positive"),
        Claim(f"Over whole test episodes the adaptive horizon's inference per step costs at "
              f"most about {increase:.0f} % more than the fixed one's (ratio adaptive / "
              f"fixed: its 95 % interval over seeds at most {bound:.2f})",
              f"§8.2, {table}", partial(inference_cost_at_most_about, per_seed, increase),
              min_budget="smoke", not_run=_not_run(ran, ADAPTIVE, FIXED), gate=gate, kind="finding",
              tolerance=f"one-sided: 95 % interval ≤ {bound:.2f} (the thesis' own ratios, "
                        "0.895 and 0.921, hold)"),
        Claim(f"On the low-entropy half of its own steps the adaptive horizon takes at most "
              f"about {increase:.0f} % more inference time per step than the fixed one on "
              f"theirs (ratio: its 95 % interval over seeds at most {bound:.2f})", "abstract",
              partial(entropy.low_entropy_cost_at_most, steps, increase), min_budget="smoke",
              not_run=_not_run(ran, ADAPTIVE, FIXED), gate=gate, kind="finding",
              tolerance=f"one-sided: 95 % interval ≤ {bound:.2f}"),
    ]


def _dreamer_gain_claim(per_seed: pd.DataFrame, gain_pct: float, gate: Gate, *, on: str,
                       table: str) -> Claim:
    """The abstract's "about 5 % more reward" with the CGLSTM cell in DreamerV3, on the
    comparison's own environment (the thesis' Table 7.3 gives −12.5 %, Table 7.5 +54 %)."""
    ret = {m: g.set_index("seed")["avg_return"] for m, g in per_seed.groupby("model")}
    lo, hi = gain_band(gain_pct)
    return Claim(f"On {on}, DreamerV3 + CGLSTM collects about {gain_pct:.0f} % more average "
                 f"test return than DreamerV3 (GRU) (the per-seed gain's 95 % interval within "
                 f"{lo:g}–{hi:g} %)", f"abstract, {table}",
                 partial(dreamer_reward_gain_about, ret.get(GRU, {}), ret.get(CGLSTM, {}),
                         gain_pct), min_budget="smoke", not_run=_not_run(set(ret), GRU, CGLSTM),
                 gate=gate, kind="finding",
                 tolerance=f"95 % interval within {lo:g}–{hi:g} % (0 % is outside)")


def tables_7_3_7_4_claims(per_seed: pd.DataFrame, episodes: pd.DataFrame,
                          steps: pd.DataFrame, final: Mapping[str, Sequence[float]],
                          increase_pct: float, gain_points: float, *,
                          dreamer_gain_pct: float) -> list[Claim]:
    """Tables 7.3/7.4's and Fig 7.12's claims on LunarLander: the noisy test's *per_seed*
    rows, its *episodes* and their *steps* (:func:`thesis_lib.agents.evaluation.
    evaluate_steps`), and *final*, each model's final training returns (Fig 7.12's ends,
    :func:`final_returns`). Every claim is gated on plain SAC landing on every seed in the
    same noisy test episodes (:func:`learned_every_seed`; success: *landed*); a claim on
    models that were not run is not comparable. ``increase_pct``: §8.2's extra inference
    cost of the adaptive rule; ``gain_points``: the abstract's high-entropy success gain;
    ``dreamer_gain_pct``: its reward gain of DreamerV3 + CGLSTM."""
    gate_ok, gate_shown = learned_every_seed(episodes)
    gate = Gate(f"plain SAC lands (both legs down, no crash) in at least {COMPETENCE:.0%} of "
                f"at least {COMPETENCE_EPISODES} noisy test episodes on every seed",
                lambda: gate_ok, lambda: gate_shown)
    ran = set(per_seed["model"])  # a claim on models not run is not comparable
    return [
        Claim("Under test noise, SAC + CGLSTM (adaptive) has the highest average return "
              "(separated from every model over seeds, Holm-corrected)", "§7.6.2, Table 7.3",
              partial(highest_return, per_seed, ADAPTIVE), min_budget="smoke",
              not_run=_not_run(ran, ADAPTIVE, rivals=1), gate=gate, kind="finding",
              tolerance=_HOLM),
        Claim("The adaptive horizon beats the fixed horizon on average return (separated over "
              "seeds)", "§7.6.2", partial(adaptive_beats_fixed_on_return, per_seed),
              min_budget="smoke", not_run=_not_run(ran, ADAPTIVE, FIXED), gate=gate,
              kind="finding", tolerance=_WELCH),
        Claim("The adaptive horizon beats plain SAC on average return (separated over seeds)",
              "§7.6.2, §8.2, Table 7.3", partial(adaptive_beats_sac_on_return, per_seed),
              min_budget="smoke", not_run=_not_run(ran, ADAPTIVE, SAC), gate=gate,
              kind="finding", tolerance=_WELCH),
        *_adaptive_rule_claims_of(per_seed, episodes, steps, increase_pct, gain_points, gate,
                         succeeds="lands", scenarios="noisy test scenarios (our extension: "
                         "the thesis measured it in SocNavGym)", table="Table 7.4"),
        Claim("The adaptive horizon lands at least as often as every other model (no model "
              "separated ahead of it)", "§7.6.2, Table 7.3",
              partial(succeeds_at_least_as_often, per_seed, ADAPTIVE), min_budget="smoke",
              not_run=_not_run(ran, ADAPTIVE, rivals=1), gate=gate, kind="finding",
              tolerance="no rival ahead by one-sided Welch at 5 %, Holm"),
        _dreamer_gain_claim(per_seed, dreamer_gain_pct, gate, on="LunarLander (noisy test)",
                            table="Table 7.3"),
        Claim("DreamerV3 + CGLSTM lands at least as often as DreamerV3 (GRU)",
              "§7.6.2, Table 7.3", partial(succeeds_at_least_as_often, per_seed, CGLSTM, [GRU]),
              min_budget="smoke", not_run=_not_run(ran, GRU, CGLSTM), gate=gate, kind="finding",
              tolerance="GRU not ahead by one-sided Welch at 5 %"),
        Claim("Both DreamerV3 variants end training with a higher return than SAC, PPO, TD3 "
              "and DDPG (each separated from every baseline run, Holm-corrected per variant)",
              "§7.6.1, Fig 7.12", partial(dreamers_end_above_baselines, final),
              min_budget="smoke", not_run=_not_run(set(final), GRU, CGLSTM, any_of=MODEL_FREE),
              gate=gate, kind="finding", tolerance=_HOLM),
    ]


def tables_7_5_7_6_claims(per_seed: pd.DataFrame, episodes: pd.DataFrame,
                          steps: pd.DataFrame, final: Mapping[str, Sequence[float]],
                          increase_pct: float, gain_points: float, *,
                          dreamer_gain_pct: float) -> list[Claim]:
    """Tables 7.5/7.6's and Fig 7.11's claims on LiteSocNavGym, read as
    :func:`tables_7_3_7_4_claims` reads LunarLander's. Every claim is gated on the best
    model-free baseline reaching the goal in the same test episodes
    (:func:`~thesis_lib.experiments.ch7_comparison.competent`)."""
    gate_ok, gate_shown = competent(episodes[episodes["model"].isin(MODEL_FREE)]
                                    if len(episodes) else episodes)
    gate = Gate(f"the best model-free baseline reaches the goal in at least {COMPETENCE:.0%} "
                f"of at least {COMPETENCE_EPISODES} test episodes",
                lambda: gate_ok, lambda: gate_shown)
    ran = set(per_seed["model"])  # a claim on models not run is not comparable
    return [
        Claim("SAC + CGLSTM (adaptive) reaches the goal more often than SAC, PPO, TD3, DDPG "
              "and the fixed horizon (separated from each over seeds, Holm-corrected)",
              "§7.6.2, §7.7, Table 7.5", partial(adaptive_most_successful, per_seed),
              min_budget="smoke", not_run=_not_run(ran, ADAPTIVE, rivals=1), gate=gate,
              kind="finding", tolerance=_HOLM),
        Claim("The adaptive horizon beats the fixed horizon on average return (separated over "
              "seeds)", "§7.6.2", partial(adaptive_beats_fixed_on_return, per_seed),
              min_budget="smoke", not_run=_not_run(ran, ADAPTIVE, FIXED), gate=gate,
              kind="finding", tolerance=_WELCH),
        *_adaptive_rule_claims_of(per_seed, episodes, steps, increase_pct, gain_points, gate,
                         succeeds="reaches the goal", scenarios="test scenarios",
                         table="Table 7.6"),
        Claim("The two DreamerV3 variants reach the goal more often than every other model "
              "(each separated from all of them, Holm-corrected per variant)",
              "§7.6.2, Table 7.5", partial(dreamers_most_successful, per_seed),
              min_budget="smoke", not_run=_not_run(ran, GRU, CGLSTM, rivals=1), gate=gate,
              kind="finding", tolerance=_HOLM),
        _dreamer_gain_claim(per_seed, dreamer_gain_pct, gate, on="LiteSocNavGym",
                            table="Table 7.5"),
        Claim("DreamerV3 + CGLSTM has the highest average return (separated from every model, "
              "Holm-corrected)", "§7.6.2, Table 7.5", partial(highest_return, per_seed, CGLSTM),
              min_budget="smoke", not_run=_not_run(ran, CGLSTM, rivals=1), gate=gate,
              kind="finding", tolerance=_HOLM),
        Claim("Both DreamerV3 variants end training with a higher return than SAC, PPO, TD3 "
              "and DDPG (each separated from every baseline run, Holm-corrected per variant)",
              "§7.6.1, Fig 7.11", partial(dreamers_end_above_baselines, final),
              min_budget="smoke", not_run=_not_run(set(final), GRU, CGLSTM, any_of=MODEL_FREE),
              gate=gate, kind="finding", tolerance=_HOLM),
    ]
