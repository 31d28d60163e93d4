"""The closed loop of one run: a controller (with its model of the robot) drives a
:class:`~adsmc.sim.plants.Plant` through a sensor and saturating actuators.

``sampled``: the controller runs at 1/dt on the sensor's measurement and its torque is
held (zero-order hold) while the plant advances. ``continuous``: controller state and
plant are integrated together by ``scipy.integrate.solve_ivp`` (the controllers'
continuous-time form, as the paper's Simulink model did), with output every dt.

Recorded besides the state: the observer's estimate and, for comparison, the true
lumped disturbance it estimates (:meth:`Plant.lumped_disturbance`).
"""

from __future__ import annotations

import numpy as np

from ..controllers.limits import saturate
from ..checks import shown
from ..errors import AdsmcError, InputError, SimulationError

__all__ = ["DIVERGED", "bytes_per_sample", "continuous", "differences", "extra_signals", "sampled"]

#: a velocity beyond this [rad/s] is taken as divergence
DIVERGED = 1e6
#: reference samples computed at once in sampled mode
CHUNK = 4096
COLUMNS = ("t", "q", "v", "tau", "q_d", "v_d", "e", "d_hat", "d_true", "gamma_hat")


def bytes_per_sample(plant, mode: str) -> float:
    """The memory a recorded sample of a run of ``plant`` takes at its peak [B]: the
    record's :data:`COLUMNS` and the Result's ``q_d_offset``, with the tracking error's
    temporary (and, with continuous joints, its rows built one by one); in continuous
    mode, also what ``solve_ivp`` holds (its per-step lists, then its output and a copy of
    it), for a controller state of up to nv + 1 values (ADSMC's). Measured with
    tracemalloc on the paper's 2-DOF arm and a 4-joint tree with continuous joints: within
    these figures."""
    nq, nv = plant.nq, plant.nv
    record = 8.0 * (2 + 2 * nq + 7 * nv) + (8.0 * nv + 150 if nq != nv else 0.0)
    if mode != "continuous":
        return record
    state = 8.0 * (2 * nv + nv + 1)
    return max(264 + 2 * state, 16 + 2 * state + record)


class _Record:
    """Preallocated columns (:data:`COLUMNS`) for every ``every``-th of ``steps + 1`` samples."""

    def __init__(self, steps: int, every: int, nq: int, nv: int):
        n = steps // every + 1
        self.every = every
        self.t = np.empty(n)
        self.q, self.q_d = np.empty((n, nq)), np.empty((n, nq))
        self.v, self.v_d, self.e, self.tau = (np.empty((n, nv)) for _ in range(4))
        self.d_hat, self.d_true = (np.full((n, nv), np.nan) for _ in range(2))
        self.gamma_hat = np.full(n, np.nan)
        self.extras = {}  # a controller's signals, by name, each made at its first sample

    def store(self, name: str, i: int, value) -> None:
        """Record the signal ``name`` (a number or an array of fixed shape) at row ``i``."""
        column = self.extras.get(name)
        if column is None:
            shape = np.shape(value)
            column = self.extras[name] = np.full((self.t.size, *shape), np.nan)
        try:
            column[i] = value
        except (TypeError, ValueError):
            raise InputError(f"the controller's signal {name!r} must be a number or an array of shape "
                             f"{column.shape[1:]} at every sample, got {shown(value)}") from None

    def columns(self) -> dict:
        return {**{name: getattr(self, name) for name in COLUMNS}, "extras": self.extras}


def _check(kernel, t, q, v, controller=None, tau=None, t_tau=None) -> None:
    """Refuse a state at ``t`` beyond :data:`DIVERGED` or not finite, naming ``controller``
    where the torque ``tau`` it computed at ``t_tau`` was not finite."""
    if not kernel.bounded(q, v, DIVERGED):
        if tau is not None and not np.all(np.isfinite(tau)):
            raise SimulationError(f"{type(controller).__name__} computed a non-finite torque {shown(tau)} at t = "
                                  f"{t_tau:.6g} s")
        raise SimulationError(
            f"the closed loop diverged at t = {t:.6g} s: q = {np.round(q, 6).tolist()}, v = {np.round(v, 6).tolist()}"
        )


def sampled(scenario, controller, plant) -> dict:
    """The sampled loop of ``scenario``. Returns the recorded columns.

    Per control period it measures, computes, clips, steps the plant and records what
    only the period knows (state, torque, the observer's estimate); the time, the
    reference and the tracking error are recorded a chunk or the run at a time, and the
    true lumped disturbance is zero at once where nothing disturbs the model."""
    from . import rk4_kernel as kernel  # numba loads only when a simulation runs

    model, sensor, reference, dt = controller.dynamics, scenario.sensor, scenario.reference, scenario.dt
    limit, compute, step = scenario.actuator_limits, controller.compute, plant.step
    steps, observer = scenario.steps, controller.has_observer
    signals = extra_signals(controller)
    exact = sensor.ideal and sensor.velocity == "state"  # the controller sees (q, v) itself
    record = _Record(steps, scenario.record_every, plant.dynamics.nq, plant.dynamics.nv)
    every = record.every
    disturbance = scenario.disturbance
    # the plant moves as the model predicts, measured exactly, undisturbed: nothing to estimate
    estimate_zero = (observer and exact and scenario.plant_change is None and scenario.plant_friction is None
                     and disturbance.d1 is None and disturbance.d2 is None and plant.moves_as(model))
    if estimate_zero:
        record.d_true[:] = 0.0
    rng = np.random.default_rng(sensor.seed)
    delayed = []  # measurements waiting out the sensor's delay
    change = scenario.plant_change
    for k in range(steps + 1):
        c = k % CHUNK
        if c == 0:  # the reference, sampled a chunk at a time so long runs stay small
            times = np.arange(k, min(k + CHUNK, steps + 1) + 1) * dt
            Q_d, V_d, A_d = reference.sample(times[:-1])
            first, kept = -(-k // every), slice((-k) % every, None, every)  # the chunk's recorded samples
            count = len(times[:-1][kept])
            record.t[first: first + count], record.q_d[first: first + count] = times[:-1][kept], Q_d[kept]
            record.v_d[first: first + count] = V_d[kept]
        t = times[c]
        if change is not None and t >= change[0]:
            plant = scenario.changed_plant(plant)
            step, change = plant.step, None
        q, v = plant.q, plant.v  # the plant's own state: a law must not change it (adsmc.testing.check_controller)
        q_m, v_m = (q, v) if exact else _measure(sensor, plant, t, rng, delayed)
        tau = saturate(compute(t, q_m, v_m, Q_d[c], V_d[c], A_d[c]), limit)
        last = k == steps
        a = plant.acceleration(t, tau) if last else step(t, tau, dt)
        if k % every == 0:
            i = k // every
            record.q[i], record.v[i], record.tau[i] = q, v, tau
            if observer:
                record.d_hat[i], record.gamma_hat[i] = controller.d_hat, controller.gamma_hat
                if not estimate_zero:
                    measured = None if q_m is q and v_m is v else (q_m, v_m)
                    record.d_true[i] = plant.lumped_disturbance(model, t, q, v, tau, a, measured)
            for name in signals:
                record.store(name, i, _signal(controller, name))
        if last:
            break
        _check(kernel, times[c + 1], plant.q, plant.v, controller, tau, t)
    record.e[:] = differences(plant.dynamics, record.q_d, record.q)
    return record.columns()


def differences(dynamics, Q0, Q1) -> np.ndarray:
    """q1 (-) q0 of each row of ``Q1`` and ``Q0`` (one of them may be one configuration):
    the tracking error of a run, for one."""
    if dynamics.nq == dynamics.nv:  # revolute and prismatic joints: a vector space
        return Q1 - Q0
    Q0, Q1 = np.broadcast_arrays(Q0, Q1)
    return np.array([dynamics.difference_unchecked(q0, q1) for q0, q1 in zip(Q0, Q1)])


def _measure(sensor, plant, t, rng, delayed):
    """What the sensor gives the controller at t: (q, v) differentiated, corrupted, delayed."""
    q_m, v_m = plant.q, plant.v
    if sensor.velocity == "derivative":
        v_m = plant.velocity(t)
    q_m, v_m = sensor.corrupt(plant.dynamics, q_m, v_m, rng)
    if sensor.delay:
        delayed.append((q_m, v_m))
        q_m, v_m = delayed.pop(0) if len(delayed) > sensor.delay else delayed[0]
    return q_m, v_m


def continuous(scenario, controller, plant) -> dict:
    """Controller and plant integrated together; state z = (dq, v, x) with q = q0 (+) dq.
    Returns the recorded columns."""
    from scipy.integrate import solve_ivp  # imported here: scipy.integrate takes 0.4 s to load

    from . import rk4_kernel as kernel

    dynamics, model, reference, limit = plant.dynamics, controller.dynamics, scenario.reference, scenario.actuator_limits
    nv, q0 = dynamics.nv, plant.q
    derivative_sensor = scenario.sensor.velocity == "derivative"

    def evaluate(t, z):
        q, v, x = dynamics.integrate(q0, z[:nv]), z[nv: 2 * nv], z[2 * nv:]
        dq = plant.velocity_at(t, q, v)
        v_m = dq if derivative_sensor else v
        q_d, v_d, a_d = reference(t)
        out = controller.evaluate(t, x, q, v_m, q_d, v_d, a_d)
        tau = saturate(out.tau, limit)
        return q, v, v_m, dq, q_d, v_d, out, tau, plant.acceleration_at(t, q, v, tau)

    def rhs(t, z):
        _, _, _, dq, _, _, out, _, a = evaluate(t, z)
        return np.concatenate([dq, a, out.dx])

    times = (np.arange(scenario.steps + 1) * scenario.dt)[:: scenario.record_every]
    z0 = np.concatenate([np.zeros(nv), plant.v, controller.initial_state()])
    try:
        solution = solve_ivp(rhs, (0.0, times[-1]), z0, t_eval=times, rtol=scenario.rtol, atol=scenario.atol)
    except (AdsmcError, FloatingPointError) as error:
        raise SimulationError(f"the closed loop could not be integrated: {error}") from error
    if solution.status != 0 or solution.y.shape[1] != times.size:
        last = solution.t[-1] if solution.t.size else 0.0
        raise SimulationError(f"the closed loop diverged or stalled near t = {last:.6g} s: {solution.message}")
    record = _Record(scenario.steps, scenario.record_every, dynamics.nq, nv)
    for i, (t, z) in enumerate(zip(solution.t, np.ascontiguousarray(solution.y.T))):
        q, v, v_m, _, q_d, v_d, out, tau, a = evaluate(t, z)
        _check(kernel, t, q, v)
        record.t[i], record.q[i], record.v[i], record.tau[i] = t, q, v, tau
        record.q_d[i], record.v_d[i] = q_d, v_d
        if controller.has_observer:
            if out.d_hat is None or out.gamma_hat is None:
                raise InputError(f"{type(controller).__name__} declares an observer (has_observer) but its evaluate() "
                                 "gives no d_hat and gamma_hat")
            record.d_hat[i], record.gamma_hat[i] = out.d_hat, out.gamma_hat
            record.d_true[i] = plant.lumped_disturbance(model, t, q, v, tau, a, None if v_m is v else (q, v_m))
        for name in extra_signals(controller):
            if out.signals is None or name not in out.signals:
                raise InputError(f"{type(controller).__name__} declares the signal {name!r} (signal_names) but its "
                                 "continuous_law's Evaluation gives none")
            record.store(name, i, out.signals[name])
    record.e[:] = differences(dynamics, record.q_d, record.q)
    return record.columns()


def _signal(controller, name: str):
    """The controller's signal ``name`` after a compute (its attribute of that name)."""
    try:
        return getattr(controller, name)
    except AttributeError:
        raise InputError(f"{type(controller).__name__} declares the signal {name!r} (signal_names) but has no attribute "
                         f"{name!r} after compute") from None


def extra_signals(controller) -> list:
    """The signals of ``controller`` (its ``signal_names``) a Result holds in ``extras``:
    all but an observer's ``d_hat`` and ``gamma_hat``, which it holds as fields."""
    kept = ("d_hat", "gamma_hat") if controller.has_observer else ()
    return [name for name in controller.signal_names if name not in kept]
