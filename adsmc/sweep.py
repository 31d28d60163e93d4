"""Monte Carlo and parameter studies: a base scenario plus distributions, one simulation
per (sample, controller), run on any ``concurrent.futures.Executor`` (local processes by
default, or a Dask cluster).

A :class:`Study` is data only (it can be read from a TOML file). Its base scenario:

* ``"PaperTwoDof"`` and ``"paper_2dof"``: the paper's study (:mod:`adsmc.paper_study`):
  q_d = (sin t, sin t), q(0) = (0.05, 0.1), the paper's d1 and d2, sensor v = x2, SMC's
  f_half along the reference;
* any other robot: its robot file's ``[scenario]`` (:mod:`adsmc.scenario`).

The controllers' model is always the nominal robot; the sampled parameters change the
plant, the disturbances, the sensor or the gains. Parameters, each sampled uniformly:

``table1 = f``          PaperTwoDof's a1..a8 in a_i ± f w_i (Table 1's ± w; f = 1: the table),
                        redrawn until M is positive definite over the scenario's q2 range
``mass = x``            every body's mass times a factor in [1 - x, 1 + x] (URDF robots)
``inertia = x``         every body's rotational inertia about its centre of mass, likewise
``d1_scale = [lo, hi]``, ``d2_scale = [lo, hi]``   factors on the paper's d1, d2 (2-DOF)
``disturbance_frequency = [lo, hi]``               w of the paper's disturbances [rad/s]
``position_noise = [lo, hi]``, ``velocity_noise = [lo, hi]``   sensor noise σ [rad], [rad/s]
``<controller>.<gain> = [lo, hi]``                 e.g. ``adsmc.delta``, ``smc.c``, ``ctc.kp``

Determinism: sample i draws from ``numpy.random.default_rng([seed, i])`` and runs the
same arithmetic wherever it runs, so the table depends only on the study and the seed,
not on the executor or the number of workers.
"""

from __future__ import annotations

import csv
import io
import json
import math
import multiprocessing
import os
import sys
import time
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from .checks import integer
from .disturbances import Sensor, paper_disturbance
from .dynamics.paper import PaperTwoDof, table1
from .errors import AdsmcError, InputError, MissingDependencyError, StudyError
from .interrupts import sigterm_as_exit
from .io import check_writable, write_atomic
from .paper_study import MODELS as PAPER_MODELS, Q0, V0, paper_model, paper_reference, smc_f_half
from .robots import load_robot
from .scenario import CONTROLLERS, scenario_setup
from .simulate import simulate

__all__ = ["Study", "SweepResult", "dask_executor", "run_sample", "summary_table", "sweep"]

FRACTIONS = ("table1", "mass", "inertia")  # one number each
RANGES = ("d1_scale", "d2_scale", "disturbance_frequency", "position_noise", "velocity_noise")
METRICS = ("rmse", "mse", "max_error", "settling_time", "rms_torque", "chattering", "observer_error_rms")
#: draws of Table 1's parameters before a sample is given up as not positive definite
REDRAWS = 1000
HEADER = "# adsmc sweep "


@dataclass(frozen=True)
class Study:
    """A base scenario (``robot``: ``"PaperTwoDof"``, a bundled name, a URDF or a robot
    file) and the distributions of :mod:`adsmc.sweep`'s parameters; ``duration`` [s] and
    ``dt`` [s] of each run, ``controllers`` among adsmc, smc, ctc."""

    robot: str
    parameters: dict = field(default_factory=dict)
    controllers: tuple = ("adsmc", "smc")
    duration: float = 10.0
    dt: float = 1e-3

    def __post_init__(self):
        if not isinstance(self.robot, str) or not self.robot:
            raise StudyError(f"study robot must be a robot name or path, got {self.robot!r}")
        controllers = tuple(self.controllers)
        if not controllers or any(c not in CONTROLLERS for c in controllers) or len(set(controllers)) != len(controllers):
            raise StudyError(f"study controllers must be distinct names among {', '.join(CONTROLLERS)}, got {list(controllers)}")
        object.__setattr__(self, "controllers", controllers)
        for name in ("duration", "dt"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
                raise StudyError(f"study {name} must be a number > 0 [s], got {value!r}")
        if self.dt > self.duration:
            raise StudyError(f"study dt must be <= duration = {self.duration:g} s, got {self.dt:g}")
        if not isinstance(self.parameters, dict):
            raise StudyError(f"study parameters must be a table of name = value, got {type(self.parameters).__name__}")
        object.__setattr__(self, "parameters", {name: _checked_parameter(self, name, value) for name, value in self.parameters.items()})

    @property
    def paper(self) -> bool:
        """True for the paper's 2-DOF scenario."""
        return self.robot in PAPER_MODELS

    @classmethod
    def default(cls, robot: str, **options) -> "Study":
        """Table 1's ± for ``PaperTwoDof``; ±15 % on every mass and inertia (Table 1's
        median relative ±) for ``paper_2dof``; ±10 % for any other robot."""
        if robot == "PaperTwoDof":
            parameters = {"table1": 1.0}
        else:
            x = 0.15 if robot == "paper_2dof" else 0.1
            parameters = {"mass": x, "inertia": x}
        return cls(robot, parameters, **options)

    @classmethod
    def from_file(cls, path: str | Path) -> "Study":
        """A study from a TOML file (data only): ``robot``, optional ``controllers``,
        ``duration``, ``dt`` and a ``[parameters]`` table."""
        try:
            import tomllib
        except ImportError:  # Python 3.10
            import tomli as tomllib
        path = Path(path)
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise StudyError(f"study file {path} does not exist") from None
        except tomllib.TOMLDecodeError as error:
            raise StudyError(f"study file {path} is not valid TOML: {error}") from None
        unknown = set(data) - {"robot", "parameters", "controllers", "duration", "dt"}
        if unknown:
            raise StudyError(f"study file {path}: unknown key {sorted(unknown)[0]!r} (known: robot, parameters, controllers, duration, dt)")
        if "robot" not in data:
            raise StudyError(f"study file {path}: missing key 'robot'")
        robot = data.pop("robot")
        if isinstance(robot, str) and not robot == "PaperTwoDof" and (path.parent / robot).exists():
            robot = str((path.parent / robot).resolve())  # paths are relative to the study file
        return cls(robot, **data)

    def describe(self) -> dict:
        return {"robot": self.robot, "parameters": self.parameters, "controllers": list(self.controllers),
                "duration": self.duration, "dt": self.dt}


def _checked_parameter(study: Study, name: str, value):
    if name in FRACTIONS:
        top = 1.0 if name == "table1" else 0.99
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (0 <= value <= top):
            raise StudyError(f"study parameter {name} must be a number in [0, {top:g}], got {value!r}")
        if (name == "table1") != (study.robot == "PaperTwoDof"):
            raise StudyError(f"study parameter {name} applies to " + ("PaperTwoDof only" if name == "table1" else "URDF robots, not PaperTwoDof"))
        return float(value)
    if name in RANGES or (name.partition(".")[0] in CONTROLLERS and name.partition(".")[2]):
        if name in RANGES[:3] and not study.paper:
            raise StudyError(f"study parameter {name} applies to the paper's 2-DOF scenario (PaperTwoDof, paper_2dof)")
        ok = isinstance(value, (list, tuple)) and len(value) == 2 and all(
            isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in value)
        if not ok or value[0] > value[1]:
            raise StudyError(f"study parameter {name} must be a range [low, high] of two finite numbers, got {value!r}")
        if name in RANGES and value[0] < 0:
            raise StudyError(f"study parameter {name} must be >= 0, got {list(value)}")
        controller, _, gain_name = name.partition(".")
        if controller in CONTROLLERS:
            if controller not in study.controllers:
                raise StudyError(f"study parameter {name} is for {controller}, which the study does not run")
            known = _gain_names(controller)
            if gain_name not in known:
                raise StudyError(f"study parameter {name}: {controller} has no numeric gain {gain_name!r} (gains: {', '.join(known)})")
        return [float(value[0]), float(value[1])]
    raise StudyError(
        f"unknown study parameter {name!r} (known: {', '.join(FRACTIONS + RANGES)}, <controller>.<gain>)"
    )


def _gain_names(controller: str) -> tuple:
    """The numeric keyword arguments of a controller's constructor (its gains)."""
    import inspect

    parameters = inspect.signature(CONTROLLERS[controller]).parameters.values()
    return tuple(p.name for p in parameters if isinstance(p.default, (int, float)) and not isinstance(p.default, bool))


@dataclass
class SweepResult:
    """The table of a study: one row (a dict) per (sample, controller), sorted."""

    study: Study
    seed: int
    columns: list
    rows: list

    def column(self, name: str, controller: str | None = None) -> np.ndarray:
        """The values of column ``name`` (float), for one controller or all rows."""
        return np.array([row[name] for row in self.rows if controller in (None, row["controller"])], dtype=float)

    def provenance(self) -> str:
        """The study and seed that made the table, as JSON (the CSV's ``#`` line, the
        Parquet file's ``adsmc sweep`` metadata)."""
        return _provenance(self.study, self.seed)

    def csv(self) -> str:
        """The table as CSV: a ``#`` line with the study and seed, a header, the rows
        (floats written exactly)."""
        out = io.StringIO()
        out.write(HEADER + self.provenance() + "\n")
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(self.columns)
        for row in self.rows:
            writer.writerow([repr(row[c]) if isinstance(row[c], float) else row[c] for c in self.columns])
        return out.getvalue()

    def failures(self) -> list:
        return [row for row in self.rows if row["error"]]


# -- one sample ------------------------------------------------------------------------


@lru_cache(maxsize=4)
def _base(robot: str):
    """The nominal model, reference, initial state and plant extras of a study's base
    scenario (cached per process)."""
    if robot in PAPER_MODELS:
        model = paper_model(robot)
        return {"model": model, "reference": paper_reference(), "q0": np.array(Q0), "v0": np.array(V0), "plant": model,
                "friction": None, "torque_limit": None}
    model = load_robot(robot)
    reference, plant, friction, torque_limit, _, _ = scenario_setup(model)
    return {"model": model, "reference": reference, "q0": None, "v0": None, "plant": plant,
            "friction": friction, "torque_limit": torque_limit}


def _body_names(model) -> list:
    return list(model.model.names[1:])


def _draw(study: Study, rng: np.random.Generator, base: dict) -> dict:
    """The sampled parameters of one sample, by column name."""
    values = {}
    for name, spec in study.parameters.items():
        if name == "table1":
            values.update(_draw_table1(spec, rng, base["reference"], study.duration))
        elif name in ("mass", "inertia"):
            for body in _body_names(base["model"]):
                values[f"{name}_{body}"] = float(rng.uniform(1 - spec, 1 + spec))
        else:
            values[name] = float(rng.uniform(*spec))
    return values


def _draw_table1(fraction: float, rng: np.random.Generator, reference, duration: float) -> dict:
    nominal, half_width = table1()
    q2 = reference.sample(np.linspace(0.0, duration, 2001))[0][:, 1]
    grid = np.linspace(q2.min() - 0.2, q2.max() + 0.2, 401)  # the range q2 sweeps, and a margin for the error
    for _ in range(REDRAWS):
        a = rng.uniform(nominal - fraction * half_width, nominal + fraction * half_width)
        model = PaperTwoDof(a, check_positive_definite=False)
        if a[5] > 0 and all(model.mass_matrix([0.0, x])[0, 0] > 0 for x in grid):
            return {f"a{i + 1}": float(x) for i, x in enumerate(a)}
    raise StudyError(f"no draw of Table 1's ±{fraction:g} in {REDRAWS} gave a positive definite M over q2 in "
                     f"[{grid[0]:.3g}, {grid[-1]:.3g}] rad")


def _plant(study: Study, base: dict, values: dict):
    if "table1" in study.parameters:
        return PaperTwoDof([values[f"a{i}"] for i in range(1, 9)])
    plant = base["plant"]
    if "mass" in study.parameters or "inertia" in study.parameters:
        bodies = _body_names(base["model"])
        plant = plant.with_inertials([values.get(f"mass_{b}", 1.0) for b in bodies],
                                     [values.get(f"inertia_{b}", 1.0) for b in bodies])
    return plant


def _controller(name: str, study: Study, base: dict, values: dict):
    gains = {key.partition(".")[2]: value for key, value in values.items() if key.partition(".")[0] == name}
    if name == "smc" and study.paper and "f_half" not in gains:  # the paper's SMC is tuned to d2's bound
        gains["f_half"] = smc_f_half(base["model"], base["reference"], study.duration)
    return CONTROLLERS[name](base["model"], **gains)


def run_sample(study: Study, seed: int, index: int) -> list:
    """The rows of sample ``index``: one per controller, with the sampled parameters,
    every metric per joint, and ``error`` (empty, or why the run failed)."""
    base = _base(study.robot)
    rng = np.random.default_rng([seed, index])
    rows = []
    try:
        values = _draw(study, rng, base)
        noise_seed = int(rng.integers(2**31))
        plant = _plant(study, base, values)
    except Exception as error:  # a sample that cannot be drawn is recorded, not fatal
        return [_row(study, index, name, {}, None, f"{type(error).__name__}: {error}") for name in study.controllers]
    for name in study.controllers:
        try:
            disturbance = None
            if study.paper:
                disturbance = paper_disturbance(plant, values.get("d1_scale", 1.0), values.get("d2_scale", 1.0),
                                                values.get("disturbance_frequency", 0.5))
            sensor = Sensor(velocity="state", position_noise=values.get("position_noise", 0.0),
                            velocity_noise=values.get("velocity_noise", 0.0), seed=noise_seed)
            result = simulate(base["model"], _controller(name, study, base, values), base["reference"], study.duration,
                              q0=base["q0"], v0=base["v0"], plant=plant, disturbance=disturbance, dt=study.dt,
                              sensor=sensor, friction=base["friction"], torque_limit=base["torque_limit"])
            rows.append(_row(study, index, name, values, result, ""))
        except Exception as error:  # one failing run is recorded in its row
            rows.append(_row(study, index, name, values, None, f"{type(error).__name__}: {error}"))
    return rows


def _row(study: Study, index: int, controller: str, values: dict, result, error: str) -> dict:
    row = {"sample": index, "controller": controller, "error": error.replace("\n", " ")}
    row.update({name: values.get(name, math.nan) for name in _parameter_columns(study)})
    metrics = result.metrics() if result is not None else {}
    for metric in METRICS:
        for j, joint in enumerate(_joint_names(study.robot)):
            row[f"{metric}_{joint}"] = float(metrics[metric][j]) if metric in metrics else math.nan
    return row


@lru_cache(maxsize=4)
def _joint_names(robot: str) -> tuple:
    return tuple(_base(robot)["model"].joint_names)


def _parameter_columns(study: Study) -> list:
    columns = []
    for name in study.parameters:
        if name == "table1":
            columns += [f"a{i}" for i in range(1, 9)]
        elif name in ("mass", "inertia"):
            columns += [f"{name}_{body}" for body in _body_names(_base(study.robot)["model"])]
        else:
            columns.append(name)
    return columns


def columns_of(study: Study) -> list:
    """The table's columns: sample, controller, error, the sampled parameters, then each
    metric per joint."""
    metrics = [f"{m}_{j}" for m in METRICS for j in _joint_names(study.robot)]
    return ["sample", "controller", "error"] + _parameter_columns(study) + metrics


# -- the study -------------------------------------------------------------------------


def _provenance(study: Study, seed: int) -> str:
    return json.dumps({"study": study.describe(), "seed": seed}, sort_keys=True)


def _read_finished(path: Path, study: Study, seed: int) -> dict:
    """Rows of the samples a previous run of the same study finished, by sample."""
    text = path.read_text(encoding="utf-8")
    first, _, body = text.partition("\n")
    if first != HEADER + _provenance(study, seed):
        raise StudyError(f"{path} holds another study or seed; choose another output or remove it")
    finished = {}
    for row in csv.DictReader(io.StringIO(body)):
        parsed = {key: (value if key in ("controller", "error") else int(value) if key == "sample" else float(value))
                  for key, value in row.items()}
        finished.setdefault(parsed["sample"], []).append(parsed)
    return {i: rows for i, rows in finished.items() if len(rows) == len(study.controllers)}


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

    out : CSV path. Written atomically every ``checkpoint`` seconds, at the end and when
        interrupted; a rerun with the same study, seed and ``out`` skips the samples it
        holds. Also writes ``<out>.png`` (the RMSE distribution per controller and joint,
        with ``plot``) and, where pyarrow is installed (extra ``parquet``),
        ``<out>.parquet``: the rows, the study and seed in its ``adsmc sweep`` metadata.
    executor : any ``concurrent.futures.Executor`` (e.g. a Dask client's
        ``get_executor()``, see :func:`dask_executor`); default: ``workers`` local
        processes (default: every core).
    """
    if not isinstance(study, Study):
        raise InputError(f"study must be an adsmc.sweep.Study, got {type(study).__name__}")
    samples, seed = integer("samples", samples, 1), integer("seed", seed, 0)
    if workers is not None:
        integer("workers", workers, 1)
    columns = columns_of(study)
    by_sample = {}
    if out is not None:
        out = Path(out)
        check_writable(out)
        if out.exists():
            by_sample = _read_finished(out, study, seed)  # all of them: rewriting the file loses none
    pending = [i for i in range(samples) if i not in by_sample]
    report = _Progress(len(pending), progress)

    def table() -> SweepResult:
        rows = [row for i in sorted(by_sample) for row in sorted(by_sample[i], key=lambda r: study.controllers.index(r["controller"]))]
        return SweepResult(study, seed, columns, rows)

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
        _write_extras(result, out, plot)
    return result


def _write_extras(result: SweepResult, out: Path, plot: bool) -> None:
    if plot:
        from .plots import plot_sweep, save_figure

        save_figure(plot_sweep(result), out.with_suffix(".png"))
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return
    table = pa.Table.from_pylist(result.rows).replace_schema_metadata({"adsmc sweep": result.provenance()})
    buffer = pa.BufferOutputStream()
    pq.write_table(table, buffer)
    write_atomic(out.with_suffix(".parquet"), buffer.getvalue().to_pybytes())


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


def summary_table(result: SweepResult) -> str:
    """Per controller and joint: the median RMSE and its 5-95 % range over the samples,
    failed runs; with adsmc and smc both run, the share of samples where ADSMC's RMSE is
    the lower (paired by sample)."""
    controllers, joints = result.study.controllers, _joint_names(result.study.robot)
    lines = [f"{'ctrl':<6} {'joint':<22} {'median RMSE':>12} {'5 %':>10} {'95 %':>10} {'failed':>7}"]
    for controller in controllers:
        failed = sum(1 for row in result.rows if row["controller"] == controller and row["error"])
        for joint in joints:
            values = result.column(f"rmse_{joint}", controller)
            values = values[np.isfinite(values)]
            low, median, high = np.percentile(values, [5, 50, 95]) if values.size else (math.nan,) * 3
            lines.append(f"{controller:<6} {joint:<22} {median:>12.4g} {low:>10.4g} {high:>10.4g} {failed:>7}")
    if "adsmc" in controllers and "smc" in controllers:
        for joint in joints:
            adsmc, smc = result.column(f"rmse_{joint}", "adsmc"), result.column(f"rmse_{joint}", "smc")
            both = np.isfinite(adsmc) & np.isfinite(smc)
            share = np.mean(adsmc[both] < smc[both]) if both.any() else math.nan
            ratio = np.median(adsmc[both] / smc[both]) if both.any() else math.nan
            lines.append(f"ADSMC below SMC on {joint}: {100 * share:.1f} % of {both.sum()} samples, median ratio {ratio:.3f}")
    return "\n".join(lines)
