"""The one cache (thesis_lib.foundation.cache): keys from settings and derived sources,
CachedRun."""

from __future__ import annotations

import pkgutil

import gymnasium as gym
import pytest

import thesis_lib
from thesis_lib.foundation import cache
from thesis_lib.foundation.cache import (
    DATA_SOURCES,
    CachedRun,
    class_modules,
    module_sources,
    run_key,
)
from thesis_lib.foundation.paths import SRC_DIR


def _rel(paths) -> set[str]:
    return {str(p.relative_to(SRC_DIR)) for p in paths}


def test_sources_are_derived_from_the_imports():
    files = _rel(module_sources("thesis_lib.experiments.ch6_falling_ball"))
    for needed in ("experiments/ch6_falling_ball/__init__.py", "experiments/__init__.py",
                   "__init__.py", "training.py", "foundation/cache.py", "models/cglstm.py",
                   "models/cosine_gate.py",
                   "models/csrc/cosine_gate.cpp", "data/falling_ball.py",
                   "envs/falling_ball.py"):
        assert needed in files, needed
    assert not {f for f in files if f.startswith(("workbook/", "batch/"))}
    assert "experiments/ch7_comparison/__init__.py" not in files  # another study keeps its models


def test_every_library_module_resolves():
    """A stale import anywhere (a renamed module) is an error here, not a dropped file."""
    for info in pkgutil.walk_packages(thesis_lib.__path__, "thesis_lib."):
        assert module_sources(info.name)


def test_listed_data_sources_exist():
    for module, files in DATA_SOURCES.items():
        assert cache.module_file(module) is not None, module
        for rel in files:
            assert (SRC_DIR / rel).is_file(), f"{module} lists {rel}, which does not exist"


@pytest.fixture
def fake_library(tmp_path, monkeypatch):
    """A throwaway ``thesis_lib`` tree, so files can be edited and renamed."""
    root = tmp_path / "thesis_lib"
    (root / "sub").mkdir(parents=True)
    (root / "__init__.py").write_text("")
    (root / "sub" / "__init__.py").write_text("")
    (root / "sub" / "dep.py").write_text("X = 1\n")
    (root / "other.py").write_text("Y = 2\n")
    (root / "trainer.py").write_text("from thesis_lib.sub import dep\n"
                                     "def f():\n    from thesis_lib.sub.dep import X\n")
    monkeypatch.setattr(cache, "SRC_DIR", root)
    _clear()
    yield root
    _clear()


def _clear() -> None:
    """Forget what this process hashed (the fake library's files change under it)."""
    for f in (module_sources, cache.sources_hash, cache._by_content):
        f.cache_clear()


def test_an_edited_dependency_changes_the_key_an_unrelated_file_does_not(fake_library):
    key = run_key({"lr": 1e-3}, ["thesis_lib.trainer"])
    assert _rel_fake(fake_library, module_sources("thesis_lib.trainer")) == {
        "__init__.py", "sub/__init__.py", "sub/dep.py", "trainer.py"}
    (fake_library / "other.py").write_text("Y = 3\n")
    cache.sources_hash.cache_clear()
    assert run_key({"lr": 1e-3}, ["thesis_lib.trainer"]) == key
    (fake_library / "sub" / "dep.py").write_text("X = 2\n")
    cache.sources_hash.cache_clear()
    assert run_key({"lr": 1e-3}, ["thesis_lib.trainer"]) != key
    assert run_key({"lr": 1e-2}, ["thesis_lib.trainer"]) != key


def test_an_edited_bookkeeping_module_keeps_the_key(fake_library):
    """The package's own __init__ is bookkeeping: a version bump retrains nothing."""
    key = run_key({"lr": 1e-3}, ["thesis_lib.trainer"])
    (fake_library / "__init__.py").write_text('__version__ = "9"\n')
    cache.sources_hash.cache_clear()
    assert run_key({"lr": 1e-3}, ["thesis_lib.trainer"]) == key
    (fake_library / "sub" / "__init__.py").write_text("Z = 1\n")  # not bookkeeping
    cache.sources_hash.cache_clear()
    assert run_key({"lr": 1e-3}, ["thesis_lib.trainer"]) != key


def test_bookkeeping_modules_import_only_bookkeeping():
    """Left out of the hash, they must not hide a science module behind them."""
    for name in cache.BOOKKEEPING:
        file = cache.module_file(name)
        assert file is not None, name
        assert cache._imports(name, file) <= cache.BOOKKEEPING, name


def test_a_renamed_dependency_is_an_error_not_a_silent_drop(fake_library):
    (fake_library / "sub" / "dep.py").rename(fake_library / "sub" / "renamed.py")
    module_sources.cache_clear()
    with pytest.raises(ModuleNotFoundError, match="thesis_lib.sub.dep"):
        module_sources("thesis_lib.trainer")


def _key(settings=None) -> str:
    _clear()
    return run_key(settings or {"lr": 1e-3}, ["thesis_lib.trainer"])


def test_a_moved_or_renamed_module_keeps_the_key(fake_library):
    key = _key()
    (fake_library / "sub" / "dep.py").rename(fake_library / "moved_dep.py")
    (fake_library / "trainer.py").write_text(
        "from thesis_lib import moved_dep as dep\n"
        "def f():\n    from thesis_lib.moved_dep import X\n")
    assert _key() == key


def test_a_function_moved_between_modules_keeps_the_key(fake_library):
    (fake_library / "trainer.py").write_text(
        "import numpy as np\nfrom thesis_lib.sub import dep\n"
        "def f():\n    return np.sum([dep.X])\n"
        "def g(x):\n    return 2 * x\n")
    key = _key()
    (fake_library / "trainer.py").write_text(
        "import numpy as np\nfrom thesis_lib.sub import dep\nfrom thesis_lib.sub.dep import g\n"
        "def f():\n    return np.sum([dep.X])\n")
    (fake_library / "sub" / "dep.py").write_text(
        "import numpy as np\nX = 1\ndef g(x):\n    return 2 * x\n")
    assert _key() == key


def test_docs_and_layout_keep_the_key_the_math_does_not(fake_library):
    (fake_library / "sub" / "dep.py").write_text("def g(x):\n    return 2 * x\n")
    key = _key()
    (fake_library / "sub" / "dep.py").write_text(
        '"""A module."""\n# a comment\ndef g(x):\n    """Twice x."""\n\n'
        "    return 2 * x  # doubled\n")
    assert _key() == key
    (fake_library / "sub" / "dep.py").write_text("def g(x):\n    return 3 * x\n")
    assert _key() != key
    (fake_library / "sub" / "dep.py").write_text("import math\ndef g(x):\n    return 2 * x\n")
    assert _key() != key  # a new outside import may change what runs


def test_a_finished_run_stays_current_after_its_module_moves(fake_library, tmp_path):
    from thesis_lib.foundation.training_runs import current

    run = CachedRun(tmp_path / "m", {"lr": 1e-3}, ["thesis_lib.trainer"])
    with run.locked():
        run.begin()
        run.finish()
    assert current(run.meta)
    (fake_library / "trainer.py").rename(fake_library / "sub" / "trainer.py")
    _clear()
    assert current(run.meta)  # found again by its content, under its new name
    moved = CachedRun(tmp_path / "m", {"lr": 1e-3}, ["thesis_lib.sub.trainer"])
    assert moved.key == run.key and moved.finished()
    assert moved.meta["modules"] == ["thesis_lib.sub.trainer"]  # relabelled once found
    (fake_library / "sub" / "dep.py").write_text("X = 2\n")
    _clear()
    assert not current(moved.meta)  # an edit of what it computes retrains


def _rel_fake(root, paths) -> set[str]:
    return {str(p.relative_to(root)) for p in paths}


def test_class_modules_follow_the_wrapper_chain():
    import thesis_lib.envs  # noqa: F401  (registers the envs)

    env = gym.make("LiteSocNavGym-v0")
    assert "thesis_lib.envs.socnav.core" in class_modules(env)
    assert class_modules(gym.make("CartPole-v1")) == ()

    class Subclass(type(env.unwrapped)):  # defined outside the library, runs its code
        pass

    assert "thesis_lib.envs.socnav.core" in class_modules(Subclass())


def test_cached_run_finishes_clears_and_resumes(tmp_path):
    run = CachedRun(tmp_path / "m", {"lr": 1e-3}, ["thesis_lib.foundation.cache"])
    assert not run.finished() and run.begin((".pt",)) is False
    run.parts.mkdir()
    (run.parts / "epoch.ckpt").write_text("half")
    assert run.begin((".pt",)) is True  # same key: the parts are there to resume from
    run.path(".pt").write_text("weights")
    run.finish(train_seconds=1.5)
    assert run.finished(".pt") and not run.parts.exists()
    assert run.meta["train_seconds"] == 1.5 and run.meta["settings"] == {"lr": 1e-3}

    other = CachedRun(tmp_path / "m", {"lr": 1e-2}, ["thesis_lib.foundation.cache"])
    assert not other.finished(".pt")
    other.begin((".pt",))  # another key at the same stem: the old outputs go
    assert not other.path(".pt").exists() and other.meta["finished"] is False
    assert not run.finished(".pt")


def test_keyed_runs_with_other_settings_live_side_by_side(tmp_path):
    a = CachedRun.keyed(tmp_path, "gru-s0", {"epochs": 1}, ["thesis_lib.foundation.cache"])
    b = CachedRun.keyed(tmp_path, "gru-s0", {"epochs": 2}, ["thesis_lib.foundation.cache"])
    assert a.stem != b.stem and a.key in a.stem.name and a.stem.name.startswith("gru-s0-")
    for r in (a, b):
        with r.locked():
            r.begin()
            r.finish()
    assert a.finished() and b.finished()


@pytest.mark.parametrize("trainer", ["thesis_lib.agents.sb3_runs", "thesis_lib.agents.adaptive_sac",
                                     "thesis_lib.agents.dreamer.runs"])
def test_the_rl_trainers_keys_do_not_hang_on_the_library_envs(trainer):
    """A run on a library env adds that env's modules (``class_modules``); a run on
    gymnasium's LunarLander or CartPole must not retrain when the social-navigation code
    changes."""
    files = _rel(module_sources(trainer))
    assert not {f for f in files if f.startswith("envs/")}, sorted(files)
