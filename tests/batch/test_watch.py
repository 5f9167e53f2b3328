"""The heartbeat's words for a run in flight: its count, its unit and its pace."""

from __future__ import annotations

from thesis_lib.batch.watch import describe


def test_an_env_step_run_reads_as_before():
    line = describe("sac-s0", {"steps": 4_500, "total": 15_000, "rate": 120.0})
    assert line == "sac-s0 4,500/15,000 (120 steps/s, 1m28s left)"


def test_an_epoch_run_names_its_unit_and_a_slow_rate_keeps_its_digits():
    line = describe("fallingball-gru-balanced-k1-s0",
                    {"steps": 12, "total": 100, "rate": 0.31, "unit": "epochs"})
    assert line == "fallingball-gru-balanced-k1-s0 12/100 epochs (0.31 epochs/s, 4m44s left)"
    assert "(measuring, ? left)" in describe("x", {"steps": 0, "total": 3, "rate": None,
                                                   "unit": "epochs"})
