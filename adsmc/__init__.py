"""adsmc: the adaptive disturbance-observer-based exponential sliding mode controller of
Liu, Liu and Sheng (2020) for any fixed-base robot, on Pinocchio's rigid-body dynamics.

The package follows the flow of a run: :mod:`adsmc.robots` (robot files and URDFs in) ->
:mod:`adsmc.dynamics` (M, C v + G, forward dynamics) -> :mod:`adsmc.controllers` ->
:mod:`adsmc.sim` (Scenario, plants, the closed loop, Result, metrics) -> :mod:`adsmc.studies`
(the paper's study, robot scenarios, faults, sweeps) and, downstream, :mod:`adsmc.plots`,
:mod:`adsmc.viz` and the command line (:mod:`adsmc.cli`). :mod:`adsmc.paper` holds
everything specific to the paper; :mod:`adsmc.checks` the validation every entry point
uses.
"""

from .controllers import ADSMC, ClassicSMC, ComputedTorque, Controller, Evaluation
from .dynamics import Dynamics, RobotDynamics
from .errors import (
    AdsmcError,
    ContractError,
    GainError,
    InputError,
    MissingDependencyError,
    ModelError,
    NotPositiveDefiniteError,
    OutputError,
    ResourceError,
    RobotFileError,
    RobotNotFoundError,
    SimulationError,
    StudyError,
    TrajectoryError,
    UnknownRobotError,
)
from .paper import PaperTwoDof, paper_disturbance, paper_scenario
from .robots import bundled_robots, load_robot
from .sim import (
    CartesianReference,
    Disturbance,
    Friction,
    FunctionReference,
    MuJoCoPlant,
    MultiSine,
    Plant,
    Quintic,
    Reference,
    Result,
    RigidBodyPlant,
    Scenario,
    Sensor,
    Sinusoid,
    Spline,
    Trajectory,
    Waypoints,
    load_result,
    read_trajectory,
    simulate,
)
from .studies import Study, SweepResult, robot_scenario, sweep

__version__ = "0.1.0"

__all__ = [
    "ADSMC",
    "AdsmcError",
    "CartesianReference",
    "ClassicSMC",
    "ComputedTorque",
    "ContractError",
    "Controller",
    "Disturbance",
    "Dynamics",
    "Evaluation",
    "Friction",
    "FunctionReference",
    "GainError",
    "InputError",
    "MissingDependencyError",
    "ModelError",
    "MuJoCoPlant",
    "MultiSine",
    "NotPositiveDefiniteError",
    "OutputError",
    "PaperTwoDof",
    "Plant",
    "Quintic",
    "Reference",
    "ResourceError",
    "Result",
    "RigidBodyPlant",
    "RobotDynamics",
    "RobotFileError",
    "RobotNotFoundError",
    "Scenario",
    "Sensor",
    "SimulationError",
    "Sinusoid",
    "Spline",
    "Study",
    "StudyError",
    "SweepResult",
    "Trajectory",
    "TrajectoryError",
    "UnknownRobotError",
    "Waypoints",
    "bundled_robots",
    "load_result",
    "load_robot",
    "paper_disturbance",
    "paper_scenario",
    "read_trajectory",
    "robot_scenario",
    "simulate",
    "sweep",
]
