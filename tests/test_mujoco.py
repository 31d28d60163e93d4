"""MuJoCo as the plant (adsmc.MuJoCoPlant): MuJoCo's M(q) and bias forces equal
Pinocchio's for every robot it loads, and the closed loop on MuJoCo's RK4 follows the
Pinocchio RK4 plant's trajectory."""

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import adsmc
from adsmc.robots.mujoco_bridge import Layout, dynamics_difference, mujoco_model
from adsmc.sim.mujoco_plant import MuJoCoPlant

from conftest import TREE_URDF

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
    engines sum the same terms in different orders)."""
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
    with pytest.raises(adsmc.InputError, match="cannot apply a mismatched disturbance d1"):
        adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot), reference, 0.1, plant=MuJoCoPlant(fixture_robot),
                       disturbance=adsmc.paper_disturbance(fixture_robot))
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
    assert str(caught.value).startswith("MuJoCoPlant steps 'ur5 on the moon''s file (")
    assert "whose dynamics are not this robot's even with its inertias copied (relative difference" in str(caught.value)
