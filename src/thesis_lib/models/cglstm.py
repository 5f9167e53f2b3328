"""The Cosine-Gated LSTM (thesis §6.2, Eq. 6.5–6.8), in the three forms that exist.

The idea: an LSTM's output is re-weighted by how well it *agrees* with a linear projection
of the input, agreement measured by cosine similarity. With ``IM = W_M x + b_M`` (the input
projected to the hidden size), an input gate ``g_ic = cos(IM, h_prev)`` and an output gate
``g_co = cos(IM, h)`` give

    h̃ = (IM · g_ic + h) · g_co,     y = W_o [h̃ ; h] · g_co.

The gates act on the LSTM's *output*; the recurrence itself is a plain LSTM. What differs
between the three forms is the axis the cosine is taken over, and so whether the layer can
see the future:

- :class:`CGLSTM` (``variant="cell"``, the workbook's default): cosine over the feature
  axis at each step, as the thesis' equations read. Causal and steppable. Its recurrence
  feeds back the LSTM's own ``(h_t, c_t)``, not ``y_t`` — a decision (the equations leave it
  open) that keeps the recurrence a fused ``nn.LSTM`` and makes this variant as fast as the
  published layer; it is fixed across the workbook.
- :class:`CGLSTMPublished` (``variant="published"``): the author's layer behind Tables 6.1
  and 6.8. The cosine runs over the *time* axis, one value per (sequence, feature) for the
  whole sequence, so every output sees every input: **not causal**. Harmless when only the
  last step is classified; a leak of the future in per-step prediction.
- :class:`CGLSTMFallingBall` (``variant="fallingball"``): the author's older layer behind
  Table 6.3: three stacked LSTM layers, sigmoid-squashed cosines against a projection of the
  *final* cell state, learnable gate weights. Also not causal (uses ``c_T`` at every step).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from thesis_lib.models.base import SequenceModel, shift_right

LSTMState = tuple[Tensor, Tensor]


class _CosineGatedLSTM(SequenceModel):
    """Shared body of the ``cell`` and ``published`` variants (same parameters)."""

    cosine_dim: int  # -1: features (causal); 1: time (non-causal)
    eps: float

    def __init__(self, input_size: int, hidden_size: int):
        super().__init__()
        self.input_size, self.hidden_size, self.output_size = input_size, hidden_size, hidden_size
        self.input_map = nn.Linear(input_size, hidden_size)  # W_M, b_M
        self.lstm = nn.LSTM(input_size, hidden_size, batch_first=True)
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
        h0 = state[0][0].unsqueeze(1) if state is not None else torch.zeros_like(h[:, :1])
        h_prev = torch.cat([h0, h[:, :-1]], dim=1)
        return self._gated(x, h, h_prev), (h_n, c_n)


class _CosineGatedOutput(torch.autograd.Function):
    """y = W_o [h̃ ; h] · g_co with h̃ = (IM · g_ic + h) · g_co, the gates cosines over
    features against h (g_co) and the previous h (g_ic). Fused forward and a hand-written
    backward: the same values and gradients as autograd on the plain formula (tested with
    gradcheck), in about half the passes over memory."""

    @staticmethod
    def forward(ctx, im: Tensor, h: Tensor, h0: Tensor, w1: Tensor, w2: Tensor, b: Tensor,
                eps: float) -> Tensor:
        hp = torch.cat([h0, h[:, :-1]], dim=1)
        a = torch.linalg.vector_norm(im, dim=-1, keepdim=True)
        nb = torch.linalg.vector_norm(h, dim=-1, keepdim=True)
        c = torch.cat([torch.linalg.vector_norm(h0, dim=-1, keepdim=True), nb[:, :-1]], dim=1)
        d_co = torch.linalg.vecdot(im, h, dim=-1).unsqueeze(-1)
        d_ic = torch.linalg.vecdot(im, hp, dim=-1).unsqueeze(-1)
        den_co, den_ic = a * nb, a * c
        m_co, m_ic = den_co > eps, den_ic > eps
        g_co = d_co / den_co.clamp_min(eps)
        g_ic = d_ic / den_ic.clamp_min(eps)
        u = torch.addcmul(h, im, g_ic)
        ht = u * g_co
        shape = h.shape
        z = torch.addmm(b, ht.reshape(-1, shape[-1]), w1.t())
        z = z.addmm_(h.reshape(-1, shape[-1]), w2.t()).view(shape)
        ctx.save_for_backward(im, h, hp, a, nb, c, den_co, den_ic, m_co, m_ic, g_co, g_ic,
                              u, ht, z, w1, w2)
        ctx.eps = eps
        return z * g_co

    @staticmethod
    def backward(ctx, gy: Tensor):
        (im, h, hp, a, nb, c, den_co, den_ic, m_co, m_ic, g_co, g_ic, u, ht, z, w1,
         w2) = ctx.saved_tensors
        eps, H = ctx.eps, h.shape[-1]
        gz = gy * g_co
        s_co = torch.linalg.vecdot(gy, z, dim=-1).unsqueeze(-1)
        gz2 = gz.reshape(-1, H)
        gw1 = gz2.t() @ ht.reshape(-1, H)
        gw2 = gz2.t() @ h.reshape(-1, H)
        gb = gz2.sum(0)
        ght = (gz2 @ w1).view_as(h)
        gh = (gz2 @ w2).view_as(h)
        s_co = s_co + torch.linalg.vecdot(ght, u, dim=-1).unsqueeze(-1)
        gu = ght * g_co
        gh += gu
        s_ic = torch.linalg.vecdot(gu, im, dim=-1).unsqueeze(-1)
        # Where a vector is (near) zero its gate is held at ~0 and passes no gradient.
        k_co = torch.where(m_co, s_co / den_co.clamp_min(eps), 0.0)
        k_ic = torch.where(m_ic, s_ic / den_ic.clamp_min(eps), 0.0)
        r_co = torch.where(m_co, s_co * g_co, 0.0)
        r_ic = torch.where(m_ic, s_ic * g_ic, 0.0)
        a2 = (a * a).clamp_min(1e-30)
        gim = gu * g_ic
        gim.addcmul_(h, k_co).addcmul_(hp, k_ic).addcmul_(im, -(r_co + r_ic) / a2)
        gh.addcmul_(im, k_co).addcmul_(h, -r_co / (nb * nb).clamp_min(1e-30))
        ghp = torch.addcmul(im * k_ic, hp, -r_ic / (c * c).clamp_min(1e-30))
        gh[:, :-1] += ghp[:, 1:]
        return gim, gh, ghp[:, :1], gw1, gw2, gb, None


class CGLSTM(_CosineGatedLSTM):
    """Causal CGLSTM: cosine gates over the feature axis, per step (``variant="cell"``).

    State ``(h, c)`` is the LSTM's, each ``[1, B, H]`` as ``nn.LSTM`` uses. Everything after
    the fused LSTM runs in one autograd function with a hand-written backward (same values
    and gradients as the plain formula in ``_CosineGatedLSTM``, tested), which is what
    keeps this variant near ``nn.LSTM``'s speed."""

    cosine_dim, eps = -1, 1e-8
    causal, steppable = True, True

    def forward(self, x: Tensor, state: LSTMState | None = None) -> tuple[Tensor, LSTMState]:
        self.check_input(x)
        h, (h_n, c_n) = self.lstm(x, state)
        h0 = state[0][0].unsqueeze(1) if state is not None else torch.zeros_like(h[:, :1])
        w, n = self.out.weight, self.hidden_size
        y = _CosineGatedOutput.apply(self.input_map(x), h, h0, w[:, :n], w[:, n:],
                                     self.out.bias, self.eps)
        return y, (h_n, c_n)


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
    layers). Not causal: every step is gated against the final cell state ``c_T``."""

    causal, steppable = False, False

    def __init__(self, input_size: int = 3, hidden_size: int = 64, output_size: int = 3,
                 num_layers: int = 3):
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

    def forward(self, x: Tensor, state: LSTMState | None = None) -> tuple[Tensor, LSTMState]:
        self.check_input(x)
        im = self.input_map(x)
        h, (h_n, c_n) = self.lstm(im, state)
        c_bar = self.cell_map(c_n.mean(dim=0)).unsqueeze(1)  # [B, 1, H], from c_T
        g_ic = torch.sigmoid(F.cosine_similarity(im, c_bar, dim=-1, eps=1e-6)).unsqueeze(-1)
        g_co = torch.sigmoid(F.cosine_similarity(h, c_bar, dim=-1, eps=1e-6)).unsqueeze(-1)
        gated = h * g_ic * self.w_ic * g_co * self.w_co
        return self.out(torch.cat([h, gated], dim=-1)), (h_n, c_n)
