"""Where a declared run stands (:meth:`TrainingRun.status`): the step it resumes from counts
only a complete part, and damage reads as ``damaged``, naming the file, not as ``todo``."""

from __future__ import annotations

import pickle
import zipfile
from pathlib import Path

import fake_training
import pytest

from thesis_lib.foundation.training_runs import TrainingRun, _part_steps

COUNTER = {"steps": 200, "fail": True, "step_seconds": 0.0}


def _partial(tmp_path: Path) -> TrainingRun:
    """A counter run that failed half-way: its JSON names today's key, its parts folder is
    emptied for the test to fill."""
    run = fake_training.declare(0, COUNTER, tmp_path)
    with pytest.raises(RuntimeError, match="deliberate"):
        run.train()
    parts = _parts(run)
    for f in parts.iterdir():
        f.unlink()
    return run


def _parts(run: TrainingRun) -> Path:
    return run.stem.with_name(run.stem.name + "_parts")


def _zip(path: Path) -> None:
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("data", "model")


def _adaptive_part(parts: Path, steps: int, without: str | None = None) -> None:
    """The files of an adaptive-SAC part (``agents.resumable``'s order: the Monitor CSV's
    copy, then the model, the replay buffer and the trainer's state), less ``without``."""
    files = {"monitor": parts / f"part_monitor_{steps}_steps.csv",
             "model": parts / f"part_{steps}_steps.zip",
             "buffer": parts / f"part_replay_buffer_{steps}_steps.pkl",
             "state": parts / f"part_{steps}_steps.pt"}
    for name, path in files.items():
        if name == without:
            continue
        if name == "model":
            _zip(path)
        elif name == "buffer":
            path.write_bytes(pickle.dumps([1, 2, 3]))
        else:
            path.write_text("t,r\n")


def test_a_part_short_of_a_file_is_no_resume_point(tmp_path):
    """A full disk while part 120 was written left it without its ``.pt``: the run resumes
    (``agents.resumable.newest_part``) from part 90, and its status says 90, not 120."""
    run = _partial(tmp_path)
    parts = _parts(run)
    _adaptive_part(parts, 90)
    _adaptive_part(parts, 120, without="state")
    (parts / ".part_150_steps.zip.x1y2.tmp").write_bytes(b"PK")  # an interrupted write
    st = run.status()
    assert (st.state, st.steps) == ("partial", 90)
    _adaptive_part(parts, 120)  # now whole
    assert run.status().steps == 120


def test_only_a_monitor_copy_is_no_part(tmp_path):
    run = _partial(tmp_path)
    (_parts(run) / "part_monitor_30_steps.csv").write_text("t,r\n")
    assert run.status().state == "todo"


def test_part_steps_reads_every_trainer_layout(tmp_path):
    stem = tmp_path / "run"
    parts = tmp_path / "run_parts"
    parts.mkdir()
    assert _part_steps(stem) == 0
    for steps in (10, 20):  # DreamerV3: the agent's .pt, the replay buffer's .npz
        (parts / f"part_monitor_{steps}_steps.csv").write_text("")
        (parts / f"part_{steps}_steps.pt").write_text("")
    (parts / "part_replay_buffer_10_steps.npz").write_text("")
    assert _part_steps(stem) == 10  # 20 lacks its buffer
    counter = tmp_path / "counter_parts"  # the test counter: one file a part
    counter.mkdir()
    for steps in (10, 20):
        (counter / f"part_{steps}_steps.json").write_text("{}")
    assert _part_steps(tmp_path / "counter") == 20


def test_a_truncated_checkpoint_reads_damaged_naming_it(tmp_path):
    run = fake_training.declare(0, {"steps": 20, "fail": False, "step_seconds": 0.0},
                                tmp_path)
    run.train()
    assert run.status().state == "done"
    data = run.checkpoint.read_bytes()
    run.checkpoint.write_bytes(data[: len(data) // 2])
    st = run.status()
    assert st.state == "damaged" and run.checkpoint.name in st.problem, st
    assert not list(tmp_path.glob("*.damaged-*"))  # status only reads


def test_a_damaged_part_reads_damaged(tmp_path):
    run = _partial(tmp_path)
    parts = _parts(run)
    _adaptive_part(parts, 90)
    model = parts / "part_90_steps.zip"
    model.write_bytes(model.read_bytes()[:10])
    st = run.status()
    assert st.state == "damaged" and model.name in st.problem, st


def test_an_unreadable_json_reads_damaged(tmp_path):
    run = fake_training.declare(0, {"steps": 20, "fail": False, "step_seconds": 0.0},
                                tmp_path)
    run.train()
    run.stem.with_suffix(".json").write_text("{")
    st = run.status()
    assert st.state == "damaged" and "not valid JSON" in st.problem
