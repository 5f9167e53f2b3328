"""``benchmarks/speed_targets.py``: each target met, missed or not yet measured from its
measurement file, and ``docs/costs.md`` showing what the committed files say. No timing."""

from __future__ import annotations

import pandas as pd
import pytest
import repo_scripts


@pytest.fixture(scope="module")
def bench():
    return repo_scripts.load("benchmarks/speed_targets.py")


def _socnav(ratios: dict[str, float], identical: bool = True) -> pd.DataFrame:
    return pd.DataFrame([{"humans": h, "ratio": r, "identical": identical}
                         for h, r in ratios.items()])


def test_socnav_is_met_only_at_three_times_with_the_same_trajectories(bench):
    assert bench.socnav(_socnav({"default": 3.6, "sfm": 3.5, "sfm:10": 1.1})).met is True
    assert bench.socnav(_socnav({"default": 3.6, "sfm": 2.9})).met is False
    assert bench.socnav(_socnav({"default": 3.6, "sfm": 3.5}, identical=False)).met is False
    assert bench.socnav(None).met is None


def _speed(fixed: float | None, adaptive: float | None) -> pd.DataFrame:
    return pd.DataFrame([{"measurement": m, "budget": "full", "hybrid_sac_ratio": r,
                          "commit": "abc1234", "steps": 1000}
                         for m, r in (("sac", None), ("sac_cglstm_fixed", fixed),
                                      ("sac_cglstm_adaptive", adaptive))])


def test_a_hybrid_is_met_at_most_twice_plain_sac(bench):
    fixed, adaptive = bench.hybrids(_speed(1.9, 6.2))
    assert (fixed.met, adaptive.met) == (True, False)
    assert "6.20 ×" in adaptive.measured
    assert [t.met for t in bench.hybrids(_speed(None, 2.0))] == [None, True]
    assert [t.met for t in bench.hybrids(None)] == [None, None]


def test_a_dreamer_update_is_met_at_half_the_old_cpu_time(bench):
    table = pd.DataFrame([{"budget": "medium", "cell": c, "ratio": r, "new_cpu_s": r,
                           "old_cpu_s": 1.0, "updates": 10, "rounds": 2}
                          for c, r in (("gru", 0.5), ("cglstm", 0.85))])
    got = {t.target.split(")")[0]: t.met for t in bench.dreamer_updates(table)}
    assert got == {"DreamerV3 (GRU": True, "DreamerV3 (CGLSTM": False}


def _competence(cell: str, rates: list[float], cpu_per_test_s: float,
                env: str = "lunarlander") -> pd.DataFrame:
    return pd.DataFrame([{"env": env, "budget": "medium", "cell": cell, "step": 10_000 * (i + 1),
                          "success_rate": r, "train_cpu_s": cpu_per_test_s * (i + 1)}
                         for i, r in enumerate(rates)])


def test_competence_is_met_when_the_first_competent_test_comes_within_budget(bench):
    quick = pd.concat([_competence("gru", [0.1, 0.6], 1_800),  # competent at 1.0 CPU-h
                       _competence("cglstm", [0.1, 0.2, 0.55], 2_000)])  # at 1.67 CPU-h
    gru, cglstm = bench.competence(quick)
    assert (gru.met, cglstm.met) == (True, False)
    unfinished = bench.competence(_competence("gru", [0.0, 0.1], 1_800))  # 1.0 CPU-h so far
    assert [t.met for t in unfinished] == [None, None]  # GRU still going, CGLSTM not run
    spent = bench.competence(_competence("gru", [0.0, 0.1, 0.2, 0.3], 1_800))  # 2 CPU-h
    assert spent[0].met is False and "not competent" in spent[0].measured
    # the target is LunarLander's: a competent LiteSocNavGym run does not meet it
    other = bench.competence(_competence("gru", [0.9, 0.9], 100, env="litesocnav"))
    assert other[0].met is None and "not measured yet" in other[0].measured


def test_the_full_plan_is_met_at_five_thousand_cpu_hours(bench):
    assert bench.full_plan(4_999.0).met is True
    miss = bench.full_plan(42_586.0)
    assert miss.met is False and "17.7 days on 100 workers" in miss.measured


def test_the_costs_page_shows_what_the_files_say(bench):
    from doc_blocks import block

    shown = block("docs/costs.md", "speed-targets")
    assert shown is not None, "docs/costs.md lacks the speed-targets block"
    assert shown == bench.markdown(bench.targets()), (
        "docs/costs.md's speed targets are stale: paste "
        "`python benchmarks/speed_targets.py --markdown`")
