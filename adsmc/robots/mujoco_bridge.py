"""Between a robot loaded by Pinocchio and MuJoCo's model of the same file: MuJoCo's
model of it, where each of Pinocchio's coordinates sits in MuJoCo's state, and how far
apart the two engines' mass matrices and bias forces are.

MuJoCo reads the robot's own file. A URDF gets ``<mujoco><compiler discardvisual="true"
fusestatic="false" angle="radian"/></mujoco>`` (static bodies kept, so tool frames stay;
angles in radians) and loses its visual and collision geometry: the dynamics need none,
and MuJoCo cannot resolve ``package://`` meshes. An MJCF is MuJoCo's own format and is
read as it is. Contacts and the MJCF's actuators are off: Pinocchio's rigid-body
dynamics have no contacts, and the plant's torque is the controllers'.

MuJoCo is an optional dependency (``pip install 'adsmc[mujoco]'``), imported only here.
Its warnings (of the compiler, of a step) become Python ``RuntimeWarning``s instead of
lines on stdout and a ``MUJOCO_LOG.TXT`` written into the working folder.
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ElementTree

import numpy as np

from ..checks import shown
from ..errors import InputError, ModelError
from ..optional import require
from .urdf import moving_links

__all__ = ["SAME_DYNAMICS", "Layout", "cannot_load", "copy_inertias", "dynamics_difference", "held_warnings", "import_mujoco",
           "mujoco_model", "raise_held_warnings"]

#: the largest relative difference of M and bias forces at which two models are the same robot
SAME_DYNAMICS = 1e-9


def import_mujoco(needed_by: str):
    """The ``mujoco`` module, or a MissingDependencyError that names ``needed_by`` and the
    install command."""
    mujoco = require("mujoco", "mujoco", needed_by, "MuJoCo")
    if mujoco.get_mju_user_warning() is None:  # a handler the user installed is kept
        mujoco.set_mju_user_warning(_warn)
    return mujoco


#: MuJoCo's warnings waiting for MuJoCo to return (:func:`raise_held_warnings`)
held_warnings: list = []
#: True while a plant's step calls MuJoCo: its warnings wait until the step knows whether
#: its run diverged, whose error says what they meant
holding = False


def _warn(message: str) -> None:
    """MuJoCo's warning as a RuntimeWarning. This runs inside MuJoCo's C code, where an
    exception would abort the process: a warning that a filter turns into an error, or
    one given while :data:`holding`, is held, and :func:`raise_held_warnings` issues it
    once MuJoCo has returned."""
    if not holding:
        try:
            warnings.warn(f"MuJoCo: {message}", RuntimeWarning, stacklevel=2)
            return
        except Exception:  # an error filter: never raise into C
            pass
    held_warnings.append(message)


def raise_held_warnings() -> None:
    """Issue, now in Python, the warnings MuJoCo held; under a filter that makes them
    errors, the first one's exception is raised and the others are dropped."""
    pending = held_warnings[:]
    held_warnings.clear()
    for message in pending:
        warnings.warn(f"MuJoCo: {message}", RuntimeWarning, stacklevel=2)


def cannot_load(path, error: ValueError) -> ModelError:
    """MuJoCo's error compiling ``path``, on one line. What it warned of before it failed
    is dropped: the error says what matters."""
    held_warnings.clear()
    return ModelError(f"{path}: MuJoCo cannot load it: {' '.join(str(error).split())}")


def mujoco_model(robot):
    """MuJoCo's model of ``robot``'s URDF or MJCF, for dynamics (module doc).

    Returns
    -------
    mujoco.MjModel

    Raises
    ------
    InputError
        ``robot`` has no model file (e.g. the closed-form eq. (28): no body to simulate),
        or is an MJCF with locked joints (a URDF's are made fixed joints).
    ModelError
        MuJoCo cannot compile it (its message, on one line).
    """
    mujoco = import_mujoco("MuJoCo's model of a robot")
    mjcf, urdf = getattr(robot, "mjcf_path", None), getattr(robot, "urdf_path", None)
    if mjcf is None and urdf is None:
        raise InputError(f"robot {shown(getattr(robot, 'name', robot))} has no URDF or MJCF for MuJoCo to load (a model "
                         "built in code, such as eq. (28), has no body to simulate)")
    locked = getattr(robot, "locked_joints", {})
    if locked and mjcf is not None:
        raise InputError(f"robot {shown(robot.name)} has locked joints ({', '.join(locked)}); an MJCF's joints cannot be locked "
                         "for MuJoCo yet (a URDF's can): use the Pinocchio plant")
    try:
        if mjcf is not None:
            model = mujoco.MjModel.from_xml_path(str(mjcf))
        else:
            model = mujoco.MjModel.from_xml_string(_urdf_for_dynamics(urdf, locked))
    except ValueError as error:
        raise cannot_load(mjcf or urdf, error) from None
    raise_held_warnings()
    # no contacts (Pinocchio's rigid-body dynamics have none), no MJCF actuators: the plant's torque is the controllers'
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_ACTUATION
    return model


def _urdf_for_dynamics(urdf, locked: dict) -> str:
    """The URDF's text for MuJoCo: no geometry, MuJoCo's compiler options, each joint of
    ``locked`` ({name: position [rad, m]}) a fixed joint at that position, and no inertia
    on a link welded to the world (it takes no part in the dynamics, and MuJoCo refuses
    one that is not positive definite, as Tiago's antennas have). Where a body with mass
    has a principal moment 0 (a thin rod's, as the finger_edu's), MuJoCo's
    ``boundinertia`` of 1e-12 kg·m² lets MuJoCo take it, which Pinocchio takes as it
    is: the two engines' dynamics are compared afterwards all the same."""
    root = ElementTree.parse(urdf).getroot()
    for joint in root.findall("joint"):
        if joint.get("name") in locked:
            _fix(joint, locked[joint.get("name")])
    moving = moving_links(root, root.findall("joint"))
    for link in root.findall("link"):
        for element in link.findall("visual") + link.findall("collision") + (
                [] if link.get("name") in moving else link.findall("inertial")):
            link.remove(element)
    for old in root.findall("mujoco"):
        root.remove(old)
    extension = ElementTree.SubElement(root, "mujoco")
    bound = {"boundinertia": "1e-12"} if any(_singular_inertia(link) for link in root.findall("link")) else {}
    ElementTree.SubElement(extension, "compiler", discardvisual="true", fusestatic="false", angle="radian", **bound)
    return ElementTree.tostring(root, encoding="unicode")


def _singular_inertia(link) -> bool:
    """Whether the (checked) URDF ``link`` has mass with a principal moment of inertia 0."""
    mass, inertia = link.find("inertial/mass"), link.find("inertial/inertia")
    if mass is None or inertia is None or not float(mass.get("value", "0")) > 0:
        return False
    i = {key: float(inertia.get(key, "0")) for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    tensor = np.array([[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]], [i["ixz"], i["iyz"], i["izz"]]])
    return np.linalg.eigvalsh(tensor)[0] <= 1e-12


def _fix(joint, position: float) -> None:
    """Make the URDF ``joint`` element a fixed joint whose origin is where its child is at
    ``position`` (a rotation about its axis [rad], or a slide along it [m])."""
    import pinocchio as pin

    origin = joint.find("origin")
    origin = ElementTree.SubElement(joint, "origin") if origin is None else origin
    xyz = np.array([float(x) for x in origin.get("xyz", "0 0 0").split()])
    rotation = pin.rpy.rpyToMatrix(*[float(x) for x in origin.get("rpy", "0 0 0").split()])
    axis = joint.find("axis")
    axis = np.array([float(x) for x in (axis.get("xyz", "1 0 0") if axis is not None else "1 0 0").split()])
    axis /= np.linalg.norm(axis)
    if joint.get("type") == "prismatic":
        xyz = xyz + rotation @ axis * position
    else:
        rotation = rotation @ pin.AngleAxis(position, axis).matrix()
    origin.set("xyz", " ".join(repr(float(x)) for x in xyz))
    origin.set("rpy", " ".join(repr(float(x)) for x in pin.rpy.matrixToRpy(rotation)))
    joint.set("type", "fixed")
    for child in [child for child in joint if child.tag != "origin" and child.tag not in ("parent", "child")]:
        joint.remove(child)


class Layout:
    """Where each of Pinocchio's coordinates and velocities of ``robot`` is in the qpos
    and qvel of MuJoCo's ``model`` (joints matched by name), Pinocchio's (cos, sin) pairs
    of continuous joints, which MuJoCo holds as one angle, and the mimic joints MuJoCo
    holds as joints of their own, tied to their leaders by its equality constraints
    (:attr:`followers`: qpos and dof address, the leader's q index, whether it is
    continuous (its angle from its (cos, sin)), its v index, multiplier, offset; :attr:`expand`: the (MuJoCo nv, Pinocchio nv) matrix G with MuJoCo's
    velocity = G Pinocchio's, None without followers).

    Raises
    ------
    ModelError
        A joint of ``robot`` is not in ``model`` with one degree of freedom, or the two
        have different numbers of degrees of freedom.
    """

    def __init__(self, robot, model):
        mujoco = import_mujoco("Layout")
        self.nq, self.nv = robot.nq, robot.nv
        q_address, v_address, circle = np.empty(robot.nq, dtype=int), np.empty(robot.nv, dtype=int), []
        for index in robot.joint_ids:
            joint, name = robot.model.joints[index], robot.model.names[index]
            found = self._joint(mujoco, robot, model, name)
            v_address[joint.idx_v] = model.jnt_dofadr[found]
            if joint.nq == 2:  # continuous: Pinocchio's (cos, sin), MuJoCo's angle
                circle.append((joint.idx_q, model.jnt_qposadr[found]))
                q_address[joint.idx_q: joint.idx_q + 2] = -1
            else:
                q_address[joint.idx_q] = model.jnt_qposadr[found]
        self.followers = []
        for name, (leader, multiplier, offset) in getattr(robot, "mimics", {}).items():
            found, joint = self._joint(mujoco, robot, model, name), robot.model.joints[robot.model.getJointId(leader)]
            self.followers.append((model.jnt_qposadr[found], model.jnt_dofadr[found], joint.idx_q, joint.nq == 2,
                                   joint.idx_v, multiplier, offset))
        if model.nv != robot.nv + len(self.followers):
            raise ModelError(f"MuJoCo's model of {shown(robot.name)} has {model.nv} degrees of freedom, Pinocchio's {robot.nv}"
                             + (f" and {len(self.followers)} mimic joints" if self.followers else ""))
        self.q_address, self.v_address, self.circle = q_address, v_address, circle
        self._plain = q_address >= 0
        self.expand = None
        if self.followers:
            self.expand = np.zeros((model.nv, robot.nv))
            self.expand[v_address, np.arange(robot.nv)] = 1.0
            for _, dof, _, _, leader, multiplier, _ in self.followers:
                self.expand[dof, leader] = multiplier
        #: MuJoCo's order is Pinocchio's (most robots): states are then copied whole
        self.same_order = (not circle and not self.followers and np.array_equal(q_address, np.arange(robot.nq))
                           and np.array_equal(v_address, np.arange(robot.nv)))

    @staticmethod
    def _joint(mujoco, robot, model, name: str) -> int:
        """MuJoCo's index of ``robot``'s joint ``name``, a hinge or slide."""
        found = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if found < 0:
            raise ModelError(f"MuJoCo's model of {shown(robot.name)} has no joint {shown(name)}")
        if int(model.jnt_type[found]) not in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
            raise ModelError(f"joint {shown(name)} of {shown(robot.name)} must have one degree of freedom in both engines")
        return found

    def put(self, data, q, v) -> None:
        """Set MuJoCo's ``data`` (an MjData, or anything holding its ``qpos`` and
        ``qvel``) to Pinocchio's state (q, v), each follower where its leader puts it."""
        if self.same_order:
            data.qpos[:], data.qvel[:] = q, v
            return
        data.qpos[self.q_address[self._plain]] = q[self._plain]
        for i, address in self.circle:
            data.qpos[address] = np.arctan2(q[i + 1], q[i])
        data.qvel[self.v_address] = v
        for q_address, dof, leader_q, continuous, leader_v, multiplier, offset in self.followers:
            angle = np.arctan2(q[leader_q + 1], q[leader_q]) if continuous else q[leader_q]
            data.qpos[q_address] = multiplier * angle + offset
            data.qvel[dof] = multiplier * v[leader_v]

    def get(self, data) -> tuple[np.ndarray, np.ndarray]:
        """Pinocchio's state (q, v) of MuJoCo's ``data`` (as for :meth:`put`), as new arrays."""
        if self.same_order:
            return data.qpos.copy(), data.qvel.copy()
        q = np.empty(self.nq)
        q[self._plain] = data.qpos[self.q_address[self._plain]]
        for i, address in self.circle:
            q[i], q[i + 1] = np.cos(data.qpos[address]), np.sin(data.qpos[address])
        return q, data.qvel[self.v_address].copy()

    def tangent(self, values) -> np.ndarray:
        """MuJoCo's per-dof ``values`` (qacc, qfrc_*) in Pinocchio's velocity order (a
        leader's own; a follower's are left out)."""
        return values.copy() if self.same_order else values[self.v_address].copy()

    def reduced(self, M: np.ndarray, forces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """MuJoCo's mass matrix and per-dof ``forces`` in Pinocchio's coordinates: G^T M G
        and G^T forces with G = :attr:`expand` (the rows and columns of Pinocchio's joints
        where there are no followers)."""
        if self.expand is None:
            return M[np.ix_(self.v_address, self.v_address)], forces[self.v_address]
        return self.expand.T @ M @ self.expand, self.expand.T @ forces


def dynamics_difference(robot, model, layout: Layout, states: int = 3, seed: int = 0) -> float:
    """The largest relative difference between ``robot``'s M(q) and bias forces n(q, v)
    (Pinocchio) and MuJoCo's (``model``: ``mj_fullM``, ``qfrc_bias``) at ``states``
    random states (q within the limits, |v| <= 1 rad/s). Each entry is compared on its
    own joints' scale, so a light link beside a heavy one is checked as closely: M_ij
    relative to sqrt(M_ii M_jj), n_i relative to max(|n_i|, M_ii x 1 rad/s^2) (the torque
    that accelerates joint i at 1 rad/s^2). Infinite if anything is not finite."""
    mujoco = import_mujoco("dynamics_difference")
    data, rng, worst = mujoco.MjData(model), np.random.default_rng(seed), 0.0
    full = np.zeros((model.nv, model.nv))
    for _ in range(states):
        q, v = robot.random_configuration(rng), rng.uniform(-1.0, 1.0, robot.nv)
        layout.put(data, q, v)
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, full)
        raise_held_warnings()
        M, bias = layout.reduced(full, data.qfrc_bias)
        M_pin, bias_pin = robot.mass_matrix(q), robot.nonlinear_effects(q, v)
        diagonal = np.diag(M_pin)
        if not (diagonal > 0).all():  # a joint that moves no inertia: no scale to compare on
            return np.inf
        with np.errstate(all="ignore"):
            errors = np.concatenate([(np.abs(M - M_pin) / np.sqrt(np.outer(diagonal, diagonal))).ravel(),
                                     np.abs(bias - bias_pin) / np.maximum(np.abs(bias_pin), diagonal)])
        if not np.isfinite(errors).all():
            return np.inf
        worst = max(worst, float(errors.max()))
    return worst


def copy_inertias(robot, model) -> None:
    """Give MuJoCo's ``model`` the inertias of ``robot``'s Pinocchio model, for a robot
    whose inertias were changed in code (a payload, scaled inertials): each moving body
    gets the mass, centre of mass and inertia Pinocchio lumps on its joint, and the static
    bodies welded to it none (Pinocchio has lumped them in).

    Raises
    ------
    ModelError
        A body moves on more than one joint, or a joint is offset in its body, where
        Pinocchio's joint frame need not be MuJoCo's body frame.
    """
    mujoco = import_mujoco("copy_inertias")
    for index in range(1, robot.model.njoints):
        name = robot.model.names[index]
        joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        body = model.jnt_bodyid[joint]
        if model.body_jntnum[body] != 1 or np.abs(model.jnt_pos[joint]).max() > 0.0:
            raise ModelError(f"cannot give MuJoCo the inertias of {shown(robot.name)} changed in code: joint {shown(name)} "
                             "shares its body or sits off its origin")
        inertia = robot.model.inertias[index]
        moments, axes = np.linalg.eigh(np.asarray(inertia.inertia))
        if np.linalg.det(axes) < 0:
            axes[:, 0] = -axes[:, 0]
        quaternion = np.empty(4)
        mujoco.mju_mat2Quat(quaternion, np.ascontiguousarray(axes).ravel())
        model.body_mass[body], model.body_ipos[body] = inertia.mass, inertia.lever
        model.body_inertia[body], model.body_iquat[body] = np.maximum(moments, 0.0), quaternion
        welded = (model.body_weldid == body) & (np.arange(model.nbody) != body)
        model.body_mass[welded], model.body_inertia[welded] = 0.0, 0.0
    mujoco.mj_setConst(model, mujoco.MjData(model))
    raise_held_warnings()
