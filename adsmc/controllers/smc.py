"""The paper's baseline: classic sliding mode control, eqs. (29)-(30).

With e = q_d (-) q (note: the opposite sign of ADSMC's), de = v_d - v, s = c e + de:

    tau = M(q) (c de + a_d + phi sgn(s) + kappa s) + n(q, v) - M(q) (f_mid - f_half sgn(s))   (30)

The paper calls f_p, f_m "the upper and lower bounds of the matched disturbance"; read
literally that is wrong for one sign of s. The compensation is a robust bound when f_p is
the **midpoint** and f_m the **half-width** of the matched disturbance's range: then
s s' <= -phi |s| - kappa s^2 for every d2 in [f_mid - f_half, f_mid + f_half]. Hence the
names ``f_mid`` and ``f_half`` [rad/s^2].
"""

from __future__ import annotations

import numpy as np

from ..checks import FINITE, NONNEGATIVE, per_joint
from ..errors import GainError
from .base import Controller
from .switching import switch, switching_mode

__all__ = ["ClassicSMC"]


class ClassicSMC(Controller):
    """Classic SMC (30) on the model ``dynamics``; paper values by default.

    Parameters
    ----------
    dynamics : Dynamics
        The controller's model of the robot.
    c : number or one per joint
        Sliding-surface slope [1/s], > 0 (paper: 4).
    kappa : number or one per joint
        Proportional reaching gain [1/s], > 0 (5).
    phi : number or one per joint
        Switching gain [rad/s^2], > 0 (0.5).
    f_mid : number or one per joint
        Midpoint of the matched disturbance's range [rad/s^2] (the paper's f_p).
    f_half : number or one per joint
        Half-width of the matched disturbance's range [rad/s^2], >= 0 (the paper's f_m).
    switching : {"sign", "sat"}
        sgn as in the paper, or sat with ``boundary`` [rad/s], > 0.
    torque_limit : None, "urdf" or one per joint
        Output saturation [N·m].

    Raises
    ------
    GainError
        A gain is out of its range, not finite, or of the wrong length.
    """

    #: the constructor's gains and bounds, settable wherever gains are (:func:`adsmc.controllers.gain_names`)
    gain_names = ("c", "kappa", "phi", "f_mid", "f_half", "boundary", "torque_limit")

    def __init__(
        self,
        dynamics,
        c=4.0,
        kappa=5.0,
        phi=0.5,
        f_mid=0.0,
        f_half=0.0,
        switching: str = "sign",
        boundary=0.01,
        torque_limit=None,
    ):
        super().__init__(dynamics, torque_limit)
        n = dynamics.nv
        self.c = per_joint("c", c, n, unit="1/s", error=GainError)
        self.kappa = per_joint("kappa", kappa, n, unit="1/s", error=GainError)
        self.phi = per_joint("phi", phi, n, unit="rad/s^2", error=GainError)
        self.f_mid = per_joint("f_mid", f_mid, n, FINITE, "rad/s^2", GainError)
        self.f_half = per_joint("f_half", f_half, n, NONNEGATIVE, "rad/s^2", GainError)
        self.switching = switching_mode(switching)
        self.boundary = per_joint("boundary", boundary, n, unit="rad/s", error=GainError)

    def law(self, t, q, v, q_d, v_d, a_d) -> np.ndarray:
        e = self.dynamics.difference_unchecked(q, q_d)
        de = v_d - v
        s = self.c * e + de
        sgn = switch(s, self.switching, self.boundary)
        a_cmd = self.c * de + a_d + self.phi * sgn + self.kappa * s - self.f_mid + self.f_half * sgn
        return self.dynamics.inverse_dynamics_unchecked(q, v, a_cmd)
