"""The switching function of the sliding-mode laws: sat (Remark 1, eq. (19)) or sgn."""

from __future__ import annotations

import numpy as np

from ..checks import choice
from ..errors import GainError

__all__ = ["SWITCHING", "switch", "switching_mode"]

SWITCHING = ("sat", "sign")


def switching_mode(value) -> str:
    """``"sat"`` (saturation, Remark 1 / eq. (19)) or ``"sign"`` (the signum function);
    anything else is a :class:`adsmc.GainError`."""
    return choice("switching", value, SWITCHING, GainError)


def switch(x: np.ndarray, mode: str, boundary: np.ndarray) -> np.ndarray:
    """sat(x / boundary) of eq. (19), or sgn(x)."""
    if mode == "sat":
        return np.clip(x / boundary, -1.0, 1.0)
    return np.sign(x)
