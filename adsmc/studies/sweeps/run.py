"""Running a study: its base scenario built once, then its samples on any
``concurrent.futures.Executor`` (local processes by default, or a Dask cluster), the
table and its metadata checkpointed as it grows and resumed from it, the progress
reported through tqdm."""

from __future__ import annotations

import dataclasses
import math
import multiprocessing
import os
import signal
import sys
import threading
import time
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from contextlib import contextmanager

from tqdm import tqdm

from ...checks import NONNEGATIVE, flag, instance, integer, number, shown, text
from ...checks import path as check_path
from ...controllers import gain_key
from ...errors import GainError, InputError, MissingDependencyError, StudyError
from ...interrupts import sigterm_as_exit
from ...io import check_file_name, check_outputs, exclusive, lock_path
from ...resources import check_fits, cores
from .metadata import metadata_path, record, study_inputs
from .sampling import base_record, base_scenario, columns, run_sample, sample_parameters
from .study import Study
from .table import SweepResult, parquet_available, read_finished, sorted_rows, write_parquet, write_table

__all__ = ["dask_executor", "sweep", "sweep_outputs"]

_BYTES_PER_VALUE = 100  # a value in a row held in memory: its float and its slot in the row's dict


class _Bar(tqdm):
    """tqdm without its monitor thread, which would refresh a bar between its counts."""

    monitor_interval = 0


class _Lines:
    """What tqdm writes to off a terminal: each of its refreshes (a carriage return, the
    report, spaces over what a longer one left) as a plain line of its own."""

    def __init__(self, stream):
        self.stream = stream

    def write(self, text: str) -> None:
        line = text.replace("\r", "").rstrip()
        if line:
            self.stream.write(line + "\n")

    def flush(self) -> None:
        self.stream.flush()


class _Progress:
    """Progress on stderr, through tqdm: on a terminal a bar rewritten in place; off one
    (a pipe, a log file) plain lines, no carriage return, at the start, after each tenth
    of the samples left and at the end. The ``resumed`` samples, which came from the
    table, are counted in (tqdm's ``initial``: the rate is of this run's) and said."""

    def __init__(self, samples: int, resumed: int, enabled: bool):
        self.bar, stream = None, sys.stderr
        if not enabled or stream is None:
            return
        self.tty = tty = bool(getattr(stream, "isatty", lambda: False)())
        layout = "{desc}: " + ("{percentage:3.0f}%|{bar}| " if tty else "") + (
            "{n_fmt}/{total_fmt} samples{postfix} [{elapsed}<{remaining}, {rate_fmt}]")
        self.bar = _Bar(total=samples, initial=resumed, desc="sweep", unit="sample", bar_format=layout,
                        postfix=f"{resumed} from the table" if resumed else None, file=stream if tty else _Lines(stream),
                        dynamic_ncols=tty, mininterval=0.1 if tty else 0.0, maxinterval=math.inf,
                        miniters=1 if tty else max(1, math.ceil((samples - resumed) / 10)))

    def step(self) -> None:
        if self.bar is not None:
            self.bar.update()

    def close(self) -> None:
        if self.bar is not None:
            if not self.tty and self.bar.n == self.bar.last_print_n:
                self.bar.leave = False  # its last line holds the final count already
            self.bar.close()


def _worker_start(parent: int) -> None:
    """In a worker: leave Ctrl-C to the sweep (a terminal sends it to every process of the
    group), let SIGTERM end the worker as it ends any process (a forked worker inherits
    the sweep's handler, which would turn it into an exception reported as the sample's
    result), and exit as soon as the sweep's process is gone (even SIGKILLed, when it
    can shut no pool down): the worker is then the child of another process."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if hasattr(signal, "pthread_sigmask"):  # forked while the sweep held SIGTERM back (_sigterm_waiting)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGTERM})

    def watch():
        while os.getppid() == parent:
            time.sleep(0.2)
        os._exit(1)

    threading.Thread(target=watch, name="adsmc-parent-watch", daemon=True).start()


@contextmanager
def _sigterm_waiting():
    """Inside, SIGTERM is blocked: it waits, and acts on leaving. A pool forks its
    workers as work is submitted; a SIGTERM among the forks could leave a worker the pool
    had not registered yet, which nothing would end and the exit would wait for."""
    if not hasattr(signal, "pthread_sigmask"):  # pragma: no cover - not POSIX
        yield
        return
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGTERM})


def _pool(workers: int) -> ProcessPoolExecutor:
    # fork where there is one: workers start warm, and a script needs no __main__ guard
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    return ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context(method), initializer=_worker_start,
                               initargs=(os.getpid(),))


def _stop(pool: ProcessPoolExecutor) -> None:
    """End the pool's workers now, whatever they are running (a sample can take
    minutes): on an interrupt nothing waits for them."""
    processes = list((pool._processes or {}).values())  # Python < 3.14 has no terminate_workers()
    for process in processes:
        process.terminate()
    pool.shutdown(wait=False, cancel_futures=True)


def sweep_outputs(out, plot: bool = True) -> dict:
    """The files a sweep writes for its table ``out``, by label: the table, its metadata
    (``<out>.json``), its lock, its figure (with ``plot``) and, where pyarrow is
    installed, its Parquet twin."""
    check_path("out", out)
    out = check_file_name(out)  # a file name, before names are derived from it
    outputs = {"--out": out, "its metadata": metadata_path(out), "its lock": lock_path(out)}
    if plot:
        outputs["its figure"] = out.with_suffix(".png")
    if parquet_available():
        outputs["its Parquet table"] = out.with_suffix(".parquet")
    return outputs


def sweep(study: Study, samples: int, seed: int = 0, out=None, executor: Executor | None = None, workers: int | None = None,
          progress: bool = True, checkpoint: float = 5.0, plot: bool = True) -> SweepResult:
    """Run samples 0 .. ``samples`` - 1 of ``study`` and return the table.

    Parameters
    ----------
    study : Study
    samples : int
        Samples to hold, >= 1.
    seed : int
        Sample i draws from ``numpy.random.default_rng([seed, i])``, >= 0.
    out : path, optional
        The CSV table (:mod:`~adsmc.studies.sweeps.table`: what ``pandas.read_csv``
        reads with its defaults) and beside it ``<out>.json``, its metadata (the study,
        seed, versions, plant, gains and the CSV's SHA-256:
        :mod:`~adsmc.studies.sweeps.metadata`). Written atomically every ``checkpoint``
        seconds, at the end and when interrupted; a rerun with the same study, seed and
        ``out`` checks both files whole and skips the samples the table holds. One
        process at a time writes them (a lock beside them). Also writes ``<out>.png``
        (the RMSE distribution per controller and joint, with ``plot``) and, where
        pyarrow is installed (extra ``parquet``), ``<out>.parquet``: the rows, the
        metadata in its schema metadata ``adsmc``. None of them may be the robot's files
        or one another (``--out s.png``).
    executor : concurrent.futures.Executor, optional
        E.g. a Dask client's ``get_executor()`` (see :func:`dask_executor`); default:
        ``workers`` local processes, at most the cores this process may use (default:
        all of them). They end with the sweep, also when it is interrupted or killed.
    progress : bool
        Report progress on stderr (tqdm): a bar in place on a terminal, otherwise a line
        at the start, after each tenth of the samples and at the end; a resume says how
        many samples it took from the table.

    Returns
    -------
    SweepResult

    Raises
    ------
    InputError
        A bad argument, or more workers than cores.
    ResourceError
        The table of ``samples`` samples would not fit in memory.
    StudyError
        The base scenario cannot run (checked once, before any sample); ``out`` holds a
        table of another study, seed, plant, gains or versions, a table that is not
        whole, one without its metadata or not the one its metadata names, or a table of
        an earlier release (the message names the file, the first bad line or what
        differs; the files are left as they were); a gain range refused whole; every run
        failed (the table is written first); or workers (not samples) failed, and
        rerunning with the same ``out`` runs the rest.
    MissingDependencyError
        The study's plant needs MuJoCo, which is not installed.
    OutputError
        An output cannot be written, would overwrite an input or another output, or
        another process is writing ``out``.
    """
    instance("study", study, Study, "an adsmc.Study")
    if study.duration is None:  # the base scenario's, which the table records
        study = dataclasses.replace(study, duration=base_scenario(study).duration)
    if executor is not None:
        instance("executor", executor, Executor, "a concurrent.futures.Executor (e.g. from dask_executor) or None")
    samples, seed = integer("samples", samples, 1), integer("seed", seed, 0)
    if workers is not None:
        integer("workers", workers, 1, cores(), error=InputError)
    progress, plot = flag("progress", progress), flag("plot", plot)
    checkpoint = number("checkpoint", checkpoint, NONNEGATIVE, "s")
    layout = columns(study)
    _check_gain_ranges(study)
    check_fits(float(samples) * len(study.controllers) * len(layout.names) * _BYTES_PER_VALUE,
               f"the table of {samples} samples", "run fewer samples")
    inputs = study_inputs(study, base_scenario(study).robot)
    if out is not None:
        outputs = sweep_outputs(out, plot)
        out = outputs["--out"]
        check_outputs(outputs, inputs)
    metadata = record(study, seed, layout, inputs, *base_record(study))  # the base built once, before any sample
    if out is None:
        return _run(study, samples, seed, layout, metadata, {}, None, None, executor, workers, progress, checkpoint)
    with exclusive(out) as table_file:
        by_sample, before = {}, None
        if table_file.exists():  # all of them: rewriting the file loses none
            by_sample, before = read_finished(table_file, outputs["its metadata"], study, samples, metadata,
                                              lambda index: sample_parameters(study, seed, index))
        result = _run(study, samples, seed, layout, metadata, by_sample, out, before, executor, workers, progress,
                      checkpoint)
        if plot:
            from ...plots import save_figure

            save_figure(result.plot(), outputs["its figure"])
        write_parquet(result, out.with_suffix(".parquet"))
    return result


def _check_gain_ranges(study: Study) -> None:
    """Refuse, before any sample runs, a gain range whose two ends the controller
    refuses: a gain's valid values are an interval, so every run of it would fail. (A
    range that is refused in part is a study of where the gain stops working: its
    failures are rows.)"""
    base = base_scenario(study)
    for name, spec in study.parameters.items():
        controller, gain = gain_key(name)
        if not controller:
            continue
        refused = []
        for value in spec:
            try:
                base.controller(controller, **{gain: value})
            except GainError as error:
                refused.append(error)
        if len(refused) == 2:
            raise StudyError(f"study parameter {name} = [{spec[0]:g}, {spec[1]:g}]: every value is refused "
                             f"({refused[0]})")


def _run(study, samples, seed, layout, metadata, by_sample, out, before, executor, workers, progress,
         checkpoint) -> SweepResult:
    pending = [i for i in range(samples) if i not in by_sample]

    def table() -> SweepResult:
        return SweepResult(study, seed, layout.names, sorted_rows(by_sample, study), layout.joints, metadata)

    pool = _pool(workers or cores()) if executor is None and pending else None
    lost, report = [], _Progress(samples, samples - len(pending), progress)
    with sigterm_as_exit():  # SIGTERM, like Ctrl-C, still writes the finished samples
        try:
            with _sigterm_waiting():  # until every worker is started and known, so that a stop ends them all
                futures = {(pool or executor).submit(run_sample, study, seed, i): i for i in pending}
            written = time.monotonic()
            for future in as_completed(futures):
                try:
                    by_sample[futures[future]] = future.result()
                except Exception as error:  # the worker, not the sample, failed: left for a rerun
                    lost.append((futures[future], error))
                report.step()
                if out is not None and time.monotonic() - written > checkpoint:
                    before = write_table(out, table(), before)
                    written = time.monotonic()
        except BaseException:
            if pool is not None:
                _stop(pool)
            raise
        finally:
            report.close()
            if out is not None:
                write_table(out, table(), before, last=True)
            if pool is not None:
                pool.shutdown(wait=True, cancel_futures=True)
    result = table()
    if lost:
        index, error = lost[0]
        raise StudyError(f"{len(lost)} samples did not run (sample {index}: {type(error).__name__}: {error}); "
                         f"rerun with the same output to run them")
    failed = result.failures()
    if failed and len(failed) == len(result.rows):
        where = f"; the table is in {out}" if out is not None else ""
        raise StudyError(f"every run failed ({len(failed)} of {len(result.rows)}; the first: {failed[0]['error']}){where}")
    return result


_CONNECT_SECONDS = 10.0


def _check_scheduler(address: str) -> None:
    """Refuse, within :data:`_CONNECT_SECONDS`, an address where no Dask scheduler
    answers: distributed's own connect and handshake, bounded (the handshake alone has
    no timeout, so a server that accepts and stays silent would hold the client for good).
    It runs on a thread of its own, which works inside a running event loop too."""
    import asyncio

    from distributed.comm import connect

    async def handshake():
        comm = await asyncio.wait_for(connect(address, timeout=_CONNECT_SECONDS), _CONNECT_SECONDS)
        await comm.close()

    failure = []

    def probe():
        try:
            asyncio.run(handshake())
        except BaseException as error:  # reported by the caller, whatever it was
            failure.append(error)

    thread = threading.Thread(target=probe, name="adsmc-dask-probe", daemon=True)
    thread.start()
    thread.join(_CONNECT_SECONDS + 2.0)
    if thread.is_alive() or failure:
        reason = f"{type(failure[0]).__name__}: {failure[0]}" if failure else f"no answer in {_CONNECT_SECONDS:g} s"
        if failure and isinstance(failure[0], asyncio.TimeoutError):
            reason = f"no Dask scheduler answered in {_CONNECT_SECONDS:g} s"
        raise InputError(f"cannot reach a Dask scheduler at {shown(address)}: {reason}")


@contextmanager
def dask_executor(address: str = "local", workers: int | None = None):
    """A ``concurrent.futures.Executor`` on Dask: ``"local"`` starts a ``LocalCluster`` of
    ``workers`` single-threaded worker processes (default: every core this process may
    use, and at most that), anything else is the address of a running scheduler (e.g.
    ``tcp://10.0.0.5:8786``), refused within about 10 s if no scheduler answers there.

    Raises
    ------
    InputError
        A bad address or worker count, or no scheduler at the address.
    MissingDependencyError
        Dask is not installed.
    """
    text("address", address)
    if workers is not None:
        integer("workers", workers, 1, cores())
        if address != "local":
            raise InputError("workers applies to address='local'; a running scheduler has its own workers")
    try:
        import dask
        from distributed import Client, LocalCluster
    except ImportError:
        raise MissingDependencyError("Dask is not installed: pip install 'adsmc[dask]'") from None
    cluster = None
    if address == "local":
        # without a dashboard nothing reads the workers' statistical profiles, and taking
        # them (a stack sample every 10 ms) slowed runs by about a fifth (README, Studies)
        with dask.config.set({"distributed.worker.profile.enabled": False}):
            cluster = LocalCluster(n_workers=workers or cores(), threads_per_worker=1, processes=True,
                                   dashboard_address=None)
        client = Client(cluster)
    else:
        _check_scheduler(address)
        try:
            client = Client(address, timeout=_CONNECT_SECONDS)
        except (OSError, TimeoutError, ValueError) as error:
            raise InputError(f"cannot reach a Dask scheduler at {shown(address)}: {error}") from None
    try:
        yield client.get_executor()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
