"""The classic SMC baseline (adsmc.controllers.smc) and computed torque."""

import numpy as np
import pytest

import adsmc


def test_classic_smc_is_eq30(fixture_robot, rng):
    c, kappa, phi, f_mid, f_half = 4.0, 5.0, 0.5, 0.003, 0.01
    controller = adsmc.ClassicSMC(fixture_robot, f_mid=f_mid, f_half=f_half)
    for _ in range(100):
        q_d = fixture_robot.random_configuration(rng)
        q = fixture_robot.integrate(q_d, rng.uniform(-0.3, 0.3, 2))
        v, v_d, a_d = rng.uniform(-1, 1, (3, 2))
        M, V = fixture_robot.mass_matrix(q), fixture_robot.nonlinear_effects(q, v)
        e, de = q_d - q, v_d - v
        s = c * e + de
        expected = M @ (c * de + a_d + phi * np.sign(s) + kappa * s) + V - M @ (f_mid - f_half * np.sign(s))
        np.testing.assert_allclose(controller.compute(0.0, q, v, q_d, v_d, a_d), expected, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("spread", [0.001, 0.3], ids=["inside boundary layer", "outside"])
def test_sat_switching_replaces_sgn_with_a_boundary_layer(fixture_robot, rng, spread):
    c, kappa, phi, f_half, boundary = 4.0, 5.0, 0.5, 0.01, 0.02
    controller = adsmc.ClassicSMC(fixture_robot, f_half=f_half, switching="sat", boundary=boundary)
    inside = 0
    for _ in range(100):
        q_d = fixture_robot.random_configuration(rng)
        q = fixture_robot.integrate(q_d, rng.uniform(-spread, spread, 2))
        v_d = rng.uniform(-1, 1, 2)
        v, a_d = v_d + rng.uniform(-spread, spread, 2), rng.uniform(-1, 1, 2)
        s = c * (q_d - q) + (v_d - v)
        sat = np.clip(s / boundary, -1, 1)
        inside += np.sum(np.abs(s) < boundary)
        M, V = fixture_robot.mass_matrix(q), fixture_robot.nonlinear_effects(q, v)
        expected = M @ (c * (v_d - v) + a_d + phi * sat + kappa * s) + V + M @ (f_half * sat)
        np.testing.assert_allclose(controller.compute(0.0, q, v, q_d, v_d, a_d), expected, rtol=1e-12, atol=1e-15)
    assert (inside > 100) == (spread < 0.01)  # the boundary layer was (or was not) where s lay


def test_midpoint_and_half_width_make_the_bound_robust(fixture_robot, rng):
    """With d2 anywhere in [f_mid - f_half, f_mid + f_half]: s s' <= -phi|s| - kappa s^2."""
    f_mid, f_half, phi, kappa = np.array([0.02, -0.01]), np.array([0.05, 0.03]), 0.5, 5.0
    controller = adsmc.ClassicSMC(fixture_robot, f_mid=f_mid, f_half=f_half)
    for _ in range(200):
        q_d = fixture_robot.random_configuration(rng)
        q = fixture_robot.integrate(q_d, rng.uniform(-0.3, 0.3, 2))
        v, v_d, a_d = rng.uniform(-1, 1, (3, 2))
        tau = controller.compute(0.0, q, v, q_d, v_d, a_d)
        d2 = f_mid + f_half * rng.uniform(-1, 1, 2)
        acceleration = fixture_robot.forward_dynamics(q, v, tau) + d2
        s = 4.0 * (q_d - q) + (v_d - v)
        s_dot = 4.0 * (v_d - v) + a_d - acceleration
        assert np.all(s * s_dot <= -phi * np.abs(s) - kappa * s**2 + 1e-9)


def test_computed_torque_is_inverse_dynamics_with_pd(ur5, rng):
    controller = adsmc.ComputedTorque(ur5, kp=[100, 90, 80, 70, 60, 50], kd=20)
    q_d = ur5.random_configuration(rng)
    q = ur5.integrate(q_d, rng.uniform(-0.2, 0.2, 6))
    v, v_d, a_d = rng.uniform(-1, 1, (3, 6))
    expected = ur5.inverse_dynamics(q, v, a_d + 20 * (v_d - v) + np.array([100, 90, 80, 70, 60, 50]) * ur5.difference(q, q_d))
    np.testing.assert_allclose(controller.compute(0.0, q, v, q_d, v_d, a_d), expected, rtol=1e-12)
