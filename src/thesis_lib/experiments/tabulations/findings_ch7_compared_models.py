"""The consistency checks of Table 7.2 (§7.4.1, §7.3.3; notebook
``ch7_table_7_2_compared_models``): the workbook's chapter-7 model catalogue
(:data:`thesis_lib.agents.catalogue.CH7_MODELS`) against the thesis' table. They read the
comparison *table* of the notebook (:func:`thesis_lib.workbook.tables.compare_text`, with
its ``agrees`` column) beside the transcribed *published* one, and the catalogue itself.
Each is an exact comparison.
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import partial

import pandas as pd

from thesis_lib.agents.catalogue import CH7_MODELS, ComparedModel
from thesis_lib.statistics.claims import Claim

#: The one model of Table 7.2 whose horizon adapts.
PROPOSED = "Proposed: SAC + CGLSTM (Adaptive Horizon)"


def every_row_agrees(table: pd.DataFrame) -> bool:
    """Every row of a :func:`~thesis_lib.workbook.tables.compare_text` table agrees."""
    return bool(table["agrees"].all())


def adaptive_models(models: Iterable[ComparedModel] = CH7_MODELS) -> list[str]:
    """The names of the models whose prediction horizon method is "Adaptive"."""
    return [m.name for m in models if m.horizon_method == "Adaptive"]


def only_the_proposed_adapts(models: Iterable[ComparedModel] = CH7_MODELS) -> bool:
    """§7.3.3: only the proposed model adapts its prediction horizon."""
    return adaptive_models(models) == [PROPOSED]


def table_7_2_claims(table: pd.DataFrame, published: pd.DataFrame) -> list[Claim]:
    """Table 7.2's consistency checks: the catalogue's types agree row by row, and only the
    proposed model adapts its horizon."""
    return [
        Claim("Every model of Table 7.2 has the algorithm type, horizon method and recurrent "
              "unit the thesis gives", "§7.4.1, Table 7.2", partial(every_row_agrees, table),
              min_budget="smoke", kind="consistency",
              detail=lambda: f"{int(table['agrees'].sum())} of {len(published)} rows agree",
              tolerance="exact, every row"),
        Claim("Only the proposed model adapts its prediction horizon", "§7.3.3",
              only_the_proposed_adapts, min_budget="smoke", kind="consistency",
              detail=lambda: "adaptive: " + ", ".join(adaptive_models()), tolerance="exact"),
    ]
