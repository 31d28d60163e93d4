"""The paper's controller (adsmc.controllers.adsmc)."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import adsmc

MODELS = ["paper", "fixture_robot", "ur5"]


@pytest.fixture
def paper():
    return adsmc.PaperTwoDof()


@pytest.fixture(params=MODELS)
def model(request):
    return request.getfixturevalue(request.param)


def sat(x):
    return np.minimum(1.0, np.maximum(-1.0, x))


def eq18_fresh(model, q, v, q_d, v_d, a_d, delta=15, h=2, K=0.5, c=40, Delta=0.01, beta0=0.01, gamma0=0.01):
    """Eq. (18) expanded by hand, with beta = beta0 and gamma_hat = gamma0."""
    M, n = model.mass_matrix(q), model.nonlinear_effects(q, v)
    e = model.difference(q_d, q)
    de = v - v_d
    alpha = e + de - beta0
    D_hat = (delta + gamma0) * alpha
    s = de + e + h * sat(e / Delta)
    sigma = s - alpha
    return -M @ (-np.linalg.solve(M, n) - a_d + v - v_d + D_hat + c * sigma + K * sat(sigma / Delta))


def random_reference(model, rng, spread):
    q_d = model.random_configuration(rng) if hasattr(model, "random_configuration") else rng.uniform(-1.5, 1.5, 2)
    q = model.integrate(q_d, rng.uniform(-spread, spread, model.nv))
    return q, rng.uniform(-1, 1, model.nv), q_d, rng.uniform(-1, 1, model.nv), rng.uniform(-3, 3, model.nv)


@pytest.mark.parametrize("spread", [0.002, 0.5], ids=["inside boundary layer", "outside"])
@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_fresh_controller_is_eq18_with_beta0_and_gamma0(model, rng, spread, backend):
    for _ in range(100):
        q, v, q_d, v_d, a_d = random_reference(model, rng, spread)
        v = v_d + rng.uniform(-spread, spread, model.nv)
        tau = adsmc.ADSMC(model, backend=backend).compute(0.0, q, v, q_d, v_d, a_d)
        expected = eq18_fresh(model, q, v, q_d, v_d, a_d)
        np.testing.assert_allclose(tau, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())


def test_both_regimes_of_sat_are_exercised(rng):
    inside = np.abs(adsmc.ADSMC(adsmc.PaperTwoDof())._switch(np.full(2, 0.004)))
    outside = np.abs(adsmc.ADSMC(adsmc.PaperTwoDof())._switch(np.full(2, 0.5)))
    np.testing.assert_allclose(inside, 0.4)
    np.testing.assert_array_equal(outside, 1.0)


def test_sign_switching_is_the_literal_law(paper, rng):
    q, v, q_d, v_d, a_d = random_reference(paper, rng, 0.3)
    tau = adsmc.ADSMC(paper, switching="sign").compute(0.0, q, v, q_d, v_d, a_d)
    expected = eq18_fresh(paper, q, v, q_d, v_d, a_d, Delta=1e-300)  # sat(x / 0) = sgn(x)
    np.testing.assert_allclose(tau, expected, rtol=1e-12)


def test_per_joint_gains_broadcast(ur5, rng):
    q, v, q_d, v_d, a_d = random_reference(ur5, rng, 0.3)
    scalar = adsmc.ADSMC(ur5, c=30.0, h=1.5).compute(0.0, q, v, q_d, v_d, a_d)
    vector = adsmc.ADSMC(ur5, c=[30.0] * 6, h=np.full(6, 1.5)).compute(0.0, q, v, q_d, v_d, a_d)
    np.testing.assert_array_equal(scalar, vector)
    mixed = adsmc.ADSMC(ur5, c=[30.0, 30.0, 30.0, 30.0, 30.0, 10.0])
    assert not np.allclose(mixed.compute(0.0, q, v, q_d, v_d, a_d), scalar)


def held_observer_ode(y, u, beta0, gamma0, dt, delta=15.0, epsilon=10.0, leakage=0.0):
    """(8), (11) integrated numerically under the zero-order hold (alpha = y - beta), for
    the exact update."""

    def rhs(_, x):
        beta, gamma = x[:-1], x[-1]
        alpha = y - beta
        return np.concatenate([u + (delta + gamma) * alpha, [epsilon * alpha @ alpha - leakage * gamma]])

    solution = solve_ivp(rhs, (0, dt), np.concatenate([beta0, [gamma0]]), rtol=1e-12, atol=1e-14)
    return solution.y[:-1, -1], solution.y[-1, -1]


def held_inputs(model, tau, q, v, q_d, v_d, a_d):
    """y = e + de and u = M^-1 (tau - n) + v - v_d - a_d held after a call that applied tau."""
    return model.difference(q_d, q) + v - v_d, model.forward_dynamics(q, v, tau) + v - v_d - a_d


def observer_update_error(paper, state, dt, **gains):
    controller = adsmc.ADSMC(paper, **gains)
    tau = controller.compute(0.0, *state)
    y, u = held_inputs(paper, tau, *state)
    ode_gains = {key: gains[key] for key in ("leakage",) if key in gains}
    beta, gamma = held_observer_ode(y, u, controller.beta0, controller.gamma0, dt, **ode_gains)
    controller.compute(dt, *state)
    return np.abs(controller.beta - beta).max(), abs(controller.gamma_hat - gamma)


@pytest.mark.parametrize("gains", [{}, {"leakage": 3.0}, {"backend": "numpy"}, {"backend": "numpy", "leakage": 3.0}])
def test_observer_update_matches_the_held_ode_to_second_order(paper, rng, gains):
    """Exact for the linear part of (8); the gamma_hat coupling is second order."""
    state = random_reference(paper, rng, 0.3)
    beta_error, gamma_error = observer_update_error(paper, state, 1e-3, **gains)
    assert beta_error <= 1e-6 and gamma_error <= 1e-6  # from a start far off the surface (|u| ~ 90)
    coarse, fine = observer_update_error(paper, state, 0.02, **gains)[0], observer_update_error(paper, state, 0.01, **gains)[0]
    assert coarse / fine >= 6  # local error O(dt^3)


def test_first_call_and_reset_integrate_nothing(paper, rng):
    controller = adsmc.ADSMC(paper, beta0=[0.02, -0.01], gamma0=0.5)
    q, v, q_d, v_d, a_d = random_reference(paper, rng, 0.3)
    first = controller.compute(5.0, q, v, q_d, v_d, a_d)
    np.testing.assert_array_equal(controller.beta, [0.02, -0.01])
    controller.compute(5.1, q, v, q_d, v_d, a_d)
    assert controller.gamma_hat > 0.5
    controller.reset()
    np.testing.assert_array_equal(controller.compute(7.0, q, v, q_d, v_d, a_d), first)
    assert controller.gamma_hat == 0.5


def test_state_is_read_only(paper, rng):
    controller = adsmc.ADSMC(paper)
    controller.compute(0.0, *random_reference(paper, rng, 0.3))
    for name in ("alpha", "d_hat", "s", "sigma", "beta"):
        before = getattr(controller, name)
        getattr(controller, name)[0] += 1.0
        np.testing.assert_array_equal(getattr(controller, name), before)
        with pytest.raises(AttributeError):
            setattr(controller, name, before)
    np.testing.assert_allclose(controller.d_hat, (15 + 0.01) * controller.alpha)
    np.testing.assert_allclose(controller.sigma, controller.s - controller.alpha)


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_saturated_torque_is_applied_and_seen_by_the_observer(fixture_robot, rng, backend):
    state = random_reference(fixture_robot, rng, 0.5)
    free = adsmc.ADSMC(fixture_robot).compute(0.0, *state)
    limit = 0.5 * np.abs(free)
    controller = adsmc.ADSMC(fixture_robot, torque_limit=limit, backend=backend)
    tau = controller.compute(0.0, *state)
    np.testing.assert_allclose(np.abs(tau), limit)
    # the next update integrates (8) with M^-1 (tau_applied - n), not the commanded acceleration
    y, u = held_inputs(fixture_robot, tau, *state)
    beta, _ = held_observer_ode(y, u, controller.beta0, controller.gamma0, 1e-3)
    controller.compute(1e-3, *state)
    np.testing.assert_allclose(controller.beta, beta, atol=1e-6)
    _, u_commanded = held_inputs(fixture_robot, free, *state)
    beta_commanded, _ = held_observer_ode(y, u_commanded, controller.beta0, controller.gamma0, 1e-3)
    assert np.abs(beta_commanded - beta).max() > 1e-3  # the test can tell the two apart


def test_urdf_torque_limits(fixture_robot):
    np.testing.assert_array_equal(adsmc.ADSMC(fixture_robot, torque_limit="urdf").torque_limit, [1.0, 1.0])
    with pytest.raises(adsmc.GainError) as caught:
        adsmc.ADSMC(adsmc.PaperTwoDof(), torque_limit="urdf")
    assert str(caught.value) == "torque_limit='urdf' needs an effort limit > 0 on every joint; none for base_yaw, elbow"


def test_gamma_max_and_leakage_bound_the_estimate_under_noise(paper):
    rng = np.random.default_rng(3)
    bounded, leaky, faithful = adsmc.ADSMC(paper, gamma_max=2.0), adsmc.ADSMC(paper, leakage=5.0), adsmc.ADSMC(paper)
    q_d = np.zeros(2)
    leaky_history = []
    for k in range(3000):
        q = q_d + rng.normal(0, 0.01, 2)
        v = rng.normal(0, 0.5, 2)
        for controller in (bounded, leaky, faithful):
            controller.compute(k * 1e-3, q, v, q_d, np.zeros(2), np.zeros(2))
        leaky_history.append(leaky.gamma_hat)
    assert bounded.gamma_hat == 2.0
    assert faithful.gamma_hat > 5.0  # (11) only grows: the drift gamma_max and leakage prevent
    # leakage: gamma_hat settles (its last second no higher than its second one), far below the drift
    assert max(leaky_history[2000:]) <= 1.2 * max(leaky_history[1000:2000])
    assert leaky.gamma_hat < 0.5 * faithful.gamma_hat
