"""The claims about Eq. 7.6's weighted success/efficiency score (notebook
``ch7_eq_7_6_weighted_score``: §7.5 and §7.6.2, on the thesis' own Tables 7.3-7.6) as
checks on the printed numbers.

Each check takes ``printed``, the notebook's join of a results table with its efficiency
table, one row per environment and model: ``environment``, ``model``,
``weighted_success_efficiency`` (the printed score) and ``eq_7_6`` (Eq. 7.6 recomputed
from the printed success rate and path length,
:func:`thesis_lib.agents.metrics.weighted_success_efficiency`). The numbers are exact
transcriptions, so each check is a plain comparison within a stated ``tolerance`` and
returns a bool. :func:`eq_7_6_claims` states the notebook's claims with them.
"""

from __future__ import annotations

from functools import partial

import pandas as pd

from thesis_lib.statistics.claims import Claim

#: The agent the thesis proposes, as Table 7.4 names it.
PROPOSED = "SAC + CGLSTM (Adaptive Prediction Horizon)"

#: The score column the thesis prints, and ours.
PRINTED, RECOMPUTED = "weighted_success_efficiency", "eq_7_6"


def follows_eq_7_6(printed: pd.DataFrame, tolerance: float) -> bool:
    """§7.5, Eq. 7.6: every printed score is within ``tolerance`` (the printed rounding) of
    Eq. 7.6 recomputed from the printed inputs."""
    return bool(((printed[PRINTED] - printed[RECOMPUTED]).abs() <= tolerance).all())


def top_scorers(printed: pd.DataFrame, environment: str, column: str, tolerance: float
                ) -> set[str]:
    """The models of ``environment`` whose ``column`` is within ``tolerance`` of the top
    score: ties count as ties."""
    rows = printed[printed["environment"] == environment]
    return set(rows.loc[rows[column] >= rows[column].max() - tolerance, "model"])


def has_highest_score(printed: pd.DataFrame, environment: str, model: str,
                      tolerance: float) -> bool:
    """§7.6.2, Tables 7.4 / 7.6: ``model`` has the highest Eq. 7.6 score (recomputed) of
    ``environment``, a tie within ``tolerance`` counting as highest."""
    return model in top_scorers(printed, environment, RECOMPUTED, tolerance)


def eq_7_6_claims(printed: pd.DataFrame, lunarlander: str, litesocnavgym: str,
                  tolerance: float) -> list[Claim]:
    """Eq. 7.6's claims on the notebook's *printed* join (with its ``residual`` and
    ``follows`` columns), for the environments labelled ``lunarlander`` and
    ``litesocnavgym``, ties and matches within ``tolerance``."""

    def best(env: str, column: str) -> str:  # ties count as ties
        return " = ".join(sorted(top_scorers(printed, env, column, tolerance)))

    within = f"within {tolerance:g} (ties count)"
    return [
        Claim("The printed weighted scores follow from Eq. 7.6 and the printed inputs",
              "§7.5, Eq. 7.6", partial(follows_eq_7_6, printed, tolerance), min_budget="smoke",
              detail=lambda: f"{int(printed['follows'].sum())} of {len(printed)} rows within "
                             f"{tolerance}; median |residual| "
                             f"{printed['residual'].abs().median():.2f}",
              kind="finding", tolerance=f"every row within {tolerance:g}"),
        Claim("On LunarLander the proposed agent has the highest weighted score (Eq. 7.6 "
              "recomputed; ties within the tolerance count)", "§7.6.2, Table 7.4",
              partial(has_highest_score, printed, lunarlander, PROPOSED, tolerance=tolerance),
              min_budget="smoke",
              detail=lambda: f"printed best: {best(lunarlander, PRINTED)}; "
                             f"recomputed best: {best(lunarlander, RECOMPUTED)}",
              kind="finding", tolerance=within),
        Claim("On LiteSocNavGym DreamerV3 has the highest weighted score (Eq. 7.6 recomputed)",
              "§7.6.2, Table 7.6",
              partial(has_highest_score, printed, litesocnavgym, "DreamerV3",
                      tolerance=tolerance),
              min_budget="smoke",
              detail=lambda: f"printed best: {best(litesocnavgym, PRINTED)}; "
                             f"recomputed best: {best(litesocnavgym, RECOMPUTED)}",
              kind="finding", tolerance=within),
    ]
