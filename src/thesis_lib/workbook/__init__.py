"""What a notebook calls at run time: its validated run, its settings, the thesis' numbers
beside ours.

Every notebook's second code cell is::

    from thesis_lib import workbook
    run = workbook.start("table_7_1", globals())

- ``notebook``  :func:`start` and :class:`Run`: validated parameters, seeds, atomic outputs
- ``budgets``   the settings of every experiment at each budget
- ``registry``  every thesis artefact (table or figure) and the notebook that makes it
- ``thesis``    the thesis' published numbers (``data/thesis/*.csv``)
- ``tables``    our results beside the thesis' numbers
- ``source``    :func:`show_source`: the library's own code, rendered beside the equations
- ``animation`` watch an agent: a finished run flown on one rendered test episode, as a GIF
- ``headline``, ``full_settings``  the headline-claims page and the full budget beside the
                thesis' stated settings (what those two notebooks read)

The statistics a verdict rests on are in :mod:`thesis_lib.statistics`, each study's code,
plots and findings in its package under :mod:`thesis_lib.experiments`, the batch runner in
:mod:`thesis_lib.batch`. Nothing here imports the runner or the command line.

:class:`Claim` and :class:`Gate` (:mod:`thesis_lib.statistics.claims`) are importable from
here too.
"""

from thesis_lib.statistics.claims import Claim, Gate
from thesis_lib.workbook.notebook import Run, start
from thesis_lib.workbook.source import show_source

__all__ = ["Claim", "Gate", "Run", "show_source", "start"]
