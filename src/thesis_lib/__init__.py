"""thesis_lib: the tested library behind the thesis-workbook notebooks.

Three floors, each importing only from those below it:

- ``run`` and ``batch``: the command line and the batch runner
- ``workbook`` (what a notebook calls: start/Run, parameters, budgets, registry, the
  thesis' numbers, tables, claims) and ``experiments`` (one module per thesis study, with
  its settings per budget)
- science, importable alone: ``models``, ``envs``, ``data``, ``world_models``, ``agents``,
  ``training``; on the foundation ``settings``, ``cache``, ``locking``, ``outputs``, ``paths``
"""

__version__ = "0.1.0"
