"""Metrics of a recorded run, per joint.

Units are each joint's: rad, N·m, rad/s^2, or m, N, m/s^2 on a prismatic joint.

rmse, mse, max_error : of the tracking error e = q (-) q_d [rad], over t >= ``after``.
settling_time : the first time after which |e| stays inside the band for good [s]
    (``inf`` if it never settles). The band is ``band`` (4 % by default) times the
    reference's own motion on that joint: half the range its q_d covers over the run (a
    sinusoid's amplitude; a continuous joint's angle taken unwrapped, across ±pi), so
    where the neutral configuration lies does not matter. Or
    per-joint values [rad, or m on a prismatic joint] when ``band`` is given as
    ``{"absolute": values}``. NaN on a joint whose reference does not move (it has no
    motion to scale a band by; give that joint an absolute band).
rms_torque : RMS of the applied torque [N·m].
chattering : total variation of the torque per second, sum |tau[k+1] - tau[k]| / duration [N·m/s].
observer_error_rms : RMS of d_true - d_hat [rad/s^2] (NaN without an observer).
position_excess : how far q went beyond the joint's position limits over the whole run
    [rad, m] (0 within them or without limits; NaN where the run recorded none).
velocity_excess : how far |v| went beyond the joint's velocity limit [rad/s, m/s] (likewise).
saturation : the share of the recorded samples whose torque sat at or beyond the joint's
    effort limit (0 without one; NaN where the run recorded none). A run beyond a
    tolerance of any of the three is flagged (:mod:`adsmc.sim.verdicts`).

The paper's "E_MSE (rad)" has the unit of a root mean square (docs/paper-notes.md,
"E_MSE is an RMS"): compare it with ``rmse``; ``mse`` [rad^2] is given beside it.
"""

from __future__ import annotations

import numpy as np

from ..checks import FINITE, Bound, number, per_joint, shown
from ..errors import InputError

__all__ = ["limit_metrics", "metrics", "settling_text", "settling_time"]

FRACTION = Bound(0.0, 1.0, low_open=True, high_open=True)


def settling_time(t: np.ndarray, error: np.ndarray, band: np.ndarray) -> np.ndarray:
    """Per column of ``error``: the first t after which |error| <= band for good (NaN
    where the band is NaN)."""
    result = np.full(error.shape[1], np.nan)
    for j in np.flatnonzero(~np.isnan(band)):
        outside = np.flatnonzero(np.abs(error[:, j]) > band[j])
        if outside.size == 0:
            result[j] = t[0]
        elif outside[-1] + 1 < t.size:
            result[j] = t[outside[-1] + 1]
        else:
            result[j] = np.inf
    return result


def _band(result, band) -> np.ndarray:
    if isinstance(band, dict):
        if set(band) != {"absolute"}:
            raise InputError(f"band must be a fraction of the reference's motion or {{'absolute': values}}, got {shown(band)}")
        values = per_joint("band['absolute']", band["absolute"], result.e.shape[1], unit="rad or m")
    else:
        motion = np.ptp(np.unwrap(result.q_d_offset, axis=0), axis=0) / 2  # a continuous joint's angle unwrapped
        values = number("band (a fraction of the reference's motion)", band, FRACTION) * motion
        values[motion == 0] = np.nan
    return values


def metrics(result, band=0.04, after: float = 0.0) -> dict:
    """Dict of per-joint arrays; see the module doc."""
    after = number("after", after, FINITE, "s")
    keep = result.t >= after
    if not keep.any():
        raise InputError(f"after = {after} s leaves no sample of a run of {result.t[-1]:g} s")
    e, tau, t = result.e[keep], result.tau, result.t
    duration = t[-1] - t[0]
    out = {
        "rmse": np.sqrt(np.mean(e**2, axis=0)),
        "mse": np.mean(e**2, axis=0),
        "max_error": np.abs(e).max(axis=0),
        "settling_time": settling_time(t, result.e, _band(result, band)),
        "rms_torque": np.sqrt(np.mean(tau**2, axis=0)),
        "chattering": np.abs(np.diff(tau, axis=0)).sum(axis=0) / duration if duration > 0 else np.zeros(tau.shape[1]),
    }
    if result.d_hat is None or result.d_true is None:
        out["observer_error_rms"] = np.full(tau.shape[1], np.nan)
    else:
        out["observer_error_rms"] = np.sqrt(np.mean((result.d_true - result.d_hat)[keep] ** 2, axis=0))
    out.update(limit_metrics(result))
    return out


def limit_metrics(result) -> dict:
    """``position_excess``, ``velocity_excess`` and ``saturation`` of the whole run (module
    doc), NaN where ``result`` records no limits (a file saved before it did)."""
    n = result.tau.shape[1]
    if result.lower_limit is None:
        return {name: np.full(n, np.nan) for name in ("position_excess", "velocity_excess", "saturation")}
    position = result.q_d_offset + result.e  # q (-) neutral: the joints' positions, as their limits are given
    with np.errstate(invalid="ignore"):  # inf - inf where a joint has no limit: no excess
        excess = np.nan_to_num(np.maximum(position - result.upper_limit, result.lower_limit - position), nan=0.0)
    velocity = np.abs(result.v) - _limit(result.velocity_limit)
    effort = _limit(result.effort_limit)
    return {"position_excess": np.maximum(excess.max(axis=0), 0.0),
            "velocity_excess": np.maximum(velocity.max(axis=0), 0.0),
            "saturation": np.mean(np.abs(result.tau) >= effort * (1 - 1e-9), axis=0)}


def _limit(values: np.ndarray) -> np.ndarray:
    """Per-joint limits with 0 (a file's way of giving none) as infinity."""
    return np.where(values > 0, values, np.inf)


def settling_text(value: float, digits: int = 3) -> str:
    """A settling time as the tables print it: ``never`` (inf), ``-`` (NaN: no band on a
    joint whose reference does not move) or its value to ``digits`` significant digits."""
    return "never" if value == np.inf else "-" if np.isnan(value) else f"{value:.{digits}g}"
