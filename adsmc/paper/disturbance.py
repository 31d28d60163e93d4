"""The paper's matched and mismatched disturbances (section 4)."""

from __future__ import annotations

import math

import numpy as np

from ..checks import NONNEGATIVE, instance, number, shown
from ..dynamics.base import Dynamics
from ..errors import InputError
from ..sim.disturbances import Disturbance

__all__ = ["D1_AMPLITUDE", "D2_AMPLITUDE", "FREQUENCY", "paper_disturbance"]

D1_AMPLITUDE = (0.1, 0.05)  # [rad/s]: d1 = D1_AMPLITUDE cos(wt)
D2_AMPLITUDE = 0.01  # [N·m]: d2 = (D2_AMPLITUDE sin(wt) / m11, D2_AMPLITUDE cos(wt) / m22)
FREQUENCY = 0.5  # w [rad/s]


def paper_disturbance(plant, d1_scale: float = 1.0, d2_scale: float = 1.0, frequency: float = FREQUENCY) -> Disturbance:
    """The paper's disturbances for a 2-DOF ``plant``.

    d1 = (0.1 cos wt, 0.05 cos wt) [rad/s] (mismatched) and
    d2 = (0.01 sin(wt) / m11(q), 0.01 cos(wt) / m22(q)) [rad/s^2] (matched), with M of
    ``plant`` and w = 0.5 rad/s.

    Parameters
    ----------
    plant : Dynamics
        A 2-DOF robot; its mass matrix scales d2.
    d1_scale, d2_scale : number
        Factors on d1 and d2, >= 0 (the parameters of a robustness study).
    frequency : number
        w [rad/s], >= 0.

    Returns
    -------
    Disturbance

    Raises
    ------
    InputError
        A factor or the frequency is negative or not a number, or the plant is not 2-DOF.
    """
    instance("paper_disturbance plant", plant, Dynamics, "an adsmc Dynamics object (a 2-DOF robot)")
    d1_scale = number("paper_disturbance d1_scale", d1_scale, NONNEGATIVE)
    d2_scale = number("paper_disturbance d2_scale", d2_scale, NONNEGATIVE)
    w = number("paper_disturbance frequency", frequency, NONNEGATIVE, "rad/s")
    if plant.nv != 2:
        raise InputError(f"the paper's disturbances are for a 2-DOF robot; {shown(plant.name)} has nv = {plant.nv}")
    a1, a2 = np.array(D1_AMPLITUDE) * d1_scale, D2_AMPLITUDE * d2_scale

    def d1(t, q, v):
        return a1 * math.cos(w * t)

    def d2(t, q, v):
        M = plant.mass_matrix(q)
        return np.array([a2 * math.sin(w * t) / M[0, 0], a2 * math.cos(w * t) / M[1, 1]])

    return Disturbance(d1, d2)
