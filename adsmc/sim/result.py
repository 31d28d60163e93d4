"""The record of one closed-loop run, and its file: :meth:`Result.save` writes one
NumPy ``.npz`` archive (the arrays, and the names, settings and ``info`` as JSON),
:func:`load_result` reads it back, with no pickled objects in either direction."""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..dynamics.base import UNITS
from ..checks import shown
from ..errors import InputError
from ..io import check_writable, json_ready, read_input, write_atomic
from ..optional import require
from .metrics import metrics
from .verdicts import flags_of

__all__ = ["Result", "load_result"]

#: the arrays of a Result, in its file; the optional ones (no observer) may be absent
ARRAYS = ("t", "q", "v", "tau", "q_d", "v_d", "e", "d_hat", "d_true", "gamma_hat", "q_d_offset")
OPTIONAL = ("d_hat", "d_true", "gamma_hat")
#: the joints' limits a run was judged by, one value per joint (absent in a file saved before)
LIMITS = ("lower_limit", "upper_limit", "velocity_limit", "effort_limit")
#: what prefixes each of a Result's extras in its file
EXTRA = "extra:"
#: the other fields, stored as JSON
FIELDS = ("joint_names", "robot", "controller", "mode", "dt", "info", "joint_units")
#: what marks a file as a saved Result
KIND = "adsmc result 1"


@dataclass
class Result:
    """A recorded run, one row per recorded sample (every ``record_every`` steps).

    t [s]; q, q_d (nq columns); v, v_d [rad/s]; e = q (-) q_d [rad], q_d_offset =
    q_d (-) neutral [rad] and tau [N·m] (nv columns); d_hat, d_true [rad/s^2] and
    gamma_hat [1/s] where the controller has an observer (else None). On a prismatic
    joint (``joint_units`` "m" rather than "rad") read m, m/s, N and m/s^2.

    ``lower_limit``, ``upper_limit`` [rad, m; a joint's position (-) neutral, ±inf for a
    continuous joint], ``velocity_limit`` and ``effort_limit`` (the actuators' where the
    run had them, else the model's; 0 or inf: none), one per joint: the limits the run
    is judged by (:attr:`flags`); None in a run saved before they were kept.

    ``extras``: what else the run recorded, by name, one row per sample: a controller's
    signals (its ``signal_names``) and what the reference says of the motion (a
    task-space reference's frame error, :mod:`adsmc.sim.cartesian`).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    q_d: np.ndarray
    v_d: np.ndarray
    e: np.ndarray
    d_hat: np.ndarray | None
    d_true: np.ndarray | None
    gamma_hat: np.ndarray | None
    q_d_offset: np.ndarray
    joint_names: tuple[str, ...]
    robot: str
    controller: str
    mode: str
    dt: float
    info: dict = field(default_factory=dict)
    joint_units: tuple[str, ...] = ()
    lower_limit: np.ndarray | None = None
    upper_limit: np.ndarray | None = None
    velocity_limit: np.ndarray | None = None
    effort_limit: np.ndarray | None = None
    extras: dict = field(default_factory=dict)

    def __post_init__(self):
        self.joint_units = tuple(self.joint_units) or ("rad",) * len(self.joint_names)

    @property
    def flags(self) -> list:
        """What this run did beyond its limits (:mod:`adsmc.sim.verdicts`): one
        :class:`~adsmc.sim.verdicts.Flag` per metric and joint, empty for a run within them."""
        return flags_of(self)

    @property
    def flagged(self) -> bool:
        """True if the run left its limits or saturated (:attr:`flags`)."""
        return bool(self.flags)

    def units(self, quantity: str) -> tuple[str, ...]:
        """The unit of ``quantity`` ("position", "velocity", "acceleration", "effort") on
        each joint: rad or m, N·m or N, ... (:data:`adsmc.dynamics.base.UNITS`)."""
        return tuple(UNITS[unit][quantity] for unit in self.joint_units)

    def metrics(self, band=0.04, after: float = 0.0) -> dict:
        """Per-joint metrics (see :func:`adsmc.sim.metrics.metrics`).

        Returns
        -------
        dict of str to numpy.ndarray
            ``rmse``, ``mse``, ``max_error``, ``settling_time``, ``rms_torque``,
            ``chattering``, ``observer_error_rms``, ``position_excess``,
            ``velocity_excess``, ``saturation``, one value per joint.

        Raises
        ------
        InputError
            ``band`` or ``after`` leaves nothing to measure.
        """
        return metrics(self, band=band, after=after)

    def to_dataframe(self):
        """The run as a table, one row per recorded sample (pandas: the extra ``pandas``).

        Columns: ``t`` [s]; per joint ``q_<joint>``, ``v_<joint>``, ``tau_<joint>``,
        ``q_d_<joint>``, ``v_d_<joint>``, ``e_<joint>`` and, with an observer,
        ``d_hat_<joint>``, ``d_true_<joint>`` and ``gamma_hat``; each of :attr:`extras`,
        ``<name>`` for a number per sample, else ``<name>_<joint>`` (or ``<name>_0``,
        ...). A configuration with more coordinates than joints (a continuous joint's cos
        and sin) has ``q_0``, ``q_1``, ... and ``q_d_0``, ... instead.

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        MissingDependencyError
            pandas is not installed.
        """
        pandas = require("pandas", "pandas", "Result.to_dataframe")
        columns = {"t": self.t}
        for name in ("q", "v", "tau", "q_d", "v_d", "e", "d_hat", "d_true"):
            values = getattr(self, name)
            if values is not None:
                labels = self.joint_names if values.shape[1] == len(self.joint_names) else range(values.shape[1])
                columns.update({f"{name}_{label}": values[:, i] for i, label in enumerate(labels)})
        if self.gamma_hat is not None:
            columns["gamma_hat"] = self.gamma_hat
        for name, values in self.extras.items():
            flat = values.reshape(len(self.t), -1)
            labels = [""] if values.ndim == 1 else self.joint_names if flat.shape[1] == len(self.joint_names) else range(flat.shape[1])
            columns.update({f"{name}_{label}" if values.ndim > 1 else name: flat[:, i] for i, label in enumerate(labels)})
        return pandas.DataFrame(columns)

    def save(self, path):
        """Write this run to ``path`` (a NumPy ``.npz`` archive, module doc), atomically;
        :func:`load_result` reads it back. Non-finite numbers in ``info`` are stored as
        the text ``"inf"``, ``"-inf"`` or ``"nan"`` (:func:`adsmc.io.json_ready`).

        Returns
        -------
        pathlib.Path
            The file written.

        Raises
        ------
        OutputError
            ``path`` cannot be written (checked before anything is).
        """
        check_writable(path)
        meta = json.dumps({"kind": KIND, **json_ready({name: getattr(self, name) for name in FIELDS})})
        arrays = {name: getattr(self, name) for name in ARRAYS + LIMITS if getattr(self, name) is not None}
        arrays.update({EXTRA + name: values for name, values in self.extras.items()})
        buffer = io.BytesIO()
        np.savez_compressed(buffer, meta=np.frombuffer(meta.encode(), dtype=np.uint8), **arrays)
        return write_atomic(path, buffer.getvalue())

    def plot(self, zoom=None, joints=None):
        """The paper's Figures 3-4 for this run (see :func:`adsmc.plots.plot_result`):
        ``joints`` the joints to draw (names or indices; default all).

        Returns
        -------
        matplotlib.figure.Figure
        """
        from ..plots import plot_result  # matplotlib loads only when a figure is drawn

        return plot_result(self, zoom=zoom, joints=joints)


def load_result(path) -> Result:
    """The Result that :meth:`Result.save` wrote to ``path``, every part checked against
    the others: the metadata's kinds, one joint unit per distinct joint name, every array
    a finite float array of its shape -- rows of one length, times increasing, q and q_d
    of one width at least the joints', the per-joint columns and limits one per joint
    name, the limits ordered (a run's :attr:`Result.flags` are judged by them, and a
    Result saved without them has none).

    Raises
    ------
    InputError
        ``path`` is missing, not a regular file, or not a saved Result (the message
        says which part is wrong).
    """
    data = read_input(Path(path), "result file", InputError)
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as archive:
            meta = json.loads(bytes(archive["meta"]).decode())
            arrays = {name: archive[name] if name in archive.files else None for name in ARRAYS + LIMITS}
            extras = {name[len(EXTRA):]: archive[name] for name in archive.files if name.startswith(EXTRA)}
    except Exception as error:  # whatever a damaged archive makes numpy, zipfile or zlib raise: not a saved Result
        raise InputError(f"{path} is not a saved adsmc Result: {' '.join(str(error).split())[:200] or type(error).__name__}"
                         ) from None

    def refused(why: str) -> InputError:
        return InputError(f"{path} is not a saved adsmc Result: {why}")

    if isinstance(meta, dict) and isinstance(meta.get("joint_names"), list):  # a file saved before units were kept: rad
        meta.setdefault("joint_units", ["rad"] * len(meta["joint_names"]))
    if not isinstance(meta, dict) or meta.get("kind") != KIND or any(name not in meta for name in FIELDS):
        raise InputError(f"{path} is not a saved adsmc Result (its metadata is not {shown(KIND)} with {', '.join(FIELDS)})")
    names, units = meta["joint_names"], meta["joint_units"]
    if not isinstance(names, list) or not names or not all(isinstance(name, str) for name in names):
        raise refused("its joint_names are not a list of names")
    if len(set(names)) != len(names):
        raise refused(f"its joint_names name a joint twice: {shown(names)}")
    if not isinstance(units, list) or len(units) != len(names) or not all(isinstance(unit, str) and unit in UNITS for unit in units):
        raise refused(f"its joint_units are not one of {', '.join(UNITS)} per joint")
    for name, kind in (("robot", str), ("controller", str), ("mode", str), ("info", dict)):
        if not isinstance(meta[name], kind):
            raise refused(f"its {name} is not a {kind.__name__}")
    if isinstance(meta["dt"], bool) or not isinstance(meta["dt"], (int, float)) or not 0 < meta["dt"] < float("inf"):
        raise refused(f"its dt is not a number > 0 [s], got {shown(meta['dt'])}")
    missing = [name for name in ARRAYS if arrays[name] is None and name not in OPTIONAL]
    if missing:
        raise refused(f"it lacks {', '.join(missing)}")
    observed = [arrays[name] is not None for name in OPTIONAL]
    if any(observed) and not all(observed):
        raise refused(f"it has some of {', '.join(OPTIONAL)} (an observer's record) but not all")
    present = [name for name in ARRAYS + LIMITS if arrays[name] is not None]
    if not all(arrays[name].dtype.kind == "f" for name in present):
        raise refused("its arrays are not float arrays")
    n, rows = len(names), arrays["t"].shape[0] if arrays["t"].ndim == 1 else -1
    nq = arrays["q"].shape[1] if arrays["q"].ndim == 2 else -1
    shapes = {"t": (rows,), "gamma_hat": (rows,), "q": (rows, nq), "q_d": (rows, nq),
              **{name: (rows, n) for name in ("v", "tau", "v_d", "e", "d_hat", "d_true", "q_d_offset")},
              **{name: (n,) for name in LIMITS}}
    wrong = "q" if 0 <= nq < n else next((name for name in present if arrays[name].shape != shapes[name]), None)
    if rows < 1 or wrong is not None:
        what = f"{wrong} has shape {arrays[wrong].shape}" if wrong else f"t has shape {arrays['t'].shape}"
        raise refused(f"its arrays do not fit one another ({what}; {n} joints)")
    limits = [arrays[name] is not None for name in LIMITS]
    if any(limits) and not all(limits):
        raise refused(f"it has some of {', '.join(LIMITS)} but not all")
    if not all(np.isfinite(arrays[name]).all() for name in ARRAYS if arrays[name] is not None) or any(
            np.isnan(arrays[name]).any() for name in LIMITS if arrays[name] is not None):
        raise refused("its arrays hold numbers that are not finite")
    if rows > 1 and not np.all(np.diff(arrays["t"]) > 0):
        raise refused("its times t do not increase")
    if all(limits) and (np.any(arrays["lower_limit"] > arrays["upper_limit"]) or np.any(arrays["lower_limit"] == np.inf)
                        or np.any(arrays["upper_limit"] == -np.inf)
                        or any(np.any(arrays[name] < 0) for name in ("velocity_limit", "effort_limit"))):
        raise refused("its limits are not limits (a lower one above its upper one, or a negative velocity or effort "
                      "limit)")
    for name, values in extras.items():
        if values.dtype.kind != "f" or values.ndim < 1 or values.shape[0] != rows:
            raise refused(f"its extra {shown(name)} is not a float array of one row per sample (shape {values.shape})")
    meta["joint_names"], meta["joint_units"] = tuple(names), tuple(units)
    return Result(**arrays, **{name: meta[name] for name in FIELDS}, extras=extras)
