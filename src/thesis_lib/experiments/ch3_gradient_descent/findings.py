"""The consistency checks of Figure 3.2 (§3.2.2; notebook ``ch3_fig_3_2_gradient_descent``):
the textbook behaviour of gradient descent and Adam on the one-dimensional loss of
:mod:`thesis_lib.experiments.ch3_gradient_descent`, as checks on its
:func:`~thesis_lib.experiments.ch3_gradient_descent.study` *results* (one row per optimizer,
step size ``lr`` and seed, with ``final_loss``, ``steps_to_tol`` and ``diverged``). The
thesis prints no numbers, so they are consistency checks; each is an exact comparison.
"""

from __future__ import annotations

from functools import partial

import pandas as pd

from thesis_lib.statistics.claims import Claim

#: A final loss below this counts as settled at the minimum (|w − w*| below 0.5).
SETTLED = 0.25
#: For L(w) = (w − 2)², the error contracts by |1 − 2α| per step: fastest at α = 0.5, and
#: from α = 1 on it grows.
BEST_STEP, DIVERGENT_STEP = 0.5, 1.0


def _sgd(results: pd.DataFrame) -> pd.DataFrame:
    return results[results["optimizer"] == "sgd"]


def stable_runs(results: pd.DataFrame) -> pd.DataFrame:
    """The gradient-descent runs whose step size is below :data:`DIVERGENT_STEP`."""
    sgd = _sgd(results)
    return sgd[sgd["lr"] < DIVERGENT_STEP]


def unstable_runs(results: pd.DataFrame) -> pd.DataFrame:
    """The gradient-descent runs whose step size is :data:`DIVERGENT_STEP` or more."""
    sgd = _sgd(results)
    return sgd[sgd["lr"] >= DIVERGENT_STEP]


def steps_by_step_size(results: pd.DataFrame) -> pd.Series:
    """Mean steps to the tolerance per gradient-descent step size up to :data:`BEST_STEP`."""
    sgd = _sgd(results)
    return sgd[sgd["lr"] <= BEST_STEP].groupby("lr")["steps_to_tol"].mean()


def adam_runs(results: pd.DataFrame) -> pd.DataFrame:
    return results[results["optimizer"] == "adam"]


def settles_with_small_steps(results: pd.DataFrame, bound: float = SETTLED) -> bool:
    """§3.2.2: with a small enough step size gradient descent settles at the minimum: every
    step size below 1 has a median final loss under ``bound``."""
    return bool((stable_runs(results).groupby("lr")["final_loss"].median() < bound).all())


def diverges_with_large_steps(results: pd.DataFrame) -> bool:
    """§3.2.2: too large a step size makes it diverge: every run with a step size of 1 or
    more diverged."""
    return bool(unstable_runs(results)["diverged"].all())


def larger_steps_reach_sooner(results: pd.DataFrame) -> bool:
    """§3.2.2: up to the best step size (0.5), a larger step reaches the minimum in fewer
    steps: the mean steps to the tolerance never rise with the step size."""
    return bool(steps_by_step_size(results).is_monotonic_decreasing)


def adam_settles(results: pd.DataFrame, bound: float = SETTLED) -> bool:
    """§3.2.2: Adam reaches the minimum on the same noisy problem: every Adam run ends with
    a final loss under ``bound``."""
    return bool((adam_runs(results)["final_loss"] < bound).all())


def fig_3_2_claims(results: pd.DataFrame) -> list[Claim]:
    """Figure 3.2's consistency checks on the study's *results*. A check whose step sizes
    are not among the notebook's ``learning_rates`` is not comparable."""
    stable, unstable = stable_runs(results), unstable_runs(results)
    steps_by_lr, adam = steps_by_step_size(results), adam_runs(results)
    return [
        Claim("With a small enough step size gradient descent settles at the minimum",
              "§3.2.2", partial(settles_with_small_steps, results), min_budget="smoke",
              kind="consistency", comparable=len(stable) > 0,
              detail=lambda: "median final loss " + ", ".join(
                  f"α={lr}: {v:.3g}"
                  for lr, v in stable.groupby("lr")["final_loss"].median().items()),
              tolerance=f"median final loss < {SETTLED} for every α < 1"),
        Claim("Too large a step size makes it diverge", "§3.2.2",
              partial(diverges_with_large_steps, results), min_budget="smoke",
              kind="consistency",
              comparable=len(unstable) > 0,  # needs a step size of 1 or more
              detail=lambda: f"{int(unstable['diverged'].sum())} of {len(unstable)} runs "
                             "with α ≥ 1 diverged",
              tolerance="exact: every run with α ≥ 1"),
        Claim("Up to the best step (α = 0.5 for this loss), a larger step reaches the minimum "
              "in fewer steps", "§3.2.2", partial(larger_steps_reach_sooner, results),
              min_budget="smoke", kind="consistency",
              comparable=len(steps_by_lr) >= 2,  # needs two step sizes up to 0.5
              detail=lambda: ", ".join(f"α={lr}: {v:.1f} steps"
                                       for lr, v in steps_by_lr.items()),
              tolerance="exact: mean steps never rise"),
        Claim("Adam reaches the minimum on the same noisy problem", "§3.2.2",
              partial(adam_settles, results), min_budget="smoke", kind="consistency",
              detail=lambda: f"final loss ≤ {adam['final_loss'].max():.3g} over "
                             f"{len(adam)} runs",
              tolerance=f"final loss < {SETTLED} in every run"),
    ]
