"""The Cosine-Gated LSTM (thesis §6.2, Eq. 6.5–6.8), in the forms that exist and one more.

The idea: an LSTM's output is re-weighted by how well it *agrees* with a linear projection
of the input, agreement measured by cosine similarity. With ``IM = W_M x + b_M`` (the input
projected to the hidden size), an input gate ``g_ic = cos(IM, h_prev)`` and an output gate
``g_co = cos(IM, h)`` give

    h̃ = (IM · g_ic + h) · g_co,     y = W_o [h̃ ; h] · g_co.

In the author's code the gates act on the LSTM's *output* and the recurrence itself is a
plain LSTM. What differs between the forms is the axis the cosine is taken over (and so
whether the layer can see the future) and, in one, what the recurrence carries:

- :class:`CGLSTM` (``variant="cell"``, the workbook's default): cosine over the feature
  axis at each step, as the thesis' equations read. Causal and steppable. Its recurrence
  feeds back the LSTM's own ``(h_t, c_t)``, as the author's code does, not the gated state:
  that keeps the recurrence a fused ``nn.LSTM`` and this variant as fast as the published
  layer.
- :class:`CGLSTMFeedback` (``variant="feedback"``): the other reading of Eq. 6.8, where the
  gated state is "the updated hidden state": ``h_t = tanh(g_co · (g_ic · I_M + h_t^LSTM))``
  is what the next step's LSTM and gate read. Causal and steppable, same parameters as
  ``cell``, but the recurrence is no longer a plain LSTM, so it runs step by step in Python
  (slower; the Table 6.7 notebook measures how much and compares the two readings).
- :class:`CGLSTMPublished` (``variant="published"``): the author's layer behind Tables 6.1
  and 6.8. The cosine runs over the *time* axis, one value per (sequence, feature) for the
  whole sequence, so every output sees every input: **not causal**. Harmless when only the
  last step is classified; a leak of the future in per-step prediction.
- :class:`CGLSTMFallingBall` (``variant="fallingball"``): the author's older layer behind
  Table 6.3: three stacked LSTM layers, sigmoid-squashed cosines against a projection of the
  *final* cell state, learnable gate weights. Also not causal (uses ``c_T`` at every step).

The ``cell`` and ``published`` variants stack their LSTM with ``num_layers`` (the author's
IMDB model has two); the gates read the input and the top layer's outputs.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from thesis_lib.models.base import SequenceModel, check_init, shift_right
from thesis_lib.models.cosine_gate import cosine_gated_output

LSTMState = tuple[Tensor, Tensor]
#: ``CGLSTM.forward_last`` gates at least this many rows (steps × batch), and at least two
#: steps: fewer rows take other BLAS and kernel paths, whose last bits differ from the
#: whole sequence's (tests/models/test_models.py checks the values are bit for bit the same).
LAST_ROWS = 8


class _CosineGatedLSTM(SequenceModel):
    """Shared body of the ``cell`` and ``published`` variants (same parameters)."""

    cosine_dim: int  # -1: features (causal); 1: time (non-causal)
    eps: float

    def __init__(self, input_size: int, hidden_size: int, num_layers: int = 1):
        super().__init__()
        self.input_size, self.hidden_size, self.output_size = input_size, hidden_size, hidden_size
        self.input_map = nn.Linear(input_size, hidden_size)  # W_M, b_M
        self.lstm = nn.LSTM(input_size, hidden_size, num_layers=num_layers, batch_first=True)
        self.out = nn.Linear(2 * hidden_size, hidden_size)  # W_o on [h̃ ; h]

    def _gate(self, im: Tensor, other: Tensor) -> Tensor:
        g = F.cosine_similarity(im, other, dim=self.cosine_dim, eps=self.eps)
        return g.unsqueeze(self.cosine_dim)  # broadcast back over the reduced axis

    def _gated(self, x: Tensor, h: Tensor, h_prev: Tensor) -> Tensor:
        im = self.input_map(x)
        g_ic, g_co = self._gate(im, h_prev), self._gate(im, h)
        h_tilde = (im * g_ic + h) * g_co
        return self.out(torch.cat([h_tilde, h], dim=-1)) * g_co

    def forward(self, x: Tensor, state: LSTMState | None = None) -> tuple[Tensor, LSTMState]:
        self.check_input(x)
        h, (h_n, c_n) = self.lstm(x, state)
        h0 = state[0][-1].unsqueeze(1) if state is not None else torch.zeros_like(h[:, :1])
        h_prev = torch.cat([h0, h[:, :-1]], dim=1)
        return self._gated(x, h, h_prev), (h_n, c_n)


class CGLSTM(_CosineGatedLSTM):
    """Causal CGLSTM: cosine gates over the feature axis, per step (``variant="cell"``).

    State ``(h, c)`` is the LSTM's, each ``[layers, B, H]`` as ``nn.LSTM`` uses. Everything
    after the fused LSTM runs in :func:`~thesis_lib.models.cosine_gate.cosine_gated_output`
    (C++ kernels on CPU, a hand-written backward elsewhere; same values and gradients as the
    plain formula in ``_CosineGatedLSTM``, tested), which keeps this variant near
    ``nn.LSTM``'s speed. ``fused=False`` forces the PyTorch implementation."""

    cosine_dim, eps = -1, 1e-8
    causal, steppable = True, True
    fused: bool | None = None

    def forward(self, x: Tensor, state: LSTMState | None = None) -> tuple[Tensor, LSTMState]:
        self.check_input(x)
        h, (h_n, c_n) = self.lstm(x, state)
        h0 = state[0][-1] if state is not None else h.new_zeros(h.shape[0], h.shape[2])
        y = cosine_gated_output(x, h, h0, self.input_map, self.out, self.eps, self.fused)
        return y, (h_n, c_n)

    def forward_last(self, x: Tensor, state: LSTMState | None = None
                     ) -> tuple[Tensor, LSTMState]:
        """``forward(x, state)[0][:, -1]`` and the state, with the gates evaluated on the
        last few steps only (the gate of step t reads only ``x_t``, ``h_t`` and ``h_{t-1}``).
        Bit for bit the same value. Its weight gradients sum fewer rows, so in general
        they may differ from ``forward``'s in the last bits; in the look-ahead predictor's
        shapes they are the same (tests/agents/test_predictor.py)."""
        self.check_input(x)
        lstm = self.lstm
        if state is None:  # what nn.LSTM.forward does, less its checks: same numbers
            zeros = x.new_zeros(lstm.num_layers, x.shape[0], lstm.hidden_size)
            state = (zeros, zeros)
        lstm._update_flat_weights()
        h, h_n, c_n = torch.lstm(x, state, lstm._flat_weights, lstm.bias, lstm.num_layers,
                                 lstm.dropout, lstm.training, lstm.bidirectional,
                                 lstm.batch_first)
        b, t = h.shape[0], h.shape[1]
        s = min(t, max(2, -(-LAST_ROWS // b)))
        h0 = h[:, -s - 1] if s < t else state[0][-1]
        y = cosine_gated_output(x[:, -s:], h[:, -s:], h0, self.input_map, self.out, self.eps,
                                self.fused)
        return y[:, -1], (h_n, c_n)


class CGLSTMFeedback(_CosineGatedLSTM):
    """CGLSTM with the gated state fed back (``variant="feedback"``), the thesis' reading
    of "the updated hidden state" (§6.2, Eq. 6.8, with f = tanh). Per step, from the state
    ``(h_{t-1}, c_{t-1})`` where ``h_{t-1}`` is the previous *gated* state:

        h', c_t = LSTM(x_t, h_{t-1}, c_{t-1}),   I_M = W_M x_t + b_M,
        g_ic = cos(I_M, h_{t-1}),   g_co = cos(I_M, h'),
        h_t = tanh(g_co · (g_ic · I_M + h')),   y_t = W_o [h_t ; h'] · g_co.

    The same modules and parameter count as :class:`CGLSTM`; one layer only. State
    ``(h, c)`` as ``nn.LSTM``'s, ``[1, B, H]`` each, ``h`` the gated state."""

    cosine_dim, eps = -1, 1e-8
    causal, steppable = True, True

    def __init__(self, input_size: int, hidden_size: int, num_layers: int = 1):
        if num_layers != 1:
            raise ValueError(f"the feedback CGLSTM has one layer, not {num_layers}; stack "
                             "two with variant='cell' (the author's IMDB model is 'published')")
        super().__init__(input_size, hidden_size)

    def forward(self, x: Tensor, state: LSTMState | None = None) -> tuple[Tensor, LSTMState]:
        self.check_input(x)
        lstm = self.lstm
        b, steps = x.shape[0], x.shape[1]
        if state is None:
            h, c = (x.new_zeros(b, self.hidden_size) for _ in range(2))
        else:
            h, c = state[0][0], state[1][0]
        x_gates = F.linear(x, lstm.weight_ih_l0, lstm.bias_ih_l0 + lstm.bias_hh_l0)
        im = self.input_map(x)
        gated, plain, g_cos = [], [], []
        for t in range(steps):
            i, f, g, o = (x_gates[:, t] + h @ lstm.weight_hh_l0.T).chunk(4, dim=-1)
            c = torch.sigmoid(f) * c + torch.sigmoid(i) * torch.tanh(g)
            h_lstm = torch.sigmoid(o) * torch.tanh(c)
            g_ic = F.cosine_similarity(im[:, t], h, dim=-1, eps=self.eps).unsqueeze(-1)
            g_co = F.cosine_similarity(im[:, t], h_lstm, dim=-1, eps=self.eps).unsqueeze(-1)
            h = torch.tanh(g_co * (g_ic * im[:, t] + h_lstm))
            gated.append(h), plain.append(h_lstm), g_cos.append(g_co)
        y = self.out(torch.cat([torch.stack(gated, 1), torch.stack(plain, 1)], dim=-1))
        return y * torch.stack(g_cos, 1), (h.unsqueeze(0), c.unsqueeze(0))


class CGLSTMPublished(_CosineGatedLSTM):
    """The author's published layer (Tables 6.1/6.8): cosine over *time*. Not causal."""

    cosine_dim, eps = 1, 1e-12
    causal, steppable = False, False

    def forward(self, x: Tensor, state: LSTMState | None = None) -> tuple[Tensor, LSTMState]:
        self.check_input(x)
        h, hc = self.lstm(x, state)
        return self._gated(x, h, shift_right(h)), hc


class CGLSTMFallingBall(SequenceModel):
    """The author's FallingBall layer (Table 6.3; 104,771 parameters at I=O=3, H=64, 3
    layers). Not causal: every step is gated against the final cell state ``c_T``.

    The LSTM starts with xavier input weights, orthogonal recurrent weights and zero
    biases. ``init="author"`` (the default) starts the rest as the author's code does too:
    every ``Linear`` xavier with zero bias, and the gate weights ``w_ic``, ``w_co`` xavier
    (random, near 0). ``init="workbook"`` is the workbook's earlier start: ``nn.Linear``'s
    defaults and gate weights of 1."""

    causal, steppable = False, False

    def __init__(self, input_size: int = 3, hidden_size: int = 64, output_size: int = 3,
                 num_layers: int = 3, init: str = "author"):
        super().__init__()
        self.input_size, self.hidden_size, self.output_size = input_size, hidden_size, output_size
        self.input_map = nn.Linear(input_size, hidden_size)
        self.lstm = nn.LSTM(hidden_size, hidden_size, num_layers=num_layers, batch_first=True)
        self.cell_map = nn.Linear(hidden_size, hidden_size)
        self.w_ic = nn.Parameter(torch.ones(1, 1, hidden_size))
        self.w_co = nn.Parameter(torch.ones(1, 1, hidden_size))
        self.out = nn.Linear(2 * hidden_size, output_size)
        for name, p in self.lstm.named_parameters():
            if name.startswith("weight_ih"):
                nn.init.xavier_uniform_(p)
            elif name.startswith("weight_hh"):
                nn.init.orthogonal_(p)
            else:
                nn.init.zeros_(p)
        if check_init(init) == "author":
            for layer in (self.input_map, self.cell_map, self.out):
                nn.init.xavier_uniform_(layer.weight)
                nn.init.zeros_(layer.bias)
            nn.init.xavier_uniform_(self.w_ic)
            nn.init.xavier_uniform_(self.w_co)

    def forward(self, x: Tensor, state: LSTMState | None = None) -> tuple[Tensor, LSTMState]:
        self.check_input(x)
        im = self.input_map(x)
        h, (h_n, c_n) = self.lstm(im, state)
        c_bar = self.cell_map(c_n.mean(dim=0)).unsqueeze(1)  # [B, 1, H], from c_T
        g_ic = torch.sigmoid(F.cosine_similarity(im, c_bar, dim=-1, eps=1e-6)).unsqueeze(-1)
        g_co = torch.sigmoid(F.cosine_similarity(h, c_bar, dim=-1, eps=1e-6)).unsqueeze(-1)
        gated = h * g_ic * self.w_ic * g_co * self.w_co
        return self.out(torch.cat([h, gated], dim=-1)), (h_n, c_n)
