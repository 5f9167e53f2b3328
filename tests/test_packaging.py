"""Packaging: what ``pyproject.toml`` declares, and a non-editable install.

The notebooks, ``data/thesis/`` and ``figures/`` live in the repository, not in the package.
Installed from a wheel, the runner still lists and describes the artefacts, and refuses
anything that needs the checkout in one line that says to clone the repository and
``pip install -e .``; it never gives the checkout's "git checkout -- ..." hints there.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from thesis_lib.foundation import paths

PYPROJECT = tomllib.loads((paths.REPO_ROOT / "pyproject.toml").read_text())
DEV = {"pytest", "pytest-timeout", "hypothesis", "ruff", "selenium"}
#: Pinned but imported by nothing (library, notebooks or tests): not declared.
UNUSED = {"seaborn", "scikit-learn"}


def _name(requirement: str) -> str:
    return re.split(r"[\[<>=!~ ]", requirement, maxsplit=1)[0].lower().replace("_", "-")


def _pins() -> dict[str, str]:
    lines = (paths.REPO_ROOT / "environment.txt").read_text().splitlines()
    return {_name(ln): ln.split("==")[1].strip() for ln in lines
            if ln.strip() and not ln.startswith("#")}


def test_dependencies_are_the_pinned_ones_floored_at_their_pins():
    declared = {_name(r): r for r in PYPROJECT["project"]["dependencies"]}
    dev = {_name(r): r for r in PYPROJECT["project"]["optional-dependencies"]["dev"]}
    pins = _pins()
    assert set(declared) == set(pins) - DEV - UNUSED
    assert set(dev) == DEV
    for name, req in {**declared, **dev}.items():
        assert req.endswith(f">={pins[name]}"), req
    assert "pyrvo" not in declared  # it declares ir-sim, which it never imports


def test_the_console_script_is_the_runner():
    target = PYPROJECT["project"]["scripts"]["thesis-workbook"]
    module, _, func = target.partition(":")
    assert getattr(importlib.import_module(module), func) is importlib.import_module(
        "thesis_lib.run").main


def test_a_checkout_is_one():
    assert paths.not_a_checkout() is None


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The package built as a wheel (from a copy of the project, offline) and installed
    with ``pip install --target``: what ``pip install .`` gives, outside any checkout."""
    if importlib.util.find_spec("setuptools") is None:
        pytest.skip("setuptools is not installed: cannot build the wheel offline")
    root = tmp_path_factory.mktemp("install")
    proj = root / "project"
    proj.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(paths.REPO_ROOT / name, proj / name)
    shutil.copytree(paths.SRC_DIR, proj / "src" / "thesis_lib",
                    ignore=shutil.ignore_patterns("__pycache__", "*.so", "build"))
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "--no-input", "-q"]
    env = {**os.environ, "PIP_NO_INDEX": "1"}
    subprocess.run([*pip, "wheel", "--no-deps", "--no-build-isolation", "--no-index",
                    "-w", str(root / "wheel"), str(proj)], check=True, env=env, cwd=root,
                   timeout=180, capture_output=True)
    wheel, = (root / "wheel").glob("thesis_lib-*.whl")
    subprocess.run([*pip, "install", "--no-deps", "--no-index", "--target",
                    str(root / "site"), str(wheel)], check=True, env=env, cwd=root,
                   timeout=180, capture_output=True)
    return root / "site"


def _run(site: Path, *argv: str, code: str | None = None) -> subprocess.CompletedProcess:
    """``python -m thesis_lib.run ARGV`` (or ``python -c CODE``) with only the installed
    package on the path, from a folder that is no checkout."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("THESIS_")}
    env["PYTHONPATH"] = str(site)
    cmd = [sys.executable, "-c", code] if code else [sys.executable, "-m", "thesis_lib.run",
                                                      *argv]
    return subprocess.run(cmd, cwd=site.parent, env=env, capture_output=True, text=True,
                          timeout=120)


def test_the_wheel_carries_the_console_script_and_the_kernels(site):
    dist, = site.glob("thesis_lib-*.dist-info")
    assert "thesis-workbook = thesis_lib.run:main" in (dist / "entry_points.txt").read_text()
    assert (site / "thesis_lib" / "models" / "csrc" / "cosine_gate.cpp").is_file()


def test_installed_it_lists_the_artefacts(site):
    proc = _run(site, "--list")
    assert proc.returncode == 0, proc.stderr
    assert re.search(r"^table_7_1\s", proc.stdout, re.M)


@pytest.mark.parametrize("argv", [["--only", "table_7_1"], ["--plan", "--budget", "small"]],
                         ids=["run", "plan"])
def test_installed_a_batch_refuses_in_one_line_naming_the_fix(site, argv):
    out = site.parent / "out"
    proc = _run(site, *argv, "--out", str(out))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "not in a checkout" in lines[0] and "pip install -e ." in lines[0]
    assert "clone the repository" in lines[0] and "git checkout" not in lines[0]
    assert not out.exists()  # refused before anything is written


def test_installed_the_thesis_numbers_say_where_they_are(site):
    proc = _run(site, code="from thesis_lib.workbook import thesis\n"
                           "thesis.load('table_7_3')")
    assert proc.returncode == 1
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("FileNotFoundError:") and "pip install -e ." in last
    assert "git checkout" not in last


@pytest.mark.skipif(shutil.which("make") is None, reason="make is not installed")
def test_make_lab_opens_the_notebooks_allowing_root_only_as_root(tmp_path):
    """``make -n`` prints the commands without running any (nor installing the venv)."""
    proc = subprocess.run(["make", "--no-print-directory", "-n", "lab",  # also under `make test`
                           f"VENV={tmp_path / 'venv'}",
                           "LAB_ARGS=--no-browser"], cwd=paths.REPO_ROOT, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    lab = proc.stdout.strip().splitlines()[-1].split()
    assert lab[:3] == [str(tmp_path / "venv" / "bin" / "jupyter"), "lab",
                       "--notebook-dir=notebooks"]
    assert ("--allow-root" in lab) == (os.geteuid() == 0) and lab[-1] == "--no-browser"


@pytest.mark.skipif(shutil.which("make") is None, reason="make is not installed")
def test_make_venv_takes_torch_from_torch_index_when_given(tmp_path):
    def torch_line(*args: str) -> str:
        proc = subprocess.run(["make", "--no-print-directory", "-n", "venv",
                               f"VENV={tmp_path / 'venv'}", *args],
                              cwd=paths.REPO_ROOT, capture_output=True, text=True, timeout=60)
        assert proc.returncode == 0, proc.stderr
        return next(ln for ln in proc.stdout.splitlines() if "torch==" in ln).strip()

    cpu = "https://download.pytorch.org/whl/cpu"
    assert torch_line(f"TORCH_INDEX={cpu}").endswith(f"torch==2.13.0 --index-url {cpu}")
    assert torch_line().endswith("torch==2.13.0")  # these machines: the default index


def test_make_lint_and_make_test_run_ruff_on_the_notebooks_too():
    makefile = (paths.REPO_ROOT / "Makefile").read_text()
    ruff = [ln.split("ruff check", 1)[1].split() for ln in makefile.splitlines()
            if "ruff check" in ln]
    targets = {t: makefile.split(f"\n{t}:", 1)[1].split("\n\n", 1)[0] for t in ("lint", "test")}
    assert all("ruff check" in body for body in targets.values()), targets
    assert len(ruff) == 2 and all(set(paths_) == {"src", "tests", "benchmarks", "scripts",
                                                   "notebooks"} for paths_ in ruff), ruff
