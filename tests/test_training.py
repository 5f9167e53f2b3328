"""The training loop and the chapter-6 tasks, on tiny problems."""

from __future__ import annotations

import math

import pytest
import torch
import torch.nn.functional as F

from thesis_lib.experiments import ch6_sequence_tasks as sequence_tasks
from thesis_lib.foundation.settings import BUDGETS
from thesis_lib.models import MODEL_NAMES, LanguageModel, count_parameters, sequence_model
from thesis_lib.training import batches, evaluate, fit
from thesis_lib.workbook.budgets import preset


def _problem(seed=0):
    g = torch.Generator().manual_seed(seed)
    x = torch.randn(256, 5, 3, generator=g)
    y = (x[:, :, 0].sum(1) > 0).long()
    return x, y


def _fit(model, x, y, epochs, checkpoint=None, patience=None, schedule=None):
    def train(epoch):
        return batches(x, y, 32, shuffle=True, generator=torch.Generator().manual_seed(epoch))

    acc = lambda out, t: (out.argmax(-1) == t).float().mean() * 100  # noqa: E731
    return fit(model, train, lambda: batches(x, y, 64), F.cross_entropy, acc, epochs=epochs,
               lr=1e-2, checkpoint=checkpoint, patience=patience, schedule=schedule)


def _model(seed=0):
    torch.manual_seed(seed)
    from thesis_lib.models import LastStep

    return LastStep(sequence_model("lstm", 3, 8), 2)


def test_fit_learns_and_keeps_the_best_epoch():
    x, y = _problem()
    model = _model()
    hist = _fit(model, x, y, epochs=8)
    assert hist.val_metric[-1] > 80 and len(hist.train_loss) == 8
    acc = evaluate(model, lambda: batches(x, y, 64), F.cross_entropy,
                   lambda o, t: (o.argmax(-1) == t).float().mean() * 100)[1]
    assert acc == pytest.approx(max(hist.val_metric))
    ends = hist.epoch_end_seconds  # the wall-clock axis of Fig 6.12
    assert len(ends) == 8 and ends == sorted(ends) and ends[-1] == hist.train_seconds


def test_resume_from_checkpoint_equals_an_uninterrupted_run(tmp_path):
    x, y = _problem()
    straight = _model()
    h1 = _fit(straight, x, y, epochs=6)
    resumed = _model()
    ck = tmp_path / "ck.pt"
    _fit(resumed, x, y, epochs=3, checkpoint=ck)  # "killed" after epoch 3
    h2 = _fit(_model(seed=5), x, y, epochs=6, checkpoint=ck)  # resumes, whatever the init
    assert h2.train_loss == pytest.approx(h1.train_loss, rel=1e-5)
    assert h2.best_epoch == h1.best_epoch


def _halve_every_3(opt):
    return torch.optim.lr_scheduler.StepLR(opt, step_size=3, gamma=0.5)


def test_a_schedule_steps_every_batch_and_resumes_with_the_optimiser(tmp_path):
    x, y = _problem()  # 256 examples in batches of 32: 8 Adam steps an epoch
    straight = _model()
    h1 = _fit(straight, x, y, epochs=4, schedule=_halve_every_3)
    assert h1.lr == pytest.approx([1e-2 * 0.5 ** (8 * (e + 1) // 3) for e in range(4)])
    ck = tmp_path / "ck.pt"
    _fit(_model(), x, y, epochs=2, checkpoint=ck, schedule=_halve_every_3)  # "killed"
    h2 = _fit(_model(seed=5), x, y, epochs=4, checkpoint=ck, schedule=_halve_every_3)
    assert h2.lr == pytest.approx(h1.lr)  # the schedule's place was restored, not restarted
    assert h2.train_loss == pytest.approx(h1.train_loss, rel=1e-5)


def test_early_stopping_and_nan_loss():
    x, y = _problem()
    hist = _fit(_model(), x, y, epochs=200, patience=2)
    assert hist.stopped_early and len(hist.train_loss) < 200
    model = _model()
    with torch.no_grad():
        model.head.weight.fill_(math.nan)
    with pytest.raises(FloatingPointError, match="lower the learning rate"):
        _fit(model, x, y, epochs=1)


TINY = {"n_train": 64, "n_val": 32, "n_test": 32, "epochs": 1, "hidden": 16,
        "batch_size": 32, "lr": 1e-3, "patience": None}


@pytest.mark.parametrize(("task", "extra"), [
    ("adding", {"T": 12}),
    ("imdb", {"max_len": 20, "vocab": 100}),
    ("ptb", {"bptt": 10, "vocab": 50}),
])
@pytest.mark.parametrize("model", ["lstm", "cglstm", "transformer"])
def test_tasks_run_end_to_end(task, extra, model):
    settings = {**TINY, **extra}
    row = sequence_tasks.run(task, model, 0, settings, hidden=16)
    metric = sequence_tasks.METRIC[task]
    assert math.isfinite(row[metric]) and row["epochs_run"] == 1
    if task in ("imdb", "ptb"):
        assert "stand-in" in row["data"]
    if model == "cglstm":
        assert row["variant"] == ("cell" if task == "ptb" else "published")


@pytest.mark.parametrize("model", MODEL_NAMES)
def test_imdb_stacks_two_layers_as_the_authors_sentiment_model(model):
    assert {preset("table_6_8", b).tasks["imdb"].layers for b in BUDGETS} == {2}
    assert {s.layers for t, s in preset("table_6_8", "full").tasks.items() if t != "imdb"} == {1}
    data = sequence_tasks.load("imdb", {**TINY, "max_len": 20, "vocab": 100})
    net = sequence_tasks.build("imdb", model, data, 16, variant="published", layers=2)
    rnns = [m for m in net.modules() if isinstance(m, torch.nn.LSTM | torch.nn.GRU)]
    if model == "transformer":
        assert len(net.net.body.layers) == 2 and not rnns
    else:
        assert [m.num_layers for m in rnns] == [2]
    assert net(data.train[0][:3]).shape == (3, 2)
    one = sequence_tasks.build("imdb", model, data, 16, variant="published")
    assert count_parameters(net) > count_parameters(one)


def test_adding_halves_the_rate_every_20000_steps_on_fresh_batches_as_the_author():
    for budget in BUDGETS:
        tasks = preset("table_6_8", budget).tasks
        assert tasks["adding"].lr_halving_steps == 20_000 and tasks["adding"].fresh_batches
        others = [s for t, s in tasks.items() if t != "adding"]
        assert all(s.lr_halving_steps is None and not s.fresh_batches for s in others)
    full = preset("table_6_8", "full").tasks["adding"]
    assert sequence_tasks.adam_steps(full, full.n_train) == 35 * 781  # halves once, at 20,000


def test_fresh_adding_batches_are_new_every_epoch_and_reproducible():
    settings = {**TINY, "T": 12, "fresh_batches": True}
    data = sequence_tasks.load("adding", settings, seed=0)
    assert len(data.train[0]) == 0 and "fresh batches" in data.source
    epoch0, again, epoch1 = (list(data.train_batches(e)) for e in (0, 0, 1))
    assert len(epoch0) == 64 // 32 and epoch0[0][0].shape == (32, 12, 2)
    for (x, y), (x2, y2) in zip(epoch0, again, strict=True):
        assert torch.equal(x, x2) and torch.equal(y, y2)  # a resumed epoch draws the same
    assert not torch.equal(epoch0[0][0], epoch1[0][0])  # every epoch draws anew
    x, y = epoch0[0]
    torch.testing.assert_close((x[..., 0] * x[..., 1]).sum(1, keepdim=True), y)
    fixed = sequence_tasks.load("adding", {**TINY, "T": 12}, seed=0)  # the older reading
    assert len(fixed.train[0]) == 64 and fixed.train_batches is None
    assert torch.equal(fixed.val[0], data.val[0]) and torch.equal(fixed.test[1], data.test[1])
    with pytest.raises(ValueError, match="only the adding problem"):
        sequence_tasks.load("mnist", {**TINY, "fresh_batches": True})


def test_adding_run_halves_its_rate_and_resumes_mid_schedule(tmp_path):
    settings = sequence_tasks.TaskSettings.of(
        {**TINY, "T": 12, "fresh_batches": True, "lr_halving_steps": 3, "epochs": 3})
    straight = sequence_tasks._train("adding", "gru", 0, settings, device="cpu",
                                     variant="published", hidden=16, data=None,
                                     checkpoint=None, progress=None)
    assert straight["final_lr"] == pytest.approx(1e-3 * 0.5 ** (3 * 2 // 3))
    ck = tmp_path / "fit.ckpt"
    sequence_tasks._train("adding", "gru", 0, settings.replace(epochs=1), device="cpu",
                          variant="published", hidden=16, data=None, checkpoint=ck,
                          progress=None)  # "killed" after one epoch
    resumed = sequence_tasks._train("adding", "gru", 0, settings, device="cpu",
                                    variant="published", hidden=16, data=None, checkpoint=ck,
                                    progress=None)
    timings = {"train_time_s", "test_time_s", "ms_per_sample"}
    assert {k: v for k, v in resumed.items() if k not in timings} == pytest.approx(
        {k: v for k, v in straight.items() if k not in timings})


def test_table_6_2_differences_say_truly_whether_the_full_presets_follow_the_code():
    from thesis_lib.workbook import thesis

    full = preset("table_6_8", "full").tasks
    fields = set(sequence_tasks.TaskSettings.__dataclass_fields__)
    printed = thesis.load("table_6_2").set_index("task")
    name = {**sequence_tasks.TASK_DISPLAY, "ptb": "Language Modeling"}
    column = {v: k for k, v in sequence_tasks.TABLE_6_2_FIELDS.items()}
    seen = set()
    for d in sequence_tasks.TABLE_6_2_DIFFERENCES:
        assert d.task in sequence_tasks.TASKS and d.setting in fields and d.script and d.why
        assert (d.task, d.setting) not in seen
        seen.add((d.task, d.setting))
        assert d.why.startswith("followed") == (full[d.task][d.setting] == d.author), d
        if d.setting in column:  # a Table 6.2 setting: listed because the code differs
            assert float(printed.loc[name[d.task], column[d.setting]]) != d.author


def test_language_model_refuses_a_non_causal_body():
    with pytest.raises(ValueError, match="not causal"):
        LanguageModel(50, 16, sequence_model("cglstm", 16, 16, variant="published"))


def test_windows_are_next_token_pairs():
    x, y = sequence_tasks.windows(torch.arange(23).numpy(), 5)
    assert x.shape == (4, 5) and torch.equal(y, x + 1)


def test_unknown_task():
    with pytest.raises(ValueError, match="valid: mnist"):
        sequence_tasks.load("cifar", TINY)


def test_full_presets_are_table_6_2():
    tasks = preset("table_6_8", "full").tasks
    assert {t: s["epochs"] for t, s in tasks.items()} == {
        "mnist": 213, "fashion_mnist": 213, "imdb": 100, "adding": 35, "ptb": 30}
    assert {s["hidden"] for s in tasks.values()} == {128}
    assert preset("table_6_8", "full").seeds == 5


def test_finished_runs_are_kept_and_skipped(tmp_path):
    settings = {**TINY, "T": 12}
    first = sequence_tasks.run("adding", "gru", 0, settings, hidden=16, checkpoint_dir=tmp_path)
    assert len(list(tmp_path.glob("*.json"))) == 1 and not list(tmp_path.glob("*.pt"))
    again = sequence_tasks.run("adding", "gru", 0, settings, hidden=16, checkpoint_dir=tmp_path)
    assert again == first  # read back, not retrained
    other = sequence_tasks.run("adding", "gru", 1, settings, hidden=16, checkpoint_dir=tmp_path)
    assert other["seed"] == 1 and len(list(tmp_path.glob("*.json"))) == 2


def test_stopped_improving_is_the_gate_of_supervised_comparisons():
    from thesis_lib.training import History, stopped_improving

    assert stopped_improving(History(val_loss=[3.0, 2.0, 2.5], best_epoch=1))
    assert stopped_improving(History(val_loss=[3.0, 2.0], best_epoch=1, stopped_early=True))
    assert not stopped_improving(History(val_loss=[3.0, 2.0, 1.0], best_epoch=2))
    assert not stopped_improving(History())  # nothing trained
