"""The ``full`` budget beside the settings the thesis states: where they agree, where not,
and why.

Each :class:`Stated` row names one setting of one artefact's ``full`` settings (a dotted path
into ``run.preset``) and where the thesis states it: a row of a transcribed prose file
(``data/thesis/prose_*.csv``), or, for a count the thesis writes as a word, the value and
the line that says it. :func:`table` reads both sides now, so the comparison follows the
code; a row that disagrees must carry its reason.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import partial
from typing import Any

import pandas as pd

from thesis_lib.statistics.claims import Claim
from thesis_lib.workbook import thesis
from thesis_lib.workbook.budgets import preset

#: Unit words of the prose files that scale a plain unit.
_SCALE = {"thousand steps": (1_000, "steps"), "million steps": (1_000_000, "steps")}


@dataclass(frozen=True)
class Stated:
    """One setting the thesis states, and ours at ``full``."""

    artefact: str
    setting: str  # dotted path into the artefact's settings, e.g. "train.epochs"
    prose: str = ""  # data/thesis/prose_<prose>.csv ...
    quantity: str = ""  # ... its row
    value: float | None = None  # or the value itself, for a number written as a word ...
    unit: str = ""  # ... its unit ...
    where: str = ""  # ... and the section and line that state it
    ours_unit: str | None = None  # what our setting counts, when not the thesis' unit ...
    ours_unit_setting: str = ""  # ... or the setting that says what it counts
    reason: str = ""  # why ours differs, when it does


def _ours(artefact: str, setting: str) -> Any:
    value: Any = preset(artefact, "full")
    for part in setting.split("."):
        value = value[part] if isinstance(value, Mapping) else getattr(value, part)
    return value


def _thesis(row: Stated) -> tuple[float, str, str]:
    """The stated value, its unit and its section."""
    if row.prose:
        prose = thesis.load(row.prose).set_index("quantity")
        stated = prose.loc[row.quantity]
        unit = str(stated["unit"]) if pd.notna(stated["unit"]) else ""
        factor, unit = _SCALE.get(unit, (1, unit))
        return float(stated["value"]) * factor, unit, f"§{stated['section']}"
    return float(row.value), row.unit, row.where


STATED: tuple[Stated, ...] = (
    # chapter 2
    Stated("sec_2_5_1", "steps", "prose_sac_rewards", "world_frame_training_episodes",
           ours_unit="steps",
           reason="the thesis counts episodes (100,000 world frame, 3.5 million robot "
                  "frame); we count env steps, and that many episodes are out of reach here"),
    Stated("sec_2_6", "episodes", "prose_timestep_window_loss", "dataset_episodes"),
    # chapter 5
    Stated("fig_5_5", "agent.steps", "prose_world_model_rewards", "training_episodes",
           ours_unit="steps",
           reason="the thesis trained 200,000 episodes per agent; we count env steps, and "
                  "that many episodes are out of reach here"),
    Stated("fig_5_5", "world_model.episodes", "prose_timestep_window_loss",
           "dataset_episodes"),
    Stated("figs_5_6_5_7", "test_episodes", "prose_world_model_rewards",
           "test_episodes_per_algorithm"),
    # chapter 6
    Stated("table_6_7", "seeds", value=3, unit="seeds",
           where="§6.3 (line 1229: three different seeds)"),
    Stated("table_6_7", "lstm_hidden", "prose_cglstm_benchmarks", "matched_lstm_hidden_size"),
    Stated("table_6_8", "seeds", value=5, unit="seeds",
           where="Table 6.8's note (line 1468: five runs)"),
    Stated("table_6_8", "tasks.adding.T", "prose_cglstm_benchmarks", "adding_sequence_length"),
    Stated("table_6_8", "tasks.adding.n_train", "prose_cglstm_benchmarks",
           "adding_train_examples"),
    Stated("table_6_8", "tasks.adding.n_val", "prose_cglstm_benchmarks",
           "adding_val_examples"),
    Stated("tables_6_4_6_5", "seeds", value=3, unit="seeds",
           where="§6.3 (line 1229: three different seeds)"),
    Stated("tables_6_4_6_5", "data.episodes", value=20_000, unit="episodes",
           where="§6.3 (line 1176: the full set of 20,000 episodes)"),
    Stated("tables_6_4_6_5", "data.subset", value=14_700, unit="episodes",
           where="§6.3 (lines 1178-1180: subsets of 14,700 episodes)",
           ours_unit_setting="data.subset_unit"),
    Stated("table_6_6", "data.episodes", "prose_fallingball_long_run",
           "long_run_episodes_figure_caption"),
    Stated("table_6_9", "episodes", "prose_timestep_window_loss", "dataset_episodes"),
    # chapter 7
    Stated("figs_7_7_7_8", "steps", "prose_horizon_preliminary", "training_steps"),
    Stated("figs_7_7_7_8", "fixed_horizon", "prose_horizon_preliminary", "fixed_horizon_steps"),
    Stated("tables_7_3_7_4", "steps", "prose_rl_setup", "lunarlander_training_steps"),
    Stated("tables_7_5_7_6", "steps", "prose_rl_setup", "litesocnavgym_training_steps"),
    Stated("tables_7_3_7_4", "seeds", value=5, unit="seeds",
           where="§7.4.3 (line 1842: five different random seeds)"),
    Stated("tables_7_3_7_4", "sac.batch_size", "prose_rl_setup", "batch_size"),
    Stated("tables_7_3_7_4", "dreamer.batch_size", "prose_rl_setup", "batch_size"),
    Stated("tables_7_3_7_4", "dreamer.deter", "prose_rl_setup", "hidden_size"),
    Stated("tables_7_3_7_4", "predictor.hidden", "prose_rl_setup", "hidden_size"),
    Stated("tables_7_3_7_4", "trainer.batch_size", "prose_rl_setup", "batch_size"),
)


def _number(value: Any) -> float | None:
    if isinstance(value, bool) or value is None:
        return None
    return float(value) if isinstance(value, int | float) else None


def table(rows: tuple[Stated, ...] = STATED) -> pd.DataFrame:
    """One row per stated setting: artefact, setting, thesis value (unit, where), ours at
    ``full``, whether they agree, and the reason where they do not."""
    out = []
    for row in rows:
        stated, unit, where = _thesis(row)
        ours = _ours(row.artefact, row.setting)
        ours_unit = (_ours(row.artefact, row.ours_unit_setting) if row.ours_unit_setting
                     else row.ours_unit or unit)
        number = _number(ours)
        agrees = (ours_unit == unit and number is not None
                  and abs(number - stated) <= 1e-9 * max(1.0, abs(stated)))
        out.append({"artefact": row.artefact, "setting": row.setting, "thesis": stated,
                    "thesis_unit": unit, "where": where, "ours_full": repr(ours),
                    "ours_unit": ours_unit, "agrees": agrees,
                    "reason": "" if agrees else row.reason})
    return pd.DataFrame(out)


def unexplained(frame: pd.DataFrame) -> list[str]:
    """The settings that differ from the thesis without a reason."""
    bad = frame[~frame["agrees"] & (frame["reason"].str.len() == 0)]
    return [f"{a}: {s}" for a, s in zip(bad["artefact"], bad["setting"], strict=True)]


# ----- the page's own claims (its notebook's verdict cell) ------------------------------
def every_difference_explained(stated: pd.DataFrame) -> bool:
    """Every setting that differs from the thesis' value says why
    (:func:`unexplained` is empty)."""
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
