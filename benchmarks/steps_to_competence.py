"""How many env steps the chapter-7 SB3 baselines need before they have learned a task:
plain SAC on LunarLander (continuous), the measurement chapter 7's ``medium`` budget is
sized by, and SAC and PPO (TD3, DDPG) on LiteSocNavGym, which sizes ``medium`` of Tables
7.5/7.6.

    .venv/bin/python benchmarks/steps_to_competence.py --jobs 2
    .venv/bin/python benchmarks/steps_to_competence.py --configs zoo --max-steps 60000 --every 20000
    .venv/bin/python benchmarks/steps_to_competence.py --env litesocnav --algos sac ppo \
        --seeds 0 --jobs 2

A configuration (``--configs``) is one of

- ``thesis`` and ``zoo`` (LunarLander, SAC only): SB3's SAC with networks [256, 256] (the
  thesis' hidden size), differing only where thesis and rl-zoo differ: ``thesis`` has
  batch 64 (§7.4.3), the rest as rl-zoo's; ``zoo`` is rl-baselines3-zoo's
  LunarLanderContinuous SAC (batch 256, learning rate 7.3e-4, τ 0.01, γ 0.99, learning
  starts 10k, buffer 1M) with the thesis' networks;
- a budget (``medium``, the default in LiteSocNavGym; ``smoke``, ``small``, ``full``): the
  chapter-7 comparison's ``LUNARLANDER[budget]`` hyper-parameters of the algorithm
  (``ch7_comparison.competence.measured_kwargs``), made SB3's arguments as the batch's
  trainer makes them (``ch7_comparison.sb3_arguments``: TD3's and DDPG's action noise),
  the replay buffer capped at ``--max-steps`` as ``agents.sb3_runs.train`` caps it at the
  run's steps (every transition kept either way). The file names it
  ``<budget>-<digest of those settings>`` (``competence.config_label``).

Training runs in pieces up to each test (SB3's ``learn`` carrying on, not reset). Every
``--every`` steps the policy is tested greedily on ``--episodes`` noise-free episodes,
episode ``i`` reset with seed ``TEST_SEED + i`` (``ch5_world_model_agents.TEST_SEED``),
success as :func:`thesis_lib.agents.evaluation.evaluate` counts it in that env
(``competence.SUCCESS_READING``: LunarLander's *landed*, LiteSocNavGym's goal reached).
PPO learns whole rollouts (``n_steps``), so it is tested at the first rollout boundary at
or past each multiple of ``--every``. A run stops once ``--confirm`` tests in a row reach
``--gate`` (or at ``--max-steps``); in LiteSocNavGym the defaults are the chapter-7 gate
(``ch7_comparison.findings.COMPETENCE`` of ``COMPETENCE_EPISODES`` episodes). Each run is
a process of its own with one torch thread; ``train_cpu_s`` is its CPU time spent
training. Each test is written to ``data/measured/steps_to_competence.csv`` as it comes
(one row per test), keeping the rows of other runs, so a killed measurement keeps its
tests.
"""

from __future__ import annotations

import argparse
import datetime
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import pandas as pd
from bench_tools import machine_line

from thesis_lib.experiments.ch7_adaptive_horizon import (
    STEPS_TO_COMPETENCE_COLUMNS,
    STEPS_TO_COMPETENCE_FILE,
    read_steps_to_competence,
)
from thesis_lib.foundation.settings import BUDGETS

OUT = STEPS_TO_COMPETENCE_FILE
COLUMNS = list(STEPS_TO_COMPETENCE_COLUMNS)
ZOO = {"learning_rate": 7.3e-4, "batch_size": 256, "tau": 0.01, "gamma": 0.99,
       "learning_starts": 10_000, "buffer_size": 1_000_000,
       "policy_kwargs": {"net_arch": [256, 256]}}
CONFIGS = {"thesis": {**ZOO, "batch_size": 64}, "zoo": ZOO}
ENVS = ("lunarlander", "litesocnav")
ALGOS = ("sac", "ppo", "td3", "ddpg")
#: Per environment: the configurations measured unless told, and the test's defaults.
#: LiteSocNavGym stops at 500k steps, a tenth of the thesis' 5M: a ``medium`` sized past it
#: would cost its five seeds of six models well over a hundred CPU-hours (SAC at medium
#: trains some 70 env steps per CPU second here, the hybrids several times slower).
DEFAULTS: dict[str, dict[str, Any]] = {
    "lunarlander": {"configs": list(CONFIGS), "max_steps": 200_000, "every": 10_000,
                    "episodes": 10, "gate": 0.9},
    "litesocnav": {"configs": ["medium"], "max_steps": 500_000, "every": 10_000,
                   "episodes": None, "gate": None},  # None: the chapter-7 gate's
}
#: The rows of one run share these.
RUN = ["env", "algo", "config", "seed"]


def save(rows: list[dict], out: Path) -> None:
    """Put ``rows`` (one run: environment, algorithm, configuration and seed) into ``out``,
    replacing that run's old rows and keeping the others' (a file from before the ``env``
    and ``algo`` columns is migrated: ``read_steps_to_competence``); one writer at a time."""
    import fcntl

    from thesis_lib.foundation.outputs import atomic_write

    new = pd.DataFrame(rows, columns=COLUMNS)
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(Path(tempfile.gettempdir()) / f"{out.name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        old = read_steps_to_competence(out)
        redone = pd.Series(True, index=old.index)
        for column in RUN:
            redone &= old[column] == rows[0][column]
        table = pd.concat([old[~redone], new]) if (~redone).any() else new
        table = table.sort_values([*RUN, "step"])
        atomic_write(out, lambda p: table.to_csv(p, index=False))


def check_run(env: str, algo: str, config: str) -> None:
    """A clear error for a run that cannot be measured."""
    if env not in ENVS or algo not in ALGOS:
        raise ValueError(f"unknown env {env!r} or algo {algo!r}: {ENVS}, {ALGOS}")
    if config in CONFIGS and (env, algo) != ("lunarlander", "sac"):
        raise ValueError(f"config {config!r} is LunarLander SAC's; for {env} {algo} name a "
                         f"budget: {', '.join(BUDGETS)}")
    if config not in CONFIGS and config not in BUDGETS:
        raise ValueError(f"unknown config {config!r}: {', '.join([*CONFIGS, *BUDGETS])}")


def build(env: str, algo: str, config: str, seed: int, max_steps: int) -> tuple[Any, str]:
    """The untrained SB3 model of a run, and the ``config`` the file names it by."""
    import inspect

    from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

    from thesis_lib.agents import sb3_runs
    from thesis_lib.experiments.ch7_comparison import ENVIRONMENTS, competence, sb3_arguments

    check_run(env, algo, config)
    environment, cls = ENVIRONMENTS[env], sb3_runs.algorithm(algo.upper())
    if config in CONFIGS:
        kwargs, label = dict(CONFIGS[config]), config
    else:  # the comparison's settings at that budget, as its trainer hands them to SB3
        kwargs = sb3_arguments(environment, competence.measured_kwargs(algo, config))
        label = competence.config_label(algo, config)
    if issubclass(cls, OffPolicyAlgorithm) and "buffer_size" not in kwargs:
        default = inspect.signature(cls).parameters["buffer_size"].default
        kwargs["buffer_size"] = min(default, max_steps)  # as sb3_runs.train: all kept
    model = cls("MlpPolicy", environment.make(), seed=seed, device="cpu", verbose=0, **kwargs)
    return model, label


def measure(config: str, seed: int, max_steps: int, every: int, episodes: int, gate: float,
            confirm: int, out: Path = OUT, env: str = "lunarlander", algo: str = "sac"
            ) -> list[dict]:
    """Train ``algo`` with configuration ``config`` on ``env`` and test it every ``every``
    steps (PPO: at the first rollout boundary at or past each multiple); one row per test."""
    import torch

    from thesis_lib.agents.evaluation import evaluate
    from thesis_lib.experiments.ch5_world_model_agents import TEST_SEED
    from thesis_lib.experiments.ch7_comparison import ENVIRONMENTS, competence

    torch.set_num_threads(1)
    model, label = build(env, algo, config, seed, max_steps)
    rows: list[dict] = []
    cpu = wall = 0.0
    while model.num_timesteps < max_steps:
        target = min(max_steps, (model.num_timesteps // every + 1) * every)
        c0, t0 = time.process_time(), time.perf_counter()
        model.learn(target - model.num_timesteps, reset_num_timesteps=not rows)
        cpu, wall = cpu + time.process_time() - c0, wall + time.perf_counter() - t0
        ep = evaluate(model, ENVIRONMENTS[env].make(), episodes, TEST_SEED)
        rows.append({"env": env, "algo": algo, "config": label, "seed": seed,
                     "step": model.num_timesteps, "success_rate": float(ep["success"].mean()),
                     "success_reading": competence.SUCCESS_READING[env], "episodes": episodes,
                     "mean_return": float(ep["return"].mean()),
                     "train_cpu_s": round(cpu, 1), "train_seconds": round(wall, 1),
                     "machine": machine_line(), "measured": datetime.date.today().isoformat()})
        print(f"{env} {algo} {label} s{seed} step {model.num_timesteps:,}: "
              f"{100 * rows[-1]['success_rate']:.0f} % succeeded, mean return "
              f"{rows[-1]['mean_return']:.1f} ({cpu / 60:.1f} CPU-min training)",
              file=sys.stderr, flush=True)
        save(rows, out)  # each test as it comes: a killed run keeps what it measured
        recent = [r["success_rate"] >= gate for r in rows[-confirm:]]
        if len(recent) == confirm and all(recent):
            break
    return rows


def parse(argv: list[str] | None = None) -> tuple[argparse.Namespace, dict[str, Any]]:
    """The command line, and its settings with each environment's defaults filled in
    (``configs``, ``max_steps``, ``every``, ``episodes``, ``gate``)."""
    from thesis_lib.experiments.ch7_comparison.findings import (
        COMPETENCE,
        COMPETENCE_EPISODES,
    )

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--env", default="lunarlander", choices=ENVS)
    ap.add_argument("--algos", nargs="+", default=["sac"], choices=ALGOS)
    ap.add_argument("--configs", nargs="+", choices=[*CONFIGS, *BUDGETS],
                    help="LunarLander SAC's thesis/zoo, or a budget's comparison settings "
                         "(default: thesis zoo on LunarLander, medium on LiteSocNavGym)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--max-steps", type=int,
                    help="default: 200k LunarLander, 500k LiteSocNavGym")
    ap.add_argument("--every", type=int, help="env steps between tests (default: 10k)")
    ap.add_argument("--episodes", type=int,
                    help=f"default: 10 LunarLander, {COMPETENCE_EPISODES} LiteSocNavGym")
    ap.add_argument("--gate", type=float, help="share of test episodes that succeed "
                    f"(default: 0.9 LunarLander, {COMPETENCE} LiteSocNavGym)")
    ap.add_argument("--confirm", type=int, default=2, help="tests in a row at the gate")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, default=OUT)
    a = ap.parse_args(argv)
    gate = {"episodes": COMPETENCE_EPISODES, "gate": COMPETENCE}
    d = {k: gate[k] if v is None else v for k, v in DEFAULTS[a.env].items()}
    d.update({k: v for k in d if (v := getattr(a, k)) is not None})
    for c in d["configs"]:  # every error before anything trains
        for algo in a.algos:
            check_run(a.env, algo, c)
    return a, d


def main() -> None:
    a, d = parse()
    with ProcessPoolExecutor(a.jobs) as pool:
        futures = [pool.submit(measure, c, s, d["max_steps"], d["every"], d["episodes"],
                               d["gate"], a.confirm, a.out, a.env, algo)
                   for algo in a.algos for c in d["configs"] for s in a.seeds]
        tests = sum(len(f.result()) for f in futures)
    print(f"wrote {tests} test(s) to {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
