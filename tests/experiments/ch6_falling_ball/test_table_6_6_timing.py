"""Table 6.6's timing ranking (§6.4.2) with a tolerance derived from the thesis' own
wall-clocks (:func:`~thesis_lib.experiments.ch6_falling_ball.findings.
table_6_6_timing_tolerance`): the thesis' 1.21 × and 1.32 × the GRU's hold, a reversed
order fails, a gap inside the tolerance is inconclusive."""

from __future__ import annotations

import pandas as pd
import pytest

from thesis_lib.experiments.ch6_falling_ball import findings as falling_ball
from thesis_lib.statistics import evidence
from thesis_lib.statistics.claims import evaluate
from thesis_lib.statistics.evidence import FAILS, HOLDS, INCONCLUSIVE
from thesis_lib.workbook import thesis

GRU, CGLSTM, TRANSFORMER, LSTM = (falling_ball.GRU, falling_ball.CGLSTM,
                                  falling_ball.TRANSFORMER, falling_ball.LSTM)


def published() -> pd.DataFrame:
    """The thesis' Table 6.6 as the notebook reads it: our display names, ``x_gru``."""
    t = thesis.load("table_6_6").replace({"LSTM": LSTM, "Transformer": TRANSFORMER})
    seconds = 60 * t["wall_clock_min"] + t["wall_clock_s"]
    return t.assign(wall_clock_s=seconds,
                    x_gru=seconds / float(seconds[t["model"] == GRU].iloc[0]))


def long_run(seconds: dict[str, float], seeds=(0, 1)) -> pd.DataFrame:
    return pd.DataFrame([{"model": m, "seed": s, "wall_clock_s": v, "final_training_loss": 1.0}
                         for m, v in seconds.items() for s in seeds])


def claim_verdict(seconds: dict[str, float]) -> str:
    results = long_run(seconds)
    ours = results.groupby("model")[["final_training_loss", "wall_clock_s"]].mean()
    ours["x_gru"] = ours["wall_clock_s"] / ours.loc[GRU, "wall_clock_s"]
    return evaluate(falling_ball.table_6_6_claims(results, ours, published()), "small")[2].verdict


def test_the_tolerance_is_half_the_thesis_own_smallest_step():
    x = published().set_index("model")["x_gru"]
    assert x[CGLSTM] == pytest.approx(1.2086, abs=1e-4)
    assert x[TRANSFORMER] == pytest.approx(1.3228, abs=1e-4)
    step = evidence.smallest_step(x.to_dict(), [[GRU], [CGLSTM], [TRANSFORMER]])
    assert step == pytest.approx(x[TRANSFORMER] / x[CGLSTM] - 1)  # 9.4 %: under 10 %
    assert falling_ball.table_6_6_timing_tolerance(published()) == pytest.approx(step / 2)


def test_the_thesis_own_wall_clocks_hold_the_timing_claim():
    said = published().set_index("model")["wall_clock_s"].to_dict()
    assert claim_verdict(said) == HOLDS
    # the former fixed 10 % left them inconclusive
    assert falling_ball.cglstm_time_between_gru_and_transformer(
        long_run(said), tolerance=0.10).verdict == INCONCLUSIVE


def test_a_reversed_order_fails_and_a_gap_inside_the_tolerance_is_inconclusive():
    assert claim_verdict({GRU: 100.0, CGLSTM: 90.0, TRANSFORMER: 132.0}) == FAILS
    assert claim_verdict({GRU: 100.0, CGLSTM: 121.0, TRANSFORMER: 123.0}) == INCONCLUSIVE
    claims = falling_ball.table_6_6_claims(long_run({GRU: 1.0}), pd.DataFrame(
        {"final_training_loss": [1.0], "x_gru": [1.0]}, index=[GRU]), published())
    assert "4.7 % apart" in claims[2].tolerance


def test_table_6_3_thesis_own_latencies_hold_its_ranking_at_ten_percent():
    """Table 6.3 keeps the fixed 10 %: the thesis' own steps there are far wider."""
    t = thesis.load("table_6_3")
    assert falling_ball.prediction_time_ranking(t).verdict == HOLDS
