"""The claims of §7.3.4 (notebook ``ch7_sec_7_3_4_dreamer_cglstm``: DreamerV3 with a CGLSTM
RSSM cell, :mod:`thesis_lib.experiments.ch7_dreamer_cell`) and the abstract's reward gain
as checks on our results.

Each takes ``per_seed``, the notebook's table of one row per cell and training seed
(``model`` named as in :data:`thesis_lib.experiments.ch7_dreamer_cell.CELLS`, ``seed``,
``test_return``, ``open_loop_mse_mean``), and returns an
:class:`~thesis_lib.statistics.evidence.Outcome`. :func:`sec_7_3_4_claims` states the
notebook's claims with them.

:func:`dreamer_reward_gain_about` is the abstract's reward gain as a pure function of the
two DreamerV3 variants' per-seed returns, for the chapter-7 comparison notebooks, where the
thesis measured it (Tables 7.3/7.5); :func:`thesis_gain_is_about` checks the thesis' own
rows of those tables against the same band (they give −12.5 % and +54 %, not about 5 %).
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import partial

import pandas as pd

from thesis_lib.experiments.ch7_dreamer_cell import CELLS
from thesis_lib.statistics import evidence, intervals
from thesis_lib.statistics.claims import Claim, Gate
from thesis_lib.statistics.evidence import Outcome

#: Our reading of "about x % more reward" (abstract): within half of x either way (2.5-7.5 %
#: for the abstract's 5 %), so a gain of 0 never counts as "about 5 % more".
GAIN_SHARE = 0.5
#: The most return an episode can pay, where the environment caps it (CartPole-v1: 500
#: steps of +1). A test return at the cap hides how much more the agent could collect.
RETURN_CAP = {"CartPole-v1": 500.0, "CartPole-v0": 200.0}
#: The DreamerV3 rows of the thesis' Tables 7.3/7.5, as each table names them.
THESIS_GRU, THESIS_CGLSTM = ("DreamerV3 (GRU)", "DreamerV3"), "DreamerV3 + CGLSTM"


def gain_band(claimed_gain_pct: float, share: float = GAIN_SHARE) -> tuple[float, float]:
    """The band "about ``claimed_gain_pct`` % more" admits: ``share`` of it either way."""
    half = abs(claimed_gain_pct) * share
    return claimed_gain_pct - half, claimed_gain_pct + half


def _by_cell(per_seed: pd.DataFrame) -> dict[str, pd.DataFrame]:
    return {m: g.set_index("seed") for m, g in per_seed.groupby("model")}


def predicts_better_open_loop(per_seed: pd.DataFrame) -> Outcome:
    """§7.3.4: with the CGLSTM cell the world model predicts better open loop: a lower mean
    MSE over the imagined steps than the GRU's, separated over seeds
    (:func:`~thesis_lib.statistics.evidence.better`, one-sided Welch at 5 %)."""
    by_cell = _by_cell(per_seed)
    return evidence.better(by_cell[CELLS["cglstm"]]["open_loop_mse_mean"],
                           by_cell[CELLS["gru"]]["open_loop_mse_mean"], lower=True,
                           names=("CGLSTM", "GRU"))


def dreamer_reward_gain_about(gru_returns: Mapping[int, float] | pd.Series,
                              cglstm_returns: Mapping[int, float] | pd.Series,
                              claimed_gain_pct: float) -> Outcome:
    """Abstract: DreamerV3 + CGLSTM collects about ``claimed_gain_pct`` % more return than
    DreamerV3 (GRU), from each variant's test return per training seed (seed → return; the
    seeds both ran are paired). The gain is taken seed by seed; its 95 % interval over seeds
    must lie within :func:`gain_band` (:func:`~thesis_lib.statistics.evidence.about`):
    inside holds, entirely outside fails, otherwise inconclusive; so is one seed, and a GRU
    return at or below 0 on some seed (a percentage of it means nothing)."""
    gru, cg = pd.Series(gru_returns, dtype=float), pd.Series(cglstm_returns, dtype=float)
    seeds = gru.index.intersection(cg.index)
    gru, cg = gru[seeds], cg[seeds]
    if (gru <= 0).any():
        return Outcome(evidence.INCONCLUSIVE,
                       f"the GRU's return is ≤ 0 on seed(s) {list(gru.index[gru <= 0])}: a "
                       "gain in % of it means nothing")
    gains = 100 * (cg / gru - 1)
    return evidence.about(*intervals.mean_interval(gains), claimed_gain_pct,
                          band=gain_band(claimed_gain_pct), what="reward gain %")


def reward_gain_about(per_seed: pd.DataFrame, claimed_gain_pct: float) -> Outcome:
    """Abstract, §7.3.4: :func:`dreamer_reward_gain_about` on the notebook's per-seed test
    returns (``test_return``) of the two cells."""
    by_cell = _by_cell(per_seed)
    return dreamer_reward_gain_about(by_cell[CELLS["gru"]]["test_return"],
                                     by_cell[CELLS["cglstm"]]["test_return"],
                                     claimed_gain_pct)


def at_the_cap(per_seed: pd.DataFrame, cap: float | None) -> list[str]:
    """Which cell and seed has a test return at the environment's ``cap`` (none without a
    cap): e.g. ``["DreamerV3 + CGLSTM seed 0 (500)"]``."""
    if cap is None:
        return []
    hit = per_seed[per_seed["test_return"] >= cap * (1 - 1e-9)]
    return [f"{r.model} seed {r.seed} ({r.test_return:g})" for r in hit.itertuples()]


def thesis_reward_gain_pct(table: pd.DataFrame) -> float:
    """The DreamerV3 + CGLSTM's average return over DreamerV3's (GRU) in a thesis table
    (Table 7.3 or 7.5: ``model``, ``avg_return``), in %."""
    ret = table.set_index("model")["avg_return"].astype(float)
    gru = next(ret[m] for m in THESIS_GRU if m in ret.index)
    return float(100 * (ret[THESIS_CGLSTM] / gru - 1))


def thesis_gain_is_about(table: pd.DataFrame, claimed_gain_pct: float) -> bool:
    """Whether a thesis table's own DreamerV3 rows (:func:`thesis_reward_gain_pct`) give
    about ``claimed_gain_pct`` % more return, inside :func:`gain_band`: a check of the
    thesis' numbers against its words."""
    lo, hi = gain_band(claimed_gain_pct)
    return bool(lo <= thesis_reward_gain_pct(table) <= hi)


def sec_7_3_4_claims(per_seed: pd.DataFrame, table: pd.DataFrame, random_return: float,
                     claimed_gain_pct: float, *, steps: int, env_id: str,
                     thesis_tables: Mapping[str, pd.DataFrame]) -> list[Claim]:
    """§7.3.4's claims on the cells' *per_seed* rows on ``env_id``, gated on both cells
    learning: each one's mean final training return in the notebook's *table* (index:
    model) at least twice a random policy's ``random_return`` after ``steps`` env steps. The
    reward gain (``claimed_gain_pct``, the abstract's) is also gated on no test return at
    the environment's cap (:data:`RETURN_CAP`); and the thesis' own DreamerV3 rows
    (*thesis_tables*: name → Table 7.3 or 7.5) are checked against the same band."""
    gru, cg = table.loc[CELLS["gru"]], table.loc[CELLS["cglstm"]]

    def learns() -> bool:
        return bool(min(gru["final_training_return"], cg["final_training_return"])
                    >= 2 * random_return)

    learning = (f"GRU {gru['final_training_return']:.0f}, CGLSTM "
                f"{cg['final_training_return']:.0f}, random {random_return:.0f} after "
                f"{steps:,} steps")
    learned = Gate("both cells learn: each one's final training return is at least twice a "
                   "random policy's", learns, lambda: learning)
    cap = RETURN_CAP.get(env_id)
    capped = at_the_cap(per_seed, cap)
    below_cap = Gate(learned.text + f"; and no test return at {env_id}'s cap"
                     + (f" of {cap:g} (a capped return cannot show a gain)" if cap else ""),
                     lambda: learns() and not capped,
                     lambda: learning + ("; at the cap: " + ", ".join(capped) if capped
                                         else "; none at the cap"))
    lo, hi = gain_band(claimed_gain_pct)
    band = f"{lo:g}–{hi:g} %"
    claims = [
        Claim("With the CGLSTM cell the world model predicts better open loop (lower mean MSE "
              "over the imagined steps, separated over seeds)", "§7.3.4",
              partial(predicts_better_open_loop, per_seed), min_budget="smoke", gate=learned,
              kind="finding", tolerance="one-sided Welch over seeds at 5 %"),
        Claim(f"On {env_id}, DreamerV3 + CGLSTM collects about {claimed_gain_pct:g} % more "
              f"test reward than DreamerV3 (GRU) (its 95 % interval over seeds within {band})",
              "Abstract, §7.3.4", partial(reward_gain_about, per_seed, claimed_gain_pct),
              min_budget="smoke", gate=below_cap, kind="finding",
              tolerance=f"95 % interval within {band} (half the claim either way; 0 % is "
                        "outside)"),
    ]
    for name, published in thesis_tables.items():
        gain = thesis_reward_gain_pct(published)
        claims.append(Claim(
            f"The thesis' own {name} gives DreamerV3 + CGLSTM about {claimed_gain_pct:g} % more "
            f"return than DreamerV3 (GRU) (within {band})", f"Abstract, {name}",
            partial(thesis_gain_is_about, published, claimed_gain_pct), min_budget="smoke",
            kind="consistency", detail=lambda gain=gain, name=name: f"{name} gives {gain:+.1f} %",
            tolerance=f"within {band}"))
    return claims
