"""The artefacts that only tabulate the library or the thesis, or draw a scripted scene: no
experiment of their own, so they share this package (their declarations in ``artefacts``,
their figures in ``plots``, the findings of Fig 2.3 and Eq. 7.6 in ``findings_*``)."""

from __future__ import annotations

from thesis_lib.foundation.settings import ExperimentSettings, per_budget

#: Figure 2.3: scripted drives to the goal, one per seed (a few seconds each).
SCRIPTED_DRIVES = per_budget(smoke=ExperimentSettings(seeds=2),
                             small=ExperimentSettings(seeds=5),
                             full=ExperimentSettings(seeds=10))
