"""The URDF fixture of the paper's robot: a physical arm with exactly the structure of (28).

No rigid-body robot realizes eq. (28) with Table 1 (docs/paper-notes.md, "No rigid body
realizes eq. (28) with Table 1"), so ``urdf/paper_2dof.urdf``
is a physically consistent PHANToM-Omni-like arm -- vertical base joint q1, horizontal
elbow joint q2 at the end of a 0.135 m first link -- whose inertials are fitted to
Table 1. This module holds

* :func:`eq28_parameters`: the closed-form map from the inertials of such an arm (a
  Pinocchio model) to (a1..a8) of eq. (28), printed form of m11;
* :func:`fit_table1`: the reproducible fit of the inertials to Table 1;
* :func:`urdf_text`: the URDF of a fitted arm.

``python -m adsmc.paper.fixture`` refits, rewrites ``urdf/paper_2dof.urdf`` and the ``a_hat``
line of ``robots/paper_2dof.toml``, and prints ``a_hat`` against Table 1.

Closed form. Joint 1 rotates about the vertical z axis; joint 2 sits at ``p = (px, 0,
pz)`` in link 1's frame and rotates about y. Link 2 has mass m, centre of mass
``c = (cx, 0, cz)`` and inertia I about c (I_xy = I_yz = 0), all in joint 2's frame;
link 1 has inertia J1 about the z axis. Then M is diagonal, m22 is constant, G1 = 0 and

    a1 = J1 + m px^2 + (Ixx + Izz)/2 + m (cx^2 + cz^2)/2      a5 = 2 m px cz
    a2 = (Izz - Ixx)/2 + m (cx^2 - cz^2)/2                    a6 = Iyy + m (cx^2 + cz^2)
    a3 = -Ixz + m cx cz                                       a7 = -m g cz
    a4 = 2 m px cx                                            a8 = -m g cx

Why Table 1 cannot be met: a4/a8 = a5/a7 = -2 px/g for every such arm, but Table 1 gives
-0.36 and +1.28 (opposite signs); and sqrt(a2^2 + a3^2) <= a6/2 for every rigid body,
but Table 1 needs 5.13e-3 against 0.96e-3.
"""

from __future__ import annotations

import math
import re
import sys
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..checks import shown
from ..errors import ModelError
from ..robots.resources import bundled_dir
from .tables import table1

__all__ = [
    "BOUNDS",
    "ArmInertials",
    "arm_inertials",
    "deviation_table",
    "eq28_from_inertials",
    "eq28_parameters",
    "fit_table1",
    "urdf_text",
]

GRAVITY = 9.81  # [m/s^2], Pinocchio's default
LINK_LENGTH = 0.135  # [m], both links of the PHANToM Omni
BASE_HEIGHT = 0.1  # [m], height of joint 1 above the base link's origin (geometry only)
LINK1_THICKNESS = 0.01  # [m], RMS radius of link 1's mass about its axis

# The fit's free parameters, in order, with their bounds and units.
# m1, m2 [kg]; cx, cz [m] centre of mass of link 2; s_long, s_y, s_short [m]: RMS extents
# of link 2's mass about its centre of mass along its principal axes (s_long <= L/2: all
# mass at the two ends of a 0.135 m bar; s_y, s_short: the link's thickness); phi [rad]:
# the angle of the long principal axis from x, in the x-z plane.
BOUNDS = {
    "m1": (0.05, 0.5),
    "m2": (0.05, 0.5),
    "cx": (-0.05, LINK_LENGTH),
    "cz": (-0.02, 0.02),
    "s_long": (0.005, LINK_LENGTH / 2),
    "s_y": (0.005, 0.02),
    "s_short": (0.005, 0.02),
    "phi": (-math.pi / 2, math.pi / 2),
}


def eq28_from_inertials(J1: float, m: float, p, c, inertia, gravity: float = GRAVITY) -> np.ndarray:
    """(a1..a8) of eq. (28), printed m11, from the inertials named in the module docstring.

    J1 [kg·m^2]; m [kg]; p, c [m] (3-vectors); inertia [kg·m^2] (3x3, about c).
    """
    px = p[0]
    cx, cz = c[0], c[2]
    Ixx, Iyy, Izz, Ixz = inertia[0][0], inertia[1][1], inertia[2][2], inertia[0][2]
    return np.array(
        [
            J1 + m * px**2 + (Ixx + Izz) / 2 + m * (cx**2 + cz**2) / 2,
            (Izz - Ixx) / 2 + m * (cx**2 - cz**2) / 2,
            -Ixz + m * cx * cz,
            2 * m * px * cx,
            2 * m * px * cz,
            Iyy + m * (cx**2 + cz**2),
            -m * gravity * cz,
            -m * gravity * cx,
        ]
    )


def eq28_parameters(model: pin.Model, tol: float = 1e-12) -> np.ndarray:
    """(a1..a8) of eq. (28) realized by a Pinocchio model of a base-yaw + elbow arm.

    Raises :class:`ModelError` naming the first property the model lacks for eq. (28)'s
    structure (two revolute joints, z then y, no offset of joint 2 along y, link 2's
    centre of mass in the x-z plane with y a principal axis, gravity along -z).
    """

    def require(ok: bool, what: str) -> None:
        if not ok:
            raise ModelError(f"model {shown(model.name)} does not have the structure of eq. (28): {what}")

    require(model.njoints == 3, f"needs 2 joints, has {model.njoints - 1}")
    kinds = [model.joints[j].shortname() for j in (1, 2)]
    require(kinds == ["JointModelRZ", "JointModelRY"], f"needs joints RZ, RY, has {kinds}")
    require(np.allclose(model.jointPlacements[1].rotation, np.eye(3), atol=tol), "joint 1 is not vertical")
    placement = model.jointPlacements[2]
    require(np.allclose(placement.rotation, np.eye(3), atol=tol), "joint 2's frame is rotated")
    require(abs(placement.translation[1]) <= tol, "joint 2 is offset along y")
    link2 = model.inertias[2]
    c, inertia = np.array(link2.lever), np.array(link2.inertia)
    require(abs(c[1]) <= tol, "link 2's centre of mass is off the x-z plane")
    require(abs(inertia[0, 1]) <= tol and abs(inertia[1, 2]) <= tol, "y is not a principal axis of link 2")
    gravity = np.array(model.gravity.linear)
    require(np.allclose(gravity[:2], 0.0) and gravity[2] < 0, "gravity is not along -z")
    link1 = model.inertias[1]
    J1 = link1.inertia[2, 2] + link1.mass * (link1.lever[0] ** 2 + link1.lever[1] ** 2)
    return eq28_from_inertials(J1, link2.mass, placement.translation, c, inertia, -gravity[2])


@dataclass(frozen=True)
class ArmInertials:
    """Inertials of the fixture arm: for each link, mass [kg], centre of mass [m] and
    inertia about it [kg·m^2], in its joint's frame; ``p``: joint 2 in link 1's frame."""

    m1: float
    c1: np.ndarray
    I1: np.ndarray
    m2: float
    c2: np.ndarray
    I2: np.ndarray
    p: np.ndarray
    long_axis: np.ndarray  # unit vector of link 2's long principal axis
    s_long: float

    def eq28(self) -> np.ndarray:
        """(a1..a8) of this arm by the closed form."""
        J1 = self.I1[2, 2] + self.m1 * (self.c1[0] ** 2 + self.c1[1] ** 2)
        return eq28_from_inertials(J1, self.m2, self.p, self.c2, self.I2)


def _inertia_from_second_moments(mass: float, sigma: np.ndarray) -> np.ndarray:
    """Inertia about the centre of mass of a body whose mass second moments are
    ``mass * sigma`` (sigma symmetric PSD): I = tr(S) 1 - S. Every PSD sigma gives a
    physically realizable inertia (positive definite, triangle inequality)."""
    second = mass * sigma
    return np.trace(second) * np.eye(3) - second


def arm_inertials(theta) -> ArmInertials:
    """The fixture's inertials from the fit parameters ``theta`` (order of :data:`BOUNDS`)."""
    m1, m2, cx, cz, s_long, s_y, s_short, phi = (float(x) for x in theta)
    # Link 1: a uniform bar along x from the base axis to the elbow.
    sigma1 = np.diag([LINK_LENGTH**2 / 12, LINK1_THICKNESS**2, LINK1_THICKNESS**2])
    u = np.array([math.cos(phi), 0.0, math.sin(phi)])
    w = np.array([-math.sin(phi), 0.0, math.cos(phi)])
    sigma2 = s_long**2 * np.outer(u, u) + s_short**2 * np.outer(w, w) + s_y**2 * np.diag([0, 1.0, 0])
    return ArmInertials(
        m1=m1,
        c1=np.array([LINK_LENGTH / 2, 0.0, 0.0]),
        I1=_inertia_from_second_moments(m1, sigma1),
        m2=m2,
        c2=np.array([cx, 0.0, cz]),
        I2=_inertia_from_second_moments(m2, sigma2),
        p=np.array([LINK_LENGTH, 0.0, 0.0]),
        long_axis=u,
        s_long=s_long,
    )


def fit_table1(starts: int = 64, seed: int = 0):
    """Fit the arm's inertials to Table 1 within :data:`BOUNDS`.

    Criterion: least squares of the deviations in units of Table 1's ± column,
    sum(((a_i - table1_i) / range_i)^2), by scipy's bounded trust-region solver from
    ``starts`` starting points drawn uniformly in the bounds with ``seed``; the best is
    kept. Returns ``(theta, a_hat)``.
    """
    from scipy.optimize import least_squares

    nominal, half_width = table1()
    lower, upper = (np.array(side) for side in zip(*BOUNDS.values()))

    def residuals(theta):
        return (arm_inertials(theta).eq28() - nominal) / half_width

    rng = np.random.default_rng(seed)
    best = None
    for _ in range(starts):
        start = lower + rng.random(lower.size) * (upper - lower)
        result = least_squares(residuals, start, bounds=(lower, upper), xtol=1e-15, ftol=1e-15, gtol=1e-15)
        if best is None or result.cost < best.cost:
            best = result
    return best.x, arm_inertials(best.x).eq28()


def _num(x) -> str:
    return repr(float(x))  # shortest text that round-trips the float exactly


def _vec(x) -> str:
    return " ".join(_num(v) for v in x)


def _inertia_xml(inertia: np.ndarray) -> str:
    names = {"ixx": (0, 0), "ixy": (0, 1), "ixz": (0, 2), "iyy": (1, 1), "iyz": (1, 2), "izz": (2, 2)}
    return "<inertia " + " ".join(f'{k}="{_num(inertia[ij])}"' for k, ij in names.items()) + "/>"


def urdf_text(arm: ArmInertials) -> str:
    """The URDF of ``arm``, with primitive visual geometry and colours."""
    u = arm.long_axis
    pitch = math.atan2(u[0], u[2])  # rotates a cylinder's z axis onto u
    ends = [arm.c2 + arm.s_long * u, arm.c2 - arm.s_long * u]
    tip = max(ends, key=lambda e: float(np.linalg.norm(e)))
    half = LINK_LENGTH / 2
    return f"""<?xml version="1.0"?>
<!-- Generated by `python -m adsmc.paper.fixture` (adsmc/paper/fixture.py); do not edit by hand.
     A PHANToM-Omni-like 2-DOF arm (base yaw q1, elbow q2) with exactly the structure of
     eq. (28) of Liu, Liu, Sheng (2020); inertials fitted to Table 1 within physical bounds. -->
<robot name="paper_2dof">
  <material name="grey"><color rgba="0.55 0.57 0.6 1"/></material>
  <material name="blue"><color rgba="0.15 0.4 0.8 1"/></material>
  <material name="orange"><color rgba="0.95 0.5 0.1 1"/></material>
  <material name="dark"><color rgba="0.2 0.2 0.22 1"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 {shown(BASE_HEIGHT / 2)}" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="{shown(BASE_HEIGHT)}"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="base_yaw" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 {shown(BASE_HEIGHT)}" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.75" upper="1.75" effort="1.0" velocity="10.0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="{_vec(arm.c1)}" rpy="0 0 0"/>
      <mass value="{_num(arm.m1)}"/>
      {_inertia_xml(arm.I1)}
    </inertial>
    <visual>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.02"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="{shown(half)} 0 0" rpy="0 {shown(math.pi / 2)} 0"/>
      <geometry><cylinder radius="0.01" length="{shown(LINK_LENGTH)}"/></geometry>
      <material name="blue"/>
    </visual>
    <visual>
      <origin xyz="{shown(LINK_LENGTH)} 0 0" rpy="{shown(math.pi / 2)} 0 0"/>
      <geometry><cylinder radius="0.018" length="0.04"/></geometry>
      <material name="dark"/>
    </visual>
  </link>

  <joint name="elbow" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="{_vec(arm.p)}" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="1.0" velocity="10.0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="{_vec(arm.c2)}" rpy="0 0 0"/>
      <mass value="{_num(arm.m2)}"/>
      {_inertia_xml(arm.I2)}
    </inertial>
    <visual>
      <origin xyz="{_vec(arm.c2)}" rpy="0 {_num(pitch)} 0"/>
      <geometry><cylinder radius="0.008" length="{_num(2 * arm.s_long)}"/></geometry>
      <material name="orange"/>
    </visual>
    <visual>
      <origin xyz="{_vec(ends[0])}" rpy="0 0 0"/>
      <geometry><sphere radius="0.014"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="{_vec(ends[1])}" rpy="0 0 0"/>
      <geometry><sphere radius="0.014"/></geometry>
      <material name="dark"/>
    </visual>
  </link>

  <joint name="tip_joint" type="fixed">
    <parent link="link2"/>
    <child link="tip"/>
    <origin xyz="{_vec(tip)}" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
"""


def deviations(a_hat, nominal, half_width) -> list:
    """``a_hat`` against Table 1, one dict per parameter: its name, Table 1's value and
    ± (SI units), a_hat, and the deviation in units of the ±."""
    return [{"parameter": f"a{i}", "table1": float(t), "half_width": float(s), "a_hat": float(a), "deviation": float((a - t) / s)}
            for i, (a, t, s) in enumerate(zip(a_hat, nominal, half_width), start=1)]


def deviation_table(a_hat, nominal, half_width) -> str:
    """Markdown table of :func:`deviations`, the values in units of 1e-3."""
    rows = ["| | Table 1 (1e-3) | ± (1e-3) | a_hat (1e-3) | deviation (σ) |", "|---|---|---|---|---|"]
    for row in deviations(a_hat, nominal, half_width):
        rows.append(f"| {row['parameter']} | {row['table1'] * 1e3:.2f} | {row['half_width'] * 1e3:.2f} | "
                    f"{row['a_hat'] * 1e3:.4f} | {row['deviation']:+.2f} |")
    return "\n".join(rows)


def main() -> int:
    theta, a_hat = fit_table1()
    arm = arm_inertials(theta)
    urdf = bundled_dir("urdf") / "paper_2dof.urdf"
    urdf.write_text(urdf_text(arm), encoding="utf-8")
    robot_file = bundled_dir("robots") / "paper_2dof.toml"
    line = "a_hat = [" + ", ".join(repr(float(a)) for a in a_hat) + "]"
    text, count = re.subn(r"(?m)^a_hat = \[.*\]$", line, robot_file.read_text(encoding="utf-8"))
    if count != 1:
        raise SystemExit(f"{robot_file}: expected one 'a_hat = [...]' line, found {count}")
    robot_file.write_text(text, encoding="utf-8")
    nominal, half_width = table1()
    chi2 = float(np.sum(((a_hat - nominal) / half_width) ** 2))
    print(f"wrote {urdf} and {robot_file}")
    print("theta:", ", ".join(f"{k}={v:.6g}" for k, v in zip(BOUNDS, theta)))
    print(f"chi^2 = {chi2:.2f}")
    print(deviation_table(a_hat, nominal, half_width))
    return 0


if __name__ == "__main__":
    sys.exit(main())
