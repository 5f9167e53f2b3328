"""The recurrent baselines: LSTM, GRU and the RAU (thesis §6.3, Tables 6.1 and 6.3).

:class:`LSTM` and :class:`GRU` wrap PyTorch's fused layers behind the workbook's interface.
:class:`RAU` is the author's Recurrent Attention Unit: a GRU whose output gets an attention
term computed from the current input and the previous GRU output,
``a = softmax(tanh(W_c [x_t ; h_{t-1}]))`` over features and ``ĥ = tanh(W_h [x_t ; h_{t-1}]) · a``,
added to the output but not fed back into the recurrence.

Stacked layers (``num_layers``) stack the GRU, as the author's layer does; the attention
add-on reads the top layer's outputs.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from thesis_lib.models.base import SequenceModel, check_init


class _Fused(SequenceModel):
    causal, steppable = True, True
    rnn: nn.LSTM | nn.GRU

    def _xavier(self) -> None:
        """Xavier input and recurrent weights, zero biases (the author's FallingBall start)."""
        for name, p in self.rnn.named_parameters():
            (nn.init.xavier_uniform_ if name.startswith("weight") else nn.init.zeros_)(p)

    def forward(self, x: Tensor, state=None):
        self.check_input(x)
        return self.rnn(x, state)


class LSTM(_Fused):
    """``nn.LSTM`` (batch first). ``xavier=True`` gives the author's FallingBall init:
    xavier input and recurrent weights, zero biases."""

    def __init__(self, input_size: int, hidden_size: int, num_layers: int = 1,
                 xavier: bool = False):
        super().__init__()
        self.input_size, self.hidden_size, self.output_size = input_size, hidden_size, hidden_size
        self.rnn = nn.LSTM(input_size, hidden_size, num_layers=num_layers, batch_first=True)
        if xavier:
            self._xavier()


class GRU(_Fused):
    """``nn.GRU`` (batch first). ``xavier=True`` gives the author's FallingBall init:
    xavier input and recurrent weights, zero biases."""

    def __init__(self, input_size: int, hidden_size: int, num_layers: int = 1,
                 xavier: bool = False):
        super().__init__()
        self.input_size, self.hidden_size, self.output_size = input_size, hidden_size, hidden_size
        self.rnn = nn.GRU(input_size, hidden_size, num_layers=num_layers, batch_first=True)
        if xavier:
            self._xavier()


class RAU(SequenceModel):
    """GRU + a non-recurrent attention add-on (the author's RAU layer).

    ``unused_projection=True`` registers the ``Linear(I→H)`` the author's layer carries but
    never calls; Table 6.1's count (105,866) includes it.

    ``init="author"`` starts the attention biases ``b_c`` and ``b_h`` at zero, as the
    author's layer does (its weights start as ``nn.Linear``'s do in both); ``"workbook"``
    keeps ``nn.Linear``'s random biases, the workbook's earlier start."""

    causal, steppable = True, True

    def __init__(self, input_size: int, hidden_size: int, num_layers: int = 1,
                 unused_projection: bool = True, init: str = "author"):
        super().__init__()
        self.input_size, self.hidden_size, self.output_size = input_size, hidden_size, hidden_size
        self.gru = nn.GRU(input_size, hidden_size, num_layers=num_layers, batch_first=True)
        self.attn = nn.Linear(input_size + hidden_size, hidden_size)  # W_c, b_c
        self.cand = nn.Linear(input_size + hidden_size, hidden_size)  # W_h, b_h
        if unused_projection:
            self.unused = nn.Linear(input_size, hidden_size)
        if check_init(init) == "author":
            nn.init.zeros_(self.attn.bias)
            nn.init.zeros_(self.cand.bias)

    def forward(self, x: Tensor, state: Tensor | None = None):
        self.check_input(x)
        h, h_n = self.gru(x, state)
        h0 = state[-1].unsqueeze(1) if state is not None else torch.zeros_like(h[:, :1])
        c = torch.cat([x, torch.cat([h0, h[:, :-1]], dim=1)], dim=-1)
        a = torch.softmax(torch.tanh(self.attn(c)), dim=-1)
        return h + torch.tanh(self.cand(c)) * a, h_n
