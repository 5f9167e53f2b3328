"""Damaged cache entries heal (thesis_lib.foundation.cache_damage): found, named, set aside,
rebuilt.

Every test damages files it made under ``tmp_path``, never the shared ``data/cache``.
"""

from __future__ import annotations

import dataclasses
import json
import pickle
import warnings
import zipfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import fake_training
import numpy as np
import pytest

import thesis_lib.data.falling_ball as fb
from thesis_lib.data import socnav_rollouts as sr
from thesis_lib.envs.socnav import SOCNAV_V1
from thesis_lib.foundation.cache import CachedRun
from thesis_lib.foundation.cache_damage import DamagedCache, file_damage

OUTPUTS = (".zip", ".monitor.csv")


def _zip(path: Path, size: int = 20_000) -> None:
    """A zip archive like SB3's: a member of incompressible bytes (stored, so a flipped
    byte in the middle lands in a member's data)."""
    data = np.random.default_rng(0).bytes(size)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_STORED) as z:
        z.writestr("policy.pth", data)
        z.writestr("data", b'{"n": 1}')


def _cut(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _flip(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))


def _trained(tmp_path: Path, settings: dict | None = None) -> CachedRun:
    """A finished fake run: a zip and a Monitor-like CSV, as an SB3 run leaves them."""
    run = CachedRun(tmp_path / "sac", settings or {"lr": 1e-3}, ["thesis_lib.foundation.cache"])
    with run.locked():
        assert not run.finished(*OUTPUTS)
        run.begin(OUTPUTS)
        _zip(run.path(".zip"))
        run.path(".monitor.csv").write_text('#{"t_start": 0}\nr,l,t,outcome\n1.0,5,0.1,goal\n')
        run.finish(train_seconds=1.0)
    return run


def _legacy(run: CachedRun) -> None:
    """Make ``run``'s JSON look like one written before digests were recorded."""
    meta = json.loads(run.meta_path.read_text())
    meta.pop("digests", None)  # (none before digests were recorded)
    run.meta_path.write_text(json.dumps(meta))


def _set_aside(stem: Path) -> Path:
    """The one folder a damaged entry at ``stem`` was moved into."""
    found = sorted(stem.parent.glob(f"{stem.name}.damaged-*"))
    assert len(found) == 1, found
    return found[0]


@contextmanager
def _no_warnings() -> Iterator[None]:
    """A :class:`DamagedCache` warning inside the block fails the test."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", DamagedCache)
        yield


DAMAGES: dict[str, tuple[str, Callable[[Path], None]]] = {
    # what is damaged, how, and what the warning says about it
    "zip cut short": (".zip", _cut),
    "zip byte flipped": (".zip", _flip),
    "csv byte flipped": (".monitor.csv", _flip),
    "zip gone": (".zip", Path.unlink),
    "json cut short": (".json", _cut),
    "json not an object": (".json", lambda p: p.write_text("[1, 2]")),
    "json not utf-8": (".json", lambda p: p.write_bytes(b"\xff\xfe" + p.read_bytes())),
}


@pytest.mark.parametrize("damage", DAMAGES)
def test_a_damaged_entry_is_named_set_aside_and_rebuilt(tmp_path, damage):
    run = _trained(tmp_path)
    assert run.finished(*OUTPUTS) and set(run.meta["digests"]) == set(OUTPUTS)
    suffix, hurt = DAMAGES[damage]
    hurt(run.path(suffix))
    with pytest.warns(DamagedCache, match=rf"sac{suffix}.*moved .* to .*sac\.damaged-.*rebuilt"):
        assert not run.finished(*OUTPUTS)
    kept = _set_aside(run.stem)
    assert (kept / "sac.json").exists()  # kept for inspection, with what is still there
    assert all((kept / f"sac{s}").exists() for s in OUTPUTS if s != suffix or damage != "zip gone")
    assert not run.meta_path.exists() and not run.path(".zip").exists()
    with run.locked():  # the caller's normal path trains again
        assert run.begin(OUTPUTS) is False
        _zip(run.path(".zip"), 1_000)
        run.path(".monitor.csv").write_text("retrained\n")
        run.finish()
    with _no_warnings():
        assert run.finished(*OUTPUTS)
    assert _set_aside(run.stem) == kept  # the damaged copy stays


def test_meta_of_a_damaged_json_is_empty_not_an_error(tmp_path):
    run = _trained(tmp_path)
    run.meta_path.write_text('{"key": ')
    assert run.meta == {}
    assert "not valid JSON" in run.damage(*OUTPUTS)


def test_begin_keeps_a_damaged_json_instead_of_overwriting_it(tmp_path):
    run = _trained(tmp_path)
    run.meta_path.write_text("{")
    with pytest.warns(DamagedCache, match="sac.json is not valid JSON"):
        assert run.begin(OUTPUTS, fresh=True) is False
    assert (_set_aside(run.stem) / "sac.json").read_text() == "{"
    assert run.meta["finished"] is False


def test_finish_records_the_outputs_it_is_told_of(tmp_path):
    run = CachedRun(tmp_path / "row", {"task": "adding"}, ["thesis_lib.foundation.cache"])
    run.begin()  # declares no outputs
    _zip(run.path(".zip"))
    run.finish(outputs=(".zip",), row={"mse": 0.1})
    assert set(run.meta["digests"]) == {".zip"} and run.meta["row"] == {"mse": 0.1}
    _flip(run.path(".zip"))
    with pytest.warns(DamagedCache, match=r"row\.zip differs"):
        assert not run.finished()


def test_a_finished_run_begun_again_is_no_longer_finished(tmp_path):
    """An output it did not record went missing: it trains again, and until it finishes its
    JSON must not claim the old digests."""
    run = CachedRun(tmp_path / "m", {"lr": 1e-3}, ["thesis_lib.foundation.cache"])
    run.begin()
    run.path(".pt").write_text("weights")
    run.finish()
    run.path(".pt").unlink()
    with _no_warnings():
        assert not run.finished(".pt")
    assert run.begin((".pt",)) is False and run.meta["finished"] is False


def test_another_key_is_no_damage(tmp_path):
    _trained(tmp_path)
    other = CachedRun(tmp_path / "sac", {"lr": 1e-2}, ["thesis_lib.foundation.cache"])
    with _no_warnings():
        assert not other.finished(*OUTPUTS)
    assert not list(tmp_path.glob("*.damaged-*"))


@pytest.mark.parametrize("damage", [_cut, _flip])
def test_an_older_entry_without_digests_has_its_zip_checked(tmp_path, damage):
    run = _trained(tmp_path)
    _legacy(run)
    damage(run.path(".zip"))
    with pytest.warns(DamagedCache, match=r"sac\.zip"):
        assert not run.finished(*OUTPUTS)
    assert (_set_aside(run.stem) / "sac.zip").exists()


def test_an_intact_older_entry_stays_finished(tmp_path):
    """The store of hours of training was written without digests: it must stay valid."""
    run = _trained(tmp_path)
    _legacy(run)
    with _no_warnings():
        assert run.finished(*OUTPUTS)
    assert run.path(".zip").exists() and not list(tmp_path.glob("*.damaged-*"))


def test_an_older_torch_checkpoint_is_checked_as_a_zip(tmp_path):
    torch = pytest.importorskip("torch")
    run = CachedRun(tmp_path / "gru", {"epochs": 1}, ["thesis_lib.foundation.cache"])
    run.begin((".pt",))
    torch.save({"w": torch.zeros(2_000)}, run.path(".pt"))
    run.finish()
    _legacy(run)
    with _no_warnings():
        assert run.finished(".pt")
    _cut(run.path(".pt"))
    with pytest.warns(DamagedCache, match=r"gru\.pt is not a readable zip"):
        assert not run.finished(".pt")


def _parts(run: CachedRun) -> None:
    run.parts.mkdir(parents=True, exist_ok=True)
    _zip(run.parts / "part_100_steps.zip")
    (run.parts / "part_replay_buffer_100_steps.pkl").write_bytes(
        pickle.dumps({"obs": np.zeros((50, 4))}, protocol=pickle.HIGHEST_PROTOCOL))
    (run.parts / "part_monitor_100_steps.csv").write_text("r,l\n")


@pytest.mark.parametrize("part,damage", [("part_100_steps.zip", _cut),
                                         ("part_100_steps.zip", _flip),
                                         ("part_replay_buffer_100_steps.pkl", _cut)])
def test_damaged_parts_are_set_aside_and_the_run_starts_afresh(tmp_path, part, damage):
    run = CachedRun(tmp_path / "sac", {"lr": 1e-3}, ["thesis_lib.foundation.cache"])
    run.begin(OUTPUTS)
    _parts(run)
    (run.parts / ".part_200_steps.zip.x.tmp").write_bytes(b"PK\x03\x04 killed mid-write")
    with _no_warnings():
        assert run.begin(OUTPUTS) is True  # intact (a stale temporary file is no part)
    damage(run.parts / part)
    with pytest.warns(DamagedCache, match=rf"{part}.*sac_parts.damaged-.*rebuilt"):
        assert run.begin(OUTPUTS) is False
    kept = _set_aside(run.parts)
    assert (kept / part).exists() and not run.parts.exists()
    assert run.meta["key"] == run.key and run.meta["finished"] is False


def test_file_damage_trusts_files_it_cannot_check(tmp_path):
    csv = tmp_path / "a.csv"
    csv.write_text("x\n1\n")
    legacy_pt = tmp_path / "old.pt"
    legacy_pt.write_bytes(pickle.dumps([1, 2], protocol=2))  # torch's legacy format
    stand_in = tmp_path / "epoch.ckpt"
    stand_in.write_text("half")  # a test's stand-in for a checkpoint
    assert file_damage(csv) is None and file_damage(legacy_pt) is None
    assert file_damage(stand_in) is None
    empty = tmp_path / "m.zip"
    empty.write_bytes(b"")
    assert "not a readable zip" in file_damage(empty)


# ----- the rollout caches ---------------------------------------------------------------------
FB_SPEC = fb.FallingBallSpec(episodes=30, subset=22, test_episodes=5)
SOCNAV_SPEC = sr.RolloutSpec(config=dataclasses.replace(
    SOCNAV_V1, n_humans=(1, 1), max_humans=1, n_tables=0, n_plants=0).as_dict(), episodes=2)


def _fb(cache: Path) -> tuple[Path, np.ndarray]:
    data = fb.load(FB_SPEC, cache_dir=cache)
    return data.path, data.dataset("balanced")


def _socnav(cache: Path) -> tuple[Path, np.ndarray]:
    data = sr.load(SOCNAV_SPEC, cache_dir=cache)
    return data.path, data.obs


LOADERS = {"falling_ball": _fb, "socnav_rollouts": _socnav}


@pytest.mark.parametrize("legacy", [False, True], ids=["digests", "older entry"])
@pytest.mark.parametrize("damage", [_cut, _flip], ids=["cut short", "byte flipped"])
@pytest.mark.parametrize("loader", LOADERS)
def test_a_damaged_rollout_archive_is_named_set_aside_and_rebuilt(tmp_path, loader, damage,
                                                                   legacy):
    load = LOADERS[loader]
    path, first = load(tmp_path)
    if legacy:
        meta = json.loads(path.with_suffix(".json").read_text())
        meta.pop("digests", None)  # (none before digests were recorded)
        path.with_suffix(".json").write_text(json.dumps(meta))
    damage(path)
    with pytest.warns(DamagedCache, match=rf"{path.name}.*moved.*rebuilt"):
        again, second = load(tmp_path)
    np.testing.assert_array_equal(first, second)
    assert again == path and (_set_aside(path.with_suffix("")) / path.name).exists()
    with _no_warnings():
        assert load(tmp_path)[0] == path  # rebuilt and intact: read from the cache again


# ----- the training stage -----------------------------------------------------------------
def test_the_training_stage_sees_a_damaged_run_as_not_done(tmp_path):
    """``TrainingRun.status`` reads only: a damaged run is ``damaged``, naming the file (a
    damaged JSON is no crash), and training it sets it aside and trains again."""
    run = fake_training.declare(0, {"steps": 20, "fail": False, "step_seconds": 0.0}, tmp_path)
    result = run.train()
    assert run.status().state == "done"
    _flip(run.checkpoint)
    st = run.status()
    assert st.state == "damaged" and run.checkpoint.name in st.problem
    assert not list(tmp_path.glob("*.damaged-*"))
    with pytest.warns(DamagedCache):
        assert run.train() == result
    assert run.status().state == "done"
    run.stem.with_suffix(".json").write_text("{")
    assert run.status().state == "damaged"
