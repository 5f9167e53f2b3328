"""The consistency checks of the ``full`` budget beside the thesis' stated settings
(notebook ``settings_full_budget``), as checks on its *stated* table
(:func:`thesis_lib.workbook.full_settings.table`: one row per setting the thesis states,
with ``artefact``, ``setting``, ``agrees`` and the reason where it does not). Each is an
exact comparison.
"""

from __future__ import annotations

from functools import partial

import pandas as pd

from thesis_lib.workbook.claims import Claim
from thesis_lib.workbook.full_settings import unexplained


def every_difference_explained(stated: pd.DataFrame) -> bool:
    """Every setting that differs from the thesis' value says why
    (:func:`~thesis_lib.workbook.full_settings.unexplained` is empty)."""
    return not unexplained(stated)


def every_setting_agrees(stated: pd.DataFrame) -> bool:
    """The full budget runs every stated setting of the thesis."""
    return bool(stated["agrees"].all())


def full_settings_claims(stated: pd.DataFrame) -> list[Claim]:
    """The two consistency checks of the ``full`` budget's settings."""
    missing = unexplained(stated)
    differ = stated[~stated["agrees"]]
    return [
        Claim("Every full-budget setting that differs from the thesis' stated value says why",
              "§2.5.1–§7.4.3", partial(every_difference_explained, stated),
              min_budget="smoke", kind="consistency",
              detail=lambda: "unexplained: " + (", ".join(missing) or "none"),
              tolerance="exact"),
        Claim("The full budget runs the thesis' stated settings", "§2.5.1–§7.4.3",
              partial(every_setting_agrees, stated), min_budget="smoke", kind="consistency",
              detail=lambda: f"{int(stated['agrees'].sum())} of {len(stated)} agree; differ: "
                             + ", ".join(f"{a} {s}" for a, s in zip(differ["artefact"],
                                                                    differ["setting"],
                                                                    strict=True)),
              tolerance="exact, every setting"),
    ]
