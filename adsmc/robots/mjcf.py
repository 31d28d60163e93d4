"""MJCF robots (MuJoCo's format, e.g. MuJoCo Menagerie's models), read by Pinocchio's
MJCF parser and checked against MuJoCo's own reading of the same file.

Pinocchio's parser has had bugs (degrees of freedom, floating-base parents, armature,
root pose), so nothing it reads is taken on trust:

- Its parts are read first (:mod:`adsmc.robots.mjcf_parts`): adsmc sees at least every
  file MuJoCo will open, or refuses the MJCF before MuJoCo opens anything.
- MuJoCo compiles the MJCF first, and what the project's rigid-body model
  cannot represent faithfully is refused by name: free and ball joints, bodies on several
  joints (which Pinocchio makes one composite joint), tendons, equality constraints,
  flexes, joint springs, gravity compensation, fluid forces, unnamed joints, a joint
  named ``universe`` (Pinocchio's name for the world), non-finite numbers and limits
  whose lower end is above the upper.
- The limits (position; effort from ``actuatorfrcrange`` or the joint's actuators, the
  smaller side of an asymmetric range), the joints' ``damping`` and ``frictionloss``
  (which act on the plant: :class:`adsmc.Scenario`'s ``file_friction``) and gravity are
  MuJoCo's: Pinocchio 4.1 reads neither gravity nor, under
  ``<compiler angle="degree"/>``, a slide joint's range as MuJoCo does.
- Pinocchio's M(q) and bias forces must equal MuJoCo's (``mj_fullM``, ``qfrc_bias``,
  armature included) at random states, each entry on its own joints' scale, to
  :data:`~adsmc.robots.mujoco_bridge.SAME_DYNAMICS`
  (:func:`~adsmc.robots.mujoco_bridge.dynamics_difference`); otherwise the file is
  refused.

MJCF actuators are not used: the controllers' torques act on the joints directly.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import ModelError, RobotNotFoundError
from ..io import read_input
from ..native import build_model
from .mjcf_parts import check_utf8, mjcf_files
from .mujoco_bridge import SAME_DYNAMICS, Layout, cannot_load, dynamics_difference, import_mujoco, raise_held_warnings

__all__ = ["CHECKED_STATES", "check_parsed", "compile_mjcf", "mjcf_files", "parse_mjcf"]

#: random states at which a loaded MJCF's dynamics are compared with MuJoCo's
CHECKED_STATES = 20


def compile_mjcf(path: Path):
    """MuJoCo's model of the MJCF ``path``, refused if it holds what the project cannot
    represent (module doc).

    Raises
    ------
    ModelError
        A file MuJoCo may open for it is not a regular file, or not UTF-8 XML, or cannot be
        read as MuJoCo reads it (:func:`mjcf_files`; all before MuJoCo opens any); MuJoCo
        cannot compile it; or it holds an unsupported construct (named).
    """
    mujoco = import_mujoco("loading an MJCF")
    data = read_input(path, "MJCF", ModelError, RobotNotFoundError)
    root = _root_tag(data)
    if root is not None and root != "mujoco":  # MuJoCo would read a URDF too, Pinocchio's MJCF parser not
        hint = "" if root != "robot" else (" (a URDF: name it in [model] urdf" if path.suffix.lower() == ".urdf"
                                             else " (a URDF must end in .urdf") + ")"
        raise ModelError(f"{path}: not an MJCF: its root element is <{root}>, not <mujoco>{hint}")
    check_utf8(path, data)
    for _, named in mjcf_files(path):  # MuJoCo would block on a FIFO, or read a device
        content = read_input(named, f"{path.name} names a file,", ModelError)
        if named.suffix.lower() == ".xml":
            check_utf8(named, content)
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as error:
        raise cannot_load(path, error) from None
    raise_held_warnings()

    def names(kind, indices):
        return ", ".join(repr(mujoco.mj_id2name(model, kind, int(i)) or f"#{i}") for i in indices)

    joint, types = mujoco.mjtObj.mjOBJ_JOINT, model.jnt_type
    unsupported = [
        ("free joints (a floating base)", names(joint, np.flatnonzero(types == mujoco.mjtJoint.mjJNT_FREE))),
        ("ball joints", names(joint, np.flatnonzero(types == mujoco.mjtJoint.mjJNT_BALL))),
        ("bodies on several joints", names(mujoco.mjtObj.mjOBJ_BODY, np.flatnonzero(model.body_jntnum > 1))),
        ("tendons", names(mujoco.mjtObj.mjOBJ_TENDON, range(model.ntendon))),
        ("equality constraints", names(mujoco.mjtObj.mjOBJ_EQUALITY, range(model.neq))),
        ("flexes", names(mujoco.mjtObj.mjOBJ_FLEX, range(model.nflex))),
        ("joint springs (stiffness)", names(joint, np.flatnonzero(model.jnt_stiffness))),
        ("gravity compensation (gravcomp)", names(mujoco.mjtObj.mjOBJ_BODY, np.flatnonzero(model.body_gravcomp))),
        ("unnamed joints", ", ".join(f"#{i} in body {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(model.jnt_bodyid[i]))!r}"
                                     for i in range(model.njnt) if not mujoco.mj_id2name(model, joint, i))),
    ]
    universe = [i for i in range(model.njnt) if mujoco.mj_id2name(model, joint, i) == "universe"]
    if universe:
        unsupported.append(("a joint named 'universe' (Pinocchio's name for the world)", "rename it"))
    # with autolimits MuJoCo takes a reversed range for no limit at all
    unsupported.append(("limits whose lower end is above the upper",
                        names(joint, np.flatnonzero(model.jnt_range[:, 0] > model.jnt_range[:, 1]))))
    fields = ("body_mass", "body_inertia", "body_ipos", "body_pos", "body_quat", "jnt_range", "jnt_axis", "jnt_pos",
              "dof_armature", "dof_damping", "dof_frictionloss")
    not_finite = [name for name in fields if not np.isfinite(getattr(model, name)).all()]
    not_finite += ["option gravity"] if not np.isfinite(model.opt.gravity).all() else []
    unsupported.append(("numbers that are not finite", ", ".join(not_finite)))
    if model.opt.density or model.opt.viscosity or np.any(model.opt.wind):
        unsupported.append(("fluid forces", "option density, viscosity or wind"))
    found = [f"{what} ({which})" for what, which in unsupported if which]
    if found:
        raise ModelError(f"{path}: adsmc cannot represent {'; '.join(found)} in a fixed-base rigid-body model; "
                         "remove them from the MJCF")
    if model.nv == 0:
        raise ModelError(f"{path}: the MJCF has no movable joint")
    return model


def _root_tag(data: bytes) -> str | None:
    """The name of the root element of the XML ``data``; None if it does not begin as
    well-formed XML (MuJoCo then says where)."""
    parser = ElementTree.XMLPullParser(events=("start",))
    try:
        parser.feed(data)
        return next((element.tag for _, element in parser.read_events()), None)
    except ElementTree.ParseError:
        return None


def parse_mjcf(path: Path, model) -> pin.Model:
    """Pinocchio's model of the MJCF ``path``, with the limits and gravity of MuJoCo's
    ``model`` of it (module doc).

    Raises
    ------
    ModelError
        Pinocchio cannot parse it, or reads joints MuJoCo does not have.
    """
    mujoco = import_mujoco("loading an MJCF")
    robot, printed = build_model(pin.buildModelFromMJCF, path, "the MJCF parser")
    printed.show()
    if robot.nv != model.nv:
        raise ModelError(f"{path}: Pinocchio's MJCF parser reads {robot.nv} degrees of freedom, MuJoCo {model.nv}")
    robot.gravity = pin.Motion(np.asarray(model.opt.gravity, dtype=float), np.zeros(3))
    effort = _effort_limits(mujoco, model)
    for index in range(1, robot.njoints):
        name, joint = robot.names[index], robot.joints[index]
        found = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if found < 0:
            raise ModelError(f"{path}: Pinocchio's MJCF parser reads a joint {name!r} that MuJoCo does not have")
        lower, upper = model.jnt_range[found] if model.jnt_limited[found] else (-np.inf, np.inf)
        if joint.nq == 1:
            robot.lowerPositionLimit[joint.idx_q], robot.upperPositionLimit[joint.idx_q] = lower, upper
        robot.effortLimit[joint.idx_v] = effort[model.jnt_dofadr[found]]
        robot.damping[joint.idx_v] = model.dof_damping[model.jnt_dofadr[found]]  # the file's, which the plant feels
        robot.friction[joint.idx_v] = model.dof_frictionloss[model.jnt_dofadr[found]]
    return robot


def _effort_limits(mujoco, model) -> np.ndarray:
    """The largest torque [N·m, N] each dof can get either way (the smaller side of an
    asymmetric range): the joint's ``actuatorfrcrange``, or else the sum over its joint
    actuators of what each can give, |gear| times its ``forcerange`` or a motor's
    ``ctrlrange`` times its gain, the smaller where both bound it; infinite where the
    MJCF says nothing."""
    effort = np.full(model.nv, np.inf)
    from_actuators = np.zeros(model.nv)
    for i in range(model.nu):
        if model.actuator_trntype[i] != mujoco.mjtTrn.mjTRN_JOINT:
            continue
        bounds = [np.inf]
        if model.actuator_forcelimited[i]:  # MuJoCo clamps the force, then applies the gear
            bounds.append(np.abs(model.actuator_forcerange[i]).min())
        if model.actuator_ctrllimited[i] and model.actuator_gaintype[i] == mujoco.mjtGain.mjGAIN_FIXED \
                and model.actuator_biastype[i] == mujoco.mjtBias.mjBIAS_NONE:  # a motor: force = gain ctrl
            bounds.append(np.abs(model.actuator_ctrlrange[i]).min() * abs(model.actuator_gainprm[i, 0]))
        from_actuators[model.jnt_dofadr[model.actuator_trnid[i, 0]]] += min(bounds) * abs(model.actuator_gear[i, 0])
    limited = from_actuators > 0
    effort[limited] = from_actuators[limited]
    for j in np.flatnonzero(model.jnt_actfrclimited):
        effort[model.jnt_dofadr[j]] = np.abs(model.jnt_actfrcrange[j]).min()
    return effort


def check_parsed(path: Path, robot, model) -> None:
    """Refuse ``robot`` (Pinocchio's reading of ``path``) unless its dynamics are MuJoCo's
    ``model``'s at :data:`CHECKED_STATES` random states.

    Raises
    ------
    ModelError
        They differ.
    """
    worst = dynamics_difference(robot, model, Layout(robot, model), states=CHECKED_STATES)
    if not worst <= SAME_DYNAMICS:
        raise ModelError(f"{path}: Pinocchio's MJCF parser and MuJoCo read different dynamics (largest relative "
                         f"difference of M(q) and bias forces {worst:.2g}, allowed {SAME_DYNAMICS:g}); adsmc refuses a "
                         "model the two engines disagree on")
