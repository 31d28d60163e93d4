"""A plant of your own behind the same closed loop: the robot stepped by semi-implicit
(symplectic) Euler in sub-steps, with the disturbances and friction of plant (2), written
through the public protocol only (adsmc.Plant, whose contract adsmc.testing.check_plant
runs). Its error is first order in its step: against our RK4 plant, twice the sub-steps
halve the gap.

Run: python examples/euler_plant.py
"""

import numpy as np

import adsmc
import adsmc.testing


class EulerPlant(adsmc.Plant):
    """``dynamics`` stepped ``steps`` times per control period: v += h v', then
    q = q (+) h (v + d1), the torque held over the period."""

    def __init__(self, dynamics, steps=10):
        self.dynamics, self.steps = dynamics, steps

    def acceleration_at(self, t, q, v, tau):
        """v' of plant (2): M^-1 (tau + friction - n) + d2."""
        if self.friction is not None:
            tau = tau + self.friction.torque(v)
        d2 = self.d2(t, q, v)
        a = self.dynamics.forward_dynamics(q, v, tau)
        return a if d2 is None else a + d2

    def step(self, t, tau, dt):
        first = self.acceleration(t, tau)
        q, v, h = self.q, self.v, dt / self.steps
        for k in range(self.steps):
            a = first if k == 0 else self.acceleration_at(t + k * h, q, v, tau)
            v = v + h * a
            q = self.dynamics.integrate(q, h * self.velocity_at(t + k * h, q, v))
        self.q, self.v = q, v  # new arrays: the record holds the old ones
        return first

    def describe(self):
        return {"engine": "EulerPlant", "substeps": self.steps}


if __name__ == "__main__":
    robot = adsmc.load_robot("paper_2dof")
    reference = adsmc.Sinusoid([0.0, 0.0], 0.3, 0.5)
    adsmc.testing.check_plant(EulerPlant(robot))
    rk4 = adsmc.simulate(robot, adsmc.ComputedTorque(robot), reference, 1.0, q0=[0.1, -0.1])
    for steps in (10, 20, 40):
        euler = adsmc.simulate(robot, adsmc.ComputedTorque(robot), reference, 1.0, q0=[0.1, -0.1],
                               plant=EulerPlant(robot, steps))
        print(f"Euler, {steps:>2} sub-steps per period: largest gap to RK4 {np.abs(euler.q - rk4.q).max():.3g} rad")
