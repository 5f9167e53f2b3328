"""The entropy claims of chapter 7: scenarios ranked within each seed, the high-entropy
success gain decided within seeds (with floors and ceilings not comparable), and the
low-entropy inference cost on the steps where the policy is confident."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from thesis_lib.experiments.ch7_comparison import findings_entropy as E
from thesis_lib.statistics.evidence import FAILS, HOLDS, INCONCLUSIVE

SAC = "SAC"


def episodes(success: dict[str, np.ndarray], entropy: dict[str, np.ndarray],
             per_seed: int = 50) -> pd.DataFrame:
    """Test episodes of consecutive training seeds, ``per_seed`` episodes each, per model."""
    n = len(next(iter(success.values())))
    parts = [pd.DataFrame({"model": m, "train_seed": np.arange(n) // per_seed,
                           "episode": np.arange(n) % per_seed, "success": success[m],
                           "entropy": entropy[m]}) for m in success]
    return pd.concat(parts, ignore_index=True)


def test_scenarios_rank_each_model_on_its_own_scale_within_each_seed():
    e = np.linspace(0.0, 1.0, 100)
    ep = episodes({E.ADAPTIVE: np.ones(100, bool), E.FIXED: np.zeros(100, bool)},
                  {E.ADAPTIVE: e, E.FIXED: 100 + 50 * e})  # same order, other scale
    s = E.entropy_scenarios(ep)
    assert len(s) == 100 and s["high"].sum() == 50
    assert s.groupby("train_seed")["high"].sum().tolist() == [25, 25]  # half of each seed
    ep.loc[(ep["model"] == E.FIXED) & (ep["episode"] == 0), "entropy"] = np.nan
    assert len(E.entropy_scenarios(ep)) == 98  # a scenario needs both entropies
    groups = E.success_by_entropy(s)
    assert list(groups["entropy group"].unique()) == [1, 2, 3, 4]
    assert groups.loc[groups["model"] == E.ADAPTIVE, "success_rate_pct"].eq(100.0).all()
    fixed = groups[groups["model"] == E.FIXED]  # never succeeds: Wilson's interval from 0
    assert fixed["success_rate_pct_ci95_low"].eq(0.0).all()
    assert fixed["success_rate_pct_ci95_high"].between(10, 30).all()  # 25 scenarios a group


def gain_episodes(high_shares: list[tuple[float, float]], n: int) -> pd.DataFrame:
    """``n`` scenarios per seed; on each seed's high-entropy half the adaptive and the
    fixed horizon succeed in exactly the given shares (and 90 % of the low half)."""
    rng = np.random.default_rng(0)
    parts = []
    for seed, (a, f) in enumerate(high_shares):
        e = rng.permutation(n) / n
        high = e > np.median(e)

        def succeeds(share, high=high):
            out = np.zeros(n, bool)
            for part, sh in ((high, share), (~high, 0.9)):
                idx = np.flatnonzero(part)
                out[idx[: round(sh * len(idx))]] = True
            return out

        for model, share in ((E.ADAPTIVE, a), (E.FIXED, f)):
            parts.append(pd.DataFrame({"model": model, "train_seed": seed,
                                       "episode": np.arange(n), "success": succeeds(share),
                                       "entropy": e}))
    return pd.concat(parts, ignore_index=True)


@pytest.mark.parametrize(("shares", "n", "verdict"), [
    ([(0.85, 0.70), (0.85, 0.70)], 2_000, HOLDS),  # +15 points on both seeds
    ([(0.85, 0.70), (0.85, 0.70)], 200, INCONCLUSIVE),  # separated, too wide for 10-20
    ([(0.70, 0.85), (0.70, 0.85)], 400, FAILS),  # the fixed horizon ahead
    ([(0.74, 0.70), (0.72, 0.70)], 200, INCONCLUSIVE),  # inside the noise
    ([(1.00, 0.30), (1.00, 0.30)], 400, FAILS),  # separated, but +70 is not "about 15"
    # pooled +15, but the gain is all one seed's: the other has the fixed one ahead
    ([(0.95, 0.65), (0.60, 0.75)], 2_000, FAILS),
])
def test_high_entropy_success_gain_is_decided_within_seeds(shares, n, verdict):
    outcome = E.high_entropy_success_gain(gain_episodes(shares, n), 15, band=(10, 20))
    assert outcome.verdict == verdict, outcome.detail


def test_a_seed_at_the_ceiling_or_the_floor_has_no_room_for_the_gain():
    # the thesis' Table 7.3: both hybrids at 100 %; so no 15-point gain is possible
    ceiling = gain_episodes([(1.0, 1.0), (1.0, 0.9)], 200)
    ok, shown = E.room_for_gain(ceiling, 15)
    assert not ok and shown.count("no room for +15 points") == 2
    assert "seed 0: adaptive 100/100, fixed 100/100 (the fixed horizon succeeds in 100 %" \
        in shown
    floor = gain_episodes([(0.0, 0.0)], 200)
    assert E.room_for_gain(floor, 15) == (False, "seed 0: adaptive 0/100, fixed 0/100 "
                                                 "(both at 0 %)")
    out = E.high_entropy_success_gain(floor, 15, (10, 20))
    assert out.verdict == INCONCLUSIVE and "no seed with room" in out.detail
    # one seed with room decides; the other is named as not comparable
    mixed = gain_episodes([(0.85, 0.70), (1.0, 1.0)], 4_000)
    ok, _ = E.room_for_gain(mixed, 15)
    out = E.high_entropy_success_gain(mixed, 15, (10, 20))
    assert ok and out.verdict == HOLDS and "not comparable: seed 1" in out.detail


def test_high_entropy_gain_needs_both_hybrids_and_their_entropy():
    ep = episodes({E.ADAPTIVE: np.ones(100, bool), SAC: np.ones(100, bool)},
                  {E.ADAPTIVE: np.ones(100), SAC: np.full(100, np.nan)})
    assert E.high_entropy_success_gain(ep, 15, (10, 20)).detail == f"not run: {E.FIXED}"
    ep["model"] = np.repeat([E.ADAPTIVE, E.FIXED], 100)
    ep["entropy"] = np.nan  # evaluated without the predictive wrapper
    out = E.high_entropy_success_gain(ep, 15, (10, 20))
    assert out.verdict == INCONCLUSIVE and "no scenario" in out.detail
    assert E.room_for_gain(ep, 15) == (False, "no high-entropy scenario of both hybrids")


def steps(ratios: list[float], n: int = 200) -> pd.DataFrame:
    """Per-step rows of both hybrids on ``len(ratios)`` seeds: on its low-entropy half the
    adaptive one takes ``ratio`` times the fixed one's 1 ms; on the high half 3 ms."""
    parts = []
    for seed, r in enumerate(ratios):
        e = np.linspace(0.0, 1.0, n)
        for model, low_ms in ((E.ADAPTIVE, r), (E.FIXED, 1.0)):
            parts.append(pd.DataFrame({"model": model, "train_seed": seed, "entropy": e,
                                       "inference_ms": np.where(e <= 0.5, low_ms, 3.0)}))
    return pd.concat(parts, ignore_index=True)


def test_low_entropy_cost_is_read_on_the_confident_steps():
    table = E.low_entropy_inference(steps([0.8, 0.9]))
    assert table["ratio"].round(6).tolist() == [0.8, 0.9]  # the 3 ms steps are left out
    assert E.low_entropy_cost_at_most(steps([1.01, 1.02, 1.015]), 2).verdict == HOLDS
    assert E.low_entropy_cost_at_most(steps([0.85, 0.9, 0.88]), 2).verdict == HOLDS
    assert E.low_entropy_cost_at_most(steps([1.3, 1.32, 1.31]), 2).verdict == FAILS
    assert E.low_entropy_cost_at_most(steps([0.8, 1.3]), 2).verdict == INCONCLUSIVE
    one_model = steps([1.0]).query("model == @E.ADAPTIVE")
    assert E.low_entropy_cost_at_most(one_model, 2).detail == f"not run: {E.FIXED}"
    assert E.cost_bound(2) == pytest.approx(1.04)
