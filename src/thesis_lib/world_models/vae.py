"""The observation VAE of the chapter-5 world model (thesis §5.2; spec: agents.md).

Encoder ``obs → 256 → 256 → 256 → (μ, log σ²)``, latent 16, decoder
``16 → 256 → 256 → obs``; loss = summed squared reconstruction error + KL to N(0, I).
The author's code passed σ where the log-variance belongs; here the encoder's second head
*is* the log-variance, and ``z = μ + exp(log σ² / 2) · ε``.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn


def _mlp(sizes: list[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for a, b in zip(sizes[:-1], sizes[1:], strict=True):
        layers += [nn.Linear(a, b), nn.ReLU()]
    return nn.Sequential(*layers[:-1])  # no activation after the last layer


class VAE(nn.Module):
    def __init__(self, obs_size: int, latent: int = 16, hidden: int = 256):
        super().__init__()
        self.obs_size, self.latent = obs_size, latent
        self.encoder = nn.Sequential(_mlp([obs_size, hidden, hidden, hidden]), nn.ReLU())
        self.mu = nn.Linear(hidden, latent)
        self.logvar = nn.Linear(hidden, latent)
        self.decoder = _mlp([latent, hidden, hidden, obs_size])

    def encode(self, obs: Tensor) -> tuple[Tensor, Tensor]:
        h = self.encoder(obs)
        return self.mu(h), self.logvar(h)

    def sample(self, mu: Tensor, logvar: Tensor) -> Tensor:
        return mu + torch.exp(0.5 * logvar) * torch.randn_like(mu)

    def decode(self, z: Tensor) -> Tensor:
        return self.decoder(z)

    def forward(self, obs: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        """Reconstruction (from a sampled ``z`` in training, from ``μ`` in eval), μ, log σ²."""
        mu, logvar = self.encode(obs)
        z = self.sample(mu, logvar) if self.training else mu
        return self.decode(z), mu, logvar


def vae_loss(out: tuple[Tensor, Tensor, Tensor], obs: Tensor, beta: float = 1.0) -> Tensor:
    """Per-sample mean of: squared error summed over components + ``beta`` · KL."""
    recon, mu, logvar = out
    rec = ((recon - obs) ** 2).sum(dim=-1)
    kl = -0.5 * (1 + logvar - mu ** 2 - logvar.exp()).sum(dim=-1)
    return (rec + beta * kl).mean()
