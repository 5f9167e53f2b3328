"""Next-state prediction in SocNavGym-v1 (thesis §6.4.8–6.4.9, Table 6.9, Fig 6.14).

A predictor reads ``context`` steps of ``[observation, action]`` (the 34-D robot-frame
observation of four humans, a table and a plant, and the one-hot discrete action taken
from it) and outputs the next observation. Decisions:

- **What is predicted**: the *change*. :class:`NextObs` standardises the inputs, scales
  the network's output by the spread of the one-step change and adds it to the last
  observation: zero output is the persistence forecast, and what never changes in
  training (object sizes, masks) stays fixed.
- **Models**: the FallingBall predictors of Table 6.3 at hidden 128 (§6.4.8) with
  ``layers`` layers (1 by default; the thesis gives no count). CGLSTM is the author's
  ``fallingball`` layer, read at its last step only, so its use of ``c_T`` leaks nothing;
  ``cglstm_cell`` is the causal cell.
- **k steps ahead**: autoregressive, fed its own predicted observations with the
  *recorded* actions of the test episode (the robot's choice, not a thing to predict); the
  window slides, so the model always reads ``context`` steps.
- **Errors**: MAE and MSE over the 24 components that change (heading, goal, humans,
  object positions); the constant sizes and masks are left out.
- **Caching**: every model is a declared training run (:func:`declare`): its steps are
  its epoch cap, its path in the run store is keyed by its settings and the dataset's key,
  its finished model by those and the sources this module imports (not the env's code:
  the dataset's key decides when episodes are regenerated); a killed run resumes its
  epoch. The batch runner trains Table 6.9's runs (:func:`table_6_9_runs`) first, each a
  task of its own (:func:`train_run` loads the episodes from the dataset cache); the
  notebook then calls :func:`train` with the store, which finds them finished.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import Tensor, nn

from thesis_lib.data.socnav_rollouts import Rollouts, RolloutSpec, load
from thesis_lib.envs.socnav import SOCNAV_V1, SocNavConfig
from thesis_lib.foundation.cache import CachedRun
from thesis_lib.foundation.progress import epoch_beats
from thesis_lib.foundation.settings import ExperimentSettings, per_budget
from thesis_lib.foundation.training_runs import TrainingRun, checkpoint_in
from thesis_lib.models import (
    CGLSTM,
    GRU,
    LSTM,
    CGLSTMFallingBall,
    EncoderTransformer,
    PerStep,
    author_start,
    check_init,
    count_parameters,
)
from thesis_lib.training import FitSettings, History, fit_regression, train_once

KS = (1, 3, 5, 10)
MODELS = ("lstm", "gru", "transformer", "cglstm", "cglstm_cell")
DISPLAY = {"lstm": "Vanilla LSTM", "gru": "GRU", "transformer": "Encoder Transformer",
           "cglstm": "CGLSTM", "cglstm_cell": "CGLSTM (causal cell)"}


@dataclass(frozen=True, kw_only=True)
class PredictorTraining(FitSettings):
    """A Table 6.9 predictor's size and training (§6.4.8: hidden 128, Adam 1e-3, early
    stopping)."""

    hidden: int = 128
    """hidden units of the recurrent models and the Transformer"""
    layers: int = 1
    """stacked recurrent layers"""
    context: int = 8
    """steps of observation and action a prediction reads"""
    val_fraction: float = FitSettings.val_fraction
    """share of the training episodes held out for early stopping"""
    init: str = "author"
    """how the weights start: ``"author"``, as the author's FallingBall code (Table 6.3's
    models, which §6.4.8 reuses), or ``"workbook"``, our earlier start"""


@dataclass(frozen=True, kw_only=True)
class SocNavPredictionSettings(ExperimentSettings):
    """Table 6.9 and Fig 6.14."""

    episodes: int
    """random-policy episodes of the four-human world (§2.6's dataset: 1,000)"""
    train: PredictorTraining
    """every predictor's training"""
    bench_seconds: float
    """seconds per timing round of one prediction"""
    iou_windows: int
    """test windows the Fig 6.14 overlap score averages over"""


SETTINGS = per_budget(
    smoke=SocNavPredictionSettings(seeds=1, episodes=20, train=PredictorTraining(epochs=1),
                                   bench_seconds=0.05, iou_windows=32),
    small=SocNavPredictionSettings(seeds=3, episodes=250,
                                   train=PredictorTraining(epochs=30, patience=5),
                                   bench_seconds=0.5, iou_windows=256),
    full=SocNavPredictionSettings(seeds=3, episodes=1_000,
                                  train=PredictorTraining(epochs=100, patience=10),
                                  bench_seconds=1.0, iou_windows=1_024),
)


def dynamic_components(cfg: SocNavConfig) -> np.ndarray:
    """Indices of the observation that can change within an episode: the robot's position
    (where observed), heading, goal, the human slots and (in the robot frame) the object
    positions; not sizes or masks (with ``observation="author"``: the goal and every human
    value but the radius)."""
    m, lead = cfg.max_humans, cfg.obs_lead
    if cfg.observation == "author":
        return np.asarray([0, 1] + [lead + 7 * i + j for i in range(m)
                                    for j in (0, 1, 2, 3, 5, 6)])
    idx = list(range(lead + 4 * m))
    if cfg.robot_view:
        idx += [lead + 4 * m + 4 * j + i for j in range(cfg.n_objects) for i in (0, 1)]
    return np.asarray(idx)


def predictor(name: str, input_size: int, obs_size: int, *, hidden: int = 128,
              layers: int = 1, init: str = "author") -> nn.Module:
    """``name`` as a sequence model ``[B, T, input_size] → [B, T, obs_size]``, its weights
    started as :func:`thesis_lib.models.table_6_3` starts the FallingBall models (the
    author's code for Table 6.9 is not public; §6.4.8 reuses the FallingBall models).
    ``cglstm_cell``, our extra row, starts as PyTorch's defaults either way."""
    author = check_init(init) == "author"
    if name == "cglstm":
        return CGLSTMFallingBall(input_size, hidden, obs_size, num_layers=layers, init=init)
    body = {"lstm": lambda: LSTM(input_size, hidden, num_layers=layers, xavier=True),
            "gru": lambda: GRU(input_size, hidden, num_layers=layers, xavier=author),
            "transformer": lambda: EncoderTransformer(input_size, hidden, num_layers=layers,
                                                      nhead=4, causal=True, max_len=256),
            "cglstm_cell": lambda: CGLSTM(input_size, hidden)}
    if name not in body:
        raise ValueError(f"unknown SocNavGym predictor {name!r}; valid: {', '.join(MODELS)}")
    model = PerStep(body[name](), obs_size)
    return author_start(model) if author and name != "cglstm_cell" else model


class NextObs(nn.Module):
    """Window ``[B, T, obs + action]`` → next observation ``[B, obs]``: the last
    observation plus the change the body predicts at the last step (``body=None``: no
    change, the persistence baseline).

    The body reads standardised inputs and its output is scaled by the spread of the
    one-step change (statistics of the training windows, kept as buffers; see
    :func:`scales`): components that never change in training (sizes, masks) stay fixed."""

    def __init__(self, body: nn.Module | None, obs_size: int, input_size: int | None = None):
        super().__init__()
        self.body, self.obs_size = body, obs_size
        n = input_size or obs_size
        self.register_buffer("in_mean", torch.zeros(n))
        self.register_buffer("in_std", torch.ones(n))
        self.register_buffer("delta_std", torch.ones(obs_size))

    def forward(self, x: Tensor) -> Tensor:
        last = x[:, -1, :self.obs_size]
        if self.body is None:
            return last
        z = (x - self.in_mean) / self.in_std
        return last + self.body(z)[0][:, -1] * self.delta_std


def scales(x: Tensor, y: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """Input mean and spread (1 where constant) and the spread of the change, from
    training windows ``x [m, T, obs + action]`` and their next observations ``y [m, obs]``."""
    flat = x.reshape(-1, x.shape[-1])
    std = flat.std(0)
    delta = y - x[:, -1, :y.shape[-1]]
    return flat.mean(0), torch.where(std > 1e-6, std, torch.ones_like(std)), delta.std(0)


@dataclass
class Trained:
    model: NextObs
    history: History
    params: int
    key: str


def split(data: Rollouts, val_fraction: float = PredictorTraining.val_fraction,
          min_length: int = 1
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Train, validation and test episodes: the dataset's test split, and ``val_fraction``
    of its training episodes (drawn, seeded by the dataset, among those of at least
    ``min_length`` steps) for early stopping."""
    train_eps, test_eps = data.split()
    lengths = np.bincount(data.episode, minlength=data.n_episodes)
    rng = np.random.default_rng([data.spec.seed, 3])
    order = rng.permutation(train_eps)
    order = order[lengths[order] >= min_length]
    val = order[:max(1, round(val_fraction * len(train_eps)))]
    return np.setdiff1d(train_eps, val), np.sort(val), test_eps


#: Table 6.9's world (§6.4.8): SocNavGym-v1 with four humans, a table and a plant, the
#: object slots in the workbook's layout (its notebook builds the same, a test holds them).
WORLD: dict[str, Any] = {"n_humans": (4, 4), "max_humans": 4, "n_tables": 1, "n_plants": 1,
                         "observation": "workbook"}


def rollout_spec(episodes: int) -> RolloutSpec:
    """Table 6.9's random-policy episodes of :data:`WORLD`, ``episodes`` of them (seed 0)."""
    cfg = dataclasses.replace(SOCNAV_V1, **WORLD)
    return RolloutSpec(config=cfg.as_dict(), episodes=episodes, seed=0)


def family(name: str, spec: RolloutSpec, s: PredictorTraining) -> str:
    """What an epoch's cost depends on: the model and its size, the episodes, the context
    and the batch: e.g. ``socnav-gru@250episodes:ctx8:hidden128x1:batch128``."""
    return (f"socnav-{name}@{spec.episodes}episodes:ctx{s.context}:hidden{s.hidden}x{s.layers}"
            f":batch{s.batch_size}")


def declare(name: str, seed: int, spec: RolloutSpec, settings: Mapping[str, Any],
            store: str | Path) -> TrainingRun:
    """The training run of predictor ``name`` on ``spec``'s episodes: its path in ``store``
    keyed by what it trains with, its steps its epoch cap."""
    s = PredictorTraining.of(settings)
    run_name = f"socnav-{name}-s{seed}"
    ckpt = checkpoint_in(store, run_name, _identity(name, seed, spec, s), ".pt")
    return TrainingRun(run_name, ckpt, train_run,
                       {"name": name, "seed": seed, "data": spec, "settings": s,
                        "checkpoint": ckpt},
                       steps=s.epochs, family=family(name, spec, s), unit="epochs")


def table_6_9_runs(params: Mapping[str, Any], preset: SocNavPredictionSettings,
                   seeds: Sequence[int], store: Path) -> list[TrainingRun]:
    """Table 6.9's declaration (``Artefact.runs``): every selected model for every seed, on
    the budget's episodes of :data:`WORLD`."""
    spec = rollout_spec(preset.episodes)
    return [declare(name, seed, spec, preset.train, store)
            for name in params.get("models") or MODELS for seed in seeds]


def train_run(name: str, seed: int, data: RolloutSpec, settings: PredictorTraining, *,
              checkpoint: Path, device: str = "cpu") -> Trained:
    """A declared run as a worker trains it: the episodes loaded from the dataset cache
    (:func:`thesis_lib.data.socnav_rollouts.load`), the model trained (or loaded) at
    ``checkpoint``."""
    return _train(name, seed, load(data), PredictorTraining.of(settings), device=device,
                  checkpoint=Path(checkpoint), progress=None)


def _identity(name: str, seed: int, spec: RolloutSpec, s: PredictorTraining
              ) -> dict[str, Any]:
    return {"model": name, "seed": seed, "data": spec.key(), "settings": s}


def train(name: str, seed: int, data: Rollouts, settings: Mapping[str, Any], *,
          device: str = "cpu", store: Path | None = None, progress=None) -> Trained:
    """Train ``name`` on one-step windows of ``data``'s training episodes.

    ``settings``: a :class:`PredictorTraining` (or a mapping of some of its fields). With
    ``store`` the model is the declared run's (:func:`declare`): loaded when finished,
    else trained there (keyed by the settings, the dataset and this module's sources, not
    the env's code: the dataset's key covers the env), a killed run resuming from its last
    epoch."""
    s = PredictorTraining.of(settings)
    ckpt = None if store is None else declare(name, seed, data.spec, s, store).checkpoint
    return _train(name, seed, data, s, device=device, checkpoint=ckpt, progress=progress)


def _train(name: str, seed: int, data: Rollouts, s: PredictorTraining, *, device: str,
           checkpoint: Path | None, progress) -> Trained:
    stem = checkpoint.with_suffix("") if checkpoint is not None else Path(name)
    run = CachedRun(stem, _identity(name, seed, data.spec, s), [__name__])
    obs = data.obs.shape[1]
    torch.manual_seed(seed)
    n_in = obs + data.actions.shape[1]
    model = NextObs(predictor(name, n_in, obs, hidden=s["hidden"], layers=s["layers"],
                              init=s["init"]), obs, n_in)
    beats = epoch_beats(s.epochs, progress)
    hist = train_once(run if checkpoint is not None else None, model,
                      lambda ckpt: _fit(model, seed, data, s, device=device, checkpoint=ckpt,
                                        progress=beats))
    return Trained(model.to(device), hist, count_parameters(model), run.key)


def _fit(model: NextObs, seed: int, data: Rollouts, s: PredictorTraining, *, device: str,
         checkpoint: Path | None, progress) -> History:
    train_eps, val_eps, _ = split(data, s.val_fraction, s.context)
    xt, yt = (torch.from_numpy(a) for a in data.windows(s["context"], train_eps))
    xv, yv = (torch.from_numpy(a) for a in data.windows(s["context"], val_eps))
    yt, yv = yt[:, -1], yv[:, -1]
    for buf, value in zip(("in_mean", "in_std", "delta_std"), scales(xt, yt), strict=True):
        getattr(model, buf).copy_(value)
    return fit_regression(model, xt, yt, xv=xv, yv=yv, settings=s, seed=seed,
                          checkpoint=checkpoint, device=device, progress=progress)


def test_windows(data: Rollouts, context: int, horizon: int = max(KS),
                 episodes: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Windows of ``context + horizon - 1`` steps from the test episodes (or
    ``episodes``): inputs ``[m, n, obs + action]`` and next observations ``[m, n, obs]``.
    The first ``context`` inputs are the context; the later ones carry the recorded
    actions of the rollout; ``y[:, context + k - 2]`` is the state ``k`` steps ahead."""
    eps = data.split()[1] if episodes is None else episodes
    return data.windows(context + horizon - 1, eps)


@torch.no_grad()
def rollout(model: nn.Module, context: Tensor, actions: Tensor) -> Tensor:
    """``1 + len(actions)`` autoregressive predictions ``[B, k, obs]`` from ``context``
    ``[B, T, obs + action]``: each prediction is appended with the next recorded action
    ``actions[:, i]`` (``[B, k - 1, action]``) and the window slides by one step."""
    model.eval()
    seq, out = context, []
    for i in range(actions.shape[1] + 1):
        nxt = model(seq)
        out.append(nxt)
        if i < actions.shape[1]:
            step = torch.cat([nxt, actions[:, i]], dim=-1)[:, None]
            seq = torch.cat([seq[:, 1:], step], dim=1)
    return torch.stack(out, dim=1)


def rollout_windows(model: nn.Module, x: np.ndarray | Tensor, obs_size: int, context: int, *,
                    horizon: int, device: str = "cpu") -> Tensor:
    """Predictions ``[m, horizon, obs]`` for :func:`test_windows` inputs ``x``."""
    x = torch.as_tensor(x, device=device)
    return rollout(model, x[:, :context], x[:, context:context + horizon - 1, obs_size:])


def k_step_errors(model: nn.Module, x: np.ndarray, y: np.ndarray, context: int,
                  components: Sequence[int] | None = None, ks: Sequence[int] = KS,
                  device: str = "cpu") -> list[dict[str, Any]]:
    """MAE and MSE ``k`` steps ahead (autoregressive, recorded actions) over
    ``components`` of the observation (all when ``None``)."""
    preds = rollout_windows(model, x, y.shape[-1], context, horizon=max(ks),
                            device=device).cpu().numpy()
    cols = slice(None) if components is None else np.asarray(components)
    rows = []
    for k in ks:
        err = (preds[:, k - 1] - y[:, context + k - 2])[:, cols]
        rows.append({"k": k, "mae": float(np.abs(err).mean()), "mse": float((err ** 2).mean())})
    return rows


def prediction_seconds(models: Mapping[str, nn.Module], input_size: int, context: int = 8,
                       min_run_time: float = 0.5, threads: int = 1) -> dict[str, float]:
    """Median seconds per prediction call (one window ``[1, context, input_size]``), as
    :func:`thesis_lib.experiments.ch6_falling_ball.prediction_seconds` times them: all
    models in the same process, interleaved twice, fastest kept; on the CPU (the models
    are moved there)."""
    from torch.utils import benchmark

    x = torch.zeros(1, context, input_size)
    best = dict.fromkeys(models, float("inf"))
    for _ in range(2):
        for name, m in models.items():
            m = m.cpu().eval()
            with torch.inference_mode():
                t = benchmark.Timer("m(x)", globals={"m": m, "x": x}, num_threads=threads)
                best[name] = min(best[name], t.blocked_autorange(min_run_time=min_run_time).median)
    return best
