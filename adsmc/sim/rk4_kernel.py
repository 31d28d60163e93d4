"""The vector arithmetic of the plant's RK4 step (:mod:`adsmc.sim.plants`), compiled with
numba: each function replaces several small numpy operations by one call, which is most
of the cost of a step on a robot of a few joints. Compiled once per installation (numba's
on-disk cache), like :mod:`adsmc.controllers.adsmc_kernel`.
"""

from __future__ import annotations

import math

import numba

__all__ = ["advance", "bounded", "slopes"]

_vector = numba.float64[::1]
_options = dict(cache=True, nogil=True, error_model="numpy", boundscheck=False)


@numba.njit(numba.void(_vector, _vector, _vector, _vector, numba.float64, _vector, _vector), **_options)
def advance(q, v, dq, a, step, q_out, v_out):
    """q_out = q + step dq, v_out = v + step a, for a plant whose configuration is a
    vector space."""
    for i in range(q.size):
        q_out[i] = q[i] + step * dq[i]
    for i in range(v.size):
        v_out[i] = v[i] + step * a[i]


@numba.njit(numba.void(_vector, _vector, _vector, _vector, _vector, _vector, _vector, _vector, _vector, _vector), **_options)
def slopes(dq1, dq2, dq3, dq4, a1, a2, a3, a4, dq_out, a_out):
    """RK4's weighted mean slopes: dq_out = (dq1 + 2 dq2 + 2 dq3 + dq4) / 6, a_out the same of a."""
    for i in range(dq_out.size):
        dq_out[i] = (dq1[i] + 2.0 * (dq2[i] + dq3[i]) + dq4[i]) / 6.0
        a_out[i] = (a1[i] + 2.0 * (a2[i] + a3[i]) + a4[i]) / 6.0


@numba.njit(numba.boolean(_vector, _vector, numba.float64), **_options)
def bounded(q, v, limit):
    """True if q is finite and every |v_i| < limit (NaN fails)."""
    for x in q:
        if not math.isfinite(x):
            return False
    for x in v:
        if not abs(x) < limit:
            return False
    return True
