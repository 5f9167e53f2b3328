"""§7.4.1's window findings (:mod:`thesis_lib.experiments.ch7_window_study.findings`: Figs 7.5 /
7.6): each check holds, fails and is inconclusive on small constructed results."""

from __future__ import annotations

import pandas as pd
from constructed import spread, tidy

from thesis_lib.experiments.ch7_window_study import findings as WS
from thesis_lib.statistics.evidence import FAILS, HOLDS, INCONCLUSIVE


def windows(train: dict, val: dict | None = None, ms: dict | None = None) -> pd.DataFrame:
    val = val or train
    ms = ms or {w: [1.0] * len(v) for w, v in train.items()}
    return tidy("window", train, "final_train_loss", best_val_loss=val, ms_per_update=ms)


def test_lowest_training_and_validation_loss():
    low64 = windows({16: spread(0.5), 32: spread(0.4), 64: spread(0.1)})
    assert WS.lowest_training_loss(low64).verdict == HOLDS
    assert WS.lowest_validation_loss(low64).verdict == HOLDS
    low16 = windows({16: spread(0.1), 32: spread(0.4), 64: spread(0.5)})
    outcome = WS.lowest_training_loss(low16)  # the windows are named in words, not as ints
    assert outcome.verdict == FAILS and outcome.detail.startswith("16, 32 separated ahead of 64")
    assert WS.lowest_validation_loss(low16).verdict == FAILS
    one_seed = windows({16: [0.5], 32: [0.4], 64: [0.1]})
    assert WS.lowest_training_loss(one_seed).verdict == INCONCLUSIVE
    close = windows({16: spread(0.3, step=0.3), 32: spread(0.3, step=0.3), 64: spread(0.1)})
    outcome = WS.lowest_training_loss(close)
    assert outcome.verdict == INCONCLUSIVE
    assert outcome.detail.startswith("not separated from 16, 32")
    assert WS.lowest_validation_loss(one_seed).verdict == INCONCLUSIVE


def test_training_loss_order_64_then_32_then_16():
    assert WS.training_loss_order(
        windows({16: spread(0.5), 32: spread(0.3), 64: spread(0.1)})).verdict == HOLDS
    assert WS.training_loss_order(
        windows({16: spread(0.2), 32: spread(0.3), 64: spread(0.1)})).verdict == FAILS
    assert WS.training_loss_order(
        windows({16: spread(0.5), 32: spread(0.3, step=0.3), 64: spread(0.1)})
    ).verdict == INCONCLUSIVE


def test_window_16_second_on_validation():
    train = {w: spread(0.3) for w in (16, 32, 64)}
    ahead = windows(train, val={16: spread(0.2), 32: spread(0.4), 64: spread(0.1)})
    outcome = WS.window_16_second_on_validation(ahead)
    assert outcome.verdict == HOLDS and outcome.detail.startswith("window 16")
    behind = windows(train, val={16: spread(0.4), 32: spread(0.2), 64: spread(0.1)})
    assert WS.window_16_second_on_validation(behind).verdict == FAILS
    one = windows({w: [0.3] for w in (16, 32, 64)}, val={16: [0.2], 32: [0.4], 64: [0.1]})
    assert WS.window_16_second_on_validation(one).verdict == INCONCLUSIVE


def test_costliest_update():
    train = {w: spread(0.3) for w in (16, 32, 64)}
    dear = windows(train, ms={16: spread(1.0), 32: spread(2.0), 64: spread(4.0)})
    assert WS.costliest_update(dear).verdict == HOLDS
    cheap = windows(train, ms={16: spread(4.0), 32: spread(2.0), 64: spread(1.0)})
    assert WS.costliest_update(cheap).verdict == FAILS
    level = windows(train, ms={16: spread(1.0, step=1.0), 32: spread(1.0, step=1.0),
                               64: spread(1.2, step=1.0)})
    assert WS.costliest_update(level).verdict == INCONCLUSIVE


def test_the_cost_claim_holds_by_construction_so_it_is_a_consistency_check():
    train = {w: spread(0.3) for w in (16, 32, 64)}
    per_seed = windows(train, ms={16: spread(1.0), 32: spread(2.0), 64: spread(4.0)}).assign(
        final_val_loss=1.0, updates=10)
    table = per_seed.groupby("window")[["final_train_loss", "best_val_loss",
                                        "ms_per_update"]].mean()
    claims = WS.figs_7_5_7_6_claims(per_seed, table, updates=10)
    assert [c.kind for c in claims] == ["finding"] * 4 + ["consistency"]
    assert "costs the most compute" in claims[-1].text
