"""Where the bundled ``urdf/`` and ``robots/`` folders are.

In a checkout (editable install) they sit at the top of the repository, beside the
package; a wheel carries them inside the package as ``adsmc/_data/`` (see
``pyproject.toml``). Both layouts are found without configuration.
"""

from __future__ import annotations

from pathlib import Path

from ..checks import choice

__all__ = ["bundled_dir"]

_PACKAGE = Path(__file__).resolve().parents[1]  # the adsmc package


def bundled_dir(kind: str) -> Path:
    """Absolute path of the bundled folder ``kind`` (``"urdf"`` or ``"robots"``)."""
    choice("kind", kind, ("urdf", "robots"))
    installed = _PACKAGE / "_data" / kind
    if installed.is_dir():
        return installed
    return _PACKAGE.parent / kind
