"""The claims of Tables 7.3–7.6: each check holds, fails and is inconclusive on constructed
results (per-seed rows, test episodes, training curves)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from thesis_lib.experiments.ch7_comparison import findings as K
from thesis_lib.statistics.evidence import FAILS, HOLDS, INCONCLUSIVE

SAC, PPO = "SAC", "PPO"


def per_seed(values: dict[str, list[float]], column: str = "avg_return") -> pd.DataFrame:
    """Per-seed rows with ``column`` (and the other Table columns set to the same value)."""
    rows = [{"model": m, "seed": s, "avg_return": v, "success_rate_pct": v,
             "avg_inference_time_ms": v} for m, vs in values.items() for s, v in enumerate(vs)]
    return pd.DataFrame(rows)


HIGH, LOW, NOISY = [10.0, 10.5, 11.0], [1.0, 1.5, 2.0], [0.0, 12.0, 6.0]


def test_highest_return_and_adaptive_against_fixed():
    assert K.highest_return(per_seed({K.ADAPTIVE: HIGH, SAC: LOW, K.FIXED: LOW})).verdict == HOLDS
    assert K.highest_return(per_seed({K.ADAPTIVE: LOW, SAC: HIGH})).verdict == FAILS
    assert K.highest_return(per_seed({K.ADAPTIVE: NOISY, SAC: [5.0, 6.0, 7.0]})
                            ).verdict == INCONCLUSIVE
    assert K.highest_return(per_seed({SAC: HIGH})).detail.startswith("not run")
    assert K.adaptive_beats_fixed_on_return(per_seed({K.ADAPTIVE: HIGH, K.FIXED: LOW})
                                            ).verdict == HOLDS
    assert K.adaptive_beats_fixed_on_return(per_seed({K.ADAPTIVE: LOW, K.FIXED: HIGH})
                                            ).verdict == FAILS
    absent = K.adaptive_beats_fixed_on_return(per_seed({K.ADAPTIVE: HIGH}))
    assert absent.verdict == INCONCLUSIVE and K.FIXED in absent.detail


def test_adaptive_against_plain_sac():
    assert K.adaptive_beats_sac_on_return(per_seed({K.ADAPTIVE: HIGH, SAC: LOW})
                                          ).verdict == HOLDS
    assert K.adaptive_beats_sac_on_return(per_seed({K.ADAPTIVE: LOW, SAC: HIGH})
                                          ).verdict == FAILS
    assert K.adaptive_beats_sac_on_return(per_seed({K.ADAPTIVE: NOISY, SAC: [5.0, 6.0, 7.0]})
                                          ).verdict == INCONCLUSIVE
    assert K.adaptive_beats_sac_on_return(per_seed({K.ADAPTIVE: HIGH})).detail == "not run: SAC"


def clean_episodes(landed: dict[int, int], n: int = 20, model: str = SAC) -> pd.DataFrame:
    """``n`` noise-free test episodes per seed, ``landed[seed]`` of them successful."""
    return pd.DataFrame([{"model": model, "train_seed": s, "episode": i, "success": i < k}
                         for s, k in landed.items() for i in range(n)])


def test_the_gate_needs_plain_sac_to_have_learned_on_every_seed():
    ok, shown = K.learned_every_seed(clean_episodes({0: 20, 1: 12}))
    assert ok and "seed 0: 100 % of 20, seed 1: 60 % of 20" in shown
    ok, shown = K.learned_every_seed(clean_episodes({0: 20, 1: 9}))  # one seed below half
    assert not ok and "seed 1: 45 %" in shown
    assert not K.learned_every_seed(clean_episodes({0: 10}, n=10))[0]  # too few episodes
    assert not K.learned_every_seed(clean_episodes({0: 20}, model=PPO))[0]  # SAC not run
    assert not K.learned_every_seed(pd.DataFrame())[0]


def test_success_claims():
    rows = per_seed({K.ADAPTIVE: HIGH, SAC: LOW, PPO: LOW, K.FIXED: LOW, K.GRU: HIGH})
    assert K.adaptive_most_successful(rows).verdict == HOLDS  # DreamerV3 is not a rival
    assert K.adaptive_most_successful(per_seed({K.ADAPTIVE: LOW, K.FIXED: HIGH})
                                      ).verdict == FAILS
    assert K.succeeds_at_least_as_often(rows, K.ADAPTIVE).verdict == INCONCLUSIVE  # GRU ties
    assert K.succeeds_at_least_as_often(per_seed({K.ADAPTIVE: HIGH, SAC: LOW}), K.ADAPTIVE
                                        ).verdict == HOLDS
    assert K.succeeds_at_least_as_often(per_seed({K.ADAPTIVE: LOW, SAC: HIGH}), K.ADAPTIVE
                                        ).verdict == FAILS
    pair = per_seed({K.CGLSTM: LOW, K.GRU: HIGH, SAC: HIGH})
    assert K.succeeds_at_least_as_often(pair, K.CGLSTM, [K.GRU]).verdict == FAILS
    assert K.succeeds_at_least_as_often(per_seed({K.CGLSTM: HIGH}), K.CGLSTM, [K.GRU]
                                        ).detail == f"not run: {K.GRU}"
    dreamers = per_seed({K.GRU: HIGH, K.CGLSTM: [9.5, 10.0, 10.5], SAC: LOW, K.ADAPTIVE: LOW})
    assert K.dreamers_most_successful(dreamers).verdict == HOLDS
    dreamers = per_seed({K.GRU: HIGH, K.CGLSTM: LOW, SAC: HIGH})
    assert K.dreamers_most_successful(dreamers).verdict == FAILS


def test_final_returns_and_the_dreamers_training_ends():
    curve = lambda *r: pd.DataFrame({"step": range(len(r)), "return": r})  # noqa: E731
    curves = {("dreamer_gru", 0): curve(0, 10, 12), ("dreamer_gru", 1): curve(0, 11, 11),
              ("sac", 0): curve(5, 1, 1), ("sac", 1): curve(5, 2, 0)}
    final = K.final_returns(curves, smooth=2)
    assert final == {K.GRU: [11.0, 11.0], "SAC": [1.0, 1.0]}
    final[K.CGLSTM] = [10.5, 11.5]
    assert K.dreamers_end_above_baselines(final).verdict == HOLDS
    behind = {K.GRU: [11.0, 11.2, 10.8], K.CGLSTM: [0.0, 0.2, 0.1], "SAC": [5.0, 5.2, 4.9]}
    assert K.dreamers_end_above_baselines(behind).verdict == FAILS
    assert K.dreamers_end_above_baselines({K.GRU: [1.0, 2.0]}).verdict == INCONCLUSIVE


def test_inference_cost_about_two_percent():
    def rows(adaptive, fixed):
        return per_seed({K.ADAPTIVE: adaptive, K.FIXED: fixed})

    assert K.inference_cost_about(rows([1.02, 1.021, 1.019], [1.0] * 3), 2).verdict == HOLDS
    assert K.inference_cost_about(rows([1.5, 1.52, 1.49], [1.0] * 3), 2).verdict == FAILS
    wide = K.inference_cost_about(rows([0.8, 1.3, 1.05], [1.0] * 3), 2)
    assert wide.verdict == INCONCLUSIVE  # covers 1.02, but also 0.7 and 1.3
    assert K.inference_cost_about(rows([1.045, 1.05, 1.04], [1.0] * 3), 2
                                  ).verdict == INCONCLUSIVE
    assert K.inference_ratio(rows([2.0, 3.0], [1.0, 2.0])).tolist() == [2.0, 1.5]


def episodes(success: dict[str, np.ndarray], entropy: dict[str, np.ndarray]) -> pd.DataFrame:
    """Test episodes of two training seeds, 50 episodes each, per model."""
    n = len(next(iter(success.values())))
    parts = [pd.DataFrame({"model": m, "train_seed": np.arange(n) // 50,
                           "episode": np.arange(n) % 50, "success": success[m],
                           "entropy": entropy[m]}) for m in success]
    return pd.concat(parts, ignore_index=True)


def test_entropy_scenarios_rank_each_model_on_its_own_scale():
    e = np.linspace(0.0, 1.0, 100)
    ep = episodes({K.ADAPTIVE: np.ones(100, bool), K.FIXED: np.zeros(100, bool)},
                  {K.ADAPTIVE: e, K.FIXED: 100 + 50 * e})  # same order, other scale
    s = K.entropy_scenarios(ep)
    assert len(s) == 100 and s["high"].sum() == 50
    assert (s.loc[s["high"], "entropy_0"] > 0.5).all()  # the top half of both
    ep.loc[(ep["model"] == K.FIXED) & (ep["episode"] == 0), "entropy"] = np.nan
    assert len(K.entropy_scenarios(ep)) == 98  # a scenario needs both entropies
    groups = K.success_by_entropy(s)
    assert list(groups["entropy group"].unique()) == [1, 2, 3, 4]
    assert groups.loc[groups["model"] == K.ADAPTIVE, "success_rate"].eq(1.0).all()
    fixed = groups[groups["model"] == K.FIXED]  # never succeeds: Wilson's interval from 0
    assert fixed["success_rate_ci95_low"].eq(0.0).all()
    assert fixed["success_rate_ci95_high"].between(0.1, 0.3).all()  # 25 scenarios a group


@pytest.mark.parametrize(("adaptive_high", "fixed_high", "n", "verdict"), [
    (0.85, 0.70, 2_000, HOLDS),  # +15 points on the high-entropy half, interval in 10-20
    (0.85, 0.70, 400, INCONCLUSIVE),  # separated and covering 15, but too wide for 10-20
    (0.70, 0.85, 400, FAILS),  # the fixed horizon ahead
    (0.74, 0.70, 400, INCONCLUSIVE),  # inside the noise
    (1.00, 0.30, 400, FAILS),  # separated, but +70 points is not "about 15"
])
def test_high_entropy_success_gain(adaptive_high, fixed_high, n, verdict):
    rng = np.random.default_rng(0)
    e = rng.permutation(n) / n
    high = e > 0.5

    def succeeds(share_high):  # exact shares: the first share of each half succeeds
        out = np.zeros(n, bool)
        for part, share in ((high, share_high), (~high, 0.9)):
            idx = np.flatnonzero(part)
            out[idx[: round(share * len(idx))]] = True
        return out

    ep = episodes({K.ADAPTIVE: succeeds(adaptive_high), K.FIXED: succeeds(fixed_high)},
                  {K.ADAPTIVE: e, K.FIXED: e})
    outcome = K.high_entropy_success_gain(ep, 15, band=(10, 20))
    assert outcome.verdict == verdict, outcome.detail


def test_high_entropy_gain_needs_both_hybrids_and_their_entropy():
    ep = episodes({K.ADAPTIVE: np.ones(100, bool), SAC: np.ones(100, bool)},
                  {K.ADAPTIVE: np.ones(100), SAC: np.full(100, np.nan)})
    assert K.high_entropy_success_gain(ep, 15, (10, 20)).detail.startswith("not run")
    ep["model"] = np.repeat([K.ADAPTIVE, K.FIXED], 100)
    ep["entropy"] = np.nan  # evaluated without the predictive wrapper
    out = K.high_entropy_success_gain(ep, 15, (10, 20))
    assert out.verdict == INCONCLUSIVE and "no scenario" in out.detail
