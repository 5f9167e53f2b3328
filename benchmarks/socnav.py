"""Steps per second of the social-navigation engine, per human model and crowd size.

    .venv/bin/python benchmarks/socnav.py [--steps 5000] [--humans 1 4 10 20] [--json out.json]

Targets (issue 5): at least 5,000 steps/s with 4 linear or SFM humans and 2,000 with ORCA,
one env, on one core (the original SocNavGym ran ~50 steps/s on these machines). The robot
drives in a slow circle so episodes last; the map is LiteSocNavGym's (dt 0.1 s). Not a
test: run it on a quiet machine.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np
import pandas as pd

from thesis_lib.envs.socnav import LITE, SocNavEnv


def steps_per_second(model: str, n_humans: int, steps: int) -> float:
    cfg = replace(LITE, n_humans=(n_humans, n_humans), max_humans=n_humans, human_model=model,
                  spawn_half=3.5 if n_humans <= 10 else 3.9, max_steps=steps + 1)
    env = SocNavEnv(cfg)
    env.reset(seed=0)
    action = np.array([-0.6, 0.4], np.float32)
    t0, n = time.perf_counter(), 0
    while n < steps:
        _, _, terminated, truncated, _ = env.step(action)
        n += 1
        if terminated or truncated:
            env.reset()
    return n / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--humans", type=int, nargs="+", default=[1, 4, 10, 20])
    ap.add_argument("--models", nargs="+", default=["linear", "sfm", "orca", "random"])
    ap.add_argument("--json")
    a = ap.parse_args()
    rows = [{"model": m, "humans": n, "steps_per_s": steps_per_second(m, n, a.steps)}
            for m in a.models for n in a.humans]
    df = pd.DataFrame(rows)
    df["us_per_step"] = 1e6 / df["steps_per_s"]
    print(df.pivot(index="model", columns="humans", values="steps_per_s").round(0).to_string())
    if a.json:
        df.to_json(a.json, orient="records", indent=2)


if __name__ == "__main__":
    main()
