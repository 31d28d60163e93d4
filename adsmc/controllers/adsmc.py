"""The paper's controller: adaptive disturbance-observer-based exponential sliding mode
control (ADSMC), eqs. (8)-(11), (14), (17)-(19), for a coupled n-DOF robot.

With e = q (-) q_d (Pinocchio's difference, so continuous joints work), de = v - v_d:

    alpha  = e + de - beta                                   (9)
    D_hat  = (delta + gamma_hat) alpha                       (10)
    s      = de + e + h sat(e / boundary)                    (14), Remark 1
    sigma  = s - alpha
    tau    = M(q) (a_d - v + v_d - D_hat - c sigma - K sat(sigma / boundary)) + n(q, v)   (18)
    beta'  = M^-1 (tau_applied - n) + (delta + gamma_hat) alpha + v - v_d - a_d            (8)
    gamma_hat' = epsilon alpha^T alpha                        (11)

``switching="sign"`` uses sgn in (14) and (18) as printed instead of sat (19).

Discretisation. ``compute`` is called at sample times; on each call after the first it
advances (beta, gamma_hat) from the previous call's time to this one holding the
previous call's measurements, reference and applied torque (zero-order hold). Under that
hold, (8) is linear in alpha: alpha' = -(delta + gamma_hat) alpha - u with
u = M^-1 (tau_applied - n) + v - v_d - a_d, solved exactly for a given gamma_hat;
gamma_hat gains epsilon times the exact integral of alpha^T alpha. The coupling through
gamma_hat is handled by one predictor-corrector pass (gamma_hat at the interval's
midpoint), so the update is exact for the linear part and second order in the coupling. M^-1 (tau_applied - n) is the commanded acceleration itself while
no torque saturates, so forward dynamics (ABA) runs only under saturation.

Options beyond the paper (off by default): ``gamma_max`` projects gamma_hat onto
[0, gamma_max], so measurement noise, which makes (11) grow without bound, cannot drive it
to infinity; ``torque_limit`` saturates the output.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import AdsmcError
from .base import Controller
from .gains import GainError, per_joint, scalar, switch, switching_mode
from .limits import torque_limits

__all__ = ["ADSMC"]

def _readonly(array: np.ndarray) -> np.ndarray:
    view = array.view()
    view.flags.writeable = False
    return view


class ADSMC(Controller):
    """ADSMC of Liu, Liu and Sheng (2020) on the model ``dynamics``.

    Parameters (each a number or one per joint, except where said; paper values)
    ----------
    delta : observer gain of (8), (10) [1/s], > 0.
    epsilon : adaptation gain of (11) [1/(rad^2 s)], > 0; one number (one bound is estimated).
    h : gain of the error term of the sliding surface (14) [rad/s], > 0.
    K : switching gain of the reaching law (17) [rad/s^2], > 0.
    c : exponential gain of the reaching law (17) [1/s], > 0.
    boundary : boundary-layer thickness Delta of sat (19) [rad, rad/s], > 0.
    beta0 : initial observer state [rad], any finite values.
    gamma0 : initial bound estimate [1/s], >= 0; one number.
    switching : ``"sat"`` (Remark 1, the paper's simulation) or ``"sign"`` (as printed).
    torque_limit : ``None``, ``"urdf"`` (the model's effort limits) or per-joint [N·m].
    gamma_max : ``None`` (the paper) or an upper bound for gamma_hat, >= gamma0.
    """

    def __init__(
        self,
        dynamics,
        delta=15.0,
        epsilon=10.0,
        h=2.0,
        K=0.5,
        c=40.0,
        boundary=0.01,
        beta0=0.01,
        gamma0=0.01,
        switching: str = "sat",
        torque_limit=None,
        gamma_max=None,
    ):
        super().__init__(dynamics)
        n = dynamics.nv
        self.delta = per_joint("delta", delta, n)
        self.epsilon = scalar("epsilon", epsilon, why=" (the adaptive law (11) estimates one bound)")
        self.h = per_joint("h", h, n)
        self.K = per_joint("K", K, n)
        self.c = per_joint("c", c, n)
        self.boundary = per_joint("boundary", boundary, n)
        self.beta0 = per_joint("beta0", beta0, n, sign="any")
        self.gamma0 = scalar("gamma0", gamma0, sign="nonnegative", why=" (one bound is estimated)")
        self.switching = switching_mode(switching)
        self.torque_limit = torque_limits(dynamics, torque_limit)
        self.gamma_max = None if gamma_max is None else scalar("gamma_max", gamma_max)
        if self.gamma_max is not None and self.gamma_max < self.gamma0:
            raise GainError(f"gamma_max must be >= gamma0 = {self.gamma0}, got {self.gamma_max}")
        self.reset()

    # -- state ----------------------------------------------------------------------
    def reset(self) -> None:
        """Back to beta0, gamma0; the next ``compute`` integrates nothing."""
        self._beta = self.beta0.copy()
        self._gamma = self.gamma0
        self._last_t = None
        self._held = None  # (e + de, u, alpha) of the previous call
        zeros = np.zeros(self.dynamics.nv)
        self._alpha, self._d_hat, self._s, self._sigma = zeros, zeros, zeros, zeros

    @property
    def beta(self) -> np.ndarray:
        """Observer state beta [rad] (read-only)."""
        return _readonly(self._beta)

    @property
    def gamma_hat(self) -> float:
        """Estimated bound of the lumped disturbance gamma_hat [1/s]."""
        return self._gamma

    @property
    def alpha(self) -> np.ndarray:
        """Auxiliary variable alpha of (9) at the last call (read-only)."""
        return _readonly(self._alpha)

    @property
    def d_hat(self) -> np.ndarray:
        """Lumped-disturbance estimate D_hat of (10) at the last call [rad/s^2] (read-only)."""
        return _readonly(self._d_hat)

    @property
    def s(self) -> np.ndarray:
        """Sliding variable s of (14) at the last call (read-only)."""
        return _readonly(self._s)

    @property
    def sigma(self) -> np.ndarray:
        """sigma = s - alpha at the last call (read-only)."""
        return _readonly(self._sigma)

    # -- the law ----------------------------------------------------------------------
    def _switch(self, x: np.ndarray) -> np.ndarray:
        return switch(x, self.switching, self.boundary)

    def _advance(self, dt: float) -> None:
        """Update of (8), (11) over ``dt`` under the zero-order hold (module doc)."""
        y, u, alpha0 = self._held
        gamma_end = self._gamma
        for _ in range(2):  # predictor (gamma frozen), then corrector at the midpoint gamma
            k = self.delta + 0.5 * (self._gamma + gamma_end)
            decay = np.exp(-k * dt)
            alpha_inf = -u / k
            step = alpha0 - alpha_inf
            integral = alpha_inf**2 * dt + 2 * alpha_inf * step * (1 - decay) / k + step**2 * (1 - decay**2) / (2 * k)
            gamma_end = self._gamma + self.epsilon * float(np.sum(integral))
            if self.gamma_max is not None:
                gamma_end = min(gamma_end, self.gamma_max)
        self._beta = y - (alpha_inf + step * decay)
        self._gamma = gamma_end

    def _control(self, t, q, v, q_d, v_d, a_d) -> np.ndarray:
        if self._last_t is not None:
            dt = t - self._last_t
            if dt < 0:
                raise AdsmcError(f"t must not decrease between calls: got t = {t}, previous call at t = {self._last_t}")
            if dt > 0:
                self._advance(dt)
        robot = self.dynamics
        e = robot.difference_unchecked(q_d, q)
        de = v - v_d
        alpha = e + de - self._beta
        d_hat = (self.delta + self._gamma) * alpha
        s = de + e + self.h * self._switch(e)
        sigma = s - alpha
        a_cmd = a_d - v + v_d - d_hat - self.c * sigma - self.K * self._switch(sigma)
        tau = robot.inverse_dynamics_unchecked(q, v, a_cmd)
        applied = self._saturate(tau)
        # ABA only while saturation is active; otherwise M^-1 (tau - n) is a_cmd itself
        saturated = applied is not tau and not np.array_equal(applied, tau)
        a_model = robot.forward_dynamics_unchecked(q, v, applied) if saturated else a_cmd
        tau = applied
        if not math.isfinite(sum(tau.tolist())):
            raise AdsmcError(f"ADSMC computed a non-finite torque {tau.tolist()} at t = {t} for q = {q.tolist()}")
        self._held = (e + de, a_model + v - v_d - a_d, alpha)
        self._last_t = t
        self._alpha, self._d_hat, self._s, self._sigma = alpha, d_hat, s, sigma
        return tau
