"""A damaged dataset is refused where it is checked: ``data status`` and the runner's
pre-flight (which ``workbook.start`` runs too); and repeated checks stay cheap (a ``stat``
per file, thanks to the ``.verified.json`` memo) until a file's size or mtime changes.

Every test builds a tiny fake MNIST in ``tmp_path`` and pins its checksums there; the shared
``data/cache`` is never read or written.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from thesis_lib import run as run_cli
from thesis_lib.batch import runner
from thesis_lib.data import idx, mnist, verified
from thesis_lib.data.__main__ import main as data_main
from thesis_lib.foundation.params import ParameterError
from thesis_lib.workbook.registry import REGISTRY

IMAGES = "train-images-idx3-ubyte"
HOUR_NS = 3600 * 10**9


@pytest.fixture
def cache(tmp_path, monkeypatch) -> Path:
    """A cache root holding a tiny MNIST and Fashion-MNIST, their checksums pinned, the
    files dated an hour ago (fetched a while back), and the default root pointed here."""
    rng = np.random.default_rng(0)
    for name in mnist.NAMES:
        labels = np.repeat(np.arange(10, dtype=np.uint8), 3)
        arrays = {
            IMAGES: rng.integers(0, 256, (len(labels), 28, 28), dtype=np.uint8),
            "train-labels-idx1-ubyte": labels,
            "t10k-images-idx3-ubyte": rng.integers(0, 256, (10, 28, 28), dtype=np.uint8),
            "t10k-labels-idx1-ubyte": np.arange(10, dtype=np.uint8),
        }
        folder = tmp_path / name
        folder.mkdir()
        sums = {}
        for stem, a in arrays.items():
            path = idx.write_idx(folder / stem, a)
            sums[stem] = idx.content_sha256(path)
            st = path.stat()
            os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns - HOUR_NS))
        monkeypatch.setitem(mnist.SHA256, name, sums)
    monkeypatch.setattr(mnist, "CACHE_DIR", tmp_path)  # what the runner's pre-flight reads
    return tmp_path


def overwrite(path: Path, offset: int = 100, n: int = 500) -> None:
    """Overwrite ``n`` bytes in place (same size), as the issue's 50k bytes of an MNIST copy."""
    with open(path, "r+b") as f:
        f.seek(offset)
        old = f.read(n)
        f.seek(offset)
        f.write(bytes(255 - b for b in old))


@pytest.fixture
def hashes(monkeypatch) -> list[str]:
    """The names of the files hashed in full, in order (``idx.content_sha256`` counted)."""
    calls: list[str] = []
    real = idx.content_sha256

    def counted(path):
        calls.append(Path(path).name)
        return real(path)

    monkeypatch.setattr(idx, "content_sha256", counted)
    return calls


# ----- what a check finds --------------------------------------------------------------------

def test_a_damaged_file_is_named_with_the_fix(cache):
    assert verified.check("mnist", cache).ok
    overwrite(cache / "mnist" / IMAGES)
    state = verified.check("mnist", cache)
    assert not state.ok and state.damaged == (IMAGES,)
    text = state.problem()
    assert f"mnist in {cache / 'mnist'}/ is damaged: {IMAGES} does not match" in text
    assert "python -m thesis_lib.data fetch mnist" in text
    assert verified.check("fashion_mnist", cache).ok  # untouched


def test_a_damaged_file_is_caught_without_any_memo(cache):
    overwrite(cache / "mnist" / IMAGES)
    assert verified.check("mnist", cache).damaged == (IMAGES,)


def test_missing_files_are_a_problem_but_no_damage(tmp_path):
    state = verified.check("mnist", tmp_path)
    assert state.files is None and state.damaged == () and not state.ok
    assert "fetch mnist" in state.problem() and "missing from" in state.status_line()


def test_a_truncated_gzip_file_is_refused_not_crashed_on(cache):
    path = cache / "mnist" / IMAGES
    gz = idx.write_idx(path.with_name(IMAGES + ".gz"), idx.read_idx(path))
    path.unlink()
    gz.write_bytes(gz.read_bytes()[:-40])
    state = verified.check("mnist", cache)
    assert state.damaged == (IMAGES + ".gz",) and "is damaged" in state.problem()


# ----- the memo -----------------------------------------------------------------------------

def test_a_second_check_hashes_nothing(cache, hashes):
    assert verified.check("mnist", cache).ok
    assert sorted(hashes) == sorted(mnist.FILES.values())
    memo = json.loads((cache / "mnist" / verified.MEMO_NAME).read_text())
    st = (cache / "mnist" / IMAGES).stat()
    assert memo[IMAGES] == {"size": st.st_size, "mtime_ns": st.st_mtime_ns,
                            "sha256": mnist.SHA256["mnist"][IMAGES]}
    hashes.clear()
    assert verified.check("mnist", cache).ok
    assert hashes == []


def test_a_new_mtime_forces_a_rehash_of_that_file_only(cache, hashes):
    assert verified.check("mnist", cache).ok
    hashes.clear()
    path = cache / "mnist" / IMAGES
    st = path.stat()
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 1))  # `touch`: same bytes
    assert verified.check("mnist", cache).ok
    assert hashes == [IMAGES]
    hashes.clear()
    assert verified.check("mnist", cache).ok  # remembered again at its new mtime
    assert hashes == []


def test_damage_after_a_verified_check_is_caught_and_never_remembered(cache, hashes):
    assert verified.check("mnist", cache).ok
    overwrite(cache / "mnist" / IMAGES)  # a write: the mtime moves on
    hashes.clear()
    assert verified.check("mnist", cache).damaged == (IMAGES,)
    assert hashes == [IMAGES]
    assert IMAGES not in verified.read_memo(cache / "mnist")
    assert verified.check("mnist", cache).damaged == (IMAGES,)  # hashed again, still refused


def test_a_full_check_ignores_the_memo(cache, hashes):
    assert verified.check("mnist", cache).ok
    path = cache / "mnist" / IMAGES
    st = path.stat()
    overwrite(path)
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns))  # damage that keeps size and mtime
    assert verified.check("mnist", cache).ok  # the cheap check cannot see it (documented) ...
    assert verified.check("mnist", cache, full=True).damaged == (IMAGES,)  # ... a full one does
    assert data_main(["--root", str(cache), "status", "--full"]) == 1


def test_a_fetch_remembers_what_it_copied(cache, tmp_path, monkeypatch, hashes, capsys):
    offer = tmp_path / "offer"
    offer.mkdir()
    for p in (cache / "mnist").iterdir():
        (offer / p.name).write_bytes(p.read_bytes())
    overwrite(cache / "mnist" / IMAGES)
    monkeypatch.setattr(mnist, "sources", lambda name: [(
        "offer", lambda work: mnist._match_idx_files(sorted(offer.iterdir())))])
    assert data_main(["--root", str(cache), "fetch", "mnist"]) == 0  # replaces the damage
    assert "ok (" in capsys.readouterr().out
    hashes.clear()
    assert verified.check("mnist", cache).ok and hashes == []


def test_an_unwritable_memo_costs_time_not_correctness(cache, monkeypatch, hashes):
    def refuse(*args, **kwargs):
        raise PermissionError("read-only")

    monkeypatch.setattr(verified, "write_json", refuse)
    assert verified.check("mnist", cache).ok and verified.check("mnist", cache).ok
    assert len(hashes) == 8  # every check hashes in full
    (cache / "mnist" / verified.MEMO_NAME).write_text("{not json")
    assert verified.check("mnist", cache).ok  # a malformed memo is ignored


# ----- python -m thesis_lib.data status -----------------------------------------------------

def test_status_exits_1_on_a_damaged_dataset_only(cache, tmp_path, capsys):
    assert data_main(["--root", str(cache), "status"]) == 0
    capsys.readouterr()
    overwrite(cache / "fashion_mnist" / "t10k-labels-idx1-ubyte", offset=8, n=2)
    assert data_main(["--root", str(cache), "status"]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("mnist") and "ok, verified" in out[0]
    assert out[1].startswith("fashion_mnist") and "checksum mismatch" in out[1]
    assert "t10k-labels-idx1-ubyte" in out[1] and "fetch fashion_mnist" in out[1]
    # Nothing there at all (IMDB and PTB have stand-ins, MNIST awaits `fetch`): no error.
    empty = tmp_path / "empty"
    empty.mkdir()
    assert data_main(["--root", str(empty), "status"]) == 0
    assert "missing from" in capsys.readouterr().out


# ----- the runner's pre-flight --------------------------------------------------------------

def test_the_preflight_refuses_a_damaged_dataset_before_compute(cache, tmp_path, capsys):
    table = REGISTRY.get("table_6_8")
    table.validate({"tasks": ["mnist"]})  # verified: accepted
    overwrite(cache / "mnist" / IMAGES)
    with pytest.raises(ParameterError, match=rf"mnist in .* is damaged: {IMAGES}"):
        table.validate({"tasks": ["mnist"]})
    table.validate({"tasks": ["fashion_mnist"]})  # only what the notebook reads counts
    with pytest.raises(ParameterError, match="fetch mnist"):
        runner.plan("smoke", tmp_path / "out", only=["table_6_7"])
    rc = run_cli.main(["--budget", "smoke", "--only", "table_6_8", "-p", 'tasks=["mnist"]',
                       "--out", str(tmp_path / "out"), "--plan"])
    assert rc == 2
    err = capsys.readouterr().err
    assert "nothing was run" in err and IMAGES in err
    assert not (tmp_path / "out" / "smoke").exists()
