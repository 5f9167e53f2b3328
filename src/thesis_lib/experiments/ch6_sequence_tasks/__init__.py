"""The five chapter-6 benchmark tasks (thesis §6.3, §6.4.3–6.4.7, Tables 6.2 and 6.8).

Each task turns into tensors plus a readout, a loss and a metric:

| task | input | readout | metric |
| --- | --- | --- | --- |
| ``adding`` | T × (value, marker) | last step → 1 | MAE of the sum |
| ``mnist``, ``fashion_mnist`` | 28 rows × 28 pixels | last step → 10 | accuracy (%) |
| ``imdb`` | word ids | embedding, last step → 2 | accuracy (%) |
| ``ptb`` | word ids (BPTT windows) | every step → vocabulary | perplexity |

:func:`run` trains one model on one task for one seed and returns one result row. The
adding problem trains as the author's code does: on batches drawn afresh at every step, with
the learning rate halved every 20,000 steps (thesis §6.4.3); ``fresh_batches=False`` and
``lr_halving_steps=None`` give the fixed training set at a constant rate instead. Which
CGLSTM variant a row used is part of the row: classification reads only the last step, so
the author's non-causal ``published`` layer is allowed there; the language model predicts at
every step and gets the causal ``cell`` (a non-causal layer would read the next word).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import KW_ONLY, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor, nn
from torch.optim.lr_scheduler import StepLR

from thesis_lib.foundation.cache import CachedRun
from thesis_lib.foundation.settings import ExperimentSettings, per_budget
from thesis_lib.models import (
    DISPLAY,
    LanguageModel,
    LastStep,
    TokenClassifier,
    count_parameters,
    sequence_model,
)
from thesis_lib.training import AdamTraining, EpochBatches, Schedule, batches, evaluate, fit

TASKS = ("mnist", "fashion_mnist", "imdb", "ptb", "adding")
#: How the thesis' tables name each task.
TASK_DISPLAY = {"mnist": "MNIST", "fashion_mnist": "Fashion-MNIST", "imdb": "IMDB",
                "ptb": "PTB", "adding": "Adding Problem"}
METRIC = {"mnist": "test_accuracy_pct", "fashion_mnist": "test_accuracy_pct",
          "imdb": "test_accuracy_pct", "ptb": "test_perplexity", "adding": "test_mae"}
HIGHER_IS_BETTER = {"test_accuracy_pct": True, "test_perplexity": False, "test_mae": False}

Split = tuple[Tensor, Tensor]


@dataclass(frozen=True, kw_only=True)
class TaskSettings(AdamTraining):
    """One task's data sizes and training (Table 6.2: hidden 128, batch 128, Adam 1e-3 for
    every task at the thesis' scale)."""

    n_train: int | None = None
    """training examples (None: the whole split)"""
    n_val: int | None = None
    """validation examples (None: the whole split)"""
    n_test: int | None = None
    """test examples (None: the whole split)"""
    hidden: int = 128
    """hidden units of every model"""
    layers: int = 1
    """stacked layers of every model (the author's IMDB model has 2)"""
    clip_grad: float | None = None
    """gradient-norm clip (None: no clipping)"""
    lr_halving_steps: int | None = None
    """halve the learning rate after every this many Adam steps (None: a constant rate)"""
    fresh_batches: bool = False
    """adding problem: train on batches drawn afresh, n_train // batch_size an epoch
    (False: one fixed set of n_train examples, reshuffled every epoch)"""
    T: int | None = None
    """adding problem: sequence length (the thesis: 1,000)"""
    max_len: int | None = None
    """IMDB: tokens kept per review"""
    vocab: int | None = None
    """IMDB and PTB: vocabulary size"""
    bptt: int | None = None
    """PTB: steps per back-propagation-through-time window"""


#: Table 6.2's epochs per task (the thesis' full scale).
THESIS_EPOCHS = {"mnist": 213, "fashion_mnist": 213, "imdb": 100, "adding": 35, "ptb": 30}
#: The author's sentiment model stacks two layers of every model (``SA_RecurrentModel``);
#: the thesis gives no count. Every budget keeps it.
IMDB_LAYERS = 2
#: The adding problem's learning rate halves every 20,000 Adam steps (thesis §6.4.3 says
#: "reduced"; the author's ``addingproblem/train.py`` halves it), at every budget. Below
#: ``full`` a run is shorter than that, so its rate stays constant.
ADDING_LR_HALVING_STEPS = 20_000


@dataclass(frozen=True)
class CodeDifference:
    """One setting of a Table 6.2 task as the author's scripts have it, where they differ
    from the thesis' table or set what the table does not list."""

    task: str
    """the task (a key of TASKS)"""
    setting: str
    """the TaskSettings field it corresponds to"""
    author: Any
    """its value in the author's script"""
    _: KW_ONLY
    script: str
    """where: a path in the author's CosineGatedLSTM repository"""
    why: str
    """whether the workbook's presets follow it, and why"""


#: Table 6.2's columns as :class:`TaskSettings` fields.
TABLE_6_2_FIELDS = {"hidden_size": "hidden", "epochs": "epochs", "batch_size": "batch_size",
                    "learning_rate": "lr"}
_ADDING_PY = "addingproblem/train.py"
_IMDB_PY = "sentiment analysis experiment on the IMDB movie reviews dataset/train.py"
_PTB_PY = "The word-level language modeling on the Penn Treebank corpus/train.py"
_PTB_WHY = ("not followed: the author's language model predicts one token from the one "
            "before it (a bigram task, embedding 200, dropout 0.5); the workbook trains a "
            "word-level model over BPTT windows with Table 6.2's settings")
#: Every setting of the chapter-6 tasks where the author's scripts differ from Table 6.2 or
#: set something the table leaves out (checked against the repository's latest commit).
#: Where a task's Table 6.2 setting is not here, the author's script has the table's value.
TABLE_6_2_DIFFERENCES: tuple[CodeDifference, ...] = (
    CodeDifference("ptb", "hidden", 650, script=_PTB_PY, why=_PTB_WHY),
    CodeDifference("ptb", "epochs", 65, script=_PTB_PY, why=_PTB_WHY),
    CodeDifference("ptb", "batch_size", 20, script=_PTB_PY, why=_PTB_WHY),
    CodeDifference("ptb", "bptt", 1, script=_PTB_PY,
                   why="not followed: a language model needs more context than the last "
                       "token, so the workbook reads BPTT windows"),
    CodeDifference("ptb", "layers", "1 (the Transformer: 2)",
                   script="model.py (LanguageModel)",
                   why="not followed: the workbook gives every model one layer here"),
    CodeDifference("ptb", "lr_halving_steps",
                   "ReduceLROnPlateau: x0.9 after 20 epochs without a better validation loss",
                   script=_PTB_PY,
                   why="not followed: the workbook keeps Table 6.2's constant rate"),
    CodeDifference("imdb", "layers", IMDB_LAYERS, script="model.py (SA_RecurrentModel)",
                   why="followed; the thesis gives no count"),
    CodeDifference("imdb", "clip_grad", 1.0, script=_IMDB_PY,
                   why="not followed yet: the thesis does not mention clipping"),
    CodeDifference("imdb", "vocab", "every word of the corpus", script=_IMDB_PY,
                   why="not followed: the workbook caps the vocabulary (rarer words share "
                       "one id); the thesis gives no size"),
    CodeDifference("imdb", "max_len", "the 95th percentile of the review lengths",
                   script=_IMDB_PY,
                   why="not followed: the workbook fixes the length; the thesis gives none"),
    CodeDifference("adding", "lr_halving_steps", ADDING_LR_HALVING_STEPS, script=_ADDING_PY,
                   why="followed (thesis §6.4.3: the rate is reduced every 20,000 steps)"),
    CodeDifference("adding", "fresh_batches", True, script=_ADDING_PY,
                   why="followed for training; the author also draws the validation and "
                       "test sets afresh every epoch and reports the mean test MAE over the "
                       "epochs, where the workbook keeps them fixed and tests its best epoch"),
)


@dataclass(frozen=True, kw_only=True)
class BenchmarkSettings(ExperimentSettings):
    """Table 6.8: every model on every task."""

    tasks: Mapping[str, TaskSettings]
    """each task's data sizes and training"""


@dataclass(frozen=True, kw_only=True)
class EqualCapacitySettings(BenchmarkSettings):
    """Table 6.7: CGLSTM against an LSTM of about its parameter count."""

    lstm_hidden: int = 160
    """the LSTM's hidden size: about CGLSTM's parameter count at hidden 128 (§6.4.4)"""
    bench_seconds: float
    """seconds per timing measurement of a training step"""


#: Table 6.8: every model on every task, five runs at ``full`` (Table 6.8's note).
TABLE_6_8 = per_budget(
    # Every task in seconds, to show the pipeline runs. Not comparable.
    smoke=BenchmarkSettings(seeds=1, tasks={
        "mnist": TaskSettings(n_train=640, n_val=256, n_test=256, epochs=1),
        "fashion_mnist": TaskSettings(n_train=640, n_val=256, n_test=256, epochs=1),
        "imdb": TaskSettings(n_train=256, n_val=128, n_test=128, epochs=1, max_len=32,
                             vocab=300, layers=IMDB_LAYERS),
        "adding": TaskSettings(n_train=256, n_val=128, n_test=128, epochs=1, T=20,
                               fresh_batches=True, lr_halving_steps=ADDING_LR_HALVING_STEPS),
        "ptb": TaskSettings(n_train=64, n_val=16, n_test=16, epochs=1, bptt=16, vocab=200),
    }),
    # A laptop (2 CPU cores) in tens of minutes: the real MNIST sets, shorter training.
    small=BenchmarkSettings(seeds=3, tasks={
        "mnist": TaskSettings(epochs=4),
        "fashion_mnist": TaskSettings(epochs=4),
        "imdb": TaskSettings(n_train=5000, n_val=1000, n_test=2000, epochs=3, max_len=100,
                             vocab=2000, layers=IMDB_LAYERS),
        "adding": TaskSettings(n_train=10_000, n_val=2000, n_test=2000, epochs=6, T=50,
                               fresh_batches=True, lr_halving_steps=ADDING_LR_HALVING_STEPS),
        "ptb": TaskSettings(n_train=3000, n_val=300, n_test=300, epochs=3, bptt=35,
                            vocab=2000),
    }),
    # The thesis: Table 6.2's epochs, §6.4's split sizes (None = the whole split).
    full=BenchmarkSettings(seeds=5, tasks={
        "mnist": TaskSettings(epochs=THESIS_EPOCHS["mnist"]),
        "fashion_mnist": TaskSettings(epochs=THESIS_EPOCHS["fashion_mnist"]),
        "imdb": TaskSettings(n_train=25_000, n_val=10_000, n_test=15_000,
                             epochs=THESIS_EPOCHS["imdb"], max_len=200, vocab=20_000,
                             layers=IMDB_LAYERS),
        "adding": TaskSettings(n_train=100_000, n_val=50_000, n_test=50_000,
                               epochs=THESIS_EPOCHS["adding"], T=1000, fresh_batches=True,
                               lr_halving_steps=ADDING_LR_HALVING_STEPS),
        "ptb": TaskSettings(epochs=THESIS_EPOCHS["ptb"], bptt=35, vocab=10_000),
    }),
)


def _mnist_tasks(table_6_8: BenchmarkSettings) -> dict[str, TaskSettings]:
    """The two MNIST tasks of a Table 6.8 row, as it sets them."""
    return {t: table_6_8.tasks[t] for t in ("mnist", "fashion_mnist")}


#: Table 6.7: CGLSTM against an LSTM of about its parameter count, on the MNIST tasks as
#: Table 6.8 sets them.
TABLE_6_7 = per_budget(
    smoke=EqualCapacitySettings(seeds=1, tasks=_mnist_tasks(TABLE_6_8["smoke"]),
                                bench_seconds=0.2),
    small=EqualCapacitySettings(seeds=3, tasks=_mnist_tasks(TABLE_6_8["small"]),
                                bench_seconds=1.0),
    full=EqualCapacitySettings(seeds=3,  # §6.3: the mean of three seeds
                               tasks=_mnist_tasks(TABLE_6_8["full"]), bench_seconds=1.0),
)


@dataclass
class TaskData:
    train: Split
    val: Split
    test: Split
    source: str  # which data produced the row (real dataset or a labelled stand-in)
    vocab_size: int = 0
    #: Training batches drawn afresh each epoch (the adding problem with ``fresh_batches``);
    #: ``train`` is then empty. None: batches of ``train``, reshuffled every epoch.
    train_batches: EpochBatches | None = None


def _take(x: np.ndarray, y: np.ndarray, n: int | None) -> Split:
    n = len(x) if n is None else min(n, len(x))
    return torch.as_tensor(x[:n]), torch.as_tensor(y[:n])


def windows(ids: np.ndarray, bptt: int, n: int | None = None) -> Split:
    """Non-overlapping BPTT windows: inputs ``[N, bptt]`` and the next tokens ``[N, bptt]``."""
    count = (len(ids) - 1) // bptt if n is None else min(n, (len(ids) - 1) // bptt)
    ids = torch.as_tensor(np.asarray(ids, dtype=np.int64))
    x = ids[: count * bptt].reshape(count, bptt)
    y = ids[1: count * bptt + 1].reshape(count, bptt)
    return x, y


def load(task: str, settings: TaskSettings | Mapping[str, Any], seed: int = 0,
         root: Path | None = None) -> TaskData:
    """The task's train/val/test tensors at the sizes ``settings`` asks for (the adding
    problem with ``fresh_batches``: an empty ``train``, and ``train_batches`` that draw
    each epoch's batches afresh; its validation and test sets are the fixed reading's)."""
    from thesis_lib.data import adding, imdb, mnist, ptb

    settings = TaskSettings.of(settings)
    n_tr, n_va, n_te = settings.n_train, settings.n_val, settings.n_test
    if settings.fresh_batches and task != "adding":
        raise ValueError(f"fresh_batches: only the adding problem draws its training batches "
                         f"afresh, not {task!r}")
    if task in ("mnist", "fashion_mnist"):
        splits = [mnist.load(task, s, root) for s in ("train", "val", "test")]
        return TaskData(*(_take(x, y, n) for (x, y), n in zip(splits, (n_tr, n_va, n_te),
                                                               strict=True)),
                        source=f"{TASK_DISPLAY[task]} (IDX files)")
    if task == "adding":
        T = settings["T"]
        val, test = (_take(x, y.reshape(-1, 1), None) for x, y in
                     (adding.make_adding(n, T, seed=1000 * seed + i)
                      for i, n in ((1, n_va), (2, n_te))))
        if settings.fresh_batches:
            return TaskData((torch.zeros(0, T, 2), torch.zeros(0, 1)), val, test,
                            source=f"adding problem, T={T}, fresh batches",
                            train_batches=_fresh_adding(settings, seed))
        x, y = adding.make_adding(n_tr, T, seed=1000 * seed)
        return TaskData(_take(x, y.reshape(-1, 1), None), val, test,
                        source=f"adding problem, T={T}")
    sizes = {"train": n_tr, "val": n_va, "test": n_te}
    if task == "imdb":
        d = imdb.load_or_standin(root, max_len=settings["max_len"], seed=seed,
                                 max_vocab=settings["vocab"], sizes=sizes,
                                 standin_vocab=settings["vocab"])
        return TaskData(*(_take(*d.splits[k], None) for k in sizes), source=d.source,
                        vocab_size=d.vocab_size)
    if task == "ptb":
        bptt = settings["bptt"]
        corpus, source = ptb.load_or_standin(
            root, seed=seed, vocab_size=settings["vocab"],
            sizes={k: n * bptt + 1 for k, n in sizes.items()})
        return TaskData(*(windows(ids, bptt, n) for ids, n in
                          zip((corpus.train, corpus.val, corpus.test), sizes.values(),
                              strict=True)),
                        source=source, vocab_size=corpus.vocab_size)
    raise ValueError(f"unknown task {task!r}; valid: {', '.join(TASKS)}")


def _fresh_adding(s: TaskSettings, seed: int) -> EpochBatches:
    """Adding-problem training batches drawn afresh: ``n_train // batch_size`` an epoch."""
    from thesis_lib.data import adding

    steps = (s.n_train or 0) // s.batch_size
    if steps < 1:
        raise ValueError(f"fresh_batches: n_train (examples an epoch draws) must be at least "
                         f"batch_size={s.batch_size}, got {s.n_train}")

    def draw(epoch: int):
        for x, y in adding.fresh_batches(s.batch_size, s["T"], steps, seed=seed, epoch=epoch):
            yield torch.from_numpy(x), torch.from_numpy(y).reshape(-1, 1)
    return draw


def adam_steps(settings: TaskSettings | Mapping[str, Any], n_train: int) -> int:
    """Adam steps a run of ``settings`` takes at most, over ``n_train`` training examples
    (fresh batches: ``n_train // batch_size`` an epoch; a fixed set: its batches, the last
    one partial)."""
    s = TaskSettings.of(settings)
    per_epoch = (n_train // s.batch_size if s.fresh_batches
                 else math.ceil(n_train / s.batch_size))
    return s.epochs * per_epoch


def lr_schedule(settings: TaskSettings) -> Schedule | None:
    """The run's learning-rate schedule: halved every ``lr_halving_steps`` steps, or none."""
    k = settings.lr_halving_steps
    return None if k is None else (lambda opt: StepLR(opt, step_size=k, gamma=0.5))


def build(task: str, model: str, data: TaskData, hidden: int, *, variant: str,
          layers: int = 1) -> nn.Module:
    """The model for ``task``: hidden size ``hidden``, ``layers`` stacked layers, CGLSTM
    ``variant`` where it applies."""
    if task == "ptb":
        kw = {"causal": True, "max_len": 512} if model == "transformer" else {}
        return LanguageModel(data.vocab_size, hidden,
                             sequence_model(model, hidden, hidden, variant="cell",
                                            num_layers=layers, **kw))
    if task == "imdb":
        return TokenClassifier(data.vocab_size, hidden,
                               sequence_model(model, hidden, hidden, variant=variant,
                                              num_layers=layers), 2)
    n_in = data.train[0].shape[-1]
    n_out = 1 if task == "adding" else 10
    extra = {"unused_output": n_in} if model == "transformer" and task != "adding" else {}
    return LastStep(sequence_model(model, n_in, hidden, variant=variant, num_layers=layers,
                                   **extra), n_out)


def _objective(task: str):
    if task == "adding":
        return F.mse_loss, lambda out, y: (out - y).abs().mean(), False
    if task == "ptb":
        def ce(out: Tensor, y: Tensor) -> Tensor:
            return F.cross_entropy(out.reshape(-1, out.shape[-1]), y.reshape(-1))
        return ce, ce, False  # metric: cross-entropy; perplexity = exp of its mean
    return F.cross_entropy, lambda out, y: (out.argmax(-1) == y).float().mean() * 100, True


def run(task: str, model: str, seed: int, settings: TaskSettings | Mapping[str, Any], *,
        device: str = "cpu", variant: str = "published", hidden: int | None = None,
        data: TaskData | None = None, checkpoint_dir: Path | None = None,
        progress=None) -> dict[str, Any]:
    """Train ``model`` on ``task`` with ``seed``; one row of Table 6.8.

    With ``checkpoint_dir``, training saves a checkpoint every epoch and a finished run
    saves its row (keyed by the arguments and the sources this module imports): rerunning
    after a kill resumes mid-run and skips finished runs. ``hidden`` overrides the settings'
    hidden size (Table 6.7's equal-capacity LSTM)."""
    settings = TaskSettings.of(settings)
    hidden = settings.hidden if hidden is None else hidden
    if checkpoint_dir is None:
        return _train(task, model, seed, settings, device=device, variant=variant, hidden=hidden,
                      data=data, checkpoint=None, progress=progress)
    run_ = CachedRun.keyed(checkpoint_dir, f"{task}-{model}-s{seed}",
                           {"task": task, "model": model, "seed": seed,
                            "settings": settings, "variant": variant, "hidden": hidden},
                           [__name__])
    with run_.locked():
        if run_.finished():
            return run_.meta["row"]
        run_.begin()
        run_.parts.mkdir(parents=True, exist_ok=True)
        row = _train(task, model, seed, settings, device=device, variant=variant,
                     hidden=hidden, data=data, checkpoint=run_.parts / "fit.ckpt",
                     progress=progress)
        run_.finish(row=row)
        return row


def _train(task: str, model: str, seed: int, settings: TaskSettings, *, device: str,
           variant: str, hidden: int, data: TaskData | None, checkpoint: Path | None,
           progress) -> dict[str, Any]:
    data = data or load(task, settings, seed)
    torch.manual_seed(seed)
    net = build(task, model, data, hidden, variant=variant, layers=settings.layers)
    loss_fn, metric, higher = _objective(task)
    gen_seed, bs = 10_000 + seed, settings.batch_size

    def train(epoch: int):
        if data.train_batches is not None:
            return data.train_batches(epoch)
        g = torch.Generator().manual_seed(gen_seed * 1000 + epoch)
        return batches(*data.train, bs, shuffle=True, generator=g)

    hist = fit(net, train, lambda: batches(*data.val, 512), loss_fn, metric=metric,
               epochs=settings.epochs, lr=settings.lr, higher_is_better=higher,
               patience=settings.patience, device=device, checkpoint=checkpoint,
               clip_grad=settings.clip_grad, schedule=lr_schedule(settings),
               progress=progress)
    _, test_metric, test_seconds = evaluate(net, lambda: batches(*data.test, 512), loss_fn,
                                            metric, device=device)
    val_metric = hist.val_metric[hist.best_epoch]
    if task == "ptb":  # the metric was cross-entropy; report perplexity
        test_metric, val_metric = math.exp(test_metric), math.exp(val_metric)
    n_test = len(data.test[0])
    used_variant = "cell" if task == "ptb" else variant
    return {
        "task": TASK_DISPLAY[task], "model": DISPLAY[model], "seed": seed,
        "variant": used_variant if model == "cglstm" else "", "data": data.source,
        "params": count_parameters(net), "epochs_run": len(hist.train_loss),
        "best_epoch": hist.best_epoch + 1, "train_time_s": hist.train_seconds,
        "test_time_s": test_seconds, "ms_per_sample": 1e3 * test_seconds / n_test,
        METRIC[task]: test_metric,
        "val_metric": val_metric, "final_lr": hist.lr[-1],
    }
