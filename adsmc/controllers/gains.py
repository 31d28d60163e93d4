"""Validated controller gains: scalars broadcast to per-joint vectors, bad values refused
with a message that names the gain, what was expected and what was given."""

from __future__ import annotations

import numpy as np

from ..errors import InputError

__all__ = ["GainError", "per_joint", "scalar", "switch", "switching_mode"]


class GainError(InputError):
    """A controller gain is negative, zero where forbidden, not finite or of the wrong length."""


_SIGNS = {"positive": ("> 0", np.less_equal), "nonnegative": (">= 0", np.less), "any": ("", None)}


def _check_sign(name: str, values: np.ndarray, sign: str, shown) -> None:
    if not np.isfinite(values).all():
        raise GainError(f"{name} must be finite, got {shown}")
    expected, is_bad = _SIGNS[sign]
    if is_bad is not None and is_bad(values, 0).any():
        raise GainError(f"{name} must be {expected}" + (f" for every joint, got {shown}" if values.ndim else f", got {shown}"))


def per_joint(name: str, value, size: int, sign: str = "positive") -> np.ndarray:
    """``value`` (a number, or ``size`` numbers) as a float vector of length ``size``;
    ``sign``: ``"positive"`` (> 0), ``"nonnegative"`` (>= 0) or ``"any"`` (finite)."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise GainError(f"{name} must be a number or {size} numbers (one per joint), got {value!r}") from None
    if array.ndim > 1 or (array.ndim == 1 and array.size != size):
        raise GainError(
            f"{name} must be a number or {size} numbers (one per joint), got {array.size} values"
            if array.ndim == 1 else f"{name} must be a number or {size} numbers (one per joint), got shape {array.shape}"
        )
    _check_sign(name, array, sign, array.tolist() if array.ndim else float(array))
    return np.broadcast_to(array, (size,)).copy()


def scalar(name: str, value, sign: str = "positive", why: str = "") -> float:
    """``value`` as one finite number of the given ``sign`` (see :func:`per_joint`)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
        size = np.size(value) if isinstance(value, (list, tuple, np.ndarray)) else None
        got = f"{size} values" if size is not None else repr(value)
        raise GainError(f"{name} must be a number{why}, got {got}")
    number = float(value)
    _check_sign(name, np.array(number), sign, number)
    return number


SWITCHING = ("sat", "sign")


def switching_mode(value) -> str:
    """``"sat"`` (saturation, Remark 1 / eq. (19)) or ``"sign"`` (the signum function)."""
    if value not in SWITCHING:
        raise GainError(f"switching must be 'sat' or 'sign', got {value!r}")
    return value


def switch(x: np.ndarray, mode: str, boundary: np.ndarray) -> np.ndarray:
    """sat(x / boundary) of eq. (19), or sgn(x)."""
    if mode == "sat":
        return np.clip(x / boundary, -1.0, 1.0)
    return np.sign(x)
