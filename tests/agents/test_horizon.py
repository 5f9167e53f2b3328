"""The entropy → horizon rule of thesis §7.3.2 (Table 7.1)."""

from __future__ import annotations

import numpy as np
import pytest

from thesis_lib.agents import SET_A, SET_B, AdaptiveHorizon, FixedHorizon
from thesis_lib.workbook import thesis


@pytest.mark.parametrize(
    ("entropy", "horizon"),
    [(0.0, 1), (0.5, 2), (1.0, 4), (1.5, 6), (2.0, 8), (2.5, 8),  # the boundaries
     (0.4999999, 1), (0.9999999, 2), (1.4999999, 4), (1.9999999, 6), (2.4999999, 8)],
)
def test_boundaries_are_closed_below_open_above(entropy, horizon):
    assert AdaptiveHorizon(SET_B)(entropy) == horizon


@pytest.mark.parametrize(("entropy", "horizon"), [(-5.0, 1), (-1e-9, 1), (2.5001, 8),
                                                   (100.0, 8), (np.inf, 8), (-np.inf, 1)])
def test_out_of_range_entropies_are_clipped(entropy, horizon):
    assert AdaptiveHorizon()(entropy) == horizon


def test_nan_entropy_is_an_error():
    with pytest.raises(ValueError, match="NaN"):
        AdaptiveHorizon()(float("nan"))
    with pytest.raises(ValueError, match="NaN"):
        AdaptiveHorizon()(np.array([0.1, np.nan]))
    with pytest.raises(ValueError, match="NaN"):
        FixedHorizon(8)(float("nan"))


def test_vectorised_and_scalar_agree():
    grid = np.linspace(-1, 3, 401)
    rule = AdaptiveHorizon()
    assert rule(grid).tolist() == [rule(float(e)) for e in grid]
    assert isinstance(rule(0.7), int)


def test_bins_equal_table_7_1():
    published = thesis.load("table_7_1")
    rows = [(float(a), float(b), int(h)) for a, b, h in published.itertuples(index=False)]
    assert AdaptiveHorizon(SET_B).bins() == rows


def test_set_a_and_bad_sets():
    assert AdaptiveHorizon(SET_A)([0.1, 0.6, 1.1, 1.6, 2.1]).tolist() == [1, 2, 3, 4, 5]
    for bad in ((), (0, 1), (4, 2)):
        with pytest.raises(ValueError):
            AdaptiveHorizon(bad)
    with pytest.raises(ValueError):
        FixedHorizon(0)
    assert FixedHorizon(8)(np.zeros(3)).tolist() == [8, 8, 8]
