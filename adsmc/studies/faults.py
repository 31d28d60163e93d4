"""The fault matrix: what real robots do to a controller, one fault at a time, on a
robot's nominal plant tracking q_d = home (+) 0.3 sin(2 pi 0.25 t) rad on every joint
with ADSMC (the paper's gains) for 10 s at 1 kHz, from rest on the reference.

Each fault is a :class:`adsmc.Scenario` (:func:`fault_scenario`). ``python -m
adsmc.studies.faults [ROBOT ...]`` prints the matrix (default: paper_2dof and ur5); the
README's table comes from it, the tests (``tests/test_faults.py``) check each row.
"""

from __future__ import annotations

import sys

import numpy as np

from ..checks import choice
from ..controllers import ADSMC
from ..sim.scenario import Scenario
from ..sim.sensors import Sensor
from .robot_scenario import home_sinusoid

__all__ = ["FAULTS", "GAMMA_MAX", "fault_run", "fault_scenario", "task_torque"]

FAULTS = {
    "nominal": "no fault",
    "saturation": "actuators limited to half the peak torque the task needs",
    "noise": "white sensor noise, sigma = 1e-4 rad and 1e-3 rad/s",
    "quantization": "12-bit encoders (2 pi / 4096 rad)",
    "delay": "one-sample measurement delay",
    "model_error": "every mass and inertia of the controller's model off by +30 % or -30 %",
    "payload_change": "a payload of 10 % of the moving mass picked up at the last frame at half time",
    "ten_minutes": "10 minutes at 1 kHz (every 100th sample recorded)",
}
DURATION = 10.0  # [s]
GAMMA_MAX = 2.0  # [1/s]: the bound on gamma_hat when one is set


def task_torque(robot, duration: float = DURATION) -> np.ndarray:
    """The peak |tau| per joint [N·m] that following the reference exactly needs: inverse
    dynamics along q_d, v_d, a_d."""
    q_d, v_d, a_d = home_sinusoid(robot).sample(np.linspace(0.0, duration, 2001))
    return np.abs([robot.inverse_dynamics(*row) for row in zip(q_d, v_d, a_d)]).max(axis=0)


def fault_scenario(robot, fault: str, seed: int = 0) -> Scenario:
    """The Scenario of ``robot`` under ``fault`` (a key of :data:`FAULTS`): its
    :attr:`~adsmc.Scenario.robot` is the controllers' model (off by ±30 % under
    ``"model_error"``), the plant is ``robot``."""
    choice("fault", fault, tuple(FAULTS))
    model, options, duration = robot, {}, DURATION
    if fault == "saturation":
        options["torque_limit"] = 0.5 * task_torque(robot)
    elif fault == "noise":
        options["sensor"] = Sensor(position_noise=1e-4, velocity_noise=1e-3, seed=seed)
    elif fault == "quantization":
        options["sensor"] = Sensor(bits_per_turn=12)
    elif fault == "delay":
        options["sensor"] = Sensor(delay=1)
    elif fault == "model_error":
        signs = np.random.default_rng(seed).choice([-1.0, 1.0], size=(2, robot.nv))
        model = robot.with_inertials(1 + 0.3 * signs[0], 1 + 0.3 * signs[1])
    elif fault == "payload_change":
        moving = sum(body.mass for body in robot.model.inertias[1:])
        options["plant_change"] = (DURATION / 2, robot.with_payload(0.1 * moving))
    elif fault == "ten_minutes":
        duration, options["record_every"] = 600.0, 100
    return Scenario(model, home_sinusoid(robot), duration, plant=robot, description=FAULTS[fault], **options)


def fault_run(robot, fault: str, gamma_max: float | None = GAMMA_MAX, seed: int = 0):
    """The run of ``robot`` under ``fault`` with ADSMC (the paper's gains) and
    ``gamma_max`` (None: the paper's unbounded law).

    Returns
    -------
    Result
    """
    scenario = fault_scenario(robot, fault, seed)
    return scenario.run(ADSMC(scenario.robot, gamma_max=gamma_max))


def _summary(result) -> tuple[str, str, float]:
    """(worst-joint RMSE after 1 s, worst |e| after 1 s, each with its joint's unit: rad,
    or m for a prismatic joint; final gamma_hat [1/s])."""
    late, units = result.metrics(after=1.0), result.units("position")

    def worst(values):
        j = int(np.argmax(values))
        return f"{values[j]:.3g} {units[j]}"

    return worst(late["rmse"]), worst(late["max_error"]), float(result.gamma_hat[-1])


def main(argv=None) -> int:
    """``python -m adsmc.studies.faults [ROBOT ...]``: the fault table (module doc) of
    each robot (default: the fixture and UR5). Bad robots print one line, status 2."""
    import argparse

    from ..errors import AdsmcError
    from ..robots import load_robot

    parser = argparse.ArgumentParser(prog="python -m adsmc.studies.faults",
                                     description="ADSMC under each fault of a real robot, with and without gamma_max")
    parser.add_argument("robots", nargs="*", default=["paper_2dof", "ur5"], metavar="ROBOT",
                        help="bundled name, URDF, MJCF or robot file (default: paper_2dof ur5)")
    names = parser.parse_args(argv).robots
    try:
        robots = [(name, load_robot(name)) for name in names]
    except AdsmcError as error:
        print(f"{parser.prog}: error: {' '.join(str(error).split())}", file=sys.stderr)
        return 2
    print(f"gamma_max = {GAMMA_MAX:g} 1/s, and (unbounded) the paper's law; errors after 1 s (worst joint), gamma_hat at "
          "the end [1/s]")
    print(f"{'robot':<11} {'fault':<15} {'RMSE':>13} {'max |e|':>13} {'gamma':>7}   {'RMSE':>13} {'max |e|':>13} {'gamma':>9} "
          "(unbounded)")
    try:
        for name, robot in robots:
            for fault in FAULTS:
                bounded, unbounded = (_summary(fault_run(robot, fault, gamma_max=g)) for g in (GAMMA_MAX, None))
                print(f"{name:<11} {fault:<15} {bounded[0]:>13} {bounded[1]:>13} {bounded[2]:>7.3g}   "
                      f"{unbounded[0]:>13} {unbounded[1]:>13} {unbounded[2]:>9.3g}", flush=True)
    except AdsmcError as error:
        print(f"{parser.prog}: error: {' '.join(str(error).split())}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
