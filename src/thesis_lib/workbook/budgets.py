"""Budget presets: how much compute each experiment spends at ``smoke``, ``small``, ``full``.

- ``smoke``: the whole workbook in minutes on 2 CPU cores (CI). Numbers are *not* comparable
  with the thesis and every table says so.
- ``small``: a laptop in tens of minutes per notebook; trends become visible.
- ``full``: the thesis' own settings (episodes, steps, seeds); GPU-sized.

Notebooks read their settings here (``run.preset.steps``) so they stay short, and so that
Table 6.2-style tables of hyper-parameters can be generated from the ``full`` presets.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from thesis_lib.workbook.params import BUDGETS


@dataclass(frozen=True)
class Preset:
    """The settings of one experiment at one budget. ``seeds`` is the default seed count."""

    seeds: int
    settings: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "settings", MappingProxyType(dict(self.settings)))

    def __getattr__(self, name: str) -> Any:
        try:
            return self.settings[name]
        except KeyError:
            raise AttributeError(f"preset has no setting {name!r}") from None

    def __getitem__(self, name: str) -> Any:
        return self.settings[name]


def _same_for_all(preset: Preset) -> dict[str, Preset]:
    return {b: preset for b in BUDGETS}


#: Experiments that only tabulate the library or the thesis: no compute, one "seed".
TABULATION = _same_for_all(Preset(seeds=1))

PRESETS: dict[str, dict[str, Preset]] = {
    "table_4_1": TABULATION,
    "table_7_1": TABULATION,
    "table_7_2": TABULATION,
    "eq_7_6": TABULATION,
    "figs_2_1_7_10": TABULATION,
    # Figure 2.3: scripted episodes (a few seconds each).
    "fig_2_3": {b: Preset(seeds=n) for b, n in (("smoke", 2), ("small", 5), ("full", 10))},
    # Figure 3.2: (stochastic) gradient descent on a one-dimensional loss.
    "fig_3_2": {
        "smoke": Preset(seeds=3, settings={"steps": 60, "grad_noise": 0.2}),
        "small": Preset(seeds=10, settings={"steps": 200, "grad_noise": 0.2}),
        "full": Preset(seeds=30, settings={"steps": 500, "grad_noise": 0.2}),
    },
}


# ----- chapter 2: §2.5.1, SAC in the world and the robot frame -------------------------
#: SAC env steps per frame and seed (the same for both frames), SB3's ``learning_starts``,
#: greedy test episodes per trained model, steps between resumable checkpoints. The
#: thesis counted episodes (100,000 and 3.5 million), out of reach here at ~50 steps/s.
PRESETS["sec_2_5_1"] = {
    "smoke": Preset(1, {"steps": 200, "learning_starts": 100, "test_episodes": 3,
                        "save_every": 100}),
    "small": Preset(2, {"steps": 12_000, "learning_starts": 100, "test_episodes": 50,
                        "save_every": 2_000}),
    "full": Preset(3, {"steps": 1_000_000, "learning_starts": 100, "test_episodes": 500,
                       "save_every": 50_000}),
}

# ----- chapter 2: the §2.6 world-model grid (and Figs 2.4/2.5) --------------------------
#: Random-policy episodes per timestep; the LSTM world model's training (L1, Adam 6e-4,
#: hidden 256) and the VAE's. ``max_windows`` caps the training windows per model.
PRESETS["sec_2_6"] = {
    "smoke": Preset(1, {"episodes": 8, "train": {"epochs": 1, "max_windows": 256},
                        "vae": {"epochs": 1}}),
    "small": Preset(2, {"episodes": 150, "train": {"epochs": 25, "patience": 4,
                                                  "max_windows": 6_000},
                        "vae": {"epochs": 20, "patience": 4}}),
    "full": Preset(3, {"episodes": 1_000,  # §2.6: 1,000 episodes
                       "train": {"epochs": 100, "patience": 10, "max_windows": None},
                       "vae": {"epochs": 100, "patience": 10}}),
}

# ----- chapter 5: world models + Dueling DQN (§5.3, Figs 5.5-5.7) ----------------------
#: One world model (VAE + LSTM on random-policy episodes) shared by the agents; each agent
#: trains for ``steps`` env steps. The thesis trained 200,000 episodes (§5.3), far beyond
#: ``full`` here. ``train_freq`` 4 at smoke/small (one update per 4 steps, 3x faster), 1
#: (the workbook's reading of the author's code) at full.
_CH5 = {
    "smoke": {"world_model": {"episodes": 10, "vae": {"epochs": 1}, "lstm": {"epochs": 1}},
              "agent": {"steps": 300, "learning_starts": 64, "train_freq": 4},
              "test_episodes": 3, "smooth": 5},
    "small": {"world_model": {"episodes": 200, "vae": {"epochs": 20, "patience": 4},
                              "lstm": {"epochs": 15, "patience": 4}},
              "agent": {"steps": 30_000, "learning_starts": 1_000, "train_freq": 4},
              "test_episodes": 50, "smooth": 50},
    "full": {"world_model": {"episodes": 1_000, "vae": {"epochs": 100, "patience": 10},
                             "lstm": {"epochs": 100, "patience": 10}},
             "agent": {"steps": 2_000_000, "learning_starts": 10_000, "train_freq": 1},
             "test_episodes": 500, "smooth": 500},  # §5.3.2: 500 test episodes
}
_CH5_SEEDS = {"smoke": 1, "small": 2, "full": 3}
for _id in ("sec_5_3", "fig_5_5", "figs_5_6_5_7"):
    PRESETS[_id] = {b: Preset(_CH5_SEEDS[b], _CH5[b]) for b in BUDGETS}

# ----- chapter 6: sequence-model benchmarks (Tables 6.2, 6.7, 6.8) --------------------------
#: Table 6.2's settings (the thesis' full scale): hidden 128, batch 128, Adam 1e-3 for all.
_THESIS_EPOCHS = {"mnist": 213, "fashion_mnist": 213, "imdb": 100, "adding": 35, "ptb": 30}
_COMMON = {"hidden": 128, "batch_size": 128, "lr": 1e-3, "patience": None}


def _tasks(**per_task: dict) -> dict[str, dict]:
    return {task: {**_COMMON, **settings} for task, settings in per_task.items()}


_CH6 = {
    # Every task in seconds, to show the pipeline runs. Not comparable.
    "smoke": _tasks(
        mnist={"n_train": 640, "n_val": 256, "n_test": 256, "epochs": 1},
        fashion_mnist={"n_train": 640, "n_val": 256, "n_test": 256, "epochs": 1},
        imdb={"n_train": 256, "n_val": 128, "n_test": 128, "epochs": 1, "max_len": 32,
              "vocab": 300},
        adding={"n_train": 256, "n_val": 128, "n_test": 128, "epochs": 1, "T": 20},
        ptb={"n_train": 64, "n_val": 16, "n_test": 16, "epochs": 1, "bptt": 16,
             "vocab": 200},
    ),
    # A laptop (2 CPU cores) in tens of minutes: the real MNIST sets, shorter training.
    "small": _tasks(
        mnist={"n_train": None, "n_val": None, "n_test": None, "epochs": 4},
        fashion_mnist={"n_train": None, "n_val": None, "n_test": None, "epochs": 4},
        imdb={"n_train": 5000, "n_val": 1000, "n_test": 2000, "epochs": 3, "max_len": 100,
              "vocab": 2000},
        adding={"n_train": 10_000, "n_val": 2000, "n_test": 2000, "epochs": 6, "T": 50},
        ptb={"n_train": 3000, "n_val": 300, "n_test": 300, "epochs": 3, "bptt": 35,
             "vocab": 2000},
    ),
    # The thesis: Table 6.2's epochs, §6.4's split sizes (None = the whole split).
    "full": _tasks(
        mnist={"n_train": None, "n_val": None, "n_test": None,
               "epochs": _THESIS_EPOCHS["mnist"]},
        fashion_mnist={"n_train": None, "n_val": None, "n_test": None,
                       "epochs": _THESIS_EPOCHS["fashion_mnist"]},
        imdb={"n_train": 25_000, "n_val": 10_000, "n_test": 15_000,
              "epochs": _THESIS_EPOCHS["imdb"], "max_len": 200, "vocab": 20_000},
        adding={"n_train": 100_000, "n_val": 50_000, "n_test": 50_000,
                "epochs": _THESIS_EPOCHS["adding"], "T": 1000},
        ptb={"n_train": None, "n_val": None, "n_test": None, "epochs": _THESIS_EPOCHS["ptb"],
             "bptt": 35, "vocab": 10_000},
    ),
}
_CH6_SEEDS = {"smoke": 1, "small": 3, "full": 5}  # Table 6.8: "five runs"

PRESETS["table_6_1"] = TABULATION
PRESETS["table_6_2"] = TABULATION
PRESETS["table_6_8"] = {b: Preset(_CH6_SEEDS[b], {"tasks": _CH6[b]}) for b in BUDGETS}
PRESETS["table_6_7"] = {
    b: Preset(_CH6_SEEDS[b] if b != "full" else 3,  # §6.3: mean of three seeds
              {"tasks": {t: _CH6[b][t] for t in ("mnist", "fashion_mnist")},
               "lstm_hidden": 160,  # ≈ CGLSTM's parameter count at hidden 128 (§6.4.4)
               "bench_seconds": 0.2 if b == "smoke" else 1.0})
    for b in BUDGETS
}


# ----- chapter 6: FallingBall next-state prediction (Fig 6.2-6.9, Tables 6.3-6.6) ---------
#: Dataset sizes (thesis_lib.data.falling_ball.FallingBallSpec) and training settings. One
#: spec and one training setting per budget, shared by the FallingBall notebooks, so a
#: model trained for Table 6.4 is reused (from the checkpoint folder) by Figs 6.3-6.9.
_FB_DATA = {
    "smoke": {"episodes": 40, "subset": 300, "test_episodes": 20},
    "small": {"episodes": 200, "subset": 2_000, "test_episodes": 200},
    "full": {"episodes": 20_000, "subset": 14_700, "test_episodes": 1_000},  # §6.3
}
_FB_TRAIN = {
    "smoke": {"epochs": 2, "patience": None, "batch_size": 128, "lr": 1e-3},
    "small": {"epochs": 20, "patience": 5, "batch_size": 128, "lr": 1e-3},
    "full": {"epochs": 100, "patience": 10, "batch_size": 128, "lr": 1e-3},
}
_FB_SEEDS = {"smoke": 1, "small": 3, "full": 3}  # §6.3: three seeds, mean reported
for _id in ("fig_6_2", "table_6_3", "tables_6_4_6_5", "figs_6_3_6_8", "fig_6_9"):
    PRESETS[_id] = {b: Preset(1 if _id in ("fig_6_2", "table_6_3") else _FB_SEEDS[b],
                              {"data": _FB_DATA[b], "train": _FB_TRAIN[b],
                               "bench_seconds": 0.1 if b == "smoke" else 0.5})
                    for b in BUDGETS}
PRESETS["figs_6_3_6_8"] = {b: Preset(1, p.settings) for b, p in PRESETS["fig_6_9"].items()}
#: Table 6.6: the long run without early stopping, on the full dataset (50 k episodes at
#: the thesis' scale; the smaller budgets reuse the shared dataset).
PRESETS["table_6_6"] = {
    b: Preset(1, {"data": {**_FB_DATA[b], "episodes": 50_000} if b == "full" else _FB_DATA[b],
                  "train": {**_FB_TRAIN[b], "patience": None,
                            "epochs": {"smoke": 3, "small": 30, "full": 300}[b]}})
    for b in BUDGETS
}

# ----- chapter 6: SocNavGym next-state prediction (Table 6.9, Fig 6.14) -------------------
#: Random-policy episodes of the four-human world (thesis_lib.data.socnav_rollouts), the
#: training settings of thesis_lib.experiments.ch6_socnav_prediction (hidden 128, Adam 1e-3, early
#: stopping: §6.4.8), seconds per timing round, and how many test windows the Fig 6.14
#: overlap score averages over.
_SN_COMMON = {"hidden": 128, "layers": 1, "context": 8, "batch_size": 128, "lr": 1e-3}
PRESETS["table_6_9"] = {
    "smoke": Preset(1, {"episodes": 20, "train": {**_SN_COMMON, "epochs": 1, "patience": None},
                        "bench_seconds": 0.05, "iou_windows": 32}),
    "small": Preset(3, {"episodes": 250, "train": {**_SN_COMMON, "epochs": 30, "patience": 5},
                        "bench_seconds": 0.5, "iou_windows": 256}),
    "full": Preset(3, {"episodes": 1_000,  # §2.6's dataset: 1,000 episodes
                       "train": {**_SN_COMMON, "epochs": 100, "patience": 10},
                       "bench_seconds": 1.0, "iou_windows": 1_024}),
}


# ----- chapter 7: window-slide study (Figs 7.5 / 7.6) -------------------------------------
#: Transitions of LunarLander-v3 (continuous) from a behaviour policy ("random" or SB3 SAC
#: trained for ``sac_steps`` with the rl-zoo hyper-parameters below), split by episode;
#: then one causal-CGLSTM predictor per window, same updates and batches for all
#: (thesis_lib.experiments.ch7_window_study). ``patience``: early stopping in validation rounds.
_SAC_ZOO = {"learning_rate": 7.3e-4, "batch_size": 256, "tau": 0.01, "learning_starts": 1_000}
_WS_COMMON = {"windows": (16, 32, 64), "hidden": 64, "learning_rate": 1e-3}
PRESETS["figs_7_5_7_6"] = {
    "smoke": Preset(1, {**_WS_COMMON, "behaviour": "random", "sac_steps": 0, "sac": {},
                        "train_episodes": 20, "val_episodes": 5, "updates": 150,
                        "batch_size": 32, "eval_every": 25, "val_windows": 256,
                        "patience": None}),
    "small": Preset(2, {**_WS_COMMON, "behaviour": "sac", "sac_steps": 5_000, "sac": _SAC_ZOO,
                        "train_episodes": 40, "val_episodes": 10, "updates": 1_500,
                        "batch_size": 64, "eval_every": 50, "val_windows": 512,
                        "patience": 10}),
    "full": Preset(3, {**_WS_COMMON, "behaviour": "sac", "sac_steps": 200_000,
                       "sac": {**_SAC_ZOO, "learning_starts": 10_000},
                       "train_episodes": 400, "val_episodes": 100, "updates": 20_000,
                       "batch_size": 64, "eval_every": 100, "val_windows": 2_048,
                       "patience": 20}),
}

# ----- chapter 7: adaptive vs fixed horizon (Figs 7.7 / 7.8) ------------------------------
#: SAC + CGLSTM on LunarLander-v3 (continuous), one run per horizon rule (set A, set B,
#: fixed 8), same seeds and steps (thesis_lib.agents.adaptive_sac). ``predictor``,
#: ``trainer``, ``wrapper`` and ``sac`` are keyword arguments of SequencePredictor,
#: PredictorTrainer, PredictiveHorizonWrapper and SB3's SAC. ``full``: the thesis' 500k
#: steps, batch 64 and hidden 256 (§7.4); rl-zoo values for the rest.
_AH_WRAPPER = {"n_candidates": 4, "noise_std": 0.1}
PRESETS["figs_7_7_7_8"] = {
    "smoke": Preset(1, {"steps": 300, "fixed_horizon": 8, "smooth": 2,
                        "predictor": {"window": 8, "hidden": 8},
                        "trainer": {"train_every": 20, "gradient_steps": 2, "batch_size": 16,
                                    "learning_starts": 100},
                        "wrapper": {**_AH_WRAPPER, "min_train_steps": 2},
                        "sac": {"learning_starts": 100, "batch_size": 32,
                                "policy_kwargs": {"net_arch": [32, 32]}}}),
    "small": Preset(1, {"steps": 5_000, "fixed_horizon": 8, "smooth": 5,
                        "predictor": {"window": 32, "hidden": 32},
                        "trainer": {"train_every": 10, "gradient_steps": 5, "batch_size": 64,
                                    "learning_starts": 500},
                        "wrapper": {**_AH_WRAPPER, "min_train_steps": 20},
                        "sac": {**_SAC_ZOO, "learning_starts": 500,
                                "policy_kwargs": {"net_arch": [64, 64]}}}),
    "full": Preset(1, {"steps": 500_000, "fixed_horizon": 8, "smooth": 20,
                       "predictor": {"window": 32, "hidden": 256},
                       "trainer": {"train_every": 10, "gradient_steps": 10, "batch_size": 64,
                                   "learning_starts": 10_000},
                       "wrapper": {**_AH_WRAPPER, "min_train_steps": 100},
                       "sac": {**_SAC_ZOO, "batch_size": 64, "learning_starts": 10_000,
                               "policy_kwargs": {"net_arch": [256, 256]}}}),
}


# ----- chapter 7: the comparison (Tables 7.3–7.6, Figs 7.11 / 7.12) ----------------------
#: Every model for ``steps`` env steps per seed (thesis_lib.experiments.ch7_comparison):
#: ``sb3[ALGO]`` are SB3 keyword arguments (``action_noise_std``: Gaussian exploration
#: noise for TD3 and DDPG, which SB3 leaves at none); the hybrids take ``predictor`` / ``trainer`` /
#: ``wrapper`` / ``sac`` as in Figs 7.7/7.8, and SAC has the same settings alone and in the
#: hybrids. ``dreamer``: the DreamerConfig preset (and ``overrides``) of both DreamerV3
#: variants. ``test_episodes`` per seed. ``full``: the thesis' 500k (LunarLander) and 5M
#: (LiteSocNavGym) steps, batch 64 and hidden 256 for all models (§7.5), one seed.
def _comparison(budget: str, steps: int) -> Preset:
    net = {"smoke": [32, 32], "small": [64, 64], "full": [256, 256]}[budget]
    start = {"smoke": 100, "small": 1_000, "full": 10_000}[budget]
    batch = {"smoke": 32, "small": 256, "full": 64}[budget]
    off = {"batch_size": batch, "learning_starts": start, "policy_kwargs": {"net_arch": net}}
    sac = {**_SAC_ZOO, **off}
    ppo = {"n_steps": {"smoke": 128, "small": 1_024, "full": 1_024}[budget],
           "batch_size": min(batch, 64), "n_epochs": {"smoke": 2, "small": 4, "full": 4}[budget],
           "gamma": 0.999, "gae_lambda": 0.98, "ent_coef": 0.01,
           "policy_kwargs": {"net_arch": net}}
    hybrid = PRESETS["figs_7_7_7_8"][budget].settings
    return Preset({"smoke": 1, "small": 3, "full": 1}[budget], {
        "steps": steps, "fixed_horizon": 8, "test_episodes": {"smoke": 2, "small": 10,
                                                              "full": 500}[budget],
        "smooth": {"smoke": 2, "small": 5, "full": 20}[budget],
        "sb3": {"SAC": sac, "PPO": ppo,
                "TD3": {**off, "learning_rate": 1e-3, "action_noise_std": 0.1},
                "DDPG": {**off, "learning_rate": 1e-3, "action_noise_std": 0.1}},
        "predictor": hybrid["predictor"], "trainer": hybrid["trainer"],
        "wrapper": hybrid["wrapper"], "sac": sac,
        "dreamer": {"preset": {"smoke": "tiny", "small": "small", "full": "full"}[budget]}})


PRESETS["tables_7_3_7_4"] = {b: _comparison(b, {"smoke": 300, "small": 15_000,
                                                 "full": 500_000}[b]) for b in BUDGETS}
PRESETS["tables_7_5_7_6"] = {b: _comparison(b, {"smoke": 300, "small": 15_000,
                                                 "full": 5_000_000}[b]) for b in BUDGETS}

# ----- chapter 7: DreamerV3's RSSM cell, GRU vs CGLSTM (§7.3.4) --------------------------
#: Both cells trained on ``env_id`` for ``steps`` env steps with the DreamerConfig preset
#: ``config`` (thesis_lib.agents.dreamer); greedy tests; open-loop imagination of
#: ``imagine`` steps after ``context`` observed ones, on ``quality_episodes`` test
#: trajectories per agent.
PRESETS["sec_7_3_4"] = {
    "smoke": Preset(1, {"env_id": "CartPole-v1", "steps": 300, "config": "tiny",
                        "test_episodes": 2, "smooth": 3, "quality_episodes": 3,
                        "context": 3, "imagine": 4}),
    "small": Preset(1, {"env_id": "CartPole-v1", "steps": 8_000, "config": "small",
                        "test_episodes": 10, "smooth": 10, "quality_episodes": 10,
                        "context": 15, "imagine": 30}),
    "full": Preset(3, {"env_id": "CartPole-v1", "steps": 100_000, "config": "full",
                       "test_episodes": 100, "smooth": 20, "quality_episodes": 50,
                       "context": 25, "imagine": 50}),
}

def preset(experiment: str, budget: str) -> Preset:
    """The preset of ``experiment`` at ``budget``; a clear error names what exists."""
    if experiment not in PRESETS:
        raise KeyError(
            f"no budget presets for experiment {experiment!r}; known: {', '.join(PRESETS)}"
        )
    per_budget = PRESETS[experiment]
    if budget not in per_budget:
        raise KeyError(
            f"experiment {experiment!r} has no {budget!r} budget; it has {', '.join(per_budget)}"
        )
    return per_budget[budget]


def default_seeds(experiment: str, budget: str) -> list[int]:
    """Seeds ``0 .. n-1`` where ``n`` is the preset's seed count."""
    return list(range(preset(experiment, budget).seeds))
