"""FallingBall's models as declared training runs: what each artefact declares, which runs
artefacts share, their families and epoch caps, and that a worker trains a run where the
notebook's ``train`` then finds it, with beats in epochs."""

from __future__ import annotations

import pickle
from pathlib import Path

import pytest
import torch

from thesis_lib.data import falling_ball
from thesis_lib.experiments import ch6_falling_ball as fb
from thesis_lib.foundation import progress
from thesis_lib.foundation.cache import TRAINED_ONLY_ENV, NotTrained
from thesis_lib.training import FitSettings
from thesis_lib.workbook.registry import REGISTRY

STORE = Path("/nonexistent-store")


def _runs(artefact: str, budget: str = "small", **params):
    art = REGISTRY.get(artefact)
    return art.training_runs(art.validate({"budget": budget, **params}), STORE)


def _paths(runs) -> set[Path]:
    return {r.checkpoint for r in runs}


def test_each_artefact_declares_the_models_its_notebook_trains():
    tables = _runs("tables_6_4_6_5")  # five models x three seeds x every k, one set
    assert len(tables) == 5 * 3 * len(fb.KS)
    assert {(r.kwargs["dataset"], r.kwargs["k"]) for r in tables} == {
        ("balanced", k) for k in fb.KS}
    curves = _runs("fig_6_9")  # four models x three sets x three seeds, one step ahead
    assert len(curves) == 4 * 3 * 3 and {r.kwargs["k"] for r in curves} == {1}
    panels = _runs("figs_6_3_6_8")  # one model per panel: the first seed
    assert len(panels) == 4 * 3 and {r.kwargs["seed"] for r in panels} == {0}
    long = _runs("table_6_6")
    assert len(long) == 4 and {r.kwargs["dataset"] for r in long} == {"full"}
    assert not _runs("fig_6_2") and not _runs("table_6_3")  # nothing trained there
    narrowed = _runs("fig_6_9", models=["gru"], datasets=["full"], seeds=[3])
    assert [r.name for r in narrowed] == ["fallingball-gru-full-k1-s3"]


def test_artefacts_that_train_the_same_model_share_its_run():
    tables, curves, panels = (_paths(_runs(a)) for a in ("tables_6_4_6_5", "fig_6_9",
                                                         "figs_6_3_6_8"))
    shared = {r.checkpoint for r in _runs("fig_6_9", datasets=["balanced"])}
    assert tables & curves == shared and len(shared) == 4 * 3
    assert panels <= curves  # Figs 6.3-6.8 read the first seed's models of Fig 6.9
    assert not _paths(_runs("table_6_6")) & curves  # no early stopping: runs of its own
    other = _paths(_runs("fig_6_9", balance_by="velocity_sign"))  # other data, other runs
    assert not other & curves


@pytest.mark.parametrize("budget", ["smoke", "small", "full"])
def test_a_runs_steps_are_its_epoch_cap_and_its_family_what_an_epoch_costs(budget):
    runs = _runs("tables_6_4_6_5", budget) + _runs("table_6_6", budget)
    caps = {fb.SEEDED[budget].train.epochs, fb.LONG_RUN[budget].train.epochs}
    assert {r.unit for r in runs} == {"epochs"} and {r.steps for r in runs} == caps
    by = {(r.kwargs["name"], r.kwargs["dataset"], r.kwargs["k"]): r.family for r in runs}
    assert by["gru", "balanced", 1].startswith("fallingball-gru@balanced-bounce:")
    assert by["gru", "balanced", 1].endswith(":ctx16:batch128")
    assert by["gru", "balanced", 10].endswith(":ctx7:batch128")  # a shorter context
    assert by["gru", "full", 1] != by["gru", "balanced", 1] != by["lstm", "balanced", 1]
    assert all(pickle.loads(pickle.dumps(r)) == r for r in runs[:3])  # travel to a worker


def test_the_same_model_on_the_same_data_is_one_family_across_artefacts_not_budgets():
    long = {r.family for r in _runs("table_6_6")}
    assert long <= {r.family for r in _runs("fig_6_9")}  # same data and model, same cost
    assert not long & {r.family for r in _runs("table_6_6", "smoke")}


@pytest.fixture()
def tiny(tmp_path, monkeypatch):
    """A tiny dataset, cached under ``tmp_path``, that the worker's ``load`` finds."""
    spec = falling_ball.FallingBallSpec(episodes=6, subset=4, test_episodes=2)
    cache = tmp_path / "cache"
    monkeypatch.setattr(fb, "load", lambda s: falling_ball.load(s, cache_dir=cache))
    torch.set_num_threads(1)
    return spec, fb.load(spec)


def test_a_worker_trains_the_run_the_notebook_then_loads(tiny, tmp_path, monkeypatch):
    spec, data = tiny
    settings, store = FitSettings(epochs=3, batch_size=256), tmp_path / "runs"
    run = fb.declare("gru", "balanced", 0, spec, settings, store)
    assert run.status().state == "todo" and run.steps == 3
    monkeypatch.setenv(progress.PROGRESS_ENV, str(run.progress_file))
    run.train()  # what the runner's worker does
    beats = progress.read(run.progress_file)
    assert (beats["unit"], beats["total"], beats["steps"]) == ("epochs", 3, 3)
    assert run.status().state == "done"

    def refuse(*args, **kwargs):
        raise AssertionError("retrained a declared run")

    monkeypatch.setattr(fb, "_fit", refuse)
    fit = fb.train("gru", "balanced", 0, data, settings, store=store)  # the notebook's call
    assert len(fit.history.train_loss) == 3
    monkeypatch.setenv(TRAINED_ONLY_ENV, str(store))  # as under the runner
    with pytest.raises(NotTrained, match="fallingball-lstm-balanced-k1-s0"):
        fb.train("lstm", "balanced", 0, data, settings, store=store)  # never declared


def test_an_early_stopped_run_is_finished_before_its_cap(tiny, tmp_path, monkeypatch):
    spec, data = tiny
    settings = FitSettings(epochs=40, patience=1, batch_size=256)
    run = fb.declare("lstm", "full", 0, spec, settings, tmp_path / "runs")
    monkeypatch.setenv(progress.PROGRESS_ENV, str(run.progress_file))
    fit = run.train()
    ran = len(fit.history.train_loss)
    assert fit.history.stopped_early and ran < 40  # one epoch's patience on six episodes
    assert run.status().state == "done" and run.status().meta["epochs_run"] == ran
    assert progress.read(run.progress_file)["steps"] == ran  # the stopping epoch counted
