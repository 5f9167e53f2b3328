"""The window-slide study (§7.4.1, Figs 7.5/7.6): data split, paired sampling, histories."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from thesis_lib.experiments.ch7_window_study import (
    HISTORY_COLUMNS,
    behaviour_policy,
    collect,
    summary,
    train_window,
)

CONTEXT = 16


def _env():
    return gym.make("LunarLander-v3", continuous=True)


@pytest.fixture(scope="module")
def data():
    return collect(_env, None, train_episodes=4, val_episodes=2, seed=3, context=CONTEXT)


def test_validation_episodes_are_held_out(data):
    assert len(data.train_seeds) == 4 and len(data.val_seeds) == 2
    assert not set(data.train_seeds) & set(data.val_seeds)
    assert len(data.train) == sum(data.train_lengths) + 4  # + one final entry per episode
    assert int(data.train.dones[:len(data.train)].sum()) == 4
    train_states = {tuple(s) for s in data.train.states[:len(data.train)]}
    assert not any(tuple(s) in train_states for s in data.val.states[:len(data.val)])


def test_history_columns_length_and_validation_rounds(data):
    h = train_window(data, 8, updates=12, batch_size=8, hidden=16, eval_every=5,
                     val_windows=16, seed=0)
    assert tuple(h.columns) == HISTORY_COLUMNS
    assert len(h) == 12 and h["update"].tolist() == list(range(1, 13))
    assert h["val_loss"].notna().tolist() == [u % 5 == 0 or u == 12 for u in range(1, 13)]
    assert (h["window"] == 8).all() and h["seconds"].is_monotonic_increasing
    assert np.isfinite(h["train_loss"]).all()
    s = summary(h)
    assert s.loc[0, "updates"] == 12 and s.loc[0, "final_val_loss"] == h["val_loss"].iloc[-1]


def test_deterministic_with_a_seed_and_windows_share_batches(data):
    kw = dict(updates=6, batch_size=8, hidden=16, eval_every=3, val_windows=16)
    a = train_window(data, 4, seed=1, **kw)
    b = train_window(data, 4, seed=1, **kw)
    np.testing.assert_array_equal(a[["train_loss", "val_loss"]], b[["train_loss", "val_loss"]])
    c = train_window(data, 4, seed=2, **kw)
    assert not np.allclose(a["train_loss"], c["train_loss"])
    again = collect(_env, None, train_episodes=4, val_episodes=2, seed=3, context=CONTEXT)
    np.testing.assert_array_equal(again.val.states, data.val.states)


def test_early_stopping_and_errors(data):
    h = train_window(data, CONTEXT, updates=200, batch_size=8, hidden=16, eval_every=1,
                     val_windows=16, learning_rate=0.5, patience=2, seed=0)
    assert len(h) < 200 and not np.isnan(h["val_loss"].iloc[-1])
    with pytest.raises(ValueError, match="context"):
        train_window(data, CONTEXT + 1, updates=1)
    with pytest.raises(ValueError, match="behaviour"):
        behaviour_policy("ppo", _env)
    assert behaviour_policy("random", _env) is None
