"""The claims of Tables 7.3–7.6 and Figs 7.11/7.12 (§7.6, §8.2), as checks on results.

Each function takes what the comparison notebooks compute — ``per_seed`` rows of
:func:`~thesis_lib.experiments.ch7_comparison.per_seed_table`, the test ``episodes`` of
:meth:`~thesis_lib.experiments.ch7_comparison.TrainedModel.evaluate`, or the final training
returns per model — and returns an :class:`~thesis_lib.statistics.evidence.Outcome`: holds,
fails or inconclusive. A model that was not run makes its claim inconclusive, with the
missing names in the detail; the notebook also marks such a claim not comparable.

The high-entropy success gain (abstract, §1.2.3, §8.1.3) is tested on *scenarios*: a test
episode (training seed, episode index) that both hybrids ran from the same reset. A
scenario's entropy rank is the mean, over the two hybrids, of the percentile of that
episode's mean policy entropy among the same model's test episodes (so neither policy's
entropy scale dominates); the high-entropy scenarios are those ranked above the median.

:func:`tables_7_3_7_4_claims` (LunarLander) and :func:`tables_7_5_7_6_claims`
(LiteSocNavGym) state each notebook's claims with these checks, its competence gate and,
for a claim on models that were not run, ``comparable=False``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import partial

import numpy as np
import pandas as pd

from thesis_lib.experiments.ch7_comparison import (
    BASELINES,
    COMPETENCE,
    COMPETENCE_EPISODES,
    MODELS,
    by_model,
    competent,
)
from thesis_lib.statistics import evidence
from thesis_lib.statistics.claims import Claim, Gate
from thesis_lib.statistics.evidence import INCONCLUSIVE, Outcome
from thesis_lib.statistics.intervals import (
    mean_interval,
    proportion_difference_interval,
    proportion_interval,
)

ADAPTIVE = MODELS["sac_cglstm_adaptive"]
FIXED = MODELS["sac_cglstm_fixed"]
SAC = MODELS["sac"]
GRU, CGLSTM = MODELS["dreamer_gru"], MODELS["dreamer_cglstm"]
MODEL_FREE = tuple(MODELS[k] for k in BASELINES)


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
def learned_every_seed(clean: pd.DataFrame, model: str = SAC, share: float = COMPETENCE,
                       episodes: int = COMPETENCE_EPISODES) -> tuple[bool, str]:
    """Whether ``model`` succeeds in at least ``share`` of at least ``episodes`` noise-free
    test episodes (rows with ``model``, ``train_seed``, ``success``) on *every* training
    seed, and the shares in words. The chapter-7 hybrids are SAC with a look-ahead, so
    their comparisons mean something once plain SAC has learned the task on each seed."""
    rows = clean[clean["model"] == model] if len(clean) else clean
    if rows.empty:
        return False, f"{model} has no noise-free test episodes"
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


def inference_cost_about(per_seed: pd.DataFrame, increase_pct: float,
                         band_points: float = 0.02) -> Outcome:
    """The adaptive horizon's inference per step costs about ``increase_pct`` % more than
    the fixed one's: the 95 % interval of the per-seed ratio lies within ± ``band_points``
    of ``1 + increase_pct / 100`` (§8.2: 2 %; Tables 7.4/7.6)."""
    ratio = inference_ratio(per_seed)
    if ratio.empty:
        return missing(ADAPTIVE, FIXED)
    target = 1 + increase_pct / 100
    return evidence.about(*mean_interval(ratio, low=0.0), target,
                          band=(target - band_points, target + band_points),
                          what="inference ratio adaptive / fixed")


# ----- the high-entropy success gain (abstract, §1.2.3, §8.1.3) ----------------------------
def entropy_scenarios(episodes: pd.DataFrame, models: tuple[str, str] = (ADAPTIVE, FIXED)
                      ) -> pd.DataFrame:
    """One row per scenario (``train_seed``, ``episode``) that both ``models`` ran with a
    recorded entropy: each model's ``entropy`` and ``success`` (columns suffixed with the
    model's position, ``_0`` and ``_1``), the scenario's entropy ``rank`` in (0, 1] (see
    the module docstring) and ``high`` (rank above the median rank)."""
    keys = ["train_seed", "episode"]
    sides = []
    for i, model in enumerate(models):
        rows = episodes.loc[episodes["model"] == model, [*keys, "entropy", "success"]]
        rows = rows[np.isfinite(rows["entropy"].to_numpy(float))]
        rows = rows.assign(rank=rows["entropy"].rank(pct=True))
        sides.append(rows.set_index(keys).add_suffix(f"_{i}"))
    both = sides[0].join(sides[1], how="inner")
    both["rank"] = (both["rank_0"] + both["rank_1"]) / 2
    both["high"] = both["rank"] > both["rank"].median()
    return both.drop(columns=["rank_0", "rank_1"]).reset_index()


def success_by_entropy(scenarios: pd.DataFrame, models: tuple[str, str] = (ADAPTIVE, FIXED),
                       groups: int = 4) -> pd.DataFrame:
    """Success of each model per entropy group of the scenarios (quantiles of their
    rank, lowest first): the share with its Wilson 95 % interval, its episodes, and the
    group's rank range."""
    if scenarios.empty:
        return pd.DataFrame(columns=["entropy group", "model", "success_rate",
                                     "success_rate_ci95_low", "success_rate_ci95_high",
                                     "episodes"])
    q = pd.qcut(scenarios["rank"], min(groups, len(scenarios)), labels=False, duplicates="drop")
    rows = []
    for g, part in scenarios.groupby(q, sort=True):
        for i, model in enumerate(models):
            share, low, high = proportion_interval(int(part[f"success_{i}"].sum()), len(part))
            rows.append({"entropy group": int(g) + 1, "model": model,
                         "rank from": float(part["rank"].min()),
                         "rank to": float(part["rank"].max()), "success_rate": share,
                         "success_rate_ci95_low": low, "success_rate_ci95_high": high,
                         "episodes": len(part)})
    return pd.DataFrame(rows)


def high_entropy_success_gain(episodes: pd.DataFrame, target_points: float,
                              band: tuple[float, float]) -> Outcome:
    """On the high-entropy scenarios the adaptive horizon succeeds more often than the fixed
    one (their Wilson intervals apart), by about ``target_points`` percentage points (the
    Newcombe 95 % interval of the difference inside ``band``): the
    abstract's, §1.2.3's and §8.1.3's 15 % in SocNavGym, read as percentage points."""
    if "entropy" not in episodes or _absent(set(episodes["model"]), ADAPTIVE, FIXED):
        return missing(ADAPTIVE, FIXED)
    high = entropy_scenarios(episodes).query("high")
    if high.empty:
        return Outcome(INCONCLUSIVE, "no scenario with a recorded entropy for both hybrids")
    n, k_a, k_f = len(high), int(high["success_0"].sum()), int(high["success_1"].sum())
    d, lo, hi = proportion_difference_interval(k_a, n, k_f, n)
    relative = f"{100 * d / (k_f / n):+.0f} % relative" if k_f else "fixed never succeeds"
    size = evidence.about(100 * d, 100 * lo, 100 * hi, target_points, band=band,
                          what=f"gain in points ({relative})")
    return evidence.all_of([evidence.higher_share(k_a, n, k_f, n, names=("adaptive", "fixed")),
                            size])


# ----- each notebook's claims ----------------------------------------------------------
#: The tolerances of the claims, in words.
_HOLM = "one-sided Welch over seeds at 5 %, Holm over the rivals"
_WELCH = "one-sided Welch over seeds at 5 %"


def _entropy_gain_tolerance(gain: float) -> str:
    return f"Wilson intervals apart; Newcombe 95 % interval within {gain - 5:.0f}–{gain + 5:.0f}"


def tables_7_3_7_4_claims(per_seed: pd.DataFrame, episodes: pd.DataFrame,
                          clean: pd.DataFrame, final: Mapping[str, Sequence[float]],
                          increase_pct: float, gain_points: float) -> list[Claim]:
    """Tables 7.3/7.4's and Fig 7.12's claims on LunarLander: the noisy test's *per_seed*
    rows and *episodes*, and *final*, each model's final training returns (Fig 7.12's ends,
    :func:`final_returns`). Every claim is gated on plain SAC landing on every seed in the
    noise-free test episodes *clean* (:func:`learned_every_seed`); a claim on models that
    were not run is not comparable. ``increase_pct``: §8.2's extra inference cost of the
    adaptive rule; ``gain_points``: the abstract's high-entropy success gain."""
    gate_ok, gate_shown = learned_every_seed(clean)
    gate = Gate(f"plain SAC lands in at least {COMPETENCE:.0%} of at least "
                f"{COMPETENCE_EPISODES} noise-free test episodes on every seed",
                lambda: gate_ok, lambda: gate_shown)
    ran = set(per_seed["model"])  # a claim on models not run is not comparable
    both, dreamers = {ADAPTIVE, FIXED} <= ran, {GRU, CGLSTM} <= ran
    gain, increase = gain_points, increase_pct
    return [
        Claim("Under test noise, SAC + CGLSTM (adaptive) has the highest average return "
              "(separated from every model over seeds, Holm-corrected)", "§7.6.2, Table 7.3",
              partial(highest_return, per_seed, ADAPTIVE), min_budget="smoke",
              comparable=ADAPTIVE in ran and len(ran) > 1, gate=gate, kind="finding",
              tolerance=_HOLM),
        Claim("The adaptive horizon beats the fixed horizon on average return (separated over "
              "seeds)", "§7.6.2", partial(adaptive_beats_fixed_on_return, per_seed),
              min_budget="smoke", comparable=both, gate=gate, kind="finding", tolerance=_WELCH),
        Claim("The adaptive horizon beats plain SAC on average return (separated over seeds)",
              "§7.6.2, §8.2, Table 7.3", partial(adaptive_beats_sac_on_return, per_seed),
              min_budget="smoke", comparable={ADAPTIVE, SAC} <= ran, gate=gate,
              kind="finding", tolerance=_WELCH),
        Claim(f"On the high-entropy half of the noisy test scenarios the adaptive horizon lands "
              f"more often than the fixed one (Wilson intervals apart), by about {gain:.0f} "
              f"percentage points (Newcombe 95 % interval within {gain - 5:.0f}–"
              f"{gain + 5:.0f}); the thesis measured it in SocNavGym",
              "abstract, §1.2.3, §8.1.3",
              partial(high_entropy_success_gain, episodes, gain, band=(gain - 5, gain + 5)),
              min_budget="smoke", comparable=both, gate=gate, kind="finding",
              tolerance=_entropy_gain_tolerance(gain)),
        Claim("The adaptive horizon lands at least as often as every other model (no model "
              "separated ahead of it)", "§7.6.2, Table 7.3",
              partial(succeeds_at_least_as_often, per_seed, ADAPTIVE), min_budget="smoke",
              comparable=ADAPTIVE in ran and len(ran) > 1, gate=gate, kind="finding",
              tolerance="no rival ahead by one-sided Welch at 5 %, Holm"),
        Claim(f"The adaptive horizon's inference per step costs about {increase:.0f} % more "
              f"than the fixed one's (ratio {1 + increase / 100:.2f}: its 95 % interval over "
              "seeds within ±2 points)", "§8.2, Table 7.4",
              partial(inference_cost_about, per_seed, increase), min_budget="smoke",
              comparable=both, gate=gate, kind="finding",
              tolerance="95 % interval within ±2 points"),
        Claim("DreamerV3 + CGLSTM lands at least as often as DreamerV3 (GRU)",
              "§7.6.2, Table 7.3", partial(succeeds_at_least_as_often, per_seed, CGLSTM, [GRU]),
              min_budget="smoke", comparable=dreamers, gate=gate, kind="finding",
              tolerance="GRU not ahead by one-sided Welch at 5 %"),
        Claim("Both DreamerV3 variants end training with a higher return than SAC, PPO, TD3 "
              "and DDPG (each separated from every baseline run, Holm-corrected per variant)",
              "§7.6.1, Fig 7.12", partial(dreamers_end_above_baselines, final),
              min_budget="smoke", comparable=dreamers and bool(set(final) & set(MODEL_FREE)),
              gate=gate, kind="finding", tolerance=_HOLM),
    ]


def tables_7_5_7_6_claims(per_seed: pd.DataFrame, episodes: pd.DataFrame,
                          clean: pd.DataFrame, final: Mapping[str, Sequence[float]],
                          increase_pct: float, gain_points: float) -> list[Claim]:
    """Tables 7.5/7.6's and Fig 7.11's claims on LiteSocNavGym, read as
    :func:`tables_7_3_7_4_claims` reads LunarLander's. Every claim is gated on the best
    model-free baseline reaching the goal in the noise-free test episodes *clean*
    (:func:`~thesis_lib.experiments.ch7_comparison.competent`)."""
    gate_ok, gate_shown = competent(clean)
    gate = Gate(f"the best model-free baseline reaches the goal in at least {COMPETENCE:.0%} "
                f"of at least {COMPETENCE_EPISODES} noise-free test episodes",
                lambda: gate_ok, lambda: gate_shown)
    ran = set(per_seed["model"])  # a claim on models not run is not comparable
    both, dreamers = {ADAPTIVE, FIXED} <= ran, {GRU, CGLSTM} <= ran
    gain, increase = gain_points, increase_pct
    return [
        Claim("SAC + CGLSTM (adaptive) reaches the goal more often than SAC, PPO, TD3, DDPG "
              "and the fixed horizon (separated from each over seeds, Holm-corrected)",
              "§7.6.2, §7.7, Table 7.5", partial(adaptive_most_successful, per_seed),
              min_budget="smoke", comparable=ADAPTIVE in ran and len(ran) > 1, gate=gate,
              kind="finding", tolerance=_HOLM),
        Claim("The adaptive horizon beats the fixed horizon on average return (separated over "
              "seeds)", "§7.6.2", partial(adaptive_beats_fixed_on_return, per_seed),
              min_budget="smoke", comparable=both, gate=gate, kind="finding", tolerance=_WELCH),
        Claim(f"On the high-entropy half of the test scenarios the adaptive horizon reaches the "
              f"goal more often than the fixed one (Wilson intervals apart), by about "
              f"{gain:.0f} percentage points (Newcombe 95 % interval within "
              f"{gain - 5:.0f}–{gain + 5:.0f})", "abstract, §1.2.3, §8.1.3",
              partial(high_entropy_success_gain, episodes, gain, band=(gain - 5, gain + 5)),
              min_budget="smoke", comparable=both, gate=gate, kind="finding",
              tolerance=_entropy_gain_tolerance(gain)),
        Claim(f"The adaptive horizon's inference per step costs about {increase:.0f} % more "
              f"than the fixed one's (ratio {1 + increase / 100:.2f}: its 95 % interval over "
              "seeds within ±2 points)", "§8.2, Table 7.6",
              partial(inference_cost_about, per_seed, increase), min_budget="smoke",
              comparable=both, gate=gate, kind="finding",
              tolerance="95 % interval within ±2 points"),
        Claim("The two DreamerV3 variants reach the goal more often than every other model "
              "(each separated from all of them, Holm-corrected per variant)",
              "§7.6.2, Table 7.5", partial(dreamers_most_successful, per_seed),
              min_budget="smoke", comparable=dreamers and len(ran) > 2, gate=gate,
              kind="finding", tolerance=_HOLM),
        Claim("DreamerV3 + CGLSTM has the highest average return (separated from every model, "
              "Holm-corrected)", "§7.6.2, Table 7.5", partial(highest_return, per_seed, CGLSTM),
              min_budget="smoke", comparable=CGLSTM in ran and len(ran) > 1, gate=gate,
              kind="finding", tolerance=_HOLM),
        Claim("Both DreamerV3 variants end training with a higher return than SAC, PPO, TD3 "
              "and DDPG (each separated from every baseline run, Holm-corrected per variant)",
              "§7.6.1, Fig 7.11", partial(dreamers_end_above_baselines, final),
              min_budget="smoke", comparable=dreamers and bool(set(final) & set(MODEL_FREE)),
              gate=gate, kind="finding", tolerance=_HOLM),
    ]
