"""Shared fixtures: one smoke execution of every registered notebook per test session."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import torch

from thesis_lib.batch import runner

# The tests mirror src/thesis_lib in sub-folders and import (--import-mode=importlib) without
# touching sys.path; their shared helpers (constructed, fake_notebooks, ...) live here.
sys.path.insert(0, str(Path(__file__).parent))

# The suite shares two cores with the notebooks it executes (two at a time, in their own
# processes): one torch thread here avoids oversubscription, which slows training 10x.
torch.set_num_threads(1)


@pytest.fixture(scope="session")
def smoke_run(tmp_path_factory) -> tuple[Path, dict[str, str]]:
    """Every registered notebook at the smoke budget, into a private output root."""
    out = tmp_path_factory.mktemp("figures")
    plan = runner.plan("smoke", out)
    statuses = runner.execute_plan(plan, jobs=2, quiet=True)
    return out, statuses
