"""Gradient descent on a one-dimensional loss (thesis §3.2.2, Figure 3.2).

The loss is ``L(w) = (w - w*)^2``; its derivative ``2 (w - w*)`` makes plain gradient
descent ``w ← w - α L'(w)`` a contraction by ``|1 - 2α|`` per step: it converges for
``0 < α < 1`` (fastest at 0.5) and diverges beyond. Gradients get Gaussian noise, as a
mini-batch gradient would, so runs differ by seed. Adam (Eq. 3.8–3.10) runs beside it.
Both use torch's autograd and ``torch.optim``, as the rest of the workbook does.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
import torch

from thesis_lib.foundation.settings import ExperimentSettings, per_budget

W_STAR = 2.0
TOL = 0.05  # |w - w*| below which the minimum counts as reached


@dataclass(frozen=True, kw_only=True)
class GradientDescentSettings(ExperimentSettings):
    """Figure 3.2: how long each optimiser descends, and how noisy its gradients are."""

    steps: int
    """optimisation steps per run"""
    grad_noise: float = 0.2
    """standard deviation of the Gaussian noise added to each gradient (a mini-batch's)"""


SETTINGS = per_budget(
    smoke=GradientDescentSettings(seeds=3, steps=60),
    small=GradientDescentSettings(seeds=10, steps=200),
    full=GradientDescentSettings(seeds=30, steps=500),
)


def loss(w: torch.Tensor) -> torch.Tensor:
    return (w - W_STAR) ** 2


def descend(w0: float, optimizer: str, lr: float, steps: int, *, grad_noise: float,
            generator: torch.Generator) -> np.ndarray:
    """The trajectory ``w_0 .. w_steps`` of one run (autograd gradient + noise)."""
    w = torch.tensor([w0], dtype=torch.float64, requires_grad=True)
    opt_cls = {"sgd": torch.optim.SGD, "adam": torch.optim.Adam}[optimizer]
    opt = opt_cls([w], lr=lr)
    path = [w0]
    for _ in range(steps):
        opt.zero_grad()
        loss(w).sum().backward()
        w.grad += grad_noise * torch.randn(1, generator=generator, dtype=torch.float64)
        opt.step()
        path.append(float(w.detach()))
        if not np.isfinite(path[-1]) or abs(path[-1]) > 1e12:
            path += [float("inf")] * (steps + 1 - len(path))
            break
    return np.asarray(path)


def study(learning_rates: Sequence[float], adam_lr: float, seeds: Sequence[int], steps: int,
          grad_noise: float) -> tuple[pd.DataFrame, dict[tuple[str, float, int], np.ndarray]]:
    """Run every (optimizer, step size, seed); one row each, and the trajectories."""
    rows, paths = [], {}
    configs = [("sgd", float(lr)) for lr in learning_rates] + [("adam", float(adam_lr))]
    for seed in seeds:
        start = torch.Generator().manual_seed(seed)
        w0 = float(torch.empty(1, dtype=torch.float64).uniform_(-3.0, 7.0, generator=start))
        for i, (optimizer, lr) in enumerate(configs):
            # Each configuration draws from its own noise stream.
            noise = torch.Generator().manual_seed(1000 * seed + i + 1)
            path = descend(w0, optimizer, lr, steps=steps, grad_noise=grad_noise, generator=noise)
            err = np.abs(path - W_STAR)
            reached = np.flatnonzero(err < TOL)
            rows.append({"optimizer": optimizer, "lr": lr, "seed": seed, "w0": w0,
                         "initial_loss": (w0 - W_STAR) ** 2,
                         "final_loss": float(err[-1] ** 2),
                         "steps_to_tol": float(reached[0]) if reached.size else float("nan"),
                         "diverged": bool(err[-1] > abs(w0 - W_STAR))})
            paths[(optimizer, lr, seed)] = path
    return pd.DataFrame(rows), paths
