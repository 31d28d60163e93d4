"""Stop signals turned into something a process can finish cleanly on.

:func:`sigterm_as_exit` makes SIGTERM an exception, so that ``finally`` blocks (a server
to stop, a table to write) run when a process is asked to stop, as they do on Ctrl-C.
:func:`signals_as_stop` records the signals instead, for a loop that checks between its
steps: an exception raised at an arbitrary point is only as safe as every library call it
can land in, a flag is read where the loop chooses.
"""

from __future__ import annotations

import contextlib
import signal
import threading

__all__ = ["StopRequest", "signals_as_stop", "sigterm_as_exit"]


@contextlib.contextmanager
def _handled(handler, signums):
    """Inside, ``handler`` handles ``signums`` (main thread only, where Python allows
    handlers; elsewhere this does nothing)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {signum: signal.signal(signum, handler) for signum in signums}
    try:
        yield
    finally:
        for signum, earlier in previous.items():
            signal.signal(signum, earlier)


def sigterm_as_exit():
    """Inside, SIGTERM raises ``SystemExit(128 + SIGTERM)``."""

    def leave(signum, _frame):
        raise SystemExit(128 + signum)

    return _handled(leave, [signal.SIGTERM])


class StopRequest:
    """Whether a stop signal came inside :func:`signals_as_stop`: true once one did;
    ``signum`` is the first that came (None until then)."""

    def __init__(self):
        self.signum = None

    def __bool__(self) -> bool:
        return self.signum is not None


@contextlib.contextmanager
def signals_as_stop(*signums):
    """Inside, each of ``signums`` sets the yielded :class:`StopRequest` instead of
    acting (no KeyboardInterrupt, no exit)."""
    stop = StopRequest()

    def record(signum, _frame):
        if stop.signum is None:
            stop.signum = signum

    with _handled(record, signums):
        yield stop
