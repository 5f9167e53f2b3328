"""The ``medium`` budget of chapter 7: LunarLander where plain SAC has learned, sized by a
measurement, with the hybrids of Figs 7.7/7.8 and Tables 7.3/7.4 one set of runs."""

from __future__ import annotations

import inspect

import numpy as np
import pandas as pd
import pytest
import repo_scripts
from stable_baselines3 import SAC

from thesis_lib.batch import runner
from thesis_lib.experiments import ch7_adaptive_horizon as H
from thesis_lib.experiments import ch7_comparison as C


def _benchmark():
    return repo_scripts.load("benchmarks/steps_to_competence.py")


def test_steps_to_competence_needs_tests_in_a_row_at_the_gate():
    measured = pd.DataFrame({"config": "zoo", "seed": 0, "step": [10, 20, 30, 40, 50],
                             "success_rate": [0.0, 0.9, 0.5, 0.9, 1.0]})
    row = H.steps_to_competence(measured).iloc[0]
    assert row["competent_from_step"] == 40 and row["last_step_tested"] == 50
    assert H.steps_to_competence(measured, confirm=1).iloc[0]["competent_from_step"] == 20
    assert np.isnan(H.steps_to_competence(measured, gate=1.0).iloc[0]["competent_from_step"])


def test_medium_steps_cover_the_measured_competence_of_its_seeds():
    """MEDIUM_STEPS is where SAC_MEDIUM's configuration, as measured, has learned: on every
    measured seed that medium trains (seed 0 at least), within MEDIUM_STEPS."""
    config = _benchmark().CONFIGS[H.MEDIUM_MEASURED_AS]
    sb3 = {k: v.default for k, v in inspect.signature(SAC).parameters.items()}
    # the settings measured (a buffer larger than the run holds every transition either way)
    assert {k: H.SAC_MEDIUM.sb3_kwargs().get(k, sb3[k]) for k in config} == config
    steps = H.steps_to_competence(H.read_steps_to_competence(env="lunarlander", algo="sac"))
    mine = steps[(steps["config"] == H.MEDIUM_MEASURED_AS)
                 & (steps["seed"] < C.LUNARLANDER["medium"].seeds)]
    assert 0 in set(mine["seed"]), "measure seed 0 of the medium configuration"
    assert mine["competent_from_step"].notna().all(), mine  # learned within what was tested
    assert mine["competent_from_step"].max() <= H.MEDIUM_STEPS


def test_medium_is_the_learned_regime_with_the_thesis_networks():
    medium = C.LUNARLANDER["medium"]
    assert medium.steps == H.SETTINGS["medium"].steps == H.MEDIUM_STEPS
    assert medium.sac == H.SAC_MEDIUM == H.SETTINGS["medium"].sac
    assert all(C.baseline_kwargs(a, medium)["policy_kwargs"]["net_arch"] == [256, 256]
               for a in C.SB3_BASELINES)
    assert medium.seeds >= 2 and set(medium.models) == set(C.MODELS) - set(C.DREAMERS)
    assert C.LITESOCNAVGYM["medium"] is C.LITESOCNAVGYM["small"]


def test_figures_7_7_7_8_and_tables_7_3_7_4_share_their_medium_hybrids(tmp_path):
    p = runner.plan("medium", tmp_path, only=["figs_7_7_7_8", "tables_7_3_7_4"])
    figs, tables = ({r.checkpoint for r in p.runs[a]} for a in ("figs_7_7_7_8",
                                                                 "tables_7_3_7_4"))
    shared = figs & tables
    assert len(shared) == 2 * H.SETTINGS["medium"].seeds  # set B and fixed 8, every seed
    assert all("sac_cglstm_adaptive1-2-4-6-8" in c.name or "fixed8" in c.name for c in shared)
    seeds = C.LUNARLANDER["medium"].seeds
    assert len(tables) == 6 * seeds and not any("dreamer" in c.name for c in tables)
    assert len(p.needed_runs()) == len(figs | tables)


@pytest.mark.parametrize("artefact", ["tables_7_5_7_6", "sec_2_5_1"])
def test_an_artefact_without_a_medium_of_its_own_runs_small_there(tmp_path, artefact):
    medium = runner.plan("medium", tmp_path, only=[artefact]).runs[artefact]
    small = runner.plan("small", tmp_path, only=[artefact]).runs[artefact]
    assert [r.checkpoint for r in medium] == [r.checkpoint for r in small]


# -- DreamerV3 at medium: CPU sized, held to its measured steps to competence ------------------
def _dreamer_benchmark():
    return repo_scripts.load("benchmarks/dreamer_steps_to_competence.py")


DREAMER_COMMAND = ("PYTHONPATH=src .venv/bin/python benchmarks/dreamer_steps_to_competence.py "
                   "--jobs 2")


def test_dreamer_medium_is_both_cells_cpu_sized_config():
    from thesis_lib.experiments.ch7_dreamer_cell import DREAMER

    medium = C.LUNARLANDER["medium"].dreamer
    assert medium == DREAMER["medium"] != DREAMER["small"]
    assert medium.horizon == 15 and medium.seq_len == 64  # the paper's
    assert medium.train_ratio < DREAMER["small"].train_ratio


def test_dreamer_medium_steps_cover_its_measured_competence():
    """Both cells at ``DREAMER["medium"]``, as measured, are competent (the chapter-7 gate,
    two tests in a row) within medium's steps, on every measured seed that medium trains
    (seed 0 at least)."""
    from thesis_lib.experiments.ch7_comparison.findings import (
        COMPETENCE,
        COMPETENCE_EPISODES,
    )

    bench = _dreamer_benchmark()
    medium = C.LUNARLANDER["medium"]
    measured = (pd.read_csv(bench.OUT) if bench.OUT.exists()
                else pd.DataFrame(columns=bench.COLUMNS))
    mine = measured[(measured["env"] == "lunarlander")
                    & (measured["config"] == bench.config_digest(medium.dreamer))
                    & (measured["seed"] < medium.seeds)]
    if mine.empty:
        pytest.skip(f"no DreamerV3 rows for the medium config yet: run `{DREAMER_COMMAND}`")
    assert (mine["episodes"] >= COMPETENCE_EPISODES).all()
    steps = H.steps_to_competence(mine.assign(config=mine["cell"]), gate=COMPETENCE)
    assert set(steps["config"]) == {"gru", "cglstm"}, "measure both cells"
    assert all(0 in set(steps[steps["config"] == c]["seed"]) for c in ("gru", "cglstm"))
    assert steps["competent_from_step"].notna().all(), steps  # learned within what was tested
    assert steps["competent_from_step"].max() <= medium.steps


def test_dreamer_steps_to_competence_resumes_where_it_stopped(tmp_path):
    """Tiny end to end (the smoke config): two tests, the second after a restart, which
    carries on from the first one's saved agent instead of starting again."""
    bench = _dreamer_benchmark()
    out, state = tmp_path / "stc.csv", tmp_path / "state"
    args = dict(cell="gru", seed=0, budget="smoke", every=150, episodes=1, gate=1.01,
                confirm=2, out=out, state=state)
    first = bench.measure(max_steps=150, **args)
    assert [r["step"] for r in first] == [150]
    again = bench.measure(max_steps=300, **args)
    assert [r["step"] for r in again] == [150, 300] and again[0] == first[0]
    table = pd.read_csv(out)
    assert list(table["step"]) == [150, 300] and list(table.columns) == bench.COLUMNS
    assert (table["train_cpu_s"].diff().dropna() >= 0).all()
    assert bench.measure(max_steps=300, **args) == again  # nothing left to do


@pytest.mark.parametrize("env", ["lunarlander", "litesocnav"])
def test_dreamer_steps_to_competence_stops_at_the_gate(tmp_path, env):
    bench = _dreamer_benchmark()
    rows = bench.measure("gru", 0, "smoke", max_steps=600, every=150, episodes=1, gate=0.0,
                         confirm=2, out=tmp_path / "stc.csv", state=tmp_path / "state",
                         env_key=env)
    assert [r["step"] for r in rows] == [150, 300]  # two tests in a row at a gate of 0
    assert set(pd.read_csv(tmp_path / "stc.csv")["env"]) == {env}
