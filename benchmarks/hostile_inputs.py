"""Try the workbook as a hostile user would: every case of issue 20, and how many are
refused cleanly.

    python benchmarks/hostile_inputs.py              # every case (a few minutes on 2 cores)
    python benchmarks/hostile_inputs.py -k cli -v    # the cases named *cli*, with details

*Cleanly* means, for bad input: exit code 2 (or the documented exception), a message under
1,500 characters that names the problem, no traceback, and nothing written; for a fault
(a killed or stopped runner, a damaged cache or output): no process left behind, no late or
partial result, and the damage detected, named, set aside and rebuilt. Each case prints one
line; the last line is the count. Exit code 0 when every case is handled cleanly.
"""

from __future__ import annotations

import argparse
import contextlib
import http.server
import io
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "src"), str(ROOT / "tests")]

#: The environment of every child process: this checkout's library, not an installed one.
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(
    [str(ROOT / "src"), str(ROOT / "tests"), *filter(None, [os.environ.get("PYTHONPATH")])])}
CASES: list[tuple[str, Callable[[Path], str]]] = []
FAST_NOTEBOOK = "table_7_1"  # seconds to execute at smoke


def case(name: str) -> Callable:
    def register(fn: Callable[[Path], str]) -> Callable[[Path], str]:
        CASES.append((name, fn))
        return fn
    return register


class Unclean(AssertionError):
    """The case was not handled cleanly; the message says how."""


def expect(ok: bool, detail: str) -> None:
    if not ok:
        raise Unclean(detail)


# ----- helpers -----------------------------------------------------------------------------------
def cli(*args: str, user: str | None = None, cwd: Path = ROOT, timeout: float = 180
        ) -> subprocess.CompletedProcess:
    """``python -m thesis_lib.run ARGS`` (as ``user``'s uid when given and we are root)."""
    cmd = [sys.executable, "-m", "thesis_lib.run", *args]
    if user == "nobody" and os.geteuid() == 0:
        cmd = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", *cmd]
    return subprocess.run(cmd, cwd=cwd, env=ENV, capture_output=True, text=True,
                          timeout=timeout)


def files(root: Path) -> list[Path]:
    return sorted(root.rglob("*")) if root.exists() else []


def refused(proc: subprocess.CompletedProcess, *names: str, out: Path | None = None) -> str:
    """Exit 2, a short message naming ``names``, no traceback, nothing under ``out``."""
    err = proc.stderr.strip()
    expect(proc.returncode == 2, f"exit {proc.returncode}: {err[-300:]}")
    expect("Traceback" not in err, f"a traceback: {err[-300:]}")
    expect(0 < len(err) < 1500, f"a message of {len(err):,} characters")
    for name in names:
        expect(name in err, f"the message does not name {name!r}: {err[:300]}")
    if out is not None:
        expect(files(out) == [], f"it wrote {[str(p) for p in files(out)][:3]}")
    return err.splitlines()[-1][:110]


def raises(fn: Callable[[], object], exc: type[BaseException], *names: str) -> str:
    """``fn()`` raises ``exc`` with a message naming ``names``."""
    try:
        fn()
    except exc as e:
        text = str(e)
        for name in names:
            expect(name in text, f"the message does not name {name!r}: {text[:300]}")
        expect(len(text) < 3000, f"a message of {len(text):,} characters")
        return text.splitlines()[0][:110]
    except Exception as e:  # noqa: BLE001 - the wrong kind is the finding
        raise Unclean(f"{type(e).__name__} instead of {exc.__name__}: {str(e)[:200]}") from None
    raise Unclean(f"accepted: no {exc.__name__}")


@contextlib.contextmanager
def http_server() -> Iterator[int]:
    class Quiet(http.server.BaseHTTPRequestHandler):
        def log_message(self, *args: object) -> None:
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Quiet)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        yield server.server_address[1]
    finally:
        server.shutdown()


def stop_mid_notebook(tmp: Path, sig: int, scheduler: str | None = None) -> str:
    """Start the sleeper notebook's batch, send ``sig`` to the runner's pid alone once the
    notebook runs; then no notebook process may be left and nothing staged or swapped in."""
    from fake_notebooks import batch_command, notebook_processes

    from thesis_lib.batch.execute import STAGING

    out = tmp / "out"
    proc = subprocess.Popen(batch_command(tmp, out, scheduler), cwd=ROOT, env=ENV,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    staging = out / "smoke" / STAGING
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (staging.exists() and any(staging.iterdir())):
        expect(proc.poll() is None, "the batch ended before its notebook started")
        time.sleep(0.2)
    time.sleep(2)
    os.kill(proc.pid, sig)
    proc.wait(timeout=60)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and notebook_processes(out):
        time.sleep(0.5)
    expect(not notebook_processes(out), "a notebook process outlived its runner")
    before = files(staging)
    time.sleep(4)
    expect(files(staging) == before, "something staged after the runner ended")
    expect(not (out / "smoke" / "sleeper").exists(), "a late result was swapped in")
    return f"runner exit {proc.returncode}; no notebook left, nothing swapped in"


def good_run(tmp: Path) -> Path:
    """A finished smoke batch of the fast notebook; its output folder."""
    proc = cli("--only", FAST_NOTEBOOK, "--out", str(tmp), "--quiet")
    expect(proc.returncode == 0, f"the good run failed: {proc.stderr[-300:]}")
    return tmp / "smoke" / FAST_NOTEBOOK


# ----- the runner and its scheduler --------------------------------------------------------------
@case("scheduler/not-a-dask-scheduler")
def _(tmp: Path) -> str:
    with http_server() as port:
        t0 = time.monotonic()
        r = refused(cli("--only", FAST_NOTEBOOK, "--out", str(tmp / "o"), "--scheduler",
                        f"tcp://127.0.0.1:{port}", "--connect-timeout", "5"),
                    "scheduler", out=tmp / "o")
        expect(time.monotonic() - t0 < 60, "it took over a minute")
    return r


@case("scheduler/unroutable")
def _(tmp: Path) -> str:
    return refused(cli("--only", FAST_NOTEBOOK, "--out", str(tmp / "o"), "--scheduler",
                       "tcp://10.255.255.1:8786", "--connect-timeout", "5"), "scheduler",
                   out=tmp / "o")


for _address in ("foo", "tcp://", "tcp://host:99999"):
    @case(f"scheduler/malformed {_address!r}")
    def _(tmp: Path, address: str = _address) -> str:
        return refused(cli("--only", FAST_NOTEBOOK, "--out", str(tmp / "o"), "--scheduler",
                           address), "tcp://HOST:PORT", out=tmp / "o")


@case("scheduler/no-workers")
def _(tmp: Path) -> str:
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=0, processes=True, dashboard_address=None) as c:
        return refused(cli("--only", FAST_NOTEBOOK, "--out", str(tmp / "o"), "--scheduler",
                           c.scheduler_address, "--connect-timeout", "5"), "no workers",
                       out=tmp / "o")


@case("runner/sigterm-with-notebooks-on-dask")
def _(tmp: Path) -> str:
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None) as c:
        return stop_mid_notebook(tmp, signal.SIGTERM, c.scheduler_address)


@case("runner/kill-9-of-its-pid-alone")
def _(tmp: Path) -> str:
    return stop_mid_notebook(tmp, signal.SIGKILL)


for _name, _damage in [("not-an-object", lambda r: [1, 2]),
                       ("missing-field", lambda r: {k: v for k, v in r.items() if k != "status"}),
                       ("wrong-type", lambda r: {**r, "seconds": "fast"})]:
    @case(f"manifest/record-{_name}")
    def _(tmp: Path, damage: Callable = _damage) -> str:
        good_run(tmp)
        path = tmp / "smoke" / "manifest.json"
        data = json.loads(path.read_text())
        data["runs"][FAST_NOTEBOOK] = damage(data["runs"][FAST_NOTEBOOK])
        path.write_text(json.dumps(data))
        proc = cli("--only", FAST_NOTEBOOK, "--out", str(tmp), "--quiet")
        expect(proc.returncode == 0, f"the next batch failed: {proc.stderr[-300:]}")
        expect((tmp / "smoke" / "manifest.damaged.json").exists(), "the record was not kept")
        rec = json.loads(path.read_text())["runs"][FAST_NOTEBOOK]
        expect(rec["status"] == "ok", "the artefact did not rerun")
        return "set aside in manifest.damaged.json; the next batch reran it"


def _cut_table(folder: Path) -> None:
    (folder / "table.csv").write_bytes((folder / "table.csv").read_bytes()[:9])


for _name, _damage in [("truncated-table.csv", _cut_table),
                       ("emptied-table.md", lambda f: (f / "table.md").write_text(""))]:
    @case(f"outputs/{_name}")
    def _(tmp: Path, damage: Callable = _damage) -> str:
        folder = good_run(tmp)
        good = {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}
        damage(folder)
        proc = cli("--only", FAST_NOTEBOOK, "--out", str(tmp), "--quiet")
        expect(proc.returncode == 0 and "cached" not in proc.stderr.split("notebooks in")[0]
               .split(FAST_NOTEBOOK)[-1][:20], f"served from cache: {proc.stderr[-300:]}")
        now = {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}
        expect(now["table.csv"] == good["table.csv"] and now["table.md"] == good["table.md"],
               "the rerun did not restore the outputs")
        return "not served from cache; rerun restored it"


# ----- command-line input ------------------------------------------------------------------------
for _only in ("", ","):
    @case(f"cli/only {_only!r}")
    def _(tmp: Path, only: str = _only) -> str:
        return refused(cli("--only", only, "--out", str(tmp / "o")), "--only", out=tmp / "o")


@case("cli/out-empty")
def _(tmp: Path) -> str:
    return refused(cli("--only", FAST_NOTEBOOK, "--out", "", cwd=tmp), "--out", out=tmp)


@case("cli/out-is-a-file")
def _(tmp: Path) -> str:
    (tmp / "f").write_text("x")
    refused(cli("--only", FAST_NOTEBOOK, "--out", str(tmp / "f")), "is a file")
    expect((tmp / "f").read_text() == "x" and len(files(tmp)) == 1, "it wrote something")
    return "refused: is a file"


@case("cli/out-under-a-file")
def _(tmp: Path) -> str:
    (tmp / "f").write_text("x")
    refused(cli("--only", FAST_NOTEBOOK, "--out", str(tmp / "f" / "sub")), "under a file")
    expect(len(files(tmp)) == 1, "it wrote something")
    return "refused: under a file"


@case("cli/out-read-only")
def _(tmp: Path) -> str:
    ro = tmp / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    tmp.chmod(0o755)
    return refused(cli("--only", FAST_NOTEBOOK, "--out", str(ro / "out"), user="nobody"),
                   "permission denied", out=ro)


@case("cli/yaml-alias-bomb")
def _(tmp: Path) -> str:
    levels = ["&l0 [x, x, x, x, x, x, x, x, x]"] + [
        f"&l{i} [" + ", ".join([f"*l{i - 1}"] * 9) + "]" for i in range(1, 9)]
    return refused(cli("--only", "fig_3_2", "--out", str(tmp / "o"), "-p",
                       f"learning_rates=[{', '.join(levels)}]"), "aliases", out=tmp / "o")


@case("cli/floats-in-a-list")
def _(tmp: Path) -> str:
    proc = cli("--only", "fig_3_2", "--out", str(tmp / "o"), "--plan", "-p",
               "learning_rates=[1e-3, 0.1]")
    expect(proc.returncode == 0, f"refused: {proc.stderr[-300:]}")
    return "accepted as [0.001, 0.1]"


@case("cli/seed-2**64")
def _(tmp: Path) -> str:
    return refused(cli("--only", FAST_NOTEBOOK, "--out", str(tmp / "o"), "--seeds",
                       str(2**64)), "seeds must be below", out=tmp / "o")


@case("cli/device-cuda-without-cuda")
def _(tmp: Path) -> str:
    import torch

    if torch.cuda.is_available():
        return "skipped: this machine has CUDA"
    return refused(cli("--only", FAST_NOTEBOOK, "--out", str(tmp / "o"), "--device",
                       "cuda:0"), "no CUDA device", out=tmp / "o")


# ----- environments ------------------------------------------------------------------------------
NAN, INF = math.nan, math.inf
for _name, _kwargs in [("negative-count", {"n_tables": -1}),
                       ("negative-humans", {"n_humans": (-2, -1)}),
                       ("negative-half-size", {"half_size": -4.0, "spawn_half": -3.5}),
                       ("infinite-dt", {"dt": INF}),
                       ("infinite-speeds", {"human_speed": INF, "v_max": INF}),
                       ("nan-reward", {"goal_reward": NAN}),
                       ("zero-sizes", {"table_size": (0.0, 0.0)}),
                       ("float-max-steps", {"max_steps": 2.5}),
                       ("nan-personal-space", {"personal_space": NAN})]:
    @case(f"env/socnav-{_name}")
    def _(tmp: Path, kwargs: dict = _kwargs) -> str:
        from thesis_lib.envs.socnav import LITE

        return raises(lambda: replace(LITE, **kwargs), ValueError, *kwargs)


@case("env/socnav-misspelt-keyword")
def _(tmp: Path) -> str:
    import gymnasium as gym

    import thesis_lib.envs  # noqa: F401

    return raises(lambda: gym.make("LiteSocNavGym-v0", n_humanz=3), ValueError, "n_humans")


@case("env/socnav-complex-action")
def _(tmp: Path) -> str:
    import numpy as np

    from thesis_lib.envs.socnav import LITE, SocNavEnv

    env = SocNavEnv(LITE)
    env.reset(seed=0)
    return raises(lambda: env.step(np.array([0.1 + 1j, 0.2])), ValueError, "continuous")


@case("env/socnav-discrete-inf-action")
def _(tmp: Path) -> str:
    from thesis_lib.envs.socnav import SOCNAV_V1, SocNavEnv

    env = SocNavEnv(SOCNAV_V1)
    env.reset(seed=0)
    return raises(lambda: env.step(INF), ValueError, "0..3")


@case("env/falling-ball-step-after-truncation")
def _(tmp: Path) -> str:
    from thesis_lib.envs import FallingBallEnv
    from thesis_lib.envs.falling_ball import EPISODE_STEPS

    env = FallingBallEnv()
    env.reset(seed=0)
    for _ in range(EPISODE_STEPS):
        env.step(0)
    return raises(lambda: env.step(0), RuntimeError, "reset()")


@case("env/falling-ball-negative-size")
def _(tmp: Path) -> str:
    from thesis_lib.envs import FallingBallEnv

    return raises(lambda: FallingBallEnv(render_mode="rgb_array", size=-1), ValueError, "size")


# ----- caches and checkpoints --------------------------------------------------------------------
def healed(rebuild: Callable[[], object], damaged: Path) -> str:
    """``rebuild()`` warns once naming ``damaged``, sets it aside and rebuilds it."""
    import warnings

    from thesis_lib.foundation.cache_damage import DamagedCache

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rebuild()
    said = [str(w.message) for w in caught if issubclass(w.category, DamagedCache)]
    expect(len(said) == 1 and damaged.name in said[0], f"warnings: {said or 'none'}")
    kept = list(damaged.parent.glob("*.damaged-*"))
    expect(bool(kept), "nothing was set aside for inspection")
    expect(damaged.exists(), "it was not rebuilt")
    return said[0].splitlines()[0][:110]


def sb3_run(tmp: Path) -> Callable[[], object]:
    import gymnasium as gym

    from thesis_lib.agents import sb3_runs

    return lambda: sb3_runs.train("PPO", lambda: gym.make("CartPole-v1"), 128, 0,
                                  tmp / "ppo.zip", n_steps=64, batch_size=32)


@case("cache/truncated-sb3-checkpoint")
def _(tmp: Path) -> str:
    train = sb3_run(tmp)
    train()
    zipped = (tmp / "ppo.zip").read_bytes()
    (tmp / "ppo.zip").write_bytes(zipped[: len(zipped) // 2])
    return healed(train, tmp / "ppo.zip")


@case("cache/corrupted-sb3-checkpoint-json")
def _(tmp: Path) -> str:
    train = sb3_run(tmp)
    train()
    (tmp / "ppo.json").write_text('{"key": ')
    return healed(train, tmp / "ppo.json")


def _flip_middle(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))


@case("cache/damaged-falling-ball-npz")
def _(tmp: Path) -> str:
    from thesis_lib.data import falling_ball as fb

    spec = fb.FallingBallSpec(episodes=30, subset=22, test_episodes=5)
    path = fb.load(spec, cache_dir=tmp).path
    _flip_middle(path)
    return healed(lambda: fb.load(spec, cache_dir=tmp), path)


@case("cache/damaged-socnav-rollouts-npz")
def _(tmp: Path) -> str:
    from thesis_lib.data import socnav_rollouts as sr
    from thesis_lib.envs.socnav import SOCNAV_V1

    spec = sr.RolloutSpec(config=replace(SOCNAV_V1, n_humans=(1, 1), max_humans=1, n_tables=0,
                                         n_plants=0).as_dict(), episodes=2)
    path = sr.load(spec, cache_dir=tmp).path
    path.write_bytes(path.read_bytes()[:100])
    return healed(lambda: sr.load(spec, cache_dir=tmp), path)


# ----- datasets ----------------------------------------------------------------------------------
def rotted_mnist(tmp: Path) -> Path:
    """A copy of the cached MNIST with 50k bytes of its training images overwritten."""
    from thesis_lib.data import mnist

    files = mnist.cached_files("mnist")
    if files is None:
        raise Unclean("MNIST is not fetched here (python -m thesis_lib.data fetch mnist)")
    copy = tmp / "mnist"
    copy.mkdir()
    for path in files.values():
        shutil.copy2(path, copy / path.name)
    images = next(p for p in copy.iterdir() if p.name.startswith("train-images"))
    with open(images, "r+b") as f:
        f.seek(100_000)
        f.write(bytes(50_000))
    return images


@case("data/bit-rotted-mnist-status-exits-1")
def _(tmp: Path) -> str:
    images = rotted_mnist(tmp)
    proc = subprocess.run([sys.executable, "-m", "thesis_lib.data", "--root", str(tmp),
                           "status"], capture_output=True, text=True, cwd=ROOT, env=ENV)
    expect(proc.returncode == 1, f"exit {proc.returncode}")
    line = next((x for x in proc.stdout.splitlines() if x.startswith("mnist")), "")
    expect("mismatch" in line and images.name in line, f"status said {line!r}")
    return line[:110]


@case("data/bit-rotted-mnist-refused-before-compute")
def _(tmp: Path) -> str:
    from thesis_lib.data import mnist
    from thesis_lib.foundation.params import ParameterError
    from thesis_lib.workbook.registry import REGISTRY

    images = rotted_mnist(tmp)
    real = mnist.CACHE_DIR
    mnist.CACHE_DIR = tmp  # the root the runner's pre-flight reads
    try:
        return raises(lambda: REGISTRY.get("table_6_8").validate({"tasks": ["mnist"]}),
                      ParameterError, images.name, "fetch mnist")
    finally:
        mnist.CACHE_DIR = real


# ----- determinism --------------------------------------------------------------------------------
@case("determinism/table-6-1-future-leak")
def _(tmp: Path) -> str:
    import numpy as np

    from thesis_lib.experiments import ch6_parameters as c

    def leaks(seed: int) -> dict:
        return c.future_leaks(c.probed_bodies(c.classifiers(seed), seed), seed)

    first, again, other = leaks(0), leaks(0), leaks(1)
    expect(all(np.array_equal(first[k], again[k]) for k in first), "seed 0 twice differs")
    expect(any(not np.array_equal(first[k], other[k]) for k in first), "seed 1 is seed 0")
    return f"{len(first)} curves: seed 0 twice identical, seed 1 different"


# ===== issue 36: damaged results in the report and the site, animate's outputs, parameters ====
# (the cases of the faults-surface work; each fails on the code before it)
def _module(module: str, *args: str, user: str | None = None, timeout: float = 180
            ) -> subprocess.CompletedProcess:
    """``python -m MODULE ARGS`` (as ``user``'s uid when given and we are root)."""
    cmd = [sys.executable, "-m", module, *args]
    if user == "nobody" and os.geteuid() == 0:
        cmd = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", *cmd]
    return subprocess.run(cmd, cwd=ROOT, env=ENV, capture_output=True, text=True,
                          timeout=timeout)


def _site_page(tmp: Path, damage: Callable[[Path], None], digests: bool = True
               ) -> tuple[str, Path]:
    """Damage a private copy of published results, build its site with ``make site``'s
    command; the damaged artefact's page and the site."""
    from damaged_results import published_copy

    budget_dir, _, _ = published_copy(tmp, ids=("fig_3_2",), digests=digests)
    damage(budget_dir / "fig_3_2")
    proc = _module("thesis_lib.site", "--budget", "small", "--out", str(tmp))
    expect(proc.returncode == 0, f"exit {proc.returncode}: {proc.stderr[-300:]}")
    expect("Traceback" not in proc.stderr, f"a traceback: {proc.stderr[-300:]}")
    pages = budget_dir / "site"
    page = (pages / "fig_3_2.html").read_text()
    expect("Status: <strong>damaged</strong>" in page, "the artefact is not marked damaged")
    return page, pages


for _name, _bad in [("unknown-field", b'[{"foo": 1}]'), ("invalid-json", b'[{"claim": ')]:
    @case(f"report/claims.json-{_name}-outside-only")
    def _(tmp: Path, bad: bytes = _bad) -> str:
        folder = good_run(tmp)
        (folder / "claims.json").write_bytes(bad)
        proc = cli("--only", "table_4_1", "--out", str(tmp), "--quiet")
        expect(proc.returncode == 0, f"exit {proc.returncode}: {proc.stderr[-300:]}")
        expect("Traceback" not in proc.stderr, f"a traceback: {proc.stderr[-300:]}")
        text = (tmp / "smoke" / "README.md").read_text()
        expect(f"`{FAST_NOTEBOOK}/claims.json`" in text and "**damaged**" in text,
               "the report does not name the damaged file")
        expect("\n## table_4_1\n" in text, "the rest of the report was not built")
        return "report built; the damaged claims.json named"


@case("site/claims.json-unknown-field")
def _(tmp: Path) -> str:
    page, _ = _site_page(tmp, lambda f: (f / "claims.json").write_text('[{"foo": 1}]'),
                         digests=False)
    expect("fig_3_2/claims.json" in page, "the damaged file is not named")
    return "built; fig_3_2 damaged, its claims.json named"


@case("site/truncated-png")
def _(tmp: Path) -> str:
    from damaged_results import truncate

    page, pages = _site_page(tmp, lambda f: truncate(f / "gradient_descent.png"),
                             digests=False)
    expect("fig_3_2/gradient_descent.png" in page, "the truncated figure is not named")
    expect(not (pages / "fig_3_2" / "gradient_descent.png").exists(), "it was copied")
    return "built; the truncated figure named, not copied"


@case("site/figure-the-manifest-lists-missing")
def _(tmp: Path) -> str:
    page, _ = _site_page(tmp, lambda f: (f / "gradient_descent.png").unlink())
    expect("gradient_descent.png</code> is missing" in page, "the missing figure is not named")
    return "built; fig_3_2 damaged, not ok: its figure is missing"


@case("site/symlink-out-of-the-results")
def _(tmp: Path) -> str:
    def link(folder: Path) -> None:
        (folder / "table.csv").unlink()
        (folder / "table.csv").symlink_to("/etc/hostname")

    page, pages = _site_page(tmp, link, digests=False)
    expect(not [p for p in pages.rglob("*") if p.is_symlink()], "a link was copied")
    expect(not (pages / "fig_3_2" / "table.csv").exists(), "the link's target was copied")
    expect("fig_3_2/table.csv</code> is a link" in page, "the link is not named")
    return "built; the link named, nothing it points to copied"


@case("site/sigterm-mid-build-and-a-stale-build-folder")
def _(tmp: Path) -> str:
    from damaged_results import published_copy

    budget_dir, _, _ = published_copy(tmp, ids=("fig_3_2",))
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True).stdout.strip()
    (budget_dir / f".site.building-{dead}").mkdir()  # a kill -9'd build's
    proc = subprocess.Popen([sys.executable, "-m", "thesis_lib.site", "--budget", "small",
                             "--out", str(tmp)], cwd=ROOT, env=ENV,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not [
            p for p in budget_dir.glob(".site.building-*") if not p.name.endswith(dead)]:
        expect(proc.poll() is None, "the build ended before it could be stopped")
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=60)
    hidden = [p.name for p in budget_dir.iterdir() if p.name.startswith(".")]
    expect(hidden == [], f"left behind: {hidden}")
    return f"exit {proc.returncode}; no hidden folder left, the stale one removed"


def _animate(tmp: Path, *args: str, user: str | None = None) -> subprocess.CompletedProcess:
    return _module("thesis_lib.animate", "lunarlander-sac-s0", "--budget", "smoke", "--out",
                   str(tmp / "store"), *args, user=user)


@case("animate/to-an-existing-folder")
def _(tmp: Path) -> str:
    (tmp / "d").mkdir()
    return refused(_animate(tmp, "--to", str(tmp / "d")), "--to", "is a folder",
                   out=tmp / "d")


@case("animate/to-a-read-only-place")
def _(tmp: Path) -> str:
    ro = tmp / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    tmp.chmod(0o755)
    return refused(_animate(tmp, "--to", str(ro / "x.gif"), user="nobody"), "--to",
                   "cannot write in", out=ro)


for _flag, _value in [("--max-steps", "0"), ("--max-steps", "-5"), ("--seed", "-1")]:
    @case(f"animate/{_flag}={_value}")
    def _(tmp: Path, flag: str = _flag, value: str = _value) -> str:
        return refused(_animate(tmp, "--to", str(tmp / "x.gif"), flag, value), flag,
                       out=tmp / "store")


@case("params/table-7-1-resolution-1e-9")
def _(tmp: Path) -> str:
    t0 = time.monotonic()
    r = refused(cli("--only", FAST_NOTEBOOK, "--out", str(tmp / "o"), "-p",
                    "resolution=1e-9"), "resolution", out=tmp / "o")
    expect(time.monotonic() - t0 < 60, "refused only after a minute")
    return r


@case("params/fig-3-2-step-size-1e308")
def _(tmp: Path) -> str:
    return refused(cli("--only", "fig_3_2", "--out", str(tmp / "o"), "-p",
                       "learning_rates=[0.3, 1.0e+308]"), "learning_rates", out=tmp / "o")


@case("params/plain-papermill-20000-step-sizes")
def _(tmp: Path) -> str:
    import yaml

    from thesis_lib.workbook.registry import REGISTRY

    params = tmp / "params.yaml"
    params.write_text(yaml.safe_dump({"learning_rates": [round(1e-4 * (i + 1), 4)
                                                         for i in range(20_000)]}))
    out = tmp / "out"
    proc = subprocess.run([sys.executable, "-m", "papermill", "--no-progress-bar",
                           str(REGISTRY.get("fig_3_2").path), str(tmp / "run.ipynb"),
                           "-f", str(params)], cwd=tmp, capture_output=True, text=True,
                          env={**ENV, "THESIS_OUTPUT_DIR": str(out)}, timeout=300)
    expect(proc.returncode != 0, "papermill ran it")
    expect("ParameterError" in proc.stderr and "at most 12 step sizes" in proc.stderr,
           f"not refused by its parameters: {proc.stderr[-300:]}")
    expect(not out.exists() or files(out) == [], "it wrote results")
    return "refused in workbook.start: at most 12 step sizes"


# ----- faults on the new surface (issue 36): shared stores, lost workers, full disks ------------
# The batch-runner cases of issue 36, in process (the runner's stderr captured), on
# ``fake_training``'s counter runs, whose pace they set.
@contextlib.contextmanager
def batch_here() -> Iterator[io.StringIO]:
    """The runner's stderr, captured; training children and Dask workers import tests/'s
    helpers; a run another batch trains is looked at every 0.2 s."""
    from thesis_lib.batch import training

    saved, poll = os.environ.get("PYTHONPATH"), getattr(training, "WAIT_POLL_S", 2.0)
    os.environ["PYTHONPATH"], training.WAIT_POLL_S = ENV["PYTHONPATH"], 0.2
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err):
            yield err
    finally:
        training.WAIT_POLL_S = poll
        if saved is None:
            os.environ.pop("PYTHONPATH", None)
        else:
            os.environ["PYTHONPATH"] = saved


def shared_roots(tmp: Path) -> tuple[Path, Path, Path]:
    """Output roots ``a`` and ``b`` whose ``.checkpoints/runs`` is one folder (a link)."""
    store = tmp / "store"
    store.mkdir()
    for name in ("a", "b"):
        (tmp / name / ".checkpoints").mkdir(parents=True)
        (tmp / name / ".checkpoints" / "runs").symlink_to(store)
    return tmp / "a", tmp / "b", store


def counter_batch(tmp: Path, out: Path, extra: dict, seed: int = 0, **kwargs: object
                  ) -> Callable[[], dict[str, str]]:
    """A batch of the counter notebook into ``out`` (call it to run it)."""
    from fake_notebooks import counter_artefact

    from thesis_lib.batch import runner
    from thesis_lib.workbook.registry import Registry

    reg = Registry((counter_artefact(tmp),))
    p = runner.plan("smoke", out, registry=reg, extra=extra, seeds=[seed])
    return lambda: runner.execute_plan(p, quiet=True, registry=reg, **kwargs)


def training_record(out: Path, run: str = "counter-s0") -> dict:
    return json.loads((out / "smoke" / "manifest.json").read_text())["training"][run]


def reach(out: Path, steps: int, seed: int = 0, timeout: float = 120) -> None:
    """Wait until the counter run of ``seed`` in ``out``'s store has done ``steps``."""
    from thesis_lib.foundation import progress

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for f in (out / ".checkpoints" / "runs").glob(f"counter-s{seed}-*_progress.json"):
            if (seen := progress.read(f)) and seen["steps"] >= steps:
                return
        time.sleep(0.05)
    raise Unclean(f"the run never reached {steps} steps")


def in_thread(fn: Callable[[], object]) -> tuple[threading.Thread, dict]:
    out: dict = {}
    thread = threading.Thread(target=lambda: out.update(value=fn()), daemon=True)
    thread.start()
    return thread, out


@case("shared-store/two-batches-one-run")
def _(tmp: Path) -> str:
    a, b, store = shared_roots(tmp)
    extra = {"steps": 120, "step_seconds": 0.03}
    with batch_here() as err:
        first, done = in_thread(counter_batch(tmp, a, extra, jobs=1))
        reach(a, 40)
        second = counter_batch(tmp, b, extra, jobs=1)()
        first.join(timeout=240)
    expect(done.get("value") == second == {"counter": "ok"},
           f"a batch failed: {done.get('value')}, {second}: {err.getvalue()[-300:]}")
    theirs = training_record(b)
    expect(bool(theirs.get("trained_elsewhere")) and theirs["resumed_at"] is None,
           f"the waiting batch's record: {theirs}")
    left = [p.name for pattern in ("*_task*", "*_result*", "*_train*") for p in store.glob(pattern)]
    expect(not left, f"hand-off files left: {left}")
    return f"waited {theirs['waited_seconds']} s; recorded as trained by the other batch"


@case("shared-store/two-dask-workers-one-run")
def _(tmp: Path) -> str:
    from dask.distributed import LocalCluster

    a, b, _store = shared_roots(tmp)
    extra = {"steps": 60, "step_seconds": 0.03}
    with batch_here() as err, LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                           dashboard_address=None) as c:
        batches = [in_thread(counter_batch(tmp, out, extra, scheduler=c.scheduler_address))
                   for out in (a, b)]
        for thread, _ in batches:
            thread.join(timeout=300)
    expect([r.get("value") for _, r in batches] == [{"counter": "ok"}] * 2,
           f"statuses {[r.get('value') for _, r in batches]}: {err.getvalue()[-300:]}")
    trained = sorted(bool(training_record(out).get("trained_elsewhere")) for out in (a, b))
    expect(trained == [False, True], f"trained elsewhere: {trained}")
    tables = [(out / "smoke" / "counter" / "table.csv").exists() for out in (a, b)]
    expect(all(tables), f"a table is missing: {tables}")
    return "trained once, waited for once; each batch published its own table"


@case("dask/every-worker-lost")
def _(tmp: Path) -> str:
    from dask.distributed import LocalCluster

    with batch_here() as err, LocalCluster(
            n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
            worker_dashboard_address=None) as c:
        thread, done = in_thread(counter_batch(tmp, tmp / "o", {"steps": 2_000,
                                                                "step_seconds": 0.03},
                                               scheduler=c.scheduler_address,
                                               connect_timeout=3))
        reach(tmp / "o", 30)
        c.scale(0)
        t0 = time.monotonic()
        thread.join(timeout=120)
        took = time.monotonic() - t0
    expect(not thread.is_alive(), "the runner still waits for a worker after 120 s")
    expect(done.get("value") == {"counter": "failed"}, f"statuses {done.get('value')}")
    said = " ".join(err.getvalue().split())
    expect("Traceback" not in said, f"a traceback: {said[-300:]}")
    evalue = training_record(tmp / "o")["error"]["evalue"]
    for name in ("no Dask worker", "--connect-timeout", "dask worker tcp://", "thesis_lib.run"):
        expect(name in evalue, f"the error does not name {name!r}: {evalue[:300]}")
    return f"failed {took:.0f} s after the last worker: {evalue[:60]}"


@case("disk-full/manifest-in-the-training-stage")
def _(tmp: Path) -> str:
    import errno

    from thesis_lib.batch import manifest

    budget = tmp / "o" / "smoke"
    manifest.Manifest(budget).save()
    before = (budget / "manifest.json").read_text()
    real = manifest.write_json

    def full(path: Path, obj: object) -> Path:
        if Path(path).name == manifest.MANIFEST:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(path, obj)

    manifest.write_json = full
    try:
        with batch_here() as err:
            statuses = counter_batch(tmp, tmp / "o", {"fail": True}, jobs=1)()
    except OSError as e:
        raise Unclean(f"{type(e).__name__} out of the runner: {e}") from None
    finally:
        manifest.write_json = real
    said = " ".join(err.getvalue().split())
    expect(statuses == {"counter": "failed"}, f"statuses {statuses}")
    expect("Traceback" not in said, f"a traceback: {said[-300:]}")
    for name in ("stopped early", "No space left on device", "manifest.json", "to resume"):
        expect(name in said, f"the summary does not name {name!r}: {said[-400:]}")
    expect((budget / "manifest.json").read_text() == before, "the manifest changed")
    return said[said.index("the batch stopped early"):][:110]


@case("checkpoint/part-short-of-a-file")
def _(tmp: Path) -> str:
    import pickle
    import zipfile

    import fake_training

    run = fake_training.declare(0, {"steps": 200, "fail": True, "step_seconds": 0.0}, tmp)
    with contextlib.suppress(RuntimeError):
        run.train()
    parts = run.stem.with_name(run.stem.name + "_parts")
    shutil.rmtree(parts)
    parts.mkdir()
    for steps in (90, 120):  # adaptive SAC's part; 120's .pt never written (a full disk)
        (parts / f"part_monitor_{steps}_steps.csv").write_text("t,r\n")
        with zipfile.ZipFile(parts / f"part_{steps}_steps.zip", "w") as z:
            z.writestr("data", "model")
        (parts / f"part_replay_buffer_{steps}_steps.pkl").write_bytes(pickle.dumps([1]))
    (parts / "part_90_steps.pt").write_bytes(b"state")
    st = run.status()
    expect((st.state, st.steps) == ("partial", 90), f"status {st.state} {st.steps}")
    return "partial 90 (part 120 lacks its .pt)"


@case("checkpoint/truncated-reads-damaged")
def _(tmp: Path) -> str:
    import fake_training

    run = fake_training.declare(0, {"steps": 20, "fail": False, "step_seconds": 0.0}, tmp)
    run.train()
    run.checkpoint.write_bytes(run.checkpoint.read_bytes()[:5])
    st = run.status()
    problem = getattr(st, "problem", None) or ""
    expect(st.state == "damaged" and run.checkpoint.name in problem,
           f"status {st.state}: {problem or 'no problem named'}")
    return f"damaged: {problem}"[:110]


@case("manifest/newer-schema")
def _(tmp: Path) -> str:
    from thesis_lib.batch import manifest

    budget = tmp / "smoke"
    budget.mkdir()
    newer = getattr(manifest, "SCHEMA", 1) + 1
    text = json.dumps({"schema": newer, "runs": {}, "lineage": {"kept": True}})
    (budget / "manifest.json").write_text(text)
    said = refused(cli("--only", FAST_NOTEBOOK, "--out", str(tmp), "--quiet"), "schema",
                   "newer")
    expect((budget / "manifest.json").read_text() == text, "the manifest was changed")
    expect(files(tmp) == [budget, budget / "manifest.json"], f"it wrote {files(tmp)}")
    return said


@case("manifest/unknown-top-level-keys-kept")
def _(tmp: Path) -> str:
    from thesis_lib.batch.manifest import Manifest

    (tmp / "manifest.json").write_text(json.dumps({"runs": {}, "lineage": {"kept": True}}))
    m = Manifest(tmp)
    m.record({"artefact": "a", "status": "ok", "cache_key": "k", "params": {}, "seconds": 1})
    data = json.loads((tmp / "manifest.json").read_text())
    expect(data.get("lineage") == {"kept": True}, f"the key was dropped: {sorted(data)}")
    return "kept at the next save"


# ----- the sweep ---------------------------------------------------------------------------------
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-k", default="", help="only the cases whose name contains this")
    ap.add_argument("-v", action="store_true", help="print each case's outcome in full")
    args = ap.parse_args(argv)
    chosen = [(n, fn) for n, fn in CASES if args.k in n]
    clean = 0
    t0 = time.monotonic()
    for name, fn in chosen:
        tmp = Path(tempfile.mkdtemp(prefix="hostile-"))
        start = time.monotonic()
        try:
            detail, ok = fn(tmp), True
        except Exception as e:  # noqa: BLE001 - every way of failing is reported
            detail, ok = f"{type(e).__name__}: {e}", False
        finally:
            with contextlib.suppress(OSError):
                for p in (tmp, *tmp.rglob("*")):
                    if p.is_dir():
                        p.chmod(0o755)
            shutil.rmtree(tmp, ignore_errors=True)
        clean += ok
        shown = detail if args.v else detail.splitlines()[0][:110]
        print(f"{'clean ' if ok else 'UNCLEAN'} {name:<42} {time.monotonic() - start:5.1f} s  "
              f"{shown}", flush=True)
    print(f"{clean} of {len(chosen)} hostile cases refused or healed cleanly "
          f"({time.monotonic() - t0:.0f} s)")
    return 0 if clean == len(chosen) else 1


if __name__ == "__main__":
    sys.exit(main())
