"""``python -m thesis_lib.animate``: any finished training run of a batch flown on one test
episode and written as a GIF; an unknown or unfinished run refused, nothing trained."""

from __future__ import annotations

from pathlib import Path

import pytest
from PIL import Image

from thesis_lib import animate
from thesis_lib.training_runs import TrainingRun
from thesis_lib.workbook.animation import BAND


def _kind(run: TrainingRun) -> str:
    return f"{run.fn.__module__}.{run.fn.__qualname__}"


def test_every_kind_of_run_of_a_smoke_batch_renders(smoke_run, tmp_path):
    out, _ = smoke_run
    runs = animate.declared_runs("smoke", out)
    one_each = {_kind(r): r for r in runs.values()}
    # the kinds the smoke budget declares: SB3 baselines, hybrids, DreamerV3, ch2 SAC, ch5 DQN
    assert len(one_each) >= 5, sorted(one_each)
    for kind, run in one_each.items():
        gif, summary = animate.render(run, tmp_path / f"{run.name}.gif", max_steps=12)
        with Image.open(gif) as im:
            assert im.n_frames >= 2, kind
            first = im.convert("RGB")
        # the caption band is dark and the frame below it is the env's picture
        assert first.getpixel((first.width - 1, 1)) == (30, 30, 30), kind
        assert first.height > BAND + 50 and first.width <= 400, kind
        assert summary.startswith(run.name) and "steps, return" in summary, kind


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


def test_a_bad_budget_is_refused(tmp_path, capsys):
    assert animate.main(["x", "--budget", "huge", "--out", str(tmp_path)]) == 2
    assert "unknown budget 'huge'" in capsys.readouterr().err


def test_a_run_without_a_renderer_is_named():
    run = TrainingRun("mystery", Path("mystery.zip"), len, {}, 1, "none")
    with pytest.raises(ValueError, match="mystery: no renderer for runs trained by builtins.len"):
        animate.watchable(run)
