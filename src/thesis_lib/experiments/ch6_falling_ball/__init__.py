"""Next-state prediction on FallingBall (thesis §6.3–6.4.2): train, roll out, score.

A predictor reads a window of observations ``[x, y, vy]`` and outputs the next one (its
output at the last step). Two ways to ask for the state ``k`` steps ahead, both reported:

- ``autoregressive``: the one-step model, fed its own predictions ``k`` times (the context
  slides, so it always sees ``context`` = 16 steps, as in training). This is the mode of
  the thesis-comparison column: it is what "predicting 10 steps ahead" means for a model
  trained on next states.
- ``direct``: a model trained for that ``k`` — input the first ``17 - k`` observations of
  a training window, target its last — so errors do not compound, but the context shrinks.

Errors are over all three observation components (``x`` is constant), on windows of
held-out test episodes.

Every model a notebook trains is a declared training run (:func:`declare`,
:mod:`thesis_lib.foundation.training_runs`): its steps are its epoch cap, its path in the
run store is keyed by what it trains with (model, set, ``k``, seed, start, the data's key,
the training settings), so Tables 6.4/6.5, Figs 6.3-6.9 and Table 6.6 share the models
they have in common. The batch runner trains the runs of each artefact (:func:`runs_of`)
first, each a task of its own (:func:`train_run` rebuilds the data from the dataset
cache); the notebooks then call :func:`train` with the store, which finds them finished.

    runs = runs_of("tables_6_4_6_5")(params, SEEDED["small"], [0, 1, 2], store)
    fit = train("cglstm", "balanced", 0, data, SEEDED["small"].train, store=store)
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch
from torch import Tensor, nn

from thesis_lib.data.falling_ball import FallingBallData, FallingBallSpec, load
from thesis_lib.foundation.cache import CachedRun
from thesis_lib.foundation.progress import epoch_beats
from thesis_lib.foundation.settings import ExperimentSettings, per_budget
from thesis_lib.foundation.training_runs import TrainingRun, checkpoint_in
from thesis_lib.models import CGLSTM, PerStep, check_init, count_parameters, table_6_3
from thesis_lib.training import FitSettings, History, fit_regression, train_once

KS = (1, 3, 5, 10)
MODES = ("autoregressive", "direct")
#: The four models of Tables 6.3–6.6, and the causal CGLSTM cell as an extra row.
MODELS = ("lstm", "gru", "transformer", "cglstm", "cglstm_cell")
DISPLAY = {"lstm": "Vanilla LSTM", "gru": "GRU", "transformer": "Transformer Model",
           "cglstm": "CGLSTM", "cglstm_cell": "CGLSTM (causal cell)"}


def predictor(name: str, init: str = "author") -> nn.Module:
    """The Table 6.3 configuration of ``name`` (hidden 64, 3 layers; CGLSTM = the
    ``fallingball`` variant), its weights started as ``init`` says (``"author"``: as the
    author's code; ``"workbook"``: the workbook's earlier start; see
    :func:`~thesis_lib.models.table_6_3`). ``cglstm_cell`` is one causal CGLSTM cell of
    hidden 64, the workbook's own row: PyTorch's start whatever ``init``."""
    if name == "cglstm_cell":
        check_init(init)
        return PerStep(CGLSTM(3, 64), 3)
    if name not in MODELS:
        raise ValueError(f"unknown FallingBall model {name!r}; valid: {', '.join(MODELS)}")
    return table_6_3(name, init=init)


class NextState(nn.Module):
    """A per-step sequence model read at its last step: window ``[B, T, 3]`` → ``[B, 3]``."""

    def __init__(self, body: nn.Module):
        super().__init__()
        self.body = body

    def forward(self, x: Tensor) -> Tensor:
        return self.body(x)[0][:, -1]


@dataclass(frozen=True, kw_only=True)
class FallingBallRun(ExperimentSettings):
    """A FallingBall study: the datasets and the predictors' training. The notebooks of one
    budget share one dataset and one training, so a model trained for Table 6.4 is read
    back by Figs 6.3-6.9."""

    data: FallingBallSpec
    """the full, balanced and unbalanced sets and the test episodes"""
    train: FitSettings
    """every predictor's training"""


@dataclass(frozen=True, kw_only=True)
class FallingBallSettings(FallingBallRun):
    """A FallingBall study that also times the predictors."""

    bench_seconds: float
    """seconds per timing measurement of one prediction"""


def scaled_data(episodes: int, test_episodes: int) -> FallingBallSpec:
    """§6.3's datasets at ``episodes`` episodes: the subsets keep the thesis' ratio of
    14,700 to 20,000 episodes."""
    thesis = FallingBallSpec()
    return FallingBallSpec(episodes=episodes, test_episodes=test_episodes,
                           subset=round(episodes * thesis.subset / thesis.episodes))


#: Tables 6.4/6.5 and Fig 6.9: every model on every set, over seeds (§6.3: three seeds, mean
#: reported). Below ``full`` the datasets keep §6.3's ratio of subset to full episodes.
SEEDED = per_budget(
    smoke=FallingBallSettings(seeds=1, data=scaled_data(20, test_episodes=20),
                              train=FitSettings(epochs=2), bench_seconds=0.1),
    small=FallingBallSettings(seeds=3, data=scaled_data(200, test_episodes=200),
                              train=FitSettings(epochs=20, patience=5), bench_seconds=0.5),
    full=FallingBallSettings(seeds=3, data=FallingBallSpec(),  # §6.3
                             train=FitSettings(epochs=100, patience=10), bench_seconds=0.5),
)
#: Fig 6.2, Table 6.3 and Figs 6.3-6.8: one seed shows the data, the timing, the pictures;
#: otherwise :data:`SEEDED`'s dataset and training (its models, read back).
ONE_SEED = per_budget(
    smoke=SEEDED["smoke"].replace(seeds=1),
    small=SEEDED["small"].replace(seeds=1),
    full=SEEDED["full"].replace(seeds=1),
)
#: Table 6.6: the long run without early stopping (``patience`` None), on the full dataset
#: (50,000 episodes at the thesis' scale; the smaller budgets reuse :data:`SEEDED`'s).
LONG_RUN = per_budget(
    smoke=FallingBallRun(seeds=1, data=SEEDED["smoke"].data, train=FitSettings(epochs=3)),
    small=FallingBallRun(seeds=1, data=SEEDED["small"].data, train=FitSettings(epochs=30)),
    full=FallingBallRun(seeds=1, data=FallingBallSpec(episodes=50_000),
                        train=FitSettings(epochs=300)),
)


@dataclass
class Trained:
    model: NextState
    history: History
    params: int
    key: str


def _identity(name: str, dataset: str, seed: int, k: int, init: str,
              spec: FallingBallSpec, s: FitSettings) -> dict[str, Any]:
    """What a model trains with: its run's key and its path in the store."""
    return {"model": name, "dataset": dataset, "seed": seed, "k": k, "init": init,
            "data": spec.key(), "settings": s}


def family(name: str, dataset: str, k: int, spec: FallingBallSpec, s: FitSettings) -> str:
    """What an epoch's cost depends on: the model, the training set and its size (episodes
    or windows; the balanced set's rule), the context read (``window - k`` steps) and the
    batch: e.g. ``fallingball-gru@balanced-bounce:147episodes:ctx16:batch128``."""
    size = f"{spec.episodes}episodes" if dataset == "full" else f"{spec.subset}{spec.subset_unit}"
    rule = f"-{spec.balance_by}" if dataset == "balanced" else ""
    return (f"fallingball-{name}@{dataset}{rule}:{size}:ctx{spec.window - k}"
            f":batch{s.batch_size}")


def declare(name: str, dataset: str, seed: int, spec: FallingBallSpec,
            settings: FitSettings | Mapping[str, Any], store: str | Path, *, k: int = 1,
            init: str = "author") -> TrainingRun:
    """The training run of ``name`` on ``dataset`` of ``spec``'s data, ``k`` steps past its
    context: its path in ``store`` is keyed by what it trains with (:func:`_identity`), its
    steps are its epoch cap."""
    s = FitSettings.of(settings)
    what = _identity(name, dataset, seed, k, init, spec, s)
    run_name = f"fallingball-{name}-{dataset}-k{k}-s{seed}"
    ckpt = checkpoint_in(store, run_name, what, ".pt")
    return TrainingRun(run_name, ckpt, train_run,
                       {"name": name, "dataset": dataset, "seed": seed, "data": spec,
                        "settings": s, "k": k, "init": init, "checkpoint": ckpt},
                       steps=s.epochs, family=family(name, dataset, k, spec, s), unit="epochs")


def train_run(name: str, dataset: str, seed: int, data: FallingBallSpec, settings: FitSettings,
              *, k: int, init: str, checkpoint: Path, device: str = "cpu") -> Trained:
    """A declared run as a worker trains it: the data rebuilt from the dataset cache
    (:func:`thesis_lib.data.falling_ball.load`), the model trained (or loaded) at
    ``checkpoint``."""
    return _train(name, dataset, seed, load(data), FitSettings.of(settings), k=k, init=init,
                  device=device, checkpoint=Path(checkpoint), progress=None)


def train(name: str, dataset: str, seed: int, data: FallingBallData,
          settings: FitSettings | Mapping[str, Any], *, k: int = 1, init: str = "author",
          device: str = "cpu", store: Path | None = None, progress=None) -> Trained:
    """Train ``name`` on ``dataset`` windows to predict ``k`` steps past its context, its
    weights started as ``init`` says (see :func:`predictor`).

    ``settings``: a :class:`~thesis_lib.training.FitSettings` (or a mapping of some of its
    fields). With ``store`` the model is the declared run's (:func:`declare`): loaded when
    finished, else trained there (keyed by the settings, the dataset, ``init`` and this
    module's sources), a killed run resuming from its last epoch."""
    s = FitSettings.of(settings)
    ckpt = None if store is None else declare(name, dataset, seed, data.spec, s, store, k=k,
                                              init=init).checkpoint
    return _train(name, dataset, seed, data, s, k=k, init=init, device=device,
                  checkpoint=ckpt, progress=progress)


def _train(name: str, dataset: str, seed: int, data: FallingBallData, s: FitSettings, *,
           k: int, init: str, device: str, checkpoint: Path | None, progress) -> Trained:
    what = _identity(name, dataset, seed, k, init, data.spec, s)
    stem = checkpoint.with_suffix("") if checkpoint is not None else Path(name)
    run = CachedRun(stem, what, [__name__])
    torch.manual_seed(seed)
    model = NextState(predictor(name, init=init))
    beats = epoch_beats(s.epochs, progress)
    hist = train_once(run if checkpoint is not None else None, model,
                      lambda ckpt: _fit(model, dataset, seed, data, s=s, k=k, device=device,
                                        checkpoint=ckpt, progress=beats))
    return Trained(model.to(device), hist, count_parameters(model), run.key)


def _fit(model: NextState, dataset: str, seed: int, data: FallingBallData, *, s: FitSettings,
         k: int, device: str, checkpoint: Path | None, progress) -> History:
    w = torch.from_numpy(data.dataset(dataset))
    x, y = w[:, : w.shape[1] - k], w[:, -1]
    n_val = max(1, int(round(s["val_fraction"] * len(w))))  # windows are already shuffled
    xv, yv, xt, yt = x[:n_val], y[:n_val], x[n_val:], y[n_val:]
    return fit_regression(model, xt, yt, xv=xv, yv=yv, settings=s, seed=seed,
                          checkpoint=checkpoint, device=device, progress=progress)


def test_windows(data: FallingBallData, context: int = 16, horizon: int = max(KS)
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Non-overlapping windows of ``context + horizon`` observations from the test
    episodes, and whether a bounce happens within each one's future part."""
    n = context + horizon
    per = data.test_obs.shape[1] // n
    w = data.test_obs[:, :per * n].reshape(-1, n, 3)
    b = data.test_bounced[:, :per * n].reshape(-1, n)[:, context:].any(axis=1)
    return w, b


@torch.no_grad()
def rollout(model: nn.Module, context: Tensor, k: int) -> Tensor:
    """``k`` autoregressive predictions ``[B, k, 3]`` from ``context`` ``[B, T, 3]``; the
    window slides so the model always sees ``T`` steps."""
    model.eval()
    seq, out = context, []
    for _ in range(k):
        nxt = model(seq)
        out.append(nxt)
        seq = torch.cat([seq[:, 1:], nxt[:, None]], dim=1)
    return torch.stack(out, dim=1)


@torch.no_grad()
def k_step_errors(one_step: nn.Module, windows: np.ndarray, *, context: int = 16,
                  ks: Sequence[int] = KS, direct: Mapping[int, nn.Module] | None = None,
                  window: int = 17, device: str = "cpu") -> list[dict[str, Any]]:
    """MAE and MSE at every ``k``: autoregressive from ``one_step``, and direct from
    ``direct[k]`` (trained on the first ``window - k`` observations of training windows)
    where given."""
    w = torch.from_numpy(windows).to(device)
    ctx = w[:, :context]
    preds = rollout(one_step, ctx, max(ks))
    rows = []
    for k in ks:
        target = w[:, context + k - 1]
        err = preds[:, k - 1] - target
        rows.append({"mode": "autoregressive", "k": k, "mae": float(err.abs().mean()),
                     "mse": float((err ** 2).mean())})
        if direct is not None and k in direct:
            m = direct[k].eval()
            err = m(w[:, context - (window - k):context]) - target
            rows.append({"mode": "direct", "k": k, "mae": float(err.abs().mean()),
                         "mse": float((err ** 2).mean())})
    return rows


def prediction_seconds(models: Mapping[str, nn.Module], context: int = 16,
                       min_run_time: float = 0.5, threads: int = 1) -> dict[str, float]:
    """Median seconds per prediction call (one window of ``context`` steps), all models
    timed in the same process, interleaved twice, fastest kept."""
    from torch.utils import benchmark

    x = torch.zeros(1, context, 3)
    best = dict.fromkeys(models, float("inf"))
    for _ in range(2):
        for name, m in models.items():
            m.eval()
            with torch.inference_mode():
                t = benchmark.Timer("m(x)", globals={"m": m, "x": x}, num_threads=threads)
                best[name] = min(best[name], t.blocked_autorange(min_run_time=min_run_time).median)
    return best


def balance_reduction(results: pd.DataFrame, metric: str = "test_mae_k1") -> pd.Series:
    """Per seed: how much lower (in %) the mean over models of ``metric`` is after training
    on the balanced set than on the unbalanced one, from rows with ``dataset``, ``model``,
    ``seed`` and ``metric`` (positive: balancing helped)."""
    per = results.pivot_table(index="seed", columns="dataset", values=metric, aggfunc="mean")
    missing = {"balanced", "unbalanced"} - set(per.columns)
    if missing:
        raise KeyError(f"results lack the {sorted(missing)} dataset(s); train on both")
    return 100 * (1 - per["balanced"] / per["unbalanced"])


# ----- what each artefact trains -------------------------------------------------------------
def _data(params: Mapping[str, Any], preset: FallingBallRun) -> FallingBallSpec:
    """The notebook's data: the budget's, balanced as its ``balance_by`` says."""
    return preset.data.replace(balance_by=params.get("balance_by", preset.data.balance_by))


def _models(params: Mapping[str, Any]) -> list[str]:
    return list(params.get("models") or MODELS)


def _tables_6_4_6_5(params, preset, seeds, store):  # every model, seed and k on one set
    return [declare(name, params["dataset"], seed, _data(params, preset), preset.train, store,
                    k=k) for name in _models(params) for seed in seeds for k in KS]


def _per_set(params, preset, seeds, store):  # Fig 6.9: one-step models on every set
    return [declare(name, ds, seed, _data(params, preset), preset.train, store)
            for ds in params["datasets"] for name in _models(params) for seed in seeds]


def _first_seed(params, preset, seeds, store):  # Figs 6.3-6.8: one model per panel
    return _per_set(params, preset, list(seeds)[:1], store)


def _long_run(params, preset, seeds, store):  # Table 6.6: the full set, no early stop
    return [declare(name, "full", seed, _data(params, preset), preset.train, store)
            for name in _models(params) for seed in seeds]


_DECLARED: dict[str, Callable[..., list[TrainingRun]]] = {
    "tables_6_4_6_5": _tables_6_4_6_5, "fig_6_9": _per_set, "figs_6_3_6_8": _first_seed,
    "table_6_6": _long_run}


def runs_of(artefact: str) -> Callable[..., list[TrainingRun]]:
    """The declaration of ``artefact`` (``Artefact.runs``): ``(params, preset, seeds, store)
    -> list[TrainingRun]``, exactly the models its notebook trains with those parameters."""
    return _DECLARED[artefact]
