"""The chapter-7 state predictor and its online training beside SB3's SAC (thesis §7.3.1).

Everything works on *entries* ``(s_i, a_i, d_i)`` laid out as one feature vector
``[state | action | done]`` (size ``S + A + 1``):

- ``s_i`` is the state, ``a_i`` the action taken in it, ``d_i = 1`` when entry ``i`` has no
  successor in the same episode (the last entry of an episode).
- :class:`SequencePredictor` reads a window of ``W`` entries (the last one holding the
  current state and the action about to be taken) and predicts the next state.
- :class:`SequenceBuffer` stores entries across episodes and samples windows of ``W + 1``
  entries (``W`` inputs and the target state) that never cross an episode end: no ``d = 1``
  among the first ``W`` entries. So the done feature the predictor reads is always 0 in
  training and in rollouts; it is kept because it is the thesis' input layout.
- :class:`PredictorTrainer` is the SB3 callback that fills the buffer from ``self.locals``
  and trains the predictor every ``train_every`` steps.

Decisions, each a named parameter:

- ``target="delta"``: the network predicts the normalised change ``s_{t+1} - s_t``, added to
  the last state of the window (``"state"`` predicts the normalised next state itself).
- ``cell="cglstm"``: the causal CGLSTM (``variant="cell"``); ``"gru"`` / ``"lstm"`` for the
  ablation. One layer, ``hidden`` units, ``Linear(hidden → S)`` on the last step.
- ``window=32`` (thesis §7.4.1, the window-slide study uses 16/32/64).
- Normalisation: per-feature mean/std of states, actions and state changes, recomputed from
  the buffer at each training round until ``norm_until`` transitions have been stored, then
  frozen (``std_floor`` keeps constant features finite). Stored as buffers, so they travel
  with the checkpoint.
- Rollouts slide the window exactly (``W`` entries, oldest dropped), re-running the cell on
  the whole window at each step: cost grows linearly with the horizon. The window is
  normalised once and the CGLSTM's gates are evaluated at the last step only
  (``forward_last``), which gives the same numbers, bit for bit, at about half the cost.
- Windows shorter than ``W`` (the start of an episode) are run as they are: the cells are
  recurrent and accept any length.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from stable_baselines3.common.callbacks import BaseCallback
from torch import Tensor, nn

from thesis_lib.models import CGLSTM, GRU, LSTM

CELLS = ("cglstm", "gru", "lstm")
TARGETS = ("delta", "state")
WINDOW = 32


def predictor_path(model_path: str | Path) -> Path:
    """Where the predictor checkpoint of an SB3 model zip goes: ``run.zip → run.predictor.pt``."""
    p = Path(model_path)
    return p.with_name(p.name.removesuffix(".zip") + ".predictor.pt")


class SequencePredictor(nn.Module):
    """Window ``[B, L ≤ W, S + A + 1]`` of raw entries → next state ``[B, S]`` (raw units)."""

    def __init__(self, state_dim: int, action_dim: int, *, window: int = WINDOW,
                 hidden: int = 64, cell: str = "cglstm", target: str = "delta",
                 std_floor: float = 1e-3):
        super().__init__()
        if cell not in CELLS:
            raise ValueError(f"unknown cell {cell!r}; valid: {', '.join(CELLS)}")
        if target not in TARGETS:
            raise ValueError(f"unknown target {target!r}; valid: {', '.join(TARGETS)}")
        if window < 1:
            raise ValueError(f"window must be at least 1, not {window}")
        self.config = dict(state_dim=state_dim, action_dim=action_dim, window=window,
                           hidden=hidden, cell=cell, target=target, std_floor=std_floor)
        self.state_dim, self.action_dim, self.window = state_dim, action_dim, window
        self.cell, self.target, self.std_floor = cell, target, std_floor
        self.n_features = state_dim + action_dim + 1
        body = {"cglstm": CGLSTM, "gru": GRU, "lstm": LSTM}[cell]
        self.body = body(self.n_features, hidden)
        self.head = nn.Linear(hidden, state_dim)
        for name, size in (("s", state_dim), ("a", action_dim), ("d", state_dim)):
            self.register_buffer(f"{name}_mean", torch.zeros(size))
            self.register_buffer(f"{name}_std", torch.ones(size))
        self.register_buffer("n_updates", torch.zeros((), dtype=torch.long))

    # -- normalisation ---------------------------------------------------------------------
    def set_normalisation(self, states: np.ndarray, actions: np.ndarray, deltas: np.ndarray
                          ) -> None:
        """Set the mean/std of states, actions and state changes from data (rows = samples)."""
        for name, x in (("s", states), ("a", actions), ("d", deltas)):
            x = torch.as_tensor(np.asarray(x, dtype=np.float32))
            getattr(self, f"{name}_mean").copy_(x.mean(0))
            getattr(self, f"{name}_std").copy_(x.std(0, unbiased=False).clamp_min(self.std_floor))

    def _inputs(self, window: Tensor) -> Tensor:
        s, a, d = window.split([self.state_dim, self.action_dim, 1], dim=-1)
        return torch.cat([(s - self.s_mean) / self.s_std, (a - self.a_mean) / self.a_std, d], -1)

    def _raw_out(self, window: Tensor) -> Tensor:
        y, _ = self.body(self._inputs(window))
        return self.head(y[:, -1])

    def _raw_last(self, inputs: Tensor) -> Tensor:
        """The head on the last step, from normalised inputs: ``_raw_out``'s value, with
        the body's per-step outputs computed for the last step only (inference)."""
        y, _ = self.body.forward_last(inputs)
        return self.head(y)

    def _denormalise(self, last_state: Tensor, out: Tensor) -> Tensor:
        if self.target == "delta":
            return last_state + out * self.d_std + self.d_mean
        return out * self.s_std + self.s_mean

    # -- prediction ------------------------------------------------------------------------
    def forward(self, window: Tensor) -> Tensor:
        """The next state after the window's last entry, in raw units."""
        return self._denormalise(window[:, -1, :self.state_dim],
                                 self._raw_last(self._inputs(window)))

    def loss(self, windows: Tensor) -> Tensor:
        """MSE in normalised target units on training windows ``[B, W + 1, F]``."""
        inp, target = windows[:, :-1], windows[:, -1, :self.state_dim]
        if self.target == "delta":
            goal = (target - inp[:, -1, :self.state_dim] - self.d_mean) / self.d_std
        else:
            goal = (target - self.s_mean) / self.s_std
        return F.mse_loss(self._raw_last(self._inputs(inp)), goal)

    def entry(self, state: Tensor, action: Tensor) -> Tensor:
        """``[state | action | 0]`` for ``[B, S]`` and ``[B, A]``: one step of a window."""
        return torch.cat([state, action, state.new_zeros(state.shape[0], 1)], dim=-1)

    @torch.no_grad()
    def rollout(self, window: Tensor, actions: Tensor) -> Tensor:
        """Autoregressive prediction ``[B, T, S]`` of ``s_{t+1} … s_{t+T}``.

        ``window [B, L, F]`` ends with the entry of the current state ``s_t``; its action and
        done slots are overwritten with ``actions[:, 0]`` and 0. Each predicted state enters
        the window with the next action and done = 0; the window slides (at most ``W``)."""
        if actions.dim() != 3 or actions.shape[-1] != self.action_dim:
            raise ValueError(f"actions must be [B, T, {self.action_dim}], got "
                             f"{list(actions.shape)}")
        # The window is normalised once; each predicted entry is normalised on its own
        # (elementwise, so the same values as normalising the whole window every step).
        last = window[:, -1, :self.state_dim]
        x = self._inputs(window[:, -self.window:])
        x[:, -1, self.state_dim:] = self._inputs(
            self.entry(last, actions[:, 0]).unsqueeze(1))[:, 0, self.state_dim:]
        out = []
        for k in range(actions.shape[1]):
            last = self._denormalise(last, self._raw_last(x))
            out.append(last)
            if k + 1 < actions.shape[1]:
                new = self._inputs(self.entry(last, actions[:, k + 1]).unsqueeze(1))
                x = torch.cat([x, new], 1)[:, -self.window:]
        return torch.stack(out, dim=1)

    # -- checkpoints -----------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Weights, normalisation stats and the constructor's arguments, in one file."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        torch.save({"config": self.config, "state_dict": self.state_dict()}, path)
        return path

    @classmethod
    def load(cls, path: str | Path) -> SequencePredictor:
        ckpt = torch.load(Path(path), map_location="cpu", weights_only=True)
        model = cls(**ckpt["config"])
        model.load_state_dict(ckpt["state_dict"])
        return model


class SequenceBuffer:
    """A ring buffer of entries ``(state, action, done)`` across episodes."""

    def __init__(self, state_dim: int, action_dim: int, capacity: int = 100_000,
                 window: int = WINDOW):
        if capacity < window + 1:
            raise ValueError(f"capacity {capacity} cannot hold one window of {window + 1}")
        self.state_dim, self.action_dim = state_dim, action_dim
        self.capacity, self.window = capacity, window
        self.states = np.zeros((capacity, state_dim), dtype=np.float32)
        self.actions = np.zeros((capacity, action_dim), dtype=np.float32)
        self.dones = np.zeros(capacity, dtype=bool)
        self.pos, self.full, self.n_added = 0, False, 0
        self._starts: tuple[int, np.ndarray] | None = None

    def __len__(self) -> int:
        return self.capacity if self.full else self.pos

    def add(self, obs: np.ndarray, action: np.ndarray, done: bool) -> None:
        """Store one entry; ``done`` = this entry has no successor in its episode."""
        self.states[self.pos] = np.asarray(obs, dtype=np.float32).reshape(self.state_dim)
        self.actions[self.pos] = np.asarray(action, dtype=np.float32).reshape(self.action_dim)
        self.dones[self.pos] = bool(done)
        self.pos = (self.pos + 1) % self.capacity
        self.full = self.full or self.pos == 0
        self.n_added += 1

    def _order(self) -> np.ndarray:
        """Physical indices in chronological order."""
        return (self.pos + np.arange(self.capacity)) % self.capacity if self.full \
            else np.arange(self.pos)

    def valid_starts(self) -> np.ndarray:
        """Chronological start positions of the windows that cross no episode end (kept
        until the next ``add``: a training round samples several batches)."""
        if self._starts is None or self._starts[0] != self.n_added:
            self._starts = (self.n_added, self._valid_starts())
        return self._starts[1]

    def _valid_starts(self) -> np.ndarray:
        order = self._order()
        n_starts = len(order) - self.window
        if n_starts <= 0:
            return np.zeros(0, dtype=np.int64)
        cs = np.concatenate([[0], np.cumsum(self.dones[order])])
        j = np.arange(n_starts)
        return j[cs[j + self.window] - cs[j] == 0]  # no done among entries j … j+W-1

    def sample(self, batch_size: int, rng: np.random.Generator | None = None) -> np.ndarray:
        """``[batch, W + 1, S + A + 1]`` random windows (with replacement)."""
        rng = rng if rng is not None else np.random.default_rng()
        starts = self.valid_starts()
        if len(starts) == 0:
            raise ValueError("the buffer holds no complete window yet")
        order = self._order()
        idx = order[rng.choice(starts, size=batch_size)[:, None] + np.arange(self.window + 1)]
        done = self.dones[idx].astype(np.float32)[..., None]
        return np.concatenate([self.states[idx], self.actions[idx], done], axis=-1)

    def transitions(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """States, actions and state changes of every stored entry with a stored successor
        in the same episode (what the normalisation statistics are computed from)."""
        order = self._order()
        if len(order) < 2:
            raise ValueError("the buffer holds no transition yet")
        i, k = order[:-1], order[1:]
        keep = ~self.dones[i]
        return self.states[i][keep], self.actions[i][keep], (self.states[k] - self.states[i])[keep]


def train_predictor(predictor: SequencePredictor, buffer: SequenceBuffer,
                    optimizer: torch.optim.Optimizer, steps: int, batch_size: int = 64,
                    rng: np.random.Generator | None = None) -> list[float]:
    """``steps`` Adam (or any optimiser) steps on random windows; the losses."""
    if not predictor.training:  # train() walks every submodule: only when needed
        predictor.train()
    losses = []
    for _ in range(steps):
        batch = torch.as_tensor(buffer.sample(batch_size, rng))
        loss = predictor.loss(batch)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        predictor.n_updates += 1
        losses.append(loss.item())
    return losses


class PredictorTrainer(BaseCallback):
    """SB3 callback: store every env step in a :class:`SequenceBuffer` and train the
    predictor every ``train_every`` steps with ``gradient_steps`` Adam steps (MSE).

    From ``self.locals`` it reads ``actions`` (the env-scale actions, after SB3's unscaling
    and clipping), ``dones`` and ``infos``; the state the action was taken in is
    ``self.model._last_obs``, which SB3's off-policy loop updates only *after* the callback.
    The state is the first ``state_dim`` entries of the observation (the layout of
    :class:`~thesis_lib.agents.predictive_wrapper.PredictiveHorizonWrapper`; a plain env
    works too). One env only (``n_envs == 1``) and no ``VecNormalize``.
    With ``store_terminal=True`` the final observation of an episode
    (``infos[0]["terminal_observation"]``) is stored as an entry of its own (zero action,
    done = 1), so the last transition of each episode is trained on too.

    ``losses`` holds the mean loss of each training round (also logged as
    ``predictor/loss``); ``loss_steps`` the env step of each."""

    def __init__(self, predictor: SequencePredictor, buffer: SequenceBuffer | None = None, *,
                 buffer_size: int = 100_000, train_every: int = 10, gradient_steps: int = 10,
                 batch_size: int = 64, learning_rate: float = 1e-3, learning_starts: int = 0,
                 norm_until: int = 10_000, store_terminal: bool = True, seed: int | None = None,
                 verbose: int = 0):
        super().__init__(verbose)
        self.predictor = predictor
        self.buffer = buffer if buffer is not None else SequenceBuffer(
            predictor.state_dim, predictor.action_dim, buffer_size, predictor.window)
        self.train_every, self.gradient_steps = train_every, gradient_steps
        self.batch_size, self.learning_starts = batch_size, learning_starts
        self.norm_until, self.store_terminal = norm_until, store_terminal
        # foreach: the same update, bit for bit on CPU (tested), in fewer kernel calls
        self.optimizer = torch.optim.Adam(predictor.parameters(), lr=learning_rate,
                                          foreach=True)
        self.rng = np.random.default_rng(seed)
        self.losses: list[float] = []
        self.loss_steps: list[int] = []

    def _on_training_start(self) -> None:
        if self.training_env.num_envs != 1:
            raise ValueError(f"PredictorTrainer supports one env, not "
                             f"{self.training_env.num_envs}")

    def _state(self, obs: Any) -> np.ndarray:
        return np.asarray(obs, dtype=np.float32).reshape(-1)[:self.predictor.state_dim]

    def _on_step(self) -> bool:
        s = self._state(self.model._last_obs[0])
        a = np.asarray(self.locals["actions"]).reshape(-1)
        done = bool(np.asarray(self.locals["dones"]).reshape(-1)[0])
        terminal = self.locals["infos"][0].get("terminal_observation") if done else None
        if done and self.store_terminal and terminal is not None:
            self.buffer.add(s, a, False)
            self.buffer.add(self._state(terminal), np.zeros_like(a), True)
        else:
            self.buffer.add(s, a, done)
        if self.num_timesteps >= self.learning_starts and self.n_calls % self.train_every == 0:
            self.train_round()
        return True

    def train_round(self) -> float | None:
        """One round of ``gradient_steps``; ``None`` while the buffer holds no window."""
        if len(self.buffer.valid_starts()) == 0:
            return None
        if self.buffer.n_added <= self.norm_until or int(self.predictor.n_updates) == 0:
            self.predictor.set_normalisation(*self.buffer.transitions())
        losses = train_predictor(self.predictor, self.buffer, self.optimizer,
                                 self.gradient_steps, self.batch_size, self.rng)
        loss = float(np.mean(losses))
        self.losses.append(loss)
        self.loss_steps.append(self.num_timesteps)
        if getattr(self, "model", None) is not None:  # None: used outside SB3's learn
            self.logger.record("predictor/loss", loss)
        return loss

    def save(self, path: str | Path) -> Path:
        """The predictor checkpoint (see :func:`predictor_path` for the name beside a zip)."""
        return self.predictor.save(path)

