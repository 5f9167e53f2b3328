"""Sequence models of chapter 6: CGLSTM (four variants) and its baselines.

Build a bare sequence model with :func:`sequence_model`, put a head on it with
:class:`LastStep` (classification / regression from the last step) or :class:`PerStep`
(a prediction at every step), or get the exact configurations of the thesis' tables with
:func:`table_6_1` and :func:`table_6_3`.
"""

from __future__ import annotations

from typing import Any

from torch import Tensor, nn

from thesis_lib.models.base import (
    INITS,
    SequenceModel,
    check_init,
    count_parameters,
    count_used_parameters,
    future_leak,
)
from thesis_lib.models.cglstm import CGLSTM, CGLSTMFallingBall, CGLSTMFeedback, CGLSTMPublished
from thesis_lib.models.recurrent import GRU, LSTM, RAU
from thesis_lib.models.transformer import EncoderTransformer

MODEL_NAMES = ("lstm", "gru", "rau", "transformer", "cglstm")
CGLSTM_VARIANTS = ("cell", "published", "fallingball", "feedback")
#: How the thesis' tables name each model.
DISPLAY = {"lstm": "LSTM", "gru": "GRU", "rau": "RAU", "transformer": "Encoder Transformer",
           "cglstm": "CGLSTM"}

__all__ = [
    "CGLSTM", "CGLSTM_VARIANTS", "DISPLAY", "GRU", "INITS", "LSTM", "MODEL_NAMES", "RAU",
    "CGLSTMFallingBall", "CGLSTMFeedback", "CGLSTMPublished", "EncoderTransformer",
    "LanguageModel", "LastStep",
    "PerStep", "SequenceModel", "TokenClassifier", "count_parameters", "count_used_parameters",
    "author_start", "future_leak", "sequence_model", "table_6_1", "table_6_3",
]


def _check_name(name: str, variant: str) -> None:
    if name not in MODEL_NAMES:
        raise ValueError(f"unknown model {name!r}; valid: {', '.join(MODEL_NAMES)}")
    if variant not in CGLSTM_VARIANTS:
        raise ValueError(f"unknown CGLSTM variant {variant!r}; valid: "
                         f"{', '.join(CGLSTM_VARIANTS)} (see thesis_lib.models.cglstm)")


def sequence_model(name: str, input_size: int, hidden_size: int, *, variant: str = "cell",
                   **kwargs: Any) -> SequenceModel:
    """A bare model by name; ``variant`` picks the CGLSTM form (ignored for the others)."""
    _check_name(name, variant)
    if name == "lstm":
        return LSTM(input_size, hidden_size, **kwargs)
    if name == "gru":
        return GRU(input_size, hidden_size, **kwargs)
    if name == "rau":
        return RAU(input_size, hidden_size, **kwargs)
    if name == "transformer":
        return EncoderTransformer(input_size, hidden_size, **kwargs)
    cls = {"cell": CGLSTM, "published": CGLSTMPublished, "fallingball": CGLSTMFallingBall,
           "feedback": CGLSTMFeedback}
    return cls[variant](input_size, hidden_size, **kwargs)


class LastStep(nn.Module):
    """A sequence model read out at its last step: ``Linear(H → n_outputs)`` (logits for
    classification, one value for the adding problem)."""

    def __init__(self, body: SequenceModel, n_outputs: int):
        super().__init__()
        self.body, self.head = body, nn.Linear(body.output_size, n_outputs)

    def forward(self, x: Tensor) -> Tensor:
        return self.head(self.body(x)[0][:, -1])


class PerStep(SequenceModel):
    """A sequence model with ``Linear(H → n_outputs)`` at every step (prediction, LM)."""

    def __init__(self, body: SequenceModel, n_outputs: int):
        super().__init__()
        self.body, self.head = body, nn.Linear(body.output_size, n_outputs)
        self.input_size, self.output_size = body.input_size, n_outputs
        self.causal, self.steppable = body.causal, body.steppable

    def forward(self, x: Tensor, state: Any = None) -> tuple[Tensor, Any]:
        h, state = self.body(x, state)
        return self.head(h), state


class TokenClassifier(nn.Module):
    """Token ids ``[B, T]`` → embedding → sequence model → ``Linear`` at the last step (IMDB)."""

    def __init__(self, vocab_size: int, embed_size: int, body: SequenceModel, n_outputs: int):
        super().__init__()
        self.embed = nn.Embedding(vocab_size, embed_size, padding_idx=0)
        self.net = LastStep(body, n_outputs)

    def forward(self, tokens: Tensor) -> Tensor:
        return self.net(self.embed(tokens))


class LanguageModel(nn.Module):
    """Token ids ``[B, T]`` → next-token logits ``[B, T, V]`` (Penn Treebank). Needs a
    causal body: a non-causal one would read the very token it has to predict."""

    def __init__(self, vocab_size: int, embed_size: int, body: SequenceModel):
        super().__init__()
        if not body.causal:
            raise ValueError(f"{type(body).__name__} is not causal: as a language model it "
                             "would see the next token; use variant='cell' for CGLSTM and "
                             "causal=True for the Transformer")
        self.embed = nn.Embedding(vocab_size, embed_size)
        self.net = PerStep(body, vocab_size)

    def forward(self, tokens: Tensor) -> Tensor:
        return self.net(self.embed(tokens))[0]


def table_6_1(name: str, variant: str = "published") -> LastStep:
    """The row-wise MNIST classifier of Table 6.1: 28 inputs, hidden 128, 10 classes."""
    _check_name(name, variant)
    extra = {"unused_output": 28} if name == "transformer" else {}
    return LastStep(sequence_model(name, 28, 128, variant=variant, **extra), 10)


def table_6_3(name: str, init: str = "author") -> SequenceModel:
    """The FallingBall predictor of Table 6.3: (x, y, vy) in and out, hidden 64, 3 layers.

    ``init="author"`` (the default) starts the weights as the author's FallingBall code
    does (CosineGatedLSTM commit c3d474b, ``model.py``): the LSTM's and the GRU's input and
    recurrent weights xavier with zero biases, their output heads xavier with zero bias; the
    Transformer's input and output layers U(-0.1, 0.1) with zero bias, its encoder layers
    PyTorch's start but all copies of one (``nn.TransformerEncoder`` clones the layer it is
    given); the CGLSTM as :class:`CGLSTMFallingBall` says (every ``Linear`` xavier with
    zero bias, random gate weights). ``init="workbook"`` is the workbook's earlier start:
    PyTorch's defaults everywhere but the LSTM's and the CGLSTM's recurrent layers, and
    CGLSTM gate weights of 1. The parameters are the same either way."""
    _check_name(name, "fallingball")
    author = check_init(init) == "author"
    if name == "cglstm":
        return CGLSTMFallingBall(3, 64, 3, num_layers=3, init=init)
    if name == "rau":
        raise ValueError("Table 6.3 has no RAU row; valid: lstm, gru, transformer, cglstm")
    body = {"lstm": lambda: LSTM(3, 64, num_layers=3, xavier=True),
            "gru": lambda: GRU(3, 64, num_layers=3, xavier=author),
            "transformer": lambda: EncoderTransformer(3, 64, num_layers=3, nhead=4,
                                                      causal=True, max_len=120,
                                                      unused_layers=1)}[name]()
    model = PerStep(body, 3)
    return author_start(model) if author else model


def author_start(model: PerStep) -> PerStep:
    """Start a per-step predictor's layers outside its recurrence as the author's FallingBall
    code does (see :func:`table_6_3`): an Encoder Transformer's input and output layers
    U(-0.1, 0.1) with zero bias and its encoder layers copies of the first; any other
    body's output head xavier with zero bias. Returns ``model``, changed in place."""
    if isinstance(model.body, EncoderTransformer):
        model.body.clone_first_layer()
        for layer in (model.body.embed, model.head):
            nn.init.uniform_(layer.weight, -0.1, 0.1)
            nn.init.zeros_(layer.bias)
    else:
        nn.init.xavier_uniform_(model.head.weight)
        nn.init.zeros_(model.head.bias)
    return model
