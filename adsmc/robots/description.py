"""A robot described as plain data: what ``adsmc robots`` prints and writes as JSON."""

from __future__ import annotations

import numpy as np

from ..dynamics.base import UNITS
from ..dynamics.robot import RobotDynamics

__all__ = ["describe", "description_text", "joint_info"]


def joint_info(robot, index: int) -> dict:
    """Joint ``index`` of ``robot`` (1 = the first) as plain data: name, type, the units
    of its position, velocity and effort (rad, rad/s, N·m; m, m/s, N for a prismatic
    joint), position limits (None for a continuous joint, or where there is none),
    velocity and effort limits, the file's damping and friction, in those units. A
    model in closed form (eq. (28)) has one coordinate per joint and no joint types."""
    if isinstance(robot, RobotDynamics):
        joint = robot.model.joints[robot.joint_ids[index - 1]]
        kind, q, v, bounded = joint.shortname().removeprefix("JointModel"), joint.idx_q, joint.idx_v, joint.nq == joint.nv
    else:
        kind, q, v, bounded = "eq. (28)", index - 1, index - 1, True

    def limit(values):
        return float(values[q]) if bounded and np.isfinite(values[q]) else None

    return {
        "name": robot.joint_names[index - 1],
        "type": kind,
        "units": UNITS[robot.joint_units[index - 1]],
        "lower": limit(robot.lower_position_limit),
        "upper": limit(robot.upper_position_limit),
        "velocity_limit": float(robot.velocity_limit[v]),
        "effort_limit": float(robot.effort_limit[v]),
        "damping": float(robot.damping[v]),
        "friction": float(robot.friction[v]),
    }


def describe(robot) -> dict:
    """``robot`` (any Dynamics) as plain data, what ``adsmc robots`` prints and writes as
    JSON: its names and files, nq and nv, home (neutral for a model without one), the
    joints of its file it holds locked ({name: position}), its mimic joints ({follower:
    {leader, multiplier, offset}}), joints (:func:`joint_info`), moving mass [kg] (None for a model in closed form), the
    eigenvalues of M and the gravity torques at home."""
    q = getattr(robot, "home", robot.neutral())
    model = getattr(robot, "model", None)
    return {
        "name": robot.name,
        "description": robot.description,
        "urdf": None if getattr(robot, "urdf_path", None) is None else str(robot.urdf_path),
        "mjcf": None if getattr(robot, "mjcf_path", None) is None else str(robot.mjcf_path),
        "nq": robot.nq,
        "nv": robot.nv,
        "home": q.tolist(),
        "locked_joints": dict(getattr(robot, "locked_joints", {})),
        "mimics": {name: {"leader": leader, "multiplier": multiplier, "offset": offset}
                   for name, (leader, multiplier, offset) in getattr(robot, "mimics", {}).items()},
        "joints": [joint_info(robot, j) for j in range(1, robot.nv + 1)],
        "total_mass": None if model is None else float(sum(inertia.mass for inertia in model.inertias[1:])),
        "mass_matrix_eigenvalues_at_home": np.linalg.eigvalsh(robot.mass_matrix(q)).tolist(),
        "gravity_at_home": robot.gravity(q).tolist(),
    }


def description_text(info: dict, shown=str) -> str:
    """:func:`describe`'s ``info`` as ``adsmc robots`` prints it; ``shown`` makes text
    from the files (names, the description) fit for a terminal."""
    units = [", ".join(joint["units"][k] for k in ("position", "velocity", "effort")) for joint in info["joints"]]
    lines = [f"{info['name']}: {shown(info['description'])}",
             f"  mjcf: {info['mjcf']}" if info["mjcf"] else f"  urdf: {info['urdf']}" if info["urdf"] else "  eq. (28) in closed form",
             f"  nq = {info['nq']}, nv = {info['nv']}" + (f", moving mass {info['total_mass']:.4g} kg" if info["total_mass"] else ""),
             f"  {'joint':<22} {'type':<10} {'lower':>8} {'upper':>8} {'v max':>7} {'effort':>7}  units"]
    for joint, unit in zip(info["joints"], units):
        limits = " ".join(f"{x:>8.3f}" if x is not None else f"{'-':>8}" for x in (joint["lower"], joint["upper"]))
        lines.append(f"  {shown(joint['name']):<22} {joint['type']:<10} {limits} {joint['velocity_limit']:>7.3g} "
                     f"{joint['effort_limit']:>7.3g}  {unit}")
    for name, mimic in info["mimics"].items():
        lines.append(f"  mimic: {shown(name)} = {mimic['multiplier']:.4g} × {shown(mimic['leader'])} + {mimic['offset']:.4g}")
    if info["locked_joints"]:
        lines.append("  locked: " + ", ".join(f"{shown(name)} at {x:.4g}" for name, x in info["locked_joints"].items()))
    home = ", ".join(f"{x:.3g}" for x in info["home"])
    eig = ", ".join(f"{x:.3g}" for x in info["mass_matrix_eigenvalues_at_home"])
    gravity = ", ".join(f"{x:.3g} {joint['units']['effort']}" for x, joint in zip(info["gravity_at_home"], info["joints"]))
    lines.append(f"  at home q = [{home}]: eig M = [{eig}], G = [{gravity}]")
    return "\n".join(lines)
