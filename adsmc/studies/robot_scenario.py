"""A robot's default study, its robot file's ``[scenario]`` table, as a Scenario: a
sinusoidal reference about ``home`` on every joint, and a plant that carries what the
controllers' model does not know (payload, friction, torque limits). ``adsmc run`` runs
it with each controller."""

from __future__ import annotations

import math

import numpy as np

from ..checks import shown
from ..controllers import CONTROLLERS
from ..errors import GainError, RobotFileError
from ..sim.disturbances import Friction
from ..sim.metrics import settling_text
from ..sim.scenario import Scenario
from ..sim.trajectories import Sinusoid
from ..sim.trajectory_file import read_trajectory

__all__ = ["AMPLITUDE", "FREQUENCY", "default_amplitude", "friction_unit", "home_sinusoid", "plant_text", "robot_scenario",
           "scenario_table", "whole_periods"]

AMPLITUDE, FREQUENCY = 0.3, 0.25  # [rad], [Hz]: the sinusoid when the robot file gives none
DURATION = 10.0  # [s]


def home_sinusoid(robot, amplitude=None, frequency=FREQUENCY) -> Sinusoid:
    """q_d(t) = home (+) amplitude sin(2 pi frequency t) on every joint (amplitude [rad, m;
    default :func:`default_amplitude`], frequency [Hz], each a number or one per joint)."""
    return Sinusoid(robot.home, default_amplitude(robot) if amplitude is None else amplitude, frequency, robot=robot)


def default_amplitude(robot) -> np.ndarray:
    """The sinusoid's amplitude on each joint when the robot file gives none [rad, m]:
    :data:`AMPLITUDE`, or half the way from home to the nearer position limit where that
    is less (a short prismatic stroke, a home near a limit)."""
    index, continuous = robot.tangent_layout().T
    home = robot.home[index]
    room = np.minimum(home - robot.lower_position_limit[index], robot.upper_position_limit[index] - home)
    room[continuous == 1] = np.inf  # a continuous joint has no limits
    return np.minimum(AMPLITUDE, 0.5 * np.maximum(room, 0.0))


def robot_scenario(robot, duration: float | None = None, dt: float = 1e-3, trajectory=None) -> Scenario:
    """The Scenario of ``robot``'s robot file (its ``[scenario]`` table; defaults where it
    has none): ``duration`` [s] overrides the file's. The reference is the trajectory file
    ``trajectory`` (:func:`adsmc.read_trajectory`), followed for its whole length unless
    ``duration`` says otherwise; else the table's ``trajectory`` (for the table's
    ``duration``, else its own); else the sinusoid about home (``amplitude``,
    ``frequency``).

    Returns
    -------
    Scenario
        Its :attr:`Scenario.description` says what the plant has that the model has not.

    Raises
    ------
    InputError
        The table's values do not fit the robot (a per-joint list of another length, an
        unknown payload frame), or the reference leaves the joint limits (TrajectoryError).
    RobotFileError
        A ``[gains.<controller>]`` table names a controller or gain there is not, or a
        value the controller refuses.
    """
    table = getattr(robot, "scenario", {})
    if trajectory is not None:  # given for this run: its length, not the table's default run
        reference = read_trajectory(trajectory, robot)
        default_duration = whole_periods(reference.duration, dt)
    elif "trajectory" in table:
        reference = read_trajectory(table["trajectory"], robot)
        default_duration = table.get("duration", whole_periods(reference.duration, dt))
    else:
        reference = home_sinusoid(robot, table.get("amplitude"), table.get("frequency", FREQUENCY))
        default_duration = table.get("duration", DURATION)
    plant, notes = robot, []
    if "payload_mass" in table:
        plant = robot.with_payload(table["payload_mass"], table.get("payload_frame"))
        notes.append(f"{table['payload_mass']:g} kg payload at {table.get('payload_frame', 'the last frame')}")
    friction = None
    if "viscous" in table or "coulomb" in table:
        friction = Friction.of(plant, table.get("viscous", 0.0), table.get("coulomb", 0.0))
        notes.append(f"friction viscous {table.get('viscous', 0.0)} {friction_unit(robot, 'damping')}, Coulomb "
                     f"{table.get('coulomb', 0.0)} {friction_unit(robot, 'friction')}")
    torque_limit = table.get("torque_limit")
    if torque_limit is not None:
        notes.append("torque limits " + (f"from the {_kind(robot)}" if torque_limit == "urdf" else str(torque_limit)))
    scenario = Scenario(robot, reference, default_duration if duration is None else duration, plant=plant,
                        friction=friction, torque_limit=torque_limit, dt=dt, description="; ".join(notes) or "nominal plant",
                        file_friction=table.get("file_friction", True))
    return _with_file_gains(scenario, robot)


def whole_periods(duration: float, dt: float) -> float:
    """``duration`` [s] (a trajectory's) rounded up to a whole number of control periods
    ``dt`` [s], at least one: a run's length (the reference holds its end after it)."""
    return max(1, math.ceil(duration / dt - 1e-9)) * dt


def plant_text(scenario: Scenario) -> str:
    """What the plant of ``scenario`` has that the controllers' model does not, in words:
    its description, and what of the robot's file acts on it (:attr:`Scenario.file_terms`)."""
    terms = [f"joint {name} {values} {friction_unit(scenario.robot, name)}" for name, values in scenario.file_terms.items()]
    if not terms:
        return scenario.description
    from_file = f"the {_kind(scenario.robot)}'s " + " and ".join(terms)
    return from_file if scenario.description in ("", "nominal plant") else f"{scenario.description}; {from_file}"


#: the unit of a joint's damping and friction, by the unit of its position
FRICTION_UNITS = {"rad": {"damping": "N·m·s/rad", "friction": "N·m"}, "m": {"damping": "N·s/m", "friction": "N"}}


def friction_unit(robot, term: str) -> str:
    """The unit of ``term`` ("damping" or "friction") on ``robot``'s joints: a revolute
    joint's, a prismatic one's, or both where it has both kinds."""
    kinds = sorted(set(getattr(robot, "joint_units", ("rad",))), reverse=True)  # "rad" first
    if len(kinds) == 1:
        return FRICTION_UNITS[kinds[0]][term]
    return f"{FRICTION_UNITS['rad'][term]} on revolute joints, {FRICTION_UNITS['m'][term]} on prismatic ones"


def _kind(robot) -> str:
    """What ``robot``'s file is: "MJCF" or "URDF"."""
    return "MJCF" if getattr(robot, "mjcf_path", None) is not None else "URDF"


def _with_file_gains(scenario: Scenario, robot) -> Scenario:
    """``scenario`` with the robot file's ``[gains.<controller>]``, each controller built
    once so that a bad name or value is refused now, naming the file."""
    gains = getattr(robot, "gains", {})
    unknown = sorted(set(gains) - set(CONTROLLERS))
    if unknown:
        raise RobotFileError(f"{robot.robot_file}: table 'gains': there is no controller {shown(unknown[0])} "
                             f"(controllers: {', '.join(CONTROLLERS)})")
    try:
        scenario = scenario.with_gains(gains)  # refuses a gain the controller has not
        for name in gains:
            scenario.controller(name)  # refuses a value
    except GainError as error:
        raise RobotFileError(f"{robot.robot_file}: table 'gains': {error}") from None
    return scenario


def scenario_table(rows) -> str:
    """One line per (controller, joint) of ``rows`` (pairs of name and Result): RMSE, max
    error, settling time, RMS torque, torque variation per second, in the joint's units
    (the last column: rad and N·m, or m and N on a prismatic joint)."""
    lines = [f"{'ctrl':<6} {'joint':<22} {'RMSE':>11} {'max |e|':>10} {'settling [s]':>13} {'RMS tau':>9} {'TV tau/s':>9}  units"]
    for name, result in rows:
        m = result.metrics()
        for j, (joint, position, effort) in enumerate(zip(result.joint_names, result.units("position"), result.units("effort"))):
            settle = m["settling_time"][j]
            lines.append(
                f"{name:<6} {joint:<22} {m['rmse'][j]:>11.4g} {m['max_error'][j]:>10.4g} "
                f"{settling_text(settle):>13} {m['rms_torque'][j]:>9.4g} {m['chattering'][j]:>9.4g}  {position}, {effort}"
            )
    return "\n".join(lines)

