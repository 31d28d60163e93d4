"""Optional dependencies: a module that an extra of adsmc installs, imported where it is
needed, or a :class:`adsmc.MissingDependencyError` that names the install command."""

from __future__ import annotations

import importlib

from .errors import MissingDependencyError

__all__ = ["require"]


def require(module: str, extra: str, needed_by: str, name: str | None = None):
    """The module ``module``, which the extra ``extra`` installs.

    Raises
    ------
    MissingDependencyError
        It is not installed: "<needed_by> needs <name>: pip install 'adsmc[<extra>]'"
        (``name`` defaults to the module's).
    """
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingDependencyError(f"{needed_by} needs {name or module}: pip install 'adsmc[{extra}]'") from None
