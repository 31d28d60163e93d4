"""Every controller tracks a sinusoid on the nominal plant (a minimal fixed-step loop:
controller at 1 kHz with zero-order hold, plant by RK4)."""

import numpy as np
import pytest

import adsmc

CONTROLLERS = {"adsmc": adsmc.ADSMC, "smc": adsmc.ClassicSMC, "ctc": adsmc.ComputedTorque}
# RMSE bounds [rad] over 3 s, starting on the reference: what is left is the 1 ms
# zero-order hold (measured: ADSMC ~5e-6, SMC <= 8e-6, CTC <= 9e-5 rad).
BOUNDS = {"adsmc": 2e-5, "smc": 3e-5, "ctc": 3e-4}


def track(robot, controller, duration=3.0, dt=1e-3):
    amplitude, omega = 0.3, 2 * np.pi * 0.5
    center = robot.home

    def reference(t):
        return (
            robot.integrate(center, np.full(robot.nv, amplitude * np.sin(omega * t))),
            np.full(robot.nv, amplitude * omega * np.cos(omega * t)),
            np.full(robot.nv, -amplitude * omega**2 * np.sin(omega * t)),
        )

    q, v = reference(0.0)[0], reference(0.0)[1]
    errors = []
    for k in range(int(round(duration / dt))):
        t = k * dt
        q_d, v_d, a_d = reference(t)
        errors.append(robot.difference(q_d, q))
        tau = controller.compute(t, q, v, q_d, v_d, a_d)

        def f(q_, v_):
            return v_, robot.forward_dynamics(q_, v_, tau)

        k1 = f(q, v)
        k2 = f(robot.integrate(q, 0.5 * dt * k1[0]), v + 0.5 * dt * k1[1])
        k3 = f(robot.integrate(q, 0.5 * dt * k2[0]), v + 0.5 * dt * k2[1])
        k4 = f(robot.integrate(q, dt * k3[0]), v + dt * k3[1])
        q = robot.integrate(q, dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]))
        v = v + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    return np.sqrt(np.mean(np.square(errors), axis=0))


@pytest.mark.parametrize("name", CONTROLLERS)
@pytest.mark.parametrize("robot_name", ["fixture_robot", "ur5"])
def test_controller_tracks_a_sinusoid(request, name, robot_name):
    robot = request.getfixturevalue(robot_name)
    rmse = track(robot, CONTROLLERS[name](robot))
    assert np.all(rmse < BOUNDS[name]), f"{name} on {robot.name}: RMSE {rmse}"
