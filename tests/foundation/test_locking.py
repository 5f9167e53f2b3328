"""Windows (no ``fcntl``): the workbook refuses clearly instead of an ImportError.

Each import case runs in a fresh interpreter with ``sys.modules["fcntl"] = None``, which
makes ``import fcntl`` fail as it does on Windows (``sys.platform`` stays as it is: the
standard library branches on it at import); the wording for ``win32`` is checked in-process.
"""

from __future__ import annotations

import fcntl
import os
import subprocess
import sys
import textwrap

import pytest

from thesis_lib.foundation import locking, paths
from thesis_lib.foundation.locking import UnsupportedPlatform

WINDOWS = """
import sys
sys.modules["fcntl"] = None
"""


def _windows(code: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(paths.SRC_DIR.parent), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([sys.executable, "-c", WINDOWS + textwrap.dedent(code)],
                          capture_output=True, text=True, env=env, timeout=120,
                          cwd=paths.REPO_ROOT)


def _names_the_platform_and_wsl(text: str) -> None:
    assert f"({sys.platform}) has none" in text and "fcntl" in text and "WSL" in text, text
    assert "No module named" not in text and "halted" not in text, text


def test_on_linux_the_locks_are_fcntl():
    assert locking.problem() is None
    assert locking.require_fcntl() is fcntl


def test_on_windows_the_refusal_names_windows_and_wsl(monkeypatch):
    monkeypatch.setattr(locking, "_fcntl", None)
    monkeypatch.setattr(sys, "platform", "win32")
    with pytest.raises(UnsupportedPlatform) as err:
        locking.require_fcntl()
    assert isinstance(err.value, ImportError)  # probing code still sees an import failure
    assert str(err.value) == locking.problem()
    assert "Windows (win32) has none" in str(err.value) and "wsl --install" in str(err.value)


@pytest.mark.parametrize("module", ["thesis_lib.foundation.cache",
                                    "thesis_lib.foundation.training_runs",
                                    "thesis_lib.workbook", "thesis_lib.batch.runner"])
def test_importing_what_locks_names_the_platform_and_the_fix(module):
    proc = _windows(f"""
        from thesis_lib.foundation.locking import UnsupportedPlatform
        try:
            import {module}
        except UnsupportedPlatform as e:
            print(e)
        else:
            print("imported")
    """)
    assert proc.returncode == 0, proc.stderr
    _names_the_platform_and_wsl(proc.stdout)


def test_science_that_does_not_lock_still_imports():
    """The models and the environments cache nothing: usable on their own there."""
    proc = _windows("import thesis_lib.models, thesis_lib.envs\nprint('ok')")
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr


@pytest.mark.parametrize("argv", [["--list"], ["--only", "table_7_1"], ["--help"]])
def test_the_runner_refuses_in_one_line(argv):
    proc = _windows(f"""
        from thesis_lib.run import main
        sys.exit(main({argv!r}))
    """)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), proc.stderr
    _names_the_platform_and_wsl(lines[0])
