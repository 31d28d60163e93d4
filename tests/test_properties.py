"""Property tests (hypothesis): over random finite states, references and gains within
their documented ranges, ``compute`` is finite and is eq. (18) on a fresh controller, the
compiled and numpy backends agree along random call sequences, and ``simulate`` returns
finite runs whose recorded error is q (-) q_d."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import adsmc
from test_adsmc import eq18_fresh

FINITE = dict(allow_nan=False, allow_infinity=False)
PROFILE = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def vectors(n, bound):
    return st.lists(st.floats(-bound, bound, **FINITE), min_size=n, max_size=n).map(np.array)


def gain(low, high):
    return st.floats(low, high, **FINITE)


GAINS = st.fixed_dictionaries({
    "delta": gain(0.1, 100), "h": gain(0.01, 20), "K": gain(0.01, 10), "c": gain(0.1, 200),
    "boundary": gain(1e-4, 1.0), "beta0": gain(-1.0, 1.0), "gamma0": gain(0.0, 10.0), "epsilon": gain(0.01, 100),
})


def state(n):
    """(q, v, q_d, v_d, a_d) for a robot of n revolute joints within ±pi, speeds ±10 rad/s."""
    return st.tuples(vectors(n, 3.0), vectors(n, 10.0), vectors(n, 3.0), vectors(n, 10.0), vectors(n, 50.0))


@PROFILE
@given(gains=GAINS, x=state(6))
def test_a_fresh_compute_is_eq18_and_finite(ur5, gains, x):
    tau = adsmc.ADSMC(ur5, **gains).compute(0.0, *x)
    assert np.all(np.isfinite(tau))
    expected = eq18_fresh(ur5, *x, delta=gains["delta"], h=gains["h"], K=gains["K"], c=gains["c"],
                          Delta=gains["boundary"], beta0=gains["beta0"], gamma0=gains["gamma0"])
    np.testing.assert_allclose(tau, expected, rtol=1e-9, atol=1e-9 * (1 + np.abs(expected).max()))


@PROFILE
@given(gains=GAINS, steps=st.lists(st.tuples(st.floats(0.0, 0.05, **FINITE), state(2)), min_size=2, max_size=8))
def test_both_backends_agree_along_any_call_sequence(fixture_robot, gains, steps):
    compiled, reference = (adsmc.ADSMC(fixture_robot, backend=b, **gains) for b in ("numba", "numpy"))
    t = 0.0
    for dt, x in steps:
        t += dt
        a, b = compiled.compute(t, *x), reference.compute(t, *x)
        assert np.all(np.isfinite(a))
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * (1 + np.abs(b).max()))
        np.testing.assert_allclose(compiled.gamma_hat, reference.gamma_hat, rtol=1e-9)


@pytest.mark.parametrize("controller", ["ADSMC", "ClassicSMC", "ComputedTorque"])
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(amplitude=st.floats(0.0, 0.5, **FINITE), frequency=st.floats(0.0, 1.0, **FINITE),
       start=vectors(2, 0.3), speed=vectors(2, 1.0))
def test_simulate_returns_a_finite_run_whose_error_is_q_minus_q_d(fixture_robot, controller, amplitude, frequency,
                                                                   start, speed):
    reference = adsmc.Sinusoid(fixture_robot.home, amplitude, frequency, robot=fixture_robot)
    q0 = fixture_robot.integrate(fixture_robot.home, start)
    result = adsmc.simulate(fixture_robot, getattr(adsmc, controller)(fixture_robot), reference, 0.3, q0=q0, v0=speed)
    for name in ("q", "v", "tau", "e"):
        assert np.all(np.isfinite(getattr(result, name)))
    np.testing.assert_allclose(result.e, result.q - result.q_d, atol=1e-15)
    np.testing.assert_allclose(result.q[0], q0)
