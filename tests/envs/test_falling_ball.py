"""FallingBall-v0, its datasets and the next-state study (thesis §6.3–6.4.2)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env

from thesis_lib.data import falling_ball as fb
from thesis_lib.envs import FallingBallEnv
from thesis_lib.envs.falling_ball import EPISODE_STEPS
from thesis_lib.experiments import ch6_falling_ball as next_state
from thesis_lib.workbook.tables import _fmt


def test_registered_and_check_env_clean():
    env = gym.make("FallingBall-v0", render_mode="rgb_array")
    check_env(env.unwrapped, skip_render_check=False)
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (96, 96, 3) and img.dtype == np.uint8 and (img != 255).any()


def test_dynamics_step_by_step_from_a_known_start():
    env = FallingBallEnv()
    env.reset(seed=0)
    env.unwrapped._y, env.unwrapped._vy = 0.5, -0.02  # a known start
    y, vy = 0.5, -0.02
    for _ in range(40):
        obs, reward, terminated, truncated, info = env.step(0)
        y = y + 0.5 * vy  # the spec's order: move, then gravity, then the floor
        vy = min(max(vy - 0.0008, -1.0), 1.0)
        assert not info["bounced"] and reward == 0.0 and not terminated and not truncated
        np.testing.assert_allclose(obs, [0.5, y, vy], rtol=0, atol=1e-7)


def test_bounce_restitution():
    env = FallingBallEnv()
    env.reset(seed=0)
    env.unwrapped._y, env.unwrapped._vy = -0.79, -0.05  # one step from the floor
    obs, *_, info = env.step(0)
    assert info["bounced"]
    assert obs[1] == pytest.approx(-0.8)  # radius 0.2 above the floor at -1
    assert obs[2] == pytest.approx(0.8 * (0.05 + 0.0008), abs=1e-7)  # upwards, 0.8 of speed


def test_observations_stay_in_bounds_and_the_floor_is_not_observed():
    env = FallingBallEnv()
    for seed in range(20):
        obs, _ = env.reset(seed=seed)
        assert obs.shape == (3,) and env.observation_space.contains(obs)
        for t in range(EPISODE_STEPS):
            obs, _, terminated, truncated, _ = env.step(0)
            assert env.observation_space.contains(obs)
            assert not terminated and truncated == (t == EPISODE_STEPS - 1)


def test_seeding_reproducible_distinct_and_independent():
    def episode(env, seed):
        first, _ = env.reset(seed=seed)
        return np.stack([first] + [env.step(0)[0] for _ in range(50)])

    a, b = FallingBallEnv(), FallingBallEnv()
    np.testing.assert_array_equal(episode(a, 3), episode(b, 3))
    assert not np.array_equal(episode(a, 3), episode(a, 4))
    a.reset(seed=1)
    b.reset(seed=2)
    y_a = a.unwrapped._y
    for _ in range(10):
        b.step(0)
    assert a.unwrapped._y == y_a  # stepping one instance leaves the other alone


def test_bad_action_is_refused():
    env = FallingBallEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="single no-op action"):
        env.step(1)


def test_vectorised_simulation_equals_the_env():
    obs, bounced = fb.simulate(3, seed=5)
    rng = np.random.default_rng(5)
    y0 = rng.uniform(-0.8, 1.0, size=3)
    env = FallingBallEnv()
    for i in range(3):
        env.reset(seed=0)
        env.unwrapped._y = float(y0[i])
        steps = [env.step(0) for _ in range(EPISODE_STEPS)]
        np.testing.assert_array_equal(obs[i, 1:], np.stack([s[0] for s in steps]))
        np.testing.assert_array_equal(bounced[i, 1:], [s[4]["bounced"] for s in steps])
    assert obs[:, 0, 1].tolist() == pytest.approx(y0.tolist())


SPEC = fb.FallingBallSpec(episodes=30, subset=22, test_episodes=5)
PER = 501 // 17  # windows per episode


def test_subsets_are_built_from_episodes_as_the_thesis_says():
    data = fb.build(SPEC)
    assert SPEC.subset_unit == "episodes"
    assert data.windows.shape == (30 * PER, 17, 3)
    unbalanced = data.subsets["unbalanced"]
    episodes = np.unique(unbalanced // PER)
    assert len(episodes) == 22 and len(unbalanced) == 22 * PER  # every window of 22 episodes
    assert len(set(unbalanced.tolist())) == len(unbalanced)
    bal = data.subsets["balanced"]
    assert set(np.unique(bal // PER)) <= set(episodes)  # the same episodes, balanced
    bounce = data.has_bounce[bal]
    rarer = min(data.has_bounce[unbalanced].sum(), (~data.has_bounce[unbalanced]).sum())
    assert bounce.sum() == (~bounce).sum() == rarer  # all of the rarer kind, as many others
    assert len(set(bal.tolist())) == len(bal) < len(unbalanced)
    assert 0.1 < data.bounce_share("full") < 0.45  # bounces really are rare
    assert sorted(data.subsets["full"].tolist()) == list(range(30 * PER))


def test_the_window_reading_stays_an_option():
    spec = SPEC.replace(subset_unit="windows", subset=200)
    data = fb.build(spec)
    bal = data.has_bounce[data.subsets["balanced"]]
    assert bal.sum() == (~bal).sum() == 100
    assert len(set(data.subsets["balanced"].tolist())) == 200  # no window twice
    assert len(data.subsets["unbalanced"]) == 200
    # the velocity-sign reading balances something else
    vs = fb.build(spec.replace(balance_by="velocity_sign"))
    starts = vs.windows[vs.subsets["balanced"], 0, 2]
    assert (starts < 0).sum() == (starts >= 0).sum() == 100


def test_the_budgets_keep_the_thesis_ratio_of_subset_to_full_episodes():
    for budget in ("smoke", "small", "full"):
        spec = next_state.SEEDED[budget].data
        assert spec.subset_unit == "episodes"
        assert spec.subset == round(spec.episodes * 14_700 / 20_000), budget
    assert next_state.SEEDED["full"].data.subset == 14_700


def test_windows_flag_bounces_inside_them():
    obs, bounced = fb.simulate(4, seed=0)
    w, has, vy0 = fb.windows(obs, bounced, 17)
    i = int(np.flatnonzero(has)[0])
    vy = w[i, :, 2]
    assert (np.diff(np.sign(vy)) > 0).any()  # velocity turns upward inside the window
    assert np.array_equal(vy0, w[:, 0, 2])


def test_dataset_cache_is_reused_and_rebuilt_when_the_spec_changes(tmp_path):
    a = fb.load(SPEC, cache_dir=tmp_path)
    mtime = a.path.stat().st_mtime_ns
    b = fb.load(SPEC, cache_dir=tmp_path)
    assert b.path == a.path and b.path.stat().st_mtime_ns == mtime
    np.testing.assert_array_equal(a.dataset("balanced"), b.dataset("balanced"))
    c = fb.load(fb.FallingBallSpec(**{**SPEC.__dict__, "episodes": 31}), cache_dir=tmp_path)
    assert c.path != a.path and len(list(tmp_path.glob("*.npz"))) == 2


def test_bad_specs_are_clear():
    with pytest.raises(ValueError, match="balance_by"):
        fb.FallingBallSpec(balance_by="bounces")
    with pytest.raises(ValueError, match="even"):
        fb.FallingBallSpec(subset=201, subset_unit="windows")
    with pytest.raises(ValueError, match="subset_unit"):
        fb.FallingBallSpec(subset_unit="window")
    with pytest.raises(ValueError, match="exceeds the 2 episodes"):
        fb.FallingBallSpec(episodes=2, subset=3)
    with pytest.raises(ValueError, match="more episodes"):
        fb.build(fb.FallingBallSpec(episodes=2, subset=50, subset_unit="windows",
                                    test_episodes=1))
    with pytest.raises(ValueError, match="unknown FallingBall dataset"):
        fb.build(SPEC).dataset("balance")
    with pytest.raises(ValueError, match="unknown FallingBall model"):
        next_state.predictor("rau")


def test_rollout_and_k_step_targets_line_up():
    class Oracle(torch.nn.Module):  # knows the dynamics: its errors must be ~0 at every k
        def forward(self, x):
            y, vy = x[:, -1, 1].double(), x[:, -1, 2].double()
            y, vy, _ = fb.step_dynamics(y.numpy(), vy.numpy())
            return torch.tensor(np.stack([np.full_like(y, 0.5), y, vy], 1), dtype=x.dtype)

    data = fb.build(SPEC)
    test, _ = next_state.test_windows(data)
    rows = next_state.k_step_errors(Oracle(), test)
    assert [r["k"] for r in rows] == list(next_state.KS)
    assert max(r["mae"] for r in rows) < 1e-6  # float32 round-off only

    class Last(torch.nn.Module):  # "the state does not change": error grows with k
        def forward(self, x):
            return x[:, -1]

    rows = next_state.k_step_errors(Last(), test, direct={k: Last() for k in next_state.KS})
    auto = [r["mae"] for r in rows if r["mode"] == "autoregressive"]
    direct = [r["mae"] for r in rows if r["mode"] == "direct"]
    assert auto == sorted(auto) and auto[0] > 0
    np.testing.assert_allclose(auto, direct, rtol=1e-6)  # same input, same target


def test_training_is_deterministic_and_cached(tmp_path):
    data = fb.build(SPEC)
    settings = {"epochs": 1}
    a = next_state.train("gru", "balanced", 0, data, settings, store=tmp_path)
    b = next_state.train("gru", "balanced", 0, data, settings)  # no cache: trains again
    assert a.history.train_loss == b.history.train_loss
    for p, q in zip(a.model.parameters(), b.model.parameters(), strict=True):
        torch.testing.assert_close(p, q)
    files = sorted(p.name for p in tmp_path.iterdir())
    c = next_state.train("gru", "balanced", 0, data, settings, store=tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == files  # read back, not retrained
    assert c.history.train_loss == a.history.train_loss
    assert a.params == 63_363


def test_small_numbers_keep_their_magnitude_in_tables():
    assert _fmt(3.558e-5, 4) == "3.558e-05"
    assert _fmt(0.25, 3) == "0.250" and _fmt(1_125_059.0, 3) == "1125059"


def test_balance_reduction_is_per_seed_and_signed():
    import pandas as pd

    rows = [{"dataset": ds, "model": m, "seed": s, "test_mae_k1": mae}
            for s in (0, 1) for m in ("GRU", "LSTM")
            for ds, mae in (("balanced", 0.75 + 0.05 * s), ("unbalanced", 1.0))]
    cut = next_state.balance_reduction(pd.DataFrame(rows))
    assert cut.round(6).tolist() == [25.0, 20.0]
    worse = pd.DataFrame(rows).replace({"balanced": "unbalanced", "unbalanced": "balanced"})
    assert (next_state.balance_reduction(worse) < 0).all()
    with pytest.raises(KeyError, match="unbalanced"):
        next_state.balance_reduction(pd.DataFrame(rows[:1]))
