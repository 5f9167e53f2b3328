"""The batch runner behind ``python -m thesis_lib.run`` (layered bottom-up):

- ``tasks``     what to run: one :class:`Task` per artefact, with its cache key
- ``execute``   run one task with papermill in a private staging folder, then swap it in
- ``lease``     whether the batch that sent a task is still there (no late results)
- ``cluster``   a Dask scheduler, reached within bounded time or refused with the reason
- ``manifest``  the JSON record of every run (parameters, versions, git, time, status)
- ``report``    ``figures/<budget>/README.md``, built from the manifest and the outputs
- ``costs``     what declared training runs cost: ``--plan``'s CPU-hours, from measured rates
- ``runner``    plan → skip cached → execute in parallel (processes or Dask) → record
"""
