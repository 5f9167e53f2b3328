"""The benchmarks' shared plumbing (``benchmarks/bench_tools.py``), and every benchmark script
importing it both as a script and as a module."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest
import repo_scripts

from thesis_lib.foundation.paths import REPO_ROOT

SCRIPTS = sorted(p.name for p in (REPO_ROOT / "benchmarks").glob("*.py")
                 if p.name != "bench_tools.py")


@pytest.fixture(scope="module")
def tools():
    return repo_scripts.load("benchmarks/bench_tools.py")


@pytest.mark.parametrize("script", SCRIPTS)
def test_every_benchmark_loads_as_a_module(script):
    module = repo_scripts.load(f"benchmarks/{script}")
    assert callable(getattr(module, "main", None)), f"{script} has no main()"


@pytest.mark.parametrize("script", ["dreamer_update.py", "training_speed.py",
                                    "sb3_backends.py", "socnavgym_v1.py"])
def test_a_side_by_side_benchmark_runs_as_a_script(script):
    """Run as ``python benchmarks/<script>``, it finds its sibling ``bench_tools``."""
    out = subprocess.run([sys.executable, str(REPO_ROOT / "benchmarks" / script), "--help"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "usage:" in out.stdout


def test_run_worker_runs_a_script_on_the_tree_it_is_given(tools, tmp_path):
    script = tmp_path / "worker.py"
    script.write_text(textwrap.dedent("""
        import json, os, sys
        import thesis_lib
        spec = json.loads(sys.argv[sys.argv.index("--worker") + 1])
        print("noise first")
        print(json.dumps({"got": spec, "lib": thesis_lib.__file__,
                          "threads": os.environ["OMP_NUM_THREADS"],
                          "extra": os.environ.get("BENCH_EXTRA")}))
    """))
    out = tools.run_worker(script, {"n": 3}, tree=REPO_ROOT, env={"BENCH_EXTRA": "yes"})
    assert out["got"] == {"n": 3} and out["threads"] == "1" and out["extra"] == "yes"
    assert out["lib"].startswith(str(REPO_ROOT / "src"))
    script.write_text("import sys; sys.exit(3)\n")
    with pytest.raises(subprocess.CalledProcessError):
        tools.run_worker(script, {}, tree=REPO_ROOT)


def test_commit_names_head_and_marks_uncommitted_changes(tools, tmp_path):
    repo = tmp_path / "repo"
    (repo / "src").mkdir(parents=True)
    git = ["git", "-C", str(repo)]
    subprocess.run(["git", "init", "-q", str(repo)], check=True)
    (repo / "src" / "a.py").write_text("x = 1\n")
    subprocess.run([*git, "add", "."], check=True)
    subprocess.run([*git, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "a"],
                   check=True)
    head = tools.git("rev-parse", "--short", "HEAD", cwd=repo)
    assert tools.commit(repo) == head
    (repo / "notes.txt").write_text("outside src\n")
    assert tools.commit(repo) == head  # only the paths asked about count
    (repo / "src" / "a.py").write_text("x = 2\n")
    assert tools.commit(repo) == head + "+dirty"
    wt = tools.worktree(head, tmp_path / "trees", "bench", repo=repo)
    assert (wt / "src" / "a.py").read_text() == "x = 1\n"  # the commit, not the edit
    assert tools.worktree(head, tmp_path / "trees", "bench", repo=repo) == wt  # made once


def test_machine_names_where_it_was_measured(tools):
    where = tools.machine()
    assert set(where) == {"machine", "cpu", "cores"} and where["cores"] >= 1
    assert "cores," in tools.machine_line()
