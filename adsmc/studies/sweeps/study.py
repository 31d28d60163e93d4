"""A study's definition: a base scenario (by robot) and the distributions of its
parameters, data only (it can be read from a TOML file).

The base scenario (:func:`adsmc.studies.sweeps.sampling.base_scenario`):

* ``"PaperTwoDof"`` and ``"paper_2dof"``: the paper's study (:func:`adsmc.paper.paper_scenario`);
* any other robot: its robot file's ``[scenario]`` (:func:`adsmc.studies.robot_scenario.robot_scenario`).

The controllers' model is always the nominal robot; the sampled parameters change the
plant, the disturbances, the sensor or the gains. Parameters, each sampled uniformly:

``table1 = f``          PaperTwoDof's a1..a8 in a_i ± f w_i (Table 1's ± w; f = 1: the table),
                        redrawn until M is positive definite over the scenario's q2 range
``mass = x``            every body's mass times a factor in [1 - x, 1 + x] (URDF robots)
``inertia = x``         every body's rotational inertia about its centre of mass, likewise
``d1_scale = [lo, hi]``, ``d2_scale = [lo, hi]``   factors on the paper's d1, d2 (2-DOF)
``disturbance_frequency = [lo, hi]``               w of the paper's disturbances [rad/s]
``position_noise = [lo, hi]``, ``velocity_noise = [lo, hi]``   sensor noise σ [rad], [rad/s]
``<controller>.<gain> = [lo, hi]``                 e.g. ``adsmc.delta``, ``smc.c``, ``ctc.kp``;
                                                   a number x is the constant [x, x]

Beside the distributions, constants of every sample: ``gains`` (per controller, the
spelling of a robot file's ``[gains.<controller>]``: a number or one per joint, e.g.
``{"adsmc": {"K": [1, 1, 1, 1, 1, 1, 5], "gamma_max": 5}}``), ``locked_joints`` (as
:func:`adsmc.load_robot` takes them), ``strict`` (a flagged run is a failure:
:mod:`adsmc.sim.verdicts`), ``file_friction`` (false: the damping and friction the
robot's file declares do not act on the plant) and ``trajectory`` (a reference file,
:func:`adsmc.sim.trajectory_file.read_trajectory`, in place of the base scenario's; with
``duration=None`` the runs last as long as it, as they do for a study file that gives a
trajectory and no duration).
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from ...checks import FINITE, POSITIVE, Bound, choice, cut, flag, gain_value, number, numbers, shown, text
from ...checks import path as check_path
from ...controllers import CONTROLLERS, controller_class, gain_key, gain_names, is_short_name, label_of
from ...errors import InputError, StudyError
from ...io import read_input, read_toml
from ...robots.load import MODEL_SUFFIXES
from ...paper import MODELS as PAPER_MODELS
from ...sim.scenario import PLANTS

__all__ = ["FRACTIONS", "RANGES", "Study"]

FRACTIONS = ("table1", "mass", "inertia")  # one number each
RANGES = ("d1_scale", "d2_scale", "disturbance_frequency", "position_noise", "velocity_noise")
#: what names a robot by its file (load_robot's model files and robot files)
_FILE_SUFFIXES = (*MODEL_SUFFIXES, ".toml")
_KEYS = ("robot", "parameters", "controllers", "duration", "dt", "plant", "gains", "locked_joints", "strict",
         "file_friction", "trajectory")


@dataclass(frozen=True)
class Study:
    """A base scenario and the distributions of its parameters (module doc).

    Parameters
    ----------
    robot : str
        ``"PaperTwoDof"``, a bundled name, a URDF or a robot file.
    parameters : dict
        Parameter name to its distribution (module doc).
    controllers : tuple
        Distinct controllers: short names (adsmc, smc, ctc, any registered),
        ``module:Class``, ``file.py:Class`` or Controller classes (named then
        ``module:Class``): :mod:`adsmc.controllers.registry`. A study file names them by
        short name only.
    duration, dt : number
        Length [s] and control period [s] of each run; ``duration`` None: the base
        scenario's own (the robot file's, or its trajectory's, else 10 s).
    plant : {"pinocchio", "mujoco", "mujoco-euler", "mujoco-implicitfast"}
        What steps the plant (:meth:`adsmc.Scenario.stepped_by`); MuJoCo needs a robot
        with a body, not eq. (28) in closed form.
    gains : dict
        Constant gains per controller name, over the robot file's (module doc).
    locked_joints : list or dict
        Joints of the robot held still (:func:`adsmc.load_robot`), over its file's.
    strict : bool
        A flagged run (:mod:`adsmc.sim.verdicts`) is a failed row.
    file_friction : bool
        The damping and friction of the robot's file act on the plant
        (:class:`adsmc.Scenario`).
    trajectory : str, optional
        A reference file (CSV, npz or waypoints TOML:
        :func:`adsmc.sim.trajectory_file.read_trajectory`) the runs follow in place of
        the base scenario's reference.

    Raises
    ------
    StudyError
        Any part of the definition is malformed (the message names it).
    """

    robot: str
    parameters: dict = field(default_factory=dict)
    controllers: tuple = ("adsmc", "smc")
    duration: float | None = 10.0
    dt: float = 1e-3
    plant: str = "pinocchio"
    gains: dict = field(default_factory=dict)
    locked_joints: list | dict = field(default_factory=list)
    strict: bool = False
    file_friction: bool = True
    trajectory: str | None = None

    def __post_init__(self):
        if not isinstance(self.robot, str) or not self.robot:
            raise StudyError(f"study robot must be a robot name or path, got {shown(self.robot)}")
        given = tuple(self.controllers) if isinstance(self.controllers, (list, tuple)) else ()
        controllers = tuple(label_of(c) if isinstance(c, type) else c for c in given)
        if not controllers or any(not isinstance(c, str) for c in controllers) or len(set(controllers)) != len(controllers):
            raise StudyError(f"study controllers must be distinct controllers (short names among {', '.join(CONTROLLERS)}, "
                             f"module:Class, file.py:Class or classes), got {shown(list(given))}")
        for controller in controllers:
            try:
                controller_class(controller)
            except InputError as error:
                raise StudyError(f"study controllers: {error}") from None
        object.__setattr__(self, "controllers", controllers)
        for name in ("duration", "dt") if self.duration is not None else ("dt",):
            object.__setattr__(self, name, number(f"study {name}", getattr(self, name), POSITIVE, "s", StudyError))
        if self.duration is not None and self.dt > self.duration:
            raise StudyError(f"study dt must be <= duration = {self.duration:g} s, got {self.dt:g}")
        choice("study plant", self.plant, tuple(PLANTS), StudyError)
        if self.plant != "pinocchio" and self.robot == "PaperTwoDof":
            raise StudyError(f"study plant {shown(self.plant)} needs a robot with a body; PaperTwoDof is eq. (28) in closed "
                             "form: use its URDF fixture paper_2dof")
        if not isinstance(self.parameters, dict):
            raise StudyError(f"study parameters must be a table of name = value, got {type(self.parameters).__name__}")
        object.__setattr__(self, "parameters", {name: self._checked(name, value) for name, value in self.parameters.items()})
        object.__setattr__(self, "gains", self._checked_gains(self.gains))
        object.__setattr__(self, "locked_joints", self._checked_locks(self.locked_joints))
        object.__setattr__(self, "strict", flag("study strict", self.strict, StudyError))
        object.__setattr__(self, "file_friction", flag("study file_friction", self.file_friction, StudyError))
        if self.trajectory is not None:
            if self.paper:
                raise StudyError(f"study trajectory: {self.robot}'s study is the paper's, whose reference is q_d = (sin t, "
                                 "sin t); to follow a trajectory on its arm, study a robot file of your own that names its "
                                 "URDF (urdf/paper_2dof.urdf)")
            object.__setattr__(self, "trajectory", os.path.realpath(check_path("study trajectory", self.trajectory, StudyError)))

    @property
    def paper(self) -> bool:
        """True for the paper's 2-DOF scenario."""
        return self.robot in PAPER_MODELS

    @classmethod
    def default(cls, robot: str, **options) -> "Study":
        """Table 1's ± for ``PaperTwoDof``; ±15 % on every mass and inertia (Table 1's
        median relative ±) for ``paper_2dof``; ±10 % for any other robot.

        Returns
        -------
        Study
        """
        if robot == "PaperTwoDof":
            parameters = {"table1": 1.0}
        else:
            x = 0.15 if robot == "paper_2dof" else 0.1
            parameters = {"mass": x, "inertia": x}
        return cls(robot, parameters, **options)

    @classmethod
    def from_file(cls, path) -> "Study":
        """A study from a TOML file (data only): ``robot``, and optionally every other
        field of :class:`Study` by its name (``[parameters]``, ``[gains.<controller>]``
        and ``[locked_joints]`` as tables; controllers by short name); the paths of
        ``robot`` and ``trajectory`` are relative to the file, and a study with a
        trajectory and no ``duration`` runs for the trajectory's length.

        Returns
        -------
        Study

        Raises
        ------
        StudyError
            The file does not exist, is not TOML, or holds a bad definition.
        """
        path = check_path("study file", path, StudyError)
        data = read_toml(path, read_input(path, "study file", StudyError), StudyError)
        unknown = set(data) - set(_KEYS)
        if unknown:
            raise StudyError(f"study file {path}: unknown key {shown(sorted(unknown)[0])} (known: {', '.join(_KEYS)})")
        if "robot" not in data:
            raise StudyError(f"study file {path}: missing key 'robot'")
        robot = text(f"study file {path}: key 'robot'", data.pop("robot"), StudyError)
        named = data.get("controllers", [])
        if isinstance(named, list) and not all(is_short_name(name) for name in named):
            raise StudyError(f"study file {path}: key 'controllers' names controllers by short name ({', '.join(CONTROLLERS)}): "
                             "a study file is data, and naming code in it would run it; name a class of your own on the command "
                             f"line (--controllers) or register it in Python (adsmc.controllers.register), got {shown(named)}")
        if robot != "PaperTwoDof" and os.path.exists(path.parent / robot):  # never raises, whatever the name
            robot = os.path.realpath(path.parent / robot)  # paths are relative to the study file
        if "trajectory" in data:
            data["trajectory"] = str(path.parent / check_path(f"study file {path}: key 'trajectory'", data["trajectory"],
                                                            StudyError))
            data.setdefault("duration", None)  # the trajectory's length
        return cls(robot, **data)

    def with_parameters(self, parameters: dict) -> "Study":
        """A copy with ``parameters`` set over this study's (module doc; a gain given as
        a number is a constant).

        Returns
        -------
        Study

        Raises
        ------
        StudyError
            A parameter is malformed.
        """
        return dataclasses.replace(self, parameters={**self.parameters, **parameters})

    def describe(self) -> dict:
        """The definition as plain data (the table's provenance); a robot named by its
        file's path as the absolute path, however it was written."""
        robot = os.path.realpath(self.robot) if Path(self.robot).suffix.lower() in _FILE_SUFFIXES else self.robot
        return {"robot": robot, "parameters": self.parameters, "controllers": list(self.controllers),
                "duration": self.duration, "dt": self.dt, "plant": self.plant, "gains": self.gains,
                "locked_joints": self.locked_joints, "strict": self.strict, "file_friction": self.file_friction,
                "trajectory": self.trajectory}

    def _checked_gains(self, gains) -> dict:
        """``gains``: one table per controller the study runs, of gains it has, each a number
        or a list of numbers (the controller checks the values when the base is built)."""
        if not isinstance(gains, dict) or not all(isinstance(table, dict) for table in gains.values()):
            raise StudyError(f"study gains must hold one table per controller, [gains.<controller>], got {shown(gains)}")
        checked = {}
        for controller, table in gains.items():
            if controller not in self.controllers:
                raise StudyError(f"study gains.{cut(str(controller))} is for a controller the study does not run "
                                 f"({', '.join(self.controllers)})")
            known = gain_names(controller_class(controller))
            checked[controller] = {}
            for gain, value in table.items():
                if gain not in known:
                    raise StudyError(f"study gains.{controller}: {controller} has no gain {shown(gain)} (gains: {', '.join(known)})")
                checked[controller][gain] = gain_value(f"study gains.{controller}.{gain}", value, StudyError)
        return checked

    def _checked_locks(self, locked):
        """``locked``: joint names, or a table of joint name = position [rad, m] (the
        robot checks the names and positions when the base is built), in plain Python
        types."""
        if locked and self.paper:
            raise StudyError(f"study locked_joints: {self.robot} is the paper's two-joint arm, whose scenario needs both "
                             "joints; lock joints of another robot")
        if isinstance(locked, dict):
            if not all(isinstance(joint, str) for joint in locked):
                raise StudyError(f"study locked_joints must name joints by strings, got {shown(list(locked))}")
            return {joint: number(f"study locked_joints.{cut(joint)}", position, FINITE, "rad or m", StudyError)
                    for joint, position in locked.items()}
        if not isinstance(locked, (list, tuple)) or not all(isinstance(name, str) for name in locked):
            raise StudyError(f"study locked_joints must be a list of joint names or a table of name = position, "
                             f"got {shown(locked)}")
        return list(locked)

    def _checked(self, name, value):
        if not isinstance(name, str):
            raise StudyError(f"study parameter names must be strings, got {shown(name)}")
        label = f"study parameter {name}"
        if name in FRACTIONS:
            if (name == "table1") != (self.robot == "PaperTwoDof"):
                raise StudyError(f"{label} applies to " + ("PaperTwoDof only" if name == "table1" else "URDF robots, not PaperTwoDof"))
            return number(label, value, Bound(0.0, 1.0 if name == "table1" else 0.99), error=StudyError)
        controller, gain = gain_key(name)
        if name not in RANGES and not (controller in self.controllers and gain):
            if gain and (is_short_name(controller) or ":" in controller):
                raise StudyError(f"{label} is for {cut(controller)}, which the study does not run")
            raise StudyError(f"unknown study parameter {shown(name)} (known: {', '.join(FRACTIONS + RANGES)}, <controller>.<gain>)")
        if name in RANGES[:3] and not self.paper:
            raise StudyError(f"{label} applies to the paper's 2-DOF scenario (PaperTwoDof, paper_2dof)")
        if controller in self.controllers and isinstance(value, (int, float)) and not isinstance(value, bool):
            value = [value, value]  # a constant gain
        low, high = numbers(f"{label} (a range [low, high])", value, 2, FINITE, error=StudyError)
        if low > high:
            raise StudyError(f"{label} must be a range [low, high] with low <= high, got {list(value)}")
        if name in RANGES and low < 0:
            raise StudyError(f"{label} must be >= 0, got {list(value)}")
        if name == "disturbance_frequency" and high >= math.pi / self.dt:
            raise StudyError(f"{label} must be below the Nyquist frequency pi/dt = {math.pi / self.dt:.6g} rad/s of the "
                             f"control period, got {list(value)}")
        if controller in self.controllers:
            known = gain_names(controller_class(controller))
            if gain not in known:
                raise StudyError(f"{label}: {controller} has no gain {shown(gain)} (gains: {', '.join(known)})")
        return [low, high]

