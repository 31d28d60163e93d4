"""The validation module (adsmc.checks): one rule and one message per kind of value,
tried with values of every Python and numpy kind."""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import adsmc
from adsmc.checks import (FINITE, NONNEGATIVE, POSITIVE, Bound, as_vector, choice, expected_number, flag, integer,
                          number, numbers, path, per_joint, real)

#: values that are not real numbers, whatever numpy or float() would make of them
NOT_NUMBERS = [True, False, np.bool_(True), "2", b"2", 1 + 2j, np.complex128(1), None, [1.0], {}, object()]
anything = st.one_of(st.none(), st.booleans(), st.integers(), st.floats(), st.text(max_size=3), st.complex_numbers(),
                     st.lists(st.floats(), max_size=3), st.binary(max_size=3))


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
        ([True, 1.0], "q must be a vector of 2 numbers, got list [True, 1.0]"),
        ([1 + 1j, 0.0], "q must be a vector of 2 numbers, got list [(1+1j), 0.0]"),
        ("12", "q must be a vector of 2 numbers, got str '12'"),
        (np.array([True, False]), "q must be a vector of 2 numbers, got ndarray [True, False]"),
    ],
)
def test_bad_vectors_are_refused(value, message):
    with pytest.raises(adsmc.InputError) as caught:
        as_vector("q", value, 2)
    assert str(caught.value) == message


def test_lists_integer_arrays_and_float64_arrays_become_float64_vectors():
    vector = as_vector("v", [1, 2, 3], 3)
    assert vector.dtype == np.float64 and vector.tolist() == [1.0, 2.0, 3.0]
    assert as_vector("v", np.arange(3), 3).dtype == np.float64
    given_array = np.zeros(3)
    assert as_vector("v", given_array, 3) is given_array  # the hot loops' fast path copies nothing


@pytest.mark.parametrize("value", [0, -1.5, float("nan"), float("inf"), *NOT_NUMBERS])
def test_a_positive_number_is_finite_above_zero_and_nothing_else(value):
    with pytest.raises(adsmc.InputError) as caught:
        number("payload mass", value, POSITIVE, "kg")
    assert str(caught.value).startswith("payload mass must be a number > 0 [kg], got ")


@given(anything)
def test_number_accepts_exactly_the_finite_reals(value):
    accepted = isinstance(value, (int, float)) and not isinstance(value, bool) and abs(value) <= 1.7976931348623157e308
    if accepted:
        assert number("x", value, FINITE) == float(value)
    else:
        with pytest.raises(adsmc.InputError, match="^x must be a finite number, got "):
            number("x", value, FINITE)


def test_numpy_numbers_pass_as_plain_ones():
    assert number("dt", np.float32(0.5)) == 0.5 and type(number("dt", 2)) is float
    assert integer("seed", np.int64(3), 0) == 3 and type(integer("seed", np.int64(3), 0)) is int
    assert real(10**400) is None  # beyond float: not a number adsmc can use


@pytest.mark.parametrize("bound, text", [(POSITIVE, "a number > 0"), (NONNEGATIVE, "a number >= 0"),
                                         (FINITE, "a finite number"), (Bound(0, 240, low_open=True), "a number in (0, 240]")])
def test_each_bound_says_what_it_asks(bound, text):
    assert expected_number(bound) == text
    assert expected_number(bound, "s") == text + " [s]"


@pytest.mark.parametrize("value", [0, 2.0, True, "3", None, np.bool_(True)])
def test_an_integer_is_an_int_at_or_above_its_minimum(value):
    with pytest.raises(adsmc.InputError) as caught:
        integer("workers", value, 1)
    assert str(caught.value).startswith("workers must be an integer >= 1, got ")


def test_an_integer_may_have_a_maximum():
    assert integer("bits", 52, 1, 52) == 52
    with pytest.raises(adsmc.InputError, match=r"^bits must be an integer in \[1, 52\], got 53$"):
        integer("bits", 53, 1, 52)


@pytest.mark.parametrize("value", [1, 0, "True", None, 1.0])
def test_a_flag_is_true_or_false_only(value):
    with pytest.raises(adsmc.InputError, match="^ghost must be True or False, got "):
        flag("ghost", value)
    assert flag("ghost", np.bool_(False)) is False


def test_per_joint_broadcasts_a_number_and_refuses_the_rest():
    np.testing.assert_array_equal(per_joint("c", 2, 3), [2.0, 2.0, 2.0])
    np.testing.assert_array_equal(per_joint("c", np.array([1, 2, 3]), 3), [1.0, 2.0, 3.0])
    for bad in ([1.0, 2.0], [1.0, -2.0, 3.0], [1.0, True, 3.0], "15", True, [[1.0, 2.0, 3.0]], np.nan):
        with pytest.raises(adsmc.GainError) as caught:
            per_joint("c", bad, 3, error=adsmc.GainError)
        assert str(caught.value).startswith("c must be a number > 0 or 3 of them (one per joint), got ")


def test_numbers_is_a_list_of_given_length():
    assert numbers("home", (1, 2.5)) == [1.0, 2.5]
    for bad in ([1, "x"], [True], 3.0, [[1.0]], [np.inf]):
        with pytest.raises(adsmc.InputError, match="^home must be a list of finite numbers, got "):
            numbers("home", bad)
    with pytest.raises(adsmc.InputError, match=r"^a must be a list of 8 finite numbers, got \[1.0, 2.0\]$"):
        numbers("a", [1.0, 2.0], 8)


def test_choice_names_the_options():
    with pytest.raises(adsmc.InputError) as caught:
        choice("mode", "euler", ("sampled", "continuous"))
    assert str(caught.value) == "mode must be one of 'sampled', 'continuous', got 'euler'"
    with pytest.raises(adsmc.InputError):
        choice("mode", ["sampled"], ("sampled",))  # an unhashable value is refused, not a TypeError


def test_paths_are_strings_or_path_likes_without_nul_bytes(tmp_path):
    assert path("out", tmp_path) == tmp_path
    assert path("out", "~/x") == Path.home() / "x"
    for bad in ("", "a\0b", 3, None, b"x"):
        with pytest.raises(adsmc.InputError, match="^out must be a path"):
            path("out", bad)


@pytest.mark.parametrize("make", [
    lambda: adsmc.Sensor(delay=True),
    lambda: adsmc.Sensor(position_noise=True),
    lambda: adsmc.ADSMC(adsmc.PaperTwoDof(), delta=True),
    lambda: adsmc.ADSMC(adsmc.PaperTwoDof(), delta="15"),
    lambda: adsmc.ADSMC(adsmc.PaperTwoDof(), epsilon=True),
    lambda: adsmc.ClassicSMC(adsmc.PaperTwoDof(), c=[4, True]),
    lambda: adsmc.Sinusoid([0, 0], True, 1.0),
    lambda: adsmc.PaperTwoDof(check_positive_definite="no"),
])
def test_bools_and_strings_are_refused_by_every_entry_point_alike(make):
    """A bool or a string of digits is not a number anywhere (it once was for some)."""
    with pytest.raises(adsmc.InputError):
        make()


def test_a_0d_array_is_a_number_and_a_seed_may_be_none():
    """As before the one validation module: numpy's 0-d arrays of reals are numbers; a
    sensor's seed None draws fresh entropy."""
    assert number("dt", np.array(0.5)) == 0.5
    np.testing.assert_array_equal(adsmc.ADSMC(adsmc.PaperTwoDof(), delta=np.array(15.0)).delta, [15.0, 15.0])
    assert adsmc.Sensor(seed=None).seed is None
    with pytest.raises(adsmc.InputError):
        number("dt", np.array(True))
