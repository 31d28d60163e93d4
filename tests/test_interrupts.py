"""Stop signals as a flag or as an exit, and the handlers put back afterwards.

``signal.raise_signal`` signals this thread and runs the handler before it returns
(``os.kill`` of this process may land on another of the test process's threads and be
handled later)."""

import signal

import pytest

from adsmc.interrupts import signals_as_stop, sigterm_as_exit


def test_a_stop_signal_is_recorded_not_raised_and_the_handlers_come_back():
    seen = []
    previous = signal.signal(signal.SIGINT, lambda signum, _frame: seen.append(signum))  # a handler to come back
    try:
        with signals_as_stop(signal.SIGINT, signal.SIGTERM) as stop:
            assert not stop and stop.signum is None
            signal.raise_signal(signal.SIGTERM)
            signal.raise_signal(signal.SIGINT)  # the first signal is the one kept
            assert stop and stop.signum == signal.SIGTERM and seen == []
        signal.raise_signal(signal.SIGINT)
        assert seen == [signal.SIGINT]
    finally:
        signal.signal(signal.SIGINT, previous)


def test_sigterm_exits_with_128_plus_its_number_and_only_inside():
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(SystemExit) as leaving, sigterm_as_exit():
        signal.raise_signal(signal.SIGTERM)
    assert leaving.value.code == 128 + signal.SIGTERM
    assert signal.getsignal(signal.SIGTERM) is before
