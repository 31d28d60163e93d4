"""A study's table: its columns, one row per (sample, controller), written as a CSV file
with its metadata beside it (:mod:`~adsmc.studies.sweeps.metadata`) and as Parquet where
pyarrow is installed, read back to resume, and summarised.

The CSV is plain, what ``pandas.read_csv`` reads with its defaults: a header line, then
one line per row; ``sample`` an integer, ``controller`` a name, ``error`` empty (NaN to
pandas) or why the run failed, ``flags`` empty or what the run did beyond its limits
(:mod:`adsmc.sim.verdicts`), every other column a float written exactly (its shortest
repr): ``nan`` where a run failed or a metric does not apply (no observer, a joint that
does not move), ``inf`` for a settling time never reached.
"""

from __future__ import annotations

import csv
import importlib.util
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...checks import shown
from ...errors import StudyError
from ...io import read_input, write_atomic
from ...optional import require
from .metadata import FORMAT, LEFT, fingerprint, metadata_path, metadata_text, read_metadata
from .study import Study
from ...sim.verdicts import flags_of, flags_text

__all__ = ["METRICS", "Columns", "SweepResult", "parquet_available", "read_finished", "sorted_rows", "summary_table",
           "write_parquet", "write_table"]

METRICS = ("rmse", "mse", "max_error", "settling_time", "rms_torque", "chattering", "observer_error_rms", "position_excess",
           "velocity_excess", "saturation")
#: the columns of text before the numbers: the sample, the controller, why the run
#: failed, and what was flagged (:mod:`adsmc.sim.verdicts`), empty where nothing was
TEXT = ("sample", "controller", "error", "flags")
_EARLIER = b"# adsmc sweep "  # the first line of an earlier release's table: its study and seed


class Columns:
    """The columns of ``study``'s table on ``robot`` (the base scenario's model): sample,
    controller, error, the sampled parameters, then each metric per joint; ``units`` each
    joint's position unit (rad or m: its metrics are in rad or m, N·m or N)."""

    def __init__(self, study: Study, robot):
        self.study, self.joints, self.units = study, tuple(robot.joint_names), tuple(robot.joint_units)
        self.parameters = []
        for name in study.parameters:
            if name == "table1":
                self.parameters += [f"a{i}" for i in range(1, 9)]
            elif name in ("mass", "inertia"):
                self.parameters += [f"{name}_{body}" for body in robot.body_names]
            else:
                self.parameters.append(name)
        self.names = list(TEXT) + self.parameters + [f"{metric}_{joint}" for metric in METRICS for joint in self.joints]

    def row(self, index: int, controller: str, values: dict, result, error: str) -> dict:
        """The row of one run: ``result`` (None if it failed, then ``error`` says why; a
        run strict mode failed for its flags keeps its metrics)."""
        metrics = result.metrics() if result is not None else {}
        flags = flags_text(flags_of(result, metrics)) if result is not None else ""
        row = {"sample": index, "controller": controller, "error": error.replace("\n", " "), "flags": flags}
        row.update({name: values.get(name, math.nan) for name in self.parameters})
        for metric in METRICS:
            for j, joint in enumerate(self.joints):
                row[f"{metric}_{joint}"] = float(metrics[metric][j]) if metric in metrics else math.nan
        return row


@dataclass
class SweepResult:
    """The table of a study: one row (a dict) per (sample, controller), sorted;
    ``columns`` their names, ``joint_names`` the robot's joints (by default read off the
    ``rmse_<joint>`` columns), ``metadata`` what made it (:func:`record`; by default the
    study and the seed alone)."""

    study: Study
    seed: int
    columns: list
    rows: list
    joint_names: tuple = ()
    metadata: dict | None = None

    def __post_init__(self):
        if not self.joint_names:
            self.joint_names = tuple(name[len("rmse_"):] for name in self.columns if name.startswith("rmse_"))
        if self.metadata is None:
            self.metadata = {"format": FORMAT, "study": self.study.describe(), "seed": int(self.seed)}

    @property
    def joint_units(self) -> tuple:
        """Each joint's position unit, rad or m, as the metadata records it (rad where it
        records none): its metrics are in rad or m, N·m or N."""
        units = self.metadata.get("units", {})
        return tuple(units.get(joint, "rad") for joint in self.joint_names)

    def column(self, name: str, controller: str | None = None) -> np.ndarray:
        """The values of column ``name`` (float), for one controller or all rows."""
        return np.array([row[name] for row in self.rows if controller in (None, row["controller"])], dtype=float)

    def csv(self) -> str:
        """The table as CSV (module doc): a header, the rows, floats written exactly."""
        out = io.StringIO()
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(self.columns)
        for row in self.rows:
            writer.writerow([repr(row[c]) if isinstance(row[c], float) else row[c] for c in self.columns])
        return out.getvalue()

    def to_dataframe(self):
        """The table as a pandas DataFrame (the extra ``pandas``): what ``pandas.read_csv``
        reads from its CSV with its defaults, ``error`` NaN where the run succeeded.

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        MissingDependencyError
            pandas is not installed.
        """
        pandas = require("pandas", "pandas", "SweepResult.to_dataframe")
        rows = [{**row, "error": row["error"] or math.nan, "flags": row["flags"] or math.nan} for row in self.rows]
        return pandas.DataFrame(rows, columns=self.columns)

    def failures(self) -> list:
        """The rows of runs that failed."""
        return [row for row in self.rows if row["error"]]

    def plot(self):
        """The RMSE distribution per controller and joint (:func:`adsmc.plots.plot_sweep`).

        Returns
        -------
        matplotlib.figure.Figure
        """
        from ...plots import plot_sweep

        return plot_sweep(self)


def write_table(out: Path, result: SweepResult, before: dict | None, last: bool = False) -> dict:
    """Write ``result``'s CSV to ``out`` and its metadata beside it, in the order that
    keeps them matched (:mod:`~adsmc.studies.sweeps.metadata`): if the table changes, the
    metadata naming it and ``before`` (the :func:`fingerprint` of the table ``out`` holds
    now), then the table; then, with ``last`` or if nothing changed, the metadata naming
    the table alone. Return the table's fingerprint."""
    data = result.csv().encode("utf-8")
    now, metadata = fingerprint(data), metadata_path(out)
    if now != before:
        write_atomic(metadata, metadata_text(result.metadata, now, before))
        write_atomic(out, data)
    if last or now == before:
        write_atomic(metadata, metadata_text(result.metadata, now, None))
    return now


class _BadLine(Exception):
    """Line ``number`` of a table breaks its format (``reason``)."""

    def __init__(self, number: int, reason: str):
        super().__init__(number, reason)
        self.number, self.reason = number, reason


def _number(text: str) -> float:
    """A number exactly as the table writes it: the shortest repr of a float (``0.1``,
    ``1e-05``, ``inf``, ``nan``); nothing else Python's float() accepts (white space,
    underscores, other digits, ``1E5``, ``Infinity``, ``1e999``)."""
    value = float(text)
    if repr(value) != text:
        raise ValueError(text)
    return value


def _text(data: bytes) -> str:
    """The table's bytes as text: UTF-8, without NUL bytes."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise _BadLine(1 + data[: error.start].count(b"\n"), "not UTF-8 text") from None
    for character, what in (("\0", "a NUL byte, which no table holds"),
                            ("\r", "a carriage return: a sweep ends its lines with \\n")):
        if character in text:
            raise _BadLine(1 + text[: text.index(character)].count("\n"), what)
    return text


def _rows(text: str, study: Study, samples: int, names: list, expected_parameters) -> dict:
    reader = csv.reader(io.StringIO(text, newline=""), strict=True)
    by_sample, lines = {}, {}
    try:
        header = next(reader, None)
        if header != names:
            got = ", ".join(name if name.isprintable() else repr(name) for name in header or ["none"])
            raise _BadLine(1, f"expected the columns {', '.join(names)}; got {got}")
        for fields in reader:
            number = reader.line_num
            if len(fields) != len(names):
                raise _BadLine(number, f"expected {len(names)} fields, got {len(fields)}")
            row = dict(zip(names, fields))
            index = row["sample"]
            if not (index.isascii() and index.isdecimal() and str(int(index)) == index and int(index) < samples):
                raise _BadLine(number, f"the sample must be an integer in [0, {samples}) (--samples {samples}), got {shown(index)}")
            index = row["sample"] = int(index)
            if row["controller"] not in study.controllers:
                raise _BadLine(number, f"the controller must be one of {', '.join(study.controllers)}, got {shown(row['controller'])}")
            for name in names[len(TEXT):]:
                try:
                    row[name] = _number(row[name])
                except ValueError:
                    raise _BadLine(number, f"column {name} must be a number, got {shown(row[name])}") from None
            if any(r["controller"] == row["controller"] for r in by_sample.get(index, [])):
                raise _BadLine(number, f"sample {index} of {row['controller']} is there twice (line {lines[index]} too)")
            expected = expected_parameters(index)
            wrong = next((name for name in expected if repr(row[name]) != repr(expected[name])), None)
            if wrong is not None:
                raise _BadLine(number, f"sample {index}'s {wrong} = {shown(row[wrong])} is not the {shown(expected[wrong])} "
                               f"the seed draws for it")
            by_sample.setdefault(index, []).append(row)
            lines.setdefault(index, number)
    except csv.Error as error:
        raise _BadLine(reader.line_num, f"not CSV: {error}") from None
    for index, rows in by_sample.items():
        if len(rows) != len(study.controllers):
            raise _BadLine(lines[index], f"sample {index} has rows for {', '.join(r['controller'] for r in rows)} "
                           f"only (the study runs {', '.join(study.controllers)})")
    return by_sample


def sorted_rows(by_sample: dict, study: Study) -> list:
    """The rows in the table's order: by sample, then in the study's controller order."""
    return [row for i in sorted(by_sample) for row in sorted(by_sample[i], key=lambda r: study.controllers.index(r["controller"]))]


def _written_so(text: str, written: str) -> None:
    """Refuse a table that holds the right rows but is not written as a sweep writes it
    (line ends, quoting, spacing, order, the last line break): only the sweep's own
    tables are resumed."""
    if text == written:
        return
    ours, theirs = written.split("\n"), text.split("\n")
    line = next((n for n, (a, b) in enumerate(zip(ours, theirs), 1) if a != b), min(len(ours), len(theirs)))
    raise _BadLine(line, "not written as a sweep writes its tables (line ends, quoting, spacing or order)")


def read_finished(path: Path, metadata: Path, study: Study, samples: int, expected: dict, expected_parameters):
    """The rows of the samples a previous run of the same study finished, by sample, and
    the :func:`fingerprint` of the table, after checking it all. The metadata: the JSON
    a sweep writes, of the record ``expected`` (:func:`record`: the same study, seed,
    plant, gains, versions, columns). The table: the columns, on every line the field
    count, a sample in [0, ``samples``), one of the study's controllers, numbers where
    numbers go, the parameters the seed draws for the sample (``expected_parameters(index)``,
    a dict), no (sample, controller) twice, every sample complete, written as a sweep
    writes it, and the very table the metadata names. The files are only read.

    Raises
    ------
    StudyError
        One line naming the file, the first bad line or what differs, and what is wrong.
    """
    data = read_input(path, "the table", StudyError)
    if data.startswith(_EARLIER):
        raise StudyError(f"{path}: a table of an earlier adsmc release (its study on a first line '# adsmc sweep ...'), "
                         f"which this release does not resume: it keeps the study in {metadata.name} beside the table; "
                         "the file is left as it is (choose another output, or remove it to start again)")
    recorded = read_metadata(metadata, path, expected)
    try:
        text = _text(data)
        by_sample = _rows(text, study, samples, expected["columns"], expected_parameters)
        _written_so(text, SweepResult(study, expected["seed"], expected["columns"], sorted_rows(by_sample, study)).csv())
    except _BadLine as bad:
        raise StudyError(f"{path}, line {bad.number}: {bad.reason}; {LEFT}") from None
    found = fingerprint(data)
    if found not in (recorded["csv"], recorded["csv_before"]):
        named = recorded["csv"]
        raise StudyError(f"{path}: not the table {metadata.name} names ({named['rows']} rows, {named['bytes']} bytes, "
                         f"SHA-256 {named['sha256'][:12]}...; this file: {found['rows']} rows, {found['bytes']} bytes, "
                         f"SHA-256 {found['sha256'][:12]}...): edited, truncated or replaced after the sweep wrote it; "
                         f"{LEFT}")
    return by_sample, found


def parquet_available() -> bool:
    """Whether pyarrow (extra ``parquet``) is installed, so a table is also written as Parquet."""
    return importlib.util.find_spec("pyarrow") is not None


def write_parquet(result: SweepResult, path: Path) -> bool:
    """Write the table as Parquet if pyarrow is installed (sample int64, controller and
    error strings, the error null where the run succeeded, the rest float64; the
    metadata as JSON in its schema metadata ``adsmc``); return whether it was written."""
    if not parquet_available():
        return False
    import pyarrow as pa
    import pyarrow.parquet as pq

    types = {"sample": pa.int64(), "controller": pa.string(), "error": pa.string(), "flags": pa.string()}
    schema = pa.schema([(name, types.get(name, pa.float64())) for name in result.columns],
                       metadata={"adsmc": json.dumps(result.metadata, sort_keys=True)})
    table = pa.Table.from_pylist([{**row, "error": row["error"] or None, "flags": row["flags"] or None} for row in result.rows],
                                 schema=schema)
    buffer = pa.BufferOutputStream()
    pq.write_table(table, buffer)
    write_atomic(path, buffer.getvalue().to_pybytes())
    return True


def summary_table(result: SweepResult) -> str:
    """Per controller and joint: the median RMSE and its 5-95 % range over the samples,
    failed runs and flagged ones (:mod:`adsmc.sim.verdicts`; under strict mode a flagged
    run is a failed one too); with adsmc and smc both run, the share of samples where
    ADSMC's RMSE is the lower (paired by sample)."""
    controllers, joints = result.study.controllers, result.joint_names
    lines = [f"{'ctrl':<6} {'joint':<22} {'median RMSE':>12} {'5 %':>10} {'95 %':>10} {'failed':>7} {'flagged':>8}  unit"]
    for controller in controllers:
        failed = sum(1 for row in result.rows if row["controller"] == controller and row["error"])
        flagged = sum(1 for row in result.rows if row["controller"] == controller and row["flags"])
        for joint, unit in zip(joints, result.joint_units):
            values = result.column(f"rmse_{joint}", controller)
            values = values[np.isfinite(values)]
            low, median, high = np.percentile(values, [5, 50, 95]) if values.size else (math.nan,) * 3
            lines.append(f"{controller:<6} {joint:<22} {median:>12.4g} {low:>10.4g} {high:>10.4g} {failed:>7} {flagged:>8}  {unit}")
    if "adsmc" in controllers and "smc" in controllers:
        for joint in joints:
            adsmc, smc = result.column(f"rmse_{joint}", "adsmc"), result.column(f"rmse_{joint}", "smc")
            both = np.isfinite(adsmc) & np.isfinite(smc)
            share = np.mean(adsmc[both] < smc[both]) if both.any() else math.nan
            ratio = np.median(adsmc[both] / smc[both]) if both.any() else math.nan
            lines.append(f"ADSMC below SMC on {joint}: {100 * share:.1f} % of {both.sum()} samples, median ratio {ratio:.3f}")
    return "\n".join(lines)
