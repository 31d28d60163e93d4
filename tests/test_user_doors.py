"""A user's controller and trajectory go in through the doors the bundled ones use: the
command line (--controller file.py:Class, --gain on it, --trajectory), a robot file's
[scenario] trajectory, a study's trajectory and controllers, each recorded in what the
run writes; and the file's friction can be switched off everywhere it can be switched on."""

import dataclasses
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import adsmc
from adsmc.studies.sweeps import Study, sweep
from adsmc.studies.sweeps.sampling import base_scenario

from conftest import run_cli

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
PD = f"{EXAMPLES / 'pd_gravity.py'}:PDGravity"


def csv_trajectory(path: Path, robot, duration=0.4, rate=50.0) -> Path:
    """Samples of a slow move from rest at home, one column per joint, at ``rate`` [Hz]."""
    t = np.arange(0.0, duration + 1e-12, 1.0 / rate)
    q = robot.home[None, :] + 0.05 * (1 - np.cos(2 * np.pi * 0.5 * t))[:, None]
    lines = [",".join(["t", *robot.joint_names])] + [",".join(f"{x:.17g}" for x in (ti, *qi)) for ti, qi in zip(t, q)]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_a_controller_of_a_python_file_runs_with_its_gains_beside_a_bundled_one(tmp_path):
    out = tmp_path / "r.json"
    done = run_cli("run", "paper_2dof", "--duration", 0.3, "--controller", f"{PD},adsmc", "--gain", f"{PD}.omega=30",
                   "--json", out, "--out", tmp_path / "figures")
    assert done.returncode == 0, done.stderr
    assert "PDGravity" in done.stdout and "adsmc " in done.stdout
    runs = {run["controller"]: run for run in json.loads(out.read_text())["runs"]}
    assert runs["PDGravity"]["spec"] == PD and runs["PDGravity"]["gains"]["omega"] == [30.0, 30.0]
    assert runs["adsmc"]["spec"] == "adsmc"
    assert max(runs["PDGravity"]["rmse"]) < 0.05  # it tracks: a real controller ran
    assert (tmp_path / "figures" / "paper_2dof_PDGravity.png").stat().st_size > 0
    assert (tmp_path / "figures" / "paper_2dof_comparison.png").stat().st_size > 0


@pytest.mark.parametrize("option, message", [
    (f"{PD}.omega=-1", f"omega must be a number > 0 [rad/s] or 2 of them (one per joint), got -1.0 (--gain {PD}.omega=-1)"),
    (f"{PD}.kp=1", f"{PD} has no gain 'kp' (gains: omega, zeta, torque_limit) (--gain {PD}.kp=1)"),
    ("smc.c=4", "--gain smc.c=4: the command runs no controller 'smc' (it runs "),
])
def test_a_gain_of_a_users_controller_is_checked_as_a_bundled_ones(option, message):
    done = run_cli("run", "paper_2dof", "--duration", 0.1, "--controller", PD, "--gain", option)
    assert done.returncode == 2 and done.stderr.startswith(f"adsmc: error: {message}"), done.stderr


def test_no_output_overwrites_the_controllers_file(tmp_path):
    copy = tmp_path / "pd.py"
    shutil.copy(EXAMPLES / "pd_gravity.py", copy)
    done = run_cli("run", "paper_2dof", "--duration", 0.1, "--controller", f"{copy}:PDGravity", "--json", copy)
    assert done.returncode == 2 and done.stderr == (f"adsmc: error: --json {copy} would overwrite --controller's file {copy}; "
                                                    "choose another output path\n")
    assert copy.read_text() == (EXAMPLES / "pd_gravity.py").read_text()


def test_two_controllers_of_one_class_name_are_refused_before_any_run(tmp_path):
    copy = tmp_path / "pd_gravity.py"
    shutil.copy(EXAMPLES / "pd_gravity.py", copy)
    done = run_cli("run", "paper_2dof", "--duration", 0.1, "--controller", f"{PD},{copy}:PDGravity")
    assert done.returncode == 2
    assert done.stderr == (f"adsmc: error: --controller: '{PD}' and '{copy}:PDGravity' would both be called 'PDGravity' "
                           "in the tables and file names; run them apart\n")


def test_run_follows_a_trajectory_file_for_its_length(tmp_path, fixture_robot):
    path = csv_trajectory(tmp_path / "q.csv", fixture_robot)
    out = tmp_path / "r.json"
    done = run_cli("run", "paper_2dof", "--controller", "ctc", "--trajectory", path, "--json", out)
    assert done.returncode == 0, done.stderr
    written = json.loads(out.read_text())
    assert written["duration"] == pytest.approx(0.4) and written["trajectory"] == str(path.resolve())
    assert max(written["runs"][0]["rmse"]) < 1e-3
    shorter = run_cli("run", "paper_2dof", "--controller", "ctc", "--trajectory", path, "--duration", 0.2, "--json", out)
    assert shorter.returncode == 0 and json.loads(out.read_text())["duration"] == pytest.approx(0.2)


def test_a_waypoints_file_is_timed_under_the_robots_limits(tmp_path):
    path = tmp_path / "w.toml"
    path.write_text("waypoints = [[0.0, 0.0], [0.3, -0.2], [0.1, 0.1]]\nmax_velocity = 1.0\nmax_acceleration = 4.0\n"
                    "max_jerk = 40.0\n")
    robot = adsmc.load_robot("paper_2dof")
    reference = adsmc.read_trajectory(path, robot)
    assert isinstance(reference, adsmc.Waypoints) and reference.max_velocity.tolist() == [1.0, 1.0]
    t = np.linspace(0.0, reference.duration, 2001)
    _, v, _ = reference.sample(t)
    assert np.abs(v).max() <= 1.0 + 1e-9
    assert np.allclose(reference.sample(np.array([reference.duration]))[0][0], [0.1, 0.1])
    done = run_cli("run", "paper_2dof", "--trajectory", path, "--controller", "ctc", "--json", tmp_path / "r.json")
    assert done.returncode == 0, done.stderr
    ran = json.loads((tmp_path / "r.json").read_text())["duration"]  # the waypoints' length, to a whole period
    assert reference.duration <= ran < reference.duration + 1e-3 and ran == pytest.approx(round(ran / 1e-3) * 1e-3)


@pytest.mark.parametrize("text, message", [
    ("waypoints = [[0.0, 0.0], [0.3, 0.2]]\nspeed = 1\n", "unknown key 'speed' (expected: waypoints, max_velocity, "),
    ("max_velocity = 1\n", "missing key 'waypoints' (one configuration per row)"),
    ("waypoints = [[0.0, 0.0], [0.3, 0.2]]\nmax_velocity = -1\nmax_acceleration = 1\nmax_jerk = 1\n", "max_velocity must be"),
    ("waypoints = [[0.0, 0.0], [0.3, 0.2]]\nmax_velocity = 1e999\n", "line 2: 1e999 is beyond the largest number a double holds"),
])
def test_a_bad_waypoints_file_is_refused_naming_the_file(tmp_path, text, message):
    path = tmp_path / "w.toml"
    path.write_text(text)
    with pytest.raises(adsmc.TrajectoryError) as caught:
        adsmc.read_trajectory(path, adsmc.load_robot("paper_2dof"))
    assert str(caught.value).startswith(f"trajectory file {path}: ") and message in str(caught.value), str(caught.value)


def test_a_trajectory_file_of_another_kind_is_refused(tmp_path):
    with pytest.raises(adsmc.TrajectoryError) as caught:
        adsmc.read_trajectory(tmp_path / "q.json", adsmc.load_robot("paper_2dof"))
    assert str(caught.value) == f"trajectory file {tmp_path / 'q.json'}: expected a name ending in .csv, .npz, .toml, got '.json'"


def robot_file(tmp_path, scenario: str) -> Path:
    path = tmp_path / "arm.toml"
    urdf = adsmc.robots.bundled_dir("urdf") / "paper_2dof.urdf"
    path.write_text(f'name = "arm"\ndescription = "d"\n[model]\nurdf = "{urdf}"\n[scenario]\n{scenario}')
    return path


def test_a_robot_files_trajectory_is_its_scenarios_reference_relative_to_the_file(tmp_path, fixture_robot):
    (tmp_path / "paths").mkdir()
    csv_trajectory(tmp_path / "paths" / "q.csv", fixture_robot, duration=0.3)
    scenario = adsmc.robot_scenario(adsmc.load_robot(robot_file(tmp_path, 'trajectory = "paths/q.csv"\n')))
    assert isinstance(scenario.reference, adsmc.Trajectory) and scenario.duration == pytest.approx(0.3)
    timed = adsmc.robot_scenario(adsmc.load_robot(robot_file(tmp_path, 'trajectory = "paths/q.csv"\nduration = 0.5\n')))
    assert timed.duration == 0.5  # the file's duration wins: the reference holds its last sample
    with pytest.raises(adsmc.TrajectoryError, match="trajectory file not found: "):
        adsmc.robot_scenario(adsmc.load_robot(robot_file(tmp_path, 'trajectory = "paths/none.csv"\n')))


def test_a_sweep_follows_a_trajectory_and_a_users_controller_and_a_changed_file_stops_its_resume(tmp_path, fixture_robot):
    path = csv_trajectory(tmp_path / "q.csv", fixture_robot, duration=0.2)
    controller = tmp_path / "pd.py"
    shutil.copy(EXAMPLES / "pd_gravity.py", controller)
    study_file = tmp_path / "study.toml"
    study_file.write_text('robot = "arm.toml"\ntrajectory = "q.csv"\ncontrollers = ["adsmc"]\n[parameters]\nmass = 0.1\n')
    robot_file(tmp_path, "")
    study = Study.from_file(study_file)
    assert study.trajectory == str(path.resolve()) and study.duration is None  # the file gave none: the trajectory's
    study = dataclasses.replace(study, controllers=(f"{controller}:PDGravity", "adsmc"))
    assert base_scenario(study).duration == pytest.approx(0.2)
    out = tmp_path / "s.csv"
    table = sweep(study, 2, out=out, workers=1, progress=False, plot=False)
    assert not table.failures() and {row["controller"] for row in table.rows} == {f"{controller}:PDGravity", "adsmc"}
    recorded = json.loads((tmp_path / "s.csv.json").read_text())
    assert recorded["study"]["duration"] == pytest.approx(0.2)
    assert set(recorded["sources"]) >= {"the trajectory", f"the controller {controller}:PDGravity"}
    path.write_text(path.read_text().replace("0.1", "0.1000001", 1))
    with pytest.raises(adsmc.StudyError, match="the trajectory"):
        sweep(study, 3, out=out, workers=1, progress=False, plot=False)


def test_a_sweep_records_the_robot_files_trajectory_and_a_modules_controller(tmp_path, fixture_robot, monkeypatch):
    (tmp_path / "pkg_doors").mkdir()
    (tmp_path / "pkg_doors" / "__init__.py").write_text("")
    shutil.copy(EXAMPLES / "pd_gravity.py", tmp_path / "pkg_doors" / "pd.py")
    monkeypatch.syspath_prepend(str(tmp_path))
    csv_trajectory(tmp_path / "q.csv", fixture_robot, duration=0.1)
    path = robot_file(tmp_path, 'trajectory = "q.csv"\n')
    study = Study(str(path), {"mass": 0.1}, controllers=("pkg_doors.pd:PDGravity",), duration=None)
    sweep(study, 1, out=tmp_path / "s.csv", workers=1, progress=False, plot=False)
    sources = json.loads((tmp_path / "s.csv.json").read_text())["sources"]
    assert {"the trajectory", "the controller pkg_doors.pd:PDGravity"} <= set(sources)
    (tmp_path / "q.csv").write_text((tmp_path / "q.csv").read_text() + "\n")
    with pytest.raises(adsmc.StudyError, match="the trajectory"):
        sweep(study, 2, out=tmp_path / "s.csv", workers=1, progress=False, plot=False)


@pytest.mark.parametrize("robot, message", [
    ("PaperTwoDof", "study trajectory: PaperTwoDof's study is the paper's, whose reference is q_d = (sin t, sin t)"),
    ("paper_2dof", "study trajectory: paper_2dof's study is the paper's"),
])
def test_the_papers_studies_keep_the_papers_reference(tmp_path, robot, message):
    with pytest.raises(adsmc.StudyError) as caught:
        Study(robot, trajectory=str(tmp_path / "q.csv"))
    assert str(caught.value).startswith(message)


def damped_robot(tmp_path) -> Path:
    text = (adsmc.robots.bundled_dir("urdf") / "paper_2dof.urdf").read_text()
    urdf = tmp_path / "damped.urdf"
    urdf.write_text(text.replace('<dynamics damping="0.0" friction="0.0"/>', '<dynamics damping="0.5" friction="0.1"/>'))
    return urdf


def test_the_files_friction_is_switched_off_by_the_command_line_a_robot_file_and_a_study(tmp_path):
    urdf = damped_robot(tmp_path)
    on = run_cli("run", urdf, "--duration", 0.1, "--controller", "ctc", "--json", tmp_path / "on.json")
    off = run_cli("run", urdf, "--duration", 0.1, "--controller", "ctc", "--json", tmp_path / "off.json",
                  "--no-file-friction")
    assert on.returncode == off.returncode == 0, on.stderr + off.stderr
    assert json.loads((tmp_path / "on.json").read_text())["file_terms"] == {"damping": [0.5, 0.5], "friction": [0.1, 0.1]}
    assert json.loads((tmp_path / "off.json").read_text())["file_terms"] == {}
    path = tmp_path / "arm.toml"
    path.write_text(f'name = "arm"\ndescription = "d"\n[model]\nurdf = "{urdf}"\n[scenario]\nfile_friction = false\n')
    assert adsmc.robot_scenario(adsmc.load_robot(path)).file_terms == {}
    assert base_scenario(Study(str(urdf), {"mass": 0.1}, duration=0.1, file_friction=False)).file_terms == {}
    assert base_scenario(Study(str(urdf), {"mass": 0.1}, duration=0.1)).file_terms["damping"] == [0.5, 0.5]
    path.write_text(path.read_text().replace("false", '"no"'))
    with pytest.raises(adsmc.RobotFileError, match="key 'scenario.file_friction' must be True or False, got 'no'"):
        adsmc.load_robot(path)


BROKEN = '''
import sys
import numpy as np
import adsmc


class Raises(adsmc.ComputedTorque):
    def law(self, t, q, v, q_d, v_d, a_d):
        if t > 0.05:
            raise ZeroDivisionError("a schedule ran out")
        return super().law(t, q, v, q_d, v_d, a_d)


class Exits(adsmc.ComputedTorque):
    def law(self, t, q, v, q_d, v_d, a_d):
        sys.exit(3)


class BadInit(adsmc.ComputedTorque):
    def __init__(self, dynamics, **gains):
        raise RuntimeError("no calibration file")


class NoLaw(adsmc.Controller):
    pass
'''


@pytest.mark.parametrize("spec, message", [
    ("Raises,ctc", "Raises's run failed: Raises.law raised ZeroDivisionError at t = 0.051 s: 'a schedule ran out' (the "
                   "results of ctc are above)"),
    ("Exits,ctc", "Exits's run failed: Exits.law raised SystemExit at t = 0 s: '3' (the results of ctc are above)"),
])
def test_a_users_law_that_fails_mid_run_fails_its_own_run_and_hides_no_other(tmp_path, spec, message):
    (tmp_path / "broken.py").write_text(BROKEN)
    named = ",".join(f"broken.py:{name}" if name != "ctc" else name for name in spec.split(","))
    done = run_cli("run", "paper_2dof", "--duration", 0.1, "--controller", named, cwd=tmp_path)
    assert done.returncode == 2 and done.stderr == f"adsmc: error: {message}\n", done.stderr
    assert "\nctc " in done.stdout  # the other run's table


@pytest.mark.parametrize("source, name, message", [
    (BROKEN, "BadInit", "building broken.py:BadInit raised RuntimeError: 'no calibration file'"),
    (BROKEN, "NoLaw", "argument --controller: controller 'broken.py:NoLaw' implements no law(t, q, v, q_d, v_d, a_d) -> tau"),
    ("import sys\nsys.exit(0)\n", "X", "argument --controller: controller 'broken.py:X': running 'broken.py' raised "
                                       "SystemExit: '0'"),
])
def test_a_users_class_that_cannot_be_built_is_one_line(tmp_path, source, name, message):
    (tmp_path / "broken.py").write_text(source)
    done = run_cli("run", "paper_2dof", "--duration", 0.1, "--controller", f"broken.py:{name}", cwd=tmp_path)
    assert done.returncode == 2 and done.stderr.startswith(f"adsmc: error: {message}"), done.stderr
    assert done.stderr.count("\n") == 1


def test_a_gain_names_a_file_by_any_path_to_it(tmp_path):
    shutil.copy(EXAMPLES / "pd_gravity.py", tmp_path / "pd.py")
    out = tmp_path / "r.json"
    done = run_cli("run", "paper_2dof", "--duration", 0.1, "--controller", "pd.py:PDGravity", "--gain",
                   f"{tmp_path / 'pd.py'}:PDGravity.omega=25", "--json", out, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert json.loads(out.read_text())["runs"][0]["gains"]["omega"] == [25.0, 25.0]


class Integrating(adsmc.ComputedTorque):
    """A stateful law (an integral) with no continuous form of its own."""

    def __init__(self, dynamics, **gains):
        super().__init__(dynamics, **gains)
        self.integral = np.zeros(dynamics.nv)

    def law(self, t, q, v, q_d, v_d, a_d):
        self.integral += 1e-3 * self.dynamics.difference_unchecked(q, q_d)
        return super().law(t, q, v, q_d, v_d, a_d) + self.integral

    def reset(self):
        self.integral[:] = 0.0


def test_a_stateful_controller_without_a_continuous_form_is_refused_in_continuous_mode(fixture_robot):
    with pytest.raises(adsmc.InputError) as caught:
        adsmc.simulate(fixture_robot, Integrating(fixture_robot), adsmc.Sinusoid([0, 0], 0.1, 0.5), 0.1, mode="continuous")
    assert str(caught.value).startswith("Integrating keeps state (it has a reset) but no continuous form (continuous_law)")
    adsmc.simulate(fixture_robot, Integrating(fixture_robot), adsmc.Sinusoid([0, 0], 0.1, 0.5), 0.1)  # sampled: runs
