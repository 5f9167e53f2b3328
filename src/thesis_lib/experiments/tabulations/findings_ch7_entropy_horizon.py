"""The consistency checks of Table 7.1 (§7.3.2, Eq. 7.2; notebook
``ch7_table_7_1_entropy_horizon``): the library's entropy → horizon rule
(:class:`thesis_lib.agents.horizon.AdaptiveHorizon`) against the thesis' table. They read
the notebook's *ours* (one row per entropy range of the rule: ``at_min``, the horizon at
the lower edge, and ``just_below_max``, at the largest float below the upper edge), the
comparison *table* beside the transcribed *published* one (its ``delta`` column) and the
rule scanned over a *grid* of entropies. The mapping is exact, so each is an exact
comparison.
"""

from __future__ import annotations

from functools import partial

import numpy as np
import pandas as pd

from thesis_lib.agents.horizon import AdaptiveHorizon
from thesis_lib.statistics.claims import Claim


def ranges_match(table: pd.DataFrame, published: pd.DataFrame) -> bool:
    """§7.3.2, Table 7.1: every entropy range maps to the thesis' horizon (``delta`` 0) and
    the comparison has a row for each of the thesis' ranges."""
    return bool((table["delta"] == 0).all()) and len(table) == len(published)


def constant_within_ranges(ours: pd.DataFrame) -> bool:
    """§7.3.2, Eq. 7.2: within a range the horizon is constant, so the ranges are closed
    below and open above: the horizon at each lower edge equals the one just below the
    upper edge."""
    return bool((ours["at_min"] == ours["just_below_max"]).all())


def never_shorter_when_more_uncertain(rule: AdaptiveHorizon, grid: np.ndarray) -> bool:
    """§7.3.2: a more uncertain policy never gets a shorter horizon: ``rule`` never falls
    along the increasing entropies of ``grid``."""
    return bool(np.all(np.diff(rule(grid)) >= 0))


def table_7_1_claims(table: pd.DataFrame, published: pd.DataFrame, ours: pd.DataFrame,
                     rule: AdaptiveHorizon, grid: np.ndarray) -> list[Claim]:
    """Table 7.1's consistency checks of ``rule`` (set B) on the notebook's results."""
    agree = table["delta"] == 0
    return [
        Claim("Each entropy range of Table 7.1 maps to the horizon the thesis gives",
              "§7.3.2, Table 7.1", partial(ranges_match, table, published), min_budget="smoke",
              kind="consistency", detail=lambda: f"{int(agree.sum())} of {len(published)} ranges",
              tolerance="exact, every range"),
        Claim("Within a range the horizon is constant (closed below, open above)",
              "§7.3.2, Eq. 7.2", partial(constant_within_ranges, ours), min_budget="smoke",
              kind="consistency", tolerance="exact, at both edges"),
        Claim("A more uncertain policy never gets a shorter horizon", "§7.3.2",
              partial(never_shorter_when_more_uncertain, rule, grid), min_budget="smoke",
              kind="consistency",
              detail=lambda: f"{grid.size} entropies in [{grid[0]:.1f}, {grid[-1]:.1f}]",
              tolerance="exact, over the grid"),
    ]
