"""DreamerV3's actor and critic, learned purely from imagined latent trajectories.

From every replayed posterior state the actor imagines ``horizon`` steps through the RSSM's
prior. With ``s_0`` the replayed state, rewards and continues are predicted from
``s_1..s_H`` and values from ``s_0..s_H``; λ-returns ``R_0..R_{H-1}`` bootstrap from
``v(s_H)``. Each step is weighted by the (stop-gradient) cumulative discount
``w_t = γ^t Π_{k≤t} c_k``, with ``c_0`` the replayed step's true continue flag.

- Critic: two-hot over symlog returns, zero-initialised output, regressed on ``sg(R_t)``
  plus a regulariser towards a slow EMA copy (fraction 0.02 per update); returns use the
  current critic, as the paper.
- Actor: advantage ``(R_t − v(s_t)) / max(1, S)`` with ``S`` the EMA percentile range of
  returns; entropy bonus 3e-4. Discrete actions: one-hot categorical with 1 % unimix and
  REINFORCE. Continuous actions: the paper's bounded Normal (mean ``tanh``, std in
  [0.1, 1]), samples clipped to [-1, 1] (straight-through), trained by backpropagating
  ``R_t`` through the frozen world model (the paper's ``actor_grad_cont: backprop``;
  ``"reinforce"`` is the alternative). The actor always reads stop-gradient features.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Iterator
from contextlib import contextmanager

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from thesis_lib.agents.dreamer.config import DreamerConfig
from thesis_lib.agents.dreamer.distributions import (
    ReturnNormalizer,
    TwoHot,
    lambda_returns,
    sample_onehot,
    unimix,
)
from thesis_lib.agents.dreamer.world_model import WorldModel, mlp


class ActionDist:
    """The actor's distribution at a batch of features: one-hot categorical or Normal."""

    def __init__(self, out: Tensor, discrete: bool, mix: float, min_std: float, max_std: float):
        self.discrete = discrete
        if discrete:
            self.logp = unimix(out, mix)
        else:
            mean, std = out.chunk(2, -1)
            self.mean = torch.tanh(mean)
            self.std = (max_std - min_std) * torch.sigmoid(std + 2.0) + min_std

    def sample(self, generator: torch.Generator | None = None) -> Tensor:
        if self.discrete:
            return sample_onehot(self.logp, generator, normalized=True)
        eps = torch.randn(self.mean.shape, generator=generator, device=self.mean.device)
        a = self.mean + self.std * eps
        return a + (a.clamp(-1.0, 1.0) - a).detach()  # clip the value, keep the gradient

    def mode(self) -> Tensor:
        if self.discrete:
            return F.one_hot(self.logp.argmax(-1), self.logp.shape[-1]).to(self.logp.dtype)
        return self.mean

    def log_prob(self, action: Tensor) -> Tensor:
        if self.discrete:
            return (action * self.logp).sum(-1)
        var = self.std.pow(2)
        lp = -((action - self.mean).pow(2)) / (2 * var) - self.std.log() - 0.5 * math.log(
            2 * math.pi)
        return lp.sum(-1)

    def entropy(self) -> Tensor:
        if self.discrete:
            return -(self.logp.exp() * self.logp).sum(-1)
        return (0.5 + 0.5 * math.log(2 * math.pi) + self.std.log()).sum(-1)


@contextmanager
def frozen(*modules: nn.Module) -> Iterator[None]:
    """Parameters of ``modules`` take no gradient inside the block (gradients still flow
    *through* them, to whatever else requires grad)."""
    params = [p for m in modules for p in m.parameters() if p.requires_grad]
    for p in params:
        p.requires_grad_(False)
    try:
        yield
    finally:
        for p in params:
            p.requires_grad_(True)


class ActorCritic(nn.Module):
    """Actor, critic, slow critic and return normaliser (all in one ``state_dict``)."""

    def __init__(self, feat_size: int, action_size: int, discrete: bool,
                 config: DreamerConfig | None = None):
        super().__init__()
        c = config or DreamerConfig()
        if c.actor_grad_cont not in ("backprop", "reinforce"):
            raise ValueError(f"actor_grad_cont {c.actor_grad_cont!r}; valid: backprop, "
                             "reinforce")
        self.discrete, self.horizon, self.gamma, self.lam = discrete, c.horizon, c.gamma, c.lam
        self.entropy_coef, self.slow_fraction = c.entropy_coef, c.slow_critic_fraction
        self.slowreg, self.mix = c.slowreg, c.unimix
        self.min_std, self.max_std = c.min_std, c.max_std
        self.backprop = not discrete and c.actor_grad_cont == "backprop"
        self.actor = mlp(feat_size, c.units, c.layers,
                         action_size if discrete else 2 * action_size)
        self.critic = mlp(feat_size, c.units, c.layers, c.bins, zero_out=True)
        self.slow_critic = copy.deepcopy(self.critic).requires_grad_(False)
        self.twohot = TwoHot(c.bins)
        self.retnorm = ReturnNormalizer(c.return_ema)

    def dist(self, feat: Tensor) -> ActionDist:
        return ActionDist(self.actor(feat), self.discrete, self.mix, self.min_std, self.max_std)

    def value(self, feat: Tensor, slow: bool = False) -> Tensor:
        return self.twohot.decode((self.slow_critic if slow else self.critic)(feat))

    def imagine(self, wm: WorldModel, start: dict[str, Tensor],
                generator: torch.Generator | None = None
                ) -> tuple[Tensor, Tensor, Tensor]:
        """Roll the prior ``horizon`` steps from ``start`` (``deter``, ``state``, ``z``,
        each ``[N, ...]``) with actions from the actor: features ``[H+1, N, F]`` of
        ``s_0..s_H``, actions ``[H, N, A]`` (``a_t`` taken in ``s_t``) and the actor's
        outputs ``[H, N, ...]`` that drew them (its distribution at the detached
        ``s_0..s_{H-1}``: :meth:`losses` reads the entropy from them, not from a second
        pass of the actor)."""
        deter, state, z = start["deter"], start["state"], start["z"]
        feats, actions, outs = [wm.feat(deter, z)], [], []
        for _ in range(self.horizon):
            out = self.actor(feats[-1].detach())
            action = ActionDist(out, self.discrete, self.mix, self.min_std,
                                self.max_std).sample(generator)
            deter, state = wm.rssm.img_step(state, z, action)
            z = wm.rssm.sample(wm.rssm.prior(deter), generator)
            feats.append(wm.feat(deter, z))
            actions.append(action)
            outs.append(out)
        return torch.stack(feats), torch.stack(actions), torch.stack(outs)

    def losses(self, wm: WorldModel, start: dict[str, Tensor], start_cont: Tensor,
               generator: torch.Generator | None = None
               ) -> tuple[Tensor, Tensor, dict[str, float]]:
        """Actor and critic losses from imagined trajectories starting at ``start``
        (detached posterior latents, ``[N, ...]``) whose true continue flags are
        ``start_cont [N]``.

        With dynamics backprop one pass of the critic over ``s_0..s_H`` serves the returns
        (the actor's gradient flows through it) and the critic's loss (on ``s_0..s_{H-1}``),
        so the two losses share one graph: take each one's gradient with
        ``torch.autograd.grad`` on its own module's parameters (``retain_graph`` for the
        first), as :meth:`DreamerV3.train_step` does; ``backward()`` on the critic's loss
        would run through the imagination into the actor."""
        with frozen(wm, self.critic), torch.set_grad_enabled(self.backprop):
            feats, actions, outs = self.imagine(wm, start, generator)
            rewards = wm.predict_reward(feats[1:])
            conts = wm.predict_cont(feats[1:])
        if self.backprop:  # returns carry the actor's gradient through the critic too
            logits = self.critic(feats)
            values, critic_logits = self.twohot.decode(logits), logits[:-1]
            dist = ActionDist(outs, self.discrete, self.mix, self.min_std, self.max_std)
        else:  # one critic pass serves the returns and the critic loss
            critic_logits = self.critic(feats[:-1].detach())
            with torch.no_grad():
                values = torch.cat([self.twohot.decode(critic_logits),
                                    self.value(feats[-1:])])
            dist = self.dist(feats[:-1].detach())
        with torch.set_grad_enabled(self.backprop):
            returns = lambda_returns(rewards, conts, values[:-1], values[-1], self.lam,
                                     self.gamma)
        all_conts = torch.cat([start_cont.unsqueeze(0), conts.detach()], 0)
        weight = (torch.cumprod(self.gamma * all_conts, 0) / self.gamma)[:-1]

        self.retnorm.update(returns)
        adv = (returns - values[:-1].detach()) / self.retnorm.scale()
        entropy = dist.entropy()
        policy_loss = (-adv if self.backprop  # dynamics backprop: ascend R_t itself
                       else -dist.log_prob(actions.detach()) * adv.detach())  # REINFORCE
        actor_loss = ((policy_loss - self.entropy_coef * entropy) * weight).mean()

        with torch.no_grad():
            slow_target = self.value(feats[:-1].detach(), slow=True)
        logp = critic_logits.log_softmax(-1)
        critic_loss = -(self.twohot.log_likelihood(logp, returns.detach())
                        + self.slowreg * self.twohot.log_likelihood(logp, slow_target))
        critic_loss = (critic_loss * weight).mean()
        metrics = {"actor_loss": actor_loss, "critic_loss": critic_loss,
                   "entropy": entropy.mean(), "return": returns.mean(),
                   "return_scale": self.retnorm.scale(), "imag_cont": conts.mean()}
        return actor_loss, critic_loss, dict(zip(metrics, torch.stack(
            [v.detach() for v in metrics.values()]).tolist(), strict=True))

    @torch.no_grad()
    def update_slow_critic(self) -> None:
        for slow, fast in zip(self.slow_critic.parameters(), self.critic.parameters(),
                              strict=True):
            slow.lerp_(fast, self.slow_fraction)
