"""Output files: written atomically (a reader never sees a half-written file), checked
before the work that fills them, and JSON-ready values."""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path

from .checks import path as check_path
from .errors import OutputError

__all__ = ["check_writable", "json_ready", "write_atomic"]


def json_ready(value):
    """``value`` (nested lists, tuples, dicts, numpy arrays and numbers) with every
    non-finite float as None (JSON has no inf or NaN) and arrays as lists."""
    if hasattr(value, "tolist"):
        value = value.tolist()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, (list, tuple)):
        return [json_ready(x) for x in value]
    if isinstance(value, dict):
        return {key: json_ready(x) for key, x in value.items()}
    return value


def check_writable(path: str | Path) -> None:
    """Refuse, before any work is done, an output path whose folder does not exist or
    cannot be written."""
    path = check_path("output", path, OutputError)
    folder = path.parent
    if not folder.is_dir():
        raise OutputError(f"cannot write {path}: No such file or directory ({folder})")
    if not os.access(folder, os.W_OK):
        raise OutputError(f"cannot write {path}: Permission denied ({folder})")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_atomic(path: str | Path, content: str | bytes) -> Path:
    """Write ``content`` to ``path`` through a temporary file in the same folder and a
    rename, so an interrupted write leaves either the old file or the new one."""
    path = check_path("output", path, OutputError)
    data = content.encode("utf-8") if isinstance(content, str) else content
    try:
        descriptor, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as error:
        raise OutputError(f"cannot write {path}: {error.strerror} ({path.parent})") from None
    try:
        with os.fdopen(descriptor, "wb") as stream:
            stream.write(data)
            stream.flush()
            os.fsync(stream.fileno())
        os.chmod(temporary, 0o666 & ~_umask())  # mkstemp makes 0600; a new file gets the usual mode
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return path
