"""MuJoCo as the plant (adsmc.MuJoCoPlant): MuJoCo's M(q) and bias forces equal
Pinocchio's for every robot it loads, and the closed loop on MuJoCo's RK4 follows the
Pinocchio RK4 plant's trajectory."""

import copy
import json
import pickle
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import adsmc
from adsmc.robots.mujoco_bridge import Layout, dynamics_difference, mujoco_model
from adsmc.sim.mujoco_plant import MuJoCoPlant

from conftest import TREE_URDF, run_cli

mujoco = pytest.importorskip("mujoco", reason="MuJoCo is the extra 'mujoco', part of the test extra")

ROBOTS = ["ur5", "paper_2dof", "mjcf_arm", TREE_URDF]  # the tree: continuous, revolute and prismatic joints
#: example-robot-data robots loaded by path: continuous joints (kinova, bravo7, the continuous
#: pendulum), unaligned axes (z1, so100), trees of legs (solo12, go2)
BY_PATH = ["kinova_description/robots/kinova.urdf", "bravo7_description/urdf/bravo7_no_ee.urdf",
           "double_pendulum_description/urdf/double_pendulum_continuous.urdf", "z1_description/urdf/z1.urdf",
           "so_arm_description/urdf/so100.urdf", "xarm_description/urdf/xarm7.urdf", "solo_description/robots/solo12.urdf",
           "go2_description/urdf/go2.urdf"]


def example_robot_data_path(relative: str) -> str:
    from example_robot_data import getModelPath

    return str(Path(getModelPath("ur_description/urdf/ur5_robot.urdf")) / relative)


def random_states(robot, count, rng):
    for _ in range(count):
        q = robot.integrate(robot.neutral(), rng.uniform(-np.pi, np.pi, robot.nv))
        yield q, rng.uniform(-3, 3, robot.nv)


@pytest.mark.parametrize("name", ROBOTS + BY_PATH, ids=["ur5", "paper_2dof", "mjcf_arm", "tree_arm"] + [p.split("/")[-1] for p in BY_PATH])
def test_mujocos_mass_matrix_and_bias_forces_equal_pinocchios(name):
    """1000 random states; the tolerance is relative to the largest entry (the two
    engines sum the same terms in different orders; dynamics_difference, which the
    loaders use, compares each entry on its own joints' scale)."""
    robot = adsmc.load_robot(example_robot_data_path(name) if name in BY_PATH else name)
    model = mujoco_model(robot)  # the engine's reading, without what a plant may add
    layout, data = Layout(robot, model), mujoco.MjData(model)
    worst_m = worst_b = 0.0
    for q, v in random_states(robot, 1000, np.random.default_rng(7)):
        layout.put(data, q, v)
        mujoco.mj_forward(model, data)
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, full)
        index = layout.v_address
        M, bias = full[np.ix_(index, index)], data.qfrc_bias[index]
        M_pin, bias_pin = robot.mass_matrix(q), robot.nonlinear_effects(q, v)
        worst_m = max(worst_m, np.abs(M - M_pin).max() / np.abs(M_pin).max())
        worst_b = max(worst_b, np.abs(bias - bias_pin).max() / max(1.0, np.abs(bias_pin).max()))
    assert worst_m < 1e-12 and worst_b < 1e-12, (worst_m, worst_b)


def test_the_state_goes_to_mujoco_and_back_unchanged(tree_robot):
    plant = MuJoCoPlant(tree_robot)
    for q, v in random_states(tree_robot, 50, np.random.default_rng(1)):
        plant.layout.put(plant.data, q, v)
        back_q, back_v = plant.layout.get(plant.data)
        assert np.allclose(back_q, q, atol=1e-14) and np.array_equal(back_v, v)


def test_adsmc_on_mujocos_rk4_follows_the_pinocchio_plant_on_ur5(ur5):
    reference = adsmc.Sinusoid(ur5.home, 0.3, 0.5, robot=ur5)
    on_mujoco = adsmc.simulate(ur5, adsmc.ADSMC(ur5), reference, 10.0, plant=MuJoCoPlant(ur5, integrator="RK4"))
    on_pinocchio = adsmc.simulate(ur5, adsmc.ADSMC(ur5), reference, 10.0)
    assert np.abs(on_mujoco.q - on_pinocchio.q).max() <= 1e-8
    assert np.abs(on_mujoco.tau - on_pinocchio.tau).max() <= 1e-6


@pytest.mark.parametrize("integrator", ["RK4", "Euler"])
def test_a_plant_run_again_at_another_period_moves_as_a_new_one(ur5, integrator):
    """A plant holds MuJoCo's arrays from its construction and its step from its last
    period: a second run, at another period, after a run at 1 ms, is a new plant's."""
    reference = adsmc.Sinusoid(ur5.home, 0.3, 0.5, robot=ur5)
    plant = MuJoCoPlant(ur5, integrator=integrator)
    adsmc.simulate(ur5, adsmc.ADSMC(ur5), reference, 0.5, plant=plant)
    again = adsmc.simulate(ur5, adsmc.ADSMC(ur5), reference, 0.5, plant=plant, dt=2e-3)
    fresh = adsmc.simulate(ur5, adsmc.ADSMC(ur5), reference, 0.5, plant=MuJoCoPlant(ur5, integrator=integrator), dt=2e-3)
    assert again.t.size == fresh.t.size == 251
    assert np.array_equal(again.q, fresh.q) and np.array_equal(again.tau, fresh.tau)
    assert plant.model.opt.timestep == 2e-3


@pytest.mark.parametrize("copy_of", [copy.copy, copy.deepcopy, lambda plant: pickle.loads(pickle.dumps(plant))],
                         ids=["copy", "deepcopy", "pickle"])
@pytest.mark.parametrize("integrator", ["RK4", "Euler"])
def test_a_copied_plant_steps_its_own_state(ur5, copy_of, integrator):
    """A deep copy (pickle's, a process pool's, Dask's) has its own MjData and a step
    writes the force into that one; a shallow copy shares the original's. Either way its
    run, and the original's after it, are a new plant's."""
    reference = adsmc.Sinusoid(ur5.home, 0.3, 0.5, robot=ur5)
    original = MuJoCoPlant(ur5, integrator=integrator)
    copied = copy_of(original)
    fresh = adsmc.simulate(ur5, adsmc.ADSMC(ur5), reference, 0.3, plant=MuJoCoPlant(ur5, integrator=integrator))
    for plant in (copied, original):
        result = adsmc.simulate(ur5, adsmc.ADSMC(ur5), reference, 0.3, plant=plant)
        assert np.array_equal(result.q, fresh.q) and np.abs(result.q[-1] - result.q[0]).max() > 0.01


@pytest.mark.parametrize("integrator", ["Euler", "implicitfast"])
def test_first_order_integrators_track_too(ur5, integrator):
    reference = adsmc.Sinusoid(ur5.home, 0.3, 0.5, robot=ur5)
    result = adsmc.simulate(ur5, adsmc.ADSMC(ur5), reference, 2.0, plant=MuJoCoPlant(ur5, integrator=integrator))
    assert result.metrics(after=1.0)["rmse"].max() < 1e-4


def test_the_plants_extras_are_a_mismatch_the_observer_sees(fixture_robot):
    """Damping and armature that the URDF does not have act on the plant only: they are
    a lumped disturbance of tens of rad/s^2 on this light arm, which ADSMC's D-hat
    follows to within 15 % (measured 7 %) while the arm keeps tracking."""
    reference = adsmc.Sinusoid([0.0, 0.0], 0.5, 0.5)
    damped = MuJoCoPlant(fixture_robot, damping=0.05, armature=0.001)
    result = adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot), reference, 4.0, plant=damped)
    late = result.t > 2.0
    size = np.abs(result.d_true[late]).max(axis=0)
    error = np.abs(result.d_hat[late] - result.d_true[late]).max(axis=0)
    assert (size > 5.0).all() and (error < 0.15 * size).all(), (size, error)
    assert result.metrics(after=2.0)["rmse"].max() < 0.005


@pytest.mark.parametrize("kwargs, message", [
    ({"integrator": "rk45"}, "integrator must be one of 'Euler', 'implicitfast', 'RK4', got 'rk45'"),
    ({"damping": -1.0}, "damping must be a number >= 0 [N m s/rad] or 2 of them (one per joint), got -1.0"),
    ({"limits": "yes"}, "limits must be True or False, got 'yes'"),
])
def test_bad_arguments_are_refused(fixture_robot, kwargs, message):
    with pytest.raises(adsmc.InputError) as caught:
        MuJoCoPlant(fixture_robot, **kwargs)
    assert str(caught.value) == message


def test_what_mujoco_cannot_simulate_is_refused(fixture_robot):
    with pytest.raises(adsmc.InputError, match="has no URDF or MJCF for MuJoCo to load"):
        MuJoCoPlant(adsmc.RobotDynamics(fixture_robot.model, name="built in code"))
    reference = adsmc.Sinusoid([0.0, 0.0], 0.1, 0.5)
    with pytest.raises(adsmc.InputError, match="timestep must divide the control period dt = 0.001 s, got 0.0003 s"):
        adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot), reference, 0.1,
                       plant=MuJoCoPlant(fixture_robot, timestep=3e-4))
    with pytest.raises(adsmc.InputError, match=r"timestep must be at least dt/1000 = 1e-06 s, got 1e-300 s"):
        adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot), reference, 0.1,
                       plant=MuJoCoPlant(fixture_robot, timestep=1e-300))
    with pytest.raises(adsmc.InputError, match="mode='continuous' needs a plant with a continuous-time form"):
        adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot), reference, 0.1, plant=MuJoCoPlant(fixture_robot),
                       mode="continuous")


def test_without_mujoco_the_plant_says_how_to_install_it(fixture_robot, monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco now raises ImportError
    with pytest.raises(adsmc.MissingDependencyError) as caught:
        MuJoCoPlant(fixture_robot)
    assert str(caught.value) == "MuJoCoPlant needs MuJoCo: pip install 'adsmc[mujoco]'"
    assert isinstance(caught.value, ImportError)


def test_inertias_changed_in_code_are_given_to_mujoco(ur5, tree_robot):
    """MuJoCo reads the file: a payload or scaled inertials added in code are copied into
    its bodies, so it steps the robot the scenario describes, not the file's."""
    payload = ur5.with_payload(5.0, "tool0")
    plant = MuJoCoPlant(payload)
    reference = adsmc.Sinusoid(ur5.home, 0.3, 0.5, robot=ur5)
    on_mujoco = adsmc.simulate(ur5, adsmc.ADSMC(ur5), reference, 2.0, plant=plant)
    on_pinocchio = adsmc.simulate(ur5, adsmc.ADSMC(ur5), reference, 2.0, plant=payload)
    assert np.abs(on_mujoco.q - on_pinocchio.q).max() <= 1e-8
    assert np.abs(on_mujoco.q - adsmc.simulate(ur5, adsmc.ADSMC(ur5), reference, 2.0).q).max() > 1e-4  # it matters
    for robot in (ur5.with_inertials([2.0, 0.5, 1.0, 3.0, 1.0, 1.0], [1.0, 2.0, 0.5, 1.0, 1.0, 4.0]),
                  tree_robot.with_payload(1.0)):
        plant = MuJoCoPlant(robot)
        assert dynamics_difference(robot, plant.model, plant.layout, states=200) < 1e-12


def test_a_robot_changed_in_code_otherwise_is_refused_not_stepped_as_its_file(ur5):
    moon = ur5._copy(pin.Model(ur5.model), "ur5 on the moon")
    moon.model.gravity.linear = np.array([0.0, 0.0, -1.62])
    with pytest.raises(adsmc.InputError) as caught:
        MuJoCoPlant(moon)
    assert str(caught.value).startswith("MuJoCoPlant steps the file of 'ur5 on the moon' (")
    assert "whose dynamics are not this robot's even with its inertias copied (relative difference" in str(caught.value)


def test_the_papers_disturbances_on_mujoco_follow_the_pinocchio_plant(fixture_robot):
    """d1 (q' = v + d1) moves MuJoCo's configuration on by the trapezoidal rule after each
    period, d2 is held over it where the RK4 plant evaluates both at each stage (a
    deviation first order in dt): on the paper's scenario on the fixture, ADSMC's run on
    MuJoCo stays within 1e-6 rad of the Pinocchio plant's; classic SMC, whose switching
    amplifies any difference, within 1 % of its tracking error."""
    scenario = adsmc.paper_scenario(fixture_robot, 3.0)
    runs = {}
    for name in ("adsmc", "smc"):
        on_mujoco = scenario.replace(plant=MuJoCoPlant(fixture_robot)).run(scenario.controller(name))
        runs[name] = on_pinocchio = scenario.run(scenario.controller(name))
        deviation = np.abs(on_mujoco.q - on_pinocchio.q).max()
        steady = np.abs(on_pinocchio.e[on_pinocchio.t > 1.0]).max()
        assert deviation < (1e-6 if name == "adsmc" else 0.01 * steady), (name, deviation, steady)
    without_d1 = scenario.replace(plant=MuJoCoPlant(fixture_robot), disturbance=adsmc.Disturbance(d2=scenario.disturbance.d2))
    assert np.abs(without_d1.run(scenario.controller("smc")).q - runs["smc"].q).max() > 1e-3  # d1 was applied


@pytest.mark.slow
def test_mujocos_euler_is_first_order_and_richardsons_rule_estimates_its_error(ur5):
    """MuJoCo's semi-implicit Euler (module doc of adsmc.sim.mujoco_plant): the deviation
    from the RK4 plant halves with the step, and 2 |q_h - q_(h/2)| gives it to 1 %."""
    reference = adsmc.Sinusoid(ur5.home, 0.3, 0.5, robot=ur5)
    exact = adsmc.simulate(ur5, adsmc.ADSMC(ur5), reference, 10.0).q
    runs = {h: adsmc.simulate(ur5, adsmc.ADSMC(ur5), reference, 10.0,
                              plant=MuJoCoPlant(ur5, integrator="Euler", timestep=h)).q for h in (1e-3, 5e-4, 2.5e-4)}
    error = {h: np.abs(q - exact).max() for h, q in runs.items()}
    assert 1.95 < error[1e-3] / error[5e-4] < 2.05 and 1.95 < error[5e-4] / error[2.5e-4] < 2.05, error
    estimate = 2 * np.abs(runs[1e-3] - runs[5e-4]).max()
    assert abs(estimate - error[1e-3]) <= 0.01 * error[1e-3], (estimate, error)
    assert error[1e-3] < 2e-5  # the figure the README gives: 1.04e-5 rad


# -- choosing the engine: Scenario.stepped_by, the command line, studies --------------------


def test_a_scenario_stepped_by_mujoco_keeps_its_payload_and_its_change(ur5):
    from adsmc.studies.robot_scenario import robot_scenario

    scenario = robot_scenario(ur5, 1.0)
    assert scenario.stepped_by("pinocchio") is scenario
    on_mujoco = scenario.stepped_by("mujoco")
    assert isinstance(on_mujoco.plant, MuJoCoPlant) and on_mujoco.plant.dynamics is scenario.plant  # the 2 kg payload
    a, b = (s.run(s.controller("adsmc")) for s in (scenario, on_mujoco))
    assert a.info["plant"]["engine"] == "pinocchio" and b.info["plant"] == {
        "engine": "mujoco", "version": mujoco.__version__, "integrator": "RK4", "timestep": "dt", "substeps": 1, "limits": False}
    # the friction torque (Coulomb's sign(v) too) is held over the period in MuJoCo, evaluated at each RK4 stage in ours
    assert np.abs(a.q - b.q).max() < 0.01 * np.abs(a.e).max()
    without_friction = scenario.replace(friction=None)
    a, b = (s.run(s.controller("adsmc")) for s in (without_friction, without_friction.stepped_by("mujoco")))
    assert np.abs(a.q - b.q).max() < 1e-8  # the payload is MuJoCo's too
    assert scenario.stepped_by("mujoco-euler").plant.integrator == "Euler"
    assert scenario.stepped_by("mujoco-implicitfast").plant.integrator == "implicitfast"
    changed = scenario.replace(plant=ur5, plant_change=(0.5, scenario.plant)).stepped_by("mujoco")
    assert isinstance(changed.plant_change[1], MuJoCoPlant)
    with pytest.raises(adsmc.InputError, match="already a MuJoCoPlant"):
        on_mujoco.stepped_by("mujoco")
    with pytest.raises(adsmc.InputError, match="plant must be one of 'pinocchio', 'mujoco', 'mujoco-euler', 'mujoco-implicitfast', got 'bullet'"):
        scenario.stepped_by("bullet")
    with pytest.raises(adsmc.InputError, match="has no URDF or MJCF for MuJoCo to load"):
        adsmc.paper_scenario(adsmc.PaperTwoDof(), 1.0).stepped_by("mujoco")


def test_adsmc_run_on_mujoco_records_its_plant_and_matches_pinocchio(tmp_path):
    runs = {}
    for engine in ("pinocchio", "mujoco"):
        result = run_cli("run", "paper_2dof", "--plant", engine, "--duration", 0.5, "--json", tmp_path / f"{engine}.json")
        assert result.returncode == 0, result.stderr
        runs[engine] = json.loads((tmp_path / f"{engine}.json").read_text())
    assert "paper_2dof: 0.5 s on MuJoCo " + mujoco.__version__ + " (RK4); the plant has" in result.stdout
    assert runs["mujoco"]["engine"]["engine"] == "mujoco" and runs["pinocchio"]["engine"]["engine"] == "pinocchio"
    assert len(runs["mujoco"]["runs"]) == len(runs["pinocchio"]["runs"]) == 3
    for a, b in zip(runs["mujoco"]["runs"], runs["pinocchio"]["runs"]):
        assert a["controller"] == b["controller"] and np.allclose(a["rmse"], b["rmse"], rtol=1e-6)


def test_adsmc_paper_on_mujoco_runs_the_fixture_and_says_why(tmp_path):
    result = run_cli("paper", "--plant", "mujoco", "--duration", 0.5, "--no-figures", "--no-html", "--json", tmp_path / "p.json")
    assert result.returncode == 0, result.stderr
    assert ("on the URDF fixture, stepped by MuJoCo " + mujoco.__version__ + " (RK4); eq. (28) in closed form has no body "
            "for MuJoCo to simulate") in result.stdout
    document = json.loads((tmp_path / "p.json").read_text())
    assert {row["model"] for row in document["runs"]} == {"paper_2dof"} and document["plant"]["engine"] == "mujoco"
    on_pinocchio = json.loads(json.dumps(adsmc.studies.paper_study.run_paper_study(
        tmp_path / "unused", figures=False, html=False, duration=0.5, echo=lambda line: None)))
    fixture = [row for row in on_pinocchio["runs"] if row["model"] == "paper_2dof"]
    assert len(document["runs"]) == len(fixture) == 2
    for a, b in zip(document["runs"], fixture):
        assert np.allclose(a["rmse"], b["rmse"], rtol=1e-3)  # d1 and d2 enter MuJoCo otherwise, to first order in dt
    assert on_pinocchio["plant"]["engine"] == "pinocchio"


def test_a_sweep_on_mujoco_records_its_plant_and_resumes_only_as_such(tmp_path):
    out = tmp_path / "s.csv"
    result = run_cli("sweep", "paper_2dof", "--plant", "mujoco", "--samples", 2, "--duration", 0.2, "--out", out, "--workers", 1)
    assert result.returncode == 0, result.stderr
    assert "seed 0, plant stepped by mujoco" in result.stdout
    metadata = json.loads(Path(f"{out}.json").read_text())
    assert metadata["study"]["plant"] == "mujoco" and metadata["plant"]["engine"] == "mujoco" and "mujoco" in metadata["versions"]
    before = out.read_bytes()
    again = run_cli("sweep", "paper_2dof", "--samples", 3, "--duration", 0.2, "--out", out, "--workers", 1)
    assert again.returncode == 2 and 'study.plant is "mujoco" there and "pinocchio" in this sweep' in again.stderr
    assert out.read_bytes() == before
    on_pinocchio = run_cli("sweep", "paper_2dof", "--samples", 2, "--duration", 0.2, "--out", tmp_path / "p.csv", "--workers", 1)
    assert on_pinocchio.returncode == 0
    rows = [line.split(",") for line in out.read_text().splitlines()[1:]]
    reference = [line.split(",") for line in (tmp_path / "p.csv").read_text().splitlines()[1:]]
    header = out.read_text().splitlines()[0].split(",")
    assert len(rows) == len(reference) == 4  # 2 samples x 2 controllers
    column = header.index(next(name for name in header if name.startswith("rmse")))
    for a, b in zip(rows, reference):
        assert a[:3] == b[:3] and abs(float(a[column]) - float(b[column])) <= 1e-4 * abs(float(b[column]))


def test_a_study_names_its_plant(tmp_path):
    from adsmc.studies.sweeps import Study

    path = tmp_path / "study.toml"
    path.write_text('robot = "paper_2dof"\nplant = "mujoco"\n[parameters]\nmass = 0.1\n')
    assert Study.from_file(path).plant == "mujoco" and Study.from_file(path).describe()["plant"] == "mujoco"
    with pytest.raises(adsmc.StudyError, match="study plant must be one of 'pinocchio', 'mujoco', 'mujoco-euler', 'mujoco-implicitfast', got 'ode'"):
        Study("paper_2dof", plant="ode")
    with pytest.raises(adsmc.StudyError, match="PaperTwoDof is eq. \\(28\\) in closed form"):
        Study.default("PaperTwoDof", plant="mujoco")


def test_d2_is_an_acceleration_on_mujoco_with_the_armature_it_adds(fixture_robot):
    """MuJoCo's M has the armature the plant adds: d2 goes in through that M, so a plant
    with 0.3 kg·m² more on each joint moves as the Pinocchio plant of the same robot
    (through M(q) alone it ended 1.5 rad away)."""
    model = pin.Model(fixture_robot.model)
    model.armature = model.armature + 0.3
    heavy = adsmc.RobotDynamics(model, name="heavy")
    reference, d2 = adsmc.Sinusoid([0.0, 0.0], 0.3, 0.5), adsmc.Disturbance(d2=lambda t, q, v: np.array([2.0, -1.0]))
    controller = adsmc.ComputedTorque(fixture_robot)
    on_mujoco = adsmc.simulate(fixture_robot, controller, reference, 2.0, plant=MuJoCoPlant(fixture_robot, armature=0.3),
                               disturbance=d2)
    on_pinocchio = adsmc.simulate(fixture_robot, controller, reference, 2.0, plant=heavy, disturbance=d2)
    assert np.abs(on_mujoco.q - on_pinocchio.q).max() < 1e-6  # measured 1.7e-7: d2 held over the period
