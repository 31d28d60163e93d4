"""Honest verdicts: a run that leaves its joint limits or saturates its actuators is
*flagged*, whatever its tracking error says.

A run is flagged, per joint, where (:func:`adsmc.sim.metrics.metrics`):

- ``position_excess`` > :data:`POSITION_TOLERANCE`: q went beyond the joint's position
  limits (a continuous joint has none);
- ``velocity_excess`` > :data:`VELOCITY_TOLERANCE`: |v| went beyond its velocity limit;
- ``saturation`` > :data:`SATURATION_SHARE`: the torque sat at (or beyond) its effort
  limit in more than that share of the recorded control periods -- the scenario's
  actuator limits where it has them, else the model's effort limits, so a run that
  demands more torque than the motor has is flagged even where nothing clips it.

A limit of 0 or infinity in the file is no limit. ``Result.flags`` lists the flags;
strict mode (``strict=True`` on :class:`adsmc.Scenario` and :func:`adsmc.simulate`,
``--strict`` on the command line, ``strict = true`` in a study file) makes a flagged run
a failure, :class:`adsmc.errors.LimitError`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["POSITION_TOLERANCE", "SATURATION_SHARE", "VELOCITY_TOLERANCE", "Flag", "flags_of", "flags_text", "judged_by"]

#: how far beyond a position limit q may go before the run is flagged [rad, m]
POSITION_TOLERANCE = 1e-6
#: how far beyond a velocity limit |v| may go [rad/s, m/s]
VELOCITY_TOLERANCE = 1e-6
#: the share of control periods at the effort limit above which a run is flagged
SATURATION_SHARE = 0.01

#: metric -> (what it says, the tolerance, the unit kind of the value)
_RULES = {
    "position_excess": ("beyond its position limits by", POSITION_TOLERANCE, "position"),
    "velocity_excess": ("beyond its velocity limit by", VELOCITY_TOLERANCE, "velocity"),
    "saturation": ("at its effort limit in", SATURATION_SHARE, None),
}


@dataclass(frozen=True)
class Flag:
    """One flag of a run: the metric (``position_excess``, ``velocity_excess`` or
    ``saturation``), the joint, its value and the tolerance it passed, and the unit of
    both (a share for saturation)."""

    metric: str
    joint: str
    value: float
    tolerance: float
    unit: str

    def __str__(self) -> str:
        said = _RULES[self.metric][0]
        if self.metric == "saturation":
            return f"{self.joint} {said} {100 * self.value:.3g} % of the control periods"
        return f"{self.joint} {said} {self.value:.3g} {self.unit}"

    def as_data(self) -> dict:
        return {"metric": self.metric, "joint": self.joint, "value": self.value, "tolerance": self.tolerance,
                "unit": self.unit}


def flags_of(result, metrics: dict | None = None) -> list:
    """The flags of ``result`` (module doc), from its ``metrics`` (default: computed).

    Returns
    -------
    list of Flag
        By metric, then joint; empty for a run within its limits.
    """
    metrics = result.metrics() if metrics is None else metrics
    found = []
    for metric, (_, tolerance, kind) in _RULES.items():
        units = result.units(kind) if kind else ("share",) * len(result.joint_names)
        for joint, value, unit in zip(result.joint_names, metrics[metric], units):
            if np.isfinite(value) and value > tolerance:
                found.append(Flag(metric, joint, float(value), tolerance, unit))
    return found


def flags_text(flags) -> str:
    """The flags on one line, ``"j4 beyond its position limits by 1.28 rad; ..."``."""
    return "; ".join(str(flag) for flag in flags)


def judged_by(dynamics, actuator_limits=None) -> dict:
    """The limits a run of ``dynamics`` is judged by, one per joint, as a Result holds
    them: ``lower_limit``, ``upper_limit`` [rad, m] of its position (-) neutral (±inf on a
    continuous joint), ``velocity_limit`` [rad/s, m/s] and ``effort_limit`` [N·m, N]: the
    actuators' where the run has them (``actuator_limits``), else the model's."""
    lower, upper = np.full(dynamics.nv, -np.inf), np.full(dynamics.nv, np.inf)
    layout, neutral = dynamics.tangent_layout(), dynamics.neutral()
    for j, (index, continuous) in enumerate(layout if layout is not None else ()):
        if not continuous:
            lower[j] = dynamics.lower_position_limit[index] - neutral[index]
            upper[j] = dynamics.upper_position_limit[index] - neutral[index]
    effort = dynamics.effort_limit if actuator_limits is None else actuator_limits
    return {"lower_limit": lower, "upper_limit": upper, "velocity_limit": np.array(dynamics.velocity_limit, dtype=float),
            "effort_limit": np.array(effort, dtype=float)}
