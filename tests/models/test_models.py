"""Chapter-6 sequence models: exact parameter counts, causality, the step interface."""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import pytest
import torch
from torch import nn

from thesis_lib.models import (
    CGLSTM,
    CGLSTM_VARIANTS,
    MODEL_NAMES,
    CGLSTMFallingBall,
    LastStep,
    PerStep,
    count_parameters,
    count_used_parameters,
    future_leak,
    sequence_model,
    table_6_1,
    table_6_3,
)

TABLE_6_1 = {"lstm": 82_186, "gru": 61_962, "rau": 105_866, "transformer": 601_638,
             "cglstm": 118_794}
TABLE_6_3 = {"lstm": 84_419, "gru": 63_363, "transformer": 1_125_059, "cglstm": 104_771}


@pytest.mark.parametrize(("name", "count"), TABLE_6_1.items())
def test_table_6_1_counts(name, count):
    assert count_parameters(table_6_1(name)) == count


def test_cglstm_cell_has_the_published_count():
    assert count_parameters(table_6_1("cglstm", variant="cell")) == TABLE_6_1["cglstm"]


@pytest.mark.parametrize(("name", "count"), TABLE_6_3.items())
def test_table_6_3_counts(name, count):
    assert count_parameters(table_6_3(name)) == count


def test_used_counts_expose_registered_but_unused_layers():
    x = torch.randn(2, 28, 28)
    assert count_used_parameters(table_6_1("rau"), x) == 105_866 - (28 * 128 + 128)
    assert count_used_parameters(table_6_1("transformer"), x) == 601_638 - (128 * 28 + 28)
    assert count_used_parameters(table_6_1("lstm"), x) == 82_186
    per_layer = (1_125_059 - 256 - 195) // 4
    assert count_used_parameters(table_6_3("transformer"), torch.randn(2, 10, 3)) == (
        1_125_059 - per_layer)


def _leak(model):
    return future_leak(model, steps=12)


@pytest.mark.parametrize("name", ["lstm", "gru", "rau"])
def test_recurrent_baselines_are_causal(name):
    leak = _leak(sequence_model(name, 5, 16))
    assert torch.all(leak[:-1] == 0) and leak[-1] > 0


def test_cglstm_cell_is_causal_published_and_fallingball_are_not():
    cell = _leak(CGLSTM(5, 16))
    assert torch.all(cell[:-1] == 0) and cell[-1] > 0
    published = _leak(sequence_model("cglstm", 5, 16, variant="published"))
    assert published[:-1].max() > 1e-4  # earlier outputs move when only x_T changes
    fallingball = _leak(CGLSTMFallingBall(5, 16, 5, num_layers=1))
    assert fallingball[:-1].max() > 1e-5
    assert not sequence_model("cglstm", 5, 16, variant="published").causal


def test_transformers_causal_only_with_mask():
    unmasked = _leak(sequence_model("transformer", 5, 16, dim_feedforward=32))
    masked = _leak(sequence_model("transformer", 5, 16, dim_feedforward=32, causal=True,
                                  max_len=20))
    assert unmasked[:-1].max() > 1e-4
    assert masked[:-1].max() < 1e-6


@pytest.mark.parametrize("layers", [1, 2])
@pytest.mark.parametrize("name", ["lstm", "gru", "rau", "cglstm"])
def test_step_by_step_equals_forward(name, layers):
    torch.manual_seed(0)
    _assert_steps_equal_forward(PerStep(sequence_model(name, 4, 8, num_layers=layers), 3))


def _assert_steps_equal_forward(model):
    """Stepping ``model`` one input at a time gives its forward pass: outputs and state."""
    model.eval()
    x = torch.randn(2, 7, 4)
    full, final = model(x)
    state, outs = None, []
    for t in range(x.shape[1]):
        y, state = model.step(x[:, t], state)
        outs.append(y)
    torch.testing.assert_close(torch.stack(outs, dim=1), full)
    for a, b in zip(final if isinstance(final, tuple) else (final,),
                    state if isinstance(state, tuple) else (state,), strict=True):
        torch.testing.assert_close(a, b)


def test_cglstm_recurrence_is_the_plain_lstm():
    """Design decision: the LSTM's own (h, c) is fed back, not the gated output."""
    m = CGLSTM(4, 8)
    x = torch.randn(3, 6, 4)
    _, (h, c) = m(x)
    _, (h_ref, c_ref) = m.lstm(x)
    torch.testing.assert_close(h, h_ref)
    torch.testing.assert_close(c, c_ref)


def _feedback(seed=0, **kw):
    torch.manual_seed(seed)
    return sequence_model("cglstm", 4, 8, variant="feedback", **kw)


def test_the_feedback_reading_feeds_the_gated_state_into_the_next_step():
    """Eq. 6.8 read as "the updated hidden state": h_t = tanh(g_co (g_ic I_M + h_t^LSTM))
    is what the next step's LSTM and input gate read."""
    m, x = _feedback(), torch.randn(3, 5, 4)
    y, (h, c) = m(x)
    h_prev, c_prev = torch.zeros(3, 8), torch.zeros(3, 8)
    cell = nn.LSTMCell(4, 8)
    cell.load_state_dict({k.removesuffix("_l0"): v for k, v in m.lstm.state_dict().items()})
    for t in range(x.shape[1]):
        h_lstm, c_prev = cell(x[:, t], (h_prev, c_prev))  # the LSTM reads the gated state
        im = m.input_map(x[:, t])
        g_ic = torch.nn.functional.cosine_similarity(im, h_prev, dim=-1)[:, None]
        g_co = torch.nn.functional.cosine_similarity(im, h_lstm, dim=-1)[:, None]
        y_t = m.out(torch.cat([torch.tanh(g_co * (g_ic * im + h_lstm)), h_lstm], -1)) * g_co
        torch.testing.assert_close(y[:, t], y_t)
        h_prev = torch.tanh(g_co * (g_ic * im + h_lstm))
    torch.testing.assert_close(h[0], h_prev)
    torch.testing.assert_close(c[0], c_prev)
    # the same weights in the author's reading (LSTM state fed back) give other outputs
    cell_reading = CGLSTM(4, 8)
    cell_reading.load_state_dict(m.state_dict())
    assert (cell_reading(x)[0][:, 1:] - y[:, 1:]).abs().max() > 1e-3


def test_the_feedback_reading_is_causal_steppable_and_as_large_as_the_cell():
    leak = _leak(sequence_model("cglstm", 5, 16, variant="feedback"))
    assert torch.all(leak[:-1] == 0) and leak[-1] > 0
    _assert_steps_equal_forward(PerStep(_feedback(), 3))
    assert count_parameters(table_6_1("cglstm", variant="feedback")) == TABLE_6_1["cglstm"]
    with pytest.raises(ValueError, match="one layer"):
        _feedback(num_layers=2)


def test_non_steppable_models_say_so():
    with pytest.raises(TypeError, match="no step"):
        sequence_model("cglstm", 4, 8, variant="published").step(torch.randn(2, 4))
    with pytest.raises(TypeError, match="no step"):
        sequence_model("transformer", 4, 8).step(torch.randn(2, 4))


def test_bad_input_errors_name_the_fix():
    with pytest.raises(ValueError, match="valid: lstm, gru, rau, transformer, cglstm"):
        sequence_model("lstn", 4, 8)
    with pytest.raises(ValueError, match="valid: cell, published, fallingball"):
        sequence_model("cglstm", 4, 8, variant="causal")
    with pytest.raises(ValueError, match=r"expects input \[batch, time, 28\].*input_size=27"):
        table_6_1("cglstm")(torch.randn(2, 28, 27))
    with pytest.raises(ValueError, match="Table 6.3 has no RAU"):
        table_6_3("rau")


@pytest.mark.parametrize("variant", CGLSTM_VARIANTS)
def test_every_variant_trains(variant):
    torch.manual_seed(0)
    body = (CGLSTMFallingBall(3, 8, 8, num_layers=1) if variant == "fallingball"
            else sequence_model("cglstm", 3, 8, variant=variant))
    model = LastStep(body, 1)
    x, y = torch.randn(32, 6, 3), torch.randn(32, 1)
    opt = torch.optim.Adam(model.parameters(), lr=1e-2)
    losses = []
    for _ in range(30):
        opt.zero_grad()
        loss = torch.nn.functional.mse_loss(model(x), y)
        loss.backward()
        opt.step()
        losses.append(loss.item())
    assert losses[-1] < 0.7 * losses[0]


def test_model_names():
    assert set(MODEL_NAMES) == set(TABLE_6_1)


@pytest.mark.parametrize("fused", [True, False], ids=["cpp-kernels", "pytorch-ops"])
def test_cell_equals_the_reference_formula_values_and_gradients(fused):
    from thesis_lib.models.cglstm import _CosineGatedLSTM
    from thesis_lib.models.cosine_gate import fused_kernels

    if fused and fused_kernels() is None:
        pytest.skip("the C++ kernels cannot be built on this machine")
    torch.manual_seed(0)
    m = CGLSTM(6, 16).double()
    m.fused = fused
    x = torch.randn(3, 9, 6, dtype=torch.float64)
    state = (torch.randn(1, 3, 16, dtype=torch.float64),
             torch.randn(1, 3, 16, dtype=torch.float64))
    for s in (None, state):
        fast, ref = m(x, s)[0], _CosineGatedLSTM.forward(m, x, s)[0]
        torch.testing.assert_close(fast, ref)
        # A squared loss (dense gradient) and a plain sum (a broadcast gradient, stride 0).
        for loss in (lambda y: (y ** 2).sum() + y[:, -1].sum(), torch.sum):
            g_fast = torch.autograd.grad(loss(fast), list(m.parameters()), retain_graph=True)
            g_ref = torch.autograd.grad(loss(ref), list(m.parameters()), retain_graph=True)
            for a, b in zip(g_fast, g_ref, strict=True):
                torch.testing.assert_close(a, b)


def _gate_args(seed=1, zero_h0=False):
    torch.manual_seed(seed)
    shapes = ((2, 4, 5), (2, 4, 5), (2, 1, 5), (5, 5), (5, 5), (5,))
    args = [torch.randn(*s, dtype=torch.float64, requires_grad=True) for s in shapes]
    if zero_h0:
        args[2] = torch.zeros(2, 1, 5, dtype=torch.float64, requires_grad=True)
    return args


def test_pytorch_gate_gradcheck_and_zero_state():
    from thesis_lib.models.cosine_gate import CosineGatedOutput

    args = _gate_args()
    assert torch.autograd.gradcheck(lambda *a: CosineGatedOutput.apply(*a, 1e-8), args)
    args = _gate_args(zero_h0=True)
    (g,) = torch.autograd.grad(CosineGatedOutput.apply(*args, 1e-8).sum(), args[2])
    assert torch.isfinite(g).all() and g.abs().max() < 1e3  # a zero state passes no blow-up


def test_cpp_gate_gradcheck_matches_pytorch_and_survives_a_zero_state():
    from thesis_lib.models.cosine_gate import CosineGatedOutput, FusedCosineGate, fused_kernels

    if fused_kernels() is None:
        pytest.skip("the C++ kernels cannot be built on this machine")

    def fused(im, h, h0, w1, w2, b):  # batch-major in and out, like CosineGatedOutput
        y = FusedCosineGate.apply(im.transpose(0, 1).contiguous(),
                                  h.transpose(0, 1).contiguous(), h0[:, 0], w1, w2, b, 1e-8)
        return y.transpose(0, 1)

    args = _gate_args()
    assert torch.autograd.gradcheck(fused, args)
    torch.testing.assert_close(fused(*args), CosineGatedOutput.apply(*args, 1e-8))
    args = _gate_args(zero_h0=True)
    g_fused = torch.autograd.grad(fused(*args).sum(), args)
    g_ref = torch.autograd.grad(CosineGatedOutput.apply(*args, 1e-8).sum(), args)
    for a, b in zip(g_fused, g_ref, strict=True):
        torch.testing.assert_close(a, b)
    assert torch.isfinite(g_fused[2]).all() and g_fused[2].abs().max() < 1e3


def test_cell_falls_back_to_pytorch_with_a_warning_when_the_kernels_cannot_build(monkeypatch):
    from torch.utils import cpp_extension

    from thesis_lib.models import cosine_gate

    def no_compiler(*args, **kwargs):
        raise OSError("c++: command not found")

    monkeypatch.setattr(cpp_extension, "load", no_compiler)
    monkeypatch.setattr(cosine_gate, "extension_dir", lambda: cosine_gate.Path("/nonexistent"))
    cosine_gate.fused_kernels.cache_clear()
    try:
        with pytest.warns(RuntimeWarning, match="could not be built.*c\\+\\+: command not"):
            assert cosine_gate.fused_kernels() is None
        m = CGLSTM(4, 8)
        y = m(torch.randn(2, 3, 4))[0]  # still runs, through the PyTorch ops
        assert y.shape == (2, 3, 8) and torch.isfinite(y).all()
    finally:
        cosine_gate.fused_kernels.cache_clear()




# -- How the weights start: the author's code (the default) or the workbook's earlier start.

def _xavier(w: torch.Tensor) -> bool:
    """``w`` looks drawn from Xavier's U(-b, b): inside the bound and reaching near it
    (PyTorch's default bounds are either wider or clearly narrower for these shapes)."""
    fan_in, fan_out = nn.init._calculate_fan_in_and_fan_out(w)
    bound = math.sqrt(6 / (fan_in + fan_out))
    return bool(0.9 * bound < w.abs().max() <= bound)


def _zero(b: torch.Tensor) -> bool:
    return bool((b == 0).all())


def test_rau_starts_its_attention_biases_at_zero_as_the_author():
    for rau in (sequence_model("rau", 5, 16), table_6_1("rau").body):
        assert _zero(rau.attn.bias) and _zero(rau.cand.bias)
    old = sequence_model("rau", 5, 16, init="workbook")
    assert not _zero(old.attn.bias) and not _zero(old.cand.bias)
    with pytest.raises(ValueError, match="valid: author, workbook"):
        sequence_model("rau", 5, 16, init="torch")


def test_table_6_3_starts_as_the_authors_fallingball_code():
    torch.manual_seed(0)
    lstm, gru = table_6_3("lstm"), table_6_3("gru")
    for m in (lstm, gru):
        for name, p in m.body.rnn.named_parameters():
            assert _xavier(p) if name.startswith("weight") else _zero(p), name
        assert _xavier(m.head.weight) and _zero(m.head.bias)

    tf = table_6_3("transformer")
    for layer in (tf.body.embed, tf.head):
        w = layer.weight
        assert 0.09 < w.abs().max() <= 0.1 and _zero(layer.bias)
    first = tf.body.layers[0].state_dict()
    for layer in [*tf.body.layers[1:], *tf.body.unused_layers]:  # nn.TransformerEncoder's clones
        for k, v in layer.state_dict().items():
            torch.testing.assert_close(v, first[k])

    cg = table_6_3("cglstm")
    for layer in (cg.input_map, cg.cell_map, cg.out):
        assert _xavier(layer.weight) and _zero(layer.bias)
    for gate in (cg.w_ic, cg.w_co):  # random, not 1
        assert _xavier(gate) and gate.std() > 0.05


def test_table_6_3_keeps_the_workbooks_start_as_an_option():
    torch.manual_seed(0)
    gru = table_6_3("gru", init="workbook")
    assert not _zero(gru.body.rnn.bias_hh_l0) and not _xavier(gru.body.rnn.weight_hh_l0)
    assert not _xavier(gru.head.weight) and not _zero(gru.head.bias)
    tf = table_6_3("transformer", init="workbook")
    assert tf.body.embed.weight.abs().max() > 0.1 and not _zero(tf.head.bias)
    assert not torch.equal(tf.body.layers[0].linear1.weight, tf.body.layers[1].linear1.weight)
    cg = table_6_3("cglstm", init="workbook")
    assert torch.equal(cg.w_ic, torch.ones(1, 1, 64)) and torch.equal(cg.w_co, cg.w_ic)
    assert not _zero(cg.out.bias)
    for name, count in TABLE_6_3.items():
        assert count_parameters(table_6_3(name, init="workbook")) == count


@pytest.mark.parametrize("fused", [None, False], ids=["cpp-or-fallback", "pytorch"])
def test_forward_last_is_the_last_step_of_forward_bit_for_bit(fused):
    torch.manual_seed(0)
    cell = CGLSTM(11, 32)
    cell.fused = fused
    models = [cell, sequence_model("lstm", 11, 32), sequence_model("gru", 11, 32)]
    with torch.no_grad():
        for m in models:
            for b, t in ((1, 1), (1, 32), (4, 1), (4, 2), (4, 9), (4, 32), (64, 33)):
                x = torch.randn(b, t, 11)
                y, state = m(x)
                last, last_state = m.forward_last(x)
                assert torch.equal(last, y[:, -1]), (type(m).__name__, b, t)
                for s, s_last in zip(state, last_state, strict=True):
                    assert torch.equal(s, s_last)
        h0 = (torch.randn(1, 4, 32), torch.randn(1, 4, 32))
        x = torch.randn(4, 3, 11)
        assert torch.equal(cell.forward_last(x, h0)[0], cell(x, h0)[0][:, -1])


def test_forward_last_trains_like_forward():
    """Its gradients equal forward's up to rounding (bit for bit in the predictor's shapes,
    which tests/agents/test_predictor.py checks)."""
    torch.manual_seed(0)
    m = CGLSTM(11, 32)
    x = torch.randn(64, 32, 11)
    g_last = torch.autograd.grad(m.forward_last(x)[0].square().sum(), list(m.parameters()))
    g_full = torch.autograd.grad(m(x)[0][:, -1].square().sum(), list(m.parameters()))
    for a, b in zip(g_last, g_full, strict=True):
        torch.testing.assert_close(a, b)


def test_a_build_lock_left_by_a_killed_process_does_not_hang_the_next_load(monkeypatch,
                                                                              tmp_path):
    """Torch's ``lock`` file, left by a process killed mid-build, made every later load wait
    forever; and each checkout's own source path made checkouts rebuild each other's kernel.
    Under the folder's ``flock`` the stale file goes, and the kernel builds from a copy of its
    source inside the (content-keyed) folder."""
    from torch.utils import cpp_extension

    from thesis_lib.models import cosine_gate

    seen = {}

    def load(name, sources, build_directory, **kwargs):
        folder = Path(build_directory)
        seen.update(lock=(folder / "lock").exists(), sources=sources, folder=folder)
        return "the kernels"

    monkeypatch.setenv(cosine_gate.EXTENSIONS_DIR_ENV, str(tmp_path))
    monkeypatch.setattr(cpp_extension, "load", load)
    folder = cosine_gate.extension_dir()
    folder.mkdir(parents=True)
    (folder / "lock").touch()  # what a build killed with -9 leaves
    cosine_gate.fused_kernels.cache_clear()
    try:
        assert cosine_gate.fused_kernels() == "the kernels"
    finally:
        cosine_gate.fused_kernels.cache_clear()
    assert seen["lock"] is False and not (folder / "lock").exists()
    assert seen["sources"] == [str(folder / cosine_gate.SOURCE.name)]
    assert (folder / cosine_gate.SOURCE.name).read_bytes() == cosine_gate.SOURCE.read_bytes()
    digest = hashlib.sha256(cosine_gate.SOURCE.read_bytes()).hexdigest()[:12]
    assert folder.name.endswith(digest) and folder.parent == tmp_path
