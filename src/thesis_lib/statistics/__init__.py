"""The statistics behind a verdict: what the studies' findings and the notebooks decide with.

- ``intervals``  intervals that keep to their quantity's range; IQM and its bootstrap
- ``evidence``   whether the seeds separate what a claim compares (Welch, Holm, TOST): an
                 :class:`~thesis_lib.statistics.evidence.Outcome` per check
- ``claims``     the thesis' claims as checks on our results: findings and consistency checks,
                 competence gates (:class:`~thesis_lib.statistics.claims.Gate`), four verdicts

Above the science, below the studies: a study's findings import it, no trainer does.
"""
