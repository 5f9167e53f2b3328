"""The thesis' findings as named checks on results: one module per experiment module of
:mod:`thesis_lib.experiments`, named after it (or, for a tabulation notebook, after the
study: ``ch2_joystick_reward``, ``ch2_socnav_snapshots``, ``ch4_algorithms``,
``ch6_parameters``, ``ch7_entropy_horizon``, ``ch7_compared_models``, ``ch7_weighted_score``,
``headline``, ``full_settings``), with one function per claim of its notebooks.

Each check takes the results a notebook computes and returns an
:class:`~thesis_lib.workbook.evidence.Outcome` (holds, fails or inconclusive) or, for an
exact comparison, a bool; its unit tests make it hold and fail on constructed results.
Each notebook's claims are built here too, by one function per artefact named after it
(``<artefact id>_claims``, e.g. :func:`ch6_sequence_tasks.table_6_7_claims`): it binds the
checks to the notebook's results with :func:`functools.partial` and adds each claim's
words, gate, least budget, kind and tolerance, so the verdict cell only builds the claims,
lists them (:func:`thesis_lib.workbook.claims.claims_markdown`) and decides them; a reader
opens any check with ``workbook.show_source(claims[i])``. The checks live on the workbook
floor, above the experiments, so editing one never changes a trainer's cache key.
"""
