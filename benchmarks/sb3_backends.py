"""Our model-free baselines beside plain SB3 and its JAX port, sbx, side by side.

    PYTHONPATH=src .venv/bin/python benchmarks/sb3_backends.py [--sbx-python PYTHON] \\
        [--steps 3000] [--rounds 2] [--algos SAC TD3 DDPG PPO] [--nets 64x64 256x256]
    PYTHONPATH=src .venv/bin/python benchmarks/sb3_backends.py --markdown  # docs/costs.md

On continuous LunarLander (``ch7_comparison.ENVIRONMENTS["lunarlander"]``), SAC, TD3, DDPG
and PPO with the comparison's hyper-parameters (``ch7_comparison.baseline_kwargs``) of the
budget whose networks they are (:data:`NETS`: [64, 64] is ``small``'s, [256, 256]
``medium``'s and ``full``'s), each trained three ways:

- ``ours``: ``thesis_lib.agents.sb3_runs.train`` (its checkpoints, replay-buffer parts,
  Monitor CSV and TensorBoard log included, as a notebook trains it);
- ``plain``: SB3's class itself, ``SAC("MlpPolicy", env, ...).learn(n)``;
- ``sbx``: ``sbx.SAC("MlpPolicy", env, ...)`` with the same hyper-parameters (SB3 has one
  learning rate for actor and critics; sbx is given it for both). sbx lives in its own
  virtual environment (``--sbx-python``, default ``$SBX_PYTHON``); where it cannot be
  imported its rows say ``skipped`` and why, and the other two are still measured.

Each measurement is a fresh subprocess with one thread (torch, OpenMP and XLA); the three
alternate round by round, the one that goes first rotating. The clock is the env's: it
starts when the env is asked for the first step past the warm-up (off-policy: the random
``learning_starts`` steps and :data:`JIT_STEPS` more, in which sbx compiles its update;
PPO: one rollout and its update) and stops when training returns, so the rates are env
steps, with their updates, per CPU second of the worker (``time.process_time``: on a
shared machine the steadier clock) and per wall second, the median over rounds.

Writes ``data/measured/sb3_backends.csv`` (columns in ``data/measured/README.md``);
``--markdown`` prints the table of ``docs/costs.md`` from it and the share of
``--plan --budget full`` these baselines are. Not a test.
"""

from __future__ import annotations

import argparse
import csv
import datetime
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
from bench_tools import REPO, commit, run_worker
from bench_tools import machine as where

CSV = REPO / "data" / "measured" / "sb3_backends.csv"
ALGOS = ("SAC", "TD3", "DDPG", "PPO")
#: Each network size with the ``ch7_comparison.LUNARLANDER`` budget whose baselines have it.
NETS = {"64x64": "small", "256x256": "full"}
BACKENDS = ("ours", "plain", "sbx")
#: Off-policy steps past ``learning_starts`` left off the clock (sbx compiles its update).
JIT_STEPS = 200
#: One thread everywhere: torch's is set in the worker, these before it starts.
JAX_ONE_THREAD = {"JAX_PLATFORMS": "cpu",
              "XLA_FLAGS": "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"}
COLUMNS = ("algo", "net", "backend", "budget", "status", "rounds", "warmup_steps", "steps",
           "steps_per_cpu_s", "steps_per_wall_s", "ratio_to_ours", "wall_ratio_to_ours",
           "versions", "commit", "machine", "cpu", "cores", "measured")
#: The families of ``--plan`` that these backends could train: the SB3 model-free ones.
BASELINE_MODELS = tuple(a.lower() for a in ALGOS)


# -- the worker (a subprocess: the project's venv for ours and plain, sbx's for sbx) --------
class Clock(gym.Wrapper):
    """Counts env steps; notes CPU and wall time when step ``warmup + 1`` is asked for."""

    def __init__(self, env: gym.Env, warmup: int):
        super().__init__(env)
        self.warmup, self.count, self.start = warmup, 0, None

    def step(self, action: Any) -> Any:
        if self.count == self.warmup:
            self.start = (time.process_time(), time.perf_counter())
        self.count += 1
        return self.env.step(action)


def _versions(backend: str) -> str:
    import gymnasium
    import stable_baselines3
    import torch

    out = [f"sb3 {stable_baselines3.__version__}", f"torch {torch.__version__}",
           f"gymnasium {gymnasium.__version__}"]
    if backend == "sbx":
        import flax
        import jax
        import sbx

        out = [f"sbx {sbx.__version__}", f"jax {jax.__version__}", f"flax {flax.__version__}",
               *out]
    return "; ".join(out)


def worker(spec: Mapping[str, Any]) -> dict[str, Any]:
    """Train ``spec``'s algorithm on ``spec``'s backend; the clocked steps and seconds."""
    import numpy as np
    import torch

    torch.set_num_threads(1)
    algo, kwargs, total = spec["algo"], dict(spec["kwargs"]), spec["total_steps"]
    clocks: list[Clock] = []

    def make_env() -> gym.Env:
        clocks.append(Clock(gym.make(spec["env_id"], **spec["env_kwargs"]), spec["warmup"]))
        return clocks[-1]

    if std := kwargs.pop("action_noise_std", None):  # as ch7_comparison.train_baseline
        from stable_baselines3.common.noise import NormalActionNoise

        n = make_env().action_space.shape[0]
        kwargs["action_noise"] = NormalActionNoise(np.zeros(n), np.full(n, float(std)))
    backend = spec["backend"]
    if backend == "ours":
        from thesis_lib.agents import sb3_runs

        with tempfile.TemporaryDirectory() as folder:
            sb3_runs.train(algo, make_env, total, spec["seed"], Path(folder) / "m.zip",
                           device="cpu", **kwargs)
            end = (time.process_time(), time.perf_counter())
    else:
        if backend == "sbx":
            import sbx as lib

            if "learning_rate" in kwargs and algo != "PPO":  # SB3: one rate for both
                kwargs["qf_learning_rate"] = kwargs["learning_rate"]
        else:
            import stable_baselines3 as lib

            kwargs["device"] = "cpu"
        model = getattr(lib, algo)("MlpPolicy", make_env(), seed=spec["seed"], **kwargs)
        model.learn(total)
        end = (time.process_time(), time.perf_counter())
    clock = max(clocks, key=lambda c: c.count)
    if clock.start is None:
        raise RuntimeError(f"{algo} on {backend} stopped inside its warm-up")
    return {"steps": clock.count - clock.warmup, "cpu_s": end[0] - clock.start[0],
            "wall_s": end[1] - clock.start[1], "versions": _versions(backend)}


# -- orchestration (the project's venv) ------------------------------------------------------
def settings(algo: str, net: str) -> dict[str, Any]:
    """The worker spec's settings of ``algo`` at ``net``: env, SB3 keyword arguments (the
    comparison's, ``action_noise_std`` still a number), warm-up and total steps but the
    measured ones."""
    from thesis_lib.experiments import ch7_comparison as c

    budget = NETS[net]
    kwargs = c.baseline_kwargs(algo.lower(), c.LUNARLANDER[budget])
    kwargs["policy_kwargs"] = {"net_arch": [int(n) for n in net.split("x")]}
    env = c.ENVIRONMENTS["lunarlander"]
    return {"algo": algo, "net": net, "budget": budget, "env_id": env.env_id,
            "env_kwargs": dict(env.env_kwargs), "kwargs": kwargs}


def plan_steps(algo: str, kwargs: Mapping[str, Any], steps: int) -> tuple[int, int]:
    """(warm-up, total) env steps: off-policy the random steps and :data:`JIT_STEPS`;
    PPO one rollout, and whole rollouts measured (at least ``steps``)."""
    if algo == "PPO":
        n = int(kwargs.get("n_steps", 2048))
        return n, n + n * math.ceil(steps / n)
    warmup = int(kwargs.get("learning_starts", 100)) + JIT_STEPS
    return warmup, warmup + steps


def spec(algo: str, net: str, backend: str, steps: int, seed: int) -> dict[str, Any]:
    """One measurement: :func:`settings`, the backend, the steps; off-policy, every backend
    gets ours' replay buffer (SB3's size capped at the run's steps, see ``sb3_runs``)."""
    out = {**settings(algo, net), "backend": backend, "seed": seed}
    warmup, total = plan_steps(algo, out["kwargs"], steps)
    if algo != "PPO":
        out["kwargs"] = {**out["kwargs"], "buffer_size": min(1_000_000, total)}
    return {**out, "warmup": warmup, "total_steps": total}


def probe_sbx(python: str | None) -> tuple[str | None, str | None]:
    """(the sbx version, None) where ``python`` imports sbx, else (None, why not)."""
    if not python:
        return None, "no sbx interpreter given (--sbx-python or $SBX_PYTHON)"
    try:
        out = subprocess.run([python, "-c", "import sbx; print(sbx.__version__)"],
                             capture_output=True, text=True, timeout=300)
    except OSError as e:
        return None, f"{python} cannot run: {e.strerror or e}"
    except subprocess.TimeoutExpired:
        return None, f"{python} took over 300 s to import sbx"
    if out.returncode:
        last = (out.stderr.strip().splitlines() or ["no message"])[-1]
        return None, f"sbx does not import in {python}: {last}"
    return out.stdout.strip(), None


def run_job(job: Mapping[str, Any], python: str) -> dict[str, Any]:
    """:func:`worker` in a fresh subprocess of ``python``, one thread (JAX's too)."""
    return run_worker(__file__, job, python=python, env=JAX_ONE_THREAD)


def rows(results: Mapping[tuple[str, str, str], list[Mapping[str, Any]]],
         skipped: Mapping[str, str], where: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The CSV's rows: per (algo, net, backend) the medians over rounds of ``results``
    (each run: steps, cpu_s, wall_s, versions) and their ratios to ours; a backend in
    ``skipped`` gets one row per (algo, net) with ``status`` ``skipped: <why>``."""
    out = []
    for algo, net in dict.fromkeys((a, n) for a, n, _ in results):
        ours = None
        for backend in BACKENDS:
            base = {"algo": algo, "net": net, "backend": backend, "budget": NETS.get(net),
                    **where}
            runs = results.get((algo, net, backend))
            if backend in skipped and not runs:
                out.append({**base, "status": f"skipped: {skipped[backend]}"})
                continue
            if not runs:
                continue
            rate = statistics.median(r["steps"] / r["cpu_s"] for r in runs)
            wall = statistics.median(r["steps"] / r["wall_s"] for r in runs)
            if backend == "ours":
                ours = (rate, wall)
            out.append({**base, "status": "ok", "rounds": len(runs),
                        "warmup_steps": runs[0].get("warmup"), "steps": runs[0]["steps"],
                        "steps_per_cpu_s": round(rate, 2), "steps_per_wall_s": round(wall, 2),
                        "ratio_to_ours": round(rate / ours[0], 3) if ours else None,
                        "wall_ratio_to_ours": round(wall / ours[1], 3) if ours else None,
                        "versions": runs[0]["versions"]})
    return [{c: r.get(c) for c in COLUMNS} for r in out]


def write_csv(table: Iterable[Mapping[str, Any]], path: Path = CSV,
              keep: bool = False) -> Path:
    """``table`` (rows of :data:`COLUMNS`) as ``path``, None as an empty cell; with
    ``keep``, ``path``'s rows of the (algo, net, backend) that ``table`` lacks stay, first."""
    table = [{c: "" if r.get(c) is None else r[c] for c in COLUMNS} for r in table]
    if keep and path.exists():
        new = {(r["algo"], r["net"], r["backend"]) for r in table}
        table = [r for r in read_csv(path)
                 if (r["algo"], r["net"], r["backend"]) not in new] + table
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(table)
    return path


def read_csv(path: Path = CSV) -> list[dict[str, str]]:
    with Path(path).open(newline="") as f:
        return list(csv.DictReader(f))


def _num(text: str | None, fmt: str) -> str:
    return "—" if text in (None, "") else format(float(text), fmt)


def markdown(table: list[Mapping[str, str]], share: Mapping[str, float] | None = None) -> str:
    """The docs table of a CSV read by :func:`read_csv`: per algo and net, each backend's
    steps per CPU second and its ratio to ours; ``share`` (:func:`baseline_share`) adds
    what these baselines are of ``--plan``."""
    by = {(r["algo"], r["net"], r["backend"]): r for r in table}
    lines = ["| algorithm | networks | ours | plain SB3 | sbx | plain / ours | sbx / ours |",
             "| --- | --- | ---: | ---: | ---: | ---: | ---: |"]
    order = sorted(dict.fromkeys((r["algo"], r["net"]) for r in table),
                   key=lambda p: (ALGOS.index(p[0]), list(NETS).index(p[1])))
    for algo, net in order:
        cell = {b: by.get((algo, net, b), {}) for b in BACKENDS}
        lines.append(f"| {algo} | {net.replace('x', ' × ')} | "
                     + " | ".join(_num(cell[b].get("steps_per_cpu_s"), ",.0f") for b in BACKENDS)
                     + " | " + " | ".join(_num(cell[b].get("ratio_to_ours"), ".2f")
                                          for b in ("plain", "sbx")) + " |")

    def each(column: str) -> str:
        return " / ".join(dict.fromkeys(r[column] for r in table if r.get(column)))

    lines.append("")
    lines.append(f"Env steps per CPU second past the warm-up, median of {each('rounds')} "
                 f"round(s) of {each('steps')} timed steps, one thread each; measured "
                 f"{each('measured')} at commit {each('commit')} on {each('machine')} "
                 f"({each('cpu')}).")
    skips = sorted({r["status"] for r in table if r["status"].startswith("skipped")})
    lines += [f"Not measured: {s}." for s in skips]
    if share:
        best = max((float(r["ratio_to_ours"]) for r in table
                    if r["backend"] == "sbx" and r["ratio_to_ours"]), default=None)
        saved = (f"; at sbx's best ratio here ({best:.2f}) they would save at most "
                 f"{share['baselines'] * (1 - 1 / best):,.1f} CPU-hours" if best and best > 1
                 else "")
        lines.append(f"At `full` SB3's SAC, TD3, DDPG and PPO runs are "
                     f"{share['baselines']:,.1f} of `--plan`'s "
                     f"{share['total']:,.1f} CPU-hours "
                     f"({100 * share['baselines'] / share['total']:.1f} %){saved}.")
    return "\n".join(lines)


def baseline_share(budget: str = "full") -> dict[str, float]:
    """The CPU-hours ``--plan --budget budget`` estimates on an empty store: all, and the SB3
    model-free families' (:data:`BASELINE_MODELS`)."""
    from thesis_lib.batch.costs import estimate
    from thesis_lib.batch.runner import plan

    with tempfile.TemporaryDirectory() as folder:
        table = estimate(plan(budget, Path(folder)).runs, budget).table
    mine = table["family"].str.split("@").str[0].isin(BASELINE_MODELS)
    return {"baselines": float(table.loc[mine, "hours_left"].sum()),
            "total": float(table["hours_left"].sum())}


def machine() -> dict[str, Any]:
    """Where it was measured: HEAD's commit, host, CPU model, cores, the date."""
    return {"commit": commit(paths=("src", "benchmarks")), **where(),
            "measured": datetime.date.today().isoformat()}


def measure(a: argparse.Namespace) -> list[dict[str, Any]]:
    pythons = {"ours": sys.executable, "plain": sys.executable, "sbx": a.sbx_python}
    version, why = probe_sbx(a.sbx_python)
    skipped = {} if version else {"sbx": why}
    backends = [b for b in BACKENDS if b not in skipped]
    results: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for i in range(a.rounds):
        for net in a.nets:
            for algo in a.algos:
                order = backends[i % len(backends):] + backends[:i % len(backends)]
                for backend in order:
                    job = spec(algo, net, backend, a.steps, a.seed)
                    run = {**run_job(job, pythons[backend]), "warmup": job["warmup"]}
                    results.setdefault((algo, net, backend), []).append(run)
                    print(f"round {i + 1} {algo} {net} {backend}: "
                          f"{run['steps'] / run['cpu_s']:.1f} steps/CPU s", flush=True)
    return rows(results, skipped, machine())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=3_000, help="env steps timed per run")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--algos", nargs="+", default=list(ALGOS), choices=ALGOS)
    ap.add_argument("--nets", nargs="+", default=list(NETS), choices=list(NETS))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sbx-python", default=os.environ.get("SBX_PYTHON"),
                    help="a Python whose environment has sbx-rl (default: $SBX_PYTHON)")
    ap.add_argument("--csv", type=Path, default=CSV, help="where to write the rows")
    ap.add_argument("--keep", action="store_true",
                    help="keep --csv's rows of the measurements not asked for this time")
    ap.add_argument("--markdown", action="store_true",
                    help="print docs/costs.md's table from --csv, measuring nothing")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        print(json.dumps(worker(json.loads(a.worker))))
        return
    if a.markdown:
        print(markdown(read_csv(a.csv), baseline_share()))
        return
    print(f"wrote {write_csv(measure(a), a.csv, keep=a.keep)}")


if __name__ == "__main__":
    main()
