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
previous call's measurements, reference and applied torque (zero-order hold), by the
exact update of :mod:`adsmc.controllers.adsmc_hold`. M^-1 (tau_applied - n) is the
commanded acceleration itself while no torque saturates, so forward dynamics (ABA) runs
only under saturation.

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

Two backends run the same arithmetic on the same state (:mod:`adsmc.controllers.adsmc_state`):
a numba-compiled step (:mod:`adsmc.controllers.adsmc_kernel`, the default where the
model's tangent layout is known) and the numpy reference in this module
(``backend="numpy"``, which imports no numba); the tests compare the two to 1e-12.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..checks import FINITE, NONNEGATIVE, POSITIVE, choice, number, per_joint, shown
from ..errors import GainError, InputError, SimulationError
from .adsmc_hold import advance
from .adsmc_state import State
from .base import Controller, Evaluation
from .switching import switch, switching_mode

__all__ = ["ADSMC"]

BACKENDS = ("auto", "numba", "numpy")
#: the blocks of the state array the controller holds as attributes (``_beta``, ...)
_VIEWS = ("beta", "y", "u", "alpha", "d_hat", "s", "sigma", "a_cmd")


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

    Parameters
    ----------
    dynamics : Dynamics
        The controller's model of the robot.
    delta : number or one per joint
        Observer gain of (8), (10) [1/s], > 0 (paper: 15).
    epsilon : number
        Adaptation gain of (11) [1/(rad^2 s)], > 0; one number, as one bound is estimated (10).
    h : number or one per joint
        Gain of the error term of the sliding surface (14) [rad/s], > 0 (2).
    K : number or one per joint
        Switching gain of the reaching law (17) [rad/s^2], > 0 (0.5).
    c : number or one per joint
        Exponential gain of the reaching law (17) [1/s], > 0 (40).
    boundary : number or one per joint
        Boundary-layer thickness Delta of sat (19) [rad, rad/s], > 0 (0.01).
    beta0 : number or one per joint
        Initial observer state [rad], any finite values (0.01).
    gamma0 : number
        Initial bound estimate [1/s], >= 0 (0.01).
    switching : {"sat", "sign"}
        sat (Remark 1, the paper's simulation) or sgn (as printed).
    torque_limit : None, "urdf" or one per joint
        Output saturation [N·m]; "urdf" takes the model's effort limits.
    gamma_max : number, optional
        Upper bound for gamma_hat [1/s], >= gamma0; None is the paper's law.
    leakage : number
        Decay rate of gamma_hat [1/s], >= 0; 0 is the paper's law (11).
    backend : {"auto", "numba", "numpy"}
        "auto" compiles where the model's tangent layout is known; "numpy" is the reference.

    Raises
    ------
    GainError
        A gain is out of its range, not finite, or of the wrong length.
    InputError
        ``dynamics`` is not a Dynamics, or the backend is unknown or cannot run the model.
    """

    #: the constructor's gains and bounds, settable wherever gains are (:func:`adsmc.controllers.gain_names`)
    gain_names = ("delta", "epsilon", "h", "K", "c", "boundary", "beta0", "gamma0", "gamma_max", "leakage", "torque_limit")

    has_observer = True
    signal_names = ("d_hat", "gamma_hat")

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
        super().__init__(dynamics, torque_limit)
        n = dynamics.nv
        self.delta = per_joint("delta", delta, n, unit="1/s", error=GainError)
        self.epsilon = number("epsilon", epsilon, POSITIVE, "1/(rad^2 s)", GainError)
        self.h = per_joint("h", h, n, unit="rad/s", error=GainError)
        self.K = per_joint("K", K, n, unit="rad/s^2", error=GainError)
        self.c = per_joint("c", c, n, unit="1/s", error=GainError)
        self.boundary = per_joint("boundary", boundary, n, error=GainError)
        self.beta0 = per_joint("beta0", beta0, n, FINITE, "rad", GainError)
        self.gamma0 = number("gamma0", gamma0, NONNEGATIVE, "1/s", GainError)
        self.switching = switching_mode(switching)
        self.gamma_max = None if gamma_max is None else number("gamma_max", gamma_max, POSITIVE, "1/s", GainError)
        if self.gamma_max is not None and self.gamma_max < self.gamma0:
            raise GainError(f"gamma_max must be >= gamma0 = {self.gamma0:g}, got {self.gamma_max:g}")
        self.leakage = number("leakage", leakage, NONNEGATIVE, "1/s", GainError)
        layout = dynamics.tangent_layout()
        self.backend = self._choose_backend(backend, layout)
        self._setup_storage(layout)
        self.reset()

    def _choose_backend(self, backend, layout) -> str:
        choice("backend", backend, BACKENDS)
        if backend == "numba" and layout is None:
            raise InputError(
                f"backend='numba' needs a model whose joints are revolute, prismatic or continuous; {shown(self.dynamics.name)} has others"
            )
        if backend == "numpy" or layout is None:
            return "numpy"
        return "numba"

    def _setup_storage(self, layout) -> None:
        """The state array (:mod:`adsmc.controllers.adsmc_state`) with the gains filled in;
        the state attributes are views into it. numba loads only for the compiled backend."""
        self._state = state = State(self.dynamics.nv, self.dynamics.nq)
        state["epsilon"], state["leakage"] = self.epsilon, self.leakage
        state["gamma_max"] = math.inf if self.gamma_max is None else self.gamma_max
        state["sign"] = float(self.switching == "sign")
        for name in ("delta", "h", "K", "c", "boundary"):
            state.block(name)[:] = getattr(self, name)
        if layout is not None:
            state.block("q_index")[:], state.block("kind")[:] = layout[:, 0], layout[:, 1]
        self._bind_views()
        self._kernel = self._clip = None
        if self.backend == "numba":
            from . import adsmc_kernel as kernel

            self._kernel, self._clip = kernel.step, kernel.clip
        self._inverse_dynamics = self.dynamics.inverse_dynamics_unchecked

    def _bind_views(self) -> None:
        """The state attributes, views into the state array."""
        state = self._state
        self._work = state.work  # the array the compiled step reads, one lookup away
        self._beta, self._y, self._u, self._alpha, self._d_hat, self._s, self._sigma, self._a_cmd = (
            state.block(name) for name in _VIEWS)

    def __getstate__(self) -> dict:  # the views are not pickled: they are made again from the state array
        return {name: value for name, value in vars(self).items() if name.lstrip("_") not in _VIEWS and name != "_work"}

    def __setstate__(self, state: dict) -> None:
        vars(self).update(state)
        self._bind_views()

    # -- state ----------------------------------------------------------------------
    def reset(self) -> None:
        """Back to beta0, gamma0; the next ``compute`` integrates nothing."""
        for block in (self._beta, self._y, self._u, self._alpha, self._d_hat, self._s, self._sigma, self._a_cmd):
            block[:] = 0.0
        self._beta[:] = self.beta0
        self._state["last_t"], self._state["started"], self._state["gamma"] = 0.0, 0.0, self.gamma0

    @property
    def beta(self) -> np.ndarray:
        """Observer state beta [rad] (read-only copy)."""
        return self._beta.copy()

    @property
    def gamma_hat(self) -> float:
        """Estimated bound of the lumped disturbance gamma_hat [1/s]."""
        return self._state["gamma"]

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
        previous call's time (module doc). A float time and float64 vectors take the compiled
        step; anything else (lists, other dtypes) is checked and converted, then takes the
        reference.

        Returns
        -------
        numpy.ndarray
            The (saturated) joint torque [N·m], shape (nv,).

        Raises
        ------
        InputError
            An argument has the wrong shape or is not finite, or ``t`` is earlier than
            the previous call's.
        SimulationError
            The torque is not finite.
        """
        if self._kernel is not None and isinstance(t, float):  # an int or a bool takes the checked path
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
                tau = self.saturate(self._inverse_dynamics(q, v, self._a_cmd))
                if not math.isfinite(sum(tau.tolist())):
                    raise self._not_finite(t, q, tau)
                self._hold_applied(q, v, v_d, a_d, tau)
                return tau
        return super().compute(t, q, v, q_d, v_d, a_d)  # checks, then the numpy reference

    def _hold_applied(self, q, v, v_d, a_d, tau) -> None:
        """Hold u for the next update from the applied torque's acceleration, by ABA."""
        self._u[:] = self.dynamics.forward_dynamics_unchecked(q, v, tau) + v - v_d - a_d

    @staticmethod
    def _not_finite(t, q, value) -> SimulationError:
        return SimulationError(f"ADSMC computed a non-finite torque or acceleration {np.asarray(value).tolist()} at t = {t} "
                               f"for q = {np.asarray(q).tolist()}")

    def law(self, t, q, v, q_d, v_d, a_d) -> np.ndarray:
        """The numpy reference of one sampled step (the compiled step does the same), the
        applied torque [N·m]."""
        state = self._state
        if state["started"]:
            dt = t - state["last_t"]
            if dt < 0:
                raise InputError(f"t must not decrease between calls: got t = {t}, previous call at t = {state['last_t']}")
            if dt > 0:
                state["gamma"] = advance(self._beta, state["gamma"], self._y, self._u, self._alpha, self.delta,
                                         self.epsilon, self.leakage, state["gamma_max"], dt)
        law = self._law(t, q, v, q_d, v_d, a_d, self._beta, self.gamma_hat)
        self._y[:], self._u[:] = law.y, law.a_model + v - v_d - a_d
        self._alpha[:], self._d_hat[:], self._s[:], self._sigma[:], self._a_cmd[:] = law.alpha, law.d_hat, law.s, law.sigma, law.a_cmd
        state["last_t"], state["started"] = t, 1.0
        return law.tau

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
        applied = self.saturate(tau)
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

    def continuous_law(self, t, x, q, v, q_d, v_d, a_d) -> Evaluation:
        n = self.dynamics.nv
        beta, gamma = x[:n], float(x[n])
        law = self._law(t, q, v, q_d, v_d, a_d, beta, gamma)
        d_beta = law.a_model + law.d_hat + v - v_d - a_d  # (8)
        d_gamma = self.epsilon * float(law.alpha @ law.alpha) - self.leakage * gamma  # (11)
        if self.gamma_max is not None and gamma >= self.gamma_max and d_gamma > 0:
            d_gamma = 0.0  # projection onto [0, gamma_max]
        return Evaluation(law.tau, np.append(d_beta, d_gamma), law.d_hat, gamma)
