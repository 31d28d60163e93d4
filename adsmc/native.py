"""Calls into C++ libraries (urdfdom and the mesh loaders, through Pinocchio) that print
their diagnostics on the process's standard error: what they print is captured, so that
an error stays one line and still says what the library said."""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile

__all__ = ["NativeOutput", "build_model", "native_message", "native_stderr"]


class NativeOutput:
    """The lines a native call printed on standard error (filled when the call ends)."""

    def __init__(self):
        self.lines: list[str] = []

    def condensed(self) -> str:
        """The lines as one (:func:`native_message`)."""
        return native_message("\n".join(self.lines))

    def show(self) -> None:
        """Write the lines on standard error after all (a call that succeeded may still
        have something to say)."""
        for line in self.lines:
            print(line, file=sys.stderr)


_WHERE = ("From file:", "in function:", "at line:", "at line ")  # where in their own sources C++ libraries failed


def native_message(text: str) -> str:
    """A C++ library's message (an exception's text or what it printed) as one line:
    its lines joined by "; ", white space collapsed, without the lines that say where in
    the library's own source it failed and without "Error:"/"message:" prefixes."""
    kept = (re.sub(r"^(Error|message):\s*", "", " ".join(line.split())) for line in text.splitlines()
            if not line.strip().startswith(_WHERE))
    return "; ".join(line for line in kept if line)


@contextlib.contextmanager
def native_stderr():
    """Inside, what anything writes on file descriptor 2 is kept in the yielded
    :class:`NativeOutput` instead of shown: the caller puts it into its error, or shows
    it (:meth:`NativeOutput.show`)."""
    output = NativeOutput()
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), 2)
        try:
            yield output
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            text = sink.read().decode("utf-8", errors="replace")
            output.lines = [line.strip() for line in text.splitlines() if line.strip()]


def build_model(build, path, library: str):
    """``build(str(path))`` -- one of Pinocchio's parsers -- with what ``library`` (the C++
    code under it) prints on standard error captured.

    Returns
    -------
    (pinocchio.Model, NativeOutput)
        The model, and what was printed: the caller inspects it, or shows it.

    Raises
    ------
    ModelError
        The parser failed: its message and what ``library`` printed, on one line.
    """
    from .errors import ModelError

    try:
        with native_stderr() as printed:
            model = build(str(path))
    except Exception as error:  # Pinocchio raises ValueError/RuntimeError with its own text
        said = f" ({library}: {printed.condensed()})" if printed.lines else ""
        raise ModelError(f"{path}: Pinocchio could not build the model: {native_message(str(error))}{said}") from None
    return model, printed
