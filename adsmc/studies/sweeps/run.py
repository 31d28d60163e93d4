"""Running a study: its samples on any ``concurrent.futures.Executor`` (local processes by
default, or a Dask cluster), the table checkpointed as it grows and resumed from it."""

from __future__ import annotations

import math
import multiprocessing
import os
import sys
import time
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from contextlib import contextmanager

from ...checks import NONNEGATIVE, flag, instance, integer, number
from ...checks import path as check_path
from ...errors import AdsmcError, InputError, MissingDependencyError
from ...interrupts import sigterm_as_exit
from ...io import check_writable, write_atomic
from .sampling import columns, run_sample
from .study import Study
from .table import SweepResult, read_finished, write_parquet

__all__ = ["dask_executor", "sweep"]


class _Progress:
    """A one-line progress report on stderr: in place on a terminal, every 10 % otherwise."""

    def __init__(self, total: int, enabled: bool):
        self.total, self.done, self.start, self.enabled = total, 0, time.monotonic(), enabled and total > 0
        self.tty, self.shown = sys.stderr.isatty(), -1

    def step(self) -> None:
        self.done += 1
        if not self.enabled:
            return
        decile = 10 * self.done // self.total
        if not self.tty and decile == self.shown:
            return
        self.shown = decile
        elapsed = time.monotonic() - self.start
        rate = self.done / elapsed if elapsed > 0 else 0.0
        left = (self.total - self.done) / rate if rate else math.inf
        line = f"sweep: {self.done}/{self.total} samples, {rate:.2f}/s, {left:.0f} s left"
        print(("\r" + line) if self.tty else line, end="" if self.tty else "\n", file=sys.stderr, flush=True)
        if self.tty and self.done == self.total:
            print(file=sys.stderr)


def sweep(study: Study, samples: int, seed: int = 0, out=None, executor: Executor | None = None, workers: int | None = None,
          progress: bool = True, checkpoint: float = 5.0, plot: bool = True) -> SweepResult:
    """Run samples 0 .. ``samples`` - 1 of ``study`` and return the table (with any
    further samples ``out`` already held).

    Parameters
    ----------
    study : Study
    samples : int
        Samples to hold, >= 1.
    seed : int
        Sample i draws from ``numpy.random.default_rng([seed, i])``, >= 0.
    out : path, optional
        The CSV table. Written atomically every ``checkpoint`` seconds, at the end and
        when interrupted; a rerun with the same study, seed and ``out`` skips the samples
        it holds. Also writes ``<out>.png`` (the RMSE distribution per controller and
        joint, with ``plot``) and, where pyarrow is installed (extra ``parquet``),
        ``<out>.parquet``: the rows, the study and seed in its ``adsmc sweep`` metadata.
    executor : concurrent.futures.Executor, optional
        E.g. a Dask client's ``get_executor()`` (see :func:`dask_executor`); default:
        ``workers`` local processes (default: every core).
    progress : bool
        Report progress on stderr.

    Returns
    -------
    SweepResult

    Raises
    ------
    InputError
        A bad argument.
    StudyError
        ``out`` holds another study or seed.
    OutputError
        ``out`` cannot be written.
    AdsmcError
        Workers (not samples) failed; rerunning with the same ``out`` runs the rest.
    """
    instance("study", study, Study, "an adsmc.Study")
    samples, seed = integer("samples", samples, 1), integer("seed", seed, 0)
    if workers is not None:
        integer("workers", workers, 1)
    progress, plot = flag("progress", progress), flag("plot", plot)
    checkpoint = number("checkpoint", checkpoint, NONNEGATIVE, "s")
    layout = columns(study)
    by_sample = {}
    if out is not None:
        out = check_path("out", out)
        check_writable(out)
        if out.exists():
            by_sample = read_finished(out, study, seed)  # all of them: rewriting the file loses none
    pending = [i for i in range(samples) if i not in by_sample]
    report = _Progress(len(pending), progress)

    def table() -> SweepResult:
        rows = [row for i in sorted(by_sample) for row in sorted(by_sample[i], key=lambda r: study.controllers.index(r["controller"]))]
        return SweepResult(study, seed, layout.names, rows, layout.joints)

    owned = executor is None and pending
    if owned:
        # fork where there is one: workers start warm, and a script needs no __main__ guard
        method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
        executor = ProcessPoolExecutor(workers or os.cpu_count() or 1, mp_context=multiprocessing.get_context(method))
    lost = []
    with sigterm_as_exit():  # SIGTERM, like Ctrl-C, still writes the finished samples
        try:
            futures = {executor.submit(run_sample, study, seed, i): i for i in pending}
            written = time.monotonic()
            for future in as_completed(futures):
                try:
                    by_sample[futures[future]] = future.result()
                except Exception as error:  # the worker, not the sample, failed: left for a rerun
                    lost.append((futures[future], error))
                report.step()
                if out is not None and time.monotonic() - written > checkpoint:
                    write_atomic(out, table().csv())
                    written = time.monotonic()
        finally:
            if out is not None:
                write_atomic(out, table().csv())
            if owned:
                executor.shutdown(wait=True, cancel_futures=True)
    result = table()
    if lost:
        index, error = lost[0]
        raise AdsmcError(f"{len(lost)} samples did not run (sample {index}: {type(error).__name__}: {error}); "
                         f"rerun with the same output to run them")
    if out is not None:
        if plot:
            from ...plots import save_figure

            save_figure(result.plot(), out.with_suffix(".png"))
        write_parquet(result, out.with_suffix(".parquet"))
    return result


@contextmanager
def dask_executor(address: str = "local", workers: int | None = None):
    """A ``concurrent.futures.Executor`` on Dask: ``"local"`` starts a ``LocalCluster`` of
    ``workers`` single-threaded worker processes (default: every core), anything else is
    the address of a running scheduler (e.g. ``tcp://10.0.0.5:8786``)."""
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
            cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
        client = Client(cluster)
    else:
        try:
            client = Client(address, timeout=10)
        except (OSError, TimeoutError, ValueError) as error:
            raise InputError(f"cannot reach the Dask scheduler at {address!r}: {error}") from None
    try:
        yield client.get_executor()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
