"""Figures (matplotlib): the paper's Figures 3 (tracking and tracking error) and 4
(control torque with a zoomed inset of the start, and the lumped disturbance against its
estimate) for any run, one column per joint; and the RMSE distribution of a study.

The functions draw on what they are given (a Result, a SweepResult) and import nothing
of the simulation or the studies; they leave matplotlib's backend to the user (the
command line chooses Agg).
"""

from __future__ import annotations

import io

import matplotlib.pyplot as plt
import numpy as np

from .io import write_atomic

__all__ = ["plot_result", "plot_sweep", "save_figure"]


def plot_result(result, zoom=None):
    """Figure of ``result``: rows q and q_d [rad], e [rad], tau [N·m] (with an inset over
    ``zoom`` = (t0, t1) [s], default the first 5 % of the run) and, with an observer,
    D and D_hat [rad/s^2]. Returns the matplotlib Figure."""
    rows = 4 if result.d_hat is not None else 3
    joints = result.e.shape[1]
    figure, axes = plt.subplots(rows, joints, figsize=(3.6 * joints, 2.3 * rows), sharex=True, squeeze=False)
    t = result.t
    zoom = (t[0], t[0] + 0.05 * (t[-1] - t[0])) if zoom is None else zoom
    for j, name in enumerate(result.joint_names):
        axes[0, j].plot(t, result.q_d_offset[:, j], "k--", linewidth=1, label="q_d")
        axes[0, j].plot(t, result.q_d_offset[:, j] + result.e[:, j], linewidth=1, label="q")
        axes[0, j].set_title(name, fontsize=9)
        axes[1, j].plot(t, result.e[:, j], linewidth=1)
        axes[2, j].plot(t, result.tau[:, j], linewidth=0.8)
        inset = axes[2, j].inset_axes([0.55, 0.55, 0.42, 0.4])
        window = (t >= zoom[0]) & (t <= zoom[1])
        inset.plot(t[window], result.tau[window, j], linewidth=0.8)
        inset.tick_params(labelsize=6)
        if rows == 4:
            axes[3, j].plot(t, result.d_true[:, j], "k--", linewidth=1, label="D")
            axes[3, j].plot(t, result.d_hat[:, j], linewidth=1, label="D_hat")
    labels = ["q [rad]", "e [rad]", "tau [N·m]", "D [rad/s²]"]
    for row in range(rows):
        axes[row, 0].set_ylabel(labels[row], fontsize=9)
        for axis in axes[row]:
            axis.tick_params(labelsize=7)
            axis.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    if rows == 4:
        axes[3, 0].legend(fontsize=7)
    for axis in axes[-1]:
        axis.set_xlabel("t [s]", fontsize=9)
    figure.suptitle(f"{result.controller} on {result.robot} ({result.mode})", fontsize=10)
    figure.tight_layout()
    return figure


def plot_sweep(result):
    """The RMSE distribution of a study (:func:`adsmc.sweep`): one panel per joint, a box
    per controller (log scale; whiskers 5-95 %), failed runs left out. Returns the Figure."""
    joints = result.joint_names
    figure, axes = plt.subplots(1, len(joints), figsize=(max(3.0 * len(joints), 4.0), 3.2), squeeze=False)
    for axis, joint in zip(axes[0], joints):
        data = [result.column(f"rmse_{joint}", c) for c in result.study.controllers]
        data = [values[np.isfinite(values)] for values in data]
        axis.boxplot(data, whis=(5, 95), showfliers=False)
        axis.set_xticks(range(1, len(data) + 1), result.study.controllers)
        axis.set_yscale("log")
        axis.set_title(joint, fontsize=9)
        axis.grid(alpha=0.3, which="both")
        axis.tick_params(labelsize=7)
    axes[0, 0].set_ylabel("RMSE [rad]", fontsize=9)
    samples = len({row["sample"] for row in result.rows})
    figure.suptitle(f"{result.study.robot}: {samples} samples of {', '.join(result.study.parameters) or 'the base scenario'}",
                    fontsize=10)
    figure.tight_layout()
    return figure


def save_figure(figure, path, dpi: int = 110):
    """Write ``figure`` as PNG to ``path`` atomically, then close it."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=dpi, metadata={"Software": None})
    plt.close(figure)
    return write_atomic(path, buffer.getvalue())
