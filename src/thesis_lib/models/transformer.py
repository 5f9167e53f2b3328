"""The Encoder Transformer baselines (thesis §6.3, Tables 6.1 and 6.3).

Two configurations, as the author built them:

- Table 6.1 (row-wise MNIST): ``Linear(28→128)``, one encoder layer (ff 2048, dropout 0),
  **no positional encoding and no mask** — so it is order-blind apart from what the
  classifier's choice of the last step gives it, and not causal. An unused
  ``Linear(128→28)`` is registered (counted in the table's 601,638).
- Table 6.3 (FallingBall): ``Linear(3→64)``, sinusoidal positional encoding, a causal mask,
  three encoder layers (nhead 4, ff 2048, dropout 0), plus one registered-but-unused encoder
  layer (counted in the table's 1,125,059).
"""

from __future__ import annotations

import math

import torch
from torch import Tensor, nn

from thesis_lib.models.base import SequenceModel


def sinusoidal_encoding(max_len: int, d_model: int) -> Tensor:
    """The fixed sine/cosine position table of Vaswani et al., ``[max_len, d_model]``."""
    pos = torch.arange(max_len).unsqueeze(1)
    div = torch.exp(torch.arange(0, d_model, 2) * (-math.log(10000.0) / d_model))
    pe = torch.zeros(max_len, d_model)
    pe[:, 0::2], pe[:, 1::2] = torch.sin(pos * div), torch.cos(pos * div)
    return pe


class EncoderTransformer(SequenceModel):
    steppable = False

    def __init__(self, input_size: int, d_model: int, num_layers: int = 1, nhead: int = 4,
                 dim_feedforward: int = 2048, causal: bool = False, max_len: int | None = None,
                 unused_layers: int = 0, unused_output: int | None = None):
        super().__init__()
        self.input_size, self.hidden_size, self.output_size = input_size, d_model, d_model
        self.causal = causal
        self.embed = nn.Linear(input_size, d_model)
        if max_len is not None:
            self.register_buffer("pe", sinusoidal_encoding(max_len, d_model), persistent=False)
        else:
            self.pe = None

        def layer() -> nn.TransformerEncoderLayer:
            return nn.TransformerEncoderLayer(d_model, nhead, dim_feedforward, dropout=0.0,
                                              batch_first=True)

        self.layers = nn.ModuleList(layer() for _ in range(num_layers))
        # Registered but never called, as in the author's code (the thesis counts them).
        self.unused_layers = nn.ModuleList(layer() for _ in range(unused_layers))
        self.unused_output = nn.Linear(d_model, unused_output) if unused_output else None

    @torch.no_grad()
    def clone_first_layer(self) -> None:
        """Start every encoder layer, the unused ones too, as a copy of the first:
        ``nn.TransformerEncoder`` starts the author's FallingBall stack so, as copies of the
        one layer it is given (and keeps that one registered)."""
        first = self.layers[0].state_dict()
        for layer in [*self.layers[1:], *self.unused_layers]:
            layer.load_state_dict(first)

    def forward(self, x: Tensor, state: None = None) -> tuple[Tensor, None]:
        self.check_input(x)
        h = self.embed(x)
        if self.pe is not None:
            if x.shape[1] > self.pe.shape[0]:
                raise ValueError(f"sequence of {x.shape[1]} steps exceeds the positional "
                                 f"table's max_len={self.pe.shape[0]}")
            h = h + self.pe[: x.shape[1]]
        mask = (nn.Transformer.generate_square_subsequent_mask(x.shape[1], device=x.device)
                if self.causal else None)
        for layer in self.layers:
            h = layer(h, src_mask=mask, is_causal=self.causal)
        return h, None
