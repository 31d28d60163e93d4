"""A study's table: its columns, one row per (sample, controller), written as CSV (and
Parquet where pyarrow is installed), read back to resume, and summarised."""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import StudyError
from ...io import write_atomic
from .study import Study

__all__ = ["HEADER", "METRICS", "Columns", "SweepResult", "provenance", "read_finished", "summary_table", "write_parquet"]

METRICS = ("rmse", "mse", "max_error", "settling_time", "rms_torque", "chattering", "observer_error_rms")
#: the first line of the CSV starts so, followed by :func:`provenance`
HEADER = "# adsmc sweep "


class Columns:
    """The columns of ``study``'s table on ``robot`` (the base scenario's model): sample,
    controller, error, the sampled parameters, then each metric per joint."""

    def __init__(self, study: Study, robot):
        self.study, self.joints = study, tuple(robot.joint_names)
        self.parameters = []
        for name in study.parameters:
            if name == "table1":
                self.parameters += [f"a{i}" for i in range(1, 9)]
            elif name in ("mass", "inertia"):
                self.parameters += [f"{name}_{body}" for body in robot.model.names[1:]]
            else:
                self.parameters.append(name)
        self.names = ["sample", "controller", "error"] + self.parameters + [
            f"{metric}_{joint}" for metric in METRICS for joint in self.joints]

    def row(self, index: int, controller: str, values: dict, result, error: str) -> dict:
        """The row of one run: ``result`` (None if it failed, then ``error`` says why)."""
        row = {"sample": index, "controller": controller, "error": error.replace("\n", " ")}
        row.update({name: values.get(name, math.nan) for name in self.parameters})
        metrics = result.metrics() if result is not None else {}
        for metric in METRICS:
            for j, joint in enumerate(self.joints):
                row[f"{metric}_{joint}"] = float(metrics[metric][j]) if metric in metrics else math.nan
        return row


def provenance(study: Study, seed: int) -> str:
    """The study and seed that make a table, as JSON."""
    return json.dumps({"study": study.describe(), "seed": seed}, sort_keys=True)


@dataclass
class SweepResult:
    """The table of a study: one row (a dict) per (sample, controller), sorted;
    ``columns`` their names, ``joint_names`` the robot's joints (by default read off the
    ``rmse_<joint>`` columns)."""

    study: Study
    seed: int
    columns: list
    rows: list
    joint_names: tuple = ()

    def __post_init__(self):
        if not self.joint_names:
            self.joint_names = tuple(name[len("rmse_"):] for name in self.columns if name.startswith("rmse_"))

    def column(self, name: str, controller: str | None = None) -> np.ndarray:
        """The values of column ``name`` (float), for one controller or all rows."""
        return np.array([row[name] for row in self.rows if controller in (None, row["controller"])], dtype=float)

    def provenance(self) -> str:
        """The study and seed that made the table, as JSON (the CSV's ``#`` line, the
        Parquet file's ``adsmc sweep`` metadata)."""
        return provenance(self.study, self.seed)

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


def read_finished(path: Path, study: Study, seed: int) -> dict:
    """Rows of the samples a previous run of the same study finished, by sample."""
    text = path.read_text(encoding="utf-8")
    first, _, body = text.partition("\n")
    try:  # compared as data: a table written with duration = 2 is the study of duration 2.0
        same = first.startswith(HEADER) and json.loads(first[len(HEADER):]) == json.loads(provenance(study, seed))
    except ValueError:
        same = False
    if not same:
        raise StudyError(f"{path} holds another study or seed; choose another output or remove it")
    finished = {}
    for row in csv.DictReader(io.StringIO(body)):
        parsed = {key: (value if key in ("controller", "error") else int(value) if key == "sample" else float(value))
                  for key, value in row.items()}
        finished.setdefault(parsed["sample"], []).append(parsed)
    return {i: rows for i, rows in finished.items() if len(rows) == len(study.controllers)}


def write_parquet(result: SweepResult, path: Path) -> bool:
    """Write the table as Parquet (the study and seed in its ``adsmc sweep`` schema
    metadata) if pyarrow is installed; return whether it was written."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return False
    table = pa.Table.from_pylist(result.rows).replace_schema_metadata({"adsmc sweep": result.provenance()})
    buffer = pa.BufferOutputStream()
    pq.write_table(table, buffer)
    write_atomic(path, buffer.getvalue().to_pybytes())
    return True


def summary_table(result: SweepResult) -> str:
    """Per controller and joint: the median RMSE and its 5-95 % range over the samples,
    failed runs; with adsmc and smc both run, the share of samples where ADSMC's RMSE is
    the lower (paired by sample)."""
    controllers, joints = result.study.controllers, result.joint_names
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
