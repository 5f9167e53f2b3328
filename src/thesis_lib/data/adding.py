"""The adding problem (thesis §6.4.3), a standard probe of long-range memory.

Every example is a sequence of ``T`` steps with two input channels. Channel 0 holds numbers
drawn uniformly from [0, 1); channel 1 is a marker that is 1 at exactly two steps and 0
elsewhere, one marked step in each half of the sequence. The target is the sum of the two
marked numbers, so the model must hold the first marked number over up to ``T`` steps while
ignoring everything else. Always predicting 1 (the mean target) gives an MSE of 1/6 ≈ 0.167
(MAE ≈ 0.33), the baseline a model has to beat.

The thesis uses ``T = 1000`` with 100,000 / 50,000 / 50,000 train / validation / test
examples; ``adding_splits`` makes those splits from one seed, each from its own stream.
The author's code trains on batches drawn afresh at every step instead of a fixed training
set; :func:`fresh_batches` draws them, reproducibly, one epoch at a time.
"""

from __future__ import annotations

import zlib
from collections.abc import Iterator

import numpy as np

#: Thesis §6.4.3 sequence length and split sizes.
T_THESIS = 1000
SPLIT_SIZES = {"train": 100_000, "val": 50_000, "test": 50_000}


def _generate(n: int, T: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    if not isinstance(n, int | np.integer) or n < 1:
        raise ValueError(f"n (number of examples) must be an integer >= 1, got {n!r}")
    if not isinstance(T, int | np.integer) or T < 2:
        raise ValueError(f"T (sequence length) must be an integer >= 2 so that each half "
                         f"holds a marker, got {T!r}")
    half = T // 2
    x = np.zeros((n, T, 2), dtype=np.float32)
    x[:, :, 0] = rng.random((n, T), dtype=np.float32)
    rows = np.arange(n)
    first = rng.integers(0, half, size=n)
    second = rng.integers(half, T, size=n)
    x[rows, first, 1] = 1.0
    x[rows, second, 1] = 1.0
    y = x[rows, first, 0] + x[rows, second, 0]
    return x, y.astype(np.float32)


def make_adding(n: int, T: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` examples of length ``T``: (x float32 [n, T, 2], y float32 [n]).

    The same ``seed`` always gives the same arrays.
    """
    return _generate(n, T, np.random.default_rng(seed))


def fresh_batches(batch_size: int, T: int, steps: int, seed: int, epoch: int
                  ) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """One epoch of training on fresh data: ``steps`` batches of ``batch_size`` new
    examples each, as :func:`make_adding` shapes them. The same ``(seed, epoch)`` always
    gives the same batches (so a resumed run sees what an uninterrupted one would), and its
    stream is apart from :func:`make_adding`'s and :func:`adding_splits`' seeds."""
    rng = np.random.default_rng([seed, epoch, zlib.crc32(b"fresh batches")])
    for _ in range(steps):
        yield _generate(batch_size, T, rng)


def adding_splits(T: int = T_THESIS, seed: int = 0,
                  sizes: dict[str, int] | None = None
                  ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Train / val / test sets, each drawn from a random stream keyed by (seed, split name), so that
    changing one split's size leaves the others unchanged. Thesis sizes by default
    (≈1.6 GB of float32 at T = 1000: pass smaller ``sizes`` for quick runs)."""
    sizes = dict(SPLIT_SIZES if sizes is None else sizes)
    return {name: _generate(n, T, np.random.default_rng([seed, zlib.crc32(name.encode())]))
            for name, n in sizes.items()}
