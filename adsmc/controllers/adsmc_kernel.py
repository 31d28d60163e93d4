"""The ADSMC step compiled with numba: everything in :class:`adsmc.ADSMC`'s ``compute``
except the one inverse-dynamics call, fused into one machine-code function.

It does exactly the arithmetic of the readable numpy reference in
:mod:`adsmc.controllers.adsmc` (the tests compare the two to 1e-12), on one flat float
array ``work`` so that a call passes little: the scalars :data:`SCALARS`, then one block
of nv values for each name in :data:`BLOCKS` (gains, the model's tangent layout of
:meth:`adsmc.dynamics.base.Dynamics.tangent_layout`, the observer state, the values held
from the previous call, and this call's alpha, D_hat, s, sigma and commanded acceleration).

:func:`step` first checks sizes, finiteness and time order and returns an error status,
changing nothing, if any fails (the caller then raises the precise error). Then it
advances (beta, gamma_hat) over the elapsed time (the zero-order-hold update documented
in :mod:`adsmc.controllers.adsmc`) and evaluates the law up to the commanded acceleration.
It returns :data:`OK` when |v| and |a_cmd| are below :data:`SAFE`, so that the
inverse dynamics is finite and needs no check, and :data:`CHECK_TORQUE` otherwise.

Compiled once per installation (numba's on-disk cache, next to this file or in the user's
cache folder), then loaded in well under a second.
"""

from __future__ import annotations

import math

import numba

__all__ = ["BLOCKS", "SCALARS", "clip", "step"]

OK, CHECK_TORQUE, BAD_INPUT, TIME_NOT_FINITE, TIME_DECREASED = 0, 1, 2, 3, 4
#: below this, |v| and |a_cmd| give a finite M a + C v + G for any physical model
SAFE = 1e100

SCALARS = ("n", "nq", "epsilon", "leakage", "gamma_max", "sign", "last_t", "started", "gamma")
BLOCKS = ("delta", "h", "K", "c", "boundary", "q_index", "kind", "beta", "y", "u", "alpha", "d_hat", "s", "sigma", "a_cmd")
_NQ, _EPSILON, _LEAKAGE, _GAMMA_MAX, _SIGN, _LAST_T, _STARTED, _GAMMA = range(1, 9)
_BLOCKS_START = len(SCALARS)

_vector = numba.float64[::1]
_options = dict(cache=True, nogil=True, error_model="numpy", boundscheck=False)


@numba.njit(numba.float64(numba.float64, numba.float64, numba.int64), **_options)
def _switch(x, boundary, sign):
    if sign:
        return (x > 0.0) - (x < 0.0) + 0.0
    return min(1.0, max(-1.0, x / boundary))


@numba.njit(numba.float64(numba.float64, numba.float64), **_options)
def _decay_integral(rate, duration):
    """Integral of exp(-rate t) over [0, duration], rate >= 0."""
    if rate == 0.0:
        return duration
    return -math.expm1(-rate * duration) / rate


@numba.njit(numba.float64(numba.float64, numba.float64, numba.float64), **_options)
def _weighted_integral(leakage, rate, duration):
    """Integral over [0, T] of exp(-leakage (T - t)) exp(-rate t), T = duration."""
    low = min(leakage, rate)
    return math.exp(-low * duration) * _decay_integral(abs(leakage - rate), duration)


@numba.njit(numba.int64(numba.float64, _vector, _vector, _vector, _vector, _vector, _vector), **_options)
def step(t, q, v, q_d, v_d, a_d, work):
    n = int(work[0])
    nq = int(work[_NQ])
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

    epsilon, leakage, gamma_max, sign = work[_EPSILON], work[_LEAKAGE], work[_GAMMA_MAX], int(work[_SIGN])
    o = _BLOCKS_START
    delta, h, K, c, boundary = work[o : o + n], work[o + n : o + 2 * n], work[o + 2 * n : o + 3 * n], work[o + 3 * n : o + 4 * n], work[o + 4 * n : o + 5 * n]
    q_index, kind = work[o + 5 * n : o + 6 * n], work[o + 6 * n : o + 7 * n]
    beta, y, u = work[o + 7 * n : o + 8 * n], work[o + 8 * n : o + 9 * n], work[o + 9 * n : o + 10 * n]
    alpha, d_hat, s = work[o + 10 * n : o + 11 * n], work[o + 11 * n : o + 12 * n], work[o + 12 * n : o + 13 * n]
    sigma, a_cmd = work[o + 13 * n : o + 14 * n], work[o + 14 * n : o + 15 * n]

    # advance (8), (11) over dt under the zero-order hold: predictor, then corrector
    dt = t - work[_LAST_T]
    if started and dt > 0.0:
        gamma = work[_GAMMA]
        gamma_end = mid = gamma
        for _ in range(2):
            mid = 0.5 * (gamma + gamma_end)
            integral = 0.0
            for i in range(n):
                k = delta[i] + mid
                alpha_inf = -u[i] / k
                jump = alpha[i] - alpha_inf
                integral += (
                    alpha_inf * alpha_inf * _weighted_integral(leakage, 0.0, dt)
                    + 2.0 * alpha_inf * jump * _weighted_integral(leakage, k, dt)
                    + jump * jump * _weighted_integral(leakage, 2.0 * k, dt)
                )
            gamma_end = min(math.exp(-leakage * dt) * gamma + epsilon * integral, gamma_max)
        for i in range(n):
            k = delta[i] + mid
            alpha_inf = -u[i] / k
            beta[i] = y[i] - (alpha_inf + (alpha[i] - alpha_inf) * math.exp(-k * dt))
        work[_GAMMA] = gamma_end

    # the law (9), (10), (14), (18) up to the commanded acceleration
    gamma = work[_GAMMA]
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
