"""Computed torque (inverse dynamics with PD feedback), the textbook baseline:

    tau = M(q) (a_d + kd (v_d - v) + kp (q_d (-) q)) + n(q, v)
"""

from __future__ import annotations

import numpy as np

from ..checks import per_joint
from ..errors import GainError
from .base import Controller

__all__ = ["ComputedTorque"]


class ComputedTorque(Controller):
    """Computed torque on the model ``dynamics``.

    Parameters
    ----------
    dynamics : Dynamics
        The controller's model of the robot.
    kp, kd : number or one per joint
        Position [1/s^2] and velocity [1/s] gains, > 0; the defaults place both
        closed-loop poles of each joint at -10 rad/s.
    torque_limit : None, "urdf" or one per joint
        Output saturation [N·m].

    Raises
    ------
    GainError
        A gain is not > 0, not finite, or of the wrong length.
    """

    #: the constructor's gains and bounds, settable wherever gains are (:func:`adsmc.controllers.gain_names`)
    gain_names = ("kp", "kd", "torque_limit")

    def __init__(self, dynamics, kp=100.0, kd=20.0, torque_limit=None):
        super().__init__(dynamics, torque_limit)
        self.kp = per_joint("kp", kp, dynamics.nv, unit="1/s^2", error=GainError)
        self.kd = per_joint("kd", kd, dynamics.nv, unit="1/s", error=GainError)

    def law(self, t, q, v, q_d, v_d, a_d) -> np.ndarray:
        e = self.dynamics.difference_unchecked(q, q_d)
        return self.dynamics.inverse_dynamics_unchecked(q, v, a_d + self.kd * (v_d - v) + self.kp * e)
