"""Closed-loop simulation: a controller (with its model of the robot) drives a plant
(the same or another dynamics object: parameter error, payload) through a sensor and
saturating actuators, under the paper's matched/mismatched disturbances.

Plant (2): ``q' = v + d1``, ``v' = M_p^-1 (tau_applied - n_p + tau_friction) + d2``.

``mode="sampled"``: the controller runs at 1/dt on the sensor's measurement and its torque
is held (zero-order hold) while the plant advances by ``substeps`` classic RK4 steps.
``mode="continuous"``: controller state and plant are integrated together by
``scipy.integrate.solve_ivp`` (the controllers' continuous-time form, as the paper's
Simulink model did), with output every ``dt``; this mode takes no sensor noise,
quantization or delay.

The true lumped disturbance the observer estimates (GUIDE §1) is recorded as
``d_true = d1 + v' - M^-1 (tau - n)`` with the controller's model at the measured state:
the acceleration the model fails to predict, plus d1 (with the paper's sensor v = x2).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .checks import as_vector, integer, positive_number
from .controllers.base import Controller
from .controllers.limits import saturate, torque_limits
from .disturbances import Disturbance, Friction, Sensor, evaluate_signal
from .dynamics.base import Dynamics
from .errors import AdsmcError, InputError
from .trajectories import Reference

__all__ = ["Result", "SimulationError", "simulate"]

MODES = ("sampled", "continuous")
#: a velocity beyond this [rad/s] is taken as divergence
DIVERGED = 1e6
#: reference samples computed at once in sampled mode
CHUNK = 4096


class SimulationError(AdsmcError, RuntimeError):
    """The closed loop diverged (non-finite or runaway state) or could not be integrated."""


@dataclass
class Result:
    """A recorded run, one row per recorded sample (every ``record_every`` steps).

    t [s]; q, q_d (nq columns); v, v_d [rad/s]; e = q (-) q_d [rad], q_d_offset =
    q_d (-) neutral [rad] and tau [N·m] (nv columns); d_hat, d_true [rad/s^2] and
    gamma_hat [1/s] where the controller has an observer (else None).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    q_d: np.ndarray
    v_d: np.ndarray
    e: np.ndarray
    d_hat: np.ndarray | None
    d_true: np.ndarray | None
    gamma_hat: np.ndarray | None
    q_d_offset: np.ndarray
    joint_names: tuple[str, ...]
    robot: str
    controller: str
    mode: str
    dt: float
    info: dict = field(default_factory=dict)

    def metrics(self, band=0.04, after: float = 0.0) -> dict:
        """Per-joint metrics (see :func:`adsmc.metrics.metrics`)."""
        from .metrics import metrics

        return metrics(self, band=band, after=after)

    def plot(self, zoom=None):
        """The paper's Figures 3-4 for this run (see :func:`adsmc.plots.plot_result`)."""
        from .plots import plot_result

        return plot_result(self, zoom=zoom)


@dataclass
class _Setup:
    """The checked arguments of one run."""

    model: Dynamics
    plant: Dynamics
    controller: Controller
    reference: Reference
    duration: float
    dt: float
    q0: np.ndarray
    v0: np.ndarray
    disturbance: Disturbance
    sensor: Sensor
    friction: Friction | None
    limit: np.ndarray | None
    substeps: int
    record_every: int
    observer: bool
    plant_change: tuple | None = None

    def __post_init__(self):
        from . import simulate_kernel  # numba loads only when a simulation runs

        self.kernel = simulate_kernel
        # the plant's right-hand side (2), specialised once: a step calls each several times
        self.velocity = self._plain_velocity if self.disturbance.d1 is None else self._disturbed_velocity
        plain = self.friction is None and self.disturbance.d2 is None
        self.acceleration = self._plain_acceleration if plain else self._full_acceleration
        self.advance = simulate_kernel.advance if self.plant.nq == self.plant.nv else self._advance_on_group
        self.use_plant(self.plant)

    def use_plant(self, plant: Dynamics) -> None:
        """Make ``plant`` the plant from now on (a payload change during the run)."""
        self.plant = plant
        # with the model as plant, an exact sensor and no friction, M^-1 (tau - n) at the
        # measured state is the plant's own: the lumped disturbance is d1 + d2, no ABA needed
        self.model_is_plant = self.model is plant and self.friction is None

    @property
    def steps(self) -> int:
        return int(round(self.duration / self.dt))

    def d1(self, t, q, v) -> np.ndarray | None:
        signal = self.disturbance.d1
        return None if signal is None else evaluate_signal("d1", signal, t, q, v, self.plant.nv)

    def d2(self, t, q, v) -> np.ndarray | None:
        signal = self.disturbance.d2
        return None if signal is None else evaluate_signal("d2", signal, t, q, v, self.plant.nv)

    def _full_acceleration(self, t, q, v, tau) -> np.ndarray:
        """v' of the plant (2) under the applied torque ``tau``."""
        if self.friction is not None:
            tau = tau + self.friction.torque(v)
        a = self.plant.forward_dynamics_unchecked(q, v, tau)
        d2 = self.d2(t, q, v)
        return a if d2 is None else a + d2

    def _plain_acceleration(self, t, q, v, tau) -> np.ndarray:
        """v' of the plant (2) without friction and d2."""
        return self.plant.forward_dynamics_unchecked(q, v, tau)

    def _disturbed_velocity(self, t, q, v) -> np.ndarray:
        """q' of the plant (2), as a tangent vector."""
        return v + self.d1(t, q, v)

    @staticmethod
    def _plain_velocity(t, q, v) -> np.ndarray:
        """q' of the plant (2) without d1."""
        return v

    def _advance_on_group(self, q, v, dq, a, step, q_out, v_out):
        """q_out = q (+) step dq, v_out = v + step a, on a plant with continuous or other
        Lie-group joints."""
        q_out[:] = self.plant.integrate(q, step * dq)
        v_out[:] = v + step * a

    def saturate(self, tau: np.ndarray) -> np.ndarray:
        return saturate(tau, self.limit)

    def check(self, t, q, v) -> None:
        if not self.kernel.bounded(q, v, DIVERGED):
            raise SimulationError(
                f"the closed loop diverged at t = {t:.6g} s: q = {np.round(q, 6).tolist()}, v = {np.round(v, 6).tolist()}"
            )

    def d_true(self, t, q, v, q_m, v_m, tau, a) -> np.ndarray:
        """The lumped disturbance the observer sees, d1 + v' - M^-1 (tau - n) at (q_m, v_m)."""
        d1 = self.d1(t, q, v)
        if self.model_is_plant and q_m is q and v_m is v:
            d2 = self.d2(t, q, v)
            lumped = np.zeros(self.plant.nv) if d2 is None else d2
        else:
            lumped = a - self.model.forward_dynamics_unchecked(q_m, v_m, tau)
        return lumped if d1 is None else lumped + d1


def simulate(
    dynamics,
    controller,
    reference,
    duration,
    q0=None,
    v0=None,
    plant=None,
    disturbance=None,
    dt=1e-3,
    mode="sampled",
    sensor=None,
    friction=None,
    torque_limit=None,
    substeps=1,
    record_every=1,
    rtol=1e-8,
    atol=1e-10,
    plant_change=None,
) -> Result:
    """Run ``controller`` on ``plant`` (default ``dynamics``) tracking ``reference`` for
    ``duration`` [s].

    q0, v0 : initial plant state; None starts on the reference at t = 0.
    disturbance : :class:`adsmc.Disturbance` (d1, d2) or None.
    dt : control period and output interval [s]; ``mode``: ``"sampled"`` or ``"continuous"``.
    sensor : :class:`adsmc.Sensor` (default: exact, v = x2).
    friction : None, ``"urdf"`` (the plant's URDF damping and friction) or :class:`adsmc.Friction`.
    torque_limit : actuator saturation of the plant: None, ``"urdf"`` or per-joint [N·m].
    substeps : RK4 steps of the plant per control period (sampled mode).
    record_every : keep one sample in this many (long runs stay small).
    rtol, atol : solver tolerances (continuous mode).
    plant_change : None or (t [s], plant): the plant becomes ``plant`` at t, e.g. a payload
        picked up halfway (sampled mode).
    """
    setup = _setup(dynamics, controller, reference, duration, q0, v0, plant, disturbance, dt, mode, sensor, friction,
                   torque_limit, substeps, record_every, plant_change)
    controller.reset()
    plant = setup.plant  # the plant at t = 0 names the run
    rows = _sampled(setup) if mode == "sampled" else _continuous(setup, rtol, atol)
    names = ("t", "q", "v", "tau", "q_d", "v_d", "e", "d_hat", "d_true", "gamma_hat")
    columns = dict(zip(names, rows))
    if not setup.observer:
        columns.update(d_hat=None, d_true=None, gamma_hat=None)
    neutral = plant.neutral()
    if plant.nq == plant.nv:  # a vector space
        q_d_offset = columns["q_d"] - neutral
    else:
        q_d_offset = np.array([plant.difference_unchecked(neutral, row) for row in columns["q_d"]])
    return Result(
        **columns,
        q_d_offset=q_d_offset,
        joint_names=tuple(plant.joint_names),
        robot=plant.name,
        controller=type(controller).__name__,
        mode=mode,
        dt=setup.dt,
        info={"steps": setup.steps, "substeps": setup.substeps, "record_every": setup.record_every},
    )


def _setup(dynamics, controller, reference, duration, q0, v0, plant, disturbance, dt, mode, sensor, friction,
           torque_limit, substeps, record_every, plant_change) -> _Setup:
    if not isinstance(dynamics, Dynamics):
        raise InputError(f"dynamics must be an adsmc Dynamics object, got {type(dynamics).__name__}")
    plant = dynamics if plant is None else plant
    if not isinstance(plant, Dynamics):
        raise InputError(f"plant must be an adsmc Dynamics object or None, got {type(plant).__name__}")
    if not isinstance(controller, Controller):
        raise InputError(f"controller must be an adsmc Controller, got {type(controller).__name__}")
    model = controller.dynamics
    for name, other in (("plant", plant), ("the controller's model", model)):
        if (other.nq, other.nv) != (dynamics.nq, dynamics.nv):
            raise InputError(
                f"{name} has nq = {other.nq}, nv = {other.nv} but the robot has nq = {dynamics.nq}, nv = {dynamics.nv}"
            )
    if not isinstance(reference, Reference):
        raise InputError(f"reference must be an adsmc Reference (e.g. adsmc.Sinusoid), got {type(reference).__name__}")
    if reference.nv != plant.nv or reference.origin.size != plant.nq:
        raise InputError(
            f"the reference has {reference.origin.size} coordinates and {reference.nv} velocities, "
            f"the robot nq = {plant.nq}, nv = {plant.nv}"
        )
    duration = positive_number("duration", duration)
    dt = positive_number("dt", dt)
    if dt > duration:
        raise InputError(f"dt must be <= duration = {duration:g} s, got {dt:g}")
    if mode not in MODES:
        raise InputError(f"mode must be 'sampled' or 'continuous', got {mode!r}")
    if disturbance is None:
        disturbance = Disturbance()
    if not isinstance(disturbance, Disturbance):
        raise InputError(f"disturbance must be an adsmc Disturbance or None, got {type(disturbance).__name__}")
    sensor = Sensor() if sensor is None else sensor
    if not isinstance(sensor, Sensor):
        raise InputError(f"sensor must be an adsmc Sensor or None, got {type(sensor).__name__}")
    if mode == "continuous" and not sensor.ideal:
        raise InputError("sensor noise, quantization and delay need mode='sampled'")
    if friction == "urdf":
        friction = Friction.from_urdf(plant)
    if friction is not None and not isinstance(friction, Friction):
        raise InputError(f"friction must be None, 'urdf' or an adsmc Friction, got {friction!r}")
    if plant_change is not None:
        if not (isinstance(plant_change, tuple) and len(plant_change) == 2 and isinstance(plant_change[1], Dynamics)):
            raise InputError(f"plant_change must be None or a (time [s], Dynamics) pair, got {plant_change!r}")
        when, later = plant_change
        if not (isinstance(when, (int, float)) and 0 < when < duration):
            raise InputError(f"plant_change time must be in (0, duration = {duration:g}) s, got {when!r}")
        if (later.nq, later.nv) != (plant.nq, plant.nv):
            raise InputError(f"the changed plant has nq = {later.nq}, nv = {later.nv} but the robot has nq = {plant.nq}, nv = {plant.nv}")
        if mode != "sampled":
            raise InputError("plant_change needs mode='sampled'")
    reference.check_limits(plant, np.linspace(0.0, duration, 1 + int(min(2000, round(duration / dt)))))
    q_ref, v_ref, _ = reference(0.0)
    q0 = q_ref if q0 is None else as_vector("q0", q0, plant.nq)
    v0 = v_ref if v0 is None else as_vector("v0", v0, plant.nv)
    return _Setup(
        model=model,
        plant=plant,
        controller=controller,
        reference=reference,
        duration=duration,
        dt=dt,
        q0=q0,
        v0=v0,
        disturbance=disturbance,
        sensor=sensor,
        friction=friction,
        limit=torque_limits(plant, torque_limit),
        substeps=integer("substeps", substeps, 1),
        record_every=integer("record_every", record_every, 1),
        observer=hasattr(controller, "d_hat"),
        plant_change=plant_change,
    )


class _Recorder:
    """Preallocated arrays for every ``every``-th of ``steps + 1`` samples."""

    def __init__(self, setup: _Setup):
        n, nq, nv = setup.steps // setup.record_every + 1, setup.plant.nq, setup.plant.nv
        self.every = setup.record_every
        self.t = np.empty(n)
        self.q, self.q_d = np.empty((n, nq)), np.empty((n, nq))
        self.v, self.v_d, self.e, self.tau = (np.empty((n, nv)) for _ in range(4))
        self.d_hat, self.d_true = (np.full((n, nv), np.nan) for _ in range(2))
        self.gamma_hat = np.full(n, np.nan)

    def rows(self):
        return self.t, self.q, self.v, self.tau, self.q_d, self.v_d, self.e, self.d_hat, self.d_true, self.gamma_hat


def _sampled(setup: _Setup):
    plant, controller, sensor, reference = setup.plant, setup.controller, setup.sensor, setup.reference
    steps, dt, substeps, h = setup.steps, setup.dt, setup.substeps, setup.dt / setup.substeps
    acceleration, check, observer = setup.acceleration, setup.check, setup.observer
    exact = sensor.ideal and sensor.velocity == "state"  # the controller sees (q, v) itself
    record, rk4 = _Recorder(setup), _RK4(setup)
    every = record.every
    rng = np.random.default_rng(sensor.seed)
    delayed = []  # measurements waiting out the sensor's delay
    q, v = setup.q0.copy(), setup.v0.copy()
    change = setup.plant_change
    for k in range(steps + 1):
        c = k % CHUNK
        if c == 0:  # the reference, sampled a chunk at a time so long runs stay small
            times = np.arange(k, min(k + CHUNK, steps + 1) + 1) * dt
            Q_d, V_d, A_d = reference.sample(times[:-1])
        t, q_d = times[c], Q_d[c]
        if change is not None and t >= change[0]:
            setup.use_plant(change[1])
            change = None
        q_m, v_m = (q, v) if exact else _measure(setup, t, q, v, rng, delayed)
        tau = setup.saturate(controller.compute(t, q_m, v_m, q_d, V_d[c], A_d[c]))
        a = acceleration(t, q, v, tau)
        if k % every == 0:
            i = k // every
            record.t[i], record.q[i], record.v[i], record.tau[i] = t, q, v, tau
            record.q_d[i], record.v_d[i], record.e[i] = q_d, V_d[c], plant.difference_unchecked(q_d, q)
            if observer:
                record.d_hat[i], record.gamma_hat[i] = controller.d_hat, controller.gamma_hat
                record.d_true[i] = setup.d_true(t, q, v, q_m, v_m, tau, a)
        if k == steps:
            break
        for j in range(substeps):
            s = t + j * h
            q, v = rk4(s, q, v, tau, h, a if j == 0 else acceleration(s, q, v, tau))
        check(times[c + 1], q, v)
    return record.rows()


def _measure(setup: _Setup, t, q, v, rng, delayed):
    """What the sensor gives the controller at t: (q, v) differentiated, corrupted, delayed."""
    sensor = setup.sensor
    q_m, v_m = q, v
    if sensor.velocity == "derivative":
        v_m = setup.velocity(t, q, v)
    q_m, v_m = sensor.corrupt(setup.plant, q_m, v_m, rng)
    if sensor.delay:
        delayed.append((q_m, v_m))
        q_m, v_m = delayed.pop(0) if len(delayed) > sensor.delay else delayed[0]
    return q_m, v_m


class _RK4:
    """Classic RK4 steps of the plant with the torque held, on buffers kept across steps
    (the stage states, the mean slopes); each step returns fresh (q, v)."""

    def __init__(self, setup: _Setup):
        self.setup, nq, nv = setup, setup.plant.nq, setup.plant.nv
        self.q_stage = np.empty((3, nq))  # the stage states 2, 3, 4
        self.v_stage = np.empty((3, nv))
        self.dq_mean, self.a_mean = np.empty(nv), np.empty(nv)

    def __call__(self, t, q, v, tau, h, a1):
        """(q, v) at t + h from (q, v) at t; a1 = v'(t)."""
        setup = self.setup
        velocity, acceleration, advance, mid = setup.velocity, setup.acceleration, setup.advance, t + 0.5 * h
        (q2, q3, q4), (v2, v3, v4) = self.q_stage, self.v_stage
        dq1 = velocity(t, q, v)
        advance(q, v, dq1, a1, 0.5 * h, q2, v2)
        dq2, a2 = velocity(mid, q2, v2), acceleration(mid, q2, v2, tau)
        advance(q, v, dq2, a2, 0.5 * h, q3, v3)
        dq3, a3 = velocity(mid, q3, v3), acceleration(mid, q3, v3, tau)
        advance(q, v, dq3, a3, h, q4, v4)
        dq4, a4 = velocity(t + h, q4, v4), acceleration(t + h, q4, v4, tau)
        setup.kernel.slopes(dq1, dq2, dq3, dq4, a1, a2, a3, a4, self.dq_mean, self.a_mean)
        q_next, v_next = np.empty_like(q), np.empty_like(v)
        advance(q, v, self.dq_mean, self.a_mean, h, q_next, v_next)
        return q_next, v_next


def _continuous(setup: _Setup, rtol: float, atol: float):
    """Controller and plant together; state z = (dq, v, x) with q = q0 (+) dq."""
    from scipy.integrate import solve_ivp  # imported here: scipy.integrate takes 0.4 s to load
    plant, controller = setup.plant, setup.controller
    nv = plant.nv
    reference = setup.reference

    def evaluate(t, z):
        q, v, x = plant.integrate(setup.q0, z[:nv]), z[nv : 2 * nv], z[2 * nv :]
        v_m = setup.velocity(t, q, v) if setup.sensor.velocity == "derivative" else v
        q_d, v_d, a_d = reference(t)
        out = controller.evaluate(t, x, q, v_m, q_d, v_d, a_d)
        tau = setup.saturate(out.tau)
        return q, v, v_m, q_d, v_d, out, tau, setup.acceleration(t, q, v, tau)

    def rhs(t, z):
        q, v, _, _, _, out, _, a = evaluate(t, z)
        return np.concatenate([setup.velocity(t, q, v), a, out.dx])

    times = np.arange(setup.steps + 1) * setup.dt
    times = times[:: setup.record_every]
    z0 = np.concatenate([np.zeros(nv), setup.v0, controller.initial_state()])
    try:
        solution = solve_ivp(rhs, (0.0, times[-1]), z0, t_eval=times, rtol=rtol, atol=atol)
    except (AdsmcError, FloatingPointError) as error:
        raise SimulationError(f"the closed loop could not be integrated: {error}") from error
    if solution.status != 0 or solution.y.shape[1] != times.size:
        last = solution.t[-1] if solution.t.size else 0.0
        raise SimulationError(f"the closed loop diverged or stalled near t = {last:.6g} s: {solution.message}")
    record = _Recorder(setup)
    for i, (t, z) in enumerate(zip(solution.t, np.ascontiguousarray(solution.y.T))):
        q, v, v_m, q_d, v_d, out, tau, a = evaluate(t, z)
        setup.check(t, q, v)
        record.t[i], record.q[i], record.v[i], record.tau[i] = t, q, v, tau
        record.q_d[i], record.v_d[i], record.e[i] = q_d, v_d, plant.difference_unchecked(q_d, q)
        if setup.observer:
            record.d_hat[i], record.gamma_hat[i] = out.d_hat, z[-1]  # an observer's state ends with gamma_hat
            record.d_true[i] = setup.d_true(t, q, v, q, v_m, tau, a)
    return record.rows()
