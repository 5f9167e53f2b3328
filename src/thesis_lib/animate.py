"""Watch any trained run: one greedy test episode of a finished training run in the store,
written as an animated GIF (the command line over :mod:`thesis_lib.workbook.animation`, which
flies a run; this module finds the runs a budget declares, through the batch runner's plan).

    python -m thesis_lib.animate --budget small --list            # the runs you can watch
    python -m thesis_lib.animate lunarlander-sac_cglstm_adaptive1-2-4-6-8-s0 --budget small
    python -m thesis_lib.animate socnav-dqn_wm-512x128-s0 --budget small --to wm.gif

A run is found among the training runs the budget's notebooks declare (what ``--plan``
lists) and loaded from the store the runner trained it in; one that is not finished is
refused (train it with ``python -m thesis_lib.run``), never trained here. The episode is
its notebook's test episode 0 (reset with that notebook's ``TEST_SEED``; ``--seed`` another),
under the observation noise of the chapter-7 test (``--noise``; 0 elsewhere). Writes the GIF
only. The numbers and the destination are checked before anything is flown: a ``--to``
that is a folder, lies under a file or where nothing can be written is refused (exit 2).
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from collections import Counter
from pathlib import Path

from thesis_lib.foundation.paths import FIGURES_DIR
from thesis_lib.foundation.training_runs import TrainingRun
from thesis_lib.workbook.animation import render


def declared_runs(budget: str, out_root: Path) -> dict[str, TrainingRun]:
    """Every agent the budget's notebooks declare (``--plan``'s runs trained in env steps;
    chapter 6's predictors, trained in epochs, fly nothing), by name; two runs of one name
    (the same model, seed and environment with other settings, e.g. Figs 7.7/7.8's and
    Tables 7.3/7.4's hybrids at ``small``) by their checkpoint's stem."""
    from thesis_lib.batch.runner import plan

    p = plan(budget, out_root)
    runs = [r for r in p.needed_runs(p.tasks + p.cached) if r.unit == "steps"]
    names = Counter(r.name for r in runs)
    return {(r.name if names[r.name] == 1 else r.stem.name): r for r in runs}


#: A reset seed must be one NumPy's seeding takes.
SEED_BOUND = 2**32


def argument_problem(args: argparse.Namespace) -> str | None:
    """What is wrong with the numbers on the command line (the flag named), or None."""
    if args.max_steps is not None and args.max_steps < 1:
        return f"--max-steps must be at least 1 (got {args.max_steps})"
    if args.every < 1:
        return f"--every must be at least 1 (got {args.every})"
    if args.seed is not None and not 0 <= args.seed < SEED_BOUND:
        return f"--seed must be a whole number from 0 to 2**32 - 1 (got {args.seed})"
    if args.noise is not None and not (math.isfinite(args.noise) and args.noise >= 0):
        return f"--noise must be a finite σ of at least 0 (got {args.noise})"
    return None


def destination_problem(to: Path) -> str | None:
    """Why the GIF cannot be written at ``to`` (``--to`` named), or None: it is a folder or
    no plain file, it lies under a file, or its folder (the nearest that exists) cannot be
    written in. Tried with a temporary file there, so a read-only file system, missing
    permission and a full disk all show; nothing is left behind."""
    if to.is_dir():
        return f"--to {to} is a folder; name the GIF to write, e.g. {to / 'episode.gif'}"
    if to.exists() and not to.is_file():
        return f"--to {to} is not a plain file"
    where = to.parent
    while not where.exists() and where != where.parent:
        where = where.parent
    if not where.is_dir():
        return f"--to {to} lies under a file ({where})"
    try:
        with tempfile.TemporaryFile(dir=where):
            pass
    except OSError as e:
        return f"--to {to}: cannot write in {where} ({e.strerror or e})"
    return None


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
    to = Path(args.to or f"{args.run}.gif")
    if problem := argument_problem(args) or (None if args.list or not args.run
                                             else destination_problem(to)):
        print(f"error: {problem}", file=sys.stderr)
        return 2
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
        path, summary = render(runs[args.run], to,
                               seed=args.seed, noise=args.noise, every=args.every,
                               max_steps=args.max_steps)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"{summary}\nwrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
