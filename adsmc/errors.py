"""Exceptions raised by adsmc.

Every error adsmc raises derives from :class:`AdsmcError` and also from the builtin that
matches it (``ValueError``, ``FileNotFoundError``, ``LookupError``, ``OSError``,
``RuntimeError``, ``ImportError``, ``MemoryError``, ``AssertionError``), so callers may catch
either. Messages say what was expected and what was given.
"""

from __future__ import annotations

__all__ = [
    "AdsmcError",
    "ContractError",
    "GainError",
    "InputError",
    "LimitError",
    "MissingDependencyError",
    "ModelError",
    "NotPositiveDefiniteError",
    "OutputError",
    "ResourceError",
    "RobotFileError",
    "RobotNotFoundError",
    "SimulationError",
    "StudyError",
    "TrajectoryError",
    "UnknownRobotError",
]


class AdsmcError(Exception):
    """Base class of every error raised by adsmc."""


class ContractError(AdsmcError, AssertionError):
    """A user's controller, reference or plant breaks the contract the bundled ones keep
    (:mod:`adsmc.testing`); the message names the property."""


class InputError(AdsmcError, ValueError):
    """A value passed to adsmc has the wrong shape, type or is not finite."""


class GainError(InputError):
    """A controller gain is negative, zero where forbidden, not finite or of the wrong length."""


class TrajectoryError(InputError):
    """A reference is malformed or leaves the robot's joint limits."""


class MissingDependencyError(AdsmcError, ImportError):
    """An optional dependency is needed and not installed; the message says how to install it."""


class ModelError(AdsmcError, ValueError):
    """A robot model (URDF) is unusable: malformed, floating-base, without movable joints."""


class NotPositiveDefiniteError(AdsmcError, ValueError):
    """The mass matrix is not positive definite at the requested configuration."""


class OutputError(AdsmcError, OSError):
    """An output file cannot be written."""


class ResourceError(AdsmcError, MemoryError):
    """Work needs more memory than the machine has available and is refused before it starts."""


class RobotFileError(AdsmcError, ValueError):
    """A robot file (``robots/*.toml``) breaks the schema: unknown key, wrong type, missing field."""


class RobotNotFoundError(AdsmcError, FileNotFoundError):
    """A URDF or robot file that was named by path does not exist."""


class SimulationError(AdsmcError, RuntimeError):
    """The closed loop diverged (non-finite or runaway state) or could not be integrated."""


class LimitError(SimulationError):
    """A run left its joint limits or saturated its actuators (its flags, see
    :mod:`adsmc.sim.verdicts`), and strict mode makes a flag a failure. ``result`` is the
    run, ``flags`` what was flagged."""

    def __init__(self, message: str, result=None, flags=()):
        super().__init__(message)
        self.result, self.flags = result, tuple(flags)


class StudyError(AdsmcError, ValueError):
    """A study definition is malformed, or an output file holds another study."""


class UnknownRobotError(AdsmcError, LookupError):
    """A robot was named that is neither bundled nor a path to a file."""
