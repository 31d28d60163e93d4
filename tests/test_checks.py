"""Argument validation (adsmc.checks)."""

import numpy as np
import pytest

import adsmc
from adsmc.checks import as_vector


def test_huge_finite_values_pass_although_their_sum_overflows():
    np.testing.assert_array_equal(as_vector("q", [1e308, 1e308], 2), [1e308, 1e308])


@pytest.mark.parametrize(
    "value, message",
    [
        ([np.inf, -np.inf], "q must be finite, got [inf, -inf] (non-finite at index [0, 1])"),
        ([1.0, np.nan], "q must be finite, got [1.0, nan] (non-finite at index [1])"),
        ([[1.0, 2.0]], "q must have shape (2,), got shape (1, 2)"),
        (None, "q must be a vector of 2 numbers, got NoneType None"),
        (["a", "b"], "q must be a vector of 2 numbers, got list ['a', 'b']"),
    ],
)
def test_bad_vectors_are_refused(value, message):
    with pytest.raises(adsmc.InputError) as caught:
        as_vector("q", value, 2)
    assert str(caught.value) == message


def test_lists_and_integers_become_float_vectors():
    vector = as_vector("v", [1, 2, 3], 3)
    assert vector.dtype == np.float64 and vector.tolist() == [1.0, 2.0, 3.0]
