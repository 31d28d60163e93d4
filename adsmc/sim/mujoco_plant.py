"""MuJoCo as the plant: an independent physics engine steps the same robot the
controllers' model came from (its URDF or MJCF), under the torque the actuators apply.

MuJoCo reads the robot's file itself (:func:`adsmc.robots.mujoco_bridge.mujoco_model`:
geometry dropped from a URDF, contacts off). What MuJoCo adds that the model does not
know is the plant's, not the controllers', and off unless asked for (arguments, or the
robot file's ``[mujoco]`` table): ``armature`` [kg·m²] added to the model's own, joint
``damping`` [N·m·s/rad] and ``frictionloss`` [N·m], and the position limits as
constraints (``limits``). The file's own damping and friction (which MuJoCo would
import) are the scenario's ``friction`` (:class:`adsmc.Scenario`'s ``file_friction``),
as for the Pinocchio plant, so they are not applied twice. A robot whose inertias were
changed in code (a payload) has them copied into MuJoCo's bodies; any other difference
between the engines is refused.

Torques go in through ``qfrc_applied`` (the scenario clips them to its actuator limits
first). The scenario's friction acts as on the Pinocchio plant: its viscous part as
MuJoCo's joint damping, which MuJoCo evaluates at each stage of its integrator as our RK4
does; its Coulomb part -coulomb sgn(v) as a torque, with the matched disturbance d2 as
M(q) d2, both held over the control period like the torque. A mismatched disturbance d1 (q' = v
+ d1) has no place in MuJoCo's state, whose configuration moves with its velocity: after
each control period the configuration is moved on by the trapezoidal rule,
q <- q (+) dt (d1(t) + d1(t + dt)) / 2. MuJoCo's own steps inside the period do not see
the shift, and d2 is held where the RK4 plant evaluates it at each stage: the deviation
from the Pinocchio plant is first order in dt (it halves with dt).

MuJoCo's ``Euler`` is semi-implicit (v first, then q with the new v). Against the exact
flow, a step of h moves q on by (h^2 / 2) dv/dt too far and v by (h^2 / 2) d2v/dt2 too
little: a first-order error, E(h) = C h + O(h^2), which the closed loop keeps bounded.
So the deviation from an exact plant is estimated, to O(h^2), by Richardson's rule from
two runs: E(h) = 2 |q_h - q_(h/2)| + O(h^2). Measured on UR5 (ADSMC, 10 s, h = dt =
1 ms): 1.04e-5 rad from the RK4 plants, halving with each halving of h, and
2 |q_h - q_(h/2)| equal to it within 0.1 %.

Mimic joints. MuJoCo's URDF importer makes each follower a joint of its own, tied to its
leader by a joint equality constraint, which MuJoCo enforces softly. The plant makes it
as stiff as MuJoCo allows (:data:`MIMIC_SOLIMP`, a time constant of two steps); the
torque acts on the leaders, whose motion is the run's. Measured on the Panda with both
fingers free (ADSMC, 2 s, RK4, 1 ms): the joints follow the Pinocchio plant's reduced
dynamics to 4e-12 rad and the finger to 4e-10 m; with MuJoCo's default softness, to
7e-7 rad and 6e-6 m.
"""

from __future__ import annotations

from functools import partial
from types import SimpleNamespace

import numpy as np

from ..checks import NONNEGATIVE, POSITIVE, choice, flag, instance, number, per_joint, shown
from ..dynamics.base import Dynamics
from ..dynamics.robot import RobotDynamics
from ..errors import InputError, SimulationError
from ..robots import mujoco_bridge
from ..robots.mujoco_bridge import (SAME_DYNAMICS, Layout, copy_inertias, dynamics_difference, held_warnings, import_mujoco,
                                    mujoco_model, raise_held_warnings)
from .plants import MAX_SUBSTEPS, Plant, damping_rate, stable_substeps

__all__ = ["INTEGRATORS", "MuJoCoPlant"]

#: the integrators offered, by MuJoCo's names
INTEGRATORS = ("Euler", "implicitfast", "RK4")
#: MuJoCo's clock at the start of a run [s]: it resets its state, time to 0, on a non-finite
#: or huge acceleration, and a clock that never reads 0 in a run tells when it did
CLOCK_START = 1.0
#: the impedance of the equality constraints that tie mimic joints to their leaders:
#: MuJoCo's stiffest (its solimp: d0, d_width, width, midpoint, power)
MIMIC_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)
#: what the plant adds to the model, and its unit; robot files set them in ``[mujoco]``
EXTRAS = {"armature": "kg m^2", "damping": "N m s/rad", "frictionloss": "N m"}


class MuJoCoPlant(Plant):
    """MuJoCo steps ``robot`` (module doc).

    Parameters
    ----------
    robot : RobotDynamics
        The robot as Pinocchio loaded it from its URDF or MJCF; it names the joints and
        the configuration space of the run.
    integrator : {"RK4", "Euler", "implicitfast"}
        MuJoCo's integrator.
    timestep : number, optional
        MuJoCo's step [s]; it must divide the control period. Default: one step per
        control period, more under RK4 where the run's viscous friction needs them for
        stability (:func:`adsmc.sim.plants.stable_substeps`).
    armature, damping, frictionloss : number or one per joint, optional
        What the plant has beyond the model [kg·m², N·m·s/rad, N·m], >= 0. Default: the
        robot file's ``[mujoco]`` table, else 0.
    limits : bool, optional
        Enforce the position limits as MuJoCo constraints. Default: the robot file's
        ``[mujoco] limits``, else False.

    Raises
    ------
    MissingDependencyError
        MuJoCo is not installed.
    InputError
        A bad argument; ModelError if MuJoCo cannot load the robot.
    """

    def __init__(self, robot: RobotDynamics, integrator: str = "RK4", timestep: float | None = None, armature=None,
                 damping=None, frictionloss=None, limits: bool | None = None):
        mujoco = import_mujoco("MuJoCoPlant")
        instance("robot", robot, Dynamics, "an adsmc RobotDynamics (a robot loaded from a URDF or MJCF)")
        self.model = model = mujoco_model(robot)  # refuses a robot without a file (eq. (28) has no body)
        self.dynamics = instance("robot", robot, RobotDynamics, "an adsmc RobotDynamics (a robot loaded from a URDF or MJCF)")
        self.integrator = choice("integrator", integrator, INTEGRATORS)
        self.timestep = None if timestep is None else number("timestep", timestep, POSITIVE, "s")
        model.opt.integrator = {"Euler": mujoco.mjtIntegrator.mjINT_EULER, "RK4": mujoco.mjtIntegrator.mjINT_RK4,
                                "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST}[integrator]
        self._advance = {"Euler": mujoco.mj_Euler, "implicitfast": mujoco.mj_implicit,
                         "RK4": partial(mujoco.mj_RungeKutta, N=4)}[integrator]
        self._forward, self._step, self._reset = mujoco.mj_forward, mujoco.mj_step, mujoco.mj_resetData
        self.layout = layout = Layout(robot, model)
        self._check_same_dynamics()
        defaults = getattr(robot, "mujoco", {})
        given = {"armature": armature, "damping": damping, "frictionloss": frictionloss}
        extras = {name: per_joint(name, defaults.get(name, 0.0) if value is None else value, robot.nv, NONNEGATIVE,
                                  EXTRAS[name]) for name, value in given.items()}
        model.dof_armature[layout.v_address] += extras["armature"]
        model.dof_damping[:], model.dof_frictionloss[:] = 0.0, 0.0  # the file's: the scenario's friction, for both plants
        model.dof_damping[layout.v_address] = extras["damping"]
        model.dof_frictionloss[layout.v_address] = extras["frictionloss"]
        self.limits = flag("limits", defaults.get("limits", False) if limits is None else limits)
        if not self.limits:
            model.jnt_limited[:] = 0
        self.extras = {name: value for name, value in extras.items() if value.any()}
        self._armature, self._damping = extras["armature"], extras["damping"]
        # nothing beyond the model: MuJoCo's dynamics are the model's (M and bias forces agree to 1e-9)
        self._as_model = not self.limits and not self.extras
        self.data, self._probe = mujoco.MjData(model), mujoco.MjData(model)
        self._hold_views()
        self._h = None

    def _hold_views(self) -> None:
        """The arrays a step reads and writes, looked up once: each read of an MjData
        attribute builds a new numpy view, a sizeable part of a step's cost."""
        self._views, self._probe_views = _views(self.data), _views(self._probe)

    def __getstate__(self) -> dict:
        """The plant without its views: they belong to this plant's MjData, and a copy
        (pickle, deepcopy, a process pool) has its own."""
        state = self.__dict__.copy()
        del state["_views"], state["_probe_views"]
        return state

    def __setstate__(self, state: dict) -> None:
        import_mujoco("MuJoCoPlant")  # in a new process too, MuJoCo's warnings become Python's
        self.__dict__.update(state)
        self._hold_views()

    def _check_same_dynamics(self) -> None:
        """MuJoCo's M and bias forces must be the robot's: a robot whose inertias were
        changed in code (``with_payload``, ``with_inertials``) has them copied into
        MuJoCo's bodies; any other difference is refused, a file MuJoCo reads otherwise
        than Pinocchio too (it is not overwritten: the engine stays independent)."""
        robot, model, layout = self.dynamics, self.model, self.layout
        source = robot.mjcf_path or robot.urdf_path
        worst = dynamics_difference(robot, model, layout)
        if worst <= SAME_DYNAMICS:
            return
        if not robot.inertias_changed:
            raise InputError(f"MuJoCo reads the file of {shown(robot.name)} ({source}) as other dynamics than Pinocchio does "
                             f"(relative difference {worst:.2g}, allowed {SAME_DYNAMICS:g}); MuJoCoPlant steps only a "
                             "robot both engines agree on")
        copy_inertias(robot, model)
        worst = dynamics_difference(robot, model, layout)
        if worst > SAME_DYNAMICS:
            raise InputError(f"MuJoCoPlant steps the file of {shown(robot.name)} ({source}), whose dynamics are not this robot's "
                             f"even with its inertias copied (relative difference {worst:.2g}); write the change into "
                             "the file")

    def _force(self, t, q, v, tau) -> np.ndarray:
        """The generalised force held over a period: tau, Coulomb friction, and M_p(q) d2
        with the plant's own mass matrix (the model's and the armature MuJoCo adds), so
        that d2 is the acceleration it is on the Pinocchio plant."""
        force = tau if self._coulomb is None else tau - self._coulomb * np.sign(v)
        d2 = self.d2(t, q, v)
        return force if d2 is None else force + self.dynamics.mass_matrix(q) @ d2 + self._armature * d2

    def _set_force(self, views, t, q, v, tau) -> None:
        force = tau if self._plain else self._force(t, q, v, tau)
        if self.layout.same_order:
            views.qfrc_applied[:] = force
        else:
            views.qfrc_applied[self.layout.v_address] = force

    # -- Plant --------------------------------------------------------------------------
    def start(self, q0, v0, disturbance, friction) -> None:
        super().start(q0, v0, disturbance, friction)
        viscous = self._damping + (0.0 if friction is None else friction.viscous)
        self.model.dof_damping[self.layout.v_address] = viscous  # at each stage, as on our RK4
        explicit = self.integrator == "RK4" and self.timestep is None  # Euler and implicitfast take damping implicitly
        self._rate = damping_rate(self.dynamics, self.q, viscous, self._armature) if explicit else 0.0
        self._h = None  # the period's stepping worked out again at the first step
        self._coulomb = None if friction is None or not friction.coulomb.any() else friction.coulomb
        self._plain = self._coulomb is None and disturbance.d2 is None
        self._reset(self.model, self.data)  # nothing of an earlier run (time, warm starts, forces) carries over
        self.data.time = self._time = CLOCK_START  # a reset sets it to 0, in the first period too
        self.layout.put(self._views, self.q, self.v)

    def acceleration_at(self, t, q, v, tau) -> np.ndarray:
        views = self._probe_views
        self.layout.put(views, q, v)
        self._set_force(views, t, q, v, tau)
        self._forward(self.model, self._probe)
        raise_held_warnings()
        return self.layout.tangent(views.qacc)

    def describe(self) -> dict:
        import mujoco

        return {"engine": "mujoco", "version": mujoco.__version__, "integrator": self.integrator,
                "timestep": self._timestep_said(), "substeps": self._steps_per_period(), "limits": self.limits,
                **{name: value.tolist() for name, value in self.extras.items()}}

    def _steps_per_period(self) -> int:
        """MuJoCo's steps per control period of the last run (1 before any)."""
        return self._substeps if self._h is not None else 1

    def _timestep_said(self):
        """MuJoCo's step as the record says it: the one given [s], or "dt" (one per period),
        or "dt/N" where the run's damping needed N."""
        if self.timestep is not None:
            return self.timestep
        steps = self._steps_per_period()
        return "dt" if steps == 1 else f"dt/{steps}"

    def moves_as(self, model) -> bool:
        return model is self.dynamics and self._as_model  # MuJoCo's forward dynamics are Pinocchio's

    def step(self, t, tau, dt) -> np.ndarray:
        if dt != self._h:
            self._configure(dt)
        model, data, views, layout, q, v = self.model, self.data, self._views, self.layout, self.q, self.v
        self._set_force(views, t, q, v, tau)
        mujoco_bridge.holding = True  # MuJoCo's warnings wait: a reset is a diverged run, which says so itself
        try:
            if self._one_call:  # mj_step leaves qacc at the start's
                self._step(model, data)
                first = layout.tangent(views.qacc)
            else:
                self._forward(model, data)
                first = layout.tangent(views.qacc)
                self._advance(model, data)
                if self._substeps > 1:
                    self._step(model, data, self._substeps - 1)
        finally:  # a Ctrl-C here must not leave the user's own MuJoCo calls holding their warnings
            mujoco_bridge.holding = False
        time = data.time
        if abs(time - self._time - dt) > self._tolerance:
            self._diverged(t)
        if held_warnings:
            raise_held_warnings()
        self._time = time
        self.q, self.v = layout.get(views)
        if self.disturbance.d1 is not None:  # q' = v + d1: the configuration moved on by the trapezoidal rule
            shift = 0.5 * dt * (self.d1(t, q, v) + self.d1(t + dt, self.q, self.v))
            self.q = self.dynamics.integrate(self.q, shift)
            layout.put(views, self.q, self.v)
        return first

    def _configure(self, dt: float) -> None:
        """MuJoCo's timestep for control period ``dt``, and how a period is stepped."""
        self._substeps = self._check_timestep(dt)
        self.model.opt.timestep, self._h = dt / self._substeps, dt
        self.model.eq_solref[:] = (2.0 * self.model.opt.timestep, 1.0)  # mimic joints: the stiffest MuJoCo keeps stable
        self.model.eq_solimp[:] = MIMIC_SOLIMP
        self._one_call = self._substeps == 1 and self.integrator != "RK4"
        self._tolerance = 0.5 * dt / self._substeps  # of MuJoCo's clock against the period's end

    def _diverged(self, t: float):
        """MuJoCo met a non-finite or huge acceleration (or position, velocity) and reset
        its state to the model's initial one, time included (with a warning): the run
        diverged; it must not go on from the reset state."""
        held_warnings.clear()  # what MuJoCo warned of: this error says it
        raise SimulationError(f"the closed loop diverged between t = {t:.6g} s and the next sample: MuJoCo found a "
                              f"non-finite or huge acceleration and reset its state")

    def _check_timestep(self, dt: float) -> int:
        """MuJoCo steps per control period ``dt``: one per ``timestep``, or by default as
        few as keep the run's viscous friction stable under RK4 (:func:`stable_substeps`)."""
        if self.timestep is None:
            return stable_substeps(self._rate, dt)
        h = self.timestep
        substeps = round(dt / h)
        if substeps < 1 or abs(substeps * h - dt) > 1e-9 * dt:
            raise InputError(f"MuJoCoPlant timestep must divide the control period dt = {dt:g} s, got {h:g} s")
        if substeps > MAX_SUBSTEPS:
            raise InputError(f"MuJoCoPlant timestep must be at least dt/{MAX_SUBSTEPS} = {dt / MAX_SUBSTEPS:g} s, got {h:g} s")
        return substeps


def _views(data) -> SimpleNamespace:
    """The arrays of MuJoCo's ``data`` that a step uses, as views held once."""
    return SimpleNamespace(qpos=data.qpos, qvel=data.qvel, qacc=data.qacc, qfrc_applied=data.qfrc_applied)
