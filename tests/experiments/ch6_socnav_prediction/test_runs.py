"""Table 6.9's predictors as declared training runs: the declaration, its data (the
notebook's world), the families and epoch caps, and a worker's run that the notebook's
``train`` then loads."""

from __future__ import annotations

import ast
import dataclasses
import json
import pickle
from pathlib import Path

import pytest
import torch

from thesis_lib.data import socnav_rollouts
from thesis_lib.envs import socnav
from thesis_lib.experiments import ch6_socnav_prediction as sp
from thesis_lib.foundation import progress
from thesis_lib.foundation.paths import NOTEBOOKS_DIR
from thesis_lib.workbook.registry import REGISTRY

STORE = Path("/nonexistent-store")


def _runs(budget: str = "small", **params):
    art = REGISTRY.get("table_6_9")
    return art.training_runs(art.validate({"budget": budget, **params}), STORE)


def test_table_6_9_declares_every_model_for_every_seed_with_its_epoch_cap():
    runs = _runs()
    assert len(runs) == len(sp.MODELS) * 3
    assert {r.unit for r in runs} == {"epochs"}
    assert {r.steps for r in runs} == {sp.SETTINGS["small"].train.epochs}
    assert [r.name for r in _runs(models=["gru"], seeds=[4])] == ["socnav-gru-s4"]
    assert all(r.kwargs["data"] == sp.rollout_spec(sp.SETTINGS["small"].episodes)
               for r in runs)
    families = {r.kwargs["name"]: r.family for r in runs}
    assert families["gru"] == "socnav-gru@250episodes:ctx8:hidden128x1:batch128"
    assert len(set(families.values())) == len(sp.MODELS)
    assert not {r.family for r in runs} & {r.family for r in _runs("full")}
    assert pickle.loads(pickle.dumps(runs[0])) == runs[0]


def test_the_declared_world_is_the_notebooks():
    cells = json.loads((NOTEBOOKS_DIR / "ch6_table_6_9_socnav_prediction.ipynb").read_text())
    code = "\n".join("".join(c["source"]) for c in cells["cells"] if c["cell_type"] == "code")
    cfg = next(node for node in ast.parse(code).body if isinstance(node, ast.Assign)
               and [t.id for t in node.targets if isinstance(t, ast.Name)] == ["cfg"])
    scope = {"dataclasses": dataclasses, "socnav": socnav}
    exec(compile(ast.Module([cfg], []), "notebook", "exec"), scope)  # noqa: S102
    assert sp.rollout_spec(20).config == scope["cfg"].as_dict()


def test_a_worker_trains_the_run_the_notebook_then_loads(tmp_path, monkeypatch):
    torch.set_num_threads(1)
    cache = tmp_path / "cache"
    monkeypatch.setattr(sp, "load", lambda s: socnav_rollouts.load(s, cache_dir=cache))
    spec = sp.rollout_spec(12)
    settings = sp.PredictorTraining(epochs=2, hidden=8, context=4, batch_size=64)
    run = sp.declare("gru", 0, spec, settings, tmp_path / "runs")
    monkeypatch.setenv(progress.PROGRESS_ENV, str(run.progress_file))
    run.train()
    beats = progress.read(run.progress_file)
    assert (beats["unit"], beats["total"], beats["steps"]) == ("epochs", 2, 2)
    assert run.status().state == "done"

    def refuse(*args, **kwargs):
        raise AssertionError("retrained a declared run")

    monkeypatch.setattr(sp, "_fit", refuse)
    fit = sp.train("gru", 0, sp.load(spec), dict(settings), store=tmp_path / "runs")
    assert len(fit.history.val_loss) == 2


@pytest.mark.parametrize("budget", ["smoke", "small", "full"])
def test_every_budget_declares(budget):
    assert {r.steps for r in _runs(budget)} == {sp.SETTINGS[budget].train.epochs}
