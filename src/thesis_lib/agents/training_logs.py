"""What every RL trainer of the workbook leaves beside its run (``sb3_runs.train``,
``dreamer.train_dreamer``, ``adaptive_sac.train_adaptive_sac``, all through the skeleton of
:mod:`thesis_lib.agents.resumable`, which calls these helpers):

- ``<stem>.monitor.csv``: SB3's :class:`~stable_baselines3.common.monitor.Monitor` CSV, one
  row per finished training episode after a JSON header line: ``r`` (return), ``l``
  (length), ``t`` (seconds since that Monitor started) and ``outcome`` (the env's
  ``info["outcome"]`` at the episode's end; :class:`EpisodeOutcome` makes it ``""`` for envs
  that name none). :func:`read_monitor` reads it as ``step, return, length, outcome``.
- ``<stem>_tb/``: a TensorBoard log (SB3's, or the trainer's own ``SummaryWriter``).
- live progress: the skeleton feeds :class:`thesis_lib.foundation.progress.Progress`, a no-op unless
  the runner set ``THESIS_PROGRESS_FILE``.

A resumable part keeps a copy of the Monitor CSV (:func:`monitor_part`, :func:`keep_monitor`);
a run that resumes from the part starts from that copy (:func:`monitored`), so the CSV holds
the episodes finished by the part, then those of the resumed run.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import gymnasium as gym
import pandas as pd
from stable_baselines3.common.monitor import Monitor

from thesis_lib.foundation.cache import CachedRun
from thesis_lib.foundation.outputs import atomic_write

#: The Monitor CSV beside a run's stem (Monitor appends ``.monitor.csv`` to the stem).
MONITOR = ".monitor.csv"
#: The TensorBoard folder beside a run's stem.
TENSORBOARD = "_tb"
#: The ``info`` keys the Monitor writes as columns.
INFO_KEYWORDS = ("outcome",)


class EpisodeOutcome(gym.Wrapper):
    """Sets ``info["outcome"]`` at every episode end (``""`` when the env gives none or
    ``None``), so that a Monitor with ``info_keywords=("outcome",)`` can write it."""

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated or truncated:
            info = {**info, "outcome": info.get("outcome") or ""}
        return obs, reward, terminated, truncated, info


def monitor_part(parts: Path, steps: int | str) -> Path:
    """The copy of the Monitor CSV kept with the part of ``steps`` steps."""
    return Path(parts) / f"part_monitor_{steps}_steps.csv"


def monitored(env: gym.Env, run: CachedRun, resume_from: Path | None = None) -> Monitor:
    """``env`` in :class:`EpisodeOutcome` and a Monitor writing ``<stem>.monitor.csv``: a
    new file, or (``resume_from``, a :func:`monitor_part`) that part's copy, appended to."""
    if resume_from is not None:
        atomic_write(run.path(MONITOR), lambda p: shutil.copyfile(resume_from, p))
    return Monitor(EpisodeOutcome(env), str(run.stem), info_keywords=INFO_KEYWORDS,
                   override_existing=resume_from is None)


def keep_monitor(run: CachedRun, dest: Path) -> None:
    """Copy the Monitor CSV (flushed after every row) to ``dest``, atomically."""
    atomic_write(dest, lambda p: shutil.copyfile(run.path(MONITOR), p))


def stop_monitor(monitor: Monitor) -> None:
    """Close the Monitor's file; episodes after this (a caller training on) are not written."""
    if monitor.results_writer is not None:
        monitor.results_writer.close()
        monitor.results_writer = None


def fresh_tensorboard(run: CachedRun) -> Path:
    """The TensorBoard folder of a run that starts from scratch, emptied."""
    folder = run.path(TENSORBOARD)
    shutil.rmtree(folder, ignore_errors=True)
    return folder


def read_monitor(path: Path) -> pd.DataFrame:
    """A Monitor CSV as ``step, return, length, outcome``; ``step`` is the cumulative
    length. After a resume the episode the part cut short is not in the CSV, so later
    steps lag the model's step count by that episode's steps before the part."""
    rows = pd.read_csv(path, skiprows=1, keep_default_na=False)  # line 1: the JSON header
    length = rows["l"].astype(int)
    return pd.DataFrame({"step": length.cumsum(), "return": rows["r"].astype(float),
                         "length": length, "outcome": rows["outcome"].astype(str)})


def close_logger(model: Any) -> None:
    """Write what an SB3 model's logger recorded since its last dump (SB3 dumps every few
    episodes, not at the end) and close it (flushing its TensorBoard events)."""
    try:
        logger = model.logger
    except AttributeError:  # learn never configured one
        return
    logger.dump(model.num_timesteps)
    logger.close()
