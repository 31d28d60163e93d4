"""SIGTERM as an exception, so that ``finally`` blocks (a server to stop, a table to
write) run when a process is asked to stop, as they do on Ctrl-C."""

from __future__ import annotations

import contextlib
import signal
import threading

__all__ = ["sigterm_as_exit"]


@contextlib.contextmanager
def sigterm_as_exit():
    """Inside, SIGTERM raises ``SystemExit(128 + SIGTERM)`` (main thread only; elsewhere
    this does nothing)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def leave(signum, _frame):
        raise SystemExit(128 + signum)

    previous = signal.signal(signal.SIGTERM, leave)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
