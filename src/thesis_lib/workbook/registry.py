"""The registry: every thesis artefact the workbook regenerates, and the notebook behind it.

This one file is the index the batch runner, the tests and the report are built from.
Adding a notebook = write it (copy the skeleton of an existing one), put its code and its
settings (a dataclass and its values per budget) in an experiment module, and add an
:class:`Artefact` here that names them. The test suite then
executes it at the smoke budget and checks its ``parameters`` cell against ``params``.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from pathlib import Path

from thesis_lib.foundation.params import BUDGETS, Param, ParameterError, validate
from thesis_lib.foundation.paths import NOTEBOOKS_DIR, REPO_ROOT, not_a_checkout
from thesis_lib.foundation.training_runs import TrainingRun


@dataclass(frozen=True)
class Artefact:
    """One table or figure of the thesis, made by one notebook."""

    id: str  # e.g. "table_7_1"; also the output folder's name
    notebook: str  # file name under notebooks/
    title: str
    section: str  # where the thesis discusses it, e.g. "§7.3.2"
    budgets: tuple[str, ...] = BUDGETS
    params: tuple[Param, ...] = ()  # the notebook's own parameters, beside the core ones
    data: tuple[str, ...] = ()  # input files (repo-relative) that the cache key covers
    #: Where its per-budget settings are: ``module:NAME`` under ``thesis_lib``.
    settings: str = "workbook.budgets:TABULATION"
    #: Fetched datasets it reads (thesis_lib.data names). Restricted to the notebook's own
    #: ``tasks`` or ``datasets`` parameter when it has one.
    datasets: tuple[str, ...] = ()
    #: It reads the other artefacts' published results (their ``claims.json``): the runner
    #: runs it after them, in the same batch, and never takes it from the cache.
    reads_results: bool = False
    #: Its declared training runs: ``module:NAME`` under ``thesis_lib``, a function
    #: ``(params, preset, seeds, store) -> list[TrainingRun]``
    #: (:mod:`thesis_lib.foundation.training_runs`).
    #: The runner trains them before the notebook runs.
    runs: str = ""
    #: Whether it has settings of its own at ``medium``. Otherwise ``medium`` runs its
    #: ``small`` settings (the same training runs and tables): a study whose question a
    #: bigger run than ``small`` would not change. A test holds this to the settings table.
    own_medium: bool = False

    @property
    def path(self):
        return NOTEBOOKS_DIR / self.notebook

    @property
    def experiment(self) -> str:
        """The experiment module behind the notebook (``chN_*``), or "" for a tabulation."""
        module = self.settings.partition(":")[0]
        return module.removeprefix("experiments.") if module.startswith("experiments.") else ""

    def training_runs(self, params: dict, store: Path) -> list[TrainingRun]:
        """The runs this notebook trains with validated ``params``, in ``store``."""
        if not self.runs:
            return []
        declare = _resolve(self.runs)
        settings = _resolve(self.settings)[params["budget"]]
        seeds = params["seeds"] if params.get("seeds") is not None else range(settings.seeds)
        return declare(params, settings, list(seeds), Path(store))

    def validate(self, values: dict) -> dict:
        """Validate parameters for this artefact (see
        :func:`thesis_lib.foundation.params.validate`),
        check that its data files exist and that the fetched datasets it reads are in the
        cache with their pinned checksums (:func:`dataset_problem`)."""
        out = validate(values, self.params, where=f"{self.id} ({self.notebook})",
                       allowed_budgets=self.budgets)
        missing = [d for d in self.data if not (REPO_ROOT / d).exists()]
        if missing and (problem := not_a_checkout()):
            raise ParameterError(problem)
        if missing:
            raise ParameterError(
                f"{self.id} needs data files that are missing: {', '.join(missing)}. "
                "Restore them with `git checkout -- data/`."
            )
        wanted = out.get("tasks", out.get("datasets", self.datasets))
        problems = {d: dataset_problem(d) for d in self.datasets if d in wanted}
        unready = [d for d, problem in problems.items() if problem]
        if unready:
            raise ParameterError(
                f"{self.id} needs datasets that are not ready in data/cache: "
                f"{', '.join(unready)}.\n" + "".join(f"  {problems[d]}\n" for d in unready)
                + f"Fetch them with `python -m thesis_lib.data fetch {' '.join(unready)}` "
                "(or `make data`)."
            )
        return out


def _resolve(where: str):
    """``module:NAME`` under ``thesis_lib`` (or, for tests, any importable module)."""
    module, _, name = where.partition(":")
    try:
        found = importlib.import_module(f"thesis_lib.{module}")
    except ModuleNotFoundError as e:
        if not f"thesis_lib.{module}".startswith(e.name or "\0"):
            raise  # the module exists, but something it imports does not
        found = importlib.import_module(module)
    return getattr(found, name)


def dataset_problem(name: str) -> str | None:
    """Why a fetched dataset (``mnist`` or ``fashion_mnist``) cannot be used: its files are
    missing from the cache, or one no longer matches its pinned checksum (both messages name
    the files and the fix); None when it is ready. Cheap when nothing changed: a verified
    file is hashed again only when its size or mtime moved (:mod:`thesis_lib.data.verified`).
    """
    from thesis_lib.data import verified

    return verified.check(name).problem()


@dataclass(frozen=True)
class Registry:
    artefacts: tuple[Artefact, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        ids = [a.id for a in self.artefacts]
        if len(ids) != len(set(ids)):
            raise ValueError(f"duplicate artefact ids in the registry: {ids}")

    def __iter__(self):
        return iter(self.artefacts)

    def __len__(self) -> int:
        return len(self.artefacts)

    def ids(self) -> list[str]:
        return [a.id for a in self.artefacts]

    def get(self, artefact_id: str) -> Artefact:
        for a in self.artefacts:
            if a.id == artefact_id:
                return a
        raise ParameterError(
            f"unknown artefact {artefact_id!r}; registered: {', '.join(self.ids())}. "
            "List them with `python -m thesis_lib.run --list`."
        )

    def select(self, only: list[str] | None = None, budget: str | None = None) -> list[Artefact]:
        """The artefacts named in ``only`` (all when empty) that support ``budget``."""
        chosen = [self.get(i) for i in only] if only else list(self.artefacts)
        return [a for a in chosen if budget is None or budget in a.budgets]

    def batch(self, budget: str, only: list[str] | None = None) -> list[Artefact]:
        """What a batch at ``budget`` runs: the artefacts named in ``only``; without it all,
        except at ``medium``, where only those with settings of their own there
        (:attr:`Artefact.own_medium`) and the pages that read results run (the others'
        ``medium`` is their ``small``)."""
        chosen = self.select(only)
        if budget == "medium" and not only:
            chosen = [a for a in chosen if a.own_medium or a.reads_results]
        return chosen


_THESIS = "data/thesis/"
_TASKS = ("mnist", "fashion_mnist", "imdb", "ptb", "adding")
_MODELS = ("lstm", "gru", "rau", "transformer", "cglstm")
_VARIANT = Param("cglstm_variant", "str", "published",
                 "CGLSTM form for the classification tasks: 'published' (the author's layer, "
                 "Table 6.1) or 'cell' (causal). Per-step tasks always use 'cell'.",
                 choices=("published", "cell"))

_FB_MODELS = ("lstm", "gru", "transformer", "cglstm", "cglstm_cell")  # next_state.MODELS
_FB_DATASETS = ("balanced", "unbalanced", "full")
_CH7 = ("sac", "ppo", "td3", "ddpg", "dreamer_gru", "dreamer_cglstm", "sac_cglstm_fixed",
        "sac_cglstm_adaptive")
_CH7_MODELS = Param("models", "str_list", None,
                    "Chapter-7 models to train and test "
                    "(thesis_lib.experiments.ch7_comparison.MODELS); None: the budget's "
                    "(settings `models`: all but DreamerV3 at medium).",
                    choices=_CH7, optional=True)
_FB_MODELS_PARAM = Param("models", "str_list", list(_FB_MODELS[:4]),
                         "FallingBall predictors: the Table 6.3 four, and 'cglstm_cell' (the "
                         "causal cell, an extra row).", choices=_FB_MODELS)
_FB_MODELS_ALL = Param("models", "str_list", list(_FB_MODELS),
                       "FallingBall predictors: the Table 6.3 four and 'cglstm_cell' (the "
                       "causal cell, an extra row).", choices=_FB_MODELS)
_FB_DATASETS_PARAM = Param("datasets", "str_list", list(_FB_DATASETS),
                           "Training sets to compare.", choices=_FB_DATASETS)
_BALANCE = Param("balance_by", "str", "bounce",
                 "How the balanced set is balanced: 'bounce' (windows with / without a "
                 "bounce, our reading) or 'velocity_sign' (the thesis' wording).",
                 choices=("bounce", "velocity_sign"))

REGISTRY = Registry((
    Artefact(
        "headline_claims", "headline_claims.ipynb",
        "The thesis' headline claims (abstract, §1.2, chapter 8) and the verdicts that test "
        "them", "abstract, §1.2, §8",
        data=(_THESIS + "prose_headline_claims.csv", _THESIS + "prose_horizon_motivation.csv"),
        reads_results=True,
    ),
    Artefact(
        "fig_3_2", "ch3_fig_3_2_gradient_descent.ipynb",
        "Gradient descent on a one-dimensional loss (and Adam beside it)", "§3.2.2",
        params=(
            Param("learning_rates", "float_list", [0.05, 0.3, 0.9, 1.05],
                  "Plain gradient-descent step sizes to compare, e.g. [0.05, 0.3].",
                  check=lambda v: None if min(v) > 0 and len(set(v)) == len(v)
                  else "step sizes must be positive and distinct"),
            Param("adam_lr", "float", 0.3, "Adam's step size (Eq. 3.8-3.10).",
                  check=lambda v: None if v > 0 else "must be positive"),
        ),
        settings="experiments.ch3_gradient_descent:SETTINGS",
    ),
    Artefact(
        "figs_2_1_7_10", "ch2_figs_2_1_7_10_socnav_snapshots.ipynb",
        "The two social-navigation worlds, rendered, and what the robot observes",
        "§2.4, §7.4.2",
    ),
    Artefact(
        "fig_2_3", "ch2_fig_2_3_joystick_reward.ipynb",
        "The reward along a scripted drive to the goal, for each reward function", "§2.5",
        settings="workbook.budgets:SCRIPTED_DRIVES",
    ),
    Artefact(
        "sec_2_5_1", "ch2_sec_2_5_1_sac_frames.ipynb",
        "SAC with the simple reward: world-frame against robot-frame observations", "§2.5.1",
        data=(_THESIS + "prose_sac_rewards.csv",),
        settings="experiments.ch2_sac_frames:SETTINGS",
        runs="experiments.ch2_sac_frames:training_runs",
    ),
    Artefact(
        "sec_2_6", "ch2_sec_2_6_timestep_window.ipynb",
        "Timestep × window of the LSTM world model; the VAE (Fig 2.4) and a next state "
        "(Fig 2.5)", "§2.6", data=(_THESIS + "prose_timestep_window_loss.csv",),
        settings="experiments.ch2_timestep_window:SETTINGS",
    ),
    Artefact(
        "table_4_1", "ch4_table_4_1_algorithms.ipynb",
        "The RL algorithms of the thesis: model type and policy type", "§4.6",
        data=(_THESIS + "table_4_1.csv",),
    ),
    Artefact(
        "sec_5_3", "ch5_sec_5_3_trunk_comparison.ipynb",
        "Dueling DQN trunk 128-128 vs 512-128: final reward and time per episode", "§5.3",
        data=(_THESIS + "prose_world_model_rewards.csv",),
        settings="experiments.ch5_world_model_agents:SETTINGS",
        runs="experiments.ch5_world_model_agents:trunk_runs",
    ),
    Artefact(
        "fig_5_5", "ch5_fig_5_5_training_curves.ipynb",
        "Training curves of the five chapter-5 agents (Dueling DQN and world-model inputs)",
        "§5.3.1", data=(_THESIS + "prose_world_model_rewards.csv",),
        settings="experiments.ch5_world_model_agents:SETTINGS",
        runs="experiments.ch5_world_model_agents:agents_runs",
    ),
    Artefact(
        "figs_5_6_5_7", "ch5_figs_5_6_5_7_test_metrics.ipynb",
        "The nine test metrics of the agents and the scripted robots, and a Pareto check",
        "§5.3.2",
        settings="experiments.ch5_world_model_agents:SETTINGS",
        runs="experiments.ch5_world_model_agents:agents_runs",
    ),
    Artefact(
        "table_6_1", "ch6_table_6_1_parameters.ipynb",
        "Trainable parameters of the benchmark models, and which of them can see the future",
        "§6.3", data=(_THESIS + "table_6_1.csv", _THESIS + "prose_cglstm_overview.csv"),
    ),
    Artefact(
        "table_6_2", "ch6_table_6_2_hyperparameters.ipynb",
        "Training settings per benchmark task, from the full-budget presets", "§6.3",
        data=(_THESIS + "table_6_2.csv",),
    ),
    Artefact(
        "table_6_7", "ch6_table_6_7_equal_capacity.ipynb",
        "CGLSTM against an LSTM of equal capacity on row-wise MNIST and Fashion-MNIST",
        "§6.4.4", data=(_THESIS + "table_6_7.csv", _THESIS + "prose_cglstm_benchmarks.csv"),
        datasets=("mnist", "fashion_mnist"),
        params=(
            Param("datasets", "str_list", ["mnist", "fashion_mnist"],
                  "Which of the two image tasks to run.", choices=("mnist", "fashion_mnist")),
            _VARIANT,
            Param("readings", "str_list", ["cell", "feedback"],
                  "Readings of Eq. 6.8 to compare on the first dataset: 'cell' (the LSTM's "
                  "own state fed back, as the author's code) and 'feedback' (the gated state "
                  "fed back); [] skips the comparison.", choices=("cell", "feedback")),
        ),
        settings="experiments.ch6_sequence_tasks:TABLE_6_7",
    ),
    Artefact(
        "table_6_8", "ch6_table_6_8_benchmarks.ipynb",
        "Five models on five sequence tasks: score, time and t-tests against CGLSTM",
        "§6.4.3–6.4.7", data=(_THESIS + "table_6_8.csv",),
        datasets=("mnist", "fashion_mnist"),
        params=(
            Param("tasks", "str_list", list(_TASKS), "Which tasks to run.", choices=_TASKS),
            Param("models", "str_list", list(_MODELS), "Which models to compare (CGLSTM is "
                  "the reference of the t-tests).", choices=_MODELS),
            _VARIANT,
        ),
        settings="experiments.ch6_sequence_tasks:TABLE_6_8",
    ),
    Artefact(
        "fig_6_2", "ch6_fig_6_2_falling_ball_data.ipynb",
        "FallingBall trajectories from the full and the balanced datasets", "§6.3",
        params=(_BALANCE,),
        settings="experiments.ch6_falling_ball:ONE_SEED",
    ),
    Artefact(
        "table_6_3", "ch6_table_6_3_prediction_time.ipynb",
        "FallingBall predictors: time per prediction and trainable parameters", "§6.4.1",
        data=(_THESIS + "table_6_3.csv",), params=(_FB_MODELS_ALL,),
        settings="experiments.ch6_falling_ball:ONE_SEED",
    ),
    Artefact(
        "tables_6_4_6_5", "ch6_tables_6_4_6_5_k_step_errors.ipynb",
        "FallingBall k-step prediction errors (MAE, MSE at k = 1, 3, 5, 10)", "§6.4.1",
        data=(_THESIS + "table_6_4.csv", _THESIS + "table_6_5.csv"),
        params=(_FB_MODELS_ALL, _BALANCE,
                Param("dataset", "str", "balanced", "Which training set the tables use.",
                      choices=_FB_DATASETS)),
        settings="experiments.ch6_falling_ball:SEEDED",
    ),
    Artefact(
        "figs_6_3_6_8", "ch6_figs_6_3_6_8_visual_comparison.ipynb",
        "FallingBall: current, true and predicted state 10 steps ahead, per model and dataset",
        "§6.4.1", params=(_FB_MODELS_PARAM, _FB_DATASETS_PARAM, _BALANCE),
        settings="experiments.ch6_falling_ball:ONE_SEED",
    ),
    Artefact(
        "fig_6_9", "ch6_fig_6_9_training_curves.ipynb",
        "FallingBall training and validation losses per model and dataset", "§6.4.1",
        data=(_THESIS + "prose_fallingball_long_run.csv",),
        params=(_FB_MODELS_PARAM, _FB_DATASETS_PARAM, _BALANCE),
        settings="experiments.ch6_falling_ball:SEEDED",
    ),
    Artefact(
        "table_6_6", "ch6_table_6_6_long_run.ipynb",
        "FallingBall long run without early stopping: final loss and wall-clock (Table 6.6), "
        "loss curves against epoch and wall-clock (Figs 6.10-6.12)", "§6.4.2",
        data=(_THESIS + "table_6_6.csv", _THESIS + "prose_fallingball_long_run.csv"),
        params=(_FB_MODELS_PARAM, _BALANCE),
        settings="experiments.ch6_falling_ball:LONG_RUN",
    ),
    Artefact(
        "table_6_9", "ch6_table_6_9_socnav_prediction.ipynb",
        "SocNavGym next-state prediction: MAE at k = 1, 3, 5, 10 and time per prediction "
        "(Table 6.9), and the overlay of Fig 6.14", "§6.4.8–6.4.9",
        data=(_THESIS + "table_6_9.csv", _THESIS + "prose_socnavgym_prediction.csv"),
        params=(Param("models", "str_list", ["lstm", "gru", "transformer", "cglstm",
                                             "cglstm_cell"],
                      "SocNavGym predictors: the Table 6.9 four and 'cglstm_cell' (the causal "
                      "cell, an extra row).",
                      choices=("lstm", "gru", "transformer", "cglstm", "cglstm_cell")),),
        settings="experiments.ch6_socnav_prediction:SETTINGS",
    ),
    Artefact(
        "figs_7_5_7_6", "ch7_figs_7_5_7_6_window_size.ipynb",
        "CGLSTM predictor training and validation loss for window slides 16, 32 and 64 "
        "(LunarLander)", "§7.4.1",
        data=(_THESIS + "prose_horizon_preliminary.csv",),
        settings="experiments.ch7_window_study:SETTINGS",
        runs="experiments.ch7_window_study:training_runs",
    ),
    Artefact(
        "figs_7_7_7_8", "ch7_figs_7_7_7_8_adaptive_horizon.ipynb",
        "SAC + CGLSTM on LunarLander: adaptive horizon sets A vs B (Fig 7.7), adaptive B vs "
        "fixed 8 against wall time (Fig 7.8) and the horizons used", "§7.4.1",
        data=(_THESIS + "prose_horizon_preliminary.csv", _THESIS + "prose_headline_claims.csv"),
        settings="experiments.ch7_adaptive_horizon:SETTINGS",
        runs="experiments.ch7_adaptive_horizon:training_runs", own_medium=True,
    ),
    Artefact(
        "tables_7_3_7_4", "ch7_tables_7_3_7_4_lunarlander.ipynb",
        "LunarLander (continuous, noisy test): success, return, path length, Eq. 7.6 score "
        "and timings of every model (Tables 7.3/7.4), training curves (Fig 7.12)", "§7.6",
        data=(_THESIS + "table_7_3.csv", _THESIS + "table_7_4.csv",
              _THESIS + "prose_headline_claims.csv"),
        params=(_CH7_MODELS,),
        settings="experiments.ch7_comparison:LUNARLANDER",
        runs="experiments.ch7_comparison:lunarlander_runs", own_medium=True,
    ),
    Artefact(
        "tables_7_5_7_6", "ch7_tables_7_5_7_6_litesocnavgym.ipynb",
        "LiteSocNavGym: success, return, path length, Eq. 7.6 score and timings of every "
        "model (Tables 7.5/7.6), training curves (Fig 7.11)", "§7.6",
        data=(_THESIS + "table_7_5.csv", _THESIS + "table_7_6.csv",
              _THESIS + "prose_headline_claims.csv"),
        params=(_CH7_MODELS,),
        settings="experiments.ch7_comparison:LITESOCNAVGYM",
        runs="experiments.ch7_comparison:litesocnav_runs",
    ),
    Artefact(
        "sec_7_3_4", "ch7_sec_7_3_4_dreamer_cglstm.ipynb",
        "DreamerV3 with a GRU or a CGLSTM RSSM cell (Fig 7.4) on CartPole: learning curves, "
        "open-loop imagination error, test return", "§7.3.4",
        data=(_THESIS + "prose_headline_claims.csv",),
        settings="experiments.ch7_dreamer_cell:SETTINGS",
        runs="experiments.ch7_dreamer_cell:training_runs",
    ),
    Artefact(
        "table_7_1", "ch7_table_7_1_entropy_horizon.ipynb",
        "Entropy ranges mapped to prediction horizons", "§7.3.2",
        data=(_THESIS + "table_7_1.csv",),
        params=(
            Param("resolution", "float", 0.001,
                  "Grid step used to scan entropies and recover the ranges.",
                  check=lambda v: None if 0 < v <= 0.05 else "must be in (0, 0.05]"),
        ),
    ),
    Artefact(
        "table_7_2", "ch7_table_7_2_compared_models.ipynb",
        "The models compared in chapter 7", "§7.4.1",
        data=(_THESIS + "table_7_2.csv",),
    ),
    Artefact(
        "full_settings", "settings_full_budget.ipynb",
        "The full budget's settings beside those the thesis states, and why any differs",
        "§2.5.1–§7.4.3",
        data=tuple(_THESIS + f"prose_{name}.csv" for name in (
            "sac_rewards", "timestep_window_loss", "world_model_rewards", "cglstm_benchmarks",
            "fallingball_long_run", "horizon_preliminary", "rl_setup")),
    ),
    Artefact(
        "eq_7_6", "ch7_eq_7_6_weighted_score.ipynb",
        "Eq. 7.6 (weighted success/efficiency) checked on the thesis' Tables 7.3–7.6", "§7.5",
        data=(*(_THESIS + f"table_7_{i}.csv" for i in (3, 4, 5, 6)),
              _THESIS + "prose_metric_weights.csv"),
        params=(
            Param("tolerance", "float", 0.005,
                  "How far a recomputed score may be from the printed one and still match "
                  "(0.005 = the printed rounding).",
                  check=lambda v: None if v >= 0 else "must be non-negative"),
        ),
    ),
))


def _budgets_shown(a: Artefact) -> str:
    return ", ".join(b if b != "medium" or a.own_medium else "medium (= small)"
                     for b in a.budgets)


def markdown_index(registry: Registry = REGISTRY) -> str:
    """The registry as the Markdown table the README shows (kept equal by a test)."""
    rows = ["| artefact | thesis | what it shows | budgets | notebook | experiment |",
            "| --- | --- | --- | --- | --- | --- |"]
    rows += [f"| `{a.id}` | {a.section} | {a.title} | {_budgets_shown(a)} | "
             f"[{a.notebook}](notebooks/{a.notebook}) | "
             + (f"[`{a.experiment}`](src/thesis_lib/experiments/{a.experiment}.py)"
                if a.experiment else "(tabulation)") + " |" for a in registry]
    return "\n".join(rows)
