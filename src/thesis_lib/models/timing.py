"""Wall-clock cost of the sequence models: forward+backward per batch, latency per sample.

Uses ``torch.utils.benchmark`` (warm-up, adaptive repeats, median), so numbers are
comparable within one run on one machine; ratios to ``nn.LSTM`` travel better than times.
"""

from __future__ import annotations

import pandas as pd
import torch
from torch import nn
from torch.utils import benchmark

from thesis_lib.models.cglstm import CGLSTM, CGLSTMFeedback, CGLSTMPublished
from thesis_lib.models.recurrent import GRU, LSTM, RAU
from thesis_lib.models.transformer import EncoderTransformer


def contenders(input_size: int = 28, hidden_size: int = 128) -> dict[str, nn.Module]:
    """``nn.LSTM`` first (the reference), then every other model at the same sizes; the
    causal cell twice, with its C++ kernels (where they build) and with PyTorch ops only,
    and the feedback reading of the cell (step by step)."""
    pytorch_cell = CGLSTM(input_size, hidden_size)
    pytorch_cell.fused = False
    return {
        "nn.LSTM": LSTM(input_size, hidden_size),
        "nn.GRU": GRU(input_size, hidden_size),
        "RAU": RAU(input_size, hidden_size),
        "Encoder Transformer": EncoderTransformer(input_size, hidden_size,
                                                  unused_output=input_size),
        "CGLSTM cell (causal)": CGLSTM(input_size, hidden_size),
        "CGLSTM cell, PyTorch ops": pytorch_cell,
        "CGLSTM published": CGLSTMPublished(input_size, hidden_size),
        "CGLSTM feedback (causal)": CGLSTMFeedback(input_size, hidden_size),
    }


def _median(stmt: str, env: dict, threads: int, min_run_time: float) -> float:
    timer = benchmark.Timer(stmt=stmt, globals=env, num_threads=threads)
    return timer.blocked_autorange(min_run_time=min_run_time).median


def benchmark_models(models: dict[str, nn.Module], batch: int = 128, steps: int = 28,
                     threads: int | None = None, min_run_time: float = 1.0, seed: int = 0,
                     rounds: int = 3) -> pd.DataFrame:
    """One row per model: fwd+bwd ms per batch, its ratio to the first model, and
    inference latency in ms for a single sequence.

    The models are timed in ``rounds`` interleaved passes and each keeps its fastest
    median, so a burst of load on a shared machine skews one pass, not the ratios."""
    threads = threads or torch.get_num_threads()
    g = torch.Generator().manual_seed(seed)
    inputs = {name: torch.randn(batch, steps, m.input_size, generator=g)
              for name, m in models.items()}
    best: dict[str, list[float]] = {name: [float("inf")] * 2 for name in models}
    for _ in range(rounds):
        for name, m in models.items():
            x = inputs[name]
            train = _median("m(x)[0].sum().backward()", {"m": m.train(), "x": x}, threads,
                            min_run_time)
            with torch.inference_mode():
                infer = _median("m(x)", {"m": m.eval(), "x": x[:1]}, threads, min_run_time)
            best[name] = [min(best[name][0], train), min(best[name][1], infer)]
    rows = [{"model": name, "fwd_bwd_ms": 1e3 * t, "latency_ms": 1e3 * i}
            for name, (t, i) in best.items()]
    df = pd.DataFrame(rows)
    df.insert(2, "x_first", df["fwd_bwd_ms"] / df["fwd_bwd_ms"].iloc[0])
    df.attrs.update(batch=batch, steps=steps, threads=threads)
    return df
