"""The consistency checks of Table 4.1 (§4.6; notebook ``ch4_table_4_1_algorithms``): the
workbook's algorithm catalogue (:data:`thesis_lib.agents.catalogue.ALGORITHMS`) against the
thesis' table. They read the notebook's *ours* (one row per algorithm of
:data:`~thesis_lib.agents.catalogue.TABLE_4_1`: ``algorithm``, ``model_type``,
``policy_type``), the transcribed *published* table and their comparison *table*
(:func:`thesis_lib.workbook.tables.compare_text`, with its ``agrees`` column). Each is an
exact comparison.
"""

from __future__ import annotations

from functools import partial

import pandas as pd

from thesis_lib.agents.catalogue import ALGORITHMS, TABLE_4_1
from thesis_lib.statistics.claims import Claim


def every_row_agrees(table: pd.DataFrame) -> bool:
    """Every row of a :func:`~thesis_lib.workbook.tables.compare_text` table agrees."""
    return bool(table["agrees"].all())


def catalogue_covers(published: pd.DataFrame, ours: pd.DataFrame) -> bool:
    """Every algorithm of the thesis' table is a row of ours."""
    return set(published["algorithm"]) <= set(ours["algorithm"])


def table_4_1_claims(ours: pd.DataFrame, published: pd.DataFrame, table: pd.DataFrame
                     ) -> list[Claim]:
    """Table 4.1's consistency checks: the types agree row by row, and the catalogue holds
    every algorithm of the table."""
    return [
        Claim("Every algorithm of Table 4.1 has the model type and policy type the thesis "
              "gives", "§4.6, Table 4.1", partial(every_row_agrees, table), min_budget="smoke",
              kind="consistency",
              detail=lambda: f"{int(table['agrees'].sum())} of {len(published)} rows agree",
              tolerance="exact, every row"),
        Claim("Every algorithm of Table 4.1 is in the workbook's catalogue", "§4.6",
              partial(catalogue_covers, published, ours), min_budget="smoke",
              kind="consistency",
              detail=lambda: ", ".join(f"{a.abbrev}: {a.policy_type} ({a.implementation})"
                                       for a in map(ALGORITHMS.get, TABLE_4_1)),
              tolerance="exact"),
    ]
