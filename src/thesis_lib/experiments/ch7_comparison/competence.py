"""Steps to competence of the chapter-7 SB3 baselines per environment and algorithm: what
``benchmarks/steps_to_competence.py`` measures, and what a ``medium`` budget of Tables
7.3–7.6 is sized by.

    steps = baseline_steps_to_competence("litesocnav")  # per algo, config and seed
    mine = steps[steps["config"] == config_label("sac")]  # medium's settings as they are

A configuration of a budget (``config`` in the file) is the comparison's
``LUNARLANDER[budget]`` hyper-parameters of that algorithm (:func:`measured_kwargs`), the
settings ``medium`` trains with in either environment; its label carries a digest of them,
so a measurement of settings since changed is not read as today's.
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

import pandas as pd

from thesis_lib.agents import landing
from thesis_lib.experiments.ch7_adaptive_horizon import (
    read_steps_to_competence,
    steps_to_competence,
)
from thesis_lib.experiments.ch7_comparison import LUNARLANDER, baseline_kwargs
from thesis_lib.experiments.ch7_comparison.findings import COMPETENCE, COMPETENCE_EPISODES

#: The budget whose settings a measurement trains with unless told otherwise.
MEASURED_BUDGET = "medium"
#: What a test episode counts as a success, per environment (``success_reading`` in the
#: file): LunarLander's default reading of :mod:`thesis_lib.agents.landing`, and in
#: LiteSocNavGym the robot reaching its goal (``info["outcome"] == "success"``, as
#: :func:`thesis_lib.agents.evaluation.succeeded` reads it).
SUCCESS_READING = {"lunarlander": landing.DEFAULT_READING, "litesocnav": "goal"}


def measured_kwargs(algo: str, budget: str = MEASURED_BUDGET) -> dict[str, Any]:
    """The comparison's keyword arguments of baseline ``algo`` at ``budget``
    (:func:`~thesis_lib.experiments.ch7_comparison.baseline_kwargs` of
    ``LUNARLANDER[budget]``; ``action_noise_std`` still a number)."""
    return baseline_kwargs(algo, LUNARLANDER[budget])


def config_label(algo: str, budget: str = MEASURED_BUDGET) -> str:
    """The file's ``config`` for ``algo`` at ``budget``'s settings: ``medium-<digest>``."""
    blob = json.dumps(measured_kwargs(algo, budget), sort_keys=True, default=str)
    return f"{budget}-{hashlib.sha256(blob.encode()).hexdigest()[:8]}"


def baseline_steps_to_competence(env: str = "litesocnav", measured: pd.DataFrame | None = None,
                                 gate: float = COMPETENCE, confirm: int = 2,
                                 episodes: int = COMPETENCE_EPISODES) -> pd.DataFrame:
    """Per algorithm, configuration and training seed of ``env``'s rows of ``measured``
    (default: the file, :func:`read_steps_to_competence`): ``competent_from_step``, the
    first step that opens ``confirm`` tests in a row at which at least ``gate`` of at least
    ``episodes`` test episodes succeeded (NaN if none: a test on fewer episodes counts as
    below the gate), and ``last_step_tested``. The defaults are the chapter-7 gate."""
    rows = read_steps_to_competence(env=env) if measured is None else measured
    rows = rows[rows["env"] == env]
    counted = rows.assign(success_rate=rows["success_rate"].where(rows["episodes"] >= episodes))
    return steps_to_competence(counted, gate=gate, confirm=confirm)
