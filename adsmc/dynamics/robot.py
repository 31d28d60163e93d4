"""Pinocchio-backed dynamics of any fixed-base robot.

Pinocchio supplies M(q) by CRBA, n(q, v) = C v + G by RNEA, forward dynamics by ABA and
the Lie-group operations ``difference`` / ``integrate``, so continuous joints (nq = 2,
nv = 1) and prismatic joints work unchanged.

Mimic joints (:mod:`adsmc.robots.mimic`) are Pinocchio's: a follower has no coordinate of
its own, and its body moves with its leader. Pinocchio's ABA does not take them, so the
forward dynamics of a robot with mimic joints are M(q)^-1 (tau - n(q, v)) by CRBA, RNEA
and a Cholesky solve (LAPACK's ``dposv``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

from ..checks import POSITIVE, number, per_joint, shown, text
from ..errors import InputError, NotPositiveDefiniteError
from ..resources import check_model_fits
from .base import Dynamics

__all__ = ["RobotDynamics"]


class RobotDynamics(Dynamics):
    """Dynamics of the Pinocchio ``model``; build it with :func:`adsmc.load_robot`.

    ``model`` and ``data`` are the Pinocchio objects, public for code that calls
    Pinocchio directly in a hot loop. ``urdf_path`` or ``mjcf_path``, ``robot_file`` and
    ``package_dirs`` say where the model, its defaults and its meshes came from (the
    viewer and MuJoCo need them; no output may overwrite them); ``home`` is the robot
    file's default configuration, or the middle of the limits (:meth:`mid_configuration`);
    ``scenario`` its default study
    (the ``[scenario]`` table, see :mod:`adsmc.robots.robot_file`), ``motion_limits`` what the
    file says of the joints' motion beyond the model (``acceleration``, ``jerk``: the
    ``[limits]`` table), ``mujoco`` what
    a MuJoCo plant adds (the ``[mujoco]`` table) and ``gains`` the gains that suit it, per
    controller (the ``[gains.<controller>]`` tables); ``locked_joints`` {name: position
    [rad, m]} the joints of the file held still, which the model does not have.

    ``joint_ids`` are the Pinocchio indices of the joints that have coordinates (in
    order; ``joint_names`` names them), ``mimics`` {follower: (leader, multiplier,
    offset [rad, m])} the mimic joints that follow them (:mod:`adsmc.robots.mimic`).
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        name: str,
        urdf_path: Path | None = None,
        mjcf_path: Path | None = None,
        robot_file: Path | None = None,
        package_dirs: tuple[Path, ...] = (),
        home=None,
        description: str = "",
        scenario: dict | None = None,
        limits: dict | None = None,
        mujoco: dict | None = None,
        gains: dict | None = None,
        locked_joints: dict | None = None,
    ):
        self.model = model
        check_model_fits(model, f"the dynamics of {name} ({model.njoints - 1} joints)")
        self.data = pin.Data(model)  # in place: createData() would hold a copy too
        self.name = name
        self.description = description
        self.urdf_path = urdf_path
        self.mjcf_path = mjcf_path
        self.robot_file = robot_file
        self.package_dirs = tuple(package_dirs)
        self.nq = model.nq
        self.nv = model.nv
        self.joint_ids = tuple(i for i in range(1, model.njoints) if model.joints[i].nv > 0)
        self.joint_names = tuple(model.names[i] for i in self.joint_ids)
        self.mimics = {model.names[follower]: (model.names[leader], model.joints[follower].extract().scaling,
                                               model.joints[follower].extract().offset)
                       for leader, follower in zip(model.mimicked_joints, model.mimicking_joints)}
        self._joint_units = tuple("m" if _prismatic(model.joints[i]) else "rad" for i in self.joint_ids)
        self.lower_position_limit = np.array(model.lowerPositionLimit, dtype=float)
        self.upper_position_limit = np.array(model.upperPositionLimit, dtype=float)
        self.velocity_limit = np.array(model.velocityLimit, dtype=float)
        self.effort_limit = np.array(model.effortLimit, dtype=float)
        self.damping = np.array(model.damping, dtype=float)
        self.friction = np.array(model.friction, dtype=float)
        self.home = self.mid_configuration() if home is None else self._q(home)
        self.scenario = dict(scenario or {})
        self.motion_limits = dict(limits or {})
        self.mujoco = dict(mujoco or {})
        self.gains = {controller: dict(values) for controller, values in (gains or {}).items()}
        self.locked_joints = dict(locked_joints or {})
        #: True for a copy whose inertias were changed in code (:meth:`with_payload`,
        #: :meth:`with_inertials`): its file no longer describes them
        self.inertias_changed = False
        self._lower_triangle = np.tril_indices(self.nv, -1)

    @property
    def joint_units(self) -> tuple[str, ...]:
        """The unit of each joint's position: "m" for a prismatic joint, "rad" otherwise."""
        return self._joint_units

    def mass_matrix(self, q) -> np.ndarray:
        M = self._crba(self._q(q))
        M[self._lower_triangle] = M.T[self._lower_triangle]  # CRBA may fill only the upper triangle
        return M

    def _crba(self, q) -> np.ndarray:
        """CRBA's M(q) (its upper triangle). With mimic joints, in Pinocchio's WORLD
        convention: its default (LOCAL) one, on a Data used before, adds to M where a
        joint sits below a mimic joint (measured with Pinocchio 4.1)."""
        if self.mimics:
            return pin.crba(self.model, self.data, q, pin.Convention.WORLD)
        return pin.crba(self.model, self.data, q)

    def nonlinear_effects(self, q, v) -> np.ndarray:
        return pin.nonLinearEffects(self.model, self.data, self._q(q), self._v(v))

    def gravity(self, q) -> np.ndarray:
        return pin.computeGeneralizedGravity(self.model, self.data, self._q(q))

    def coriolis_matrix(self, q, v) -> np.ndarray:
        q, v = self._q(q), self._v(v)
        if not self.mimics:
            return pin.computeCoriolisMatrix(self.model, self.data, q, v)
        # Pinocchio 4.1's is wrong with mimic joints; the Christoffel C(q, x) y is symmetric in
        # x and y, so C(q, v) e_j = (h(v + e_j) - h(v - e_j)) / 4 with h(x) = C(q, x) x, by RNEA
        zero = np.zeros(self.nv)
        def h(x):
            return pin.rnea(self.model, self.data, q, x, zero)
        return np.column_stack([(h(v + e) - h(v - e)) / 4 for e in np.eye(self.nv)])

    def inverse_dynamics_unchecked(self, q, v, a) -> np.ndarray:
        return pin.rnea(self.model, self.data, q, v, a)

    def forward_dynamics_unchecked(self, q, v, tau) -> np.ndarray:
        if self.mimics:  # ABA takes no mimic joints
            return self._forward_by_cholesky(q, v, tau)
        return pin.aba(self.model, self.data, q, v, tau)

    def _forward_by_cholesky(self, q, v, tau) -> np.ndarray:
        """M(q)^-1 (tau - n(q, v)) by CRBA (its upper triangle), RNEA and Cholesky."""
        M = self._crba(q)
        _, a, info = lapack.dposv(M, tau - pin.nonLinearEffects(self.model, self.data, q, v))
        if info:
            raise NotPositiveDefiniteError(f"the mass matrix is not positive definite at q = {shown(q)}")
        return a

    def difference_unchecked(self, q0, q1) -> np.ndarray:
        return pin.difference(self.model, q0, q1)

    def neutral(self) -> np.ndarray:
        return pin.neutral(self.model)

    def tangent_layout(self) -> np.ndarray | None:
        rows = []
        for joint in (self.model.joints[i] for i in self.joint_ids):
            if joint.shortname().startswith("JointModelRUB"):  # continuous: (cos, sin) -> angle
                rows.append((joint.idx_q, 1))
            elif joint.nq == joint.nv == 1:  # revolute or prismatic
                rows.append((joint.idx_q, 0))
            else:
                return None
        return np.array(rows, dtype=int).reshape(self.nv, 2)

    @property
    def body_names(self) -> tuple[str, ...]:
        """The name of the joint that moves each body, in Pinocchio's order: every joint of
        the model, mimic joints included (one body each)."""
        return tuple(self.model.names[1:])

    @property
    def last_frame(self) -> str:
        """The name of the model's last frame: the end effector of a serial arm (UR5's tool0)."""
        return self.model.frames[len(self.model.frames) - 1].name

    def with_payload(self, mass: float, frame: str | None = None, radius: float = 0.02) -> "RobotDynamics":
        """A copy of this robot carrying a solid sphere of ``mass`` [kg] and ``radius`` [m]
        centred on ``frame`` (default: the model's last frame, the end effector).

        Returns
        -------
        RobotDynamics

        Raises
        ------
        InputError
            ``mass`` or ``radius`` is not a number > 0, or the frame is not in the model.
        """
        mass, radius = number("payload mass", mass, POSITIVE, "kg"), number("payload radius", radius, POSITIVE, "m")
        model = pin.Model(self.model)
        name = self.last_frame if frame is None else text("payload frame", frame)
        if not model.existFrame(name):
            known = ", ".join(f.name for f in model.frames if f.type == pin.FrameType.BODY)
            raise InputError(f"payload frame {shown(name)} is not in {shown(self.name)} (body frames: {known})")
        matching = [f for f in model.frames if f.name == name]
        if len(matching) > 1:  # e.g. an MJCF joint and site of one name
            kinds = ", ".join(str(f.type).rpartition(".")[2].lower() for f in matching)
            raise InputError(f"payload frame {shown(name)} names {len(matching)} frames of {shown(self.name)} ({kinds}); "
                             "rename one in the model file")
        placed = matching[0]
        sphere = pin.Inertia.FromSphere(mass, radius)
        model.inertias[placed.parentJoint] = model.inertias[placed.parentJoint] + placed.placement.act(sphere)
        return self._copy(model, f"{self.name} + {mass:g} kg at {name}")

    def with_inertials(self, mass_factors, inertia_factors) -> "RobotDynamics":
        """A copy of this robot whose body i (the body moved by joint i, in Pinocchio's
        joint order, mimic joints included: :attr:`body_names`) has its mass scaled by
        ``mass_factors[i]`` and its rotational inertia about its centre of mass by
        ``inertia_factors[i]`` (each > 0; the centre of mass stays). Scaling by positive
        numbers keeps every body physically consistent: mass > 0, the inertia positive
        definite and within the triangle inequalities.

        Returns
        -------
        RobotDynamics

        Raises
        ------
        InputError
            A factor is not > 0, or the robot has a joint of more than one degree of freedom.
        """
        if any(joint.nv > 1 for joint in self.model.joints[1:]):
            raise InputError(f"with_inertials needs one degree of freedom per joint; {shown(self.name)} has others")
        factors = [per_joint(name, value, len(self.body_names)) for name, value in
                   (("mass_factors", mass_factors), ("inertia_factors", inertia_factors))]
        model = pin.Model(self.model)
        for i, (mass, inertia) in enumerate(zip(*factors), start=1):
            body = model.inertias[i]
            model.inertias[i] = pin.Inertia(body.mass * mass, body.lever, body.inertia * inertia)
        return self._copy(model, f"{self.name} with scaled inertials")

    def _copy(self, model: pin.Model, name: str) -> "RobotDynamics":
        """This robot with the inertias of ``model``, changed in code (so marked)."""
        changed = RobotDynamics(
            model,
            name=name,
            urdf_path=self.urdf_path,
            mjcf_path=self.mjcf_path,
            robot_file=self.robot_file,
            package_dirs=self.package_dirs,
            home=self.home,
            description=self.description,
            scenario=self.scenario,
            limits=self.motion_limits,
            mujoco=self.mujoco,
            gains=self.gains,
            locked_joints=self.locked_joints,
        )
        changed.inertias_changed = True
        return changed

    def mid_configuration(self) -> np.ndarray:
        """The middle of each joint's position limits where both are finite (neutral
        otherwise; a continuous joint at angle 0): the home of a robot whose robot file
        gives none, so that its default scenario starts within the limits (many arms'
        neutral configuration is not).

        Returns
        -------
        numpy.ndarray
            Shape (nq,).
        """
        q = self.neutral()
        for joint in (self.model.joints[i] for i in self.joint_ids):
            if joint.nq == joint.nv:  # revolute or prismatic: limits apply
                span = slice(joint.idx_q, joint.idx_q + joint.nq)
                low, high = self.lower_position_limit[span], self.upper_position_limit[span]
                finite = np.isfinite(low) & np.isfinite(high)
                q[span][finite] = 0.5 * (low[finite] + high[finite])
        return q

    def random_configuration(self, rng=None) -> np.ndarray:
        """A configuration drawn uniformly within the position limits (clipped to ±pi for
        revolute joints, whose limits are often ±2pi); continuous joints get a uniform
        angle. ``rng``: a seed or ``numpy.random.Generator``.

        Returns
        -------
        numpy.ndarray
            Shape (nq,).
        """
        rng = np.random.default_rng(rng)
        low, high = np.full(self.nv, -np.pi), np.full(self.nv, np.pi)
        for joint in (self.model.joints[i] for i in self.joint_ids):
            if joint.nq == joint.nv:  # revolute or prismatic: limits apply; neutral is 0
                span = slice(joint.idx_v, joint.idx_v + joint.nv)
                limits = slice(joint.idx_q, joint.idx_q + joint.nq)
                low[span] = np.maximum(self.lower_position_limit[limits], -np.pi)
                high[span] = np.minimum(self.upper_position_limit[limits], np.pi)
        return pin.integrate(self.model, self.neutral(), rng.uniform(low, high))

    def integrate(self, q, v) -> np.ndarray:
        return pin.integrate(self.model, self._q(q), self._v(v))


def _prismatic(joint) -> bool:
    """Whether a Pinocchio joint slides (its position in m): along an axis of its frame, or
    along any axis."""
    return joint.shortname() in ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned")
