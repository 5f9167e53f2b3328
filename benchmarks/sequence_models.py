"""Forward+backward time of every sequence model against ``nn.LSTM`` (issue: CGLSTM cell
must stay within 1.5x of ``nn.LSTM``), and inference latency per sample.

    .venv/bin/python benchmarks/sequence_models.py [--threads 2] [--batch 128] [--json out.json]

Uses ``torch.utils.benchmark`` (warm-up, adaptive repeats, median). Not a test: timings
depend on the machine. The chapter-6 notebooks print the same numbers for their machine.
"""

from __future__ import annotations

import argparse
import json

import torch
from torch.utils import benchmark

from thesis_lib.models import CGLSTM, GRU, LSTM, RAU, CGLSTMPublished, EncoderTransformer


def models(i: int, h: int) -> dict[str, torch.nn.Module]:
    return {
        "nn.LSTM": LSTM(i, h),
        "nn.GRU": GRU(i, h),
        "RAU": RAU(i, h),
        "Encoder Transformer": EncoderTransformer(i, h, unused_output=i),
        "CGLSTM cell (causal)": CGLSTM(i, h),
        "CGLSTM published": CGLSTMPublished(i, h),
    }


def time_it(stmt: str, env: dict, threads: int) -> float:
    t = benchmark.Timer(stmt=stmt, globals=env, num_threads=threads)
    return t.blocked_autorange(min_run_time=1.0).median


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=torch.get_num_threads())
    ap.add_argument("--batch", type=int, default=128)
    ap.add_argument("--steps", type=int, default=28)
    ap.add_argument("--input", type=int, default=28)
    ap.add_argument("--hidden", type=int, default=128)
    ap.add_argument("--json", help="write the results here")
    a = ap.parse_args()
    torch.manual_seed(0)
    x = torch.randn(a.batch, a.steps, a.input)
    one = x[:1]
    rows = []
    for name, m in models(a.input, a.hidden).items():
        train = time_it("m(x)[0].sum().backward()", {"m": m, "x": x}, a.threads)
        with torch.inference_mode():
            infer = time_it("m(x)", {"m": m.eval(), "x": one}, a.threads)
        rows.append({"model": name, "fwd_bwd_ms": 1e3 * train, "latency_ms": 1e3 * infer})
    base = rows[0]["fwd_bwd_ms"]
    print(f"batch {a.batch} x {a.steps} steps x hidden {a.hidden}, {a.threads} threads")
    print(f"{'model':<22} {'fwd+bwd ms':>11} {'x nn.LSTM':>10} {'latency ms/sample':>18}")
    for r in rows:
        r["ratio"] = r["fwd_bwd_ms"] / base
        print(f"{r['model']:<22} {r['fwd_bwd_ms']:>11.2f} {r['ratio']:>10.2f} "
              f"{r['latency_ms']:>18.3f}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"config": vars(a), "rows": rows}, f, indent=2)


if __name__ == "__main__":
    main()
