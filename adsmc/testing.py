"""Contract checks: the properties every bundled controller, reference and plant has, run
on a user's, in a test, a notebook or before a long study. Each check raises
:class:`~adsmc.errors.ContractError` (an AssertionError too, so that pytest shows it as a
failed assertion) naming the property and what broke it.

- :func:`check_controller`: the contract of :class:`adsmc.Controller` (its doc, "how to
  write a controller"): torques of shape (nv,), finite, within ``torque_limit``; the same
  torques after :meth:`~adsmc.Controller.reset` (a run starts from nothing of the one
  before); no state shared between two instances; the same torques from a pickled copy
  (a sweep's worker processes receive controllers pickled); its gains read back by
  :func:`adsmc.controllers.gains_of` and a controller built from them acting alike; its
  signals of fixed size; its continuous-time form of the declared sizes.
- :func:`check_reference`: the contract of :class:`adsmc.Reference`: shapes, finite
  values, one instant as the chunk gives it, v_d and a_d the derivatives of q_d and v_d
  (central differences on the configuration manifold), the same samples twice and from a
  pickled copy.
- :func:`check_plant`: the contract of :class:`adsmc.Plant` (:mod:`adsmc.sim.plants`):
  a step that returns the start's acceleration and leaves new state arrays (the old ones
  unchanged), finite states of the right shapes, the same motion from the same start and
  from a pickled copy, and a record (``describe``) of plain data that names its engine.

Each check returns a :class:`Speed` report: what one call costs (a controller's
``compute``, a reference's ``sample`` per control period on chunks of :data:`CHUNK`, a
plant's ``step``) in seconds and in calls of ``pin.rnea`` on the same robot measured in
the same process (the unit of the project's speed targets), where the robot is a
Pinocchio one.

The pickled copies are made here, of the objects given, and read back at once: nothing
is read from a file.
"""

from __future__ import annotations

import json
import pickle
import time
from typing import NamedTuple

import numpy as np

from .checks import POSITIVE, number
from .controllers import Controller, build, gains_of, label_of
from .errors import ContractError
from .sim.disturbances import Disturbance, Friction
from .sim.plants import Plant
from .sim.reference import as_reference

__all__ = ["Speed", "check_controller", "check_plant", "check_reference"]

#: control period [s] and number of instants the checks drive a controller or plant over
DT, STEPS = 1e-3, 100
#: the control periods a reference is sampled for at a time, as the closed loop does
CHUNK = 4096


class Speed(NamedTuple):
    """What one call costs: ``seconds``, and ``rnea``, the same in calls of ``pin.rnea`` on
    the robot (None for a robot that is not Pinocchio's)."""

    seconds: float
    rnea: float | None

    def __str__(self) -> str:
        return f"{self.seconds * 1e6:.3g} µs" + ("" if self.rnea is None else f" ({self.rnea:.3g} × pin.rnea)")


def _speed(call, robot, repeats: int, per: int = 1) -> Speed:
    """The least time of ``call()`` over 5 rounds of ``repeats`` calls, divided by ``per``,
    and against one ``pin.rnea`` call on ``robot``'s model where it has one."""
    def least(function, count):
        best = np.inf
        for _ in range(5):
            start = time.perf_counter()
            for _ in range(count):
                function()
            best = min(best, (time.perf_counter() - start) / count)
        return best

    seconds = least(call, repeats) / per
    model = getattr(robot, "model", None)
    if model is None or not hasattr(robot, "data"):
        return Speed(seconds, None)
    import pinocchio

    q, zero = robot.neutral(), np.zeros(robot.nv)
    return Speed(seconds, seconds / least(lambda: pinocchio.rnea(model, robot.data, q, zero, zero), 1000))


def _states(robot, rng, count):
    """``count`` (q, v) pairs: q near the robot's home (or neutral), v of order 0.5."""
    home = getattr(robot, "home", None)
    centre = robot.neutral() if home is None else home
    return [(robot.integrate(centre, 0.1 * rng.standard_normal(robot.nv)), 0.5 * rng.standard_normal(robot.nv))
            for _ in range(count)]


def _attempt(what: str, function):
    """``function()``, or a ContractError saying ``what`` failed and how."""
    try:
        return function()
    except ContractError:
        raise
    except (Exception, SystemExit) as error:  # the user's code: a contract broken, said as such
        raise ContractError(f"{what} failed: {type(error).__name__}: {error}") from error


def _torques(controller, inputs, name: str) -> np.ndarray:
    """The torques ``controller`` computes, reset first, over ``inputs`` (t, q, v, q_d, v_d,
    a_d, read-only: a law that changes one fails), its signals of one shape throughout."""
    def run():
        controller.reset()
        torques, shapes = [], None
        for instant in inputs:
            torques.append(controller.compute(*instant))
            now = [np.shape(getattr(controller, signal, None)) for signal in controller.signal_names]
            if shapes is not None and now != shapes:
                raise ContractError(f"{name}'s signals (signal_names) must keep their shapes, got {shapes} then {now} "
                                    f"at t = {instant[0]:g} s")
            shapes = now
        return np.array(torques)

    return _attempt(f"{name}.compute over {len(inputs)} control periods", run)


def _inputs(robot, seed: int) -> list:
    rng = np.random.default_rng(seed)
    measured, desired = _states(robot, rng, STEPS), _states(robot, rng, STEPS)
    instants = [(k * DT, q, v, q_d, v_d, 0.3 * rng.standard_normal(robot.nv))
                for k, ((q, v), (q_d, v_d)) in enumerate(zip(measured, desired))]
    for instant in instants:
        for array in instant[1:]:
            array.flags.writeable = False  # as the run's own state: a law must not change it
    return instants


def check_controller(controller, robot=None, seed: int = 0) -> Speed:
    """Check ``controller`` against the contract of :class:`adsmc.Controller` (module doc).

    Parameters
    ----------
    controller : Controller, or a class or name (:func:`adsmc.controllers.controller_class`)
        An instance, or what names one: then built on ``robot`` with its defaults.
    robot : Dynamics, optional
        The model to build it on (default: the instance's own).
    seed : int
        The random states it is driven through.

    Returns
    -------
    Speed
        What one ``compute`` costs.

    Raises
    ------
    ContractError
        A property does not hold (the message names it).
    """
    if not isinstance(controller, Controller):
        if robot is None:
            raise ContractError("check_controller needs robot= to build a controller given by its class or name")
        controller = _attempt(f"building {label_of(controller)}", lambda: build(controller, robot, {}))
    name, robot = type(controller).__name__, controller.dynamics
    inputs = _inputs(robot, seed)
    first = _torques(controller, inputs, name)
    if first.shape != (STEPS, robot.nv) or not np.all(np.isfinite(first)):
        raise ContractError(f"{name}.compute must return nv = {robot.nv} finite torques, got shape {first.shape[1:]}"
                            + ("" if np.all(np.isfinite(first)) else " with non-finite values"))
    if controller.torque_limit is not None and np.any(np.abs(first) > controller.torque_limit + 1e-12):
        raise ContractError(f"{name}.compute must stay within torque_limit {controller.torque_limit.tolist()}")
    _same(first, _torques(controller, inputs, name), f"{name} after reset() must compute the torques of its first run: "
                                                     "reset() must forget every state")
    other = _attempt(f"building {name} from gains_of(controller)", lambda: type(controller)(robot, **_gains(controller)))
    _same(first, _torques(other, inputs, name), f"{name} built from gains_of(controller) must act alike: each gain of "
                                                "gain_names must be kept under its name", 1e-12)

    def interleaved():  # another instance driven elsewhere in between
        controller.reset(), other.reset()
        alone = []
        for instant, shifted in zip(inputs, reversed(inputs)):
            alone.append(controller.compute(*instant))
            other.compute(instant[0], *shifted[1:])
        return np.array(alone)

    _same(first, _attempt(f"two {name} instances driven in turns", interleaved),
          f"two {name} instances must share no state: driving one changed the other's torques")
    copy = _attempt(f"pickling {name} (a sweep's workers receive it pickled)", lambda: pickle.loads(pickle.dumps(controller)))
    _same(first, _torques(copy, inputs, name),
          f"a pickled {name} must compute the torques of the original (a sweep's workers receive it pickled)")
    _check_signals(controller, name)
    _check_continuous(controller, name, inputs[0])
    controller.reset()
    calls = iter(range(10**9))
    return _speed(lambda: controller.compute(next(calls) * DT, *inputs[0][1:]), robot, 200)


def _gains(controller) -> dict:
    gains = gains_of(controller)
    missing = [gain for gain in (getattr(type(controller), "gain_names", None) or ()) if gain not in gains]
    if missing:
        raise ContractError(f"{type(controller).__name__} declares the gain {missing[0]!r} (gain_names) but keeps no "
                            "attribute of that name")
    return gains


def _check_signals(controller, name: str) -> None:
    for signal in controller.signal_names:
        value = np.asarray(getattr(controller, signal, None), dtype=object)
        if value.ndim > 1 or not all(isinstance(x, (int, float, np.number)) and np.isfinite(x) for x in value.ravel()):
            raise ContractError(f"{name}.{signal} (signal_names) must be a finite number or a 1-D array of them after "
                                f"compute, got {getattr(controller, signal, None)!r}")


def _check_continuous(controller, name: str, instant) -> None:
    controller.reset()
    x = controller.initial_state()
    out = _attempt(f"{name}.evaluate (its continuous form)", lambda: controller.evaluate(instant[0], x, *instant[1:]))
    if np.shape(x) != (controller.state_size,) or np.shape(out.dx) != (controller.state_size,):
        raise ContractError(f"{name}'s continuous form must have state_size = {controller.state_size} values in "
                            f"initial_state() and dx, got {np.shape(x)} and {np.shape(out.dx)}")
    if np.shape(out.tau) != (controller.dynamics.nv,) or not np.all(np.isfinite(out.tau)):
        raise ContractError(f"{name}.evaluate must return nv = {controller.dynamics.nv} finite torques")


def _same(expected: np.ndarray, got: np.ndarray, message: str, rtol: float = 0.0) -> None:
    """``got`` is ``expected``: the same values (within ``rtol`` of their largest), else
    a ContractError."""
    if expected.shape != got.shape or not np.allclose(expected, got, rtol=0.0, atol=rtol * np.abs(expected).max()):
        gap = np.abs(expected - got).max() if expected.shape == got.shape else "shapes differ"
        raise ContractError(f"{message} (largest difference {gap})")


def _off_circle(robot, q: np.ndarray) -> tuple:
    """The first row of configurations ``q`` where a continuous joint's (cos, sin) is off
    the unit circle, and that joint's name; (None, None) where there is none."""
    layout = robot.tangent_layout() if robot.nq != robot.nv else None
    for i, (start, continuous) in enumerate(layout if layout is not None else ()):
        off = np.flatnonzero(np.abs(np.hypot(q[:, start], q[:, start + 1]) - 1.0) > 1e-9) if continuous else ()
        if len(off):
            return int(off[0]), robot.joint_names[i]
    return None, None


def check_reference(reference, robot, duration: float | None = None, tolerance: float = 5e-3) -> Speed:
    """Check ``reference`` (a Reference, or a callable ``f(t) -> (q_d, v_d, a_d)``)
    against the contract of :class:`adsmc.Reference` over [0, ``duration``] [s]
    (default: its own duration, else 2 s) on ``robot``: v_d and a_d within ``tolerance``
    (relative to their size, at least 1) of the central differences of q_d and v_d (an
    analytic reference's are exact; a CartesianReference's a_d is its CLIK's, within a few
    tenths of a percent), a continuous joint's (cos, sin) on the unit circle.

    Returns
    -------
    Speed
        What ``sample`` costs per control period, on chunks of :data:`CHUNK`.

    Raises
    ------
    ContractError
        A property does not hold (the message names it and the time).
    InputError
        ``duration`` is not a number > 0.
    """
    reference = _attempt("taking it as a reference", lambda: as_reference(reference, robot))
    name, h = type(reference).__name__, 1e-5
    duration = number("duration", duration or getattr(reference, "duration", None) or 2.0, POSITIVE, "s")
    times = np.linspace(h, max(duration, 4 * h) - h, 200)

    def sampled(at):  # copies: a reference may reuse its arrays from one call to the next
        return tuple(np.array(x, dtype=float) for x in _attempt(f"{name}.sample", lambda: reference.sample(at)))

    q, v, a = sampled(times)
    shapes = ((len(times), robot.nq), (len(times), robot.nv), (len(times), robot.nv))
    if (q.shape, v.shape, a.shape) != shapes:
        raise ContractError(f"{name}.sample must return shapes {shapes}, got {(q.shape, v.shape, a.shape)}")
    if not all(np.all(np.isfinite(x)) for x in (q, v, a)):
        raise ContractError(f"{name}.sample must return finite values")
    k, joint = _off_circle(robot, q)
    if k is not None:
        raise ContractError(f"{name}'s q_d of continuous joint {joint!r} must be a (cos, sin) on the unit circle, at t = "
                            f"{times[k]:.6g} s it is not")
    one = _attempt(f"{name} at one instant", lambda: reference(times[7]))
    if not all(np.allclose(x, y[7], rtol=1e-12, atol=1e-12) for x, y in zip(one, (q, v, a))):
        raise ContractError(f"{name} at one instant (t = {times[7]:g} s) must be what sample gives there")
    (q_minus, v_minus, _), (q_plus, v_plus, _) = sampled(times - h), sampled(times + h)
    rate = np.array([robot.difference(q0, q1) for q0, q1 in zip(q_minus, q_plus)]) / (2 * h)
    for what, derivative, given in (("v_d", rate, v), ("a_d", (v_plus - v_minus) / (2 * h), a)):
        gap = np.abs(derivative - given) / np.maximum(1.0, np.abs(given))
        if gap.max() > tolerance:
            k = int(np.argmax(gap.max(axis=1)))
            raise ContractError(f"{name}'s {what} must be the derivative of {'q_d' if what == 'v_d' else 'v_d'}: at t = "
                                f"{times[k]:.6g} s it is off by {gap.max():.3g} (relative)")
    copy = _attempt(f"pickling {name} (a sweep's workers receive it pickled)", lambda: pickle.loads(pickle.dumps(reference)))
    for label, other in (("twice", sampled(times)), ("from a pickled copy", tuple(np.asarray(x) for x in copy.sample(times)))):
        if not all(np.array_equal(x, y) for x, y in zip((q, v, a), other)):
            raise ContractError(f"{name}.sample must give the same samples {label}")
    chunk = np.arange(CHUNK) * DT
    return _speed(lambda: reference.sample(chunk), robot, 3, CHUNK)


def check_plant(plant, robot=None, seed: int = 0) -> Speed:
    """Check ``plant`` against the contract of :class:`adsmc.Plant` (module doc), stepped
    from a state near its robot's home under random torques; with ``robot`` (the
    controllers' model), that the plant moves a robot of its sizes.

    Returns
    -------
    Speed
        What one ``step`` of a control period costs.

    Raises
    ------
    ContractError
        A property does not hold (the message names it).
    """
    if not isinstance(plant, Plant):
        raise ContractError(f"a plant must be an adsmc.Plant, got {type(plant).__name__}")
    name, model, robot = type(plant).__name__, robot, plant.dynamics
    if model is not None and (model.nq, model.nv) != (robot.nq, robot.nv):
        raise ContractError(f"{name} moves a robot of nq = {robot.nq}, nv = {robot.nv}; the model has nq = {model.nq}, "
                            f"nv = {model.nv}")
    rng = np.random.default_rng(seed)
    (q0, v0), = _states(robot, rng, 1)
    torques = [rng.standard_normal(robot.nv) for _ in range(STEPS)]
    first = _motion(plant, q0, v0, torques, name)
    _same(first, _motion(plant, q0, v0, torques, name), f"{name} started again from the same state must move alike")
    copy = _attempt(f"pickling {name} (a sweep's workers receive it pickled)", lambda: pickle.loads(pickle.dumps(plant)))
    _same(first, _motion(copy, q0, v0, torques, name),
          f"a pickled {name} must move as the original (a sweep's workers receive it pickled)")
    _check_what_acts(plant, name, q0, v0, torques[0])
    described = _attempt(f"{name}.describe()", plant.describe)
    if not isinstance(described, dict) or not isinstance(described.get("engine"), str):
        raise ContractError(f"{name}.describe() must return a dict naming its 'engine', got {described!r}")
    try:
        json.dumps(described, allow_nan=False)
    except (TypeError, ValueError) as error:
        raise ContractError(f"{name}.describe() must be plain JSON data (it is recorded with every run): {error}") from None
    plant.start(q0.copy(), v0.copy(), Disturbance(), None)
    return _speed(lambda: plant.step(0.0, torques[0], DT), robot, 50)


def _check_what_acts(plant, name: str, q0, v0, tau) -> None:
    """The plant's acceleration is plant (2)'s: a step of 1 µs moves q by v dt and v by
    v' dt; a matched disturbance d2 adds to v'; friction acts as its torque would (its
    own M^-1 tau_friction, read off its response to that torque)."""
    robot, h = plant.dynamics, 1e-6
    _attempt(f"{name}.start", lambda: plant.start(q0.copy(), v0.copy(), Disturbance(), None))
    a0 = plant.acceleration(0.0, tau)
    plant.step(0.0, tau, h)
    moved, rate = robot.difference(q0, plant.q) / h, (plant.v - v0) / h
    for what, got, expected in (("q by v dt", moved, v0), ("v by v' dt (acceleration_at)", rate, a0)):
        if not np.allclose(got, expected, rtol=1e-3, atol=1e-3 * (1.0 + np.abs(expected).max())):
            raise ContractError(f"{name}.step must move {what} over a short step: over 1 µs it moved at {got.tolist()}, "
                                f"expected {expected.tolist()}")
    push = np.linspace(0.5, 1.5, robot.nv)
    plant.start(q0.copy(), v0.copy(), Disturbance(d2=lambda t, q, v: push), None)
    if not np.allclose(plant.acceleration(0.0, tau) - a0, push, rtol=1e-6, atol=1e-6):
        raise ContractError(f"{name}.acceleration_at must add the matched disturbance d2 (plant (2)): with d2 = "
                            f"{push.tolist()} it changed by {(plant.acceleration(0.0, tau) - a0).tolist()}")
    friction = Friction.of(robot, viscous=0.5, coulomb=0.0)
    plant.start(q0.copy(), v0.copy(), Disturbance(), None)
    expected = plant.acceleration(0.0, tau + friction.torque(v0)) - a0  # its own M^-1 (armature and all)
    plant.start(q0.copy(), v0.copy(), Disturbance(), friction)
    if not np.allclose(plant.acceleration(0.0, tau) - a0, expected, rtol=1e-6, atol=1e-9 * (1 + np.abs(expected).max())):
        raise ContractError(f"{name}.acceleration_at must add the friction's torque, M^-1 tau_friction: with viscous "
                            f"friction 0.5 it changed by {(plant.acceleration(0.0, tau) - a0).tolist()}, expected "
                            f"{expected.tolist()}")


def _motion(plant, q0, v0, torques, name: str) -> np.ndarray:
    """The states ``plant`` passes through from (q0, v0) under ``torques``, one per period."""
    robot = plant.dynamics
    _attempt(f"{name}.start", lambda: plant.start(q0.copy(), v0.copy(), Disturbance(), None))
    states = []
    for k, tau in enumerate(torques):
        q, v = plant.q, plant.v
        before = (np.array(q, copy=True), np.array(v, copy=True))
        expected = _attempt(f"{name}.acceleration_at", lambda: plant.acceleration(k * DT, tau))
        returned = _attempt(f"{name}.step", lambda: plant.step(k * DT, tau, DT))
        if np.shape(returned) != (robot.nv,) or not np.allclose(returned, expected, rtol=1e-9, atol=1e-9):
            raise ContractError(f"{name}.step must return the acceleration at the state it started from "
                                f"(acceleration_at there), got {np.asarray(returned)!r}, expected {expected!r}")
        if plant.q is q or plant.v is v or not (np.array_equal(q, before[0]) and np.array_equal(v, before[1])):
            raise ContractError(f"{name}.step must leave new q and v arrays and the previous ones unchanged (a run's "
                                "record holds them)")
        if not (isinstance(plant.q, np.ndarray) and isinstance(plant.v, np.ndarray)):
            raise ContractError(f"{name}.step must leave q and v numpy arrays, got {type(plant.q).__name__} and "
                                f"{type(plant.v).__name__}")
        if _off_circle(robot, plant.q[None])[0] is not None:
            raise ContractError(f"{name}.step must keep each continuous joint's (cos, sin) on the unit circle, got "
                                f"q = {plant.q.tolist()}")
        if np.shape(plant.q) != (robot.nq,) or np.shape(plant.v) != (robot.nv,):
            raise ContractError(f"{name}.step must leave q of nq = {robot.nq} and v of nv = {robot.nv} values, got "
                                f"{np.shape(plant.q)} and {np.shape(plant.v)}")
        if not (np.all(np.isfinite(plant.q)) and np.all(np.isfinite(plant.v))):
            raise ContractError(f"{name}.step must leave a finite state, got q = {plant.q!r}, v = {plant.v!r}")
        states.append(np.concatenate([plant.q, plant.v]))
    return np.array(states)
