"""The paper's 2-DOF robot in closed form: eq. (28) with Table 1.

    M(q) = diag(m11(q2), a6),
    m11  = a1 + a2 cos 2q2 + a3 sin 2q2 + a4 cos q2 + a5 sin q2            (printed)
    v1   = q1' q2' (-2 a2 sin 2q2 + 2 a3 cos 2q2 + a4 cos q2 - a5 sin q2)
    v2   = q1'^2 (2 a2 cos q2 sin q2 - a3 cos 2q2 - a4/2 cos q2 + a5/2 sin q2)
           + a7 sin q2 + a8 cos q2

with n = C v + G = (v1, v2). Units: a1..a6 [kg·m^2], a7, a8 [N·m].

Eq. (28) is not self-consistent (docs/paper-notes.md, "Eq. (28) is not self-consistent"):
its v1, v2 are the Christoffel terms of
m11 with a4 and a5 swapped (a4 sin q2 + a5 cos q2), so with the printed m11 the matrix
dM/dt - 2C is not skew-symmetric. Three forms are offered:

``"printed"`` (default)
    m11 and v1, v2 exactly as printed; the model the paper's numbers come from.
``"christoffel"``
    the printed m11 with v1, v2 from its Christoffel symbols: a consistent model.
``"swapped"``
    m11 with a4, a5 swapped, with the printed v1, v2, which are its Christoffel terms:
    the other consistent reading.

With Table 1, m11 < 0 for q2 in about [-3.12, -2.15] rad as printed (docs/paper-notes.md,
"Not positive definite everywhere"); every
method that needs M refuses such states with :class:`NotPositiveDefiniteError` unless
built with ``check_positive_definite=False``.
"""

from __future__ import annotations

import math

import numpy as np

from ..checks import as_vector, choice, flag
from ..dynamics.base import Dynamics
from ..errors import NotPositiveDefiniteError
from .tables import TABLE1

__all__ = ["FORMS", "PaperTwoDof"]

FORMS = ("printed", "christoffel", "swapped")


class PaperTwoDof(Dynamics):
    """Eq. (28): the paper's 2-DOF robot (base yaw q1, elbow q2) in closed form.

    Parameters
    ----------
    a : 8 numbers, optional
        a1..a8 in SI units [kg·m^2 for a1..a6, N·m for a7, a8]; Table 1's nominal
        values by default.
    form : {"printed", "christoffel", "swapped"}
        Which reading of eq. (28) (see the module docstring).
    check_positive_definite : bool
        Refuse configurations where M is not positive definite (m11 <= 0 or a6 <= 0).

    Raises
    ------
    InputError
        ``a`` is not 8 finite numbers, or ``form`` is unknown.
    NotPositiveDefiniteError
        (from the methods that need M) M is not positive definite at the configuration.
    """

    name = "PaperTwoDof"
    description = "the paper's 2-DOF arm as eq. (28) in closed form, with Table 1 (no body: drawn on the fixture paper_2dof)"
    nq = 2
    nv = 2
    joint_names = ("base_yaw", "elbow")

    def __init__(self, a=None, form: str = "printed", check_positive_definite: bool = True):
        self.form = choice("form", form, FORMS)
        self.a = np.array(TABLE1) if a is None else as_vector("a", a, 8).copy()
        self.check_positive_definite = flag("check_positive_definite", check_positive_definite)
        # m11 uses the swapped cos/sin q2 terms in the "swapped" form; v1, v2 are the
        # Christoffel terms of the swapped m11 in the "printed" and "swapped" forms.
        self._mass_swapped = form == "swapped"
        self._coriolis_swapped = form != "christoffel"
        infinite = np.full(2, np.inf)
        self.lower_position_limit = -infinite
        self.upper_position_limit = infinite.copy()
        self.velocity_limit = infinite.copy()
        self.effort_limit = infinite.copy()
        self.damping = np.zeros(2)
        self.friction = np.zeros(2)

    # -- the closed-form terms --------------------------------------------------------
    def _m11_and_derivative(self, q2: float, swapped: bool) -> tuple[float, float]:
        a1, a2, a3, a4, a5 = self.a[:5]
        if swapped:
            a4, a5 = a5, a4
        c1, s1 = math.cos(q2), math.sin(q2)
        c2, s2 = math.cos(2 * q2), math.sin(2 * q2)
        m11 = a1 + a2 * c2 + a3 * s2 + a4 * c1 + a5 * s1
        dm11 = -2 * a2 * s2 + 2 * a3 * c2 - a4 * s1 + a5 * c1
        return m11, dm11

    def m11(self, q2: float) -> float:
        """m11(q2) of this form.

        Returns
        -------
        float
            [kg·m^2]; negative where eq. (28) is not positive definite.
        """
        return self._m11_and_derivative(float(q2), self._mass_swapped)[0]

    def _checked_m11(self, q2: float) -> float:
        m11 = self.m11(q2)
        if self.check_positive_definite and not (m11 > 0 and self.a[5] > 0):
            raise NotPositiveDefiniteError(
                f"eq. (28) ({self.form} form) is not positive definite at q2 = {q2:.6g} rad: "
                f"m11 = {m11:.6g}, m22 = a6 = {self.a[5]:.6g} (both must be > 0); with Table 1 "
                f"m11 < 0 for q2 in about [-3.12, -2.15] rad (printed form)"
            )
        return m11

    def _coriolis_coefficient(self, q2: float) -> float:
        """f(q2) with v1 = f q1' q2', v2 = -f/2 q1'^2 + G2 (the Coriolis part)."""
        return self._m11_and_derivative(q2, self._coriolis_swapped)[1]

    def is_positive_definite(self, q) -> bool:
        """Whether M(q) is positive definite.

        Returns
        -------
        bool

        Raises
        ------
        InputError
            ``q`` is not 2 finite numbers.
        """
        q = self._q(q)
        return bool(self.m11(q[1]) > 0 and self.a[5] > 0)

    def _gravity2(self, q2: float) -> float:
        return self.a[6] * math.sin(q2) + self.a[7] * math.cos(q2)

    def _nonlinear(self, q2: float, v) -> np.ndarray:
        f = self._coriolis_coefficient(q2)
        return np.array([f * v[0] * v[1], -0.5 * f * v[0] ** 2 + self._gravity2(q2)])

    # -- Dynamics interface (each argument validated once) -----------------------------
    def mass_matrix(self, q) -> np.ndarray:
        q = self._q(q)
        return np.array([[self._checked_m11(q[1]), 0.0], [0.0, self.a[5]]])

    def gravity(self, q) -> np.ndarray:
        return np.array([0.0, self._gravity2(self._q(q)[1])])

    def nonlinear_effects(self, q, v) -> np.ndarray:
        return self._nonlinear(self._q(q)[1], self._v(v))

    def coriolis_matrix(self, q, v) -> np.ndarray:
        """C = [[f q2'/2, f q1'/2], [-f q1'/2, 0]]: the Christoffel factorization of n - G."""
        q, v = self._q(q), self._v(v)
        f = self._coriolis_coefficient(q[1])
        return 0.5 * f * np.array([[v[1], v[0]], [-v[0], 0.0]])

    def inverse_dynamics_unchecked(self, q, v, a) -> np.ndarray:
        n = self._nonlinear(q[1], v)
        return np.array([self._checked_m11(q[1]) * a[0] + n[0], self.a[5] * a[1] + n[1]])

    def forward_dynamics_unchecked(self, q, v, tau) -> np.ndarray:
        rhs = tau - self._nonlinear(q[1], v)
        return np.array([rhs[0] / self._checked_m11(q[1]), rhs[1] / self.a[5]])

    def difference_unchecked(self, q0, q1) -> np.ndarray:
        return q1 - q0

    def neutral(self) -> np.ndarray:
        return np.zeros(2)

    def integrate(self, q, v) -> np.ndarray:
        return self._q(q) + self._v(v)
