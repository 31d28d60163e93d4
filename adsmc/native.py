"""Calls into C++ libraries (urdfdom and the mesh loaders, through Pinocchio) that print
their diagnostics on the process's standard error: what they print is captured, so that
an error stays one line and still says what the library said."""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile

__all__ = ["NativeOutput", "native_stderr"]


class NativeOutput:
    """The lines a native call printed on standard error (filled when the call ends)."""

    def __init__(self):
        self.lines: list[str] = []

    def condensed(self) -> str:
        """The lines as one: joined by "; ", white space collapsed, without urdfdom's
        "Error:" prefixes and its "at line N in <source>" lines, which name its own
        source code."""
        kept = (re.sub(r"^Error:\s*", "", " ".join(line.split())) for line in self.lines if not line.startswith("at line "))
        return "; ".join(line for line in kept if line)


@contextlib.contextmanager
def native_stderr():
    """Inside, what anything writes on file descriptor 2 is kept in the yielded
    :class:`NativeOutput` instead of shown. If the block ends without an exception, the
    text is written on standard error after all: nothing a library says is lost."""
    output = NativeOutput()
    sys.stderr.flush()
    saved = os.dup(2)
    failed = False
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), 2)
        try:
            yield output
        except BaseException:
            failed = True
            raise
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            text = sink.read().decode("utf-8", errors="replace")
            output.lines = [line.strip() for line in text.splitlines() if line.strip()]
            if text and not failed:
                sys.stderr.write(text)
