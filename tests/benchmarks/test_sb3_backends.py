"""``benchmarks/sb3_backends.py``: its measurement specs, its rows and CSV, that it skips sbx
where sbx does not import, and that ``docs/costs.md`` shows what its CSV holds. No timing."""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys

import pytest
import repo_scripts


@pytest.fixture(scope="module")
def bench():
    return repo_scripts.load("benchmarks/sb3_backends.py")


WHERE = {"commit": "abc1234", "machine": "vm (x86_64)", "cpu": "a CPU", "cores": 2,
         "measured": "2026-12-20"}


def _run(steps: int, cpu: float, wall: float, versions: str = "sb3 2.9.2") -> dict:
    return {"steps": steps, "cpu_s": cpu, "wall_s": wall, "versions": versions,
            "warmup": 1_200}


# ----- what is measured ---------------------------------------------------------------------
def test_off_policy_warm_up_is_the_random_steps_and_the_compile(bench):
    assert bench.plan_steps("SAC", {"learning_starts": 1_000}, 3_000) == (
        1_000 + bench.JIT_STEPS, 1_000 + bench.JIT_STEPS + 3_000)


def test_ppo_is_timed_over_whole_rollouts_after_the_first(bench):
    assert bench.plan_steps("PPO", {"n_steps": 1_024}, 3_000) == (1_024, 1_024 * 4)
    assert bench.plan_steps("PPO", {"n_steps": 1_000}, 3_000) == (1_000, 4_000)


@pytest.mark.parametrize("algo", ["SAC", "TD3", "DDPG", "PPO"])
@pytest.mark.parametrize("net", ["64x64", "256x256"])
def test_a_spec_is_the_comparisons_settings_at_that_network(bench, algo, net):
    from thesis_lib.experiments import ch7_comparison as c

    job = bench.spec(algo, net, "plain", 3_000, seed=0)
    json.dumps(job)  # it travels to the worker as JSON
    budget = bench.NETS[net]
    expected = c.baseline_kwargs(algo.lower(), c.LUNARLANDER[budget])
    assert job["kwargs"]["policy_kwargs"] == expected["policy_kwargs"]  # the budget's own net
    assert {k: v for k, v in job["kwargs"].items() if k != "buffer_size"} == expected
    assert (job["env_id"], job["env_kwargs"]) == ("LunarLander-v3", {"continuous": True})
    assert job["total_steps"] - job["warmup"] >= 3_000
    if algo == "PPO":
        assert "buffer_size" not in job["kwargs"]
    else:  # ours caps SB3's buffer at the run's steps; every backend gets the same
        assert job["kwargs"]["buffer_size"] == job["total_steps"]


def test_the_worker_clocks_the_steps_past_the_warm_up(bench):
    job = {"algo": "PPO", "backend": "plain", "seed": 0, "env_id": "LunarLander-v3",
           "env_kwargs": {"continuous": True}, "warmup": 64, "total_steps": 192,
           "kwargs": {"n_steps": 64, "batch_size": 32, "n_epochs": 1,
                      "policy_kwargs": {"net_arch": [8]}}}
    for backend in ("plain", "ours"):
        run = bench.worker({**job, "backend": backend})
        assert run["steps"] == 128
        assert run["cpu_s"] > 0 and run["wall_s"] > 0
        assert run["versions"].startswith("sb3 ")


def test_the_clock_starts_at_the_first_step_past_the_warm_up(bench):
    import gymnasium as gym

    env = bench.Clock(gym.make("Pendulum-v1"), warmup=3)
    env.reset(seed=0)
    for _ in range(3):
        env.step(env.action_space.sample())
    assert env.start is None
    env.step(env.action_space.sample())
    assert env.start is not None and env.count == 4


# ----- sbx, or why not ---------------------------------------------------------------------
def test_no_interpreter_or_a_missing_one_is_a_reason(bench, tmp_path):
    assert bench.probe_sbx(None) == (None, "no sbx interpreter given (--sbx-python or "
                                           "$SBX_PYTHON)")
    version, why = bench.probe_sbx(str(tmp_path / "python"))
    assert version is None and "cannot run" in why


@pytest.mark.skipif(importlib.util.find_spec("sbx") is not None, reason="sbx is installed")
def test_the_projects_python_has_no_sbx_and_says_so(bench):
    version, why = bench.probe_sbx(sys.executable)
    assert version is None
    assert why.startswith(f"sbx does not import in {sys.executable}")
    assert "sbx" in why.split(":", 1)[1]


def test_without_sbx_ours_and_plain_are_measured_and_sbx_is_skipped(bench, monkeypatch):
    seen = []

    def fake(job, python):
        seen.append(job["backend"])
        return _run(job["total_steps"] - job["warmup"], 10.0, 20.0)

    monkeypatch.setattr(bench, "run_job", fake)
    monkeypatch.setattr(bench, "machine", lambda: WHERE)
    a = argparse.Namespace(sbx_python=None, rounds=2, nets=["64x64"], algos=["SAC", "PPO"],
                           steps=100, seed=0)
    table = bench.measure(a)
    assert "sbx" not in seen and sorted(set(seen)) == ["ours", "plain"]
    assert len(seen) == 2 * 2 * 2
    sbx = [r for r in table if r["backend"] == "sbx"]
    assert [r["algo"] for r in sbx] == ["SAC", "PPO"]
    assert all(r["status"].startswith("skipped: no sbx interpreter") for r in sbx)
    assert all(r["steps_per_cpu_s"] is None for r in sbx)
    ok = [r for r in table if r["backend"] != "sbx"]
    assert all(r["status"] == "ok" and r["rounds"] == 2 for r in ok)
    assert {r["steps"] for r in ok if r["algo"] == "PPO"} == {1_024}  # whole rollouts


# ----- rows, CSV, markdown -----------------------------------------------------------------
def test_rows_are_medians_over_rounds_with_their_ratio_to_ours(bench):
    results = {
        ("SAC", "64x64", "ours"): [_run(3_000, 30.0, 60.0), _run(3_000, 20.0, 40.0),
                                   _run(3_000, 60.0, 90.0)],  # 100 steps per CPU s, 50 wall
        ("SAC", "64x64", "plain"): [_run(3_000, 15.0, 30.0)] * 3,  # 200 and 100
        ("SAC", "64x64", "sbx"): [_run(3_000, 10.0, 60.0, "sbx 0.28.0")] * 3,  # 300 and 50
    }
    table = bench.rows(results, {}, WHERE)
    assert [r["backend"] for r in table] == ["ours", "plain", "sbx"]
    assert all(list(r) == list(bench.COLUMNS) for r in table)
    ours, plain, sbx = table
    assert (ours["steps_per_cpu_s"], ours["steps_per_wall_s"]) == (100.0, 50.0)
    assert (ours["ratio_to_ours"], plain["ratio_to_ours"], sbx["ratio_to_ours"]) == (
        1.0, 2.0, 3.0)
    assert (plain["wall_ratio_to_ours"], sbx["wall_ratio_to_ours"]) == (2.0, 1.0)
    assert sbx["versions"] == "sbx 0.28.0" and sbx["budget"] == "small"
    assert ours["rounds"] == 3 and ours["warmup_steps"] == 1_200
    assert ours["machine"] == "vm (x86_64)" and ours["measured"] == "2026-12-20"


def test_the_csv_round_trips_and_a_skipped_row_has_empty_rates(bench, tmp_path):
    results = {("TD3", "256x256", b): [_run(3_000, 30.0, 60.0)] for b in ("ours", "plain")}
    table = bench.rows(results, {"sbx": "sbx does not import"}, WHERE)
    path = bench.write_csv(table, tmp_path / "sub" / "b.csv")
    back = bench.read_csv(path)
    assert path.read_text().splitlines()[0] == ",".join(bench.COLUMNS)
    assert [r["backend"] for r in back] == ["ours", "plain", "sbx"]
    assert back[2]["status"] == "skipped: sbx does not import"
    assert back[2]["steps_per_cpu_s"] == "" and back[2]["budget"] == "full"
    assert back[1]["ratio_to_ours"] == "1.0"


def test_the_markdown_table_names_every_backend_and_what_was_skipped(bench, tmp_path):
    results = {("SAC", "64x64", "ours"): [_run(3_000, 30.0, 60.0)],
               ("SAC", "64x64", "plain"): [_run(3_000, 15.0, 60.0)]}
    table = bench.read_csv(bench.write_csv(
        bench.rows(results, {"sbx": "sbx does not import"}, WHERE), tmp_path / "b.csv"))
    text = bench.markdown(table, {"baselines": 10.0, "total": 1_000.0})
    assert "| SAC | 64 × 64 | 100 | 200 | — | 2.00 | — |" in text.splitlines()
    assert "Not measured: skipped: sbx does not import." in text
    assert "measured 2026-12-20 at commit abc1234" in text
    # no sbx ratio: no saving
    assert "PPO runs are 10.0 of `--plan`'s 1,000.0 CPU-hours (1.0 %)." in text


def test_the_markdown_says_what_sbx_would_save_at_most(bench, tmp_path):
    results = {("SAC", "64x64", "ours"): [_run(3_000, 30.0, 60.0)],
               ("SAC", "64x64", "sbx"): [_run(3_000, 15.0, 60.0)]}
    table = bench.read_csv(bench.write_csv(bench.rows(results, {}, WHERE), tmp_path / "b.csv"))
    text = bench.markdown(table, {"baselines": 10.0, "total": 1_000.0})
    assert "at sbx's best ratio here (2.00) they would save at most 5.0 CPU-hours." in text


# ----- the committed measurement and the docs ----------------------------------------------
def test_the_committed_csv_has_every_measurement(bench):
    table = bench.read_csv(bench.CSV)
    keys = {(r["algo"], r["net"], r["backend"]) for r in table}
    nets = {n for _, n, _ in keys}
    assert "256x256" in nets and nets <= set(bench.NETS)  # medium's and full's networks
    assert keys == {(a, n, b) for a in bench.ALGOS for n in nets for b in bench.BACKENDS}
    assert all(r["machine"] and r["cpu"] and r["measured"] and r["commit"] for r in table)
    assert all(r["status"] == "ok" for r in table if r["backend"] != "sbx")


def test_the_costs_page_shows_what_the_csv_holds(bench):
    from doc_blocks import block

    shown = block("docs/costs.md", "sb3-backends")
    assert shown is not None, "docs/costs.md lacks the sb3-backends block"
    assert shown == bench.markdown(bench.read_csv(bench.CSV), bench.baseline_share()), (
        "docs/costs.md's backend table is stale: paste "
        "`python benchmarks/sb3_backends.py --markdown`")
