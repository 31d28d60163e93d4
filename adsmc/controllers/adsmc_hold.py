"""The observer update of ADSMC between two samples, written once: run as it is by the
numpy reference and compiled by :mod:`adsmc.controllers.adsmc_kernel` (plain Python on
floats and arrays, so that numba compiles it unchanged).

Between two calls of ``compute`` the measurements, the reference and the applied torque
are held (zero-order hold). Then (8) is linear in alpha = y - beta, with y = e + de held:

    alpha' = -(delta + gamma_hat) alpha - u,    u = M^-1 (tau_applied - n) + v - v_d - a_d

which for a given gamma_hat is solved exactly: alpha(t) = alpha_inf + jump exp(-k t) with
k = delta + gamma_hat, alpha_inf = -u / k. (11) with leakage, gamma_hat' = epsilon
alpha^T alpha - leakage gamma_hat, is then integrated exactly along that solution. The
coupling through gamma_hat is handled by one predictor-corrector pass (gamma_hat at the
interval's midpoint): exact for the linear part, second order in the coupling.
"""

from __future__ import annotations

import math

__all__ = ["advance"]


def advance(beta, gamma, y, u, alpha, delta, epsilon, leakage, gamma_max, dt):
    """Advance the observer over ``dt`` [s] > 0 from the held ``y``, ``u`` and the last
    ``alpha`` (arrays of nv values): writes the new beta into ``beta`` and returns the
    new gamma_hat, capped at gamma_max (it cannot fall below 0: it decays towards 0 at
    most, by the leakage). ``delta`` per joint; ``gamma``,
    ``epsilon``, ``leakage``, ``gamma_max`` numbers."""

    def weighted_integral(rate):
        """Integral over [0, dt] of exp(-leakage (dt - s)) exp(-rate s) ds, rate >= 0."""
        gap = abs(leakage - rate)
        decay = dt if gap == 0.0 else -math.expm1(-gap * dt) / gap
        return math.exp(-min(leakage, rate) * dt) * decay

    n = beta.shape[0]
    gamma_end = midpoint = gamma
    for _ in range(2):  # predictor (gamma_hat frozen), then corrector at the midpoint gamma_hat
        midpoint = 0.5 * (gamma + gamma_end)
        integral = 0.0  # of alpha^T alpha over the interval, weighted by the leakage
        for i in range(n):
            k = delta[i] + midpoint
            alpha_inf = -u[i] / k
            jump = alpha[i] - alpha_inf
            integral += (alpha_inf * alpha_inf * weighted_integral(0.0)
                         + 2.0 * alpha_inf * jump * weighted_integral(k)
                         + jump * jump * weighted_integral(2.0 * k))
        gamma_end = min(math.exp(-leakage * dt) * gamma + epsilon * integral, gamma_max)
    for i in range(n):
        k = delta[i] + midpoint
        alpha_inf = -u[i] / k
        beta[i] = y[i] - (alpha_inf + (alpha[i] - alpha_inf) * math.exp(-k * dt))
    return gamma_end
