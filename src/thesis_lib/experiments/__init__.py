"""One package per thesis study, named like its notebooks (``chN_<study>``), with all of it:

- ``__init__``   its settings (a dataclass, values per budget) and its runs: the cached
                 training and the tables its notebooks call, on the science packages
                 (``models``, ``envs``, ``data``, ``world_models``, ``agents``, ``training``)
- ``plots``      its figures; only notebooks import it, so a plot edit keys no training run
- ``findings``   each claim of its notebooks as a named, tested function of the results,
                 returning a :class:`~thesis_lib.statistics.evidence.Outcome`
- ``artefacts``  its registry entries (:class:`~thesis_lib.experiments.artefact.Artefact`:
                 notebook, parameters, settings table, declared runs), collected in order by
                 :mod:`thesis_lib.workbook.registry`
- ``watch``      how its finished runs are flown on a test episode, for an animation
                 (:class:`~thesis_lib.experiments.watching.Watchable`)

A study's ``__init__`` imports none of the others, so its trainers' cache keys cover its
runs only. ``tabulations`` holds the artefacts without an experiment. Nothing here imports
the workbook, the batch runner or the command line.
"""
