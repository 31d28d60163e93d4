"""A robot described as plain data: what ``adsmc robots`` prints and writes as JSON."""

from __future__ import annotations

import numpy as np

from ..dynamics.base import UNITS

__all__ = ["describe", "joint_info"]


def joint_info(robot, index: int) -> dict:
    """Joint ``index`` of ``robot`` (1 = the first) as plain data: name, type, the units
    of its position, velocity and effort (rad, rad/s, N·m; m, m/s, N for a prismatic
    joint), position limits (None for a continuous joint), velocity and effort limits,
    the file's damping and friction, in those units."""
    joint = robot.model.joints[index]
    bounded = joint.nq == joint.nv  # continuous joints (nq = 2, nv = 1) have no angle limits
    return {
        "name": robot.model.names[index],
        "type": joint.shortname().removeprefix("JointModel"),
        "units": UNITS[robot.joint_units[index - 1]],
        "lower": float(robot.lower_position_limit[joint.idx_q]) if bounded else None,
        "upper": float(robot.upper_position_limit[joint.idx_q]) if bounded else None,
        "velocity_limit": float(robot.velocity_limit[joint.idx_v]),
        "effort_limit": float(robot.effort_limit[joint.idx_v]),
        "damping": float(robot.damping[joint.idx_v]),
        "friction": float(robot.friction[joint.idx_v]),
    }


def describe(robot) -> dict:
    """``robot`` as plain data, what ``adsmc robots`` prints and writes as JSON: its
    names and files, nq and nv, home, joints (:func:`joint_info`), moving mass [kg], the
    eigenvalues of M and the gravity torques at home."""
    q = robot.home
    return {
        "name": robot.name,
        "description": robot.description,
        "urdf": None if robot.urdf_path is None else str(robot.urdf_path),
        "mjcf": None if robot.mjcf_path is None else str(robot.mjcf_path),
        "nq": robot.nq,
        "nv": robot.nv,
        "home": q.tolist(),
        "joints": [joint_info(robot, j) for j in range(1, robot.model.njoints)],
        "total_mass": float(sum(inertia.mass for inertia in robot.model.inertias[1:])),
        "mass_matrix_eigenvalues_at_home": np.linalg.eigvalsh(robot.mass_matrix(q)).tolist(),
        "gravity_at_home": robot.gravity(q).tolist(),
    }
