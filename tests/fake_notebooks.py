"""Stand-in notebooks for the runner's fault tests and ``benchmarks/hostile_inputs.py``: the
*sleeper* sleeps for a set time, then writes a table, so a test can stop or kill a batch
while the notebook runs; the *counter* declares ``fake_training``'s counter runs (whose pace
its parameters set) and tabulates them."""

from __future__ import annotations

from pathlib import Path

import nbformat

from thesis_lib.experiments.artefact import Artefact
from thesis_lib.foundation.params import Param
from thesis_lib.workbook.registry import Registry

#: The counter notebook's own parameters.
COUNTER_PARAMS = (Param("fail", "bool", False, "fail the training on purpose"),
                  Param("steps", "int", 30, "counter steps"),
                  Param("step_seconds", "float", 0.0, "seconds per step"))


def sleeper_registry(folder: Path, seconds: float = 40, n: int = 1) -> Registry:
    """A registry of ``n`` artefacts, ``sleeper`` (then ``sleeper1``, ...), whose notebooks
    (written into ``folder``) sleep ``seconds`` and then write ``table.csv`` (the transport
    and address their kernel talks over) and ``run.json``."""
    nb = nbformat.v4.new_notebook()
    params = nbformat.v4.new_code_cell('budget = "smoke"\nseeds = None\ndevice = "auto"')
    params.metadata["tags"] = ["parameters"]
    nb.cells = [params, nbformat.v4.new_code_cell(
        "import json, os, pathlib, time\n"
        "from ipykernel.connect import get_connection_file\n"
        "out = pathlib.Path(os.environ['THESIS_OUTPUT_DIR'])\n"
        "info = json.loads(pathlib.Path(get_connection_file()).read_text())\n"
        f"time.sleep({seconds})\n"
        "(out / 'table.csv').write_text(f\"transport,ip\\n{info['transport']},{info['ip']}\\n\")\n"
        "artefact = out.name.rsplit('-', 1)[0]  # the staging folder: <artefact>-<hex>\n"
        "(out / 'run.json').write_text(json.dumps({'artefact': artefact}))")]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    path = Path(folder) / "sleeper.ipynb"
    nbformat.write(nb, path)
    ids = ["sleeper", *(f"sleeper{i}" for i in range(1, n))]
    return Registry(tuple(Artefact(a, str(path), a, "§0") for a in ids))


def batch_command(folder: Path, out: Path, scheduler: str | None = None) -> list[str]:
    """A command that runs the sleeper notebook's batch into ``out`` (one local job, or on
    ``scheduler``)."""
    import sys

    driver = Path(folder) / "driver.py"
    driver.write_text(
        "import sys\nfrom pathlib import Path\nsys.path.insert(0, sys.argv[1])\n"
        "from fake_notebooks import sleeper_registry\nfrom thesis_lib.batch import runner\n"
        "sys.exit(runner.run('smoke', sys.argv[3], registry=sleeper_registry(Path(sys.argv[2])),"
        " jobs=1, quiet=True, scheduler=sys.argv[4] or None))\n")
    return [sys.executable, str(driver), str(Path(__file__).parent), str(folder), str(out),
            scheduler or ""]


def notebook_processes(out: Path) -> list[str]:
    """Command lines of the processes still running a notebook of output root ``out`` (the
    papermill child names its task file, which lies under ``out``)."""
    found = []
    for cmdline in Path("/proc").glob("[0-9]*/cmdline"):
        try:
            text = cmdline.read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        if str(out) in text and "thesis_lib.batch.execute" in text:
            found.append(text)
    return found


def counter_notebook(path: Path, artefact: str) -> None:
    """Write the counter notebook: it trains (loads, after the runner's training stage) the
    counter run of each seed and writes their values to ``table.csv``."""
    nb = nbformat.v4.new_notebook()
    params = nbformat.v4.new_code_cell('budget = "smoke"\nseeds = None\ndevice = "auto"\n'
                                       "fail = False\nsteps = 30\nstep_seconds = 0.0")
    params.metadata["tags"] = ["parameters"]
    nb.cells = [params, nbformat.v4.new_code_cell(
        "import json, os, pathlib\nimport fake_training\n"
        "from thesis_lib.foundation.paths import training_store\n"
        "store = training_store()\n"
        "p = {'steps': steps, 'fail': fail, 'step_seconds': step_seconds}\n"
        "rows = [fake_training.declare(s, p, store).train() for s in (seeds or [0, 1])]\n"
        "out = pathlib.Path(os.environ['THESIS_OUTPUT_DIR'])\n"
        "(out / 'table.csv').write_text('seed,value\\n' + ''.join(\n"
        "    f\"{r['seed']},{r['value']}\\n\" for r in rows))\n"
        f"(out / 'run.json').write_text(json.dumps({{'artefact': {artefact!r}}}))")]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    nbformat.write(nb, path)


def counter_artefact(folder: Path, artefact: str = "counter", runs: object = "counter"
                     ) -> Artefact:
    """The counter notebook's artefact (its notebook written into ``folder``), declaring
    ``fake_training.counter_runs`` (``runs=None``: declaring none)."""
    import fake_training

    nb = Path(folder) / f"{artefact}.ipynb"
    counter_notebook(nb, artefact)
    return Artefact(artefact, str(nb), artefact, "§0", params=COUNTER_PARAMS,
                    settings=fake_training.SETTINGS,
                    runs=fake_training.counter_runs if runs == "counter" else runs)
