"""Watch any trained run: one greedy test episode of a finished training run in the store,
written as an animated GIF (:mod:`thesis_lib.workbook.animation`).

    python -m thesis_lib.animate --budget small --list            # the runs you can watch
    python -m thesis_lib.animate lunarlander-sac_cglstm_adaptive1-2-4-6-8-s0 --budget small
    python -m thesis_lib.animate socnav-dqn_wm-512x128-s0 --budget small --to wm.gif

A run is found among the training runs the budget's notebooks declare (what ``--plan``
lists) and loaded from the store the runner trained it in; one that is not finished is
refused (train it with ``python -m thesis_lib.run``), never trained here. The episode is
its notebook's test episode 0 (reset with that notebook's ``TEST_SEED``; ``--seed`` another),
under the observation noise of the chapter-7 test (``--noise``; 0 elsewhere). Writes the GIF
only.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym

from thesis_lib.foundation.paths import FIGURES_DIR
from thesis_lib.foundation.training_runs import TrainingRun

if TYPE_CHECKING:
    from thesis_lib.workbook.animation import Episode

#: The seed the chapter-7 notebooks reset their first test episode with (their
#: ``TEST_SEED``; a test holds the two to the notebooks).
TEST_SEED = 10_000
#: The same for the §2.5.1 notebook (chapter 5's is ``ch5_world_model_agents.TEST_SEED``).
SAC_FRAMES_TEST_SEED = 100_000


@dataclass(frozen=True)
class Watchable:
    """What a finished run needs to be flown: its agent, an env maker taking the noise σ and
    the episode's reset seed (a hybrid's look-ahead draws its candidates from a generator
    seeded by the env's seed, as the tables' test does), the noise its chapter tests under
    and the seed of its notebook's first test episode (the Figs 7.5/7.6 behaviour SAC has
    no test of its own: the chapter-7 seed)."""

    agent: Any
    make_env: Callable[[float, int], gym.Env]
    test_noise: float = 0.0
    test_seed: int = TEST_SEED


def _noisy(env: gym.Env, noise_std: float) -> gym.Env:
    from thesis_lib.agents.evaluation import ObservationNoise

    return ObservationNoise(env, noise_std) if noise_std else env


def _test_noise(env_id: str) -> float:
    """The observation noise chapter 7 tests ``env_id`` under (0 for an env it does not test)."""
    from thesis_lib.experiments.ch7_comparison import ENVIRONMENTS

    return next((e.test_noise for e in ENVIRONMENTS.values() if e.env_id == env_id), 0.0)


def watchable(run: TrainingRun) -> Watchable:
    """The agent and env of a finished ``run``, for each kind of run the notebooks declare.
    The agent is loaded from its checkpoint (``run.train`` loads a finished run); the env is
    the one it trained in, rendering ``rgb_array``. A kind without a renderer: ValueError."""
    fn, kw = kind(run), dict(run.kwargs)
    rgb = {"render_mode": "rgb_array"}
    if fn == "thesis_lib.experiments.ch7_comparison.train_baseline":
        environment = kw["environment"]
        return Watchable(run.train(), lambda s, _: _noisy(environment.make(**rgb), s),
                         environment.test_noise)
    if fn == "thesis_lib.agents.adaptive_sac.train_adaptive_sac":
        import dataclasses

        trained = run.train()
        flown = dataclasses.replace(trained, env_kwargs={**trained.env_kwargs, **rgb})
        return Watchable(flown.model, lambda s, seed: flown.test_env(s, seed=seed),
                         _test_noise(kw["env_id"]))
    if fn == "thesis_lib.experiments.ch7_dreamer_cell.train":
        from thesis_lib.experiments.ch7_dreamer_cell import make_env

        return Watchable(run.train(), lambda s, _: _noisy(
            make_env(kw["env_id"], {**kw["env_kwargs"], **rgb}), s), _test_noise(kw["env_id"]))
    if fn == "thesis_lib.experiments.ch7_window_study.train_behaviour":
        return Watchable(run.train(), lambda s, _: _noisy(
            gym.make("LunarLander-v3", continuous=True, **rgb), s))
    if fn == "thesis_lib.experiments.ch2_sac_frames.train":
        from thesis_lib.envs.socnav import SocNavEnv
        from thesis_lib.experiments.ch2_sac_frames import FRAMES

        cfg = FRAMES[kw["frame"]]
        return Watchable(run.train(), lambda s, _: _noisy(SocNavEnv(cfg, **rgb), s),
                         test_seed=SAC_FRAMES_TEST_SEED)
    if fn == "thesis_lib.experiments.ch5_world_model_agents.train_declared":
        from thesis_lib.envs.socnav import SOCNAV_V1, SocNavEnv
        from thesis_lib.experiments import ch5_world_model_agents as W

        agent = run.train()
        wm = None
        if kw["world_model_settings"] is not None:
            wm = W.world_model({"world_model": kw["world_model_settings"]},
                               checkpoint_dir=W.world_model_dir(kw["store"]))
        return Watchable(agent, lambda s, _: _noisy(W.PredictiveObservation(
            SocNavEnv(SOCNAV_V1, **rgb), kw["builder"], wm), s), test_seed=W.TEST_SEED)
    raise ValueError(f"{run.name}: no renderer for runs trained by {fn}")


def kind(run: TrainingRun) -> str:
    """What trains ``run``: its function's dotted name."""
    return f"{run.fn.__module__}.{run.fn.__qualname__}"


def declared_runs(budget: str, out_root: Path) -> dict[str, TrainingRun]:
    """Every training run the budget's notebooks declare (``--plan``'s runs), by name; two
    runs of one name (the same model, seed and environment with other settings, e.g. Figs
    7.7/7.8's and Tables 7.3/7.4's hybrids at ``small``) by their checkpoint's stem."""
    from thesis_lib.batch.runner import plan

    p = plan(budget, out_root)
    runs = p.needed_runs(p.tasks + p.cached)
    names = Counter(r.name for r in runs)
    return {(r.name if names[r.name] == 1 else r.stem.name): r for r in runs}


def fly(run: TrainingRun, *, seed: int | None = None, noise: float | None = None,
        every: int = 2, max_steps: int | None = None) -> tuple[Episode, str]:
    """Fly ``run``'s agent greedily on one rendered test episode: reset with ``seed``
    (default: its notebook's first test episode's), under observation noise ``noise``
    (default: its chapter's test noise). Returns the episode and a line naming what was
    flown. A run not finished with today's sources: ValueError, and nothing is trained."""
    from thesis_lib.workbook.animation import record_episode

    status = run.status()
    if status.state != "done":
        raise ValueError(f"{run.name} is {status.state}, not finished with today's code: "
                         "train it first (python -m thesis_lib.run for its notebook)")
    w = watchable(run)
    sigma = w.test_noise if noise is None else float(noise)
    seed = w.test_seed if seed is None else int(seed)
    episode = record_episode(w.agent, w.make_env(sigma, seed), seed=seed, every=every,
                             max_steps=max_steps)
    return episode, f"{run.name}, test seed {seed}, noise σ {sigma:g}"


def render(run: TrainingRun, to: Path, **how: Any) -> tuple[Path, str]:
    """:func:`fly` ``run`` (``how``: its keyword arguments) and write the episode as a GIF at
    ``to``; returns the path and a summary of the episode."""
    from thesis_lib.foundation.outputs import atomic_write
    from thesis_lib.workbook.animation import write_gif

    episode, flown = fly(run, **how)
    to.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(to, lambda p: write_gif(episode, p))
    return to, f"{flown}: {episode.summary()}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m thesis_lib.animate",
                                 description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", nargs="?", help="the run's name, as --list or --plan prints it")
    ap.add_argument("--budget", default="smoke", help="the budget it was trained at")
    ap.add_argument("--out", default=str(FIGURES_DIR),
                    help="the batch's output folder (its store holds the run)")
    ap.add_argument("--list", action="store_true", help="the runs of the budget and their state")
    ap.add_argument("--to", help="where to write the GIF (default: ./<run>.gif)")
    ap.add_argument("--seed", type=int,
                    help="the test episode's reset seed (default: its notebook's first)")
    ap.add_argument("--noise", type=float, help="observation noise σ (default: the chapter's)")
    ap.add_argument("--every", type=int, default=2, help="keep every n-th frame")
    ap.add_argument("--max-steps", type=int, help="stop the episode after this many steps")
    args = ap.parse_args(argv)
    from thesis_lib.foundation.params import ParameterError

    try:
        runs = declared_runs(args.budget, Path(args.out))
    except (ParameterError, RuntimeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if args.list:
        for name, r in sorted(runs.items()):
            print(f"{name:<62} {r.status().state}")
        return 0
    if not args.run:
        print("error: name a run to watch (--list names the runs of the budget)",
              file=sys.stderr)
        return 2
    if args.run not in runs:
        near = sorted(n for n in runs if args.run in n or n in args.run)[:5]
        print(f"error: no run {args.run!r} at budget {args.budget!r}"
              + (f"; did you mean {', '.join(near)}?" if near else "")
              + " (--list names them)", file=sys.stderr)
        return 2
    try:
        path, summary = render(runs[args.run], Path(args.to or f"{args.run}.gif"),
                               seed=args.seed, noise=args.noise, every=args.every,
                               max_steps=args.max_steps)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"{summary}\nwrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
