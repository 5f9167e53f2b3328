"""Watch an agent: one greedy test episode rendered frame by frame, with what the agent saw
(its horizon and policy entropy, where the env reports them) written on each frame, saved
as an animated GIF (:func:`thesis_lib.envs.socnav.render.save_gif`).

    episode, _ = fly(training_run)  # a declared, finished run
    run.save_animation(episode, "adaptive_test_episode")
    run.watch(training_run, "adaptive_test_episode")     # the two lines above in one

:func:`write_gif` puts each caption on a dark band above its frame, so it reads on any
background, and keeps at most :data:`MAX_FRAMES` frames. :func:`fly` flies a finished
declared run as the study behind its trainer says (:func:`watchable`) and never trains;
``python -m thesis_lib.animate`` does the same for any finished training run from a shell.

The episode is the one :func:`thesis_lib.agents.evaluation.evaluate` runs as its episode 0
with the same ``seed``: the same reset, the same noise, the same greedy actions.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from thesis_lib.agents import landing
from thesis_lib.agents.evaluation import succeeded
from thesis_lib.envs.socnav.render import save_gif  # the one GIF writer
from thesis_lib.experiments.watching import Watchable
from thesis_lib.foundation.training_runs import TrainingRun

#: The width a GIF's frames are shrunk to (never enlarged): enough to read, small to keep.
GIF_WIDTH = 320
#: The most frames a GIF keeps: a longer episode is shown at evenly spaced frames (its last
#: one included), so a 1,000-step landing weighs what a short one does (a few hundred kB).
MAX_FRAMES = 120
#: The height of the caption band, in pixels (Pillow's default font is 11 px high).
BAND = 16


@dataclass
class Episode:
    """The frames of one rendered episode and what happened in it."""

    frames: list[np.ndarray] = field(default_factory=list)
    captions: list[str] = field(default_factory=list)
    total_return: float = 0.0
    length: int = 0
    success: bool = False

    def summary(self) -> str:
        return (f"{self.length} steps, return {self.total_return:.1f}, "
                f"{'success' if self.success else 'no success'}")


def record_episode(agent: Any, env: gym.Env, seed: int, *, every: int = 2,
                   max_steps: int | None = None) -> Episode:
    """Run one greedy episode of ``agent`` (SB3's ``predict`` face) on ``env``, built with
    ``render_mode="rgb_array"``, reset with ``seed``; keep every ``every``-th frame (and the
    last), each with a caption of the step, reward so far and, where ``info`` has them, the
    horizon and the policy's entropy."""
    if env.render_mode != "rgb_array":
        raise ValueError(f"record_episode needs an env made with render_mode='rgb_array', "
                         f"not {env.render_mode!r}")
    if every < 1:
        raise ValueError(f"every must be >= 1, not {every}")
    ep = Episode()
    obs, info = env.reset(seed=seed)
    state, done, reward, terminated = None, False, 0.0, False

    def keep(last: bool = False) -> None:
        if ep.length % every == 0 or last:
            parts = [f"step {ep.length}", f"return {ep.total_return:.0f}"]
            if info.get("horizon"):
                parts.append(f"horizon {info['horizon']}")
            if np.isfinite(info.get("entropy", np.nan)):
                parts.append(f"entropy {info['entropy']:.2f}")
            ep.frames.append(np.asarray(env.render()))
            ep.captions.append("  ".join(parts))

    log = landing.LandingLog(env) if landing.is_lunar_lander(env) else None
    keep()
    while not done and (max_steps is None or ep.length < max_steps):
        action, state = agent.predict(obs, state=state, episode_start=np.array([ep.length == 0]),
                                      deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)
        ep.total_return += float(reward)
        ep.length += 1
        done = terminated or truncated
        if log is not None:
            log.step(ep.length, terminated, truncated)
        keep(last=done)
    # the tables' reading: LunarLander landed (thesis_lib.agents.landing), else the env's
    ep.success = bool(done) and (log.outcome()["landed"] if log is not None
                                 else succeeded(float(reward), terminated, info))
    return ep


def with_band(frame: np.ndarray, caption: str, width: int = GIF_WIDTH) -> np.ndarray:
    """``frame`` shrunk to at most ``width`` pixels wide, under a dark band that holds
    ``caption`` in white."""
    from PIL import Image, ImageDraw

    img = Image.fromarray(np.asarray(frame, dtype=np.uint8))
    if img.width > width:
        img = img.resize((width, max(1, round(img.height * width / img.width))))
    out = Image.new("RGB", (img.width, img.height + BAND), (30, 30, 30))
    out.paste(img.convert("RGB"), (0, BAND))
    ImageDraw.Draw(out).text((4, 2), caption, fill=(255, 255, 255))
    return np.asarray(out)


def write_gif(episode: Episode, path: str | Path, fps: int = 25,
              max_frames: int = MAX_FRAMES) -> Path:
    """Write ``episode`` as a looping GIF at ``path``, each frame with its caption on a band;
    at most ``max_frames`` of its frames, evenly spaced, the first and last among them."""
    captions = list(episode.captions) + [""] * (len(episode.frames) - len(episode.captions))
    n = len(episode.frames)
    keep = sorted(set(np.linspace(0, n - 1, min(n, max_frames)).round().astype(int))) if n else []
    return save_gif([with_band(episode.frames[i], captions[i]) for i in keep], path, fps=fps)


def watchable(run: TrainingRun) -> Watchable:
    """The agent and env of a finished ``run``, as the study behind its trainer says to fly it
    (the study's ``artefacts.WATCHERS``, collected by the registry). The agent is loaded
    from its checkpoint (``run.train`` loads a finished run); the env is the one it trained
    in, rendering ``rgb_array``. A kind without a renderer: ValueError."""
    from thesis_lib.workbook.registry import WATCHERS

    if (watch := WATCHERS.get(run.fn)) is None:
        raise ValueError(f"{run.name}: no renderer for runs trained by {kind(run)}")
    return watch(run)


def kind(run: TrainingRun) -> str:
    """What trains ``run``: its function's dotted name."""
    return f"{run.fn.__module__}.{run.fn.__qualname__}"


def fly(run: TrainingRun, *, seed: int | None = None, noise: float | None = None,
        every: int = 2, max_steps: int | None = None) -> tuple[Episode, str]:
    """Fly ``run``'s agent greedily on one rendered test episode: reset with ``seed``
    (default: its notebook's first test episode's), under observation noise ``noise``
    (default: its chapter's test noise). Returns the episode and a line naming what was
    flown. A run not finished with today's sources: ValueError, and nothing is trained."""
    status = run.status()
    if status.state != "done":
        raise ValueError(f"{run.name} is {status.state}, not finished with today's code: "
                         "train it first (python -m thesis_lib.run for its notebook)")
    w = watchable(run)
    sigma = w.test_noise if noise is None else float(noise)
    seed = w.test_seed if seed is None else int(seed)
    episode = record_episode(w.agent, w.make_env(sigma, seed), seed=seed, every=every,
                             max_steps=max_steps)
    return episode, f"{run.name}, test seed {seed}, noise σ {sigma:g}"


def render(run: TrainingRun, to: Path, **how: Any) -> tuple[Path, str]:
    """:func:`fly` ``run`` (``how``: its keyword arguments) and write the episode as a GIF at
    ``to``; returns the path and a summary of the episode."""
    from thesis_lib.foundation.outputs import atomic_write

    episode, flown = fly(run, **how)
    to.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(to, lambda p: write_gif(episode, p))
    return to, f"{flown}: {episode.summary()}"
