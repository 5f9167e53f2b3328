"""Bad input is refused before any compute, with a message that names the fix."""

from __future__ import annotations

import math

import pytest

from thesis_lib import workbook
from thesis_lib.batch import runner
from thesis_lib.experiments.artefact import Artefact
from thesis_lib.foundation.params import CORE, Param, ParameterError, validate
from thesis_lib.run import main
from thesis_lib.workbook.registry import REGISTRY


def test_defaults_are_valid():
    out = validate({})
    assert out == {"budget": "smoke", "seeds": None, "device": "auto"}


@pytest.mark.parametrize(
    ("values", "expected"),
    [
        ({"seedz": [1]}, "Did you mean `seeds`"),  # unknown (mistyped) name
        ({"colour": 1}, "unknown parameter `colour`"),  # unknown name, no near match
        ({"seeds": 3}, "expected a list"),  # wrong type (papermill -p seeds 3)
        ({"seeds": "0,1"}, "expected a list"),
        ({"seeds": [0, "1"]}, "wrong type"),
        ({"seeds": [-1, 2]}, "non-negative"),  # negative seed
        ({"seeds": [1, 1]}, "must not repeat"),
        ({"seeds": []}, "non-empty"),
        ({"seeds": [True]}, "wrong type"),  # bool is not a seed
        ({"budget": "huge"}, "valid: smoke, small, medium, full"),  # unknown budget
        ({"budget": 1}, "expected a string"),
        ({"device": "gpu"}, "'auto', 'cpu', 'cuda'"),
    ],
)
def test_core_parameter_errors(values, expected):
    with pytest.raises(ParameterError) as err:
        validate(values)
    assert expected in str(err.value)


def test_all_problems_reported_at_once():
    with pytest.raises(ParameterError) as err:
        validate({"seedz": 1, "budget": "huge", "device": "gpu"})
    msg = str(err.value)
    assert "seedz" in msg and "huge" in msg and "gpu" in msg


def test_extra_parameter_types():
    extra = (Param("lr", "float", 0.1, "a step size"), Param("n", "int", 3, "a count"),
             Param("flag", "bool", False, "a switch"))
    assert validate({"lr": 1, "n": 4, "flag": True}, extra)["lr"] == 1
    for bad, needle in [({"lr": math.nan}, "finite"), ({"lr": "0.1"}, "number"),
                        ({"n": 2.5}, "integer"), ({"n": True}, "integer"),
                        ({"flag": 1}, "True or False")]:
        with pytest.raises(ParameterError, match=needle):
            validate(bad, extra)


def test_artefact_checks_its_own_parameters_and_budgets():
    fig = REGISTRY.get("fig_3_2")
    with pytest.raises(ParameterError, match="finite"):
        fig.validate({"learning_rates": [0.1, math.inf]})
    with pytest.raises(ParameterError, match="must be positive"):
        fig.validate({"adam_lr": -1.0})
    only_small = Artefact("x", "x.ipynb", "x", "§0", budgets=("small",))
    with pytest.raises(ParameterError, match="supports small"):
        only_small.validate({"budget": "smoke"})


def test_missing_data_file_names_the_fix():
    a = Artefact("x", "x.ipynb", "x", "§0", data=("data/thesis/table_9_9.csv",))
    with pytest.raises(ParameterError, match=r"table_9_9.csv.*git checkout"):
        a.validate({})


def test_unknown_artefact():
    with pytest.raises(ParameterError, match="registered: .*table_7_1"):
        REGISTRY.get("table_9_9")


def test_notebook_namespace_rejects_injected_typo(tmp_path, monkeypatch):
    monkeypatch.setenv("THESIS_OUTPUT_DIR", str(tmp_path / "out"))
    namespace = {"budget": "smoke", "seeds": None, "device": "auto", "resolution": 0.001,
                 "resolutoin": 0.01, "In": [], "get_ipython": print, "_": None}
    with pytest.raises(ParameterError, match="Did you mean `resolution`"):
        workbook.start("table_7_1", namespace)
    assert not (tmp_path / "out").exists()  # refused before anything was written


def test_runner_refuses_before_running(tmp_path):
    with pytest.raises(ParameterError, match="no selected notebook takes"):
        runner.plan("smoke", tmp_path, only=["table_7_1"], extra={"learning_rates": [0.1]})
    with pytest.raises(ParameterError, match="non-negative"):
        runner.plan("smoke", tmp_path, seeds=[-3])
    assert list(tmp_path.iterdir()) == []


def test_cli_exit_codes(tmp_path, capsys):
    assert main(["--out", str(tmp_path), "--only", "nope"]) == 2
    assert "unknown artefact 'nope'" in capsys.readouterr().err
    assert main(["--out", str(tmp_path), "--only", "fig_3_2", "-p", "adam_lr=-2"]) == 2
    assert main(["--list"]) == 0
    assert "table_7_1" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["--seeds", "a,b"])
    with pytest.raises(SystemExit):
        main(["--budget", "huge"])
    assert list(tmp_path.iterdir()) == []


def test_core_names():
    assert [p.name for p in CORE] == ["budget", "seeds", "device"]


def test_cli_parameter_parsing(tmp_path, capsys):
    from thesis_lib.run import _param

    assert _param("adam_lr=1e-3") == ("adam_lr", 0.001)  # YAML 1.1 would give a string
    assert _param("learning_rates=[0.1, 0.5]") == ("learning_rates", [0.1, 0.5])
    with pytest.raises(SystemExit):
        main(["--seeds", "0,,1"])
    assert main(["--out", str(tmp_path), "-p", "budget=small"]) == 2
    assert "--budget" in capsys.readouterr().err
    assert main(["--out", str(tmp_path), "--only", "fig_3_2", "-p",
                 "learning_rates=[0.3, 0.3]"]) == 2
    assert list(tmp_path.iterdir()) == []


def test_rerunning_start_in_a_live_kernel(tmp_path, monkeypatch):
    monkeypatch.setenv("THESIS_OUTPUT_DIR", str(tmp_path / "out"))
    ns = {"budget": "smoke", "seeds": None, "device": "auto", "resolution": 0.001}
    workbook.start("table_7_1", ns)
    ns.update(ours=[1, 2], grid=3.0)  # names later cells defined
    assert workbook.start("table_7_1", ns).params["resolution"] == 0.001


def test_interactive_runs_do_not_write_where_the_runner_does(monkeypatch):
    from thesis_lib.foundation.paths import FIGURES_DIR, output_dir

    monkeypatch.delenv("THESIS_OUTPUT_DIR", raising=False)
    assert output_dir("table_7_1", "smoke") == FIGURES_DIR / "smoke" / "interactive" / "table_7_1"


def test_missing_dataset_names_the_fetch_command(monkeypatch):
    import thesis_lib.experiments.artefact as artefact

    monkeypatch.setattr(artefact, "dataset_problem", lambda name: f"{name} is not there")
    with pytest.raises(ParameterError, match=r"python -m thesis_lib.data fetch mnist"):
        REGISTRY.get("table_6_8").validate({"tasks": ["mnist", "adding"]})
    # A task list without the image sets needs no fetched data.
    REGISTRY.get("table_6_8").validate({"tasks": ["adding", "ptb"]})


# ----- sizes that set memory or time, and values that make a result non-finite (issue 36) ----
def test_a_resolution_that_would_exhaust_memory_is_refused_before_compute():
    from thesis_lib.experiments.tabulations.artefacts import MIN_RESOLUTION, SCANNED_ENTROPIES

    table = REGISTRY.get("table_7_1")
    with pytest.raises(ParameterError, match=r"`resolution`.*1,000,000 entropies") as e:
        table.validate({"resolution": 1e-9})
    assert len(str(e.value)) < 1500
    assert table.validate({"resolution": MIN_RESOLUTION})["resolution"] == MIN_RESOLUTION
    assert math.ceil(3.5 / MIN_RESOLUTION) <= SCANNED_ENTROPIES
    table.validate({})  # the default


def test_a_number_of_step_sizes_past_the_cap_is_refused_with_a_short_message():
    from thesis_lib.experiments.ch3_gradient_descent.artefacts import MAX_STEP_SIZES

    fig = REGISTRY.get("fig_3_2")
    many = [round(0.0001 * (i + 1), 4) for i in range(20_000)]
    with pytest.raises(ParameterError, match=f"at most {MAX_STEP_SIZES} step sizes") as e:
        fig.validate({"learning_rates": many})
    assert "20,000" in str(e.value) and len(str(e.value)) < 1500
    fig.validate({"learning_rates": many[:MAX_STEP_SIZES]})


@pytest.mark.parametrize("name, value", [("learning_rates", [0.3, 1.0e308]),
                                         ("learning_rates", [2.5]), ("adam_lr", 1.0e308),
                                         ("adam_lr", 11.0)])
def test_a_step_size_that_only_overflows_is_refused(name, value):
    with pytest.raises(ParameterError, match=f"`{name}`.*at most"):
        REGISTRY.get("fig_3_2").validate({name: value})


def test_step_sizes_at_the_bounds_give_finite_results_at_every_budget():
    """Adam at its largest step size, and plain gradient descent where it converges, end
    finite at each budget's steps (the defaults, diverging 1.05 included, are accepted)."""
    import numpy as np

    from thesis_lib.experiments import ch3_gradient_descent as study
    from thesis_lib.experiments.ch3_gradient_descent.artefacts import MAX_ADAM_LR

    fig = REGISTRY.get("fig_3_2")
    for budget in ("smoke", "small", "full"):
        fig.validate({"budget": budget})
        steps = study.SETTINGS[budget].steps
        results, _ = study.study([0.9], MAX_ADAM_LR, [0, 1], steps, 0.2)
        assert np.isfinite(results["final_loss"]).all(), budget


def test_plain_papermill_refuses_too_many_step_sizes_in_workbook_start(tmp_path, monkeypatch):
    """What the notebook's first cell runs, whoever injected the parameters."""
    monkeypatch.setenv("THESIS_OUTPUT_DIR", str(tmp_path / "out"))
    ns = {"budget": "smoke", "seeds": None, "device": "auto", "adam_lr": 0.3,
          "learning_rates": [0.001 * (i + 1) for i in range(20_000)]}
    with pytest.raises(ParameterError, match="at most 12 step sizes"):
        workbook.start("fig_3_2", ns)
    ns = {"budget": "smoke", "seeds": None, "device": "auto", "resolution": 1e-9}
    with pytest.raises(ParameterError, match="`resolution`"):
        workbook.start("table_7_1", ns)
