"""Where things live. Every path is absolute and independent of the current directory,
so a notebook opened from ``notebooks/`` finds the same files as the batch runner."""

from __future__ import annotations

import os
from pathlib import Path

#: The checkout this package lives in (``<repo>/src/thesis_lib``). In a non-editable install
#: (site-packages) it is no repository: :func:`not_a_checkout` says so.
REPO_ROOT = Path(__file__).resolve().parents[3]
#: The package's own sources, wherever it is installed (what cache keys hash).
SRC_DIR = Path(__file__).resolve().parents[1]
NOTEBOOKS_DIR = REPO_ROOT / "notebooks"
DATA_DIR = REPO_ROOT / "data"
THESIS_DATA_DIR = DATA_DIR / "thesis"
FIGURES_DIR = REPO_ROOT / "figures"
# The thesis text sits beside the checkout (../shared/thesis.txt); only tests read it.
THESIS_TEXT = REPO_ROOT.parent / "shared" / "thesis.txt"

#: The batch runner points a notebook at a private staging folder through this variable.
OUTPUT_DIR_ENV = "THESIS_OUTPUT_DIR"
#: Where the runner keeps long runs' checkpoints (``<budget>/.checkpoints``).
CHECKPOINT_DIR_ENV = "THESIS_CHECKPOINT_DIR"
#: Where the declared training runs live, one store for every budget of an output root
#: (``<out>/.checkpoints/runs``): runs are keyed by their settings, so a budget that reuses
#: another's settings (``medium`` = ``small`` for most studies) reuses its runs.
TRAINING_STORE_ENV = "THESIS_TRAINING_STORE"
#: Threads torch may use inside one notebook (the runner sets 1 per parallel job).
TORCH_THREADS_ENV = "THESIS_TORCH_THREADS"


def checkpoint_root(budget: str) -> Path:
    """Where a budget's long runs keep checkpoints: the runner's folder when it runs the
    notebook (``<out>/<budget>/.checkpoints``), else ``figures/<budget>/.checkpoints``."""
    base = os.environ.get(CHECKPOINT_DIR_ENV)
    return Path(base) if base else FIGURES_DIR / budget / ".checkpoints"


def training_store(out_root: Path | None = None) -> Path:
    """The store of declared training runs under an output root, ``<out>/.checkpoints/runs``,
    shared by its budgets. Without ``out_root``: the runner's store when it runs the
    notebook, else ``figures/.checkpoints/runs``."""
    if out_root is None and (base := os.environ.get(TRAINING_STORE_ENV)):
        return Path(base)
    return Path(out_root if out_root is not None else FIGURES_DIR) / ".checkpoints" / "runs"


def output_dir(artefact: str, budget: str) -> Path:
    """The folder an artefact writes into: the runner's staging folder when set, else
    ``figures/<budget>/interactive/<artefact>/``. An interactive session never writes where
    the runner keeps its (cached, reported) results."""
    staged = os.environ.get(OUTPUT_DIR_ENV)
    return Path(staged) if staged else FIGURES_DIR / budget / "interactive" / artefact


def published_dir(budget: str) -> Path:
    """The folder of ``budget``'s published results, which a notebook that reads other
    artefacts' results reads: the runner's output folder (the staging folder's grandparent)
    when it runs the notebook, else ``figures/<budget>/``."""
    staged = os.environ.get(OUTPUT_DIR_ENV)
    return Path(staged).resolve().parent.parent if staged else FIGURES_DIR / budget


def not_a_checkout() -> str | None:
    """Why the notebooks, ``data/thesis/`` and ``figures/`` cannot be found (one line naming
    the fix) when the package is installed outside a checkout (``pip install .``, a wheel);
    None in a checkout or an editable install. They live in the repository, not the package."""
    if REPO_ROOT / "src" / "thesis_lib" == SRC_DIR and (REPO_ROOT / "pyproject.toml").is_file():
        return None
    return (f"thesis_lib is installed in {SRC_DIR.parent}, not in a checkout of the "
            "thesis-workbook repository, so it has no notebooks/, data/thesis/ or figures/. "
            "Fix: clone the repository and run `pip install -e .` (or `make venv`) in it")
