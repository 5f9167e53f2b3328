"""Regenerate the workbook's tables and figures: ``python -m thesis_lib.run``.

Examples::

    python -m thesis_lib.run                          # every notebook, smoke budget
    python -m thesis_lib.run --budget small --seeds 0,1,2
    python -m thesis_lib.run --only table_7_1 fig_3_2 --force
    python -m thesis_lib.run --only fig_3_2 -p learning_rates=[0.1,0.5]
    python -m thesis_lib.run --scheduler tcp://10.0.0.5:8786   # a Dask cluster
    python -m thesis_lib.run --plan --budget full       # the training runs and CPU-hours left
    python -m thesis_lib.run --list
    python -m thesis_lib.run --describe table_6_8 --budget full   # parameters and settings
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

import yaml

from thesis_lib.foundation import locking
from thesis_lib.foundation.paths import FIGURES_DIR

# The workbook is imported inside the functions: it locks files, so on a platform without
# fcntl (Windows) importing it raises, and main() refuses that in one line instead.


def _seeds(text: str) -> list[int]:
    try:
        return [int(s) for s in text.replace(" ", "").split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--seeds takes comma-separated integers such as 0,1,2, not {text!r}") from None


class _Loader(yaml.SafeLoader):
    """YAML as a user writes a value on the command line: ``1e-3`` is a float at any depth
    (YAML 1.1 wants ``1.0e-3``), and anchors and aliases are refused (``&a`` ... ``*a`` can
    make a few bytes stand for a value of any size)."""


_FLOAT = re.compile(r"^[-+]?(\.[0-9]+|[0-9][0-9_]*(\.[0-9_]*)?)([eE][-+]?[0-9]+)?$"
                    r"|^[-+]?\.(inf|Inf|INF)$|^\.(nan|NaN|NAN)$")
_Loader.yaml_implicit_resolvers = {k: list(v) for k, v in
                                   yaml.SafeLoader.yaml_implicit_resolvers.items()}
for first in "-+.0123456789":
    _Loader.yaml_implicit_resolvers.setdefault(first, []).append(
        ("tag:yaml.org,2002:float", _FLOAT))


def yaml_value(text: str) -> object:
    """``text`` read as one YAML value by :class:`_Loader`; ValueError says what is wrong."""
    try:
        for event in yaml.parse(text, Loader=_Loader):
            if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None):
                raise ValueError("YAML anchors and aliases (&name, *name) are not accepted")
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as e:
        raise ValueError(str(e).splitlines()[0]) from None


def _param(text: str) -> tuple[str, object]:
    from thesis_lib.foundation.params import shown

    name, sep, value = text.partition("=")
    if not sep or not name.strip().isidentifier():
        raise argparse.ArgumentTypeError(
            f"-p takes NAME=VALUE, NAME a parameter's name and VALUE in YAML, not {shown(text)}")
    try:
        return name.strip(), yaml_value(value)
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"-p {name.strip()}: cannot read {shown(value)} as "
                                         f"a YAML value: {e}") from None


def _positive_seconds(text: str) -> float:
    from thesis_lib.foundation.params import shown

    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, not "
                                         f"{shown(text)}")
    return value


def parser() -> argparse.ArgumentParser:
    from thesis_lib.foundation.params import BUDGETS

    ap = argparse.ArgumentParser(prog="python -m thesis_lib.run", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--budget", default="smoke", choices=BUDGETS)
    ap.add_argument("--seeds", type=_seeds, help="e.g. 0,1,2 (default: the budget's seeds)")
    ap.add_argument("--device", help="auto | cpu | cuda | cuda:N (default: auto)")
    ap.add_argument("--only", nargs="+", metavar="ID", help="artefact ids (see --list)")
    ap.add_argument("-p", "--param", type=_param, action="append", default=[],
                    metavar="NAME=VALUE", help="a notebook parameter (YAML value)")
    ap.add_argument("--jobs", type=int, default=0, help="parallel notebooks (default: cores)")
    ap.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                    help="send the notebooks to this Dask scheduler instead of local processes")
    ap.add_argument("--connect-timeout", type=_positive_seconds, default=30.0,
                    metavar="SECONDS", help="seconds to reach --scheduler, and again for its "
                                            "first worker (default: 30)")
    ap.add_argument("--force", action="store_true", help="rerun even when cached")
    ap.add_argument("--out", default=str(FIGURES_DIR), help="output root (default: figures/)")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    ap.add_argument("--plan", action="store_true",
                    help="print the training runs the batch would train, which are done, and "
                         "the CPU-hours left; train nothing")
    ap.add_argument("--heartbeat", type=_positive_seconds, default=60.0, metavar="SECONDS",
                    help="seconds between heartbeat lines while training (default: 60)")
    ap.add_argument("--list", action="store_true", help="list the registered artefacts")
    ap.add_argument("--markdown", action="store_true",
                    help="with --list or --plan: the Markdown table docs/ shows")
    ap.add_argument("--describe", metavar="ID",
                    help="print an artefact's parameters and its settings at --budget")
    return ap


def settings_name(a) -> str:
    """Where artefact ``a``'s settings table is defined: ``module.NAME`` in its study (or
    among the tabulations' and the shared declarations)."""
    import importlib

    for module in (f"thesis_lib.experiments.{a.experiment or 'tabulations'}",
                   "thesis_lib.experiments.artefact"):
        found = importlib.import_module(module)
        name = next((k for k, v in vars(found).items() if v is a.settings), None)
        if name is not None:
            return f"{module}.{name}"
    return "(a table of no module)"


def describe(artefact_id: str, budget: str) -> str:
    """An artefact's notebook parameters (type, default, allowed values) and its settings at
    ``budget`` (each field's type, value and doc), as plain text."""
    from thesis_lib.foundation.params import CORE
    from thesis_lib.workbook.budgets import preset
    from thesis_lib.workbook.registry import REGISTRY

    a = REGISTRY.get(artefact_id)
    lines = [f"{a.id}: {a.title} (thesis {a.section})", f"notebook: notebooks/{a.notebook}",
             f"settings: {settings_name(a)}",
             f"budgets: {', '.join(a.budgets)}", "", "parameters (-p NAME=VALUE):"]
    for p in (*CORE, *a.params):
        allowed = f"; one of {', '.join(p.choices)}" if p.choices else ""
        lines.append(f"  {p.name:<16} {p.kind:<10} default {p.default!r}{allowed}")
        lines.append(f"  {'':<16} {p.help}")
    settings = preset(a.id, budget)
    lines += ["", f"settings at budget {budget!r} ({type(settings).__name__}, "
                  f"run.preset in the notebook):"]
    for row in type(settings).describe(settings):
        lines.append(f"  {row['name']:<24} {row['type']:<22} {row['value']}")
        lines.append(f"  {'':<24} {row['doc']}")
    return "\n".join(lines)


def _print_plan(p, jobs: int, markdown: bool = False) -> int:
    """``--plan``: every declared run of the selected notebooks and the CPU-hours left."""
    import os

    from thesis_lib.batch.costs import estimate

    est = estimate(p.runs, p.budget)
    if markdown:
        print(est.markdown())
        return 0
    print(f"budget {p.budget}: {len(p.tasks)} notebook(s); store {p.store}")
    print("\n".join(est.lines(jobs or os.cpu_count() or 1)))
    return 0


def main(argv: list[str] | None = None) -> int:
    if problem := locking.problem():
        print(f"error: {problem}", file=sys.stderr)
        return 2
    from thesis_lib.foundation.params import ParameterError
    from thesis_lib.workbook.registry import REGISTRY

    args = parser().parse_args(argv)
    if args.list and args.markdown:
        from thesis_lib.workbook.registry import markdown_index

        print(markdown_index())
        return 0
    if args.describe:
        try:
            print(describe(args.describe, args.budget))
        except ParameterError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        return 0
    if args.list:
        for a in REGISTRY:
            print(f"{a.id:<15} {a.section:<13} {a.experiment or '-':<23} {a.title}")
        return 0
    if args.jobs < 0:
        print("error: --jobs must be 0 (= number of cores) or positive", file=sys.stderr)
        return 2
    from thesis_lib.batch.runner import plan, run

    only = [i for item in (args.only or []) for i in item.replace(",", " ").split()]
    if args.only is not None and not only:
        print("error: --only needs at least one artefact id (see --list); leave it out to "
              "run every notebook", file=sys.stderr)
        return 2
    try:
        if args.plan:
            return _print_plan(plan(args.budget, Path(args.out), only=only or None,
                                    seeds=args.seeds, device=args.device,
                                    extra=dict(args.param), force=True,
                                    device_here=not args.scheduler), args.jobs, args.markdown)
        return run(args.budget, args.out, only=only or None, seeds=args.seeds,
                   device=args.device, extra=dict(args.param), force=args.force,
                   jobs=args.jobs, scheduler=args.scheduler, quiet=args.quiet,
                   heartbeat_s=args.heartbeat, connect_timeout=args.connect_timeout)
    except (ParameterError, RuntimeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
