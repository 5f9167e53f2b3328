"""``--plan``'s estimate for runs that count epochs beside runs that count env steps."""

from __future__ import annotations

import dataclasses
import json

import fake_training
import pytest

from thesis_lib.batch.costs import estimate, store_rates


def _run(tmp_path, seed, steps=40, unit="steps", family="counter"):
    params = {"steps": steps, "fail": False, "step_seconds": 0.0}
    run = fake_training.declare(seed, params, tmp_path / "runs")
    return dataclasses.replace(run, unit=unit, family=family)


def test_an_epoch_runs_rate_counts_the_epochs_it_ran(tmp_path):
    run = _run(tmp_path, 0, steps=40, unit="epochs", family="fb")
    run.train()
    meta_path = run.stem.with_suffix(".json")
    meta = json.loads(meta_path.read_text())
    meta.update(train_seconds=10.0, epochs_run=10)  # early stopping: 10 of its 40 epochs
    meta_path.write_text(json.dumps(meta))
    assert run.status().state == "done"
    assert store_rates([run]) == {"fb": pytest.approx(1.0)}  # 10 epochs in 10 s, not 40


def test_the_plan_says_which_runs_count_epochs(tmp_path):
    steps = _run(tmp_path, 0, steps=1_000)
    epochs = _run(tmp_path, 1, steps=20, unit="epochs", family="fb")
    rates = tmp_path / "rates.csv"
    rates.write_text("budget,family,steps_per_second,machine,measured\n"
                     "small,counter,100,m,2026-01-01\nsmall,fb,0.01,m,2026-01-01\n")
    est = estimate({"a": [steps], "b": [epochs]}, "small", rates_file=rates)
    assert est.cpu_hours_left == pytest.approx((1_000 / 100 + 20 / 0.01) / 3600)
    md = est.markdown()
    assert "| `a` | 1 | 1,000 |" in md and "| `b` | 1 | 20 epochs |" in md
    assert "| **all, each run once** | 2 | 1,000 + 20 epochs |" in md
    assert any("20 epochs" in line for line in est.lines(cores=2))
