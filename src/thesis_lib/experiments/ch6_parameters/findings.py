"""The Table 6.1 findings (thesis §6 introduction, §6.2 Eq. 6.5–6.8, §6.3), as checks on
the results of its notebook ``ch6_table_6_1_parameters``: how big each benchmark model is,
and whether its outputs see the future.

The notebook builds the five row-wise MNIST classifiers with
:func:`thesis_lib.models.table_6_1`, their weights drawn from the run's first seed
(:mod:`thesis_lib.experiments.ch6_parameters`), counts their parameters and probes each body
with :func:`thesis_lib.models.future_leak` (the mean change of every output step when only
the last input step changes); nothing is trained for it. The checks take
those counts and curves (Table 6.1's model names) and are plain comparisons: they return
a ``bool``, which the notebook's claim reads as holds or fails. :func:`table_6_1_claims`
states the notebook's claims with them.

The "about 80 % fewer parameters" of the introduction is a *consistency* check, not a
finding: the counts it divides are pinned to Table 6.1 (the second claim checks them
exactly), so the saving is arithmetic on the thesis' own numbers and could only fail if
our models were built differently, which is what a consistency check is for. The one
finding is the layer's causality, measured by the probe.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import partial

import numpy as np
import pandas as pd

from thesis_lib.statistics.claims import Claim

#: The two models whose parameter counts the chapter-6 introduction compares.
CGLSTM, TRANSFORMER = "CGLSTM", "Encoder Transformer"
#: The Table 6.1 layer whose causality §6.2's equations claim: the author's layer.
PUBLISHED_LAYER = "CGLSTM (published)"


# ----- the thesis' claims, as checks on results ----
def parameter_saving_pct(params: Mapping[str, float]) -> float:
    """How many per cent fewer trainable parameters the CGLSTM has than the Encoder
    Transformer, from ``params`` (model → count, Table 6.1's names)."""
    return 100 * (1 - float(params[CGLSTM]) / float(params[TRANSFORMER]))


def fewer_parameters_than_the_transformer(params: Mapping[str, float], claimed_pct: float,
                                          tolerance: float = 1.0) -> bool:
    """§6 (introduction): the CGLSTM has about ``claimed_pct`` % fewer parameters than the
    Encoder Transformer. Holds when our counts' saving is within ``tolerance`` percentage
    points (1 point) of the claim; counts are exact, so this is a plain comparison."""
    return abs(parameter_saving_pct(params) - claimed_pct) <= tolerance


def earliest_leak(leak: Sequence[float] | np.ndarray) -> float:
    """The largest change of any output step before the last, when only the last input
    step changed (one :func:`thesis_lib.models.future_leak` curve)."""
    return float(np.asarray(leak, dtype=float)[:-1].max())


def recurrent_cell(leaks: Mapping[str, Sequence[float] | np.ndarray],
                   layer: str = PUBLISHED_LAYER) -> bool:
    """§6.2, Eq. 6.5–6.8: the CGLSTM layer behind Table 6.1 is a recurrent cell, so none of
    its outputs depends on a later input. Holds when no output step of ``layer``'s probe
    (``leaks``: label → future-leak curve) before the last moved at all (tolerance zero:
    a causal layer's earlier outputs are exactly unchanged)."""
    return earliest_leak(leaks[layer]) == 0


def counts_exact(table: pd.DataFrame) -> bool:
    """§6.3, Table 6.1: every parameter count equals the thesis' (the ``delta`` column of
    the notebook's :func:`~thesis_lib.workbook.tables.beside_thesis` table is 0); exact."""
    return bool((table["delta"] == 0).all())


def table_6_1_claims(table: pd.DataFrame, published: pd.DataFrame,
                     leaks: Mapping[str, Sequence[float] | np.ndarray], claimed_saving: float
                     ) -> list[Claim]:
    """Table 6.1's claims on the counts *table* beside the thesis' *published* one, the
    future-leak probe's curves *leaks* (label → curve) and the introduction's claimed
    parameter saving against the Encoder Transformer (``claimed_saving``, %)."""
    early = {label: earliest_leak(leak) for label, leak in leaks.items()}
    ours_params = table.set_index("model")["ours"]
    saving = parameter_saving_pct(ours_params)
    return [
        Claim(f"CGLSTM has about {claimed_saving:g} % fewer parameters than the Encoder "
              "Transformer (within 1 point)", "§6 (introduction)",
              partial(fewer_parameters_than_the_transformer, ours_params, claimed_saving),
              min_budget="smoke",
              detail=lambda: f"{saving:.1f} % fewer ({ours_params[CGLSTM]:,.0f} against "
                             f"{ours_params[TRANSFORMER]:,.0f})",
              kind="consistency",  # arithmetic on counts pinned to Table 6.1: cannot fail
              tolerance="±1 percentage point"),
        Claim("The five models have exactly the parameter counts of Table 6.1",
              "§6.3, Table 6.1", partial(counts_exact, table), min_budget="smoke",
              kind="consistency",
              detail=lambda: f"{int((table['delta'] == 0).sum())} of {len(published)} exact",
              tolerance="exact"),
        Claim("The CGLSTM layer behind Table 6.1 is a recurrent cell: its outputs never depend "
              "on later inputs", "§6.2, Eq. 6.5-6.8", partial(recurrent_cell, leaks),
              min_budget="smoke",
              detail=lambda: f"max change before step 28: {early[PUBLISHED_LAYER]:.2g} "
                             f"(published), {early['CGLSTM (cell)']:.2g} (cell)",
              kind="finding", tolerance="exact: zero change"),
    ]
