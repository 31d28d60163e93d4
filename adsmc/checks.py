"""Validation of array arguments shared by the public functions."""

from __future__ import annotations

import math

import numpy as np

from .errors import InputError

__all__ = ["as_vector"]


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
