"""The paper's closed-form model (adsmc.paper.model): eq. (28) with Table 1."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

import adsmc
from adsmc.paper import table1

TABLE1 = np.array([6.11, -2.89, -4.24, 3.01, 2.05, 1.92, 1.60, -8.32]) * 1e-3
TABLE1_RANGE = np.array([0.9, 0.43, 1.01, 0.52, 0.15, 0.23, 0.05, 2.78]) * 1e-3


def printed_eq28(a, q, v):
    """Eq. (28) typed from the paper, term by term: (M, V = C v + G)."""
    a1, a2, a3, a4, a5, a6, a7, a8 = a
    q2 = q[1]
    dq1, dq2 = v
    m11 = a1 + a2 * math.cos(2 * q2) + a3 * math.sin(2 * q2) + a4 * math.cos(q2) + a5 * math.sin(q2)
    v1 = (
        -2 * a2 * dq1 * dq2 * math.sin(2 * q2)
        + 2 * a3 * dq1 * dq2 * math.cos(2 * q2)
        + a4 * dq1 * dq2 * math.cos(q2)
        - a5 * dq1 * dq2 * math.sin(q2)
    )
    v2 = (
        2 * a2 * dq1**2 * math.cos(q2) * math.sin(q2)
        - a3 * dq1**2 * math.cos(2 * q2)
        - 0.5 * a4 * dq1**2 * math.cos(q2)
        + 0.5 * a5 * dq1**2 * math.sin(q2)
        + a7 * math.sin(q2)
        + a8 * math.cos(q2)
    )
    return np.array([[m11, 0.0], [0.0, a6]]), np.array([v1, v2])


def random_states(rng, count=200):
    for _ in range(count):
        yield rng.uniform(-2, 2, 2), rng.uniform(-3, 3, 2), rng.uniform(-5, 5, 2)


def mass_matrix_rate(model, q, v, h=1e-6):
    return (model.mass_matrix(q + h * v) - model.mass_matrix(q - h * v)) / (2 * h)


def test_table1_is_read_from_the_robot_file_in_si_units():
    nominal, half_width = table1()
    np.testing.assert_allclose(nominal, TABLE1, rtol=1e-15)
    np.testing.assert_allclose(half_width, TABLE1_RANGE, rtol=1e-15)
    np.testing.assert_array_equal(adsmc.PaperTwoDof().a, nominal)


def test_printed_form_is_eq28_as_printed(rng):
    model = adsmc.PaperTwoDof()
    for q, v, _ in random_states(rng):
        M, V = printed_eq28(TABLE1, q, v)
        np.testing.assert_allclose(model.mass_matrix(q), M, rtol=1e-14, atol=1e-18)
        np.testing.assert_allclose(model.nonlinear_effects(q, v), V, rtol=1e-12, atol=1e-18)
        np.testing.assert_allclose(model.gravity(q), printed_eq28(TABLE1, q, np.zeros(2))[1], atol=1e-18)


def test_printed_form_violates_passivity_and_consistent_forms_keep_it(rng):
    """The erratum: with the printed m11, dM/dt - 2C is not skew-symmetric.

    Checked without choosing a factorization of C: for every valid C,
    v^T (dM/dt - 2C) v = v^T dM/dt v - 2 v^T (n - G); it must vanish for a
    rigid-body model and does not for the printed form.
    """
    a4, a5 = TABLE1[3], TABLE1[4]
    for form in adsmc.paper.FORMS:
        model = adsmc.PaperTwoDof(form=form)
        for q, v, _ in random_states(rng):
            power = v @ mass_matrix_rate(model, q, v) @ v - 2 * v @ (model.nonlinear_effects(q, v) - model.gravity(q))
            scale = np.abs(model.a[:5]).sum() * np.abs(v).max() ** 3  # bounds |v^T dM/dt v|
            if form == "printed":
                # d/dq2 of (a4 cos + a5 sin) minus d/dq2 of (a4 sin + a5 cos), times q1'^2 q2'
                s2, c2 = math.sin(q[1]), math.cos(q[1])
                expected = v[0] ** 2 * v[1] * ((-a4 * s2 + a5 * c2) - (a4 * c2 - a5 * s2))
                assert power == pytest.approx(expected, rel=1e-6, abs=1e-9 * scale)
            else:
                assert abs(power) <= 1e-8 * scale
                N = mass_matrix_rate(model, q, v) - 2 * model.coriolis_matrix(q, v)
                np.testing.assert_allclose(N, -N.T, atol=1e-8 * scale / np.abs(v).max())
    model = adsmc.PaperTwoDof()
    q, v = np.array([0.0, 0.3]), np.array([1.0, 1.0])
    N = mass_matrix_rate(model, q, v) - 2 * model.coriolis_matrix(q, v)
    assert abs(N[0, 0]) > 1e-3  # a diagonal entry of a skew-symmetric matrix would be 0


def test_the_printed_coriolis_terms_are_those_of_the_swapped_mass_matrix(rng):
    printed, swapped = adsmc.PaperTwoDof(form="printed"), adsmc.PaperTwoDof(form="swapped")
    christoffel = adsmc.PaperTwoDof(form="christoffel")
    for q, v, _ in random_states(rng, 50):
        np.testing.assert_allclose(printed.nonlinear_effects(q, v), swapped.nonlinear_effects(q, v), atol=1e-18)
        np.testing.assert_allclose(printed.mass_matrix(q), christoffel.mass_matrix(q), atol=1e-18)
        a = TABLE1
        expected_m11 = a[0] + a[1] * math.cos(2 * q[1]) + a[2] * math.sin(2 * q[1]) + a[3] * math.sin(q[1]) + a[4] * math.cos(q[1])
        assert swapped.mass_matrix(q)[0, 0] == pytest.approx(expected_m11, rel=1e-14)


def test_forward_dynamics_inverts_inverse_dynamics(rng):
    for form in adsmc.paper.FORMS:
        model = adsmc.PaperTwoDof(form=form)
        for q, v, a in random_states(rng, 50):
            tau = model.inverse_dynamics(q, v, a)
            np.testing.assert_allclose(model.forward_dynamics(q, v, tau), a, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("form, interval", [("printed", (-3.12, -2.15)), ("swapped", (-3.03, -2.12))])
def test_mass_matrix_is_not_positive_definite_in_the_documented_interval(form, interval):
    model = adsmc.PaperTwoDof(form=form)
    lower = brentq(model.m11, -3.3, -2.7)
    upper = brentq(model.m11, -2.6, -1.9)
    assert (round(lower, 2), round(upper, 2)) == interval
    assert model.is_positive_definite([0.0, upper + 1e-3]) and not model.is_positive_definite([0.0, upper - 1e-3])


def test_non_positive_definite_state_is_refused_with_a_clear_error():
    model = adsmc.PaperTwoDof()
    worst = minimize_scalar(model.m11, bounds=(-3.0, -2.3), method="bounded")
    assert worst.x == pytest.approx(-2.64, abs=0.01)
    assert worst.fun == pytest.approx(-2.64e-3, abs=0.01e-3)
    with pytest.raises(adsmc.NotPositiveDefiniteError) as caught:
        model.mass_matrix([0.0, -2.64])
    assert str(caught.value) == (
        "eq. (28) (printed form) is not positive definite at q2 = -2.64 rad: m11 = -0.00264374, "
        "m22 = a6 = 0.00192 (both must be > 0); with Table 1 m11 < 0 for q2 in about [-3.12, -2.15] rad "
        "(printed form)"
    )
    assert isinstance(caught.value, ValueError)
    with pytest.raises(adsmc.NotPositiveDefiniteError):
        model.forward_dynamics([0.0, -2.64], [0, 0], [0, 0])
    unchecked = adsmc.PaperTwoDof(check_positive_definite=False)
    assert unchecked.mass_matrix([0.0, -2.64])[0, 0] == pytest.approx(-2.64374e-3, rel=1e-5)


def test_bad_construction_is_refused():
    with pytest.raises(adsmc.InputError) as caught:
        adsmc.PaperTwoDof(form="transposed")
    assert str(caught.value) == "form must be one of 'printed', 'christoffel', 'swapped', got 'transposed'"
    with pytest.raises(adsmc.InputError) as caught:
        adsmc.PaperTwoDof(a=[1.0] * 7)
    assert str(caught.value) == "a must have shape (8,), got shape (7,)"


def test_configuration_space_is_euclidean():
    model = adsmc.PaperTwoDof()
    np.testing.assert_allclose(model.difference([0.1, 0.2], [0.4, -0.1]), [0.3, -0.3], rtol=1e-15)
    np.testing.assert_allclose(model.integrate([0.1, 0.2], [0.3, -0.3]), [0.4, -0.1], rtol=1e-15)
    np.testing.assert_array_equal(model.neutral(), [0.0, 0.0])
    assert (model.nq, model.nv) == (2, 2)
