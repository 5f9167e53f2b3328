"""The statistics behind a verdict: what the studies' findings and the notebooks decide with.

- ``intervals``  intervals that keep to their quantity's range; IQM and its bootstrap
- ``evidence``   whether the seeds separate what a claim compares (Welch, Holm, TOST): an
                 :class:`~thesis_lib.statistics.evidence.Outcome` per check
- ``reductions`` the size of an error reduction ("up to x % lower"): the largest one over k
                 against each baseline, its interval, the same rule on a thesis table
- ``claims``     the thesis' claims as checks on our results: findings and consistency checks,
                 competence gates (:class:`~thesis_lib.statistics.claims.Gate`), four verdicts

Above the science, below the studies: a study's findings import it, no trainer does.
"""
