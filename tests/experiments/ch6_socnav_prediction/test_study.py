"""SocNavGym next-state prediction (Table 6.9) and the Fig 6.14 overlay."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
import torch
from torch import nn

from thesis_lib.data.socnav_rollouts import RolloutSpec, load
from thesis_lib.envs.socnav import SOCNAV_V1
from thesis_lib.envs.socnav import overlay as so
from thesis_lib.experiments import ch6_socnav_prediction as sp

CFG = dataclasses.replace(SOCNAV_V1, n_humans=(4, 4), max_humans=4, n_tables=1, n_plants=1,
                          observation="workbook")
TINY = {"epochs": 2, "hidden": 8, "context": 4, "batch_size": 64}


@pytest.fixture(scope="module", autouse=True)
def one_thread():
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    return load(RolloutSpec(config=CFG.as_dict(), episodes=30, seed=0),
                cache_dir=tmp_path_factory.mktemp("rollouts"))


def _obs(humans=(), objects=(), goal=(9.0, 9.0), heading=0.0):
    """A hand-made 34-D observation: humans (x, y), objects (x, y, w, h)."""
    o = np.zeros(CFG.obs_size, np.float32)
    o[:4] = [np.cos(heading), np.sin(heading), *goal]
    for i, (x, y) in enumerate(humans):
        o[4 + 4 * i:8 + 4 * i] = [x, y, 1, 0]
        o[4 + 4 * CFG.max_humans + 4 * CFG.n_objects + i] = 1
    for j, box in enumerate(objects):
        o[20 + 4 * j:24 + 4 * j] = box
        o[4 + 5 * CFG.max_humans + 4 * CFG.n_objects + j] = 1
    return o


def _pixel(x, y, size, extent):
    """Row and column of the pixel holding (x, y)."""
    col = int((x + extent) / (2 * extent) * size)
    row = int((extent - y) / (2 * extent) * size)
    return row, col


def test_occupancy_draws_a_human_disc_and_nothing_else():
    size, extent = 100, 5.0  # 0.1 m pixels
    grid = so.occupancy(_obs(humans=[(2.0, -1.0)], goal=(50.0, 50.0)), CFG, size, extent)
    assert grid[_pixel(2.0, -1.0, size, extent)]
    assert not grid[_pixel(2.0 + 0.4, -1.0, size, extent)]  # radius 0.3
    area = grid.sum() * (2 * extent / size) ** 2
    assert area == pytest.approx(np.pi * CFG.human_radius ** 2, rel=0.15)
    rows, cols = np.nonzero(grid)
    assert abs(cols.mean() - _pixel(2.0, -1.0, size, extent)[1]) <= 1
    assert abs(rows.mean() - _pixel(2.0, -1.0, size, extent)[0]) <= 1


def test_occupancy_masks_and_boxes_turn_with_the_robot():
    size, extent = 100, 5.0
    hidden = _obs(humans=[(1.0, 1.0)], goal=(50.0, 50.0))
    hidden[4 + 4 * CFG.max_humans + 4 * CFG.n_objects] = 0  # the human's mask off
    assert not so.occupancy(hidden, CFG, size, extent).any()
    # A 2 x 0.2 m box, robot turned by 90°: in the robot frame the box stands upright.
    box = _obs(objects=[(0.0, 0.0, 2.0, 0.2)], goal=(50.0, 50.0), heading=np.pi / 2)
    grid = so.occupancy(box, CFG, size, extent)
    rows, cols = np.nonzero(grid)
    assert np.ptp(rows) > 5 * np.ptp(cols)


def test_overlay_colours_follow_the_caption():
    named = {(1, 0, 0): "yellow", (0, 0, 1): "red", (1, 1, 0): "cyan",
             (0, 1, 1): "dark blue", (1, 1, 1): "grey", (0, 1, 0): "light blue",
             (1, 0, 1): "red", (0, 0, 0): "white"}
    combos = list(itertools.product([False, True], repeat=3))
    cur, act, pred = (np.array([[c[i] for c in combos]]) for i in range(3))
    img = so.overlay(cur, act, pred)
    assert img.shape == (1, 8, 3) and img.dtype == np.uint8
    for j, combo in enumerate(combos):
        name, rgb = so.PALETTE[combo]
        assert name == named[tuple(int(v) for v in combo)]
        assert tuple(img[0, j]) == rgb
    assert so.iou(act, pred) == pytest.approx(2 / 6)


def test_overlay_score_and_drawing_run():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    a = _obs(humans=[(1.0, 0.0)])
    b = _obs(humans=[(1.1, 0.0)])
    assert so.iou(so.occupancy(a, CFG), so.occupancy(a, CFG)) == 1.0
    assert 0 < so.iou(so.occupancy(a, CFG, 200), so.occupancy(b, CFG, 200)) < 1
    fig, ax = plt.subplots()
    img = so.draw_overlay(ax, a, a, b, CFG, "x", size=32)
    assert img.shape == (32, 32, 3)
    assert len(so.legend_handles()) == 6
    plt.close(fig)


class _Oracle(nn.Module):
    """Looks the true next observation up from the last (observation, action) pair."""

    def __init__(self, data):
        super().__init__()
        x = np.concatenate([data.obs, data.actions], axis=1)
        self.table = {r.tobytes(): n for r, n in zip(x, data.next_obs, strict=True)}

    def forward(self, x):
        rows = x[:, -1].numpy().astype(np.float32)
        return torch.from_numpy(np.stack([self.table[r.tobytes()] for r in rows]))


def test_an_oracle_has_no_error_at_any_k(data):
    x, y = sp.test_windows(data, 4, episodes=np.arange(data.n_episodes))
    assert len(x)
    rows = sp.k_step_errors(_Oracle(data), x, y, 4, sp.dynamic_components(CFG))
    assert [r["k"] for r in rows] == list(sp.KS)
    assert all(r["mae"] < 1e-6 and r["mse"] < 1e-9 for r in rows)
    persistence = sp.k_step_errors(sp.NextObs(None, CFG.obs_size), x, y, 4)
    assert persistence[0]["mae"] > 0.01


def test_dynamic_components_leave_out_sizes_and_masks():
    idx = sp.dynamic_components(CFG)
    assert len(idx) == 24
    assert {22, 23, 26, 27}.isdisjoint(idx) and max(idx) == 25


def test_rollout_uses_the_recorded_actions():
    torch.manual_seed(0)
    obs, act = CFG.obs_size, 4
    model = sp.NextObs(sp.predictor("gru", obs + act, obs, hidden=8), obs, obs + act)
    context = torch.randn(2, 4, obs + act)
    a = torch.eye(4)[torch.zeros(2, 5, dtype=torch.long)]
    b = torch.eye(4)[torch.full((2, 5), 2)]
    pa, pb = sp.rollout(model, context, a), sp.rollout(model, context, b)
    assert pa.shape == (2, 6, obs)
    assert torch.equal(pa[:, 0], pb[:, 0])  # the first step reads only the context
    assert not torch.allclose(pa[:, 1:], pb[:, 1:])


def test_training_is_deterministic_and_cached(data, tmp_path, monkeypatch):
    one = sp.train("lstm", 0, data, TINY)
    two = sp.train("lstm", 0, data, TINY)
    for p, q in zip(one.model.state_dict().values(), two.model.state_dict().values(),
                    strict=True):
        assert torch.equal(p, q)
    assert len(one.history.val_loss) == 2
    first = sp.train("gru", 1, data, TINY, store=tmp_path)
    assert len(list(tmp_path.glob("socnav-gru-s1-*.pt"))) == 1

    def refuse(*args, **kwargs):
        raise AssertionError("retrained a cached model")

    monkeypatch.setattr(sp, "_fit", refuse)
    again = sp.train("gru", 1, data, TINY, store=tmp_path)
    assert again.key == first.key
    for p, q in zip(first.model.state_dict().values(), again.model.state_dict().values(),
                    strict=True):
        assert torch.equal(p, q)


@pytest.mark.parametrize("name", sp.MODELS)
def test_every_predictor_predicts_a_next_observation(name, data):
    fit = sp.train(name, 0, data, {**TINY, "epochs": 1})
    x, y = sp.test_windows(data, 4, horizon=3, episodes=np.arange(data.n_episodes))
    pred = sp.rollout_windows(fit.model, x, CFG.obs_size, 4, horizon=3)
    assert pred.shape == (len(x), 3, CFG.obs_size)
    # Sizes and masks never change in the training episodes: the model keeps them.
    const = np.setdiff1d(np.arange(CFG.obs_size), sp.dynamic_components(CFG))
    assert torch.equal(pred[:, -1, const], torch.from_numpy(x[:, 3, const]))
    seconds = sp.prediction_seconds({name: fit.model}, x.shape[-1], 4, min_run_time=0.01)
    assert 0 < seconds[name] < 1


def test_table_6_9_models_start_as_the_fallingball_models_unless_told():
    def gru_head(init):
        return sp.predictor("gru", 10, 6, hidden=16, init=init).head

    def cglstm_gates(init):
        cg = sp.predictor("cglstm", 10, 6, hidden=16, init=init)
        return cg.w_ic, cg.out.bias

    torch.manual_seed(0)
    assert (gru_head("author").bias == 0).all() and (gru_head("workbook").bias != 0).any()
    w_ic, out_bias = cglstm_gates("author")
    assert w_ic.std() > 0.05 and (out_bias == 0).all()  # random gates, zero bias
    w_ic, out_bias = cglstm_gates("workbook")
    assert torch.equal(w_ic, torch.ones_like(w_ic)) and (out_bias != 0).any()
    tf = sp.predictor("transformer", 10, 6, hidden=16, init="author")
    assert tf.body.embed.weight.abs().max() <= 0.1 and (tf.head.bias == 0).all()
    assert sp.PredictorTraining.init == "author"
    with pytest.raises(ValueError, match="valid: author, workbook"):
        sp.predictor("gru", 10, 6, init="torch")


def test_test_episodes_can_be_drawn_among_the_long_enough(data):
    lengths = np.bincount(data.episode, minlength=data.n_episodes)
    train, test = data.split()
    long_train, long_test = data.split(min_length=int(np.median(lengths)))
    assert (lengths[long_test] >= np.median(lengths)).all() and len(long_test) == len(test)
    assert sorted([*long_train, *long_test]) == list(range(data.n_episodes))
    np.testing.assert_array_equal(data.split(min_length=1)[1], test)  # the default: any
    with pytest.raises(ValueError, match="no episode has"):
        data.split(min_length=int(lengths.max()) + 1)
