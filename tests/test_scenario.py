"""Scenarios (adsmc.sim.scenario) and the plant interface (adsmc.sim.plants): one checked
task run for any controller; the paper's, a robot file's, a sweep sample's and each fault
built in one place; a plant of one's own behind the same loop; the controller asked only
through its declared contract."""

import numpy as np
import pytest

import adsmc
import adsmc.testing
from conftest import TREE_URDF, example, run_cli
from adsmc.paper import paper_scenario, smc_f_half
from adsmc.studies.faults import FAULTS, fault_scenario
from adsmc.studies.sweeps import Study
from adsmc.studies.sweeps.sampling import base_scenario


def test_run_is_simulate_with_the_same_arguments(fixture_robot):
    reference = adsmc.Sinusoid([0, 0], 0.3, 0.5)
    scenario = adsmc.Scenario(fixture_robot, reference, 0.5, q0=[0.1, 0.0], sensor=adsmc.Sensor(delay=1))
    direct = adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot), reference, 0.5, q0=[0.1, 0.0],
                            sensor=adsmc.Sensor(delay=1))
    controller = adsmc.ADSMC(fixture_robot)
    for _ in range(2):  # run resets the controller: the same run twice
        np.testing.assert_array_equal(scenario.run(controller).q, direct.q)


def test_the_papers_scenario_is_the_papers_study():
    paper = adsmc.PaperTwoDof()
    scenario = paper_scenario(paper)
    np.testing.assert_array_equal(scenario.q0, [0.05, 0.1])
    np.testing.assert_array_equal(scenario.v0, [0.0, 0.0])
    assert scenario.sensor.velocity == "state" and scenario.duration == 10.0
    np.testing.assert_array_equal(scenario.gains["smc"]["f_half"], smc_f_half(paper, scenario.reference, 10.0))
    q_d, _, _ = scenario.reference(1.0)
    np.testing.assert_allclose(q_d, [np.sin(1.0)] * 2, rtol=1e-15)



def test_the_sweeps_base_scenario_is_built_by_the_papers_builder(monkeypatch):
    """Not a copy assembled again: the sweep's base scenario is what paper_scenario returns."""
    from adsmc.studies.sweeps import sampling

    built = []

    def recording(*args, **kwargs):
        built.append(paper_scenario(*args, **kwargs))
        return built[-1]

    monkeypatch.setattr(sampling, "paper_scenario", recording)
    sampling._base.cache_clear()
    try:
        assert base_scenario(Study.default("PaperTwoDof", duration=3.0)) is built[0]
        assert base_scenario(Study.default("paper_2dof", duration=3.0)) is built[1]
    finally:
        sampling._base.cache_clear()


def test_the_scenarios_gains_apply_then_the_callers(fixture_robot):
    scenario = adsmc.Scenario(fixture_robot, adsmc.Sinusoid([0, 0], 0.1, 0.5), 0.1, gains={"smc": {"f_half": 0.2, "c": 3.0}})
    smc = scenario.controller("smc", c=6.0)
    assert smc.f_half.tolist() == [0.2, 0.2] and smc.c.tolist() == [6.0, 6.0]
    assert scenario.controller("adsmc").delta.tolist() == [15.0, 15.0]  # the paper's
    with pytest.raises(adsmc.InputError, match=r"unknown controller 'pid': expected a short name \(adsmc, smc, ctc\), module:Class or file.py:Class"):
        scenario.controller("pid")
    with pytest.raises(adsmc.GainError):
        scenario.controller("adsmc", delta=-1.0)
    with pytest.raises(adsmc.InputError, match="unknown controller 'pid'"):
        adsmc.Scenario(fixture_robot, adsmc.Sinusoid([0, 0], 0.1, 0.5), 0.1, gains={"pid": {}})
    with pytest.raises(adsmc.InputError, match="gains must map controller names"):
        adsmc.Scenario(fixture_robot, adsmc.Sinusoid([0, 0], 0.1, 0.5), 0.1, gains={"adsmc": 3})


def test_replace_works_out_what_depends_on_the_plant_again(tree_robot):
    scenario = adsmc.Scenario(tree_robot, adsmc.Sinusoid(tree_robot.neutral(), 0.1, 0.5, robot=tree_robot), 0.1,
                              friction="urdf", torque_limit="urdf")
    np.testing.assert_array_equal(scenario.plant_friction.viscous, tree_robot.damping)
    other = tree_robot.with_payload(1.0)
    other.damping[:], other.effort_limit[:] = 2 * tree_robot.damping, 3 * tree_robot.effort_limit
    moved = scenario.replace(plant=other)
    assert moved.friction == moved.torque_limit == "urdf"
    np.testing.assert_array_equal(moved.plant_friction.viscous, other.damping)
    np.testing.assert_array_equal(moved.actuator_limits, other.effort_limit)
    with pytest.raises(adsmc.InputError, match="friction has 6 joints, the robot nv = 4"):
        scenario.replace(friction=adsmc.Friction.of(adsmc.load_robot("ur5"), 1.0))


def test_replace_checks_again(fixture_robot):
    scenario = adsmc.Scenario(fixture_robot, adsmc.Sinusoid([0, 0], 0.1, 0.5), 1.0)
    assert scenario.replace(duration=2.0).steps == 2000
    with pytest.raises(adsmc.InputError, match=r"dt must be <= duration = 1 s, got 2"):
        scenario.replace(dt=2.0)
    with pytest.raises(AttributeError):
        scenario.duration = 3.0  # frozen: a checked task stays checked


def test_a_robot_files_scenario_says_what_the_plant_has(ur5):
    scenario = adsmc.robot_scenario(ur5)
    assert scenario.description.startswith("2 kg payload at tool0; friction viscous 1.0")
    assert scenario.plant is not ur5 and scenario.plant.name == "ur5 + 2 kg at tool0"
    np.testing.assert_array_equal(scenario.actuator_limits, [150, 150, 150, 28, 28, 28])
    assert scenario.duration == 10.0 and adsmc.robot_scenario(ur5, 0.5).duration == 0.5


@pytest.mark.parametrize("fault", FAULTS)
def test_each_fault_is_a_scenario_of_the_nominal_task(fixture_robot, fault):
    scenario = fault_scenario(fixture_robot, fault)
    assert scenario.plant is fixture_robot and scenario.description == FAULTS[fault]
    np.testing.assert_allclose(scenario.reference(1.0)[0], fixture_robot.home + 0.3, rtol=1e-15)  # 0.3 rad at 0.25 Hz
    assert (scenario.robot is fixture_robot) == (fault != "model_error")


EulerPlant = example("euler_plant").EulerPlant  # a plant of one's own, through the public door


def test_a_plant_of_ones_own_runs_behind_the_same_loop(fixture_robot):
    """Euler's error is first order in its step: 10 and 20 sub-steps per period stay close
    to RK4, the finer twice as close; it keeps the plant contract."""
    reference = adsmc.Sinusoid([0, 0], 0.3, 0.5)
    rk4 = adsmc.simulate(fixture_robot, adsmc.ComputedTorque(fixture_robot), reference, 1.0, q0=[0.1, -0.1])
    gaps = []
    for steps in (10, 20):
        euler = adsmc.simulate(fixture_robot, adsmc.ComputedTorque(fixture_robot), reference, 1.0, q0=[0.1, -0.1],
                               plant=EulerPlant(fixture_robot, steps))
        assert euler.robot == "paper_2dof" and euler.t.size == rk4.t.size
        gaps.append(np.abs(euler.q - rk4.q).max())
    assert 0 < gaps[1] < gaps[0] < 1e-3
    assert 1.6 < gaps[0] / gaps[1] < 2.4
    adsmc.testing.check_plant(EulerPlant(fixture_robot, 3))
    with pytest.raises(adsmc.InputError, match="substeps applies to a plant given as a Dynamics"):
        adsmc.simulate(fixture_robot, adsmc.ComputedTorque(fixture_robot), reference, 1.0, plant=EulerPlant(fixture_robot, 1),
                       substeps=2)
    with pytest.raises(adsmc.InputError, match="mode='continuous' needs a plant with a continuous-time form"):
        adsmc.simulate(fixture_robot, adsmc.ComputedTorque(fixture_robot), reference, 1.0, plant=EulerPlant(fixture_robot, 1),
                       mode="continuous")


class Observing(adsmc.ComputedTorque):
    """A controller declaring an observer: its estimates are recorded."""

    has_observer = True
    d_hat = np.array([1.0, 2.0])
    gamma_hat = 0.5


class Undeclared(adsmc.ComputedTorque):
    """Attributes that look like an observer's, not declared: nothing is recorded."""

    d_hat = np.array([1.0, 2.0])
    gamma_hat = 0.5


def test_the_loop_asks_the_controller_only_through_its_declared_contract(fixture_robot):
    reference = adsmc.Sinusoid([0, 0], 0.3, 0.5)
    observing = adsmc.simulate(fixture_robot, Observing(fixture_robot), reference, 0.1)
    assert np.all(observing.d_hat == [1.0, 2.0]) and np.all(observing.gamma_hat == 0.5)
    assert observing.d_true is not None
    undeclared = adsmc.simulate(fixture_robot, Undeclared(fixture_robot), reference, 0.1)
    assert undeclared.d_hat is None and undeclared.gamma_hat is None and undeclared.d_true is None


class Silent(adsmc.ADSMC):
    """Declares an observer, and its continuous-time form gives no estimate."""

    def continuous_law(self, t, x, q, v, q_d, v_d, a_d):
        out = super().continuous_law(t, x, q, v, q_d, v_d, a_d)
        return out._replace(d_hat=None, gamma_hat=None)


def test_a_declared_observer_must_give_its_estimates_in_continuous_time(fixture_robot):
    with pytest.raises(adsmc.InputError, match="Silent declares an observer .* gives no d_hat and gamma_hat"):
        adsmc.simulate(fixture_robot, Silent(fixture_robot), adsmc.Sinusoid([0, 0], 0.1, 0.5), 0.01, mode="continuous")


def test_with_gains_sets_gains_over_the_scenarios_own(fixture_robot):
    scenario = adsmc.paper_scenario(fixture_robot, 0.1)
    f_half = scenario.gains["smc"]["f_half"]
    tuned = scenario.with_gains({"smc": {"c": 8.0}, "ctc": {"kp": 50.0}})
    assert tuned.gains["smc"] == {"f_half": f_half, "c": 8.0} and tuned.gains["ctc"] == {"kp": 50.0}
    assert scenario.gains["smc"] == {"f_half": f_half}  # the original is unchanged
    assert tuned.run(tuned.controller("smc")).info["gains"]["c"] == [8.0, 8.0]
    with pytest.raises(adsmc.GainError, match="smc has no gain 'q'"):
        scenario.with_gains({"smc": {"q": 1.0}})
    with pytest.raises(adsmc.InputError, match="gains must map controller names to dicts of gains, got"):
        scenario.with_gains({"smc": 4.0})


def test_a_urdf_with_no_robot_file_runs_inside_its_limits_by_default(tree_robot):
    """The default sinusoid moves each joint by 0.3 rad, or by half the room from home to
    the nearer limit where that is less: the tree's slide (limits -0.1, 0.2 m) by 0.075 m
    about its middle; its continuous joints, which have no limits, by 0.3 rad."""
    from adsmc.studies.robot_scenario import default_amplitude

    np.testing.assert_allclose(default_amplitude(tree_robot), [0.3, 0.3, 0.075, 0.3])
    near = adsmc.load_robot(TREE_URDF)
    near.home = near.home.copy()
    near.home[2] = 1.9  # the shoulder (q[2]; yaw's cos and sin come first) 0.1 rad from its upper limit 2
    np.testing.assert_allclose(default_amplitude(near), [0.3, 0.05, 0.075, 0.3])
    result = run_cli("run", TREE_URDF, "--duration", "1")
    assert result.returncode == 0, result.stderr
    slide = [line for line in result.stdout.splitlines() if line.startswith("adsmc  slide ")]
    assert slide and slide[0].endswith("  m, N")  # the slide's numbers in metres and newtons
