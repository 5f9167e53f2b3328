"""``benchmarks/epochs_to_convergence.py``: the runs it measures are those the chapter-6
notebooks train, and one tiny real run per study through its ``measure`` into a CSV."""

from __future__ import annotations

import json

import pandas as pd
import pytest
import repo_scripts

from thesis_lib.experiments import ch6_falling_ball as fb
from thesis_lib.experiments.convergence import COLUMNS, RUN_KEY


@pytest.fixture(scope="module")
def bench():
    return repo_scripts.load("benchmarks/epochs_to_convergence.py")


def test_it_measures_every_run_of_tables_6_4_6_5_fig_6_9_and_table_6_9(bench):
    jobs = bench.runs(list(bench.STUDIES), [0, 1])
    ball = [j for j in jobs if j["study"] == "ch6_falling_ball"]
    # Tables 6.4/6.5: five models on the balanced set at every k; Fig 6.9: four models on
    # three sets at k = 1 (the balanced ones shared)
    assert len(ball) == 2 * (5 * len(fb.KS) + 2 * 4)
    shared = [j for j in ball if j["artefacts"] == "tables_6_4_6_5 fig_6_9"]
    assert {(j["dataset"], j["k"]) for j in shared} == {("balanced", 1)} and len(shared) == 8
    assert {j["dataset"] for j in ball} == {"balanced", "unbalanced", "full"}
    nav = [j for j in jobs if j["study"] == "ch6_socnav_prediction"]
    assert sorted({j["model"] for j in nav}) == sorted(fb.MODELS) and len(nav) == 10
    assert all(set(RUN_KEY) <= set(j) for j in jobs)
    json.dumps(jobs)  # each travels to its worker as JSON
    assert all((j["max_epochs"], j["patience"], j["data_budget"]) == (200, 10, "small")
               for j in jobs)


def test_its_default_patience_is_fulls_in_both_studies():
    from thesis_lib.experiments import ch6_socnav_prediction as sp

    assert fb.SEEDED["full"].train.patience == sp.SETTINGS["full"].train.patience == 10


def test_options_narrow_the_runs(bench):
    jobs = bench.runs(["ch6_socnav_prediction"], [3], models=["gru"], data_budget="full",
                      max_epochs=50, patience=4)
    assert [(j["model"], j["seed"], j["budget"], j["data_budget"], j["max_epochs"],
             j["patience"]) for j in jobs] == [("gru", 3, "small", "full", 50, 4)]
    with pytest.raises(ValueError, match="unknown studies"):
        bench.runs(["ch6_nothing"], [0])



@pytest.mark.parametrize("study", ["ch6_falling_ball", "ch6_socnav_prediction"])
def test_a_tiny_real_run_writes_its_row(bench, study, tmp_path):
    out = tmp_path / "epochs.csv"
    job = next(j for j in bench.runs([study], [0], budget="smoke", max_epochs=3)
               if j["model"] == "gru")
    row = bench.measure(job, out)
    assert (row["epochs_run"], row["stopped_early"]) == (3, False)  # the cap, no early stop
    assert 0 <= row["best_epoch"] <= 2 and row["train_windows"] > 0
    assert row["stopped_improving"] == (row["best_epoch"] < 2)
    assert 0 < row["cpu_s_per_epoch"] <= row["cpu_s"] and row["best_val_loss"] > 0
    table = pd.read_csv(out)
    assert list(table.columns) == list(COLUMNS) and len(table) == 1
    other = {**job, "seed": 7}
    bench.save([{**row, "seed": 7}], out)  # another run's row is kept beside it ...
    bench.save([{**row, "epochs_run": 99}], out)  # ... and the same run's is replaced
    table = pd.read_csv(out)
    assert sorted(table["seed"]) == [0, 7] and set(table["epochs_run"]) == {3, 99}
    assert len(bench.measured_runs(out)) == 2
    assert tuple(str(other[c]) for c in RUN_KEY) in bench.measured_runs(out)
