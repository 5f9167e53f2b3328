"""Chapter 6's ``medium`` epochs from measured epochs to convergence
(:mod:`thesis_lib.experiments.convergence`), on constructed rows."""

from __future__ import annotations

import pandas as pd
import pytest

from thesis_lib.experiments.convergence import (
    COLUMNS,
    RUN_KEY,
    epochs_needed,
    medium_epochs,
    unconverged,
)


def _rows(*runs: tuple[str, str, int, bool], data_budget: str = "small",
          patience: int = 10) -> pd.DataFrame:
    """Rows of (study, model, best epoch, stopped early), as the CSV holds them."""
    return pd.DataFrame([{"study": s, "dataset": "balanced", "model": m, "k": 1, "seed": 0,
                          "budget": "small", "data_budget": data_budget, "max_epochs": 200,
                          "patience": patience, "best_epoch": b,
                          "epochs_run": b + 1 + patience if early else 200,
                          "stopped_early": early, "stopped_improving": True}
                         for s, m, b, early in runs])


def test_a_run_needs_its_best_epoch_and_then_the_patience():
    assert epochs_needed(0, 10) == 11  # epoch 0 best, 10 epochs without a better one
    assert epochs_needed(36, 10) == 47
    with pytest.raises(ValueError):
        epochs_needed(-1, 10)  # a history with no epoch


def test_medium_is_the_latest_convergence_over_models_and_seeds_per_study():
    rows = _rows(("ch6_falling_ball", "gru", 12, True), ("ch6_falling_ball", "lstm", 40, True),
                 ("ch6_socnav_prediction", "gru", 5, True))
    assert medium_epochs(rows) == {"ch6_falling_ball": 51, "ch6_socnav_prediction": 16}
    # every row's own epochs to early stopping is at most its study's medium
    for _, r in rows.iterrows():
        assert r["epochs_run"] <= medium_epochs(rows)[r["study"]]


def test_a_run_that_hit_its_cap_leaves_its_study_unsized():
    rows = _rows(("ch6_falling_ball", "gru", 12, True),
                 ("ch6_falling_ball", "transformer", 199, False),
                 ("ch6_socnav_prediction", "gru", 5, True))
    assert medium_epochs(rows) == {"ch6_falling_ball": None, "ch6_socnav_prediction": 16}
    assert list(unconverged(rows, "ch6_falling_ball")["model"]) == ["transformer"]
    assert unconverged(rows, "ch6_socnav_prediction").empty


def test_only_rows_of_the_data_sizes_and_patience_asked_for_count():
    rows = pd.concat([_rows(("ch6_falling_ball", "gru", 12, True)),
                      _rows(("ch6_falling_ball", "gru", 80, True), data_budget="full"),
                      _rows(("ch6_falling_ball", "lstm", 150, False), patience=5)])
    assert medium_epochs(rows) == {"ch6_falling_ball": 23}
    assert medium_epochs(rows, data_budget="full") == {"ch6_falling_ball": 91}
    assert medium_epochs(rows, data_budget="medium") == {}  # nothing measured there


def test_the_csv_spelling_of_the_flags_reads_the_same(tmp_path):
    rows = _rows(("ch6_falling_ball", "gru", 12, True), ("ch6_falling_ball", "lstm", 3, False))
    rows.reindex(columns=list(COLUMNS)).to_csv(tmp_path / "e.csv", index=False)
    back = pd.read_csv(tmp_path / "e.csv")
    assert medium_epochs(back) == medium_epochs(rows) == {"ch6_falling_ball": None}
    assert set(RUN_KEY) <= set(COLUMNS)
