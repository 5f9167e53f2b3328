"""The consistency check and the finding of the headline page (notebook
``headline_claims``: the abstract, §1.2 and §8), as checks on what the page reads: the
transcribed headline numbers *said* (``data/thesis/prose_headline_claims.csv``, quantity →
value), the page's *rows* (:func:`thesis_lib.workbook.headline.table`) and the thesis'
Table 7.3.
"""

from __future__ import annotations

from functools import partial

import pandas as pd

from thesis_lib.workbook.claims import Claim
from thesis_lib.workbook.headline import HEADLINES, return_gain_follows_table, return_gain_pct

#: §8.2's return gain of the adaptive agent over SAC on LunarLander, as transcribed.
RETURN_GAIN = "conclusions_adaptive_return_gain_vs_sac_pct"


def every_headline_has_a_row(said: pd.Series) -> bool:
    """Every transcribed headline number has a row in
    :data:`~thesis_lib.workbook.headline.HEADLINES`; exact."""
    return set(said.index) <= {h.quantity for h in HEADLINES}


def headline_claims(rows: pd.DataFrame, said: pd.Series, table_7_3: pd.DataFrame
                    ) -> list[Claim]:
    """The headline page's own claims: every headline number has a row (*rows*), and §8.2's
    return gain follows from the thesis' *table_7_3* within half a point
    (:func:`~thesis_lib.workbook.headline.return_gain_follows_table`)."""
    table_gain = return_gain_pct(table_7_3)
    return [
        Claim("Every quantitative headline claim of the abstract, §1.2 and chapter 8 has a row "
              "here", "abstract, §1.2, §8", partial(every_headline_has_a_row, said),
              min_budget="smoke", kind="consistency",
              detail=lambda: f"{len(rows)} rows for {len(said)} claims of the abstract, §1.2 "
                             "and §8, and §7.1.1's wasted compute", tolerance="exact"),
        Claim(f"§8.2's {said[RETURN_GAIN]:g} % return gain over SAC on LunarLander follows from "
              "Table 7.3 (within half a point)", "§8.2, Table 7.3",
              partial(return_gain_follows_table, table_7_3, said[RETURN_GAIN]),
              min_budget="smoke", detail=lambda: f"Table 7.3 gives {table_gain:.1f} %",
              kind="finding", tolerance="±0.5 percentage points"),
    ]
