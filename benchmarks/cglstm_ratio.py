"""The causal CGLSTM cell against ``nn.LSTM``, round by round (issue-3 target: ≤ 1.5×).

    .venv/bin/python benchmarks/cglstm_ratio.py [--threads 1] [--rounds 8]

``sequence_models.py`` keeps each model's fastest median, which a lucky round for one
model can skew on a shared machine. Here the two alternate, and each round gives one
ratio; the median ratio and its range are reported, with the cell's own ``nn.LSTM``
timed alone beside them. Batch 128 × 28 steps × hidden 128, forward + backward.
"""

from __future__ import annotations

import argparse
import statistics

import torch
from torch.utils import benchmark

from thesis_lib.models import CGLSTM, LSTM


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--rounds", type=int, default=8)
    a = ap.parse_args()
    torch.manual_seed(0)
    torch.set_num_threads(a.threads)
    x = torch.randn(128, 28, 28)
    lstm, cell = LSTM(28, 128), CGLSTM(28, 128)

    def ms(stmt: str, env: dict) -> float:
        t = benchmark.Timer(stmt, globals=env, num_threads=a.threads)
        return t.blocked_autorange(min_run_time=0.5).median * 1e3

    times = {"nn.LSTM": [], "the cell's own nn.LSTM": [], "CGLSTM cell": []}
    for _ in range(a.rounds):
        times["nn.LSTM"].append(ms("m(x)[0].sum().backward()", {"m": lstm, "x": x}))
        times["the cell's own nn.LSTM"].append(ms("m.lstm(x)[0].sum().backward()",
                                                  {"m": cell, "x": x}))
        times["CGLSTM cell"].append(ms("m(x)[0].sum().backward()", {"m": cell, "x": x}))
    ratios = [c / r for r, c in zip(times["nn.LSTM"], times["CGLSTM cell"], strict=True)]
    print(f"{a.threads} thread(s), {a.rounds} rounds, torch {torch.__version__}")
    for name, v in times.items():
        print(f"  {name:24s} median {statistics.median(v):6.2f} ms  "
              f"(min {min(v):.2f}, max {max(v):.2f})")
    print(f"  cell / nn.LSTM per round: median {statistics.median(ratios):.3f} "
          f"(min {min(ratios):.3f}, max {max(ratios):.3f})")


if __name__ == "__main__":
    main()
