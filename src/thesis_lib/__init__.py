"""thesis_lib: the tested library behind the thesis-workbook notebooks.

Floors, each importing only from those below it (``tests/test_layout.py`` holds every import
to them, function-level and type-only ones included, and forbids import circles):

- the command line: ``run``, ``site``, ``animate`` (python -m thesis_lib.<name>)
- ``batch``: the batch runner (tasks, papermill, the training stage, costs, the report)
- ``workbook``: what a notebook calls at run time (start/Run, budgets, the registry, the
  thesis' numbers, tables, show_source, the rendered test episode)
- ``experiments``: one package per thesis study (settings, trainers, plots, findings, its
  artefacts' declarations, how its runs are flown), on the shared declarations of
  ``experiments.artefact`` and ``experiments.watching``
- ``statistics``: intervals, evidence, claims (Claim, Gate, Verdict)
- science, importable alone: ``models``, ``envs``, ``data``, ``world_models``, ``agents``,
  ``training``
- ``foundation``: paths, outputs, locking, settings, params, cache, cache_damage,
  training_runs, progress
"""

__version__ = "0.1.0"
