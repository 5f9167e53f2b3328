"""Shared fixtures: one smoke execution of every registered notebook per test session; and
the rule that every finding's check can return more than one verdict, watched over the
session (:mod:`verdict_rule`, judged last by ``tests/test_verdict_rule.py``)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import torch

from thesis_lib.batch import runner

# The tests mirror src/thesis_lib in sub-folders and import (--import-mode=importlib) without
# touching sys.path; their shared helpers (constructed, fake_notebooks, ...) live here.
sys.path.insert(0, str(Path(__file__).parent))
import verdict_rule  # noqa: E402  (needs the path above)

TESTS = Path(__file__).parent
#: The rule's test, run after every other (it judges what they saw).
VERDICT_RULE_TEST = "test_verdict_rule.py::test_every_finding_check_was_seen_returning_two_verdicts"
# Before any test module imports a findings function: each then records its verdicts.
verdict_rule.install()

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


@pytest.hookimpl(wrapper=True, tryfirst=True)
def pytest_collection_modifyitems(session, config, items):
    """Around every other plugin's selection (``-k``, ``-m``, ``--deselect``, ``--lf``):
    whether the findings tests all still run (else the verdict rule skips), and the rule's
    test moved last."""
    verdict_rule.collection_started(items, TESTS)
    result = yield
    verdict_rule.collection_finished(items, TESTS)
    items.sort(key=lambda item: item.nodeid.endswith(VERDICT_RULE_TEST))
    return result
