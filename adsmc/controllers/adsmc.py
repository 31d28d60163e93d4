"""The paper's controller: adaptive disturbance-observer-based exponential sliding mode
control (ADSMC), eqs. (8)-(11), (14), (17)-(19), for a coupled n-DOF robot.

With e = q (-) q_d (Pinocchio's difference, so continuous joints work), de = v - v_d:

    alpha  = e + de - beta                                   (9)
    D_hat  = (delta + gamma_hat) alpha                       (10)
    s      = de + e + h sat(e / boundary)                    (14), Remark 1
    sigma  = s - alpha
    tau    = M(q) (a_d - v + v_d - D_hat - c sigma - K sat(sigma / boundary)) + n(q, v)   (18)
    beta'  = M^-1 (tau_applied - n) + (delta + gamma_hat) alpha + v - v_d - a_d            (8)
    gamma_hat' = epsilon alpha^T alpha - leakage gamma_hat    (11), leakage = 0 in the paper

``switching="sign"`` uses sgn in (14) and (18) as printed instead of sat (19).

Discretisation. ``compute`` is called at sample times; on each call after the first it
advances (beta, gamma_hat) from the previous call's time to this one holding the
previous call's measurements, reference and applied torque (zero-order hold). Under that
hold, (8) is linear in alpha: alpha' = -(delta + gamma_hat) alpha - u with
u = M^-1 (tau_applied - n) + v - v_d - a_d, solved exactly for a given gamma_hat;
gamma_hat integrates epsilon alpha^T alpha (and its leakage) exactly along that solution.
The coupling through gamma_hat is handled by one predictor-corrector pass (gamma_hat at
the interval's midpoint), so the update is exact for the linear part and second order in
the coupling. M^-1 (tau_applied - n) is the commanded acceleration itself while no
torque saturates, so forward dynamics (ABA) runs only under saturation.

Continuous time. :meth:`ADSMC.evaluate` gives the torque and d/dt (beta, gamma_hat) at
any controller state, for integrating controller and plant together (the paper's
Simulink model).

Options beyond the paper (off by default):

- ``gamma_max`` projects gamma_hat onto [0, gamma_max]. Measurement noise keeps
  alpha^T alpha > 0, so (11) makes gamma_hat, and with it the observer's bandwidth
  delta + gamma_hat, grow without bound; the projection caps the bandwidth.
- ``leakage`` (sigma-modification) lets gamma_hat decay at that rate when alpha is
  small, so it settles near epsilon alpha^T alpha / leakage instead of drifting; the price
  is that gamma_hat no longer reaches the true bound in the noise-free proof (22).
- ``torque_limit`` saturates the output; the observer then uses the applied torque.

Two implementations run the same arithmetic: a numba-compiled step
(:mod:`adsmc.controllers.adsmc_kernel`, the default where the model's tangent layout is
known) and the readable numpy reference in this module (``backend="numpy"``), which the
tests compare to the compiled one.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..errors import AdsmcError, InputError
from .base import Controller, Evaluation
from .gains import GainError, per_joint, scalar, switch, switching_mode
from .limits import torque_limits

__all__ = ["ADSMC"]

BACKENDS = ("auto", "numba", "numpy")


def _weighted_integral(leakage: float, rate: np.ndarray, duration: float) -> np.ndarray:
    """Integral over [0, T] of exp(-leakage (T - t)) exp(-rate t) dt, T = duration, rate >= 0."""
    rate = np.asarray(rate, dtype=float)
    gap = np.abs(leakage - rate)
    safe_gap = np.where(gap == 0, 1.0, gap)
    decay = np.where(gap == 0, duration, -np.expm1(-gap * duration) / safe_gap)
    return np.exp(-np.minimum(leakage, rate) * duration) * decay


class _Law(NamedTuple):
    """One evaluation of the law at given (beta, gamma_hat)."""

    y: np.ndarray  # e + de
    alpha: np.ndarray
    d_hat: np.ndarray
    s: np.ndarray
    sigma: np.ndarray
    a_cmd: np.ndarray
    tau: np.ndarray  # applied (saturated) torque
    a_model: np.ndarray  # M^-1 (tau - n): the acceleration the model predicts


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
    gamma_max : ``None`` (the paper) or an upper bound for gamma_hat [1/s], >= gamma0.
    leakage : decay rate of gamma_hat [1/s], >= 0; 0 is the paper's law (11).
    backend : ``"auto"`` (compiled where possible), ``"numba"`` or ``"numpy"`` (the reference).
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
        leakage=0.0,
        backend: str = "auto",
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
        self.leakage = scalar("leakage", leakage, sign="nonnegative")
        layout = dynamics.tangent_layout()
        self.backend = self._choose_backend(backend, layout)
        self._setup_storage(layout)
        self.reset()

    def _choose_backend(self, backend, layout) -> str:
        if backend not in BACKENDS:
            raise InputError(f"backend must be one of {', '.join(map(repr, BACKENDS))}, got {backend!r}")
        if backend == "numba" and layout is None:
            raise InputError(
                f"backend='numba' needs a model whose joints are revolute, prismatic or continuous; {self.dynamics.name!r} has others"
            )
        if backend == "numpy" or layout is None:
            return "numpy"
        return "numba"

    def _setup_storage(self, layout) -> None:
        """One flat array ``_work`` in the compiled step's layout (see
        :mod:`adsmc.controllers.adsmc_kernel`); the state attributes are views into it."""
        from . import adsmc_kernel as kernel  # numba loads only when an ADSMC is built

        n = self.dynamics.nv
        self._work = np.zeros(len(kernel.SCALARS) + len(kernel.BLOCKS) * n)
        self._scalar = {name: i for i, name in enumerate(kernel.SCALARS)}
        blocks = dict(zip(kernel.BLOCKS, self._work[len(kernel.SCALARS):].reshape(len(kernel.BLOCKS), n)))
        header = {
            "n": n, "nq": self.dynamics.nq, "epsilon": self.epsilon, "leakage": self.leakage,
            "gamma_max": math.inf if self.gamma_max is None else self.gamma_max, "sign": float(self.switching == "sign"),
        }
        for name, value in header.items():
            self._work[self._scalar[name]] = value
        for name in ("delta", "h", "K", "c", "boundary"):
            blocks[name][:] = getattr(self, name)
        if layout is not None:
            blocks["q_index"][:], blocks["kind"][:] = layout[:, 0], layout[:, 1]
        self._beta, self._y, self._u = blocks["beta"], blocks["y"], blocks["u"]
        self._alpha, self._d_hat, self._s, self._sigma, self._a_cmd = (
            blocks[name] for name in ("alpha", "d_hat", "s", "sigma", "a_cmd")
        )
        self._kernel = kernel.step if self.backend == "numba" else None
        self._clip = kernel.clip
        self._inverse_dynamics = self.dynamics.inverse_dynamics_unchecked

    # -- state ----------------------------------------------------------------------
    def reset(self) -> None:
        """Back to beta0, gamma0; the next ``compute`` integrates nothing."""
        for block in (self._beta, self._y, self._u, self._alpha, self._d_hat, self._s, self._sigma, self._a_cmd):
            block[:] = 0.0
        self._beta[:] = self.beta0
        self._set("last_t", 0.0)
        self._set("started", 0.0)
        self._set("gamma", self.gamma0)

    def _get(self, name: str) -> float:
        return float(self._work[self._scalar[name]])

    def _set(self, name: str, value: float) -> None:
        self._work[self._scalar[name]] = value

    @property
    def beta(self) -> np.ndarray:
        """Observer state beta [rad] (read-only copy)."""
        return self._beta.copy()

    @property
    def gamma_hat(self) -> float:
        """Estimated bound of the lumped disturbance gamma_hat [1/s]."""
        return self._get("gamma")

    @property
    def alpha(self) -> np.ndarray:
        """Auxiliary variable alpha of (9) at the last call (copy)."""
        return self._alpha.copy()

    @property
    def d_hat(self) -> np.ndarray:
        """Lumped-disturbance estimate D_hat of (10) at the last call [rad/s^2] (copy)."""
        return self._d_hat.copy()

    @property
    def s(self) -> np.ndarray:
        """Sliding variable s of (14) at the last call (copy)."""
        return self._s.copy()

    @property
    def sigma(self) -> np.ndarray:
        """sigma = s - alpha at the last call (copy)."""
        return self._sigma.copy()

    # -- sampled form -----------------------------------------------------------------
    def compute(self, t, q, v, q_d, v_d, a_d) -> np.ndarray:
        """Torque (18) [N·m] at time ``t`` [s], after advancing (beta, gamma_hat) from the
        previous call's time (module doc). Float64 vectors take the compiled step; anything
        else (lists, other dtypes) is checked and converted, then takes the reference."""
        if self._kernel is not None:
            try:
                status = self._kernel(t, q, v, q_d, v_d, a_d, self._work)
            except TypeError:  # not float64 vectors: the checked path converts or refuses them
                status = None
            if status == 0:  # adsmc_kernel.OK: the torque will be finite (adsmc_kernel.SAFE)
                tau = self._inverse_dynamics(q, v, self._a_cmd)
                if self.torque_limit is not None and self._clip(tau, self.torque_limit):
                    self._hold_applied(q, v, v_d, a_d, tau)
                return tau
            if status == 1:  # adsmc_kernel.CHECK_TORQUE: extreme values, check the torque
                tau = self._saturate(self._inverse_dynamics(q, v, self._a_cmd))
                if not math.isfinite(sum(tau.tolist())):
                    raise self._not_finite(t, q, tau)
                self._hold_applied(q, v, v_d, a_d, tau)
                return tau
        return super().compute(t, q, v, q_d, v_d, a_d)  # checks, then the numpy reference

    def _hold_applied(self, q, v, v_d, a_d, tau) -> None:
        """Hold u for the next update from the applied torque's acceleration, by ABA."""
        self._u[:] = self.dynamics.forward_dynamics_unchecked(q, v, tau) + v - v_d - a_d

    @staticmethod
    def _not_finite(t, q, value) -> AdsmcError:
        return AdsmcError(f"ADSMC computed a non-finite torque or acceleration {list(value)} at t = {t} for q = {list(q)}")

    def _control(self, t, q, v, q_d, v_d, a_d) -> np.ndarray:
        """The numpy reference of one sampled step (the compiled step does the same)."""
        if self._get("started"):
            dt = t - self._get("last_t")
            if dt < 0:
                raise AdsmcError(f"t must not decrease between calls: got t = {t}, previous call at t = {self._get('last_t')}")
            if dt > 0:
                self._advance(dt)
        law = self._law(t, q, v, q_d, v_d, a_d, self._beta, self.gamma_hat)
        self._y[:], self._u[:] = law.y, law.a_model + v - v_d - a_d
        self._alpha[:], self._d_hat[:], self._s[:], self._sigma[:], self._a_cmd[:] = law.alpha, law.d_hat, law.s, law.sigma, law.a_cmd
        self._set("last_t", t)
        self._set("started", 1.0)
        return law.tau

    def _advance(self, dt: float) -> None:
        """Update of (8), (11) over ``dt`` under the zero-order hold (module doc)."""
        y, u, alpha0, gamma = self._y, self._u, self._alpha, self.gamma_hat
        gamma_max = math.inf if self.gamma_max is None else self.gamma_max
        gamma_end = gamma
        for _ in range(2):  # predictor (gamma frozen), then corrector at the midpoint gamma
            k = self.delta + 0.5 * (gamma + gamma_end)
            alpha_inf = -u / k  # alpha' = -k alpha - u  =>  alpha(t) = alpha_inf + jump exp(-k t)
            jump = alpha0 - alpha_inf
            integral = (
                alpha_inf**2 * _weighted_integral(self.leakage, np.zeros_like(k), dt)
                + 2 * alpha_inf * jump * _weighted_integral(self.leakage, k, dt)
                + jump**2 * _weighted_integral(self.leakage, 2 * k, dt)
            )
            gamma_end = min(math.exp(-self.leakage * dt) * gamma + self.epsilon * float(np.sum(integral)), gamma_max)
        self._beta[:] = y - (alpha_inf + jump * np.exp(-k * dt))
        self._set("gamma", gamma_end)

    def _switch(self, x: np.ndarray) -> np.ndarray:
        return switch(x, self.switching, self.boundary)

    def _law(self, t, q, v, q_d, v_d, a_d, beta, gamma) -> _Law:
        """Eqs. (9), (10), (14), (18) at observer state (beta, gamma_hat = gamma)."""
        robot = self.dynamics
        e = robot.difference_unchecked(q_d, q)
        de = v - v_d
        alpha = e + de - beta
        d_hat = (self.delta + gamma) * alpha
        s = de + e + self.h * self._switch(e)
        sigma = s - alpha
        a_cmd = a_d - v + v_d - d_hat - self.c * sigma - self.K * self._switch(sigma)
        tau = robot.inverse_dynamics_unchecked(q, v, a_cmd)
        applied = self._saturate(tau)
        if not math.isfinite(sum(applied.tolist())):
            raise self._not_finite(t, q, applied)
        # ABA only while saturation is active; otherwise M^-1 (tau - n) is a_cmd itself
        saturated = applied is not tau and not np.array_equal(applied, tau)
        a_model = robot.forward_dynamics_unchecked(q, v, applied) if saturated else a_cmd
        return _Law(e + de, alpha, d_hat, s, sigma, a_cmd, applied, a_model)

    # -- continuous-time form ---------------------------------------------------------
    @property
    def state_size(self) -> int:
        """Length of the continuous-time state (beta, gamma_hat): nv + 1."""
        return self.dynamics.nv + 1

    def initial_state(self) -> np.ndarray:
        """(beta0, gamma0)."""
        return np.append(self.beta0, self.gamma0)

    def _evaluate(self, t, x, q, v, q_d, v_d, a_d) -> Evaluation:
        n = self.dynamics.nv
        beta, gamma = x[:n], float(x[n])
        law = self._law(t, q, v, q_d, v_d, a_d, beta, gamma)
        d_beta = law.a_model + law.d_hat + v - v_d - a_d  # (8)
        d_gamma = self.epsilon * float(law.alpha @ law.alpha) - self.leakage * gamma  # (11)
        if self.gamma_max is not None and gamma >= self.gamma_max and d_gamma > 0:
            d_gamma = 0.0  # projection onto [0, gamma_max]
        return Evaluation(law.tau, np.append(d_beta, d_gamma), law.d_hat)
