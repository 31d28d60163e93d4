"""Processes and resources have bounds: workers at most the cores, workers that end with
their sweep even when it is SIGKILLed, SIGTERM that ends a sweep without waiting for the
samples under way, runs too large for memory refused before they start, and a Dask
address where no scheduler answers refused in bounded time.

(Issue: --workers 300 forked 300 processes; a SIGKILLed sweep left its workers orphaned
for good; SIGTERM did not end a sweep whose workers were busy or starting; huge durations
and sample counts failed deep inside numpy; --dask to a silent server hung for minutes.)
"""

import json
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

import adsmc
from adsmc.io import exclusive
from adsmc.resources import available_memory, cores
from adsmc.studies.sweeps import Study, dask_executor, sweep

from conftest import run_cli

STUDY = Study.default("PaperTwoDof", duration=0.1)


# -- workers ---------------------------------------------------------------------------------


def test_more_workers_than_cores_are_refused_before_any_process_starts():
    with pytest.raises(adsmc.InputError) as caught:
        sweep(STUDY, 1, workers=cores() + 1, progress=False)
    assert str(caught.value) == f"workers must be an integer in [1, {cores()}], got {cores() + 1}"
    with pytest.raises(adsmc.InputError, match=rf"workers must be an integer in \[1, {cores()}\], got 300"):
        with dask_executor("local", workers=300):
            pass
    result = run_cli("sweep", "PaperTwoDof", "--samples", 1, "--out", "unused.csv", "--workers", 300)
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr == f"adsmc: error: workers must be an integer in [1, {cores()}], got 300\n"


def test_workers_apply_to_local_processes_only():
    with pytest.raises(adsmc.InputError, match="workers applies to address='local'"):
        with dask_executor("tcp://127.0.0.1:1", workers=1):
            pass


def children(pid: int) -> list:
    """The pids whose parent is ``pid``."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rpartition(")")[2].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.append(int(entry.name))
    return found


def running(pid: int) -> bool:
    """Whether any thread of ``pid`` still runs. A zombie nobody reaped does not, but its
    main thread turns zombie before the others have exited, and those still hold the
    process's files (and so its locks): every thread is looked at."""
    try:
        threads = list(Path(f"/proc/{pid}/task").iterdir())
    except OSError:
        return False
    for thread in threads:
        try:
            state = (thread / "stat").read_text().rpartition(")")[2].split()[0]
        except OSError:
            continue
        if state not in ("Z", "X"):
            return True
    return False


#: a sweep whose samples take minutes each, on two workers
LONG_SWEEP = """
import sys
from adsmc.studies.sweeps import Study, sweep
sweep(Study.default("PaperTwoDof", duration=400.0), 4, out=sys.argv[1], workers=2, checkpoint=0.0)
"""


def start_long_sweep(tmp_path) -> tuple:
    owner = subprocess.Popen([sys.executable, "-c", LONG_SWEEP, str(tmp_path / "s.csv")], stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while len(children(owner.pid)) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    workers = children(owner.pid)
    assert len(workers) >= 2, "the workers did not start"
    time.sleep(1.0)  # they are inside their first sample now
    return owner, workers


def wait_gone(pids, seconds) -> list:
    deadline = time.monotonic() + seconds
    while any(running(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    return [p for p in pids if running(p)]


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads the process table from /proc")
def test_workers_die_with_a_sigkilled_sweep(tmp_path):
    owner, workers = start_long_sweep(tmp_path)
    owner.kill()
    owner.wait(30)
    assert wait_gone(workers, 60) == []  # each watches its parent; without that they lived on for good
    lock = tmp_path / ".s.csv.lock"
    assert lock.exists()  # left by the killed sweep; the kernel released its lock
    with exclusive(tmp_path / "s.csv"):  # the next writer takes it over, and removes it when done
        pass
    assert not lock.exists() and not [p for p in tmp_path.iterdir() if p.suffix == ".tmp"]


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads the process table from /proc")
def test_sigterm_ends_a_sweep_without_waiting_for_its_samples(tmp_path):
    """A sample of this sweep runs 400 simulated seconds (minutes of work); SIGTERM ends
    the sweep, its workers and all, long before one could finish, and leaves a whole table."""
    owner, workers = start_long_sweep(tmp_path)
    sent = time.monotonic()
    owner.send_signal(signal.SIGTERM)
    owner.wait(60)
    took = time.monotonic() - sent
    assert owner.returncode == 128 + signal.SIGTERM
    assert wait_gone(workers, 30) == []
    print(f"SIGTERM to exit: {took:.2f} s")
    assert took < 30  # a sample takes minutes: the sweep did not wait for one
    lines = (tmp_path / "s.csv").read_text().splitlines()
    assert len(lines) == 1 and lines[0].startswith("sample,controller,error,")  # no sample finished: whole and empty
    assert json.loads((tmp_path / "s.csv.json").read_text())["csv"]["rows"] == 0  # its metadata names that table
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.csv", "s.csv.json"]


@pytest.mark.slow
@pytest.mark.parametrize("delay", [0.0, 0.2, 0.5])
def test_sigterm_while_a_sweep_is_starting_ends_it(tmp_path, delay):
    owner = subprocess.Popen([sys.executable, "-c", LONG_SWEEP, str(tmp_path / "s.csv")], stderr=subprocess.PIPE)
    time.sleep(delay)
    owner.send_signal(signal.SIGTERM)
    owner.wait(60)
    assert owner.returncode in (-signal.SIGTERM, 128 + signal.SIGTERM)  # before or after its handler was installed
    assert wait_gone(children(owner.pid), 30) == []
    assert not [p for p in tmp_path.iterdir() if p.suffix == ".tmp" or p.name.endswith(".lock")]


# -- memory ----------------------------------------------------------------------------------


def test_a_run_whose_recording_exceeds_memory_is_refused_up_front(fixture_robot):
    paper = adsmc.PaperTwoDof()
    with pytest.raises(adsmc.ResourceError) as caught:
        adsmc.simulate(paper, adsmc.ComputedTorque(paper), adsmc.Sinusoid([0, 0], 0.1, 0.5), 1e9)
    message = str(caught.value)
    # 1e12 samples of t, q, q_d, v, v_d, e, tau, d_hat, d_true and gamma_hat, the Result's q_d_offset and the
    # tracking error's temporary: 20 floats each
    assert message.startswith("recording 1e+12 samples of the run would need 160 TB of memory, more than the ")
    assert message.endswith("this machine has available; shorten the duration or raise dt or record_every")
    assert isinstance(caught.value, MemoryError)
    # the same run, recording one sample in a million, fits
    scenario = adsmc.Scenario(paper, adsmc.Sinusoid([0, 0], 0.1, 0.5), 1e9, record_every=10**6)
    assert scenario.steps == 10**12


@pytest.mark.parametrize("duration, message", [
    ("1e9", "adsmc: error: recording 1e+12 samples of the run would need "),
    ("1e300", "adsmc: error: duration / dt must be at most 9007199254740992 control periods, got 1e+300 s / 0.001 s"),
    ("1e308", "adsmc: error: duration / dt must be at most 9007199254740992 control periods, got 1e+308 s / 0.001 s = inf"),
])
def test_the_command_line_refuses_a_run_too_large_for_memory(duration, message):
    result = run_cli("run", "paper_2dof", "--duration", duration)
    assert result.returncode == 2 and result.stdout == "" and result.stderr.count("\n") == 1
    assert result.stderr.startswith(message), result.stderr


def test_a_sweep_too_large_for_memory_is_refused_up_front(tmp_path):
    samples = 10**12
    with pytest.raises(adsmc.ResourceError, match="the table of 1000000000000 samples would need"):
        sweep(STUDY, samples, out=tmp_path / "s.csv", progress=False)
    assert list(tmp_path.iterdir()) == []
    result = run_cli("sweep", "PaperTwoDof", "--samples", 10**15, "--out", tmp_path / "s.csv")
    assert result.returncode == 2 and result.stderr.startswith("adsmc: error: the table of 1000000000000000 samples")
    assert available_memory() > 0


# -- Dask addresses ----------------------------------------------------------------------------


@pytest.fixture
def silent_server():
    """A TCP server that accepts connections and never says a word."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    server.close()


@pytest.mark.parametrize("address, reason", [
    ("foo", "ValueError: missing port number in address 'foo'"),
    ("http://127.0.0.1:80", "ValueError: unknown address scheme 'http'"),
    ("tcp://", "ValueError: missing port number in address ''"),
])
def test_a_malformed_dask_address_is_refused_at_once(address, reason, tmp_path):
    result = run_cli("sweep", "PaperTwoDof", "--samples", 1, "--out", tmp_path / "s.csv", "--dask", address)
    assert result.returncode == 2 and result.stderr.count("\n") == 1
    assert result.stderr.startswith(f"adsmc: error: cannot reach a Dask scheduler at {address!r}: {reason}")


@pytest.mark.slow
def test_a_server_that_is_not_a_dask_scheduler_is_refused_in_bounded_time(silent_server, tmp_path):
    """The scheduler's handshake has no timeout of its own: this server accepted and held
    the client for minutes. The probe gives up after 10 s."""
    started = time.monotonic()
    result = run_cli("sweep", "PaperTwoDof", "--samples", 1, "--out", tmp_path / "s.csv", "--dask", silent_server)
    took = time.monotonic() - started
    assert result.returncode == 2 and result.stderr.count("\n") == 1
    assert result.stderr == (f"adsmc: error: cannot reach a Dask scheduler at {silent_server!r}: "
                             "no Dask scheduler answered in 10 s\n")
    print(f"refused after {took:.1f} s")
    assert took < 60  # bounded by the probe's 10 s; it hung for minutes before
    assert not (tmp_path / "s.csv").exists()
