"""Forward+backward time of every sequence model against ``nn.LSTM`` (target: the causal
CGLSTM cell within 1.5x of ``nn.LSTM``), and inference latency per sample.

    .venv/bin/python benchmarks/sequence_models.py [--threads 2] [--batch 128] [--json out.json]

Not a test: timings depend on the machine and on what else it is doing. Run it on a quiet
machine; the Table 6.7 notebook prints the same numbers for its own machine.
"""

from __future__ import annotations

import argparse

import torch

from thesis_lib.models.timing import benchmark_models, contenders


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=torch.get_num_threads())
    ap.add_argument("--batch", type=int, default=128)
    ap.add_argument("--steps", type=int, default=28)
    ap.add_argument("--input", type=int, default=28)
    ap.add_argument("--hidden", type=int, default=128)
    ap.add_argument("--json", help="write the table here as JSON records")
    a = ap.parse_args()
    torch.manual_seed(0)
    df = benchmark_models(contenders(a.input, a.hidden), a.batch, a.steps, a.threads)
    print(f"batch {a.batch} x {a.steps} steps x hidden {a.hidden}, {a.threads} threads, "
          f"torch {torch.__version__}")
    print(df.rename(columns={"x_first": "x nn.LSTM"}).to_string(index=False,
                                                                float_format="%.3f"))
    if a.json:
        df.to_json(a.json, orient="records", indent=2)


if __name__ == "__main__":
    main()
