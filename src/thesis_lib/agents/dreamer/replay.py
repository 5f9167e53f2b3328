"""A sequence replay buffer for DreamerV3: one stream of steps, sampled as fixed-length windows.

Steps are stored in the order they happen, episodes back to back. A sampled window starts
uniformly anywhere in the stored stream and may cross episode boundaries: the ``is_first``
flag of the next episode's first step resets the latent there, as in DreamerV3. Beyond
``capacity`` the oldest steps are overwritten. Storage grows by doubling, so a short run
never allocates the full capacity.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

_FIELDS = ("obs", "action", "reward", "is_first", "is_terminal")


class SequenceReplay:
    """Steps ``(obs, action that led to obs, reward, is_first, is_terminal)``."""

    def __init__(self, capacity: int, obs_size: int, action_size: int):
        self.capacity, self.obs_size, self.action_size = capacity, obs_size, action_size
        self.size, self.pos = 0, 0  # pos: where the next step goes
        self._data = self._empty(min(capacity, 1024))

    def _empty(self, n: int) -> dict[str, np.ndarray]:
        return {"obs": np.zeros((n, self.obs_size), np.float32),
                "action": np.zeros((n, self.action_size), np.float32),
                "reward": np.zeros(n, np.float32), "is_first": np.zeros(n, bool),
                "is_terminal": np.zeros(n, bool)}

    def __len__(self) -> int:
        return self.size

    def add(self, obs: np.ndarray, action: np.ndarray, reward: float, is_first: bool,
            is_terminal: bool) -> None:
        n = len(self._data["reward"])
        if self.pos == n and n < self.capacity:  # grow (only before the buffer is full)
            bigger = self._empty(min(2 * n, self.capacity))
            for k, v in self._data.items():
                bigger[k][:n] = v
            self._data = bigger
        step = {"obs": obs, "action": action, "reward": reward, "is_first": is_first,
                "is_terminal": is_terminal}
        for k in _FIELDS:
            self._data[k][self.pos] = step[k]
        self.pos = (self.pos + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def _chronological(self) -> np.ndarray:
        oldest = self.pos if self.size == self.capacity else 0
        return (oldest + np.arange(self.size)) % self.capacity

    def sample(self, batch: int, length: int, rng: np.random.Generator
               ) -> dict[str, np.ndarray]:
        """``batch`` windows of ``length`` consecutive steps, each ``[batch, length, ...]``."""
        if self.size < length:
            raise ValueError(f"{self.size} steps stored, fewer than a sequence of {length}")
        oldest = self.pos if self.size == self.capacity else 0
        starts = rng.integers(0, self.size - length + 1, size=batch)
        idx = (oldest + starts[:, None] + np.arange(length)) % self.capacity
        return {k: v[idx] for k, v in self._data.items()}

    def save(self, path: Path) -> None:
        """All stored steps, oldest first, as an ``.npz`` written to exactly ``path``."""
        order = self._chronological()
        with Path(path).open("wb") as f:
            np.savez(f, capacity=self.capacity, **{k: v[order] for k, v in self._data.items()})

    def load(self, path: Path) -> None:
        """Replace the contents by those saved at ``path`` (the capacity stays this one's)."""
        with np.load(path) as saved:
            steps = {k: saved[k][-self.capacity:] for k in _FIELDS}
        n = len(steps["reward"])
        self._data = self._empty(max(min(self.capacity, 1024), n))
        for k, v in steps.items():
            self._data[k][:n] = v
        self.size, self.pos = n, n % self.capacity
