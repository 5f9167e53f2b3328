"""The two recurrent cells of the RSSM compared in thesis §7.3.4 (Figure 7.4).

Both step one time step at a time and share one face, so the RSSM is cell-agnostic:
``state_size``, ``output_size`` (= hidden size H), ``initial_state(batch, device)`` (zeros)
and ``forward(x, state) -> (output, new_state)``. The RSSM's deterministic feature is the
``output``; the ``state`` is what recurs.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn


class LayerNormGRUCell(nn.Module):
    """DreamerV3's GRU: one ``Linear([x, h] → 3H)`` with LayerNorm on the pre-activations,
    candidate ``tanh(reset · cand)`` and an update gate biased by −1 (towards keeping h), as
    in the reference code and the common PyTorch ports. State = output = ``h`` ``[B, H]``."""

    def __init__(self, input_size: int, hidden_size: int, update_bias: float = -1.0):
        super().__init__()
        self.input_size, self.hidden_size = input_size, hidden_size
        self.state_size = self.output_size = hidden_size
        self.update_bias = update_bias
        self.linear = nn.Linear(input_size + hidden_size, 3 * hidden_size, bias=False)
        self.norm = nn.LayerNorm(3 * hidden_size, eps=1e-3)

    def initial_state(self, batch: int, device: torch.device | str = "cpu") -> Tensor:
        return torch.zeros(batch, self.state_size, device=device)

    def forward(self, x: Tensor, state: Tensor) -> tuple[Tensor, Tensor]:
        reset, cand, update = self.norm(self.linear(torch.cat([x, state], -1))).chunk(3, -1)
        reset = torch.sigmoid(reset)
        cand = torch.tanh(reset * cand)
        update = torch.sigmoid(update + self.update_bias)
        h = update * cand + (1 - update) * state
        return h, h


class LayerNormCGLSTMCell(nn.Module):
    """The causal CGLSTM (thesis Eq. 6.5–6.8, ``thesis_lib.models.CGLSTM``) as a step cell,
    with LayerNorm on the LSTM's gate pre-activations.

    One step, with ``IM = W_M x + b_M``::

        i, f, g, o = LayerNorm(W [x, h_{t-1}]);  f += forget_bias
        c_t = σ(f) c_{t-1} + σ(i) tanh(g);       h_t = σ(o) tanh(c_t)
        g_ic = cos(IM, h_{t-1}),  g_co = cos(IM, h_t)          (over the feature axis)
        h̃ = (IM · g_ic + h_t) · g_co;            y_t = W_o [h̃ ; h_t] · g_co

    The recurrence feeds back the LSTM's own ``(h_t, c_t)``, packed as ``[B, 2H]``; ``y_t``
    ``[B, H]`` is the output (the RSSM's deterministic feature). The forget bias +1 plays
    the part of the GRU's update bias −1 (start by remembering); set it to 0 and replace
    ``norm`` by an identity to recover ``CGLSTM`` exactly (tested)."""

    def __init__(self, input_size: int, hidden_size: int, forget_bias: float = 1.0,
                 eps: float = 1e-8):
        super().__init__()
        self.input_size, self.hidden_size = input_size, hidden_size
        self.state_size, self.output_size = 2 * hidden_size, hidden_size
        self.forget_bias, self.eps = forget_bias, eps
        self.linear = nn.Linear(input_size + hidden_size, 4 * hidden_size, bias=False)
        self.norm: nn.Module = nn.LayerNorm(4 * hidden_size, eps=1e-3)
        self.input_map = nn.Linear(input_size, hidden_size)  # W_M, b_M
        self.out = nn.Linear(2 * hidden_size, hidden_size)  # W_o on [h̃ ; h]

    def initial_state(self, batch: int, device: torch.device | str = "cpu") -> Tensor:
        return torch.zeros(batch, self.state_size, device=device)

    def forward(self, x: Tensor, state: Tensor) -> tuple[Tensor, Tensor]:
        h_prev, c_prev = state.chunk(2, -1)
        i, f, g, o = self.norm(self.linear(torch.cat([x, h_prev], -1))).chunk(4, -1)
        c = torch.sigmoid(f + self.forget_bias) * c_prev + torch.sigmoid(i) * torch.tanh(g)
        h = torch.sigmoid(o) * torch.tanh(c)
        im = self.input_map(x)
        g_ic = F.cosine_similarity(im, h_prev, dim=-1, eps=self.eps).unsqueeze(-1)
        g_co = F.cosine_similarity(im, h, dim=-1, eps=self.eps).unsqueeze(-1)
        h_tilde = (im * g_ic + h) * g_co
        y = self.out(torch.cat([h_tilde, h], -1)) * g_co
        return y, torch.cat([h, c], -1)


CELLS: dict[str, type[nn.Module]] = {"gru": LayerNormGRUCell, "cglstm": LayerNormCGLSTMCell}


def make_cell(name: str, input_size: int, hidden_size: int) -> nn.Module:
    """The RSSM cell called ``name`` (``"gru"`` or ``"cglstm"``); a clear error otherwise."""
    if name not in CELLS:
        raise ValueError(f"unknown cell {name!r}; valid: {', '.join(CELLS)}")
    return CELLS[name](input_size, hidden_size)
