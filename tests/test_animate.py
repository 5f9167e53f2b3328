"""``python -m thesis_lib.animate``: any finished training run of a batch flown on one test
episode and written as a GIF; an unknown or unfinished run refused, nothing trained."""

from __future__ import annotations

from pathlib import Path

import pytest
from PIL import Image

from thesis_lib import animate
from thesis_lib.experiments.ch2_sac_frames.watch import TEST_SEED as SAC_FRAMES_TEST_SEED
from thesis_lib.experiments.watching import TEST_SEED
from thesis_lib.foundation.training_runs import TrainingRun
from thesis_lib.workbook import animation
from thesis_lib.workbook.animation import BAND

#: What the smoke budget declares (the Figs 7.5/7.6 behaviour SAC starts at small; its own
#: test below).
SMOKE_KINDS = {"thesis_lib.experiments.ch7_comparison.train_baseline",
               "thesis_lib.agents.adaptive_sac.train_adaptive_sac",
               "thesis_lib.experiments.ch7_dreamer_cell.train",
               "thesis_lib.experiments.ch2_sac_frames.train",
               "thesis_lib.experiments.ch5_world_model_agents.train_declared"}


def test_every_kind_of_run_of_a_smoke_batch_renders(smoke_run, tmp_path):
    out, _ = smoke_run
    runs = animate.declared_runs("smoke", out)
    one_each = {animation.kind(r): r for r in runs.values()}
    assert set(one_each) == SMOKE_KINDS
    for kind, run in one_each.items():
        gif, summary = animation.render(run, tmp_path / f"{run.name}.gif", max_steps=12)
        with Image.open(gif) as im:
            assert im.n_frames >= 2, kind
            first = im.convert("RGB")
        # the caption band is dark and the frame below it is the env's picture
        assert first.getpixel((first.width - 1, 1)) == (30, 30, 30), kind
        assert first.height > BAND + 50 and first.width <= 400, kind
        assert summary.startswith(run.name) and "steps, return" in summary, kind


@pytest.mark.parametrize("key", ["sac_cglstm_adaptive", "sac"])
def test_the_flown_episode_is_the_tables_test_episode_zero(smoke_run, key):
    """The same reset, noise and actions as the Tables 7.3/7.4 test's first episode (for a
    hybrid, the look-ahead's candidates too)."""
    from thesis_lib.experiments import ch7_comparison as C
    from thesis_lib.foundation.paths import training_store
    from thesis_lib.workbook.budgets import preset

    out, _ = smoke_run
    p, env = preset("tables_7_3_7_4", "smoke"), C.ENVIRONMENTS["lunarlander"]
    store = training_store(out)
    trained = C.train_model(key, env, p.steps, 0, store, p)
    row = trained.evaluate(1, TEST_SEED, env.test_noise).iloc[0]
    episode, flown = animation.fly(C.declare(key, env, p.steps, 0, store, p))
    assert (episode.length, episode.total_return) == (row["length"], pytest.approx(row["return"]))
    assert f"test seed {TEST_SEED}, noise σ {env.test_noise:g}" in flown


def test_the_behaviour_sac_of_figs_7_5_7_6_renders(tmp_path):
    from thesis_lib.experiments.ch7_window_study import train_behaviour

    ckpt = tmp_path / "lunarlander-sac_behaviour-s0-x.zip"
    kwargs = {"steps": 200, "seed": 0, "checkpoint": ckpt,
              "sac": {"learning_starts": 100, "batch_size": 32,
                      "policy_kwargs": {"net_arch": [16, 16]}}}
    run = TrainingRun("lunarlander-sac_behaviour-s0", ckpt, train_behaviour, kwargs, 200, "sac")
    with pytest.raises(ValueError, match="is todo"):
        animation.fly(run)
    run.train()
    gif, summary = animation.render(run, tmp_path / "b.gif", max_steps=10)
    assert gif.is_file() and "noise σ 0:" in summary and "10 steps" in summary


def test_runs_of_one_name_are_told_apart_by_their_checkpoint(tmp_path):
    """At small, Figs 7.7/7.8 and Tables 7.3/7.4 train hybrids of one name for other steps."""
    runs = animate.declared_runs("small", tmp_path)
    names = [r.name for r in runs.values()]
    assert len(runs) == len({r.checkpoint for r in runs.values()})  # every run, once
    twice = {n for n in names if names.count(n) > 1}
    assert "lunarlander-sac_cglstm_fixed8-s0" in twice
    assert all(key == r.stem.name for key, r in runs.items() if r.name in twice)


def test_the_default_seeds_are_the_notebooks_test_seeds():
    from thesis_lib.foundation.paths import NOTEBOOKS_DIR

    for nb, seed in (("ch7_tables_7_3_7_4_lunarlander", TEST_SEED),
                     ("ch7_tables_7_5_7_6_litesocnavgym", TEST_SEED),
                     ("ch2_sec_2_5_1_sac_frames", SAC_FRAMES_TEST_SEED)):
        assert f"TEST_SEED = {seed:_}" in (NOTEBOOKS_DIR / f"{nb}.ipynb").read_text(), nb


def test_the_cli_renders_a_run_and_defaults_to_its_chapters_test(smoke_run, tmp_path, capsys):
    out, _ = smoke_run
    name = next(n for n in animate.declared_runs("smoke", out) if n.startswith("lunarlander-sac-"))
    to = tmp_path / "sac.gif"
    assert animate.main([name, "--budget", "smoke", "--out", str(out), "--to", str(to),
                         "--max-steps", "5"]) == 0
    printed = capsys.readouterr().out
    assert to.is_file() and f"wrote {to}" in printed
    assert "test seed 10000, noise σ 0.085" in printed  # Tables 7.3/7.4's first noisy episode
    assert animate.main([name, "--budget", "smoke", "--out", str(out), "--to", str(to),
                         "--max-steps", "5", "--seed", "3", "--noise", "0"]) == 0
    assert "test seed 3, noise σ 0:" in capsys.readouterr().out


def test_an_unknown_run_is_refused_with_the_names_near_it(smoke_run, tmp_path, capsys):
    out, _ = smoke_run
    assert animate.main(["lunarlander-sac", "--budget", "smoke", "--out", str(out),
                         "--to", str(tmp_path / "x.gif")]) == 2
    err = capsys.readouterr().err
    assert "no run 'lunarlander-sac' at budget 'smoke'" in err and "lunarlander-sac-s0" in err
    assert not (tmp_path / "x.gif").exists()


def test_an_unfinished_run_is_refused_and_nothing_is_trained(tmp_path, capsys):
    out = tmp_path / "fresh"
    runs = animate.declared_runs("smoke", out)
    name = next(iter(runs))
    assert animate.main([name, "--budget", "smoke", "--out", str(out),
                         "--to", str(tmp_path / "x.gif")]) == 2
    err = capsys.readouterr().err
    assert f"{name} is todo" in err and "python -m thesis_lib.run" in err
    assert not (tmp_path / "x.gif").exists()
    assert not any(Path(out).rglob("*.zip")) and not any(Path(out).rglob("*.pt"))


def test_list_names_every_run_with_its_state(tmp_path, capsys):
    assert animate.main(["--list", "--budget", "smoke", "--out", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == len(animate.declared_runs("smoke", tmp_path))
    assert all(line.split()[-1] == "todo" for line in lines)


def test_no_run_named_is_refused_with_the_fix(tmp_path, capsys):
    assert animate.main(["--budget", "smoke", "--out", str(tmp_path)]) == 2
    assert "name a run to watch (--list" in capsys.readouterr().err


def test_a_bad_budget_is_refused(tmp_path, capsys):
    assert animate.main(["x", "--budget", "huge", "--out", str(tmp_path)]) == 2
    assert "unknown budget 'huge'" in capsys.readouterr().err


def test_a_run_without_a_renderer_is_named():
    run = TrainingRun("mystery", Path("mystery.zip"), len, {}, 1, "none")
    with pytest.raises(ValueError, match="mystery: no renderer for runs trained by builtins.len"):
        animation.watchable(run)


# ----- the command line checked before anything is flown (issue 36) --------------------------
@pytest.fixture()
def nothing_flown(monkeypatch):
    """``main`` over one constructed run whose flight is recorded, never made."""
    flown = []
    run = TrainingRun("r", Path("r.zip"), len, {}, 1, "none")
    monkeypatch.setattr(animate, "declared_runs", lambda budget, out: {"r": run})

    def render(run, to, **how):
        flown.append(to)
        to.parent.mkdir(parents=True, exist_ok=True)
        to.write_bytes(b"GIF89a")  # what the real one would do, or fail doing
        return to, "flown"

    monkeypatch.setattr(animate, "render", render)
    return flown


def _refused(capsys, argv: list[str], *named: str) -> str:
    assert animate.main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "Traceback" not in err
    for n in named:
        assert n in err, err
    return err


@pytest.mark.parametrize("flag, value", [("--max-steps", "0"), ("--max-steps", "-3"),
                                         ("--seed", "-1"), ("--seed", str(2**32)),
                                         ("--every", "0"), ("--noise", "nan"),
                                         ("--noise", "-0.1")])
def test_a_bad_number_is_refused_naming_its_flag(nothing_flown, tmp_path, capsys, flag, value):
    _refused(capsys, ["r", "--to", str(tmp_path / "r.gif"), flag, value], flag, value)
    assert nothing_flown == []


def test_a_folder_as_the_destination_is_refused_before_anything_is_flown(
        nothing_flown, tmp_path, capsys):
    _refused(capsys, ["r", "--to", str(tmp_path)], "--to", "is a folder")
    assert nothing_flown == []


def test_a_destination_under_a_file_is_refused(nothing_flown, tmp_path, capsys):
    (tmp_path / "f").write_text("x")
    _refused(capsys, ["r", "--to", str(tmp_path / "f" / "sub" / "r.gif")], "--to",
             "lies under a file")
    assert nothing_flown == [] and (tmp_path / "f").read_text() == "x"


def test_a_read_only_destination_is_refused(nothing_flown, tmp_path, capsys, monkeypatch):
    import errno
    import os
    import tempfile

    ro = tmp_path / "ro"
    ro.mkdir()
    if os.geteuid() == 0:  # root writes anywhere a mode allows nobody to: as a read-only fs
        def read_only(*args, **kwargs):
            raise OSError(errno.EROFS, os.strerror(errno.EROFS))

        monkeypatch.setattr(tempfile, "TemporaryFile", read_only)
    else:
        ro.chmod(0o555)
    err = _refused(capsys, ["r", "--to", str(ro / "new" / "r.gif")], "--to", "cannot write in")
    assert str(ro) in err and nothing_flown == [] and list(ro.iterdir()) == []


def test_a_good_destination_is_written_and_left_clean(nothing_flown, tmp_path, capsys):
    to = tmp_path / "new" / "r.gif"
    assert animate.main(["r", "--to", str(to), "--max-steps", "1", "--seed", "0"]) == 0
    assert nothing_flown == [to] and f"wrote {to}" in capsys.readouterr().out
    assert animate.destination_problem(to) is None  # overwriting a GIF is fine
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["new", "r.gif"]
