"""Closed-loop simulation in one call: a :class:`~adsmc.sim.scenario.Scenario` built from
the arguments and run once (:mod:`adsmc.sim.loop` has the loop itself)."""

from __future__ import annotations

from ..checks import instance
from ..dynamics.base import Dynamics
from .result import Result
from .scenario import Scenario

__all__ = ["simulate"]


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
    strict=False,
    file_friction=True,
) -> Result:
    """Run ``controller`` on ``plant`` (default ``dynamics``) tracking ``reference`` for
    ``duration`` [s].

    Parameters
    ----------
    dynamics : Dynamics
        The robot (the plant unless ``plant`` is given).
    controller : Controller
        Reset, then run at 1/dt (or in continuous time).
    reference : Reference
        ``reference(t) -> (q_d, v_d, a_d)``, within the joint limits.
    duration : number
        Run length [s].
    q0, v0, plant, disturbance, dt, mode, sensor, friction, torque_limit, substeps, record_every, rtol, atol, plant_change, strict, file_friction
        As the fields of :class:`adsmc.Scenario` (``plant``: a Dynamics, stepped by
        RK4, or any :class:`adsmc.sim.plants.Plant`; ``strict``: a flagged run is a
        LimitError).

    Returns
    -------
    Result
        One row per recorded sample: ``t, q, v, tau, q_d, v_d, e, d_hat, d_true,
        gamma_hat``, with ``metrics()``, ``flags`` and ``plot()``.

    Raises
    ------
    InputError
        An argument is of the wrong kind, size or range.
    TrajectoryError
        The reference leaves the joint limits.
    SimulationError
        The closed loop diverged or could not be integrated; LimitError (a
        SimulationError): with ``strict``, the run is flagged.
    """
    instance("dynamics", dynamics, Dynamics, "an adsmc Dynamics object")
    scenario = Scenario(dynamics, reference, duration, q0=q0, v0=v0, plant=plant, disturbance=disturbance, dt=dt,
                        mode=mode, sensor=sensor, friction=friction, torque_limit=torque_limit, substeps=substeps,
                        record_every=record_every, rtol=rtol, atol=atol, plant_change=plant_change, strict=strict,
                        file_friction=file_friction)
    return scenario.run(controller)
