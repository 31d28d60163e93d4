"""A scenario: everything a closed-loop run needs except the controller.

One :class:`Scenario` is built once per study -- the paper's (:func:`adsmc.paper.paper_scenario`),
a robot file's (:func:`adsmc.studies.robot_scenario.robot_scenario`), a sweep's sample,
a fault -- checked once, and run for each controller with :meth:`Scenario.run`.
:func:`adsmc.simulate` is a Scenario built from its arguments and run once.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from ..checks import NONNEGATIVE, POSITIVE, as_vector, choice, flag, instance, integer, number, shown, text
from ..controllers import CONTROLLERS, gains_of, label_of
from ..controllers.registry import build, check_gain_names
from ..controllers.base import Controller
from ..controllers.limits import torque_limits
from ..dynamics.base import Dynamics
from ..errors import InputError, LimitError, TrajectoryError
from ..resources import check_fits
from . import loop
from .disturbances import Disturbance, Friction, plant_friction
from .plants import MAX_SUBSTEPS, Plant, RigidBodyPlant
from .result import Result
from .sensors import Sensor
from .reference import Reference, as_reference
from .verdicts import flags_text, judged_by

__all__ = ["MAX_PERIODS", "MODES", "PLANTS", "Scenario"]

MODES = ("sampled", "continuous")
#: what may step a scenario's plant (:meth:`Scenario.stepped_by`), and MuJoCo's integrator
PLANTS = {"pinocchio": None, "mujoco": "RK4", "mujoco-euler": "Euler", "mujoco-implicitfast": "implicitfast"}


#: the most control periods a run may have: a double counts every integer up to 2^53
MAX_PERIODS = 2.0**53


@dataclass(frozen=True, eq=False)
class Scenario:
    """A closed-loop task for any controller of ``robot``.

    Parameters
    ----------
    robot : Dynamics
        The robot: the controllers' model, and the plant unless ``plant`` is given.
    reference : Reference or callable
        What to track: any :class:`adsmc.Reference` (:mod:`adsmc.sim.reference`: how
        to write one), or any callable ``reference(t) -> (q_d, v_d, a_d)``; it must stay
        within the robot's joint limits over the run.
    duration : number
        Run length [s], > 0.
    q0, v0 : vectors, optional
        Initial plant state [rad, rad/s]; None starts on the reference at t = 0.
    plant : Dynamics or Plant, optional
        The simulated robot: a Dynamics (stepped by RK4, :class:`RigidBodyPlant`), any
        :class:`Plant`, or None for ``robot`` itself.
    disturbance : Disturbance, optional
        d1 (mismatched) and d2 (matched) of plant (2).
    dt : number
        Control period and output interval [s], > 0 and <= duration.
    mode : {"sampled", "continuous"}
        Controller at 1/dt with zero-order hold, or controller and plant integrated
        together by ``solve_ivp`` (no sensor noise, quantization or delay).
    sensor : Sensor, optional
        What the controller measures (default: exact, v = x2).
    friction : None, "urdf" or Friction
        Joint friction of the plant beyond the file's ("urdf": the file's alone).
    file_friction : bool
        The joint damping and friction the robot's file declares (a URDF's ``<dynamics>``,
        an MJCF's ``damping``, ``frictionloss``) act on the plant, on either engine, as
        friction the controllers' model does not know; :attr:`file_terms` says which.
    torque_limit : None, "urdf" or one per joint
        The plant's actuator saturation [N·m].
    substeps : int
        RK4 steps of a Dynamics plant per control period (sampled mode), >= 1; more
        where the plant's viscous friction needs them (:class:`RigidBodyPlant`).
    record_every : int
        Keep one sample in this many, >= 1 (long runs stay small).
    rtol, atol : number
        Solver tolerances (continuous mode), > 0.
    plant_change : (time, Dynamics or Plant), optional
        The plant becomes the given one at that time [s] (sampled mode), e.g. a payload
        picked up halfway.
    gains : dict, optional
        Gains this scenario tunes, per controller name (``{"smc": {"f_half": ...}}``);
        :meth:`controller` applies them.
    description : str
        What the plant has that the controllers' model has not, in words.
    strict : bool
        Make a flagged run (beyond its limits, saturated: :mod:`adsmc.sim.verdicts`) a
        failure, :class:`adsmc.errors.LimitError`, instead of a Result whose
        :attr:`~adsmc.Result.flags` say so.

    Raises
    ------
    InputError
        An argument is of the wrong kind, size or range (the message names it).
    TrajectoryError
        The reference leaves the robot's joint limits.
    """

    robot: Dynamics
    reference: Reference
    duration: float = 10.0
    q0: np.ndarray | None = None
    v0: np.ndarray | None = None
    plant: Dynamics | Plant | None = None
    disturbance: Disturbance | None = None
    dt: float = 1e-3
    mode: str = "sampled"
    sensor: Sensor | None = None
    friction: Friction | str | None = None
    file_friction: bool = True
    torque_limit: object = None
    substeps: int = 1
    record_every: int = 1
    rtol: float = 1e-8
    atol: float = 1e-10
    plant_change: tuple | None = None
    gains: dict = field(default_factory=dict)
    description: str = ""
    strict: bool = False

    def __post_init__(self):
        def set_(name, value):
            object.__setattr__(self, name, value)

        robot = instance("robot", self.robot, Dynamics, "an adsmc Dynamics object")
        plant = robot if self.plant is None else self._plant_dynamics("plant", self.plant)
        if (plant.nq, plant.nv) != (robot.nq, robot.nv):
            raise InputError(f"plant has nq = {plant.nq}, nv = {plant.nv} but the robot has nq = {robot.nq}, nv = {robot.nv}")
        set_("reference", reference := as_reference(self.reference, plant))
        set_("duration", number("duration", self.duration, POSITIVE, "s"))
        set_("dt", number("dt", self.dt, POSITIVE, "s"))
        if self.dt > self.duration:
            raise InputError(f"dt must be <= duration = {self.duration:g} s, got {self.dt:g}")
        periods = self.duration / self.dt
        if not periods < MAX_PERIODS:  # a double beyond 2^53 counts no single period, and round() of inf fails
            raise InputError(f"duration / dt must be at most {MAX_PERIODS:.0f} control periods, got {self.duration:g} s / "
                             f"{self.dt:g} s = {periods:.4g}")
        if abs(periods - round(periods)) > 1e-9 * periods:
            raise InputError(f"duration must be a whole number of control periods dt = {self.dt:g} s, got "
                             f"{self.duration:g} s ({periods:.6g} periods)")
        choice("mode", self.mode, MODES)
        set_("disturbance", instance("disturbance", Disturbance() if self.disturbance is None else self.disturbance,
                                     Disturbance, "an adsmc Disturbance or None"))
        set_("sensor", instance("sensor", Sensor() if self.sensor is None else self.sensor, Sensor, "an adsmc Sensor or None"))
        if self.mode == "continuous" and not self.sensor.ideal:
            raise InputError("sensor noise, quantization and delay need mode='sampled'")
        # what depends on the plant is worked out from it here, and again by replace()
        friction, file_terms = plant_friction(plant, self.friction, flag("file_friction", self.file_friction))
        set_("_friction", friction)
        set_("_file_terms", file_terms)
        set_("_actuator_limits", torque_limits(plant, self.torque_limit))
        set_("substeps", integer("substeps", self.substeps, 1, MAX_SUBSTEPS))
        if self.substeps != 1 and isinstance(self.plant, Plant):
            raise InputError("substeps applies to a plant given as a Dynamics; a Plant object sets its own stepping")
        set_("record_every", integer("record_every", self.record_every, 1))
        self._check_resources(plant, reference)
        set_("rtol", number("rtol", self.rtol))
        set_("atol", number("atol", self.atol))
        if self.mode == "continuous" and isinstance(self.plant, Plant) and not self.plant.continuous:
            raise InputError(f"mode='continuous' needs a plant with a continuous-time form; {type(self.plant).__name__} has none")
        self._check_plant_change(plant)
        reference.check_limits(plant, np.linspace(0.0, self.duration, 1 + int(min(2000, self.steps))))
        for name, size in (("q0", plant.nq), ("v0", plant.nv)):
            if getattr(self, name) is not None:
                set_(name, as_vector(name, getattr(self, name), size).copy())  # the caller keeps its array
        if not isinstance(self.gains, dict) or any(not isinstance(name, str) or not isinstance(values, dict)
                                                   for name, values in self.gains.items()):
            raise InputError(f"gains must map controller names ({', '.join(CONTROLLERS)}, module:Class, file.py:Class) to dicts "
                             f"of gains, got {shown(self.gains)}")
        for name, values in self.gains.items():
            check_gain_names(name, values)
        text("description", self.description)
        set_("strict", flag("strict", self.strict))

    def _check_resources(self, plant: Dynamics, reference: Reference) -> None:
        """Refuse, before any work, a run that cannot fit in memory, a sensor delay longer
        than the run and a reference the control period cannot sample."""
        periods = self.duration / self.dt  # a float: it may be far beyond any int a run can hold
        samples = periods / self.record_every + 1
        check_fits(samples * loop.bytes_per_sample(plant, self.mode), f"recording {samples:.4g} samples of the run",
                   "shorten the duration or raise dt or record_every")
        if self.sensor.delay >= periods:
            raise InputError(f"sensor delay must be shorter than the run ({round(periods)} control periods), "
                             f"got {self.sensor.delay} samples")
        frequency = reference.highest_frequency()
        if frequency is not None and frequency >= 0.5 / self.dt:
            raise TrajectoryError(f"the reference's frequency must be below the Nyquist frequency 1/(2 dt) = "
                                  f"{0.5 / self.dt:g} Hz of the control period, got {frequency:g} Hz")

    @staticmethod
    def _plant_dynamics(name, plant) -> Dynamics:
        if isinstance(plant, Plant):
            return plant.dynamics
        return instance(name, plant, Dynamics, "an adsmc Dynamics object, an adsmc Plant or None")

    def _check_plant_change(self, plant: Dynamics) -> None:
        change = self.plant_change
        if change is None:
            return
        if not (isinstance(change, tuple) and len(change) == 2 and isinstance(change[1], (Dynamics, Plant))):
            raise InputError(f"plant_change must be None or a (time [s], Dynamics or Plant) pair, got {shown(change)}")
        when = number("plant_change time", change[0], NONNEGATIVE, "s")
        if not 0 < when < self.duration:
            raise InputError(f"plant_change time must be in (0, duration = {self.duration:g}) s, got {shown(change[0])}")
        later = self._plant_dynamics("plant_change plant", change[1])
        if (later.nq, later.nv) != (plant.nq, plant.nv):
            raise InputError(f"the changed plant has nq = {later.nq}, nv = {later.nv} but the robot has "
                             f"nq = {plant.nq}, nv = {plant.nv}")
        if self.mode != "sampled":
            raise InputError("plant_change needs mode='sampled'")

    # -- derived -----------------------------------------------------------------------
    @property
    def steps(self) -> int:
        """Control periods in the run."""
        return int(round(self.duration / self.dt))

    @property
    def actuator_limits(self) -> np.ndarray | None:
        """The per-joint torque bounds [N·m] the plant's actuators clip to (``torque_limit``
        worked out for the plant), or None."""
        return self._actuator_limits

    @property
    def plant_friction(self) -> Friction | None:
        """The plant's joint friction (``friction`` and the file's, worked out for the
        plant), or None."""
        return self._friction

    @property
    def file_terms(self) -> dict:
        """What of the robot's file acts on the plant (:attr:`file_friction`): ``damping``
        [N·m·s/rad, N·s/m] and ``friction`` [N·m, N], one per joint, each where the file
        declares some; empty where nothing acts."""
        return dict(self._file_terms)

    def with_gains(self, gains: dict) -> "Scenario":
        """A copy whose :attr:`gains` are this one's with ``gains`` (per controller name,
        ``{"adsmc": {"delta": 20.0}}``) set over them, gain by gain.

        Raises
        ------
        InputError
            An unknown controller; GainError for a gain it does not have.
        """
        if not isinstance(gains, dict) or any(not isinstance(values, dict) for values in gains.values()):
            raise InputError(f"gains must map controller names to dicts of gains, got {shown(gains)}")
        merged = {name: dict(values) for name, values in self.gains.items()}
        for name, values in gains.items():
            merged.setdefault(name, {}).update(values)
        return self.replace(gains=merged)

    def replace(self, **changes) -> "Scenario":
        """A copy with ``changes`` applied, checked again; what depends on the plant
        (``"urdf"`` friction and torque limits) is worked out again for the new one.

        What a builder derived from its arguments stays as it was built: the paper's d2,
        scaled by its plant's mass matrix, and classic SMC's f_half, the bound of d2 over
        its duration. For another plant or duration build it again
        (``paper_scenario(model, duration, plant=...)``), or replace those too.

        Returns
        -------
        Scenario
        """
        return dataclasses.replace(self, **changes)

    def stepped_by(self, engine: str) -> "Scenario":
        """This scenario with its plant stepped by ``engine``: ``"pinocchio"`` (RK4 on
        Pinocchio's ABA, as built) or ``"mujoco"``, ``"mujoco-euler"``,
        ``"mujoco-implicitfast"`` (a :class:`adsmc.MuJoCoPlant` of the same robot with
        MuJoCo's RK4, Euler or implicitfast, payload and changed inertias included, with
        the robot file's ``[mujoco]`` table; :attr:`plant_change` too).

        Returns
        -------
        Scenario

        Raises
        ------
        InputError
            An unknown engine, a plant already given as a Plant object, or a robot MuJoCo
            cannot step (eq. (28) in closed form has no body: use its URDF fixture).
        MissingDependencyError
            ``"mujoco"`` without MuJoCo installed.
        """
        integrator = PLANTS[choice("plant", engine, tuple(PLANTS))]
        if integrator is None:
            return self
        from .mujoco_plant import MuJoCoPlant

        def on_mujoco(plant):
            if isinstance(plant, Plant):
                raise InputError(f"the scenario's plant is already a {type(plant).__name__}; stepped_by() takes a "
                                 "scenario whose plant is a Dynamics")
            return MuJoCoPlant(plant, integrator=integrator)

        changes = {"plant": on_mujoco(self.robot if self.plant is None else self.plant)}
        if self.plant_change is not None:
            changes["plant_change"] = (self.plant_change[0], on_mujoco(self.plant_change[1]))
        return self.replace(**changes)

    def controller(self, name, **gains) -> Controller:
        """The controller ``name`` on this scenario's robot: a short name (``"adsmc"``,
        ``"smc"``, ``"ctc"``, any a user registered), ``"module:Class"``,
        ``"file.py:Class"`` or a Controller class (:mod:`adsmc.controllers.registry`),
        with its defaults, then the scenario's gains for it (:attr:`gains`, by its name),
        then ``gains``.

        Returns
        -------
        Controller

        Raises
        ------
        InputError
            A controller there is not (the message says why); GainError for a gain it
            has not, or a value it refuses.
        """
        return build(name, self.robot, {**self.gains.get(label_of(name), {}), **gains})

    def new_plant(self, plant=None) -> Plant:
        """The Plant a run steps: ``plant`` (default :attr:`plant`, else the robot) as
        it is if it is a Plant, else a Dynamics stepped by our RK4 at :attr:`substeps`."""
        plant = (self.robot if self.plant is None else self.plant) if plant is None else plant
        return plant if isinstance(plant, Plant) else RigidBodyPlant(plant, self.substeps)

    def changed_plant(self, current: Plant) -> Plant:
        """The plant of :attr:`plant_change`, started at ``current``'s state."""
        later = self.new_plant(self.plant_change[1])
        later.start(current.q, current.v, self.disturbance, self._friction)
        return later

    # -- running ---------------------------------------------------------------------------
    def run(self, controller: Controller) -> Result:
        """Run ``controller`` (reset first) on this scenario.

        Returns
        -------
        Result
            The recorded run.

        Raises
        ------
        InputError
            ``controller`` is not a Controller of a model of the robot's size.
        SimulationError
            The closed loop diverged or could not be integrated; LimitError: the run is
            flagged and the scenario is :attr:`strict`.
        """
        controller = instance("controller", controller, Controller, "an adsmc Controller")
        model, robot = controller.dynamics, self.robot
        if (model.nq, model.nv) != (robot.nq, robot.nv):
            raise InputError(f"the controller's model has nq = {model.nq}, nv = {model.nv} but the robot has nq = {robot.nq}, "
                             f"nv = {robot.nv}")
        if self.mode == "continuous" and type(controller).reset is not Controller.reset and (
                type(controller).continuous_law is Controller.continuous_law):
            raise InputError(f"{type(controller).__name__} keeps state (it has a reset) but no continuous form "
                             "(continuous_law): mode='continuous' would advance its state at every solver evaluation; "
                             "give it one (adsmc.Controller's doc, step 6) or run mode='sampled'")
        controller.reset()
        plant = self.new_plant()
        q_ref, v_ref, _ = self.reference(0.0)
        plant.start(q_ref if self.q0 is None else self.q0, v_ref if self.v0 is None else self.v0,
                    self.disturbance, self._friction)
        dynamics = plant.dynamics  # the plant at t = 0 names the run
        run = loop.sampled if self.mode == "sampled" else loop.continuous
        columns = run(self, controller, plant)
        if not controller.has_observer:
            columns.update(d_hat=None, d_true=None, gamma_hat=None)
        described, extras = plant.describe(), {**columns.pop("extras"), **self.reference.extras(columns["t"], columns["q"])}
        result = Result(
            **columns,
            q_d_offset=loop.differences(dynamics, dynamics.neutral(), columns["q_d"]),
            joint_names=tuple(dynamics.joint_names),
            joint_units=tuple(dynamics.joint_units),
            robot=dynamics.name,
            controller=type(controller).__name__,
            mode=self.mode,
            dt=self.dt,
            info={"steps": self.steps, "substeps": described.get("substeps", self.substeps), "record_every": self.record_every,
                  "plant": described, "gains": gains_of(controller), "file_terms": self.file_terms},
            **judged_by(dynamics, self.actuator_limits),
            extras=extras,
        )
        if self.strict and result.flags:
            raise LimitError(f"{result.controller}'s run on {result.robot} is flagged: {flags_text(result.flags)}",
                             result, result.flags)
        return result
