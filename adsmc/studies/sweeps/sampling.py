"""One sample of a study: its parameters drawn, its Scenario built from the base
scenario, each controller run, one table row per controller.

Determinism: sample i draws from ``numpy.random.default_rng([seed, i])`` and runs the
same arithmetic wherever it runs, so the table depends only on the study and the seed,
not on the executor or the number of workers.
"""

from __future__ import annotations

import json
from functools import lru_cache

import numpy as np

from ...controllers import gain_key, gains_of
from ...errors import LimitError, MissingDependencyError, StudyError
from ...paper import MODELS as PAPER_MODELS
from ...paper import PaperTwoDof, paper_disturbance, paper_model, paper_scenario, table1
from ...paper.scenario import DURATION as PAPER_DURATION
from ...robots import load_robot
from ...sim.scenario import Scenario
from ...sim.sensors import Sensor
from ..robot_scenario import robot_scenario
from .study import Study
from .table import Columns

__all__ = ["REDRAWS", "base_record", "base_scenario", "columns", "constant_gains", "draw", "run_sample",
           "sample_parameters", "sample_scenario"]

#: draws of Table 1's parameters before a sample is given up as not positive definite
REDRAWS = 1000


@lru_cache(maxsize=4)
def _base(definition: str) -> Scenario:
    """The base scenario of the study whose :func:`_key` is ``definition``."""
    study = json.loads(definition)
    if study["robot"] in PAPER_MODELS:
        base = paper_scenario(paper_model(study["robot"]), study["duration"] or PAPER_DURATION, dt=study["dt"])
    else:
        base = robot_scenario(load_robot(study["robot"], locked_joints=study["locked_joints"]), study["duration"],
                              study["dt"], trajectory=study["trajectory"])
    base = base.with_gains(study["gains"]) if study["gains"] else base
    changes = {name: study[name] for name in ("strict", "file_friction") if getattr(base, name) != study[name]}
    return base.replace(**changes) if changes else base


def _key(study: Study) -> str:
    """What the base scenario of ``study`` is built from, as text (a cache key)."""
    names = ("robot", "duration", "dt", "gains", "locked_joints", "strict", "file_friction", "trajectory")
    return json.dumps({name: getattr(study, name) for name in names}, sort_keys=True)


def base_scenario(study: Study) -> Scenario:
    """The study's base scenario (cached per process): the paper's for the paper models,
    the robot file's ``[scenario]`` otherwise (its robot with the study's locked joints,
    following the study's trajectory file where it has one), with the study's duration
    (where it gives one), dt, gains, strictness and file friction."""
    return _base(_key(study))


def columns(study: Study) -> Columns:
    """The columns of the study's table."""
    return Columns(study, base_scenario(study).robot)


def draw(study: Study, rng: np.random.Generator, base: Scenario) -> dict:
    """The sampled parameters of one sample, by column name."""
    values = {}
    for name, spec in study.parameters.items():
        if name == "table1":
            values.update(_draw_table1(spec, rng, base.reference, base.duration))
        elif name in ("mass", "inertia"):
            for body in base.robot.body_names:
                values[f"{name}_{body}"] = float(rng.uniform(1 - spec, 1 + spec))
        else:
            values[name] = float(rng.uniform(*spec))
    return values


def _draw_table1(fraction: float, rng: np.random.Generator, reference, duration: float) -> dict:
    nominal, half_width = table1()
    q2 = reference.sample(np.linspace(0.0, duration, 2001))[0][:, 1]
    grid = np.linspace(q2.min() - 0.2, q2.max() + 0.2, 401)  # the range q2 sweeps, and a margin for the error
    for _ in range(REDRAWS):
        a = rng.uniform(nominal - fraction * half_width, nominal + fraction * half_width)
        model = PaperTwoDof(a, check_positive_definite=False)
        if a[5] > 0 and all(model.mass_matrix([0.0, x])[0, 0] > 0 for x in grid):
            return {f"a{i + 1}": float(x) for i, x in enumerate(a)}
    raise StudyError(f"no draw of Table 1's ±{fraction:g} in {REDRAWS} gave a positive definite M over q2 in "
                     f"[{grid[0]:.3g}, {grid[-1]:.3g}] rad")


def _plant(study: Study, base: Scenario, values: dict):
    if "table1" in study.parameters:
        return PaperTwoDof([values[f"a{i}"] for i in range(1, 9)])
    plant = base.robot if base.plant is None else base.plant
    if "mass" in study.parameters or "inertia" in study.parameters:
        bodies = base.robot.body_names
        plant = plant.with_inertials([values.get(f"mass_{b}", 1.0) for b in bodies],
                                     [values.get(f"inertia_{b}", 1.0) for b in bodies])
    return plant


def sample_scenario(study: Study, base: Scenario, values: dict, noise_seed: int) -> Scenario:
    """The base scenario with the sample's plant, disturbances and sensor, the plant
    stepped by the study's engine."""
    plant = _plant(study, base, values)
    changes = {"plant": plant, "sensor": Sensor(velocity="state", position_noise=values.get("position_noise", 0.0),
                                                velocity_noise=values.get("velocity_noise", 0.0), seed=noise_seed)}
    if study.paper:
        changes["disturbance"] = paper_disturbance(plant, values.get("d1_scale", 1.0), values.get("d2_scale", 1.0),
                                                   values.get("disturbance_frequency", 0.5))
    return base.replace(**changes).stepped_by(study.plant)


def _drawn(study: Study, seed: int, index: int, base: Scenario) -> tuple[dict, int]:
    """Sample ``index``'s parameters and its sensor's noise seed."""
    rng = np.random.default_rng([seed, index])
    values = draw(study, rng, base)
    return values, int(rng.integers(2**31))


def sample_parameters(study: Study, seed: int, index: int) -> dict:
    """The parameters sample ``index`` draws, by column, as its rows hold them (none for
    a sample that cannot be drawn)."""
    try:
        return _drawn(study, seed, index, base_scenario(study))[0]
    except Exception:  # as run_sample records it
        return {}


def run_sample(study: Study, seed: int, index: int) -> list:
    """The rows of sample ``index``: one per controller, with the sampled parameters,
    every metric per joint, and ``error`` (empty, or why the run failed)."""
    base, table = base_scenario(study), columns(study)
    values = {}
    try:
        values, noise_seed = _drawn(study, seed, index, base)
        scenario = sample_scenario(study, base, values, noise_seed)
    except Exception as error:  # a sample that cannot be drawn or built is recorded, not fatal
        return [table.row(index, name, values, None, f"{type(error).__name__}: {error}") for name in study.controllers]
    rows = []
    for name in study.controllers:
        gains = {gain_key(key)[1]: value for key, value in values.items() if gain_key(key)[0] == name}
        try:
            rows.append(table.row(index, name, values, scenario.run(scenario.controller(name, **gains)), ""))
        except LimitError as error:  # strict: a flagged run fails, its metrics kept
            rows.append(table.row(index, name, values, error.result, f"{type(error).__name__}: {error}"))
        except Exception as error:  # one failing run is recorded in its row
            rows.append(table.row(index, name, values, None, f"{type(error).__name__}: {error}"))
    return rows


def constant_gains(study: Study, controller: str) -> dict:
    """The gains of ``controller`` the study fixes (a range [x, x]), by name."""
    return {gain_key(name)[1]: spec[0] for name, spec in study.parameters.items()
            if gain_key(name)[0] == controller and spec[0] == spec[1]}


def _centre(study: Study) -> dict:
    """A sample's parameters at the centre of every distribution, by column name."""
    values = {}
    for name, spec in study.parameters.items():
        if name == "table1":
            values.update({f"a{i + 1}": float(x) for i, x in enumerate(table1()[0])})
        elif name not in ("mass", "inertia") and "." not in name:  # a factor 1 is what a missing value is
            values[name] = (spec[0] + spec[1]) / 2
    return values


def base_record(study: Study) -> tuple[dict, dict]:
    """The base scenario built once as a sample is, at the centre of the distributions,
    with each controller and the study's constant gains, before any sample runs: a base
    that cannot run fails here, not in every sample. Returns what the table's metadata
    records of it: the plant's :meth:`~adsmc.sim.plants.Plant.describe` and each
    controller's gains (:func:`adsmc.controllers.gains_of`; a gain the study samples is a
    column of the table instead).

    Raises
    ------
    StudyError
        The base scenario or a controller cannot be built (the message says why).
    MissingDependencyError
        Its plant needs what is not installed (MuJoCo).
    """
    base = base_scenario(study)
    try:
        scenario = sample_scenario(study, base, _centre(study), 0)
        gains = {}
        for name in study.controllers:
            constant = constant_gains(study, name)
            sampled = {gain_key(key)[1] for key in study.parameters if gain_key(key)[0] == name} - set(constant)
            kept = gains_of(scenario.controller(name, **constant))
            gains[name] = {key: value for key, value in kept.items() if key not in sampled}
        return scenario.new_plant().describe(), gains
    except MissingDependencyError:
        raise
    except Exception as error:  # whatever the base raises, every sample would
        raise StudyError(f"the study's base scenario ({study.robot}, plant {study.plant}) cannot run, so no sample can: "
                         f"{type(error).__name__}: {' '.join(str(error).split())}") from None
