"""The one interface every sequence model shares.

``forward(x, state=None) -> (y, state)`` maps a batch of sequences ``x [B, T, input_size]``
to per-step outputs ``y [B, T, output_size]`` and the final recurrent state. Models that can
run one step at a time (``steppable``) also offer ``step(x_t, state) -> (y_t, state)``,
which is what autoregressive rollouts, the SAC predictor and the RSSM need; running
``step`` over a sequence gives exactly ``forward``'s outputs (tested).

``causal`` says whether ``y[:, t]`` depends on ``x[:, :t+1]`` only. Two of the author's
layers are not causal (see :mod:`thesis_lib.models.cglstm`); :func:`future_leak` measures it.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import Tensor, nn

#: How a model's weights start: ``"author"``, as the author's code starts them (the
#: default), or ``"workbook"``, the workbook's earlier start (mostly PyTorch's defaults).
#: Only the layers whose start differs between the two take the choice.
INITS = ("author", "workbook")


def check_init(init: str) -> str:
    if init not in INITS:
        raise ValueError(f"unknown init {init!r}; valid: {', '.join(INITS)}")
    return init


class SequenceModel(nn.Module):
    """Base class: subclasses set the sizes and flags and implement ``forward``."""

    input_size: int
    output_size: int
    causal: bool = True
    steppable: bool = False

    def check_input(self, x: Tensor) -> None:
        if x.dim() != 3 or x.shape[-1] != self.input_size:
            raise ValueError(
                f"{type(self).__name__} expects input [batch, time, {self.input_size}], got "
                f"{list(x.shape)}; reshape the sequence or build the model with "
                f"input_size={x.shape[-1] if x.dim() else '?'}"
            )

    def forward_last(self, x: Tensor, state: Any = None) -> tuple[Tensor, Any]:
        """The last step's output ``[B, output_size]`` and the final state: what a
        many-to-one head reads. The same values as ``forward(x, state)[0][:, -1]``; a model
        whose per-step outputs cost more than their recurrence computes less (CGLSTM)."""
        y, state = self(x, state)
        return y[:, -1], state

    def step(self, x_t: Tensor, state: Any = None) -> tuple[Tensor, Any]:
        if not self.steppable:
            raise TypeError(f"{type(self).__name__} sees the whole sequence at once and has "
                            "no step(); use a recurrent model (lstm, gru, rau, cglstm cell)")
        y, state = self(x_t.unsqueeze(1), state)
        return y[:, 0], state


def shift_right(h: Tensor) -> Tensor:
    """``h`` one step later in time: zeros at t = 0, ``h[:, t-1]`` at t (no copy of h)."""
    return torch.cat([torch.zeros_like(h[:, :1]), h[:, :-1]], dim=1)


def count_parameters(model: nn.Module) -> int:
    """Trainable parameters, as the thesis' Tables 6.1 and 6.3 count them."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad)


def count_used_parameters(model: nn.Module, example: Tensor) -> int:
    """Trainable parameters that a forward/backward pass on ``example`` actually reaches.

    Smaller than :func:`count_parameters` when a model registers layers it never calls
    (the author's RAU and Transformer do; the thesis' counts include them)."""
    model.zero_grad(set_to_none=True)
    out = model(example)
    out = out[0] if isinstance(out, tuple) else out
    out.float().sum().backward()
    used = sum(p.numel() for p in model.parameters() if p.requires_grad and p.grad is not None)
    model.zero_grad(set_to_none=True)
    return used


@torch.no_grad()
def future_leak(model: SequenceModel, steps: int = 20, batch: int = 4, seed: int = 0
                ) -> Tensor:
    """How much each output step moves when only the *last* input step changes.

    Returns ``[steps]``: the mean absolute change of ``y[:, t]`` after perturbing
    ``x[:, -1]``. For a causal model every entry but the last is exactly 0."""
    g = torch.Generator().manual_seed(seed)
    was_training = model.training
    model.eval()
    x = torch.randn(batch, steps, model.input_size, generator=g)
    x2 = x.clone()
    x2[:, -1] += torch.randn(batch, model.input_size, generator=g)
    y1 = model(x)[0]
    y2 = model(x2)[0]
    model.train(was_training)
    return (y1 - y2).abs().mean(dim=(0, 2))
