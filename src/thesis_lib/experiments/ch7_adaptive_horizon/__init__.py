"""SAC + CGLSTM with an adaptive or a fixed prediction horizon (thesis §7.3, §7.4.1, Figs
7.7 and 7.8), and the look-ahead settings the chapter-7 comparison shares.

Each variant trains :func:`thesis_lib.agents.adaptive_sac.train_adaptive_sac` on
LunarLander-v3 (continuous) with the same seeds and steps; only the horizon rule differs:
``AdaptiveHorizon(SET_A)``, ``AdaptiveHorizon(SET_B)`` or ``FixedHorizon(8)``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from thesis_lib.agents.adaptive_sac import ENV_ID, ENV_KWARGS, train_adaptive_sac
from thesis_lib.agents.horizon import SET_A, SET_B, AdaptiveHorizon, FixedHorizon
from thesis_lib.foundation.paths import DATA_DIR
from thesis_lib.foundation.settings import ExperimentSettings, Settings, per_budget
from thesis_lib.foundation.training_runs import TrainingRun, checkpoint_in


@dataclass(frozen=True, kw_only=True)
class SB3Params(Settings):
    """Keyword arguments of one SB3 algorithm, one typed field each. A field left at
    ``None`` is not passed (SB3's own default holds); :meth:`sb3_kwargs` is the one place
    the fields become SB3's keyword arguments."""

    def sb3_kwargs(self) -> dict[str, Any]:
        """SB3's keyword arguments, in field order: every field that is not ``None``, and
        ``net_arch`` as ``policy_kwargs={"net_arch": [...]}``."""
        out: dict[str, Any] = {}
        for name in self.keys():
            value = getattr(self, name)
            if value is None:
                continue
            if name == "net_arch":
                out["policy_kwargs"] = {"net_arch": list(value)}
            else:
                out[name] = value
        return out


@dataclass(frozen=True, kw_only=True)
class SACParams(SB3Params):
    """SB3 SAC's hyper-parameters that chapter 7 sets (the others: SB3's defaults)."""

    learning_rate: float | None = None
    """Adam's learning rate of the actor and the critics (None: SB3's)"""
    batch_size: int | None = None
    """transitions per gradient step (None: SB3's)"""
    tau: float | None = None
    """soft-update coefficient of the target critics (None: SB3's)"""
    learning_starts: int | None = None
    """env steps of random actions before the first update (None: SB3's)"""
    net_arch: tuple[int, ...] | None = None
    """hidden layers of the actor and the critics, SB3's ``policy_kwargs["net_arch"]``
    (None: SB3's)"""


#: SAC's hyper-parameters for LunarLanderContinuous from the rl-baselines3-zoo; the budgets
#: change ``learning_starts``, the batch and the network around them.
SAC_ZOO = SACParams(learning_rate=7.3e-4, batch_size=256, tau=0.01, learning_starts=1_000)
#: The SB3 baselines' test successes every few thousand steps, per environment, algorithm,
#: configuration and seed, by ``benchmarks/steps_to_competence.py`` (plain SAC's landings
#: on LunarLander among them); read it with :func:`read_steps_to_competence`.
STEPS_TO_COMPETENCE_FILE = DATA_DIR / "measured" / "steps_to_competence.csv"
#: The columns of :data:`STEPS_TO_COMPETENCE_FILE` (data/measured/README.md says what each
#: holds).
STEPS_TO_COMPETENCE_COLUMNS = ("env", "algo", "config", "seed", "step", "success_rate",
                               "success_reading", "episodes", "mean_return", "train_cpu_s",
                               "train_seconds", "machine", "measured")
#: The day LunarLander's test episodes began to count a success as *landed*
#: (:mod:`thesis_lib.agents.landing`); before it a success was *at rest*.
LANDED_READING_SINCE = "2026-12-19"
#: ``medium``: the env steps after which plain SAC with :data:`SAC_MEDIUM` lands in at least
#: 90 % of the noise-free test episodes on every measured seed (:func:`steps_to_competence`
#: on :data:`STEPS_TO_COMPETENCE_FILE`), with a margin; a test holds it to the file.
MEDIUM_STEPS = 150_000
#: ``medium``'s SAC: the thesis' batch 64 and networks [256, 256] (§7.4.3), rl-zoo's rates and
#: learning starts (10k). Chosen over rl-zoo's batch 256 by the measurement of
#: :data:`STEPS_TO_COMPETENCE_FILE` (the Tables 7.3/7.4 notebook plots both); a batch of 64
#: also costs less per step, and it is the thesis' own setting.
SAC_MEDIUM = SAC_ZOO.replace(batch_size=64, learning_starts=10_000, net_arch=(256, 256))
#: The configuration of ``benchmarks/steps_to_competence.py`` that :data:`SAC_MEDIUM` is.
MEDIUM_MEASURED_AS = "thesis"


@dataclass(frozen=True, kw_only=True)
class PredictorParams(Settings):
    """The keyword arguments of ``SequencePredictor`` that chapter 7 sets (its signature
    holds the defaults of the others: cell, target, ...)."""

    window: int
    """entries (state, action, done) the predictor reads at most"""
    hidden: int
    """hidden units of its CGLSTM"""


@dataclass(frozen=True, kw_only=True)
class TrainerParams(Settings):
    """The keyword arguments of ``PredictorTrainer`` that chapter 7 sets: the predictor's
    online training during SAC's."""

    train_every: int
    """env steps between predictor training rounds"""
    gradient_steps: int
    """Adam steps per round"""
    batch_size: int
    """windows per Adam step"""
    learning_starts: int
    """env steps before the predictor's first training round"""


@dataclass(frozen=True, kw_only=True)
class WrapperParams(Settings):
    """The keyword arguments of ``PredictiveHorizonWrapper`` that chapter 7 sets (its
    signature holds the defaults of the others: candidates, noise, ...)."""

    min_train_steps: int
    """predictor gradient steps before its predictions are used (before: ``s_t``
    repeated in their place)"""


@dataclass(frozen=True, kw_only=True)
class LookAhead(Settings):
    """The CGLSTM look-ahead of a SAC + CGLSTM agent: keyword arguments of its three
    parts, whose own signatures hold the defaults of everything not named here."""

    predictor: PredictorParams
    """keyword arguments of ``SequencePredictor`` (window, hidden)"""
    trainer: TrainerParams
    """keyword arguments of ``PredictorTrainer`` (its online training during SAC's)"""
    wrapper: WrapperParams
    """keyword arguments of ``PredictiveHorizonWrapper`` (when the look-ahead starts)"""


#: One look-ahead per budget, for Figs 7.7/7.8 and the chapter-7 comparison alike.
LOOKAHEAD = per_budget(
    smoke=LookAhead(predictor=PredictorParams(window=8, hidden=8),
                    trainer=TrainerParams(train_every=20, gradient_steps=2, batch_size=16,
                                          learning_starts=100),
                    wrapper=WrapperParams(min_train_steps=2)),
    small=LookAhead(predictor=PredictorParams(window=32, hidden=32),
                    trainer=TrainerParams(train_every=10, gradient_steps=5, batch_size=64,
                                          learning_starts=500),
                    wrapper=WrapperParams(min_train_steps=20)),
    # medium: small's look-ahead. The thesis' hidden-256 CGLSTM (full) costs several times
    # SAC's own step on a CPU (the full rates of data/measured/steps_per_second.csv); the
    # rules compared share one predictor, so its size is not what the claims are about.
    # §7.4.3: hidden 256 and batch 64 for every model
    full=LookAhead(predictor=PredictorParams(window=32, hidden=256),
                   trainer=TrainerParams(train_every=10, gradient_steps=10, batch_size=64,
                                         learning_starts=10_000),
                   wrapper=WrapperParams(min_train_steps=100)),
)


@dataclass(frozen=True, kw_only=True)
class AdaptiveHorizonSettings(ExperimentSettings, LookAhead):
    """Figs 7.7 / 7.8: one SAC + CGLSTM run per horizon rule."""

    steps: int
    """env steps per variant and seed (the thesis: 500,000)"""
    fixed_horizon: int = 8
    """the horizon of the fixed baseline"""
    smooth: int
    """episodes in the rolling mean of the curves"""
    sac: SACParams
    """SB3 SAC's hyper-parameters"""


SETTINGS = per_budget(
    smoke=AdaptiveHorizonSettings(
        seeds=1, steps=300, smooth=2, **LOOKAHEAD["smoke"],
        sac=SAC_ZOO.replace(learning_starts=100, batch_size=32, net_arch=(32, 32))),
    small=AdaptiveHorizonSettings(
        seeds=1, steps=5_000, smooth=5, **LOOKAHEAD["small"],
        sac=SAC_ZOO.replace(learning_starts=500, net_arch=(64, 64))),
    # medium: the learned regime, sized by plain SAC's steps to competence; its set B and
    # fixed-8 runs are the Tables 7.3/7.4 hybrids of the same seed (one run, trained once)
    medium=AdaptiveHorizonSettings(
        seeds=2, steps=MEDIUM_STEPS, smooth=10, **LOOKAHEAD["medium"], sac=SAC_MEDIUM),
    full=AdaptiveHorizonSettings(
        seeds=1, steps=500_000, smooth=20, **LOOKAHEAD["full"],
        sac=SAC_ZOO.replace(batch_size=64, learning_starts=10_000, net_arch=(256, 256))),
)


def migrate_steps_to_competence(table: pd.DataFrame) -> pd.DataFrame:
    """Rows of :data:`STEPS_TO_COMPETENCE_FILE` with :data:`STEPS_TO_COMPETENCE_COLUMNS`,
    in that order. Rows from before the file had ``env`` and ``algo`` are plain SAC on
    LunarLander, tested by the *at rest* reading (they were all measured before
    :data:`LANDED_READING_SINCE`, which one measured later would contradict: an error);
    their ``episodes`` and ``train_cpu_s`` were not recorded (NaN)."""
    table = table.copy()
    if "success_reading" not in table:
        late = table["measured"].astype(str) >= LANDED_READING_SINCE
        if late.any():
            raise ValueError(f"{int(late.sum())} row(s) measured from {LANDED_READING_SINCE} "
                             "on have no success_reading: landed or at rest cannot be told")
    fill = {"env": "lunarlander", "algo": "sac", "success_reading": "at_rest",
            "episodes": float("nan"), "train_cpu_s": float("nan")}
    for column, value in fill.items():
        if column not in table:
            table[column] = value
    extra = [c for c in table.columns if c not in STEPS_TO_COMPETENCE_COLUMNS]
    return table[[*STEPS_TO_COMPETENCE_COLUMNS, *extra]]


def read_steps_to_competence(path: str | Path = STEPS_TO_COMPETENCE_FILE,
                             env: str | None = None, algo: str | None = None
                             ) -> pd.DataFrame:
    """The rows of ``path`` (:func:`migrate_steps_to_competence`d; none if it is missing),
    those of environment ``env`` and algorithm ``algo`` where given."""
    table = (pd.read_csv(path) if Path(path).exists()
             else pd.DataFrame(columns=STEPS_TO_COMPETENCE_COLUMNS))
    table = migrate_steps_to_competence(table)
    keep = pd.Series(True, index=table.index)
    for column, value in (("env", env), ("algo", algo)):
        if value is not None:
            keep &= table[column] == value
    return table[keep].reset_index(drop=True)


def steps_to_competence(measured: pd.DataFrame, gate: float = 0.9, confirm: int = 2
                        ) -> pd.DataFrame:
    """Per configuration and seed of ``measured`` (rows ``config``, ``seed``, ``step``,
    ``success_rate``; and per ``env`` and ``algo`` where it has them): the first step that
    opens ``confirm`` tests in a row at or above ``gate`` (NaN if none), and the last step
    tested. A missing ``success_rate`` (NaN) is below any gate."""
    keys = [c for c in ("env", "algo", "config", "seed") if c in measured]
    rows = []
    for key, g in measured.sort_values("step").groupby(keys):
        ok = (g["success_rate"] >= gate).to_numpy()
        first = next((int(g["step"].iloc[i]) for i in range(len(ok) - confirm + 1)
                      if ok[i:i + confirm].all()), float("nan"))
        rows.append({**dict(zip(keys, key, strict=True)), "competent_from_step": first,
                     "last_step_tested": int(g["step"].max())})
    return pd.DataFrame(rows, columns=[*keys, "competent_from_step", "last_step_tested"])


def rule_tag(rule: Callable[[float], int]) -> str:
    """A horizon rule in a file name: ``fixed8``, ``adaptive1-2-4-8-16``."""
    if isinstance(rule, FixedHorizon):
        return f"fixed{rule.steps}"
    if isinstance(rule, AdaptiveHorizon):
        return "adaptive" + "-".join(map(str, rule.horizons))
    return type(rule).__name__.lower()


def hybrid_checkpoint(store: str | Path, rule: Callable[[float], int], steps: int, seed: int,
                      look: Mapping[str, Any], sac: SACParams, *,
                      env_id: str = ENV_ID, env_kwargs: Mapping[str, Any] = ENV_KWARGS) -> Path:
    """Where a SAC + CGLSTM run lives in the store: named by environment, rule and seed and
    keyed by everything it trains with, so Figs 7.7/7.8 and Tables 7.3-7.6 share a run
    whenever their settings match."""
    settings = {"rule": repr(rule), "steps": steps, "seed": seed, "env_id": env_id,
                "env_kwargs": dict(env_kwargs), "sac": sac.sb3_kwargs(),
                **{k: dict(look[k]) for k in ("predictor", "trainer", "wrapper")}}
    name = f"{env_id.split('-')[0].lower()}-sac_cglstm_{rule_tag(rule)}-s{seed}"
    return checkpoint_in(store, name, settings, ".zip")


def hybrid_run(store: str | Path, rule: Callable[[float], int], steps: int, seed: int,
               look: Mapping[str, Any], sac: SACParams, *, env_id: str = ENV_ID,
               env_kwargs: Mapping[str, Any] = ENV_KWARGS) -> TrainingRun:
    """The declared training run of one SAC + CGLSTM variant (``look``: a
    :class:`LookAhead`, or settings that hold one)."""
    ckpt = hybrid_checkpoint(store, rule, steps, seed, look=look, sac=sac, env_id=env_id,
                             env_kwargs=env_kwargs)
    kwargs = {"rule": rule, "steps": steps, "seed": seed, "checkpoint": ckpt, "env_id": env_id,
              "env_kwargs": dict(env_kwargs), "sac": sac.sb3_kwargs(),
              **{k: dict(look[k]) for k in ("predictor", "trainer", "wrapper")}}
    family = f"sac_cglstm_{'fixed' if isinstance(rule, FixedHorizon) else 'adaptive'}"
    return TrainingRun(ckpt.stem.rsplit("-", 1)[0], ckpt, train_adaptive_sac, kwargs=kwargs,
                       steps=steps,
                       family=f"{family}@{env_id}:{dict(look['predictor']).get('hidden')}")


def variants(fixed_horizon: int) -> dict[str, Callable[[float], int]]:
    """Figs 7.7/7.8's three horizon rules, by the labels the notebook shows."""
    return {"set A": AdaptiveHorizon(SET_A), "set B": AdaptiveHorizon(SET_B),
            f"fixed {fixed_horizon}": FixedHorizon(fixed_horizon)}


def training_runs(params: Mapping[str, Any], preset: AdaptiveHorizonSettings,
                  seeds: Sequence[int], store: Path) -> list[TrainingRun]:
    """Figs 7.7/7.8: every variant for every seed."""
    return [hybrid_run(store, rule, preset.steps, seed, look=preset, sac=preset.sac)
            for rule in variants(preset.fixed_horizon).values() for seed in seeds]
