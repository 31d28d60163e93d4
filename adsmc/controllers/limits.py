"""Torque limits shared by the controllers and the simulated actuators: ``None``, ``"urdf"``
or per-joint values, and the saturation itself."""

from __future__ import annotations

import numpy as np

from ..checks import per_joint, shown
from ..errors import GainError

__all__ = ["saturate", "torque_limits"]


def torque_limits(dynamics, torque_limit) -> np.ndarray | None:
    """Per-joint torque bounds [N·m], or ``None`` for no saturation.

    ``"urdf"`` takes the model's effort limits; a joint whose URDF gives none (0 or inf)
    is a :class:`adsmc.GainError` that names it, as is any other bad value.
    """
    if torque_limit is None:
        return None
    if isinstance(torque_limit, str):
        if torque_limit != "urdf":
            raise GainError(f"torque_limit must be None, 'urdf' or {dynamics.nv} numbers > 0 [N m], got {shown(torque_limit)}")
        limits = np.asarray(dynamics.effort_limit, dtype=float)
        missing = [name for name, x in zip(dynamics.joint_names, limits) if not (0 < x < np.inf)]
        if missing:
            raise GainError(f"torque_limit='urdf' needs an effort limit > 0 on every joint; none for {', '.join(missing)}")
        return limits.copy()
    return per_joint("torque_limit", torque_limit, dynamics.nv, unit="N m", error=GainError)


def saturate(tau: np.ndarray, limit: np.ndarray | None) -> np.ndarray:
    """``tau`` [N·m] clipped to [-limit, limit] (a new array), unchanged where ``limit`` is
    None. Two ufuncs: a third of ``np.clip``'s cost on a short vector, the same values."""
    return tau if limit is None else np.minimum(np.maximum(tau, -limit), limit)
