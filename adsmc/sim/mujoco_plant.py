"""MuJoCo as the plant: an independent physics engine steps the same robot the
controllers' model came from (its URDF), under the torque the actuators apply.

MuJoCo reads the URDF itself, with ``<mujoco><compiler discardvisual="true"
fusestatic="false" angle="radian"/></mujoco>`` added (static bodies kept, so tool frames
stay; angles in radians) and the visual and collision geometry dropped: the dynamics
need none, and MuJoCo cannot resolve ``package://`` meshes. What MuJoCo adds that the
URDF does not say is the plant's, not the controllers' model's, and off unless asked for:
``armature`` [kg·m²], joint ``damping`` [N·m·s/rad] and ``frictionloss`` [N·m], and the
URDF's position limits as constraints (``limits``). The URDF's own damping and friction
(which MuJoCo would import) are left to the scenario's ``friction``, as for the Pinocchio
plant, so they are not applied twice.

Torques go in through ``qfrc_applied`` (the scenario clips them to its actuator limits
first), with the scenario's friction torque and the matched disturbance d2 as M(q) d2,
both held over the control period like the torque. A mismatched disturbance d1 (q' = v
+ d1) has no place in MuJoCo's state and is refused.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree

import numpy as np

from ..checks import NONNEGATIVE, POSITIVE, choice, flag, instance, number, per_joint
from ..dynamics.robot import RobotDynamics
from ..errors import InputError, MissingDependencyError, ModelError
from .plants import MAX_SUBSTEPS, Plant

__all__ = ["INTEGRATORS", "MuJoCoPlant", "mujoco_model"]

#: the integrators offered, by MuJoCo's names
INTEGRATORS = ("Euler", "implicitfast", "RK4")


def _mujoco():
    try:
        import mujoco
    except ImportError:
        raise MissingDependencyError("MuJoCoPlant needs MuJoCo: pip install 'adsmc[mujoco]'") from None
    return mujoco


def mujoco_model(robot: RobotDynamics):
    """MuJoCo's model of ``robot``'s URDF for dynamics (module doc).

    Returns
    -------
    mujoco.MjModel

    Raises
    ------
    InputError
        ``robot`` has no URDF (e.g. the closed-form eq. (28): no body to simulate).
    ModelError
        MuJoCo cannot compile it (its message, on one line).
    """
    mujoco = _mujoco()
    instance("robot", robot, RobotDynamics, "an adsmc RobotDynamics (a robot loaded from a URDF)")
    if robot.urdf_path is None:
        raise InputError(f"robot {robot.name!r} has no URDF for MuJoCo to load")
    root = ElementTree.parse(robot.urdf_path).getroot()
    for link in root.findall("link"):
        for element in link.findall("visual") + link.findall("collision"):
            link.remove(element)
    for old in root.findall("mujoco"):
        root.remove(old)
    extension = ElementTree.SubElement(root, "mujoco")
    ElementTree.SubElement(extension, "compiler", discardvisual="true", fusestatic="false", angle="radian")
    try:
        return mujoco.MjModel.from_xml_string(ElementTree.tostring(root, encoding="unicode"))
    except ValueError as error:
        raise ModelError(f"{robot.urdf_path}: MuJoCo cannot load it: {' '.join(str(error).split())}") from None


class MuJoCoPlant(Plant):
    """MuJoCo steps ``robot`` (module doc).

    Parameters
    ----------
    robot : RobotDynamics
        The robot as Pinocchio loaded it from its URDF; it names the joints and the
        configuration space of the run.
    integrator : {"RK4", "Euler", "implicitfast"}
        MuJoCo's integrator.
    timestep : number, optional
        MuJoCo's step [s]; it must divide the control period. Default: one step per
        control period.
    armature, damping, frictionloss : number or one per joint
        What the plant has beyond the URDF [kg·m², N·m·s/rad, N·m], >= 0 (default 0).
    limits : bool
        Enforce the URDF's position limits as MuJoCo constraints.

    Raises
    ------
    MissingDependencyError
        MuJoCo is not installed.
    InputError
        A bad argument; ModelError if MuJoCo cannot load the robot.
    """

    def __init__(self, robot: RobotDynamics, integrator: str = "RK4", timestep: float | None = None, armature=0.0,
                 damping=0.0, frictionloss=0.0, limits: bool = False):
        mujoco = _mujoco()
        self.dynamics = robot
        self.model = model = mujoco_model(robot)
        self.integrator = choice("integrator", integrator, INTEGRATORS)
        self.timestep = None if timestep is None else number("timestep", timestep, POSITIVE, "s")
        model.opt.integrator = {"Euler": mujoco.mjtIntegrator.mjINT_EULER, "RK4": mujoco.mjtIntegrator.mjINT_RK4,
                                "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST}[integrator]
        self._advance = {"Euler": mujoco.mj_Euler, "implicitfast": mujoco.mj_implicit,
                         "RK4": lambda m, d: mujoco.mj_RungeKutta(m, d, 4)}[integrator]
        self._forward, self._step = mujoco.mj_forward, mujoco.mj_step
        self._q_address, self._v_address, self._circle = self._layout(mujoco, robot, model)
        nv = robot.nv
        model.dof_armature[self._v_address] = per_joint("armature", armature, nv, NONNEGATIVE, "kg m^2")
        model.dof_damping[self._v_address] = per_joint("damping", damping, nv, NONNEGATIVE, "N m s/rad")
        model.dof_frictionloss[self._v_address] = per_joint("frictionloss", frictionloss, nv, NONNEGATIVE, "N m")
        limits = flag("limits", limits)
        if not limits:
            model.jnt_limited[:] = 0
        # nothing beyond the URDF: MuJoCo's dynamics are the model's (M and bias forces agree to 1e-12)
        self._as_urdf = not limits and not (model.dof_armature.any() or model.dof_damping.any() or
                                            model.dof_frictionloss.any())
        self.data, self._probe = mujoco.MjData(model), mujoco.MjData(model)
        # MuJoCo's order is Pinocchio's for most robots: then states are copied whole
        self._same_order = not self._circle and np.array_equal(self._q_address, np.arange(robot.nq)) and np.array_equal(
            self._v_address, np.arange(robot.nv))
        self._h = None
        self._check_same_dynamics(mujoco)

    @staticmethod
    def _layout(mujoco, robot, model):
        """Where each of Pinocchio's coordinates and velocities is in MuJoCo's qpos and
        qvel (joints matched by name), and Pinocchio's (cos, sin) pairs of continuous
        joints, which MuJoCo holds as one angle."""
        q_address, v_address, circle = np.empty(robot.nq, dtype=int), np.empty(robot.nv, dtype=int), []
        for index in range(1, robot.model.njoints):
            joint, name = robot.model.joints[index], robot.model.names[index]
            found = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if found < 0 or joint.nv != 1:
                raise ModelError(f"MuJoCo's model of {robot.name!r} has no joint {name!r} with one degree of freedom")
            v_address[joint.idx_v] = model.jnt_dofadr[found]
            if joint.nq == 2:  # continuous: Pinocchio's (cos, sin), MuJoCo's angle
                circle.append((joint.idx_q, model.jnt_qposadr[found]))
                q_address[joint.idx_q: joint.idx_q + 2] = -1
            else:
                q_address[joint.idx_q] = model.jnt_qposadr[found]
        if model.nv != robot.nv:
            raise ModelError(f"MuJoCo's model of {robot.name!r} has {model.nv} degrees of freedom, Pinocchio's {robot.nv}")
        return q_address, v_address, circle

    def _check_same_dynamics(self, mujoco) -> None:
        """Refuse a robot whose Pinocchio model is not its URDF's (a payload or scaled
        inertials added in code): MuJoCo reads the URDF and would step another robot.
        M and the bias forces are compared at three random states."""
        robot, model, probe = self.dynamics, self.model, self._probe
        armature = model.dof_armature.copy()
        model.dof_armature[:] = 0.0
        rng, worst = np.random.default_rng(0), 0.0
        for _ in range(3):
            q = robot.integrate(robot.neutral(), rng.uniform(-1.0, 1.0, robot.nv))
            v = rng.uniform(-1.0, 1.0, robot.nv)
            self._put(probe, q, v)
            mujoco.mj_forward(model, probe)
            full = np.zeros((model.nv, model.nv))
            mujoco.mj_fullM(model, probe, full)
            M, bias = full[np.ix_(self._v_address, self._v_address)], probe.qfrc_bias[self._v_address]
            M_pin, bias_pin = robot.mass_matrix(q), robot.nonlinear_effects(q, v)
            worst = max(worst, np.abs(M - M_pin).max() / np.abs(M_pin).max(),
                        np.abs(bias - bias_pin).max() / max(1.0, np.abs(bias_pin).max()))
        model.dof_armature[:] = armature
        if worst > 1e-9:
            raise InputError(f"MuJoCoPlant steps {robot.name!r}'s URDF ({robot.urdf_path}), whose dynamics are not this "
                             f"robot's (relative difference {worst:.2g}: a payload or inertials changed in code?); "
                             "write the change into a URDF")

    # -- state in Pinocchio's coordinates -------------------------------------------------
    def _put(self, data, q, v) -> None:
        if self._same_order:
            data.qpos[:], data.qvel[:] = q, v
            return
        plain = self._q_address >= 0
        data.qpos[self._q_address[plain]] = q[plain]
        for i, address in self._circle:
            data.qpos[address] = np.arctan2(q[i + 1], q[i])
        data.qvel[self._v_address] = v

    def _get(self, data) -> tuple[np.ndarray, np.ndarray]:
        if self._same_order:
            return data.qpos.copy(), data.qvel.copy()
        q = np.empty(self.dynamics.nq)
        plain = self._q_address >= 0
        q[plain] = data.qpos[self._q_address[plain]]
        for i, address in self._circle:
            q[i], q[i + 1] = np.cos(data.qpos[address]), np.sin(data.qpos[address])
        return q, data.qvel[self._v_address].copy()

    def _force(self, t, q, v, tau) -> np.ndarray:
        """The generalised force held over a period: tau, friction, M(q) d2."""
        if self._plain:
            return tau
        force = tau if self.friction is None else tau + self.friction.torque(v)
        d2 = self.d2(t, q, v)
        return force if d2 is None else force + self.dynamics.mass_matrix(q) @ d2

    def _set_force(self, data, t, q, v, tau) -> None:
        if self._same_order:
            data.qfrc_applied[:] = self._force(t, q, v, tau)
        else:
            data.qfrc_applied[self._v_address] = self._force(t, q, v, tau)

    def _acceleration_of(self, data) -> np.ndarray:
        return data.qacc.copy() if self._same_order else data.qacc[self._v_address].copy()

    # -- Plant --------------------------------------------------------------------------
    def start(self, q0, v0, disturbance, friction) -> None:
        if disturbance.d1 is not None:
            raise InputError("MuJoCoPlant cannot apply a mismatched disturbance d1 (q' = v + d1): MuJoCo's "
                             "configuration moves with its velocity; use the Pinocchio plant for d1")
        super().start(q0, v0, disturbance, friction)
        self._plain = friction is None and disturbance.d2 is None
        self.data.qfrc_applied[:] = 0.0
        self._put(self.data, self.q, self.v)

    def acceleration_at(self, t, q, v, tau) -> np.ndarray:
        probe = self._probe
        self._put(probe, q, v)
        self._set_force(probe, t, q, v, tau)
        self._forward(self.model, probe)
        return self._acceleration_of(probe)

    def _steps(self, model) -> bool:
        return model is self.dynamics and self._as_urdf  # MuJoCo's forward dynamics equal Pinocchio's to 1e-12

    def step(self, t, tau, dt) -> np.ndarray:
        if dt != self._h:
            self._substeps = self._check_timestep(dt)
            self.model.opt.timestep, self._h = dt / self._substeps, dt
        model, data = self.model, self.data
        self._set_force(data, t, self.q, self.v, tau)
        self._forward(model, data)
        first = self._acceleration_of(data)
        self._advance(model, data)
        for _ in range(self._substeps - 1):
            self._step(model, data)
        self.q, self.v = self._get(data)
        return first

    def _check_timestep(self, dt: float) -> int:
        """MuJoCo steps per control period ``dt``."""
        h = dt if self.timestep is None else self.timestep
        substeps = round(dt / h)
        if substeps < 1 or abs(substeps * h - dt) > 1e-9 * dt:
            raise InputError(f"MuJoCoPlant timestep must divide the control period dt = {dt:g} s, got {h:g} s")
        if substeps > MAX_SUBSTEPS:
            raise InputError(f"MuJoCoPlant timestep must be at least dt/{MAX_SUBSTEPS} = {dt / MAX_SUBSTEPS:g} s, got {h:g} s")
        return substeps
