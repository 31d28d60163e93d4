"""Argument validation (adsmc.checks)."""

import numpy as np
import pytest

import adsmc
from adsmc.checks import as_vector, integer, positive_number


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


@pytest.mark.parametrize("value", [0, -1.5, float("nan"), float("inf"), True, "2", None])
def test_a_positive_number_is_finite_above_zero_and_not_a_bool(value):
    with pytest.raises(adsmc.InputError) as caught:
        positive_number("payload mass", value, " [kg]")
    assert str(caught.value) == f"payload mass must be a number > 0 [kg], got {value!r}"


def test_numpy_numbers_pass_as_plain_ones():
    assert positive_number("dt", np.float32(0.5)) == 0.5 and type(positive_number("dt", 2)) is float
    assert integer("seed", np.int64(3), 0) == 3 and type(integer("seed", np.int64(3), 0)) is int


@pytest.mark.parametrize("value", [0, 2.0, True, "3", None])
def test_an_integer_is_an_int_at_or_above_its_minimum(value):
    with pytest.raises(adsmc.InputError) as caught:
        integer("workers", value, 1)
    assert str(caught.value) == f"workers must be an integer >= 1, got {value!r}"
