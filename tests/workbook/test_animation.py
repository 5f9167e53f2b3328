"""Watching an agent (thesis_lib.workbook.animation): one rendered greedy episode, the same
as evaluation's episode 0, written as a GIF."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from PIL import Image

from thesis_lib.agents.evaluation import evaluate
from thesis_lib.workbook.animation import (
    BAND,
    GIF_WIDTH,
    Episode,
    record_episode,
    save_gif,
    write_gif,
)


class Still:
    """Always the same action: the lander falls and crashes."""

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.zeros(2, np.float32), None


def lander(**kw):
    return gym.make("LunarLander-v3", continuous=True, **kw)


def test_the_recorded_episode_is_evaluations_episode_zero(tmp_path):
    ep = record_episode(Still(), lander(render_mode="rgb_array"), seed=7, every=3)
    row = evaluate(Still(), lander(), 1, 7).iloc[0]
    assert ep.length == row["length"] and ep.total_return == pytest.approx(row["return"])
    assert ep.success == bool(row["success"]) is False
    assert len(ep.frames) == len(ep.captions) == ep.length // 3 + 1 + (ep.length % 3 > 0)
    assert ep.frames[0].shape == (400, 600, 3) and ep.captions[-1].startswith(
        f"step {ep.length}")
    gif = save_gif(ep.frames, tmp_path / "ep.gif", captions=ep.captions, scale=0.5)
    with Image.open(gif) as im:
        assert im.n_frames == len(ep.frames) and im.size == (300, 200)


def test_bad_requests_are_refused():
    with pytest.raises(ValueError, match="render_mode='rgb_array'"):
        record_episode(Still(), lander(), seed=0)
    with pytest.raises(ValueError, match="every"):
        record_episode(Still(), lander(render_mode="rgb_array"), seed=0, every=0)
    with pytest.raises(ValueError, match="no frames"):
        save_gif([], "never.gif")


def test_a_long_episode_is_written_at_evenly_spaced_frames_with_its_last(tmp_path):
    # frame i is grey level i, so the GIF's frames tell which were kept; 202 frames into
    # 51 is no whole stride (every 4th would end at 200, not at the last, 201)
    frames = [np.full((400, 600, 3), i, np.uint8) for i in range(202)]
    ep = Episode(frames=frames, captions=[f"step {i}" for i in range(202)], length=202)
    with Image.open(write_gif(ep, tmp_path / "long.gif", max_frames=51)) as im:
        assert im.n_frames == 51 and im.size == (GIF_WIDTH, round(400 * GIF_WIDTH / 600) + BAND)
        levels = []
        for k in range(im.n_frames):
            im.seek(k)
            levels.append(im.convert("RGB").getpixel((GIF_WIDTH // 2, BAND + 50))[0])
    want = np.linspace(0, 201, 51).round()
    assert np.abs(np.array(levels) - want).max() <= 1, levels  # the GIF palette: ±1
    assert abs(levels[-1] - 201) <= 1
    short = Episode(frames=frames[:10], captions=[""] * 10, length=10)
    with Image.open(write_gif(short, tmp_path / "short.gif", max_frames=51)) as im:
        assert im.n_frames == 10
