"""Progress a runner reads from outside: a count of steps or of epochs, and the epoch-loop
wrapper of the supervised trainers."""

from __future__ import annotations

from thesis_lib.foundation import progress


def test_an_epoch_loop_counts_each_finished_epoch(tmp_path, monkeypatch):
    path = tmp_path / "p.json"
    monkeypatch.setenv(progress.PROGRESS_ENV, str(path))
    seen = []
    for epoch in progress.epoch_beats(5)(range(2, 5), desc="epochs"):  # resumed at 2
        seen.append((epoch, progress.read(path)["steps"]))
    assert seen == [(2, 2), (3, 3), (4, 4)]  # each epoch starts with the ones before done
    beats = progress.read(path)
    assert (beats["steps"], beats["total"], beats["first"], beats["unit"]) == (5, 5, 2, "epochs")


def test_a_loop_left_early_counts_the_epoch_it_stopped_after(tmp_path, monkeypatch):
    path = tmp_path / "p.json"
    monkeypatch.setenv(progress.PROGRESS_ENV, str(path))
    clocked = []

    def inner(epochs, desc=""):  # e.g. a benchmark's clock: wrapped first
        for e in epochs:
            clocked.append(e)
            yield e

    for epoch in progress.epoch_beats(10, inner)(range(10)):
        if epoch == 3:  # early stopping after epoch 3
            break
    assert progress.read(path)["steps"] == 4 and clocked == [0, 1, 2, 3]


def test_without_the_runner_nothing_is_written(tmp_path, monkeypatch):
    monkeypatch.delenv(progress.PROGRESS_ENV, raising=False)
    assert list(progress.epoch_beats(3)(range(3))) == [0, 1, 2]
    assert not list(tmp_path.iterdir())


def test_steps_are_the_default_unit(tmp_path):
    progress.Progress(10, path=tmp_path / "p.json").close(4)
    assert progress.read(tmp_path / "p.json")["unit"] == "steps"
