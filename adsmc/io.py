"""Files: inputs read only when they are regular files, outputs checked before the work
that fills them, written atomically (a reader never sees a half-written file), never onto
one another or onto an input, and JSON-ready values.

An input is read if it is a regular file (a symlink to one included); a FIFO or device,
which could block or never end, is refused, and so is a path the system cannot follow
(a symlink loop, a name too long), each with a message naming the path.

An output path names a regular file or nothing yet. A symlink is followed: the file
written is its target, and the link stays. A directory, FIFO, device or socket at the
path is refused before any work. Rewriting a file keeps its permission bits. Each write
goes through a temporary ``.<name>.<random>.<pid>.tmp`` beside the target and a rename;
one left behind by a killed process (its pid no longer runs) is removed by the next write
to the same file.
"""

from __future__ import annotations

import contextlib
import errno
import math
import os
import re
import stat
import sys
import tempfile
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

from .checks import float_text
from .checks import path as check_path
from .errors import OutputError

__all__ = ["check_file_name", "check_outputs", "check_writable", "exclusive", "json_ready", "lock_path", "output_folder",
           "read_input", "read_toml", "remove_outputs", "write_atomic"]

_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))
_TEMPORARY_PREFIX_LENGTH = 100  # of the target's name in a temporary's: names stay within NAME_MAX


def json_ready(value):
    """``value`` (nested lists, tuples, dicts, numpy arrays and numbers) with arrays as
    lists and every non-finite float as the text the CSV tables hold for it: ``"inf"``
    (e.g. a settling time never reached), ``"-inf"`` or ``"nan"`` (a value that does not
    apply), since JSON has no such numbers; ``float()`` reads each back."""
    if hasattr(value, "tolist"):
        value = value.tolist()
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return [json_ready(x) for x in value]
    if isinstance(value, dict):
        return {key: json_ready(x) for key, x in value.items()}
    return value


def _refused(path, reason: str) -> OutputError:
    return OutputError(f"cannot write {path}: {reason}")


def _target(path: Path) -> tuple[Path, os.stat_result | None]:
    """The file ``path`` names once symlinks are followed, and its status (None if it
    does not exist yet). Its folder is resolved as the system resolves it: ``nope/../x``
    is no path when ``nope`` does not exist (a resolution by text would take it for x)."""
    try:
        return Path(os.path.realpath(path, strict=True)), os.stat(path)
    except FileNotFoundError:  # nothing there yet, a symlink to nothing yet, or no folder
        pass
    except OSError as error:
        reason = "a symlink loop" if error.errno == errno.ELOOP else error.strerror
        raise _refused(path, reason) from None
    try:
        target = Path(os.path.realpath(path.parent, strict=True)) / path.name
        if os.path.islink(target):  # a symlink to a file not made yet: its target, in a folder that exists
            target = Path(os.path.realpath(target.parent, strict=True)) / os.readlink(target)
            target = Path(os.path.realpath(target.parent, strict=True)) / target.name
    except FileNotFoundError:
        raise _refused(path, f"No such file or directory ({path.parent})") from None
    except OSError as error:
        reason = "a symlink loop" if error.errno == errno.ELOOP else error.strerror
        raise _refused(path, reason) from None
    return target, None


def _kind(status: os.stat_result) -> str:
    return next((kind for test, kind in _KINDS if test(status.st_mode)), "not a regular file")


def read_input(path: Path, what: str, error, missing=None) -> bytes:
    """The bytes of the input file ``path`` (module doc); ``what`` names it in messages.

    Raises
    ------
    missing
        (default ``error``) Nothing is at the path: "<what> not found: <path>".
    error
        Something else is, or it cannot be read; the message says why.
    """
    try:
        status = os.stat(path)
    except (FileNotFoundError, NotADirectoryError):
        raise (missing or error)(f"{what} not found: {path}") from None
    except OSError as failure:
        reason = "a symlink loop" if failure.errno == errno.ELOOP else failure.strerror
        raise error(f"{what} {path} cannot be read: {reason}") from None
    if not stat.S_ISREG(status.st_mode):
        raise error(f"{what} {path} is {_kind(status)}, not a regular file")
    try:
        return Path(path).read_bytes()
    except OSError as failure:
        raise error(f"{what} {path} cannot be read: {failure.strerror}") from None


def read_toml(path: Path, data: bytes, error) -> dict:
    """The TOML document ``data`` read from ``path``, data only.

    Raises
    ------
    error
        It is not UTF-8, not TOML, nested too deeply for the reader, or it writes a
        number no double holds (the message names the file and the line).
    """
    read = []  # the float literals read so far: the last is the one refused
    try:  # a float as the double that is the number written (float_text: 1e-400 is no 0.0)
        return tomllib.loads(data.decode("utf-8"), parse_float=lambda x: read.append(x) or float_text(x.replace("_", "")))
    except UnicodeDecodeError as failure:
        line = 1 + data[: failure.start].count(b"\n")
        raise error(f"{path}: not valid TOML: line {line} is not UTF-8 text") from None
    except tomllib.TOMLDecodeError as failure:
        raise error(f"{path}: not valid TOML: {failure}") from None
    except ValueError as failure:  # float_text's, of the last literal read: found after those before it
        text, end = data.decode("utf-8"), 0
        for literal in read:
            end = text.find(literal, end) + len(literal)
        raise error(f"{path}: line {1 + text.count(chr(10), 0, end)}: {failure}") from None
    except RecursionError:
        raise error(f"{path}: not valid TOML here: arrays or tables nested too deeply to read") from None


def check_file_name(path: str | Path) -> Path:
    """``path`` as a Path if it names a file, not a folder: it has a file name and does
    not end in ``/`` (which ``Path`` would drop).

    Raises
    ------
    OutputError
        It is not a path, or it names a folder.
    """
    raw = os.fspath(path) if isinstance(path, (str, os.PathLike)) else path
    path = check_path("output", path, OutputError)
    if not path.name or (isinstance(raw, str) and raw.endswith(("/", os.sep))):
        raise _refused(raw, "it names a folder (it ends in / or has no file name); give a file name")
    return path


def check_writable(path: str | Path) -> Path:
    """The file an output ``path`` will write (symlinks followed), refused before any
    work when it cannot be written: its folder is missing or read-only, or something
    other than a regular file is there (module doc).

    Returns
    -------
    Path
        The target file.

    Raises
    ------
    OutputError
        The path cannot be written; the message says why.
    """
    path = check_file_name(path)
    target, status = _target(path)
    if status is not None and not stat.S_ISREG(status.st_mode):
        raise _refused(path, f"it is {_kind(status)}, not a regular file")
    folder = target.parent
    if not folder.is_dir():
        raise _refused(path, f"No such file or directory ({folder})")
    if not os.access(folder, os.W_OK) or (status is not None and not os.access(target, os.W_OK)):
        raise _refused(path, f"Permission denied ({target if status is not None else folder})")
    return target


def output_folder(path: str | Path) -> Path:
    """The output folder ``path``, made (with its parents) if missing.

    Raises
    ------
    OutputError
        Something other than a folder is there, or it cannot be made.
    """
    folder = check_path("output folder", path, OutputError)
    if os.path.lexists(folder) and not folder.is_dir():
        raise OutputError(f"cannot write into {folder}: it is not a directory")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError(f"cannot make the folder {folder}: {error.strerror}") from None
    return folder


def _identity(path: Path):
    """What makes two paths one file: its device and inode (hard links and symlinks are
    one file), or for a file not made yet the path it will have."""
    try:
        status = os.stat(path)
        return ("file", status.st_dev, status.st_ino)
    except OSError:
        pass
    try:
        return ("path", os.path.normcase(str(_target(Path(path))[0])))
    except OutputError:  # no folder: the path as written, resolved as text
        return ("path", os.path.normcase(os.path.realpath(path)))


def check_outputs(outputs: dict, inputs=(), folder=None) -> dict:
    """Refuse, before any work, a command's outputs (label to path; None for one not
    wanted) when one cannot be written (:func:`check_writable`) or coincides with
    another or with one of its inputs ((label, path) pairs): a derived output such as the
    ``.png`` of a table would overwrite the table, or the robot file it was made from.
    With ``folder``, the outputs directly in it are checked once it is made
    (:func:`output_folder`), and it is made only when every other output passed.

    Returns
    -------
    dict
        The outputs wanted, label to path.

    Raises
    ------
    OutputError
        The message names the output and why; for two that are one file, both.
    """
    outputs = {label: path for label, path in outputs.items() if path is not None}
    if folder is not None:
        check_outputs({label: path for label, path in outputs.items() if Path(path).parent != Path(folder)}, inputs)
        output_folder(folder)
    targets = {label: check_writable(path) for label, path in outputs.items()}
    seen = {}
    for label, path in inputs or ():
        seen.setdefault(_identity(Path(path)), (label, path))
    for label, path in outputs.items():
        key = _identity(targets[label])
        if key in seen:
            first, first_path = seen[key]
            raise OutputError(f"{label} {path} would overwrite {first} {first_path}; choose another output path")
        seen[key] = (label, path)
    return outputs


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def _temporary_prefix(target: Path) -> str:
    return f".{target.name[:_TEMPORARY_PREFIX_LENGTH]}.adsmc-"


def _remove_stale_temporaries(target: Path) -> None:
    """Remove the temporaries of ``target`` that processes no longer running left: files
    named exactly as :func:`write_atomic` names them, ``.<name>.adsmc-<8 random
    characters>.<pid>.tmp``, and nothing else."""
    pattern = re.compile(re.escape(_temporary_prefix(target)) + r"[A-Za-z0-9_]{8}\.([0-9]+)\.tmp")
    try:
        entries = list(os.scandir(target.parent))
    except OSError:
        return
    for entry in entries:
        match = pattern.fullmatch(entry.name)
        if match and not _alive(int(match.group(1))) and entry.is_file(follow_symlinks=False):
            with contextlib.suppress(OSError):
                os.unlink(entry.path)


def write_atomic(path: str | Path, content: str | bytes) -> Path:
    """Write ``content`` to the file ``path`` names (module doc): through a temporary
    file in the same folder and a rename, so an interrupted write leaves either the old
    file or the new one.

    Returns
    -------
    Path
        ``path`` as given (``~`` expanded).

    Raises
    ------
    OutputError
        The path cannot be written (:func:`check_writable`) or the write failed.
    """
    path = check_path("output", path, OutputError)
    target = check_writable(path)
    data = content.encode("utf-8") if isinstance(content, str) else content
    try:
        mode = stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        mode = 0o666 & ~_umask()  # mkstemp makes 0600; a new file gets the usual mode
    _remove_stale_temporaries(target)
    try:
        descriptor, temporary = tempfile.mkstemp(dir=target.parent, prefix=_temporary_prefix(target),
                                                 suffix=f".{os.getpid()}.tmp")
    except OSError as error:
        raise _refused(path, f"{error.strerror} ({target.parent})") from None
    try:
        with os.fdopen(descriptor, "wb") as stream:
            stream.write(data)
            stream.flush()
            os.fsync(stream.fileno())
        os.chmod(temporary, mode)
        os.replace(temporary, target)
    except OSError as error:
        Path(temporary).unlink(missing_ok=True)
        raise _refused(path, error.strerror or str(error)) from None
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return path


def remove_outputs(paths) -> list:
    """Remove what is at output paths (checked by :func:`check_outputs`; None: none)
    that this run writes nothing to, so that no earlier run's file passes for this one's.
    A symlink is removed itself, not the file it points to: nothing elsewhere is lost.

    Returns
    -------
    list of str
        What could not be removed, and why, one message each.
    """
    kept = []
    for path in paths:
        if path is not None and os.path.lexists(path) and not os.path.isdir(path):
            try:
                os.remove(path)
            except OSError as error:
                kept.append(f"cannot remove the earlier {path}: {error.strerror}")
    return kept


def lock_path(path: str | Path) -> Path:
    """The lock file of the output ``path``: ``.<name>.lock`` beside the file it names."""
    target = check_writable(path)
    return target.with_name(f".{target.name[:_TEMPORARY_PREFIX_LENGTH]}.lock")


@contextlib.contextmanager
def exclusive(path: str | Path):
    """Inside, this process alone writes the output ``path``: an advisory lock on its
    :func:`lock_path`, removed on leaving. A second process asking for
    the same output is refused, not made to wait.

    Raises
    ------
    OutputError
        Another process holds the lock.
    """
    import fcntl

    target, lock = check_writable(path), lock_path(path)
    while True:
        try:
            descriptor = os.open(lock, os.O_RDWR | os.O_CREAT, 0o600)
        except OSError as error:
            raise _refused(path, f"cannot create its lock {lock}: {error.strerror}") from None
        try:
            fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(descriptor)
            raise OutputError(f"{path} is being written by another process (it holds {lock}); "
                              "wait for it to finish or choose another output") from None
        try:  # the lock file may have been removed by its holder after we opened it
            same = os.stat(lock).st_ino == os.fstat(descriptor).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(descriptor)
    try:
        yield target
    finally:
        with contextlib.suppress(OSError):
            os.unlink(lock)
        os.close(descriptor)
