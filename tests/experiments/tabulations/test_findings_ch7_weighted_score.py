"""Eq. 7.6's findings (:mod:`thesis_lib.experiments.tabulations.findings_ch7_weighted_score`: §7.5,
§7.6.2): each check holds and fails on small constructed score tables."""

from __future__ import annotations

import pandas as pd
import pytest

from thesis_lib.experiments.tabulations import findings_ch7_weighted_score as S


def scores(rows: list[tuple[str, str, float, float]]) -> pd.DataFrame:
    return pd.DataFrame(rows, columns=["environment", "model", S.PRINTED, S.RECOMPUTED])


def test_follows_eq_7_6_within_the_tolerance():
    close = scores([("LL", "PPO", 70.002, 70.0), ("LL", "SAC", 69.0, 69.004)])
    assert S.follows_eq_7_6(close, tolerance=0.005) is True
    off = scores([("LL", "PPO", 70.002, 70.0), ("LL", "SAC", 99.0, 69.3)])
    assert S.follows_eq_7_6(off, tolerance=0.005) is False


@pytest.mark.parametrize(("tolerance", "highest"), [(0.005, True), (0.0, False)])
def test_has_highest_score_counts_ties_within_the_tolerance(tolerance, highest):
    table = scores([("LL", "proposed", 99.0, 70.0), ("LL", "DDPG", 70.0, 70.003),
                    ("LL", "PPO", 80.0, 50.0), ("Lite", "proposed", 10.0, 90.0)])
    assert S.has_highest_score(table, "LL", "proposed", tolerance) is highest
    assert S.top_scorers(table, "LL", S.PRINTED, tolerance) == {"proposed"}
    assert S.has_highest_score(table, "LL", "PPO", tolerance) is False
    assert S.has_highest_score(table, "Lite", "proposed", tolerance) is True
