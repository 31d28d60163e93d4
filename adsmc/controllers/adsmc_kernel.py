"""The ADSMC step compiled with numba: everything in :class:`adsmc.ADSMC`'s ``compute``
except the one inverse-dynamics call, fused into one machine-code function.

It reads and writes the controller's state array (layout: :mod:`adsmc.controllers.adsmc_state`),
advances the observer with :func:`adsmc.controllers.adsmc_hold.advance` compiled as it is,
and evaluates the law (9), (10), (14), (18) up to the commanded acceleration as the numpy
reference in :mod:`adsmc.controllers.adsmc` does (the tests compare the two to 1e-12).

:func:`step` first checks sizes, finiteness and time order and returns an error status,
changing nothing, if any fails (the caller then raises the precise error). It returns
:data:`OK` when |v| and |a_cmd| are below :data:`SAFE`, so that the inverse dynamics is
finite and needs no check, and :data:`CHECK_TORQUE` otherwise.

Compiled once per installation (numba's on-disk cache, next to this file or in the user's
cache folder), then loaded in well under a second. numba's cache follows this file's
source only, while the compiled step also holds the layout and the observer update of
two other files: a fingerprint of those is compiled in too, and where the cache holds
code compiled from other versions of them the step is compiled again at import.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numba

from . import adsmc_hold, adsmc_state
from .adsmc_state import BLOCKS, SCALARS

__all__ = ["CHECK_TORQUE", "OK", "clip", "step"]

OK, CHECK_TORQUE, BAD_INPUT, TIME_NOT_FINITE, TIME_DECREASED = 0, 1, 2, 3, 4
#: below this, |v| and |a_cmd| give a finite M a + C v + G for any physical model
SAFE = 1e100

# the layout's indices, frozen into the compiled code
_N, _NQ, _EPSILON, _LEAKAGE, _GAMMA_MAX, _SIGN, _LAST_T, _STARTED, _GAMMA = (
    SCALARS.index(name) for name in ("n", "nq", "epsilon", "leakage", "gamma_max", "sign", "last_t", "started", "gamma"))
(_DELTA, _H, _K, _C, _BOUNDARY, _Q_INDEX, _KIND, _BETA, _Y, _U, _ALPHA, _D_HAT, _S, _SIGMA, _A_CMD) = (
    BLOCKS.index(name) for name in ("delta", "h", "K", "c", "boundary", "q_index", "kind", "beta", "y", "u", "alpha",
                                    "d_hat", "s", "sigma", "a_cmd"))
_FIRST_BLOCK = len(SCALARS)
#: a fingerprint of the sources compiled into the step besides this file's
SOURCES = int.from_bytes(hashlib.sha256(b"".join(Path(module.__file__).read_bytes() for module in (adsmc_state, adsmc_hold)))
                         .digest()[:7], "little")

_vector = numba.float64[::1]
_options = dict(cache=True, nogil=True, error_model="numpy", boundscheck=False)

_advance = numba.njit(
    numba.float64(_vector, numba.float64, _vector, _vector, _vector, _vector, numba.float64, numba.float64,
                  numba.float64, numba.float64), inline="always", **_options)(adsmc_hold.advance)


@numba.njit(_vector(_vector, numba.int64, numba.int64), inline="always", **_options)
def _block(work, index, n):
    start = _FIRST_BLOCK + index * n
    return work[start: start + n]


@numba.njit(numba.float64(numba.float64, numba.float64, numba.int64), **_options)
def _switch(x, boundary, sign):
    if sign:
        return (x > 0.0) - (x < 0.0) + 0.0
    return min(1.0, max(-1.0, x / boundary))


@numba.njit(numba.int64(numba.float64, _vector, _vector, _vector, _vector, _vector, _vector), **_options)
def step(t, q, v, q_d, v_d, a_d, work):
    n = int(work[_N])
    nq = int(work[_NQ])
    if work.shape[0] != _FIRST_BLOCK + len(BLOCKS) * n:  # not the array of adsmc_state's layout
        return BAD_INPUT
    if q.shape[0] != nq or q_d.shape[0] != nq or v.shape[0] != n or v_d.shape[0] != n or a_d.shape[0] != n:
        return BAD_INPUT
    total = 0.0
    for i in range(nq):
        total += q[i] + q_d[i]
    for i in range(n):
        total += v[i] + v_d[i] + a_d[i]
    if not math.isfinite(total):
        return BAD_INPUT
    if not math.isfinite(t):
        return TIME_NOT_FINITE
    started = work[_STARTED] != 0.0
    if started and t < work[_LAST_T]:
        return TIME_DECREASED

    delta, h, K, c, boundary = (_block(work, _DELTA, n), _block(work, _H, n), _block(work, _K, n), _block(work, _C, n),
                                _block(work, _BOUNDARY, n))
    q_index, kind = _block(work, _Q_INDEX, n), _block(work, _KIND, n)
    beta, y, u = _block(work, _BETA, n), _block(work, _Y, n), _block(work, _U, n)
    alpha, d_hat, s, sigma, a_cmd = (_block(work, _ALPHA, n), _block(work, _D_HAT, n), _block(work, _S, n),
                                     _block(work, _SIGMA, n), _block(work, _A_CMD, n))

    dt = t - work[_LAST_T]
    if started and dt > 0.0:
        work[_GAMMA] = _advance(beta, work[_GAMMA], y, u, alpha, delta, work[_EPSILON], work[_LEAKAGE],
                                work[_GAMMA_MAX], dt)

    # the law (9), (10), (14), (18) up to the commanded acceleration
    gamma, sign = work[_GAMMA], int(work[_SIGN])
    status = OK
    for i in range(n):
        iq = int(q_index[i])
        if kind[i] == 1.0:  # continuous joint: angle from q_d to q on the circle
            cd, sd, cq, sq = q_d[iq], q_d[iq + 1], q[iq], q[iq + 1]
            e = math.atan2(cd * sq - sd * cq, cd * cq + sd * sq)
        else:
            e = q[iq] - q_d[iq]
        de = v[i] - v_d[i]
        alpha[i] = e + de - beta[i]
        d_hat[i] = (delta[i] + gamma) * alpha[i]
        s[i] = de + e + h[i] * _switch(e, boundary[i], sign)
        sigma[i] = s[i] - alpha[i]
        a_cmd[i] = a_d[i] - v[i] + v_d[i] - d_hat[i] - c[i] * sigma[i] - K[i] * _switch(sigma[i], boundary[i], sign)
        y[i] = e + de
        u[i] = a_cmd[i] + v[i] - v_d[i] - a_d[i]  # the caller corrects u if the torque saturates
        if not (abs(a_cmd[i]) < SAFE and abs(v[i]) < SAFE):
            status = CHECK_TORQUE
    work[_LAST_T] = t
    work[_STARTED] = 1.0
    return status


@numba.njit(numba.boolean(_vector, _vector), **_options)
def clip(tau, limit):
    """Clip ``tau`` to [-limit, limit] in place; True if any entry was clipped."""
    clipped = False
    for i in range(tau.shape[0]):
        if tau[i] > limit[i]:
            tau[i] = limit[i]
            clipped = True
        elif tau[i] < -limit[i]:
            tau[i] = -limit[i]
            clipped = True
    return clipped


@numba.njit(numba.int64(), **_options)
def compiled_from():
    """The :data:`SOURCES` fingerprint this module's compiled code was built with."""
    return SOURCES


if compiled_from() != SOURCES:  # the on-disk cache holds a step built from other sources
    for _function in (compiled_from, step):
        _function.recompile()

