"""Validation of arguments shared by the public functions: vectors, positive numbers,
integer counts."""

from __future__ import annotations

import math

import numpy as np

from .errors import InputError

__all__ = ["as_vector", "integer", "positive_number"]


def as_vector(name: str, value, size: int) -> np.ndarray:
    """Return ``value`` as a finite float64 vector of length ``size``.

    Raises :class:`InputError` naming ``name``, the expected shape and what was given.
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        array = None
    if array is None or array.ndim == 0:
        raise InputError(f"{name} must be a vector of {size} numbers, got {type(value).__name__} {value!r}")
    if array.shape != (size,):
        raise InputError(f"{name} must have shape ({size},), got shape {array.shape}")
    # A finite sum proves every entry finite; it is five times cheaper than np.isfinite
    # on short vectors, and the exact test runs only when the sum is not finite.
    if not math.isfinite(sum(array.tolist())) and not np.isfinite(array).all():
        bad = np.flatnonzero(~np.isfinite(array)).tolist()
        raise InputError(f"{name} must be finite, got {array.tolist()} (non-finite at index {bad})")
    return array


def positive_number(name: str, value, unit: str = "") -> float:
    """Return ``value`` as a float if it is a finite number > 0 (not a bool); else
    :class:`InputError` naming ``name`` (and ``unit``, e.g. ``" [kg]"``)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)) or not (math.isfinite(value) and value > 0):
        raise InputError(f"{name} must be a number > 0{unit}, got {value!r}")
    return float(value)


def integer(name: str, value, minimum: int) -> int:
    """Return ``value`` as an int if it is an integer >= ``minimum`` (not a bool); else
    :class:`InputError`."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise InputError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)
