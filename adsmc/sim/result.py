"""The record of one closed-loop run."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..optional import require
from .metrics import metrics

__all__ = ["Result"]


@dataclass
class Result:
    """A recorded run, one row per recorded sample (every ``record_every`` steps).

    t [s]; q, q_d (nq columns); v, v_d [rad/s]; e = q (-) q_d [rad], q_d_offset =
    q_d (-) neutral [rad] and tau [N·m] (nv columns); d_hat, d_true [rad/s^2] and
    gamma_hat [1/s] where the controller has an observer (else None).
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

    def metrics(self, band=0.04, after: float = 0.0) -> dict:
        """Per-joint metrics (see :func:`adsmc.sim.metrics.metrics`).

        Returns
        -------
        dict of str to numpy.ndarray
            ``rmse``, ``mse``, ``max_error``, ``settling_time``, ``rms_torque``,
            ``chattering``, ``observer_error_rms``, one value per joint.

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
        ``d_hat_<joint>``, ``d_true_<joint>`` and ``gamma_hat``. A configuration with more
        coordinates than joints (a continuous joint's cos and sin) has ``q_0``, ``q_1``,
        ... and ``q_d_0``, ... instead.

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
        return pandas.DataFrame(columns)

    def plot(self, zoom=None):
        """The paper's Figures 3-4 for this run (see :func:`adsmc.plots.plot_result`).

        Returns
        -------
        matplotlib.figure.Figure
        """
        from ..plots import plot_result  # matplotlib loads only when a figure is drawn

        return plot_result(self, zoom=zoom)
