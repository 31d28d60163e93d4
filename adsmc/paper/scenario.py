"""The paper's simulation study (section 4) as a :class:`adsmc.Scenario`, built here and
nowhere else, and the choices we made where the paper is silent.

q(0) = (0.05, 0.1) rad, v(0) = 0; the paper's d1 and d2; the sensor returns v = x2; ADSMC
with the paper's gains and sat; classic SMC (30) with sgn and f_mid = 0, f_half the bound
of |d2| along the reference (docs/paper-notes.md, "What the paper leaves open").
"""

from __future__ import annotations

import math

import numpy as np

from ..sim.scenario import Scenario
from ..sim.sensors import Sensor
from ..sim.trajectories import Sinusoid
from .disturbance import paper_disturbance
from .model import PaperTwoDof

__all__ = ["CHOICES", "DURATION", "choices", "MODELS", "Q0", "V0", "paper_model", "paper_reference", "paper_scenario", "smc_f_half"]

Q0, V0 = (0.05, 0.1), (0.0, 0.0)  # [rad], [rad/s]
DURATION = 10.0  # [s]
#: the two models of the paper's robot: eq. (28) with Table 1, and the URDF fixture
MODELS = ("PaperTwoDof", "paper_2dof")

def choices(duration: float = DURATION, stepped_by: str = "RK4") -> tuple:
    """What we chose where the paper is silent, for a study of ``duration`` [s] whose plant
    is stepped by ``stepped_by`` (in words)."""
    return (CHOICES[0], f"run length {duration:g} s, controller at 1 kHz with zero-order hold, plant stepped by "
                        f"{stepped_by} (the paper names no solver)", *CHOICES[1:])


#: the choices that do not depend on how the study is run (:func:`choices` adds its run length and plant)
CHOICES = (
    "desired trajectory q_d(t) = (sin t, sin t) rad (Figure 2 is not in the text)",
    "classic SMC: f_mid = 0, f_half = max |d2_i| along the reference (f_p, f_m not given)",
    "settling time: first time after which |e| stays within 4 % of the reference's amplitude, half the range of q_d (definition not given)",
    "E_MSE (rad) compared with our RMSE; the MSE [rad^2] is given beside it",
    "d2 = (0.01 sin 0.5t / m11(q), 0.01 cos 0.5t / m22(q)) with M of the model being simulated",
)


def paper_model(name: str):
    """``"PaperTwoDof"`` (eq. (28), Table 1) or ``"paper_2dof"`` (the URDF fixture)."""
    if name == "PaperTwoDof":
        return PaperTwoDof()
    from ..robots import load_robot

    return load_robot(name)


def paper_reference() -> Sinusoid:
    """q_d(t) = (sin t, sin t) [rad]: our choice (Figure 2 is not in the text)."""
    return Sinusoid(np.zeros(2), 1.0, 1 / (2 * math.pi))


def smc_f_half(model, reference, duration: float) -> np.ndarray:
    """The bound of |d2_i| along the reference [rad/s^2]: classic SMC's f_half
    (docs/paper-notes.md, "f_p and f_m")."""
    d2 = paper_disturbance(model).d2
    times = np.linspace(0.0, duration, 2001)
    q_d = reference.sample(times)[0]
    return np.abs([d2(t, q, None) for t, q in zip(times, q_d)]).max(axis=0)


def paper_scenario(model, duration: float = DURATION, plant=None, dt: float = 1e-3) -> Scenario:
    """The paper's study on ``model`` (the controllers' model of the arm; the plant too
    unless ``plant`` is given, whose mass matrix then scales d2).

    Returns
    -------
    Scenario
        q_d = (sin t, sin t), q(0) = (0.05, 0.1), v(0) = 0, the paper's d1 and d2, sensor
        v = x2, and classic SMC's f_half in :attr:`Scenario.gains`.

    Raises
    ------
    InputError
        ``model`` is not a 2-DOF Dynamics, or a bad ``duration`` or ``dt``.
    """
    reference = paper_reference()
    return Scenario(
        model, reference, duration, q0=Q0, v0=V0, plant=plant, dt=dt,
        disturbance=paper_disturbance(model if plant is None else plant),
        sensor=Sensor(velocity="state"),
        gains={"smc": {"f_half": smc_f_half(model, reference, duration)}},
        description="the paper's d1 (mismatched) and d2 (matched)",
    )
