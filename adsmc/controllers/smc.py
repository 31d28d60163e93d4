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

from .base import Controller
from .gains import per_joint, switch, switching_mode
from .limits import torque_limits

__all__ = ["ClassicSMC"]


class ClassicSMC(Controller):
    """Classic SMC (30). Gains a number or one per joint (paper values by default):

    c : sliding-surface slope [1/s], > 0.  kappa : proportional reaching gain [1/s], > 0.
    phi : switching gain [rad/s^2], > 0.  f_mid : midpoint of d2's range [rad/s^2].
    f_half : half-width of d2's range [rad/s^2], >= 0.
    switching : ``"sign"`` (the paper) or ``"sat"`` with ``boundary`` [rad/s], > 0.
    torque_limit : ``None``, ``"urdf"`` or per-joint [N·m].
    """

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
        super().__init__(dynamics)
        n = dynamics.nv
        self.c = per_joint("c", c, n)
        self.kappa = per_joint("kappa", kappa, n)
        self.phi = per_joint("phi", phi, n)
        self.f_mid = per_joint("f_mid", f_mid, n, sign="any")
        self.f_half = per_joint("f_half", f_half, n, sign="nonnegative")
        self.switching = switching_mode(switching)
        self.boundary = per_joint("boundary", boundary, n)
        self.torque_limit = torque_limits(dynamics, torque_limit)

    def _control(self, t, q, v, q_d, v_d, a_d) -> np.ndarray:
        e = self.dynamics.difference_unchecked(q, q_d)
        de = v_d - v
        s = self.c * e + de
        sgn = switch(s, self.switching, self.boundary)
        a_cmd = self.c * de + a_d + self.phi * sgn + self.kappa * s - self.f_mid + self.f_half * sgn
        tau = self.dynamics.inverse_dynamics_unchecked(q, v, a_cmd)
        return self._saturate(tau)
