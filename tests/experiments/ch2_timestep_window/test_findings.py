"""§2.6's findings (:mod:`thesis_lib.experiments.ch2_timestep_window.findings`): each check
holds, fails and, where Welch allows, is inconclusive on small constructed grid scores."""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
import pytest

from thesis_lib.experiments.ch2_timestep_window import TIMESTEPS, WINDOWS
from thesis_lib.experiments.ch2_timestep_window import findings as grid
from thesis_lib.statistics import evidence


def _scores(loss, seeds=(0, 1, 2), noise: float = 0.01) -> pd.DataFrame:
    """Grid scores: ``loss(dt, window)`` times a small seeded noise, one row per cell."""
    rng = np.random.default_rng(7)
    rows = [{"timestep": dt, "window": w, "seed": s,
             "test_mse": loss(dt, w) * (1 + noise * rng.standard_normal())}
            for dt, w, s in itertools.product(TIMESTEPS, WINDOWS, seeds)]
    return pd.DataFrame(rows)


def _thesis_like(dt: float, w: int) -> float:
    """Rises with dt, falls with the window with shrinking gains, more so at coarse dt."""
    return dt * (1 + dt / w)


def test_the_thesis_grid_makes_every_check_hold():
    scores = _scores(_thesis_like)
    for check in (grid.smallest_timestep_best, grid.loss_rises_with_timestep,
                  grid.window_matters_less_at_small_timestep, grid.window_gains_diminish):
        assert check(scores).verdict == evidence.HOLDS, check.__name__


def test_a_loss_falling_with_the_timestep_fails_the_timestep_checks():
    scores = _scores(lambda dt, w: _thesis_like(1 / dt, w))
    outcome = grid.smallest_timestep_best(scores)
    assert outcome.verdict == evidence.FAILS
    assert "window=16: fails" in outcome.detail
    assert grid.loss_rises_with_timestep(scores).verdict == evidence.FAILS


def test_one_level_step_leaves_the_rise_with_the_timestep_inconclusive():
    scores = _scores(lambda dt, w: min(dt, 1.0) * (1 + 1 / w), noise=0.05)
    outcome = grid.loss_rises_with_timestep(scores)
    assert outcome.verdict == evidence.INCONCLUSIVE
    assert grid.smallest_timestep_best(scores).verdict == evidence.HOLDS


def test_a_timestep_level_with_the_smallest_leaves_best_inconclusive():
    scores = _scores(lambda dt, w: max(dt, 0.5) * (1 + 1 / w), noise=0.05)
    outcome = grid.smallest_timestep_best(scores)
    assert outcome.verdict == evidence.INCONCLUSIVE
    assert "window=1: inconclusive" in outcome.detail


def test_one_seed_leaves_every_grid_check_inconclusive():
    scores = _scores(_thesis_like, seeds=(0,))
    for check in (grid.smallest_timestep_best, grid.loss_rises_with_timestep,
                  grid.window_matters_less_at_small_timestep, grid.window_gains_diminish):
        assert check(scores).verdict == evidence.INCONCLUSIVE, check.__name__


def test_the_window_mattering_more_at_small_timesteps_fails():
    scores = _scores(lambda dt, w: dt * (1 + 1 / (dt * w)))
    assert grid.window_matters_less_at_small_timestep(scores).verdict == evidence.FAILS


def test_the_same_window_effect_at_every_timestep_is_inconclusive():
    scores = _scores(lambda dt, w: dt * (1 + 1 / w), noise=0.02)
    outcome = grid.window_matters_less_at_small_timestep(scores)
    assert outcome.verdict == evidence.INCONCLUSIVE


def test_window_spread_is_relative_per_seed_and_timestep():
    scores = _scores(lambda dt, w: 1.0 + (w == 16), seeds=(0, 1), noise=0.0)
    assert grid.window_spread(scores).to_numpy() == pytest.approx(np.full((2, 4), 1 / 1.25))


def test_a_longer_window_hurting_fails_the_window_gains():
    scores = _scores(lambda dt, w: dt * (1 + w / 16))
    assert grid.window_gains_diminish(scores).verdict == evidence.FAILS


def test_gains_growing_beyond_8_fail_the_diminishing_gains():
    loss = {1: 1.0, 4: 0.99, 8: 0.98, 16: 0.5}  # 8 still beats 4, but 8→16 gains most
    scores = _scores(lambda dt, w: dt * loss[w], noise=0.001)
    outcome = grid.window_gains_diminish(scores)
    assert outcome.verdict == evidence.FAILS
    assert "gain 8→16" in outcome.detail


def test_the_window_gains_are_read_at_the_timestep_given():
    hurts_at_1 = _scores(lambda dt, w: dt * (1 + w / 16) if dt == 1.0 else _thesis_like(dt, w))
    assert grid.window_gains_diminish(hurts_at_1, timestep=2.0).verdict == evidence.HOLDS
    assert grid.window_gains_diminish(hurts_at_1, timestep=1.0).verdict == evidence.FAILS
