"""The LSTM world model (thesis §2.6, §5.2; spec: agents.md): ``LSTM(state + action → 256)``
then ``Linear(256 → state)``, the next state from a window of (state, action) pairs.

The state is the VAE latent in chapter 5 and the observation itself in the §2.6 grid.
Actions enter one-hot (the thesis' reading; the author's code used 2-D vectors). The
model is steppable with its ``(h, c)`` state, which the chapter-5 agents read (``h`` is
the "hidden state" input of the WM agent) and recurse (2StepAhead, MASPM).
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

State = tuple[Tensor, Tensor]


class LSTMWorldModel(nn.Module):
    def __init__(self, state_size: int, action_size: int = 4, hidden: int = 256):
        super().__init__()
        self.state_size, self.action_size, self.hidden = state_size, action_size, hidden
        self.lstm = nn.LSTM(state_size + action_size, hidden, batch_first=True)
        self.head = nn.Linear(hidden, state_size)

    def forward(self, x: Tensor, state: State | None = None) -> Tensor:
        """``x`` ``[B, T, state + action]`` → the predicted next state at every step
        ``[B, T, state]`` (teacher-forced training reads all of them)."""
        out, _ = self.lstm(x, state)
        return self.head(out)

    def step(self, s: Tensor, a: Tensor, state: State | None = None
             ) -> tuple[Tensor, State]:
        """One step: ``s`` ``[B, state]``, one-hot ``a`` ``[B, action]`` → next state and
        the LSTM's ``(h, c)`` (each ``[1, B, hidden]``)."""
        out, new = self.lstm(torch.cat([s, a], dim=-1)[:, None], state)
        return self.head(out[:, 0]), new
