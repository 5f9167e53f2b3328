"""Faults around the batch runner (issue 20): scheduler problems end in bounded time with
exit 2, no notebook outlives its runner, damaged manifest records and outputs rerun, and
bad command-line input is refused before anything is written."""

from __future__ import annotations

import fcntl
import http.server
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from fake_notebooks import batch_command, notebook_processes, sleeper_registry

from thesis_lib import run as cli
from thesis_lib.batch import lease, runner
from thesis_lib.batch.cluster import SchedulerError, check_address, connect
from thesis_lib.batch.execute import STAGING, Stopped, execute, run_child
from thesis_lib.batch.manifest import DAMAGED, Manifest, digest
from thesis_lib.foundation.params import SEED_LIMIT, ParameterError, validate
from thesis_lib.foundation.paths import REPO_ROOT

pytestmark = pytest.mark.timeout(300)


def _files(root: Path) -> list[Path]:
    return sorted(p for p in root.rglob("*")) if root.exists() else []


# ----- the scheduler ---------------------------------------------------------------------------
@pytest.mark.parametrize("address", ["foo", "tcp://", "tcp://host", "tcp://host:0",
                                     "tcp://host:99999", "http://host:8786", ""])
def test_a_malformed_scheduler_address_is_named(address):
    with pytest.raises(SchedulerError, match="tcp://HOST:PORT"):
        check_address(address)


def test_a_bare_host_and_port_is_tcp():
    assert check_address(" 10.0.0.5:8786 ") == "tcp://10.0.0.5:8786"


@pytest.fixture
def http_port():
    """An HTTP server: something that listens but is no Dask scheduler."""
    class Quiet(http.server.BaseHTTPRequestHandler):
        def log_message(self, *args):  # the Dask handshake it refuses is no news
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Quiet)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    yield server.server_address[1]
    server.shutdown()


def test_a_port_that_is_no_dask_scheduler_ends_in_bounded_time(http_port):
    t0 = time.monotonic()
    with pytest.raises(SchedulerError, match="cannot reach the Dask scheduler"):
        connect(f"tcp://127.0.0.1:{http_port}", timeout=2)
    assert time.monotonic() - t0 < 10


def test_a_scheduler_without_workers_is_named():
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=0, processes=False, dashboard_address=None) as cluster:
        t0 = time.monotonic()
        with pytest.raises(SchedulerError, match="has no workers.*dask worker"):
            connect(cluster.scheduler_address, timeout=2)
        assert time.monotonic() - t0 < 10


def test_cli_scheduler_faults_exit_2_and_write_nothing(tmp_path, http_port, capsys):
    for address in ("foo", f"tcp://127.0.0.1:{http_port}"):
        out = tmp_path / "out"
        rc = cli.main(["--only", "table_7_1", "--out", str(out), "--scheduler", address,
                       "--connect-timeout", "2", "--quiet"])
        err = capsys.readouterr().err
        assert rc == 2 and "scheduler" in err and len(err) < 1000, err
        assert _files(out) == []  # no lock, no staging, no manifest


# ----- the lease: no task outlives its batch --------------------------------------------------
def _holder(lock: Path) -> subprocess.Popen:
    """Another process that takes the batch lock and writes its token, then sleeps."""
    code = ("import fcntl, sys, time\nfrom pathlib import Path\n"
            "from thesis_lib.batch import lease\n"
            f"fh = open({str(lock)!r}, 'a+')\nfcntl.flock(fh, fcntl.LOCK_EX)\n"
            f"held = lease.hold(fh, Path({str(lock.parent)!r}))\n"
            "print(held.token, flush=True)\ntime.sleep(60)\n")
    return subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)


def test_a_lease_ends_with_its_batch_even_under_kill_9(tmp_path):
    proc = _holder(tmp_path / lease.LOCK)
    held = lease.Lease(str(tmp_path / lease.LOCK), proc.stdout.readline().strip())
    assert held.alive()
    assert not lease.Lease(held.lock, "another-token").alive()
    proc.kill()  # kill -9: the token stays in the file, the lock goes with the process
    proc.wait()
    assert (tmp_path / lease.LOCK).read_text().split()[1] == held.token
    assert not held.alive()


def test_a_lease_ends_when_another_batch_takes_over(tmp_path):
    with open(tmp_path / lease.LOCK, "a+") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        first = lease.hold(fh, tmp_path)
        assert first.alive()
        second = lease.hold(fh, tmp_path)
        assert second.alive() and not first.alive()
        lease.release(fh)
        assert not second.alive()


def test_a_child_is_stopped_when_its_lease_ends(tmp_path):
    proc = _holder(tmp_path / lease.LOCK)
    held = lease.Lease(str(tmp_path / lease.LOCK), proc.stdout.readline().strip())
    threading.Timer(0.5, proc.kill).start()
    t0 = time.monotonic()
    with open(tmp_path / "log", "w") as log, pytest.raises(Stopped, match="gone"):
        run_child([sys.executable, "-c", "import time; time.sleep(60)"], dict(os.environ),
                  log, held)
    assert time.monotonic() - t0 < 15


def test_a_task_of_an_ended_batch_writes_nothing(tmp_path):
    task = runner.plan("smoke", tmp_path, only=["table_7_1"]).tasks[0]
    with pytest.raises(Stopped):
        execute(task, lease=lease.Lease(str(tmp_path / "smoke" / lease.LOCK), "gone"))
    assert _files(tmp_path) == []


# ----- the runner's processes, killed or stopped ---------------------------------------------
def _batch(tmp_path: Path, out: Path, scheduler: str | None = None) -> subprocess.Popen:
    """A runner process for the sleeper notebook, in a session of its own."""
    return subprocess.Popen(batch_command(tmp_path, out, scheduler), cwd=REPO_ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)


def _wait_for_staging(out: Path, proc: subprocess.Popen) -> None:
    staging = out / "smoke" / STAGING
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and not (staging.exists() and any(staging.iterdir())):
        assert proc.poll() is None, "the batch ended before its notebook started"
        time.sleep(0.2)
    assert any(staging.iterdir()), "the notebook never started"
    time.sleep(2)  # the notebook's kernel is up


def _nothing_left(out: Path, wait_s: float, stage_kept: bool) -> None:
    """No notebook process of ``out`` is left, and none stages or swaps in anything later.
    A runner killed with -9 cannot clean its staging folder (``stage_kept``): the next batch
    drops it."""
    staging = out / "smoke" / STAGING
    deadline = time.monotonic() + wait_s
    # the runner's (or the Dask task's) clean-up may end a moment after its notebook's
    # processes: wait for both, then watch that nothing moves
    while time.monotonic() < deadline and (notebook_processes(out)
                                           or bool(_files(staging)) != stage_kept):
        time.sleep(0.5)
    assert notebook_processes(out) == []
    before = _files(staging)
    time.sleep(3)  # a notebook left running would now swap its result in or stage again
    assert not (out / "smoke" / "sleeper").exists()
    assert _files(staging) == before
    assert bool(before) == stage_kept and not any(p.name == "table.csv" for p in before)


def test_kill_9_of_the_runner_alone_leaves_no_notebook_running(tmp_path):
    out = tmp_path / "out"
    proc = _batch(tmp_path, out)
    _wait_for_staging(out, proc)
    os.kill(proc.pid, signal.SIGKILL)  # its pid only, not its group
    proc.wait()
    _nothing_left(out, wait_s=10, stage_kept=True)
    # ... and the next batch starts at once (the lock went with the runner)
    assert runner.plan("smoke", out, registry=sleeper_registry(tmp_path, 0)).tasks


def test_sigterm_stops_notebooks_running_on_dask(tmp_path):
    from dask.distributed import LocalCluster

    out = tmp_path / "out"
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        proc = _batch(tmp_path, out, cluster.scheduler_address)
        _wait_for_staging(out, proc)
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=60) != 0
        _nothing_left(out, wait_s=20, stage_kept=False)


# ----- the manifest and the outputs -----------------------------------------------------------
def _good(artefact: str) -> dict:
    return {"artefact": artefact, "status": "ok", "cache_key": "k", "params": {},
            "seconds": 1.0, "outputs": ["table.csv"], "digests": {}}


def test_a_damaged_record_is_set_aside_and_only_it_reruns(tmp_path):
    runs = {"good": _good("good"), "list": [1, 2], "missing": {"artefact": "missing"},
            "typed": {**_good("typed"), "seconds": "1.0"}, "moved": _good("elsewhere"),
            "status": {**_good("status"), "status": "done"}}
    training = {"r": {"run": "r", "status": "ok", "seconds": 2.0}, "bad": "x"}
    (tmp_path / "manifest.json").write_text(json.dumps({"runs": runs, "training": training}))
    with pytest.warns(UserWarning, match="5 damaged record"):
        m = Manifest(tmp_path)
    assert set(m.runs) == {"good"} and set(m.training) == {"r"}
    kept = json.loads((tmp_path / DAMAGED).read_text())
    assert {k["key"] for k in kept} == {"list", "missing", "typed", "moved", "status", "bad"}
    assert all(k["problem"] for k in kept)
    m.save()  # the next load is clean
    Manifest(tmp_path)


def test_a_damaged_output_is_not_served_from_cache(tmp_path):
    assert runner.run("smoke", tmp_path, only=["table_7_1"], quiet=True) == 0
    folder = tmp_path / "smoke" / "table_7_1"
    assert len(runner.plan("smoke", tmp_path, only=["table_7_1"]).cached) == 1
    rec = json.loads((tmp_path / "smoke" / "manifest.json").read_text())["runs"]["table_7_1"]
    assert rec["digests"]["table.csv"] == digest(folder / "table.csv")
    good = (folder / "table.csv").read_bytes()
    for damage in (lambda: (folder / "table.csv").write_bytes(good[: len(good) // 2]),
                   lambda: (folder / "table.md").write_text(""),
                   lambda: (folder / "table.csv").write_bytes(good.replace(b"0", b"1", 1))):
        snapshot = {p: p.read_bytes() for p in folder.iterdir() if p.is_file()}
        damage()
        assert len(runner.plan("smoke", tmp_path, only=["table_7_1"]).tasks) == 1
        for p, data in snapshot.items():
            p.write_bytes(data)
        assert len(runner.plan("smoke", tmp_path, only=["table_7_1"]).cached) == 1


# ----- command-line input ---------------------------------------------------------------------
def _refused(argv: list[str], capsys, cwd: Path | None = None) -> str:
    before = os.getcwd()
    if cwd:
        os.chdir(cwd)
    try:
        with pytest.raises(SystemExit) as e:
            sys.exit(cli.main(argv))
    finally:
        os.chdir(before)
    err = capsys.readouterr().err
    assert e.value.code == 2, err
    assert 0 < len(err) < 1500, err
    return err


def test_empty_only_is_refused(tmp_path, capsys):
    for only in ("", ",", " , "):
        err = _refused(["--only", only, "--out", str(tmp_path / "o")], capsys)
        assert "--only needs at least one artefact id" in err
    assert _files(tmp_path) == []


def test_bad_out_is_refused_and_nothing_is_written(tmp_path, capsys, monkeypatch):
    (tmp_path / "file").write_text("x")
    assert "--out is empty" in _refused(["--only", "table_7_1", "--out", ""], capsys,
                                        cwd=tmp_path)
    assert "is a file" in _refused(["--only", "table_7_1", "--out", str(tmp_path / "file")],
                                   capsys)
    assert "under a file" in _refused(
        ["--only", "table_7_1", "--out", str(tmp_path / "file" / "sub")], capsys)
    # read-only: as root every folder is writable, so stand in for the permission check
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, m: False if Path(p) == tmp_path else real(p, m))
    assert "permission denied" in _refused(
        ["--only", "table_7_1", "--out", str(tmp_path / "ro")], capsys)
    assert [p.name for p in tmp_path.iterdir()] == ["file"]


def test_a_yaml_alias_bomb_is_refused_in_a_short_message(tmp_path, capsys):
    # "billion laughs": nine levels of nine aliases stand for 9**9 items
    levels = ["&l0 [x, x, x, x, x, x, x, x, x]"] + [
        f"&l{i} [" + ", ".join([f"*l{i - 1}"] * 9) + "]" for i in range(1, 9)]
    err = _refused(["--only", "fig_3_2", "--out", str(tmp_path), "-p",
                    f"learning_rates=[{', '.join(levels)}]"], capsys)
    assert "anchors and aliases" in err
    assert _files(tmp_path) == []


def test_a_parameter_name_must_be_a_name(tmp_path, capsys):
    for text in ("=1", "x" * 100_000 + "-y=1", "a b=1"):
        assert "-p takes NAME=VALUE" in _refused(["--out", str(tmp_path), "-p", text], capsys)
    assert _files(tmp_path) == []


def test_floats_are_floats_inside_lists_too():
    assert cli.yaml_value("[1e-3, 0.1, 2E+2, -3e-1]") == [0.001, 0.1, 200.0, -0.3]
    assert cli.yaml_value("1e-3") == 0.001 and cli.yaml_value("{a: [1e-2]}") == {"a": [0.01]}
    assert cli.yaml_value("[1, x, true]") == [1, "x", True]  # the rest as YAML reads it
    p = runner.plan("smoke", Path("/nonexistent"), only=["fig_3_2"],
                    extra={"learning_rates": cli.yaml_value("[1e-3, 0.1]")})
    assert p.tasks[0].params["learning_rates"] == [0.001, 0.1]


@pytest.mark.parametrize("seed", [2**64, 2**64 + 1, SEED_LIMIT, -1])
def test_seeds_a_notebook_cannot_use_are_refused(seed):
    with pytest.raises(ParameterError, match="seeds"):
        validate({"seeds": [seed]})


def test_the_largest_seed_is_accepted():
    assert validate({"seeds": [SEED_LIMIT - 1]})["seeds"] == [SEED_LIMIT - 1]


def test_cli_refuses_huge_seeds(tmp_path, capsys):
    err = _refused(["--only", "table_7_1", "--out", str(tmp_path), "--seeds",
                    str(2**64)], capsys)
    assert "seeds must be below" in err and _files(tmp_path) == []


@pytest.mark.skipif(__import__("torch").cuda.is_available(), reason="this machine has CUDA")
def test_a_device_this_machine_lacks_is_refused_unless_a_cluster_runs_it(tmp_path, capsys):
    err = _refused(["--only", "table_7_1", "--out", str(tmp_path), "--device", "cuda:0"],
                   capsys)
    assert "no CUDA device" in err and _files(tmp_path) == []
    # a cluster's workers may have the GPU this machine lacks: their notebooks check it
    assert runner.plan("smoke", tmp_path, only=["table_7_1"], device="cuda:0",
                       device_here=False).tasks


# ----- kernels started side by side ----------------------------------------------------------
def test_kernels_started_side_by_side_talk_over_unix_sockets(tmp_path):
    """Over TCP, kernels started at once race for the ports each picked and a loser dies
    before its first reply ("Address already in use"); over ``ipc`` there are no ports.
    Each kernel's sockets lie in a folder of its own, gone once its notebook has run."""
    import csv

    reg = sleeper_registry(tmp_path, seconds=0, n=4)
    assert runner.run("smoke", tmp_path / "out", registry=reg, jobs=4, quiet=True) == 0
    folders = set()
    for a in reg:
        with open(tmp_path / "out" / "smoke" / a.id / "table.csv") as f:
            (row,) = list(csv.DictReader(f))
        assert row["transport"] == "ipc", (a.id, row)
        folder = Path(row["ip"]).parent
        assert folder.name.startswith("tw-kernel-") and not folder.exists(), row
        folders.add(folder)
    assert len(folders) == len(reg)  # no two kernels share a socket's path
