"""Figures (matplotlib): the paper's Figures 3 (tracking and tracking error) and 4
(control torque with a zoomed inset of the start, and the lumped disturbance against its
estimate) for any run, one column per joint, and a task-space reference's frame error
below them; every controller of a scenario on the same axes; and the RMSE distribution
of a study.

The functions draw on what they are given (a Result, a SweepResult) and import nothing
of the simulation or the studies; they leave matplotlib's backend to the user (the
command line chooses Agg). Every text they draw is drawn as given (:data:`PLAIN`): names
come from robot files and URDFs, and matplotlib parses a text with two ``$`` as mathtext,
and fails on most; only matplotlib's own tick numbers use it (the decades of a log axis).
"""

from __future__ import annotations

import io
import textwrap
from numbers import Integral

import matplotlib.pyplot as plt
from matplotlib.ticker import NullFormatter
import numpy as np

from .dynamics.base import UNITS
from .errors import InputError
from .io import write_atomic

__all__ = ["joint_indices", "plot_comparison", "plot_result", "plot_sweep", "save_figure"]

#: joints side by side in a comparison figure; more wrap onto further rows
COLUMNS = 4
#: the part of a run whose transient does not set a comparison's torque and D scales
TRANSIENT = 0.05
#: the properties of every text drawn: the text itself, not mathtext; kept by each Text,
#: so they hold whenever and however the figure is drawn
PLAIN = {"parse_math": False, "usetex": False}


def plot_result(result, zoom=None, joints=None):
    """Figure of ``result``: rows q and q_d, e, tau (with an inset over ``zoom`` = (t0, t1)
    [s], default the first 5 % of the run) and, with an observer, D and D_hat; the
    torque and D axes scaled to the run after its first :data:`TRANSIENT` (the inset,
    in the room left above the data, shows the start); each in its joint's unit (rad, N·m, rad/s²; m, N, m/s² on a prismatic joint). ``joints``:
    the joints to draw (names or indices; default all), :data:`COLUMNS` side by side,
    more wrapping onto further rows. A run that tracked a task-space reference
    (``result.extras`` has ``frame_position_error``, :mod:`adsmc.sim.cartesian`) has a
    panel below, the figure's width: the frame's position error |p_d - p| [m] over time
    and, with orientations, the rotation error's angle [rad] on a second axis. Returns
    the matplotlib Figure."""
    picked = joint_indices(result, joints)
    quantities = ["q", "e", "tau"] + (["D"] if result.d_hat is not None else [])
    framed = "frame_position_error" in result.extras
    figure, cells, below = _grid(result, picked, quantities, height=2.1, below=int(framed))
    t = result.t
    zoom = (t[0], t[0] + 0.05 * (t[-1] - t[0])) if zoom is None else zoom
    window = (t >= zoom[0]) & (t <= zoom[1])
    steady = t >= t[0] + TRANSIENT * (t[-1] - t[0])
    for rows, j in zip(cells, picked):
        rows[0].plot(t, result.q_d_offset[:, j], "k--", linewidth=1, label="q_d")
        rows[0].plot(t, result.q_d_offset[:, j] + result.e[:, j], linewidth=1, label="q")
        rows[1].plot(t, result.e[:, j], linewidth=1)
        rows[2].plot(t, result.tau[:, j], linewidth=0.8)
        inset = rows[2].inset_axes([0.55, 0.55, 0.42, 0.4])
        inset.plot(t[window], result.tau[window, j], linewidth=0.8)
        inset.set_title(f"tau, t ≤ {zoom[1]:.3g} s", fontsize=6, pad=2, **PLAIN)
        inset.tick_params(labelsize=6)
        _scale_to(rows[2], [result.tau[steady, j]], room_above=0.5)  # the inset shows the start, above the data
        if result.d_hat is not None:
            rows[3].plot(t, result.d_true[:, j], "k--", linewidth=1, label="D")
            rows[3].plot(t, result.d_hat[:, j], linewidth=1, label="D_hat")
            _scale_to(rows[3], [result.d_true[steady, j], result.d_hat[steady, j]])
    _legend(cells[0][0])
    if result.d_hat is not None:
        _legend(cells[0][3])
    if framed:
        _frame_panel(below[0], t, result.extras)
    figure.suptitle(f"{result.controller} on {result.robot} ({result.mode})", fontsize=10, **PLAIN)
    figure.tight_layout(rect=(0, 0, 1, _below_title(figure)))
    return figure


def joint_indices(result, joints) -> list:
    """The columns of ``joints`` (names or indices into ``result.joint_names``; None: all).

    Raises
    ------
    InputError
        An unknown name, an index out of range, a repeated joint, or none at all.
    """
    names = result.joint_names
    if joints is None:
        return list(range(len(names)))
    if isinstance(joints, (str, Integral)) or not isinstance(joints, (list, tuple, np.ndarray)) or not all(
            isinstance(j, (str, Integral)) and not isinstance(j, (bool, np.bool_)) for j in joints):
        raise InputError(f"joints must be a list of joint names or indices, got {joints!r}")
    picked = [names.index(j) if isinstance(j, str) and j in names else j for j in joints]
    if not picked or len(set(picked)) != len(picked) or any(not isinstance(j, Integral) or not 0 <= j < len(names) for j in picked):
        raise InputError(f"joints must name some of {', '.join(names)} once each (or their indices 0-{len(names) - 1}), "
                         f"got {list(joints)!r}")
    return [int(j) for j in picked]


#: a quantity's name on a figure's axis and the kind of its unit (:data:`UNITS`)
_QUANTITIES = {"q": ("q", "position"), "e": ("e", "position"), "|e|": ("|e|", "position"), "tau": ("tau", "effort"),
               "D": ("D, D_hat", "acceleration")}


def _grid(result, picked: list, quantities: list, height: float, below: int = 0):
    """A figure of one column per picked joint (:data:`COLUMNS` at most side by side, the
    rest wrapping onto further rows), one row per quantity, titled by joint and each axis
    labelled in its joint's unit, and ``below`` panels the figure's width under them;
    returns it, each joint's column of axes and the panels. Empty cells are hidden."""
    count = len(picked)
    columns, blocks = min(count, COLUMNS), -(-count // COLUMNS)
    grid_rows = len(quantities) * blocks
    figure, axes = plt.subplots(grid_rows + below, columns, figsize=(3.6 * columns, height * (grid_rows + below) + 0.5),
                                sharex=True, squeeze=False)
    cells = []
    for k, j in enumerate(picked):
        block, column = divmod(k, COLUMNS)
        rows = axes[block * len(quantities): (block + 1) * len(quantities), column]
        rows[0].set_title(result.joint_names[j], fontsize=9, **PLAIN)
        for row, quantity in zip(rows, quantities):
            label, kind = _QUANTITIES[quantity]
            row.set_ylabel(f"{label} [{UNITS[result.joint_units[j]][kind]}]", fontsize=8, **PLAIN)
            row.tick_params(labelsize=7)
            row.grid(alpha=0.3, which="both")
        rows[-1].xaxis.set_tick_params(labelbottom=True)
        rows[-1].set_xlabel("t [s]", fontsize=8, **PLAIN)
        cells.append(rows)
    for k in range(count, blocks * columns):
        for axis in axes[(blocks - 1) * len(quantities): grid_rows, k % COLUMNS]:
            axis.set_visible(False)
    panels = []
    for row in axes[grid_rows:]:
        spec = row[0].get_subplotspec()
        for axis in row:
            axis.remove()
        panel = figure.add_subplot(spec.get_gridspec()[spec.rowspan.start, :], sharex=axes[0, 0])
        panel.tick_params(labelsize=7)
        panel.grid(alpha=0.3, which="both")
        panel.set_xlabel("t [s]", fontsize=8, **PLAIN)
        panels.append(panel)
    return figure, cells, panels


def _frame_panel(axis, t, extras: dict) -> None:
    """On ``axis``, the norm of a task-space reference's frame position error [m] over
    time and, where the run has it, the rotation error's angle [rad] on a second axis
    (the extras of :mod:`adsmc.sim.cartesian`)."""
    axis.set_title("frame tracking error", fontsize=9, **PLAIN)
    axis.plot(t, np.linalg.norm(extras["frame_position_error"], axis=1), linewidth=1, label="|p_d - p|")
    axis.set_ylabel("|p_d - p| [m]", fontsize=8, **PLAIN)
    lines = list(axis.get_lines())
    if "frame_rotation_error" in extras:
        angle = axis.twinx()
        angle.plot(t, np.linalg.norm(extras["frame_rotation_error"], axis=1), "C1", linewidth=1, label="rotation angle")
        angle.set_ylabel("rotation angle [rad]", fontsize=8, **PLAIN)
        angle.tick_params(labelsize=7)
        lines += list(angle.get_lines())
    _legend(axis, lines)


def plot_comparison(results: dict, title: str = "", joints=None):
    """Every controller's run of one scenario on the same axes (``results``: controller
    name to Result, the same robot and times): per joint, |e| on a log scale, so the
    steady error shows beside the transient; tau; and, for controllers with an observer,
    D_hat with the true D (dashed); each in its joint's unit. The torque and D axes are
    scaled to the run after its first :data:`TRANSIENT` (the initial spike is clipped,
    not scaling); ``joints`` and the grid as in :func:`plot_result`. The gains of each
    run are the caption. Returns the matplotlib Figure."""
    runs = list(results.items())
    first = runs[0][1]
    observed = [(name, r) for name, r in runs if r.d_hat is not None]
    quantities = ["|e|", "tau"] + (["D"] if observed else [])
    picked = joint_indices(first, joints)
    figure, cells, _ = _grid(first, picked, quantities, height=2.2)
    t = first.t
    steady = t >= t[0] + TRANSIENT * (t[-1] - t[0])
    for rows, j in zip(cells, picked):
        for order, (name, result) in enumerate(runs):  # the first on top: a chattering torque would hide it
            rows[0].plot(t, np.maximum(np.abs(result.e[:, j]), 1e-12), linewidth=0.9, label=name, zorder=len(runs) - order)
            rows[1].plot(t, result.tau[:, j], linewidth=0.8, label=name, zorder=len(runs) - order)
        rows[0].set_yscale("log")
        rows[0].yaxis.set_minor_formatter(NullFormatter())  # decades only: minor labels crowd a short axis
        _scale_log_to(rows[0], [np.abs(result.e[steady, j]) for _, result in runs])
        _scale_to(rows[1], [result.tau[steady, j] for _, result in runs])
        if observed:
            rows[2].plot(t, observed[0][1].d_true[:, j], "k--", linewidth=1, label="D")
            for name, result in observed:
                rows[2].plot(t, result.d_hat[:, j], linewidth=0.9, label=f"D_hat {name}")
            _scale_to(rows[2], [observed[0][1].d_true[steady, j]] + [r.d_hat[steady, j] for _, r in observed])
    for row in cells[0]:
        _legend(row)
    heading = _wrapped(title or f"{', '.join(name for name, _ in runs)} on {first.robot}", figure, fontsize=10)
    figure.suptitle(heading, fontsize=10, **PLAIN)
    figure.text(0.01, 0.005, _wrapped(_gains_caption(runs), figure, fontsize=6), fontsize=6, va="bottom", **PLAIN)
    figure.tight_layout(rect=(0, 0.04, 1, _below_title(figure, heading.count("\n") + 1)))
    return figure


def _legend(axis, lines=None) -> None:
    """The legend of ``lines`` (default ``axis``'s, each drawn with a label) on ``axis``,
    its entries drawn as given (:data:`PLAIN`), also a label starting with ``_``, which
    matplotlib leaves out of a legend it gathers itself."""
    lines = axis.get_lines() if lines is None else lines
    for entry in axis.legend(lines, [line.get_label() for line in lines], fontsize=7).get_texts():
        entry.update(PLAIN)


def _wrapped(text: str, figure, fontsize: float) -> str:
    """``text`` broken at spaces into lines as wide as ``figure`` at ``fontsize`` [pt],
    a character being 0.6 em wide (0.5-0.55 measured in a caption). matplotlib's own
    wrapping (``wrap=True``) measures each line as mathtext where it has two ``$``,
    whatever ``parse_math`` says, and failed on a name such as ``a$\\foo{$b``."""
    width = int(figure.get_figwidth() * 72 / (0.6 * fontsize))
    if len(text) <= width:  # a text that fits is drawn as given
        return text
    return textwrap.fill(text, width, break_long_words=False, break_on_hyphens=False, replace_whitespace=False,
                         expand_tabs=False)


def _below_title(figure, lines: int = 1) -> float:
    """The top of the axes' area: room below the figure's top for its title of ``lines``
    lines (0.45 inch for one, 0.17 more for each further line)."""
    return 1 - (0.28 + 0.17 * lines) / figure.get_size_inches()[1]


def _scale_to(axis, series, room_above: float = 0.0) -> None:
    """Limit ``axis`` to the range of ``series`` (the run after its transient), padded,
    the data in the lower ``1 - room_above`` of the axis."""
    values = np.concatenate([np.asarray(x, dtype=float) for x in series])
    values = values[np.isfinite(values)]
    if values.size:
        low, high = values.min(), values.max()
        pad = 0.1 * (high - low) or 0.1 * max(abs(high), 1e-12)
        low, high = low - pad, high + pad
        axis.set_ylim(low, high + room_above / (1 - room_above) * (high - low))


def _scale_log_to(axis, series) -> None:
    """Limit the log ``axis`` to the steady run's |e| (from its 1st percentile: the zero
    crossings would stretch it to nothing)."""
    values = np.concatenate([np.asarray(x, dtype=float) for x in series])
    values = values[np.isfinite(values) & (values > 0)]
    if values.size:
        axis.set_ylim(np.percentile(values, 1) / 2, values.max() * 2)


def _gains_caption(runs) -> str:
    """Each run's gains, a per-joint list shown once when every joint has the same value."""
    def shown(value):
        if isinstance(value, list):
            return f"{value[0]:.4g}" if len(set(value)) == 1 else "[" + ", ".join(f"{x:.4g}" for x in value) + "]"
        return f"{value:.4g}" if isinstance(value, (int, float)) else str(value)

    return "gains: " + "; ".join(f"{name}: " + ", ".join(f"{k}={shown(v)}" for k, v in result.info.get("gains", {}).items())
                                 for name, result in runs)


def plot_sweep(result):
    """The RMSE distribution of a study (:func:`adsmc.sweep`): one panel per joint, a box
    per controller (log scale; whiskers 5-95 %; in the joint's unit), failed runs left
    out. Returns the Figure."""
    joints = result.joint_names
    figure, axes = plt.subplots(1, len(joints), figsize=(max(3.0 * len(joints), 4.0), 3.2), squeeze=False)
    for axis, joint, unit in zip(axes[0], joints, result.joint_units):
        data = [result.column(f"rmse_{joint}", c) for c in result.study.controllers]
        data = [values[np.isfinite(values)] for values in data]
        axis.boxplot(data, whis=(5, 95), showfliers=False)
        axis.set_xticks(range(1, len(data) + 1), result.study.controllers, **PLAIN)  # every tick made here: all keep PLAIN
        axis.set_yscale("log")
        axis.set_title(joint, fontsize=9, **PLAIN)
        axis.grid(alpha=0.3, which="both")
        axis.tick_params(labelsize=7)
        axis.set_ylabel(f"RMSE [{unit}]", fontsize=9, **PLAIN)
    samples = len({row["sample"] for row in result.rows})
    figure.suptitle(f"{result.study.robot}: {samples} samples of {', '.join(result.study.parameters) or 'the base scenario'}",
                    fontsize=10, **PLAIN)
    figure.tight_layout()
    return figure


def save_figure(figure, path, dpi: int = 110):
    """Write ``figure`` as PNG to ``path`` atomically, then close it."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=dpi, metadata={"Software": None})
    plt.close(figure)
    return write_atomic(path, buffer.getvalue())
