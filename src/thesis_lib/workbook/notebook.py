"""What a notebook works through: validated parameters, seeds, outputs and claims.

Every notebook's second code cell is::

    from thesis_lib import workbook
    run = workbook.start("table_7_1", globals())

:func:`start` reads the names the ``parameters`` cell (and papermill's injected cell)
defined, rejects unknown or mistyped ones *before any compute*, and returns a :class:`Run`
whose ``save_*`` methods write into the artefact's output folder atomically.
"""

from __future__ import annotations

import json
import os
import platform
import random
import sys
import time
import types
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from thesis_lib.experiments.artefact import Artefact
from thesis_lib.foundation.outputs import atomic_write, write_json, write_text
from thesis_lib.foundation.params import CORE_NAMES, ParameterError, device_problem
from thesis_lib.foundation.paths import (
    TORCH_THREADS_ENV,
    checkpoint_root,
    output_dir,
    training_store,
)
from thesis_lib.foundation.settings import ExperimentSettings
from thesis_lib.statistics import claims as claims_mod
from thesis_lib.workbook import tables
from thesis_lib.workbook.budgets import preset
from thesis_lib.workbook.registry import REGISTRY

if TYPE_CHECKING:
    from thesis_lib.foundation.training_runs import TrainingRun
    from thesis_lib.workbook.animation import Episode

#: Names IPython puts in a notebook's namespace; they are not parameters.
_IPYTHON_NAMES = frozenset({"In", "Out", "get_ipython", "exit", "quit", "open"})
#: Set by the batch runner: progress bars off (their updates would flood the notebook).
BATCH_ENV = "THESIS_BATCH"
VERSIONED_PACKAGES = ("torch", "numpy", "pandas", "scipy", "gymnasium", "stable-baselines3",
                      "papermill", "matplotlib")


#: Names present when each artefact's run started, per process: when the cell calling
#: :func:`start` runs again in a live kernel, names defined by later cells are not
#: mistaken for parameters.
_FIRST_SEEN: dict[str, frozenset[str]] = {}


def namespace_parameters(namespace: Mapping[str, Any]) -> dict[str, Any]:
    """The user-level names of a notebook namespace: what the parameters cells set."""
    return {
        k: v for k, v in namespace.items()
        if not k.startswith("_") and k not in _IPYTHON_NAMES
        and not isinstance(v, types.ModuleType) and not callable(v)
    }


def seed_everything(seed: int) -> None:
    """Seed Python, NumPy and (when imported) torch, for CPU-deterministic runs."""
    random.seed(seed)
    np.random.seed(seed)
    if "torch" in sys.modules:
        sys.modules["torch"].manual_seed(seed)


def package_versions(names: Iterable[str] = VERSIONED_PACKAGES) -> dict[str, str]:
    out = {"python": platform.python_version()}
    for n in names:
        try:
            out[n] = metadata.version(n)
        except metadata.PackageNotFoundError:
            out[n] = "not installed"
    return out


@dataclass
class Run:
    """One execution of one artefact's notebook."""

    artefact: Artefact
    params: dict[str, Any]
    seeds: list[int]
    preset: ExperimentSettings
    out: Path
    started: float = field(default_factory=time.time)
    #: Why ``seeds`` is what it is, when the notebook said so (:meth:`record_seeds`).
    seeds_note: str = ""
    _device: str | None = None
    _verdicts: list[claims_mod.Verdict] = field(default_factory=list)

    @property
    def budget(self) -> str:
        return self.params["budget"]

    @property
    def device(self) -> str:
        """The torch device, resolved on first use ('auto' → 'cuda' when available)."""
        if self._device is None:
            import torch

            wanted = self.params["device"]
            if wanted == "auto":
                wanted = "cuda" if torch.cuda.is_available() else "cpu"
            elif wanted.startswith("cuda") and not torch.cuda.is_available():
                raise RuntimeError(f"device={wanted!r} but torch sees no CUDA device; "
                                   "use device='cpu' or 'auto'.")
            self._device = wanted
        return self._device

    @property
    def checkpoints(self) -> Path:
        """Where long runs keep checkpoints and finished pieces between executions: beside
        the results, outside the staging folder, so a rerun after a kill resumes."""
        return checkpoint_root(self.budget) / self.artefact.id

    @property
    def training_store(self) -> Path:
        """The store of declared training runs (:mod:`thesis_lib.foundation.training_runs`), shared
        by every notebook and budget (:func:`thesis_lib.foundation.paths.training_store`): the batch
        runner trains them there first."""
        return training_store()

    def shared_checkpoints(self, group: str) -> Path:
        """A checkpoint folder that several notebooks share (same budget), for finished
        pieces more than one of them needs: e.g. the FallingBall models that Tables
        6.4/6.5 and Figures 6.3–6.9 all read. Pieces are keyed by their settings."""
        return self.checkpoints.parent / f"shared-{group}"

    @property
    def headless(self) -> bool:
        return os.environ.get(BATCH_ENV) == "1"

    def progress(self, iterable: Iterable, desc: str = "", total: int | None = None):
        """A progress bar for interactive use; silent under the batch runner."""
        from tqdm.auto import tqdm

        return tqdm(iterable, desc=desc, total=total, disable=self.headless, leave=False)

    def record_seeds(self, used: Iterable[int], why: str) -> None:
        """Declare the seeds this run really draws with, when not all of :attr:`seeds`:
        ``run.json`` (and the runner's manifest and report) then record ``used`` and
        ``why``. ``[]`` says that nothing here is drawn from a run seed (nothing random,
        or randomness with a seed of its own in the settings); ``why`` says which."""
        used = [int(s) for s in used]
        unknown = [s for s in used if s not in self.seeds]
        if unknown:
            raise ValueError(f"{self.artefact.id}: seeds {unknown} are not this run's seeds "
                             f"{self.seeds}; record the run seeds it uses, and a seed of its "
                             "own settings in `why`")
        if not why.strip():
            raise ValueError(f"{self.artefact.id}: say why only seeds {used} are used")
        self.seeds, self.seeds_note = used, why

    # ----- outputs -------------------------------------------------------------------------
    def save_table(self, table: pd.DataFrame, name: str = "table", digits: int = 3) -> str:
        """Write ``<name>.csv`` (full precision) and ``<name>.md``; return the Markdown."""
        atomic_write(self.out / f"{name}.csv", lambda p: table.to_csv(p, index=False))
        md = _markdown(table, digits)
        write_text(self.out / f"{name}.md", md + "\n")
        return md

    def save_figure(self, fig: Any, name: str = "figure") -> Path:
        """Write a matplotlib figure as ``<name>.png`` and, in a notebook, show that file
        inline (so the executed notebook carries the figure whatever matplotlib backend is
        active; the figure is closed then, so it is not shown twice)."""
        path = atomic_write(self.out / f"{name}.png",
                            lambda p: fig.savefig(p, format="png", dpi=120, bbox_inches="tight",
                                                  metadata={"Software": None}))
        _show_inline(path, fig)
        return path

    def save_animation(self, episode: Episode, name: str = "episode") -> Path:
        """Write a recorded episode (:func:`thesis_lib.workbook.animation.record_episode`) as
        ``<name>.gif``."""
        from thesis_lib.workbook import animation  # the agents' stack, only when asked for

        path = atomic_write(self.out / f"{name}.gif", lambda p: animation.write_gif(episode, p))
        _show_gif_inline(path)
        return path

    def watch(self, training_run: TrainingRun, name: str, *, seed: int | None = None,
              noise: float | None = None, max_steps: int | None = None) -> Episode:
        """Fly a finished declared run's agent on its notebook's first test episode (or the
        one reset with ``seed``), under its chapter's test noise unless ``noise`` says other,
        and save it as ``<name>.gif`` (:func:`thesis_lib.workbook.animation.fly`;
        ``python -m thesis_lib.animate`` renders any run from the command line). Returns the
        episode; in a notebook the GIF is shown inline."""
        from thesis_lib.workbook import animation  # the agents' stack, only when asked for

        episode, _ = animation.fly(training_run, seed=seed, noise=noise, max_steps=max_steps)
        self.save_animation(episode, name)
        return episode

    def check_claims(self, claims: Iterable[claims_mod.Claim]) -> str:
        """Decide the thesis' claims on our results; write ``claims.json``; return Markdown."""
        self._verdicts = claims_mod.evaluate(claims, self.budget)
        write_json(self.out / "claims.json", [v.as_dict() for v in self._verdicts])
        return claims_mod.to_markdown(self._verdicts)

    def finish(self) -> None:
        """Record what ran (parameters, seeds, device, versions, time) in ``run.json``: the
        seeds it drew with (all of :attr:`seeds` unless :meth:`record_seeds` said fewer).
        Prints one summary line and returns None, so a notebook's last cell shows that line,
        not the whole record (``run.json`` has it)."""
        info = {
            "artefact": self.artefact.id,
            "params": self.params,
            "seeds": self.seeds,
            **({"seeds_note": self.seeds_note} if self.seeds_note else {}),
            "budget": self.budget,
            "device": self._device or f"{self.params['device']} (no tensors placed)",
            "versions": package_versions(),
            "seconds": round(time.time() - self.started, 3),
            "claims": _counts(self._verdicts),
        }
        write_json(self.out / "run.json", info)
        print(_summary(info))


def _summary(info: Mapping[str, Any]) -> str:
    """``run.json`` in one line: artefact, budget, seeds, time and claim counts."""
    seeds = ",".join(map(str, info["seeds"])) or "none"
    claims = ", ".join(f"{n} {k}" for k, n in info["claims"].items()) or "no claims"
    return (f"{info['artefact']} finished at budget {info['budget']} in {info['seconds']:.1f} s "
            f"(seeds {seeds}; {claims}); recorded in run.json")


def _counts(verdicts: list[claims_mod.Verdict]) -> dict[str, int]:
    """Findings per verdict, and the consistency checks apart ("setup checks")."""
    out: dict[str, int] = {}
    for v in verdicts:
        key = v.verdict if v.kind == claims_mod.FINDING else f"setup check {v.verdict}"
        out[key] = out.get(key, 0) + 1
    return out


def _in_kernel() -> bool:
    """Whether this code runs in a Jupyter kernel (not a script, not the tests)."""
    try:
        from IPython import get_ipython
    except ImportError:
        return False
    shell = get_ipython()
    return shell is not None and hasattr(shell, "kernel")


def _show_inline(png: Path, fig: Any) -> None:
    """Display ``png`` in the running notebook, if any, and close ``fig``. Outside a kernel
    (a script, the tests) nothing is shown and the figure stays open."""
    if not _in_kernel():
        return
    import matplotlib.pyplot as plt
    from IPython.display import Image, display

    display(Image(data=png.read_bytes(), format="png"))
    plt.close(fig)


def _show_gif_inline(gif: Path) -> None:
    """Show an animated GIF in the running notebook, if any, as an HTML image with the GIF
    inlined (nbconvert renders HTML outputs, not ``image/gif`` ones)."""
    if not _in_kernel():
        return
    import base64

    from IPython.display import HTML, display

    data = base64.b64encode(gif.read_bytes()).decode("ascii")
    display(HTML(f'<img src="data:image/gif;base64,{data}" alt="{gif.name}">'))


def _markdown(table: pd.DataFrame, digits: int) -> str:
    if {"thesis", "ours", "budget"} <= set(table.columns):
        return tables.to_markdown(table, digits)
    return tables.plain_markdown(table, digits)


def start(artefact_id: str, namespace: Mapping[str, Any]) -> Run:
    """Validate a notebook's parameters and set up its run (threads, seeds, output folder)."""
    artefact = REGISTRY.get(artefact_id)
    names = namespace_parameters(namespace)
    if artefact_id in _FIRST_SEEN:  # a re-run in the same kernel
        declared = {p.name for p in artefact.params} | set(CORE_NAMES)
        names = {k: v for k, v in names.items() if k in _FIRST_SEEN[artefact_id] | declared}
    params = artefact.validate(names)
    if problem := device_problem(params["device"]):
        raise ParameterError(f"invalid parameters for {artefact.id}:\n  - `device`: {problem}")
    _FIRST_SEEN[artefact_id] = frozenset(names)
    p = preset(artefact.id, params["budget"])
    seeds = params["seeds"] if params["seeds"] is not None else list(range(p.seeds))
    threads = os.environ.get(TORCH_THREADS_ENV)
    if threads:
        import torch

        torch.set_num_threads(int(threads))
    run = Run(artefact, params, list(seeds), p, output_dir(artefact.id, params["budget"]))
    run.out.mkdir(parents=True, exist_ok=True)
    print(f"{artefact.id}: {artefact.title} (thesis {artefact.section})")
    print(f"budget={run.budget} seeds={run.seeds} " + json.dumps(
        {k: v for k, v in params.items() if k not in ("budget", "seeds")}))
    return run
