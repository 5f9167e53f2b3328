"""The cheaper DreamerV3 update (issue 34) computes what the update before it computed.

The reference below is the update as it was at commit a86ac66, kept here verbatim in its
logic: the observe loop with the prior inside, a second actor pass for the entropy, two
critic passes and ``backward()`` per loss. From the same seed both run a few updates on
the same replay; losses, metrics and every weight must agree.

Discrete actions (REINFORCE): bit for bit. The prior batched over all steps and the
gradients by ``autograd.grad`` give the very same numbers.

Continuous actions (dynamics backprop): ``allclose`` (rtol 1e-5, atol 1e-7). There one
critic pass over ``s_0..s_H`` serves returns and critic loss (the old update ran the critic
twice) and the entropy is read from the imagination's actor outputs (the old update ran the
actor a second time). The same arithmetic, but a weight gradient then sums the same terms
in another order, so the last bits differ: measured, weights within 2e-8 and losses within
a relative 2e-6 after four updates. The tolerance sits above that and far below any change
in the computation (tested: a tenfold entropy weight fails it).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from torch import Tensor, nn

from thesis_lib.agents.dreamer import DreamerV3
from thesis_lib.agents.dreamer.behavior import ActorCritic, frozen
from thesis_lib.agents.dreamer.distributions import lambda_returns
from thesis_lib.agents.dreamer.world_model import RSSM
from thesis_lib.experiments.ch7_dreamer_cell import DREAMER

UPDATES = 4
RTOL, ATOL = 1e-5, 1e-7


# -- the reference: the update before issue 34 ------------------------------------------------
def _observe(rssm: RSSM, embed, actions, is_first, generator=None, mode=False):
    state, z = rssm.initial(embed.shape[0], embed.device)
    steps = []
    for t in range(embed.shape[1]):
        out = rssm.obs_step(state, z, actions[:, t], embed[:, t], is_first[:, t], generator,
                            mode)
        state, z = out["state"], out["z"]
        steps.append(out)
    return {k: torch.stack([s[k] for s in steps], 1) for k in steps[0]}


def _imagine(ac: ActorCritic, wm, start, generator=None):
    deter, state, z = start["deter"], start["state"], start["z"]
    feats, actions = [wm.feat(deter, z)], []
    for _ in range(ac.horizon):
        action = ac.dist(feats[-1].detach()).sample(generator)
        deter, state = wm.rssm.img_step(state, z, action)
        z = wm.rssm.sample(wm.rssm.prior(deter), generator)
        feats.append(wm.feat(deter, z))
        actions.append(action)
    return torch.stack(feats), torch.stack(actions)


def _losses(ac: ActorCritic, wm, start, start_cont, generator=None):
    with frozen(wm, ac.critic), torch.set_grad_enabled(ac.backprop):
        feats, actions = _imagine(ac, wm, start, generator)
        rewards = wm.predict_reward(feats[1:])
        conts = wm.predict_cont(feats[1:])
        if ac.backprop:
            values = ac.value(feats)
    critic_logits = ac.critic(feats[:-1].detach())
    if not ac.backprop:
        with torch.no_grad():
            values = torch.cat([ac.twohot.decode(critic_logits), ac.value(feats[-1:])])
    with torch.set_grad_enabled(ac.backprop):
        returns = lambda_returns(rewards, conts, values[:-1], values[-1], ac.lam, ac.gamma)
    all_conts = torch.cat([start_cont.unsqueeze(0), conts.detach()], 0)
    weight = (torch.cumprod(ac.gamma * all_conts, 0) / ac.gamma)[:-1]
    ac.retnorm.update(returns)
    adv = (returns - values[:-1].detach()) / ac.retnorm.scale()
    dist = ac.dist(feats[:-1].detach())
    entropy = dist.entropy()
    policy_loss = -adv if ac.backprop else -dist.log_prob(actions.detach()) * adv.detach()
    actor_loss = ((policy_loss - ac.entropy_coef * entropy) * weight).mean()
    with torch.no_grad():
        slow_target = ac.value(feats[:-1].detach(), slow=True)
    logp = critic_logits.log_softmax(-1)
    critic_loss = -(ac.twohot.log_likelihood(logp, returns.detach())
                    + ac.slowreg * ac.twohot.log_likelihood(logp, slow_target))
    critic_loss = (critic_loss * weight).mean()
    metrics = {"actor_loss": actor_loss.item(), "critic_loss": critic_loss.item(),
               "entropy": entropy.mean().item(), "return": returns.mean().item(),
               "return_scale": ac.retnorm.scale().item(), "imag_cont": conts.mean().item()}
    return actor_loss, critic_loss, metrics


def _reference_step(agent: DreamerV3) -> dict[str, float]:
    cfg, wm, b = agent.config, agent.world_model, agent.behavior

    def step(name: str, loss: Tensor, module: nn.Module, clip: float) -> None:
        opt = agent.optimizers[name]
        opt.zero_grad(set_to_none=True)
        loss.backward()
        agent.metrics[f"{name}_grad_norm"] = float(nn.utils.clip_grad_norm_(
            module.parameters(), clip))
        opt.step()

    batch = agent._batch()
    wm.rssm.observe = lambda *a, **k: _observe(wm.rssm, *a, **k)  # this instance only
    try:
        wm_loss, post, metrics = wm.loss(batch, agent._gen)
    finally:
        del wm.rssm.observe
    step("world_model", wm_loss, wm, cfg.model_clip)
    start = {k: post[k].detach().flatten(0, 1) for k in ("deter", "state", "z")}
    start_cont = 1.0 - batch["is_terminal"].flatten().float()
    actor_loss, critic_loss, ac_metrics = _losses(b, wm, start, start_cont, agent._gen)
    step("actor", actor_loss, b.actor, cfg.ac_clip)
    step("critic", critic_loss, b.critic, cfg.ac_clip)
    b.update_slow_critic()
    agent.num_updates += 1
    agent.metrics.update(metrics | ac_metrics)
    return dict(agent.metrics)


# -- the comparison ---------------------------------------------------------------------------
def _agent(env_id: str, cell: str, **env_kwargs) -> DreamerV3:
    config = DREAMER["smoke"].replace(learning_starts=10**9)  # random steps into the replay
    agent = DreamerV3(gym.make(env_id, **env_kwargs), cell, config, seed=3, device="cpu")
    return agent.learn(300)


def _run(env_id: str, cell: str, reference: bool, tweak=None, **env_kwargs):
    agent = _agent(env_id, cell, **env_kwargs)
    if tweak is not None:
        tweak(agent)
    metrics = [(_reference_step(agent) if reference else dict(agent.train_step()))
               for _ in range(UPDATES)]
    weights = {f"{name}.{k}": v.detach().clone() for name, m in
               (("wm", agent.world_model), ("ac", agent.behavior))
               for k, v in m.state_dict().items()}
    return metrics, weights


def _agree(a, b, exact: bool = False) -> bool:
    (ma, wa), (mb, wb) = a, b
    if exact:
        return ma == mb and wa.keys() == wb.keys() and all(torch.equal(wa[k], wb[k])
                                                           for k in wa)
    return (all(ma_i.keys() == mb_i.keys() and np.allclose(
        [ma_i[k] for k in ma_i], [mb_i[k] for k in ma_i], rtol=RTOL, atol=ATOL)
        for ma_i, mb_i in zip(ma, mb, strict=True))
        and wa.keys() == wb.keys()
        and all(torch.allclose(wa[k], wb[k], rtol=RTOL, atol=ATOL) for k in wa))


@pytest.mark.parametrize("cell", ["gru", "cglstm"])
@pytest.mark.parametrize(("env_id", "env_kwargs"), [
    ("LunarLander-v3", {"continuous": True}),  # continuous actions: dynamics backprop
    ("CartPole-v1", {}),  # discrete actions: REINFORCE
])
def test_the_update_computes_what_it_computed(env_id, env_kwargs, cell):
    new = _run(env_id, cell, False, **env_kwargs)
    old = _run(env_id, cell, True, **env_kwargs)
    assert _agree(new, old, exact=env_id == "CartPole-v1")
    assert new[0][-1]["world_model_grad_norm"] > 0 and new[0][-1]["actor_grad_norm"] > 0


def test_the_comparison_sees_a_change_in_the_computation():
    """The same comparison fails when the update really computes something else (a larger
    entropy bonus in the new update only), so its tolerance is no blindfold."""
    env = ("LunarLander-v3", "gru")
    new = _run(*env, False, tweak=lambda a: setattr(a.behavior, "entropy_coef", 3e-3),
               continuous=True)
    assert not _agree(new, _run(*env, True, continuous=True))
