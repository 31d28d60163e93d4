"""Every gain and bound of every controller is set in one spelling wherever work starts:
--gain, a robot file's [gains.<controller>], a study file's and Scenario.controller; per
joint as a list; the messages count the robot's joints."""

import json

import numpy as np
import pytest

import adsmc
from adsmc.controllers import CONTROLLERS, default_gains, gain_names
from adsmc.studies.sweeps import Study, sweep

from conftest import run_cli


def test_every_gain_and_bound_of_every_controller_is_a_gain():
    assert gain_names(adsmc.ADSMC) == ("delta", "epsilon", "h", "K", "c", "boundary", "beta0", "gamma0", "gamma_max",
                                       "leakage", "torque_limit")
    assert default_gains(adsmc.ADSMC)["gamma_max"] is None and default_gains(adsmc.ADSMC)["leakage"] == 0.0
    for controller in CONTROLLERS.values():  # each a keyword of its constructor
        import inspect

        assert set(gain_names(controller)) <= set(inspect.signature(controller).parameters)
        assert "torque_limit" in gain_names(controller)


def test_the_command_line_sets_a_per_joint_gain_and_the_options_beyond_the_paper(tmp_path):
    out = tmp_path / "r.json"
    done = run_cli("run", "ur5", "--duration", 0.2, "--controller", "adsmc", "--gain", "adsmc.K=1,1,1,1,1,5",
                   "--gain", "adsmc.gamma_max=5", "--gain", "adsmc.leakage=0.1", "--gain", "adsmc.torque_limit=urdf",
                   "--json", out)
    assert done.returncode == 0, done.stderr
    gains = json.loads(out.read_text())["runs"][0]["gains"]
    assert gains["K"] == [1, 1, 1, 1, 1, 5] and gains["gamma_max"] == 5.0 and gains["leakage"] == 0.1
    assert gains["torque_limit"] == [150.0, 150.0, 150.0, 28.0, 28.0, 28.0]  # UR5's URDF


@pytest.mark.parametrize("gain, message", [
    ("adsmc.K=1,1,1,1,1,1,5", "adsmc: error: K must be a number > 0 [rad/s^2] or 6 of them (one per joint), got "
                              "[1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 5.0]"),
    ("adsmc.gamma_max=0.001", "adsmc: error: gamma_max must be >= gamma0 = 0.01, got 0.001"),
    ("ctc.torque_limit=max", "adsmc: error: argument --gain: expected CONTROLLER.NAME=VALUE with VALUE a finite number, "
                             "one per joint separated by commas, or urdf, got 'ctc.torque_limit=max'"),
    ("adsmc.K=1,,1", "adsmc: error: argument --gain: expected CONTROLLER.NAME=VALUE with VALUE a finite number"),
])
def test_a_bad_gain_is_one_line_counting_the_robots_joints(gain, message):
    done = run_cli("run", "ur5", "--duration", 0.1, "--gain", gain)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and done.stderr.startswith(message), done.stderr


def gains_file(tmp_path, table: str):
    path = tmp_path / "arm.toml"
    path.write_text(f'name = "arm"\ndescription = "d"\n[model]\nurdf = "{adsmc.robots.bundled_dir("urdf") / "paper_2dof.urdf"}"\n'
                    f"[scenario]\nduration = 0.2\n{table}")
    return path


def test_a_robot_file_sets_every_gain_in_the_same_spelling(tmp_path):
    path = gains_file(tmp_path, '[gains.adsmc]\nK = [0.5, 2]\ngamma_max = 5\nleakage = 0.1\ntorque_limit = "urdf"\n')
    scenario = adsmc.robot_scenario(adsmc.load_robot(path))
    controller = scenario.controller("adsmc")
    assert controller.K.tolist() == [0.5, 2.0] and controller.gamma_max == 5.0 and controller.leakage == 0.1
    assert controller.torque_limit.tolist() == [1.0, 1.0]  # the fixture's URDF effort limits


@pytest.mark.parametrize("table, message", [
    ("[gains.adsmc]\nK = [0.5, 2, 3]\n", "table 'gains': K must be a number > 0 [rad/s^2] or 2 of them (one per joint), "
                                         "got [0.5, 2, 3]"),
    ("[gains.adsmc]\nK = true\n", "key 'gains.adsmc.K' must be a finite number or a list of them (one per joint), got True"),
    ("[gains.adsmc]\nK = [[1], [2]]\n", "key 'gains.adsmc.K' must be a finite number or a list of them (one per joint)"),
    ('[gains.adsmc]\ndelta = "urdf"\n', "table 'gains': delta must be a number > 0 [1/s] or 2 of them (one per joint), "
                                        "got 'urdf'"),
    ("[gains.adsmc]\ndelta = 1e-400\n", "1e-400 is below the smallest number a double holds (it would be read as 0.0)"),
])
def test_a_robot_files_gains_are_checked_as_the_apis(tmp_path, table, message):
    path = gains_file(tmp_path, table)
    with pytest.raises(adsmc.RobotFileError) as caught:
        adsmc.robot_scenario(adsmc.load_robot(path))
    assert str(caught.value).startswith(f"{path}: ") and message in str(caught.value), str(caught.value)


def test_scenario_controller_takes_every_gain(fixture_robot):
    scenario = adsmc.robot_scenario(fixture_robot, 0.1)
    controller = scenario.controller("adsmc", K=[1.0, 3.0], gamma_max=2.0, leakage=0.5, torque_limit=[0.5, 0.5])
    assert controller.K.tolist() == [1.0, 3.0] and controller.gamma_max == 2.0 and controller.torque_limit.tolist() == [0.5] * 2
    assert scenario.with_gains({"adsmc": {"gamma_max": 2.0}}).controller("adsmc").gamma_max == 2.0


def test_a_study_files_gains_are_constants_of_every_sample(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('robot = "paper_2dof"\nduration = 0.1\ncontrollers = ["adsmc"]\n[parameters]\nmass = 0.05\n'
                    '[gains.adsmc]\nK = [1, 3]\ngamma_max = 4\n')
    study = Study.from_file(path)
    assert study.gains == {"adsmc": {"K": [1, 3], "gamma_max": 4}}
    result = sweep(study, 2, out=tmp_path / "s.csv", workers=1, progress=False, plot=False)
    assert not result.failures()
    recorded = json.loads((tmp_path / "s.csv.json").read_text())
    assert recorded["gains"]["adsmc"]["K"] == [1.0, 3.0] and recorded["gains"]["adsmc"]["gamma_max"] == 4.0
    assert recorded["study"]["gains"] == {"adsmc": {"K": [1, 3], "gamma_max": 4}}


@pytest.mark.parametrize("gains, message", [
    ({"adsmc": {"Kp": 1}}, "study gains.adsmc: adsmc has no gain 'Kp' (gains: delta, epsilon"),
    ({"smc": {"c": 1}}, "study gains.smc is for a controller the study does not run (adsmc)"),
    ({"adsmc": {"K": "big"}}, "study gains.adsmc.K must be a finite number or a list of them (one per joint), got 'big'"),
    ({"adsmc": 3}, "study gains must hold one table per controller, [gains.<controller>], got {'adsmc': 3}"),
])
def test_a_study_refuses_a_gain_it_cannot_set(gains, message):
    with pytest.raises(adsmc.StudyError) as caught:
        Study("paper_2dof", controllers=("adsmc",), gains=gains)
    assert str(caught.value).startswith(message), str(caught.value)


def test_a_study_holds_gains_and_locks_given_in_numpys_types_as_plain_data():
    from adsmc.studies.sweeps.sampling import _key

    study = Study("ur5", {"mass": 0.1}, gains={"adsmc": {"delta": np.float32(30), "K": np.arange(1, 7)}},
                  locked_joints={"wrist_3_joint": np.float64(0.25)})
    assert study.gains == {"adsmc": {"delta": 30.0, "K": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]}}
    assert type(study.gains["adsmc"]["delta"]) is float and type(study.locked_joints["wrist_3_joint"]) is float
    assert json.loads(_key(study))["locked_joints"] == {"wrist_3_joint": 0.25}


@pytest.mark.parametrize("robot, locked, message", [
    ("ur5", {1: 0.1}, "study locked_joints must name joints by strings, got [1]"),
    ("ur5", {"wrist_3_joint": float("nan")}, "study locked_joints.wrist_3_joint must be a finite number [rad or m], got nan"),
    ("paper_2dof", ["joint1"], "study locked_joints: paper_2dof is the paper's two-joint arm, whose scenario needs both"),
    ("PaperTwoDof", {"joint1": 0.1}, "study locked_joints: PaperTwoDof is the paper's two-joint arm"),
])
def test_a_study_refuses_a_lock_it_cannot_make(robot, locked, message):
    with pytest.raises(adsmc.StudyError) as caught:
        Study(robot, locked_joints=locked)
    assert str(caught.value).startswith(message), str(caught.value)


def test_a_reference_of_a_continuous_jointed_robot_built_without_robot_says_so():
    from example_robot_data import getModelPath

    kinova = adsmc.load_robot(getModelPath("kinova_description/robots/kinova.urdf") + "/kinova_description/robots/kinova.urdf")
    assert (kinova.nq, kinova.nv) == (9, 6)
    with pytest.raises(adsmc.TrajectoryError) as caught:
        adsmc.Sinusoid(kinova.home, [0.1] * 6, 0.2)
    assert str(caught.value) == (
        "amplitude must be a finite number [rad] or 9 of them (one per joint), got [0.1, 0.1, 0.1, 0.1, 0.1, 0.1] -- "
        "without robot= each of the centre's 9 coordinates is a joint; a robot with continuous joints, whose centre holds "
        "each one's (cos, sin), needs robot= to count its joints")
    assert adsmc.Sinusoid(kinova.home, [0.1] * 6, 0.2, robot=kinova).nv == 6
    np.testing.assert_array_equal(adsmc.ADSMC(kinova, K=[1, 1, 1, 1, 1, 2]).K, [1, 1, 1, 1, 1, 2])
