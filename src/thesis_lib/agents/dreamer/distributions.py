"""DreamerV3's numerics (Hafner et al. 2023): symlog, two-hot, KL balancing, λ-returns.

Everything here is a pure function of tensors, or a module with nothing but buffers, so
each piece is unit-tested on its own (``tests/agents/dreamer/test_dreamer.py``).
"""

from __future__ import annotations

import torch
from torch import Tensor, nn


def symlog(x: Tensor) -> Tensor:
    """``sign(x) · ln(1 + |x|)``: compresses large magnitudes, identity-like near 0."""
    return torch.sign(x) * torch.log1p(torch.abs(x))


def symexp(x: Tensor) -> Tensor:
    """The inverse of :func:`symlog`: ``sign(x) · (exp|x| − 1)``."""
    return torch.sign(x) * torch.expm1(torch.abs(x))


class TwoHot(nn.Module):
    """A scalar as a categorical over ``bins`` fixed points, equally spaced in symlog space.

    ``encode`` spreads a value over its two neighbouring bins (weights linear in symlog
    space, so ``decode`` of an encoding is exact inside the range); ``decode`` is the
    symexp of the expected bin; ``loss`` is the cross-entropy against the encoding.
    A zero-initialised output layer gives uniform logits, which decode to exactly 0."""

    bins: Tensor

    def __init__(self, num_bins: int = 255, low: float = -20.0, high: float = 20.0):
        super().__init__()
        self.register_buffer("bins", torch.linspace(low, high, num_bins), persistent=False)

    def _neighbours(self, x: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        """The bins either side of ``symlog(x)`` and the weight of the upper one."""
        y = symlog(x).clamp(self.bins[0], self.bins[-1]).unsqueeze(-1)
        above = torch.bucketize(y, self.bins).clamp(1, len(self.bins) - 1)  # bins[above] >= y
        below = above - 1
        lo, hi = self.bins[below], self.bins[above]
        return below, above, (y - lo) / (hi - lo)

    def encode(self, x: Tensor) -> Tensor:
        """``x [...]`` → probabilities ``[..., num_bins]`` (values beyond the range clip)."""
        below, above, w_hi = self._neighbours(x)
        probs = x.new_zeros(*x.shape, len(self.bins)).scatter_(-1, below, 1 - w_hi)
        return probs.scatter_add_(-1, above, w_hi)

    def decode(self, logits: Tensor) -> Tensor:
        """Logits ``[..., num_bins]`` → the predicted value ``[...]``."""
        return symexp(logits.softmax(-1) @ self.bins)

    def log_likelihood(self, log_probs: Tensor, target: Tensor) -> Tensor:
        """``Σ twohot(target) · log_probs``, one value per element (two gathers: the dense
        encoding is never built)."""
        below, above, w_hi = self._neighbours(target.detach())
        return ((1 - w_hi) * log_probs.gather(-1, below)
                + w_hi * log_probs.gather(-1, above)).squeeze(-1)

    def loss(self, logits: Tensor, target: Tensor) -> Tensor:
        """Cross-entropy ``−Σ twohot(target) · log softmax(logits)``, one value per element."""
        return -self.log_likelihood(logits.log_softmax(-1), target)


class ReturnNormalizer(nn.Module):
    """EMA (``rate``) of the 5th and 95th percentile of λ-returns; scale ``max(1, P95 − P5)``.

    As the paper's code (``Moments``), both estimates start at 0 with no bias correction.
    They are buffers, so they travel with the owning module's ``state_dict``."""

    low: Tensor
    high: Tensor

    def __init__(self, rate: float = 0.01, low_q: float = 0.05, high_q: float = 0.95):
        super().__init__()
        self.rate, self.low_q, self.high_q = rate, low_q, high_q
        self.register_buffer("low", torch.zeros(()))
        self.register_buffer("high", torch.zeros(()))

    @torch.no_grad()
    def update(self, returns: Tensor) -> None:
        x = returns.detach().flatten().float()
        self.low.lerp_(torch.quantile(x, self.low_q), self.rate)
        self.high.lerp_(torch.quantile(x, self.high_q), self.rate)

    def scale(self) -> Tensor:
        """``max(1, P95 − P5)``: returns are divided by it, never amplified."""
        return torch.clamp(self.high - self.low, min=1.0)


def lambda_returns(rewards: Tensor, continues: Tensor, values: Tensor, bootstrap: Tensor,
                   lam: float = 0.95, gamma: float = 0.997) -> Tensor:
    """λ-returns ``R_0..R_{T-1}`` along the leading (time) axis of a trajectory s_0..s_T.

    Indexing, for ``t = 0..T-1``: ``values[t] = v(s_t)``; ``rewards[t]`` is the reward of
    the transition ``s_t → s_{t+1}`` (in Dreamer, predicted from ``s_{t+1}``);
    ``continues[t]`` is the probability that ``s_{t+1}`` is not terminal; ``bootstrap =
    v(s_T)``. Then, with ``R_T = v(s_T)``,

        R_t = rewards[t] + γ · continues[t] · ((1 − λ) · v(s_{t+1}) + λ · R_{t+1}).
    """
    next_values = torch.cat([values[1:], bootstrap.unsqueeze(0)], 0)
    disc = gamma * continues
    out, ret = [], bootstrap
    for t in reversed(range(rewards.shape[0])):
        ret = rewards[t] + disc[t] * ((1 - lam) * next_values[t] + lam * ret)
        out.append(ret)
    return torch.stack(out[::-1], 0)


def unimix(logits: Tensor, mix: float = 0.01) -> Tensor:
    """Log-probabilities of ``(1 − mix) · softmax(logits) + mix / K`` over the last axis:
    no class is ever impossible, which keeps KL terms and log-probs finite."""
    if mix <= 0:
        return logits.log_softmax(-1)
    e = (logits - logits.detach().amax(-1, keepdim=True)).exp()  # torch's CPU softmax is
    probs = e / e.sum(-1, keepdim=True)  # several times slower on short axes like these
    return ((1 - mix) * probs + mix / logits.shape[-1]).log()


def sample_onehot(logits: Tensor, generator: torch.Generator | None = None,
                  mode: bool = False, normalized: bool = False) -> Tensor:
    """A one-hot sample of the categorical(s) ``logits [..., K]`` (the argmax if ``mode``),
    with straight-through gradients: the value is the one-hot, the gradient that of the
    probabilities. ``normalized``: ``logits`` are already log-probabilities (as
    :func:`unimix` returns), so ``exp`` replaces the softmax."""
    probs = logits.exp() if normalized else logits.softmax(-1)
    if mode:
        index = probs.argmax(-1, keepdim=True)
    else:  # inverse-CDF draw: cheaper than torch.multinomial for many small categoricals
        u = torch.rand(*probs.shape[:-1], 1, generator=generator, device=probs.device)
        index = (probs.cumsum(-1) < u).sum(-1, keepdim=True).clamp(max=probs.shape[-1] - 1)
    onehot = torch.zeros_like(probs).scatter_(-1, index, 1.0)
    return onehot + probs - probs.detach()


def kl_loss(post_logits: Tensor, prior_logits: Tensor, dyn: float = 1.0, rep: float = 0.1,
            free_bits: float = 1.0) -> tuple[Tensor, Tensor]:
    """KL balancing with free bits, for latents ``[..., groups, classes]``.

    ``dyn · max(free_bits, KL(sg(post) ‖ prior)) + rep · max(free_bits, KL(post ‖ sg(prior)))``
    with each KL summed over the groups (one value per time step, as the paper). Below
    ``free_bits`` a term is constant, so its gradient is zero. Returns the loss and the raw
    KL, both of shape ``[...]`` (the batch dimensions)."""
    def kl(p: Tensor, q: Tensor) -> Tensor:
        lp, lq = p.log_softmax(-1), q.log_softmax(-1)
        return (lp.exp() * (lp - lq)).sum((-2, -1))

    dyn_kl = kl(post_logits.detach(), prior_logits)
    rep_kl = kl(post_logits, prior_logits.detach())
    loss = dyn * dyn_kl.clamp(min=free_bits) + rep * rep_kl.clamp(min=free_bits)
    return loss, dyn_kl.detach()
