"""The foundation: what every floor above stands on, and what computes none of a run's numbers.

- ``paths``          where the repository, data and outputs live (and whether this is a checkout)
- ``outputs``        atomic writes
- ``locking``        POSIX file locks, or a refusal that names the fix (WSL)
- ``settings``       typed settings: a frozen dataclass, a doc line a field, values per budget
- ``params``         the parameters every notebook takes, and their validation
- ``cache``          train once: CachedRun, keyed by settings and the sources a trainer imports
- ``cache_damage``   a damaged cache entry is found, named, set aside (kept) and rebuilt
- ``training_runs``  TrainingRun: a declared run, its place in the store, where it stands
- ``progress``       a training process's progress, written where the runner reads it

It imports nothing above itself; importing this package imports none of its modules.
"""
