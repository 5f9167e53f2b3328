"""Table 6.1 (thesis §6.2 Eq. 6.5–6.8, §6.3): the five row-wise MNIST classifiers as the
author's code builds them, and the probe of which of them see the future.

Nothing is trained. The parameter counts do not depend on the weights, but the probe does:
:func:`thesis_lib.models.future_leak` measures how far each output step moves when only
the last input step changes, and through the weights that number changes with every fresh
start. So every model here is built from a seed (:func:`seeded`), and one seed fixes both
the weights and the probe's inputs: the same seed gives the same curves, bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import TypeVar

import numpy as np
import torch

from thesis_lib.models import (
    DISPLAY,
    MODEL_NAMES,
    LastStep,
    SequenceModel,
    future_leak,
    table_6_1,
    table_6_3,
)

#: Table 6.1's rows and the causal CGLSTM beside them: label -> (model name, CGLSTM variant).
ROWS: dict[str, tuple[str, str]] = {**{DISPLAY[n]: (n, "published") for n in MODEL_NAMES},
                                    "CGLSTM (cell)": ("cglstm", "cell")}
#: The labels of the probe's curves that are not plain Table 6.1 names.
PUBLISHED, FALLINGBALL = "CGLSTM (published)", "CGLSTM (fallingball, Table 6.3)"
#: Row-wise MNIST: one step per image row.
STEPS = 28

M = TypeVar("M", bound=torch.nn.Module)


def seeded(seed: int, build: Callable[[], M]) -> M:
    """``build()`` with torch's global generator seeded by ``seed``; the caller's random
    state is restored afterwards, so building draws nothing from it."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        return build()


def classifiers(seed: int) -> dict[str, LastStep]:
    """Label -> Table 6.1 classifier (28 inputs, hidden 128, 10 classes) for each of
    :data:`ROWS`, each built by :func:`seeded` from ``seed``: one model's weights do not
    depend on which others are built, or in which order."""
    return {label: seeded(seed, lambda n=name, v=variant: table_6_1(n, v))
            for label, (name, variant) in ROWS.items()}


def probed_bodies(built: Mapping[str, LastStep], seed: int) -> dict[str, SequenceModel]:
    """The sequence models under the heads of ``built`` (the author's CGLSTM labelled
    :data:`PUBLISHED`), and the FallingBall CGLSTM of Table 6.3 built from ``seed``."""
    bodies = {(PUBLISHED if label == DISPLAY["cglstm"] else label): m.body
              for label, m in built.items()}
    bodies[FALLINGBALL] = seeded(seed, lambda: table_6_3("cglstm"))
    return bodies


def future_leaks(bodies: Mapping[str, SequenceModel], seed: int, steps: int = STEPS
                 ) -> dict[str, np.ndarray]:
    """Label -> :func:`thesis_lib.models.future_leak` curve (``steps`` values, the mean
    change of each output step when only the last input changed), its inputs drawn from
    ``seed``."""
    return {label: future_leak(body, steps=steps, seed=seed).numpy()
            for label, body in bodies.items()}
