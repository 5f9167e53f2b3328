"""The thesis' findings as named checks on results: one module per experiment module of
:mod:`thesis_lib.experiments`, named after it (or, for a tabulation notebook with findings,
after the study: ``ch2_joystick_reward``, ``ch6_parameters``, ``ch7_weighted_score``), with one
function per claim of its notebooks.

Each function takes the results a notebook computes and returns an
:class:`~thesis_lib.statistics.evidence.Outcome` (holds, fails or inconclusive); its unit
tests make it hold and fail on constructed results. The notebooks call them from their
:class:`~thesis_lib.statistics.claims.Claim` objects, which add the gate, the budget and the
kind. The checks live on the workbook floor, above the experiments, so editing one never
changes a trainer's cache key.
"""
