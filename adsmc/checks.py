"""The validation every entry point uses: the API, robot files, study files and the
command line's argument types.

One rule and one message per kind of value:

=============  ==========================================================  ===============================
kind           rule                                                        message (``name`` first)
=============  ==========================================================  ===============================
number         a real number (int or float, numpy's too; not a bool, a     ``must be a number > 0 [s],
               string or a complex), finite, within a :class:`Bound`      got -1``
per joint      such a number, or one per joint                             ``must be a number > 0 or 2 of
                                                                           them (one per joint), got ...``
vector         a 1-D sequence of real numbers of a given length, finite    ``must have shape (2,), ...``
integer        an int (numpy's too; not a bool) within bounds              ``must be an integer >= 1, ...``
flag           exactly True or False                                       ``must be True or False, ...``
choice         one of a few values                                         ``must be one of 'a', 'b', ...``
text           a string                                                    ``must be a string, got ...``
path           a string or ``os.PathLike`` without NUL bytes, ``~`` expanded  ``must be a path, got ...``
folder         such a path naming an existing folder                       ``must be a folder, got ...``
=============  ==========================================================  ===============================

Each check returns the value in its canonical type (float, float64 array, int, Path) and
raises ``error`` (:class:`adsmc.InputError` unless the caller names a subclass, e.g.
:class:`adsmc.GainError`) with the message ``"<name> must be <what>, got <value>"``.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputError

__all__ = [
    "FINITE",
    "NONNEGATIVE",
    "POSITIVE",
    "SHOWN_LENGTH",
    "Bound",
    "as_vector",
    "choice",
    "cut",
    "expected_number",
    "flag",
    "float_text",
    "folder",
    "gain_value",
    "instance",
    "integer",
    "number",
    "numbers",
    "one_line",
    "path",
    "per_joint",
    "real",
    "shown",
    "text",
]


@dataclass(frozen=True)
class Bound:
    """The interval a number must lie in: ``low`` to ``high``, each end open or closed."""

    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False

    def contains(self, x: float) -> bool:
        above = x > self.low if self.low_open else x >= self.low
        below = x < self.high if self.high_open else x <= self.high
        return math.isfinite(x) and above and below

    def __str__(self) -> str:
        if self.high == math.inf:
            if self.low == -math.inf:
                return ""
            return f"{'>' if self.low_open else '>='} {self.low:g}"
        left, right = "(" if self.low_open else "[", ")" if self.high_open else "]"
        return f"in {left}{self.low:g}, {self.high:g}{right}"


_FLOAT64 = np.dtype(np.float64)
POSITIVE = Bound(0.0, low_open=True)
NONNEGATIVE = Bound(0.0)
FINITE = Bound()


def expected_number(bound: Bound = FINITE, unit: str = "") -> str:
    """What :func:`number` asks for, in words: ``"a number > 0 [s]"``, ``"a finite number"``."""
    words = f"a number {bound}" if str(bound) else "a finite number"
    return words + (f" [{unit}]" if unit else "")


def one_line(text: str) -> str:
    """``text`` fit for one line of a terminal: line breaks, tabs, escape sequences and
    every other character that is not printable written as Python escapes (``\\n``,
    ``\\x1b``)."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


#: the longest echo of a value in a message, in characters (then cut, its length said)
SHOWN_LENGTH = 200


def cut(text: str, length: int = SHOWN_LENGTH, tail: int = 0) -> str:
    """``text`` as given if it has at most ``length`` characters, else its first
    ``length`` (and its last ``tail``) and how long it was: for names from the user's
    files inside a message, and for a whole message (whose end says why)."""
    if len(text) <= length + tail:
        return text
    return f"{text[:length]}... ({len(text)} characters) ...{text[len(text) - tail:]}" if tail else (
        f"{text[:length]}... ({len(text)} characters)")


def shown(value) -> str:
    """``value`` as a message shows it: numpy scalars and arrays as plain numbers and
    lists, long sequences cut after 12 entries, and the whole at most
    :data:`SHOWN_LENGTH` characters, spelled as given (a longer one is cut, and says how
    long it was)."""
    if isinstance(value, np.generic):
        value = value.item()
    elif isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)) and len(value) > 12:
        text = "[" + ", ".join(shown(x) for x in value[:12]) + f", ... ({len(value)} values)]"
    elif isinstance(value, (str, bytes)):
        text = repr(value[: SHOWN_LENGTH + 1])
    else:
        text = repr(value)
    if len(text) > SHOWN_LENGTH:
        size = f"{len(value)} characters" if isinstance(value, (str, bytes)) else f"{len(text)} characters written out"
        text = f"{text[:SHOWN_LENGTH]}... ({size})"
    return text


def float_text(text: str) -> float:
    """The number ``text`` spells, as Python's float reads it, refused where the double
    is not the number written: a value too small for a double (``1e-400`` would be 0.0)
    or too large (``1e400`` would be inf; ``inf`` itself is read as inf).

    Raises
    ------
    ValueError
        Not a number, or one beyond what a double holds (the message says which).
    """
    value = float(text)
    digits = text.strip().lstrip("+-").lower()
    written_zero = not any(c in "123456789" for c in digits.split("e")[0])
    if value == 0.0 and not written_zero:
        raise ValueError(f"{cut(text)} is below the smallest number a double holds (it would be read as 0.0)")
    if math.isinf(value) and digits not in ("inf", "infinity"):
        raise ValueError(f"{cut(text)} is beyond the largest number a double holds (it would be read as inf)")
    return value


def gain_value(name: str, value, error=InputError):
    """``value`` if it has the form of a gain: a finite number, a non-empty list of them
    (one per joint) or the word ``"urdf"`` (a torque limit from the robot's file); the
    controller checks the rest.

    Returns
    -------
    float, list of float or "urdf"
        ``value`` in plain Python types (numpy's numbers and arrays made floats and lists).

    Raises
    ------
    InputError (or ``error``)
        Anything else: a bool, another word, a table, a list of anything but numbers.
    """
    def finite(x):
        x = real(x)
        return x is not None and math.isfinite(x)

    if isinstance(value, np.ndarray) and value.ndim == 1:
        value = list(value)
    listed = isinstance(value, (list, tuple)) and len(value) > 0 and all(finite(x) for x in value)
    if isinstance(value, str) and value == "urdf":
        return value
    if not (finite(value) or listed):
        raise error(f"{name} must be a finite number or a list of them (one per joint), got {shown(value)}")
    return [real(x) for x in value] if listed else real(value)


def real(value) -> float | None:
    """``value`` as a float if it is a real number (int or float, numpy's included, or a 0-d
    array of one; not a bool, a string or a complex), else None. Non-finite floats are
    returned as they are."""
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value.item()
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        return None
    try:
        return float(value)
    except OverflowError:  # an int beyond the float range
        return None


def _reals(value) -> np.ndarray | None:
    """``value`` as a float64 array if it is an array or a list/tuple of real numbers
    (any shape), else None."""
    if isinstance(value, np.ndarray):
        return value.astype(np.float64) if value.dtype.kind in "iuf" else None
    if isinstance(value, (list, tuple)):
        if any(isinstance(x, (bool, np.bool_, str, bytes, complex)) for x in value):
            return None
        try:
            array = np.asarray(value)
        except (TypeError, ValueError):  # ragged nested lists
            return None
        return array.astype(np.float64) if array.dtype.kind in "iuf" else None
    return None


def number(name: str, value, bound: Bound = POSITIVE, unit: str = "", error=InputError) -> float:
    """``value`` as a float if it is a real number within ``bound`` (module doc)."""
    x = real(value)
    if x is None or not bound.contains(x):
        raise error(f"{name} must be {expected_number(bound, unit)}, got {shown(value)}")
    return x


def per_joint(name: str, value, size: int | None, bound: Bound = POSITIVE, unit: str = "", error=InputError) -> np.ndarray:
    """``value`` -- one number, or ``size`` numbers, each within ``bound`` -- as a float64
    vector of length ``size`` (a number is broadcast to every joint). ``size`` None: the
    robot is not known yet (a robot file); a number, or a list of them of any length."""
    x = real(value)
    values = np.full(size or 1, x) if x is not None else _reals(value)
    fits = values is not None and values.ndim == 1 and values.size >= 1 and (size is None or values.size == size)
    if not fits or not all(bound.contains(v) for v in values.tolist()):
        count = "a list" if size is None else str(size)
        raise error(f"{name} must be {expected_number(bound, unit)} or {count} of them (one per joint), got {shown(value)}")
    return values


def numbers(name: str, value, length: int | None = None, bound: Bound = FINITE, unit: str = "", error=InputError) -> list:
    """``value`` as a list of floats if it is a list/tuple/array of real numbers within
    ``bound`` (of ``length`` entries when given)."""
    values = _reals(value)
    if values is None or values.ndim != 1 or (length is not None and values.size != length) or not all(
            bound.contains(v) for v in values.tolist()):
        count = "" if length is None else f"{length} "
        each = expected_number(bound, unit).replace("a number", "numbers", 1).replace("a finite number", "finite numbers")
        raise error(f"{name} must be a list of {count}{each}, got {shown(value)}")
    return values.tolist()


def as_vector(name: str, value, size: int) -> np.ndarray:
    """``value`` as a finite float64 vector of length ``size``; a float64 array passes
    through as it is (the fast path of the hot loops)."""
    if type(value) is np.ndarray and value.dtype is _FLOAT64:
        array = value
    else:
        array = _reals(value)
        if array is None or array.ndim == 0:
            raise InputError(f"{name} must be a vector of {size} numbers, got {type(value).__name__} {shown(value)}")
    if array.shape != (size,):
        raise InputError(f"{name} must have shape ({size},), got shape {array.shape}")
    # A finite sum proves every entry finite; it is five times cheaper than np.isfinite
    # on short vectors, and the exact test runs only when the sum is not finite.
    if not math.isfinite(sum(array.tolist())) and not np.isfinite(array).all():
        bad = np.flatnonzero(~np.isfinite(array)).tolist()
        raise InputError(f"{name} must be finite, got {shown(array)} (non-finite at index {bad})")
    return array


def integer(name: str, value, minimum: int = 0, maximum: int | None = None, error=InputError) -> int:
    """``value`` as an int if it is an integer (not a bool) in [``minimum``, ``maximum``]."""
    ok = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if not ok or value < minimum or (maximum is not None and value > maximum):
        where = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"
        raise error(f"{name} must be an integer {where}, got {shown(value)}")
    return int(value)


def flag(name: str, value, error=InputError) -> bool:
    """``value`` if it is exactly True or False (numpy's bool too)."""
    if not isinstance(value, (bool, np.bool_)):
        raise error(f"{name} must be True or False, got {shown(value)}")
    return bool(value)


def choice(name: str, value, options, error=InputError):
    """``value`` if it is one of ``options`` (strings)."""
    if not isinstance(value, str) or value not in options:
        raise error(f"{name} must be one of {', '.join(map(repr, options))}, got {shown(value)}")
    return value


def text(name: str, value, error=InputError) -> str:
    """``value`` if it is a string."""
    if not isinstance(value, str):
        raise error(f"{name} must be a string, got {shown(value)}")
    return value


def path(name: str, value, error=InputError) -> Path:
    """``value`` (a string or ``os.PathLike``, not empty, no NUL byte) as a Path, ``~``
    expanded."""
    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if not isinstance(value, str) or not value or "\0" in value:
        raise error(f"{name} must be a path (a non-empty string without NUL bytes), got {shown(value)}")
    try:
        return Path(value).expanduser()
    except RuntimeError:  # ~user of a user this machine does not know
        raise error(f"{name} must be a path whose ~user is a known user, got {shown(value)}") from None


def folder(name: str, value, error=InputError, base: Path | None = None) -> Path:
    """``value`` (a path, relative to ``base`` where given) as the absolute path of an
    existing folder, symlinks resolved."""
    given = path(name, value, error)
    found = Path(os.path.realpath(given if base is None else base / given))
    try:
        kind = "" if found.is_dir() else "a file" if found.exists() else "not found"
    except OSError as failure:  # a name too long, a permission
        kind = f"cannot be read: {failure.strerror}"
    if kind:
        raise error(f"{name} must be a folder, got {shown(str(value))} ({kind})")
    return found


def instance(name: str, value, kind: type, what: str, error=InputError):
    """``value`` if it is an instance of ``kind``; ``what`` names it for the message
    (e.g. ``"an adsmc Dynamics object"``)."""
    if not isinstance(value, kind):
        raise error(f"{name} must be {what}, got {type(value).__name__}")
    return value
