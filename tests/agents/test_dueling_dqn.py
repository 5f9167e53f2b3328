"""thesis_lib.agents.dueling_dqn: dueling head, double-DQN target, SB3 integration."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium import spaces
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from torch import nn

from thesis_lib.agents import dueling_dqn
from thesis_lib.agents.dueling_dqn import (
    THESIS_HYPERPARAMETERS,
    DuelingDoubleDQN,
    DuelingDQNPolicy,
    DuelingHead,
    DuelingQNetwork,
    double_dqn_target,
    episodic_epsilon,
    q_values,
)

GAMMA = 0.9  # the corridor's discount where a test sets it
GAMMA_MODEL = 0.99  # the class default, kept by small_model


class Corridor(gym.Env):
    """Cells 0..n-1 as one-hot observations; action 1 steps right, 0 left (clamped at 0).
    Reaching cell n-1 gives reward 1 and ends the episode; ``max_steps`` truncates it."""

    def __init__(self, n: int = 5, max_steps: int = 20) -> None:
        self.n, self.max_steps = n, max_steps
        self.observation_space = spaces.Box(0.0, 1.0, (n,), np.float32)
        self.action_space = spaces.Discrete(2)

    def _obs(self) -> np.ndarray:
        return np.eye(self.n, dtype=np.float32)[self.pos]

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        self.pos, self.t = 0, 0
        return self._obs(), {}

    def step(self, action):
        self.t += 1
        self.pos = min(self.pos + 1, self.n - 1) if action == 1 else max(self.pos - 1, 0)
        terminated = self.pos == self.n - 1
        return self._obs(), float(terminated), terminated, self.t >= self.max_steps, {}


class Dummy(gym.Env):
    """Only spaces: the chapter-5 baseline input (23-D) and the 4 discrete actions."""

    observation_space = spaces.Box(-1.0, 1.0, (23,), np.float32)
    action_space = spaces.Discrete(4)


def small_model(**kwargs) -> DuelingDoubleDQN:
    settings = {"buffer_size": 1_000, "batch_size": 16, "learning_starts": 50,
                "policy_kwargs": {"net_arch": [16, 16]}, "seed": 0, "device": "cpu"}
    return DuelingDoubleDQN("MlpPolicy", Corridor(), **(settings | kwargs))


def with_logger(model: DuelingDoubleDQN) -> DuelingDoubleDQN:
    model.set_logger(Logger(folder=None, output_formats=[]))
    return model


# --- dueling head -----------------------------------------------------------------------

def test_dueling_head_combines_known_value_and_advantage_exactly():
    head = DuelingHead(3, 4, [8, 8], nn.LeakyReLU)
    with torch.no_grad():  # constant streams: V = 1.5, A = (1, 2, 3, 6), mean(A) = 3
        head.value[-1].weight.zero_()
        head.value[-1].bias.fill_(1.5)
        head.advantage[-1].weight.zero_()
        head.advantage[-1].bias.copy_(torch.tensor([1.0, 2.0, 3.0, 6.0]))
        q = head(torch.randn(5, 3))
    assert torch.equal(q, torch.tensor([[-0.5, 0.5, 1.5, 4.5]]).expand(5, 4))


def test_q_minus_v_has_zero_mean_over_actions():
    torch.manual_seed(0)
    head = DuelingHead(6, 4, [32, 16], nn.LeakyReLU)
    x = torch.randn(64, 6)
    with torch.no_grad():
        q, hidden = head(x), head.trunk(x)
        v, a = head.value(hidden), head.advantage(hidden)
    assert v.shape == (64, 1) and a.shape == (64, 4)
    assert (q - v).mean(dim=1).abs().max() < 1e-6
    torch.testing.assert_close(q - v, a - a.mean(dim=1, keepdim=True))
    assert (a.mean(dim=1).abs() > 1e-3).any()  # the centring is not vacuous


def test_q_network_keeps_sb3_features_extractor():
    model = small_model()
    obs = np.eye(5, dtype=np.float32)
    features = model.q_net.extract_features(torch.as_tensor(obs), model.q_net.features_extractor)
    with torch.no_grad():
        expected = model.q_net.q_net(features)
    assert isinstance(model.q_net, DuelingQNetwork) and isinstance(model.q_net.q_net, DuelingHead)
    assert model.q_net.features_extractor is not model.q_net_target.features_extractor
    assert torch.equal(q_values(model, obs), expected)
    assert model.predict(obs, deterministic=True)[0].tolist() == expected.argmax(1).tolist()


# --- policy shapes ----------------------------------------------------------------------

def linear_shapes(seq: nn.Sequential) -> list[tuple[int, int] | str]:
    return [(m.in_features, m.out_features) if isinstance(m, nn.Linear) else type(m).__name__
            for m in seq]


def n_params(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())


@pytest.mark.parametrize(("net_arch", "expected"), [
    # trunk 23→512→128, value 128→128→1, advantage 128→128→4 (weights + biases)
    ([512, 128], (23 * 512 + 512) + (512 * 128 + 128)
     + (128 * 128 + 128) + (128 * 1 + 1) + (128 * 128 + 128) + (128 * 4 + 4)),  # 111_621
    ([128, 128], (23 * 128 + 128) + (128 * 128 + 128)
     + (128 * 128 + 128) + (128 * 1 + 1) + (128 * 128 + 128) + (128 * 4 + 4)),  # 53_253
])
def test_policy_builds_the_documented_layers(net_arch, expected):
    env = Dummy()
    policy = DuelingDQNPolicy(env.observation_space, env.action_space, lambda _: 1e-4,
                              net_arch=net_arch)
    h1, h2 = net_arch
    head = policy.q_net.q_net
    assert linear_shapes(head.trunk) == [(23, h1), "LeakyReLU", (h1, h2), "LeakyReLU"]
    assert linear_shapes(head.value) == [(h2, h2), "LeakyReLU", (h2, 1)]
    assert linear_shapes(head.advantage) == [(h2, h2), "LeakyReLU", (h2, 4)]
    assert n_params(policy.q_net) == n_params(policy.q_net_target) == expected
    assert n_params(policy) == 2 * expected  # no stray layer left from SB3's plain MLP
    optimised = sum(p.numel() for g in policy.optimizer.param_groups for p in g["params"])
    assert optimised == expected  # only the online network is optimised
    assert policy.q_net(torch.zeros(7, 23)).shape == (7, 4)


def test_default_architecture_is_512_128_leaky_relu():
    env = Dummy()
    policy = DuelingDQNPolicy(env.observation_space, env.action_space, lambda _: 1e-4)
    assert linear_shapes(policy.q_net.q_net.trunk) == [(23, 512), "LeakyReLU", (512, 128),
                                                       "LeakyReLU"]
    model = DuelingDoubleDQN("MlpPolicy", Dummy(), buffer_size=10)
    assert isinstance(model.policy, DuelingDQNPolicy)
    assert (model.learning_rate, model.batch_size, model.gamma, model.tau,
            model.target_update_interval, model.max_grad_norm, model.loss) == (
        1e-4, 64, 0.99, 0.005, 1, 0.5, "mse")


# --- double-DQN target ------------------------------------------------------------------

def test_double_dqn_target_uses_the_online_argmax():
    q_online = torch.tensor([[1.0, 2.0, 0.0], [0.0, 0.0, 5.0]])  # argmax: 1, 2
    q_target = torch.tensor([[5.0, 1.0, 3.0], [2.0, 7.0, 4.0]])  # argmax: 0, 1
    rewards, dones = torch.tensor([[1.0], [0.5]]), torch.tensor([[0.0], [0.0]])
    y = double_dqn_target(q_online, q_target, rewards, dones, GAMMA)
    torch.testing.assert_close(y, torch.tensor([[1.0 + 0.9 * 1.0], [0.5 + 0.9 * 4.0]]))
    done = double_dqn_target(q_online, q_target, rewards, torch.tensor([[1.0], [0.0]]), GAMMA)
    torch.testing.assert_close(done, torch.tensor([[1.0], [0.5 + 0.9 * 4.0]]))
    n_step = double_dqn_target(q_online, q_target, rewards, dones, torch.tensor([[0.5], [0.25]]))
    torch.testing.assert_close(n_step, torch.tensor([[1.5], [1.5]]))


def fixed_batch(model: DuelingDoubleDQN, size: int = 32) -> ReplayBufferSamples:
    """A batch of random transitions with a target net perturbed so that argmaxes differ."""
    gen = torch.Generator().manual_seed(1)
    with torch.no_grad():
        for p in model.q_net_target.parameters():
            p.add_(torch.randn(p.shape, generator=gen))
    eye = torch.eye(5)
    return ReplayBufferSamples(
        observations=eye[torch.randint(0, 5, (size,), generator=gen)],
        actions=torch.randint(0, 2, (size, 1), generator=gen),
        next_observations=eye[torch.randint(0, 5, (size,), generator=gen)],
        dones=(torch.rand(size, 1, generator=gen) < 0.3).float(),
        rewards=torch.randn(size, 1, generator=gen))


@pytest.mark.parametrize("loss", ["mse", "huber"])
def test_train_step_loss_matches_hand_computed_double_dqn_loss(loss, monkeypatch):
    model = with_logger(small_model(loss=loss))
    batch = fixed_batch(model)
    monkeypatch.setattr(model.replay_buffer, "sample", lambda *args, **kwargs: batch)
    with torch.no_grad():
        q_online_next = model.q_net(batch.next_observations)
        q_target_next = model.q_net_target(batch.next_observations)
        q = model.q_net(batch.observations).gather(1, batch.actions)
    assert (q_online_next.argmax(1) != q_target_next.argmax(1)).any()
    not_done = 1 - batch.dones
    double = batch.rewards + GAMMA_MODEL * not_done * q_target_next.gather(
        1, q_online_next.argmax(1, keepdim=True))
    vanilla = batch.rewards + GAMMA_MODEL * not_done * q_target_next.max(1, keepdim=True).values
    criterion = torch.nn.functional.mse_loss if loss == "mse" else \
        torch.nn.functional.smooth_l1_loss
    expected, wrong = criterion(q, double).item(), criterion(q, vanilla).item()
    before = [p.clone() for p in model.q_net.parameters()]

    model.train(gradient_steps=1, batch_size=32)
    logged = model.logger.name_to_value["train/loss"]
    assert logged == pytest.approx(expected, rel=1e-5)
    assert abs(wrong - expected) > 1e-3  # the check can tell the two targets apart
    assert model._n_updates == 1
    assert any(not torch.equal(b, p) for b, p in zip(before, model.q_net.parameters(),
                                                     strict=True))


def test_train_calls_double_dqn_target(monkeypatch):
    model = with_logger(small_model())
    batch = fixed_batch(model, 8)
    monkeypatch.setattr(model.replay_buffer, "sample", lambda *args, **kwargs: batch)
    calls = []

    def spy(*args):
        calls.append(args)
        return torch.zeros(8, 1)  # a zero target makes the MSE the mean of Q(s, a)²

    monkeypatch.setattr(dueling_dqn, "double_dqn_target", spy)
    with torch.no_grad():
        q = model.q_net(batch.observations).gather(1, batch.actions)
        q_online_next = model.q_net(batch.next_observations)
        q_target_next = model.q_net_target(batch.next_observations)
    model.train(gradient_steps=1, batch_size=8)
    assert len(calls) == 1
    online, target, rewards, dones, gamma = calls[0]
    assert torch.equal(online, q_online_next) and torch.equal(target, q_target_next)
    assert not torch.equal(online, target)  # fixed_batch perturbed the target net
    assert torch.equal(rewards, batch.rewards) and torch.equal(dones, batch.dones)
    assert gamma == GAMMA_MODEL
    assert model.logger.name_to_value["train/loss"] == pytest.approx((q**2).mean().item(),
                                                                     rel=1e-5)
    model.train(gradient_steps=3, batch_size=8)
    assert len(calls) == 4


@pytest.mark.parametrize("truncated", [False, True])
def test_train_on_hand_filled_buffer_bootstraps_only_through_timeouts(truncated):
    """One transition (cell 3 →right→ cell 4, done); a timeout must still bootstrap."""
    model = with_logger(small_model(gamma=GAMMA))
    eye = np.eye(5, dtype=np.float32)
    model.replay_buffer.add(eye[[3]], eye[[4]], np.array([[1]]), np.array([0.25]),
                            np.array([True]), [{"TimeLimit.truncated": truncated}])
    with torch.no_grad():
        q = model.q_net(torch.as_tensor(eye[[3]]))[0, 1].item()
        q_next_online = model.q_net(torch.as_tensor(eye[[4]]))[0]
        q_next_target = model.q_net_target(torch.as_tensor(eye[[4]]))[0]
    bootstrap = q_next_target[q_next_online.argmax()].item() if truncated else 0.0
    model.train(gradient_steps=1, batch_size=4)
    expected = (q - (0.25 + GAMMA * bootstrap)) ** 2
    assert model.logger.name_to_value["train/loss"] == pytest.approx(expected, rel=1e-5)


# --- exploration ------------------------------------------------------------------------

def test_per_episode_multiplicative_epsilon(monkeypatch):
    model = small_model(learning_starts=0, epsilon_decay=0.5, epsilon_min=0.1)
    model.env.envs[0].unwrapped.max_steps = 3  # many short episodes
    seen = []
    predict = model.predict

    def spy(*args, **kwargs):
        seen.append((model._episode_num, model.exploration_rate))
        return predict(*args, **kwargs)

    monkeypatch.setattr(model, "predict", spy)
    model.learn(60)
    assert len(seen) == 60 and seen[-1][0] >= 4
    for episodes, eps in seen:
        assert eps == episodic_epsilon(episodes, 1.0, 0.5, 0.1) == max(0.1, 0.5**episodes)
    assert seen[0][1] == 1.0 and seen[-1][1] == 0.1
    assert model.exploration_rate == 0.1  # not SB3's linear value (0.05 by then)


def test_without_epsilon_decay_sb3_linear_schedule_is_kept():
    model = small_model(exploration_fraction=0.5, exploration_final_eps=0.2)
    model.learn(100)
    assert model.exploration_rate == pytest.approx(0.2)


def test_unknown_loss_and_bad_decay_are_rejected():
    with pytest.raises(ValueError, match=r"unknown loss 'l1'; valid: mse, huber"):
        small_model(loss="l1")
    with pytest.raises(ValueError, match="epsilon_decay"):
        small_model(epsilon_decay=1.5)


# --- learning, checkpoints, determinism -------------------------------------------------

def test_learns_the_corridor():
    model = small_model(learning_rate=1e-3, tau=0.05, gamma=GAMMA, batch_size=32,
                        learning_starts=100, epsilon_decay=0.8, epsilon_min=0.05,
                        policy_kwargs={"net_arch": [32, 32]})
    model.learn(800)
    # Q*(s, right) = γ^(3-s), Q*(s, left) = γ Q*(max(s-1, 0), right) for cells 0..3
    right = GAMMA ** np.arange(3, -1, -1)
    left = GAMMA * right[[0, 0, 1, 2]]
    q = q_values(model, np.eye(5, dtype=np.float32)[:4]).numpy()
    np.testing.assert_allclose(q, np.stack([left, right], axis=1), atol=0.05)

    returns, lengths = evaluate_policy(model, Monitor(Corridor()), n_eval_episodes=3,
                                       return_episode_rewards=True)
    assert returns == [1.0] * 3 and lengths == [4] * 3  # optimal: 4 steps right
    rng, env, random_returns = np.random.default_rng(0), Corridor(max_steps=4), []
    for _ in range(200):  # a random policy, given the same 4 steps, rarely gets there
        env.reset()
        random_returns.append(sum(env.step(int(rng.integers(2)))[1] for _ in range(4)))
    assert np.mean(random_returns) < 0.15  # expected 1/16


def test_resumes_from_checkpoint(tmp_path):
    model = small_model(loss="huber", epsilon_decay=0.9)
    model.learn(160)  # a multiple of train_freq (4): SB3 collects whole rollouts
    path, buffer = tmp_path / "ddqn.zip", tmp_path / "buffer.pkl"
    model.save(path)
    model.save_replay_buffer(buffer)
    obs = np.eye(5, dtype=np.float32)

    loaded = DuelingDoubleDQN.load(path, env=Corridor(), device="cpu")
    loaded.load_replay_buffer(buffer)
    assert isinstance(loaded.policy, DuelingDQNPolicy)
    assert (loaded.loss, loaded.epsilon_decay, loaded.epsilon_min) == ("huber", 0.9, 0.01)
    assert torch.equal(q_values(loaded, obs), q_values(model, obs))
    with torch.no_grad():
        assert torch.equal(loaded.q_net_target(torch.as_tensor(obs)),
                           model.q_net_target(torch.as_tensor(obs)))
    assert loaded.replay_buffer.size() == model.replay_buffer.size() == 160
    assert loaded._episode_num == model._episode_num and loaded.num_timesteps == 160
    n_updates = loaded._n_updates

    loaded.learn(100, reset_num_timesteps=False)
    assert loaded.num_timesteps == 260 and loaded.replay_buffer.size() == 260
    assert loaded._n_updates == n_updates + 100 // 4
    assert not torch.equal(q_values(loaded, obs), q_values(model, obs))


def test_same_seed_gives_identical_weights():
    def weights(seed: int) -> dict[str, torch.Tensor]:
        model = small_model(seed=seed)
        model.learn(200)
        return model.policy.state_dict()

    a, b, c = weights(0), weights(0), weights(1)
    assert a.keys() == b.keys()
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not all(torch.equal(a[k], c[k]) for k in a)


def test_thesis_hyperparameters_build_a_model():
    model = DuelingDoubleDQN("MlpPolicy", Dummy(), **(THESIS_HYPERPARAMETERS
                                                     | {"buffer_size": 10}))
    assert (model.epsilon_decay, model.epsilon_min, model.tau) == (0.995, 0.01, 0.005)
    assert model.policy.net_arch == [512, 128]
