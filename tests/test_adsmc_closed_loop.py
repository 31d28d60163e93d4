"""ADSMC's observer in closed loop, through its continuous-time form: the nominal model as
plant plus a known injected lumped disturbance D(t) (a matched d2), controller and plant
integrated together by ``simulate(mode="continuous")``.

Properties from the paper's proof: alpha' = D - D_hat (from (8)-(10)); D_hat -> D; and
V1 = alpha^T alpha / 2 + (gamma - gamma_hat)^2 / (2 epsilon) of eq. (20) does not
increase while assumption (4), ||D|| <= gamma ||alpha||, holds.
"""

import numpy as np
import pytest

import adsmc

DT, DURATION = 2e-4, 1.5
DELTA, EPSILON = 15.0, 10.0
REFERENCE = adsmc.Sinusoid([0.0, 0.0], 0.3, 0.5)


def closed_loop(robot, controller, disturbance):
    """The run under the lumped disturbance ``disturbance(t)``: samples t, alpha (from
    (10): D_hat / (delta + gamma_hat)), gamma_hat, D, D_hat. (10) itself, against alpha of
    (9) computed by hand, is checked in test_continuous_form_derivatives_by_hand.)"""
    result = adsmc.simulate(robot, controller, REFERENCE, DURATION, dt=DT, mode="continuous", rtol=1e-10, atol=1e-12,
                            disturbance=adsmc.Disturbance(d2=lambda t, q, v: disturbance(t)))
    np.testing.assert_array_equal(result.d_true, [disturbance(t) for t in result.t])  # the recorded D is the injected one
    alpha = result.d_hat / (DELTA + result.gamma_hat[:, None])
    return result.t, alpha, result.gamma_hat, result.d_true, result.d_hat


CONSTANT = np.array([0.4, -0.25])  # [rad/s^2]
AMPLITUDE, OMEGA = np.array([0.5, 0.3]), 3.0  # sinusoidal D: amplitude [rad/s^2], [rad/s]


@pytest.fixture(scope="module")
def constant_run(fixture_robot):
    # start with alpha(0) = 2 D / delta along D, so that (4) holds from t = 0 with a finite gamma
    return closed_loop(fixture_robot, adsmc.ADSMC(fixture_robot, beta0=-2 * CONSTANT / DELTA), lambda t: CONSTANT)


@pytest.fixture(scope="module")
def sinusoid_run(fixture_robot):
    return closed_loop(fixture_robot, adsmc.ADSMC(fixture_robot), lambda t: AMPLITUDE * np.sin(OMEGA * t))


@pytest.mark.parametrize("run", ["constant_run", "sinusoid_run"])
def test_alpha_dot_is_d_minus_d_hat(request, run):
    _, alpha, _, D, D_hat = request.getfixturevalue(run)
    alpha_dot = (alpha[2:] - alpha[:-2]) / (2 * DT)  # central difference, error O(DT^2)
    np.testing.assert_allclose(alpha_dot, (D - D_hat)[1:-1], atol=1e-5)
    assert np.abs(D - D_hat).max() > 100 * 1e-5  # the tolerance is far below what is compared


def test_d_hat_converges_to_a_constant_disturbance(constant_run):
    t, _, _, D, D_hat = constant_run
    late = t >= 1.0
    size = np.linalg.norm(CONSTANT)
    # D - D_hat = alpha': a transient of rate >= delta, then the slow drift of alpha ~ D / (delta +
    # gamma_hat) as (11) keeps raising gamma_hat: ||alpha'|| ~ ||D|| gamma_hat' / delta^2 with
    # gamma_hat' = epsilon ||alpha||^2 <= epsilon ||D||^2 / delta^2
    bound = EPSILON * size**3 / DELTA**4 + 2 * size * np.exp(-DELTA * 1.0)
    error = np.linalg.norm(D - D_hat, axis=1)
    assert error[late].max() <= bound
    assert error[0] >= 0.5 * size  # it started far off
    assert error[-1] >= 0.9 * EPSILON * size**3 / (DELTA + 1) ** 4  # the drift term is real


def test_d_hat_follows_a_sinusoidal_disturbance_within_its_rate_over_delta(sinusoid_run):
    t, _, gamma_hat, D, D_hat = sinusoid_run
    late = t >= 1.0
    # D - D_hat = alpha' is a first-order filter error of bandwidth delta + gamma_hat >= delta
    bound = AMPLITUDE * OMEGA / DELTA
    error = np.abs(D - D_hat)[late].max(axis=0)
    assert np.all(error <= bound), (error, bound)
    assert np.all(error >= 0.5 * bound / (1 + gamma_hat[-1] / DELTA))  # and the bound is not loose


def test_v1_of_eq20_does_not_increase_under_assumption_4(constant_run):
    t, alpha, gamma_hat, D, _ = constant_run
    norm_alpha = np.linalg.norm(alpha, axis=1)
    gamma = (np.linalg.norm(D, axis=1) / norm_alpha).max()  # the least gamma satisfying (4) on this run
    V1 = 0.5 * norm_alpha**2 + (gamma - gamma_hat) ** 2 / (2 * EPSILON)
    assert np.diff(V1).max() <= 1e-12 * V1[0]
    # (22): V1' <= -delta ||alpha||^2, integrated by the trapezoidal rule
    decrease = DELTA * np.sum(0.5 * (norm_alpha[1:] ** 2 + norm_alpha[:-1] ** 2)) * DT
    assert V1[-1] - V1[0] <= -decrease * (1 - 1e-6)
    assert gamma_hat[-1] > gamma_hat[0]  # adaptation was active


def test_continuous_form_derivatives_by_hand(rng):
    robot = adsmc.PaperTwoDof()
    q, v, q_d, v_d, a_d = rng.uniform(-1, 1, (5, 2))
    x = np.array([0.05, -0.02, 0.7])
    controller = adsmc.ADSMC(robot, leakage=2.0)
    out = controller.evaluate(0.0, x, q, v, q_d, v_d, a_d)
    alpha = (q - q_d) + (v - v_d) - x[:2]
    np.testing.assert_allclose(out.d_hat, (DELTA + 0.7) * alpha, rtol=1e-14)
    a_model = robot.forward_dynamics(q, v, out.tau)
    np.testing.assert_allclose(out.dx[:2], a_model + out.d_hat + v - v_d - a_d, rtol=1e-10)  # (8)
    assert out.dx[2] == pytest.approx(EPSILON * alpha @ alpha - 2.0 * 0.7, rel=1e-14)  # (11) with leakage
    capped = adsmc.ADSMC(robot, gamma_max=0.7).evaluate(0.0, x, q, v, q_d, v_d, a_d)
    assert capped.dx[2] == 0.0  # projection at the bound
    assert controller.gamma_hat == controller.gamma0  # evaluate leaves the sampled state alone


@pytest.mark.parametrize("make", [adsmc.ClassicSMC, adsmc.ComputedTorque])
def test_stateless_controllers_have_an_empty_continuous_state(make, rng):
    robot = adsmc.PaperTwoDof()
    controller = make(robot)
    state = rng.uniform(-1, 1, (5, 2))
    out = controller.evaluate(0.0, controller.initial_state(), *state)
    assert controller.state_size == 0 and out.dx.shape == (0,) and out.d_hat is None
    np.testing.assert_array_equal(out.tau, controller.compute(0.0, *state))
