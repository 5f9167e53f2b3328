"""DreamerV3's world model for vector observations: encoder, RSSM, decoder, reward, continue.

Data layout (the replay's): step ``t`` of a sequence holds the observation ``obs_t``, the
action that *led to* it (``action_t``, zeros at an episode's first step), the reward that
came with it, ``is_first_t`` and ``is_terminal_t``. The RSSM then reads, at each step,

    deter_t, state_t = cell(img_in([z_{t-1}, action_t]), state_{t-1})     (reset at is_first)
    prior_t = p(z_t | deter_t),  post_t = q(z_t | deter_t, embed(obs_t)),  z_t ~ post_t

and the heads read the feature ``[deter_t, z_t]``. Latents are ``groups`` categoricals of
``classes`` classes each, 1 % unimix, straight-through samples; the initial latent is zeros.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from thesis_lib.agents.dreamer.cells import make_cell
from thesis_lib.agents.dreamer.config import DreamerConfig
from thesis_lib.agents.dreamer.distributions import (
    TwoHot,
    kl_loss,
    sample_onehot,
    symexp,
    symlog,
    unimix,
)


def mlp(in_size: int, units: int, layers: int, out_size: int | None = None,
        zero_out: bool = False) -> nn.Sequential:
    """``layers`` × (Linear → LayerNorm → SiLU), then an optional Linear to ``out_size``
    (zero-initialised if ``zero_out``: two-hot heads start by predicting exactly 0)."""
    mods: list[nn.Module] = []
    for i in range(layers):
        mods += [nn.Linear(in_size if i == 0 else units, units, bias=False),
                 nn.LayerNorm(units, eps=1e-3), nn.SiLU()]
    if out_size is not None:
        head = nn.Linear(units if layers else in_size, out_size)
        if zero_out:
            nn.init.zeros_(head.weight)
            nn.init.zeros_(head.bias)
        mods.append(head)
    return nn.Sequential(*mods)


class RSSM(nn.Module):
    """Recurrent state-space model with a pluggable cell (``"gru"`` or ``"cglstm"``)."""

    def __init__(self, cell: str, embed_size: int, action_size: int, deter: int, classes: int,
                 groups: int, units: int, mix: float = 0.01):
        super().__init__()
        self.classes, self.groups, self.mix = classes, groups, mix
        self.stoch_size = classes * groups
        self.img_in = mlp(self.stoch_size + action_size, units, 1)
        self.cell = make_cell(cell, units, deter)
        self.deter_size, self.state_size = self.cell.output_size, self.cell.state_size
        self.prior_head = mlp(self.deter_size, units, 1, self.stoch_size)
        self.post_head = mlp(self.deter_size + embed_size, units, 1, self.stoch_size)

    def initial(self, batch: int, device: torch.device | str) -> tuple[Tensor, Tensor]:
        """The latent at an episode's start: (cell state, flat stochastic sample), zeros."""
        return (self.cell.initial_state(batch, device),
                torch.zeros(batch, self.stoch_size, device=device))

    def _logits(self, head: nn.Module, x: Tensor) -> Tensor:
        logits = head(x).unflatten(-1, (self.groups, self.classes))
        return unimix(logits, self.mix)

    def prior(self, deter: Tensor) -> Tensor:
        return self._logits(self.prior_head, deter)

    def img_step(self, state: Tensor, z: Tensor, action: Tensor) -> tuple[Tensor, Tensor]:
        """One step of the sequence model: ``(deter_t, state_t)`` from step ``t-1``."""
        return self.cell(self.img_in(torch.cat([z, action], -1)), state)

    def sample(self, logits: Tensor, generator: torch.Generator | None = None,
               mode: bool = False) -> Tensor:
        """A flat one-hot sample ``[..., groups · classes]`` of (unimixed) latent logits."""
        return sample_onehot(logits, generator, mode, normalized=True).flatten(-2)

    def obs_step(self, state: Tensor, z: Tensor, action: Tensor, embed: Tensor,
                 is_first: Tensor, generator: torch.Generator | None = None,
                 mode: bool = False) -> dict[str, Tensor]:
        """One filtering step: reset where ``is_first``, advance, correct with ``embed``."""
        keep = (~is_first).to(z.dtype).unsqueeze(-1)
        init_state, _ = self.initial(state.shape[0], state.device)
        state = torch.where(keep.bool(), state, init_state)
        z, action = z * keep, action * keep
        deter, state = self.img_step(state, z, action)
        prior = self.prior(deter)
        post = self._logits(self.post_head, torch.cat([deter, embed], -1))
        z = self.sample(post, generator, mode)
        return {"deter": deter, "state": state, "z": z, "post": post, "prior": prior}

    def observe(self, embed: Tensor, actions: Tensor, is_first: Tensor,
                generator: torch.Generator | None = None, mode: bool = False
                ) -> dict[str, Tensor]:
        """Filter whole sequences ``[B, T, ...]`` from the initial latent; every output is
        stacked to ``[B, T, ...]``. The same steps as :meth:`obs_step`, with the loop kept
        to what recurs (cell and posterior); the prior, which nothing in the loop reads, is
        computed once for all steps after it."""
        batch, steps = embed.shape[:2]
        state, z = self.initial(batch, embed.device)
        init_state = torch.zeros_like(state)
        keep = (~is_first).to(z.dtype).unsqueeze(-1)  # [B, T, 1]
        reset = is_first.unsqueeze(-1)
        deters, states, zs, posts = [], [], [], []
        for t in range(steps):
            state = torch.where(reset[:, t], init_state, state)
            deter, state = self.img_step(state, z * keep[:, t], actions[:, t] * keep[:, t])
            post = self._logits(self.post_head, torch.cat([deter, embed[:, t]], -1))
            z = self.sample(post, generator, mode)
            deters.append(deter)
            states.append(state)
            zs.append(z)
            posts.append(post)
        deter = torch.stack(deters, 1)
        return {"deter": deter, "state": torch.stack(states, 1), "z": torch.stack(zs, 1),
                "post": torch.stack(posts, 1), "prior": self.prior(deter)}


class WorldModel(nn.Module):
    """Encoder (MLP on symlog obs), RSSM, decoder (symlog-MSE), reward (two-hot), continue."""

    def __init__(self, obs_size: int, action_size: int, cell: str = "gru",
                 config: DreamerConfig | None = None):
        super().__init__()
        c = config or DreamerConfig()
        self.kl_dyn, self.kl_rep, self.free_bits = c.kl_dyn, c.kl_rep, c.free_bits
        self.encoder = mlp(obs_size, c.units, c.layers)
        self.rssm = RSSM(cell, c.units, action_size, c.deter, c.classes, c.groups, c.units,
                         c.unimix)
        self.feat_size = self.rssm.deter_size + self.rssm.stoch_size
        self.decoder = mlp(self.feat_size, c.units, c.layers, obs_size)
        self.reward = mlp(self.feat_size, c.units, c.layers, c.bins, zero_out=True)
        self.cont = mlp(self.feat_size, c.units, c.layers, 1)
        self.twohot = TwoHot(c.bins)

    def embed(self, obs: Tensor) -> Tensor:
        return self.encoder(symlog(obs))

    @staticmethod
    def feat(deter: Tensor, z: Tensor) -> Tensor:
        return torch.cat([deter, z], -1)

    def predict_reward(self, feat: Tensor) -> Tensor:
        return self.twohot.decode(self.reward(feat))

    def predict_cont(self, feat: Tensor) -> Tensor:
        """Probability that the state is not terminal."""
        return torch.sigmoid(self.cont(feat).squeeze(-1))

    def loss(self, batch: dict[str, Tensor], generator: torch.Generator | None = None
             ) -> tuple[Tensor, dict[str, Tensor], dict[str, float]]:
        """The world-model loss on replayed sequences ``[B, T, ...]`` (keys ``obs``,
        ``action``, ``reward``, ``is_first``, ``is_terminal``): symlog-MSE reconstruction
        (summed over observation dimensions) + two-hot reward + Bernoulli continue + the
        balanced KL with free bits, each averaged over batch and time. Also returns the
        posterior latents (for imagination) and metrics. Every sequence starts from the
        initial latent, its first step counting as an episode start."""
        is_first = batch["is_first"].clone()
        is_first[:, 0] = True
        out = self.rssm.observe(self.embed(batch["obs"]), batch["action"], is_first, generator)
        feat = self.feat(out["deter"], out["z"])
        dec = (self.decoder(feat) - symlog(batch["obs"])).pow(2).sum(-1)
        rew = self.twohot.loss(self.reward(feat), batch["reward"])
        con = F.binary_cross_entropy_with_logits(
            self.cont(feat).squeeze(-1), 1.0 - batch["is_terminal"].float(), reduction="none")
        kl, raw_kl = kl_loss(out["post"], out["prior"], self.kl_dyn, self.kl_rep,
                             self.free_bits)
        loss = (dec + rew + con + kl).mean()
        values = torch.stack([loss, dec.mean(), rew.mean(), con.mean(), raw_kl.mean()])
        metrics = dict(zip(("wm_loss", "dec", "rew", "con", "kl"), values.detach().tolist(),
                           strict=True))  # one read of the numbers, not five
        return loss, out, metrics

    @torch.no_grad()
    def open_loop(self, obs: Tensor, actions: Tensor, is_first: Tensor, context: int,
                  generator: torch.Generator | None = None, mode: bool = False) -> Tensor:
        """Observe the first ``context`` steps of ``[B, T, ...]`` sequences, then imagine the
        rest with the given actions (the replay layout: ``actions[:, t]`` led to
        ``obs[:, t]``; later ``is_first`` flags are ignored). Returns the decoded
        observations ``[B, T, obs]`` in observation space: reconstructions for the context
        steps, open-loop predictions after. ``mode`` takes the most likely latents."""
        first = is_first[:, :context].clone()
        first[:, 0] = True
        out = self.rssm.observe(self.embed(obs[:, :context]), actions[:, :context], first,
                                generator, mode)
        feats = [self.feat(out["deter"], out["z"])]
        state, z = out["state"][:, -1], out["z"][:, -1]
        for t in range(context, obs.shape[1]):
            deter, state = self.rssm.img_step(state, z, actions[:, t])
            z = self.rssm.sample(self.rssm.prior(deter), generator, mode)
            feats.append(self.feat(deter, z).unsqueeze(1))
        return symexp(self.decoder(torch.cat(feats, 1)))
