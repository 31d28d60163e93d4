"""The inventory of bad inputs: every public entry point refuses what it cannot use with
an exception of the project's base class (adsmc.AdsmcError) that also subclasses the
matching builtin, and a message that says what was expected and what was given; the
command line prints one line and exits 2, never a traceback.

Sections: robots (URDFs, robot files, names), controllers (gains, measurements, time),
references, simulate, the viewer, and the command line. Study definitions: test_sweep.py.
"""

import os
import shutil
import warnings

import numpy as np
import pytest

import adsmc
from adsmc.robots import read_robot_file

from conftest import TREE_URDF, run_cli, run_script
from test_adsmc import random_reference

INERTIAL = '<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>'
LIMIT = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
VALID = 'name = "r"\ndescription = "a robot"\n[model]\nurdf = "r.urdf"\n'
def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def one_link_urdf(tmp_path, name, inertial=INERTIAL, visual="", axis="0 0 1"):
    """A URDF of one revolute joint (j1) moving link b with ``inertial`` and ``visual``."""
    return write(tmp_path, name, f'<robot name="r"><link name="a"/><link name="b">{inertial}{visual}</link>'
                 f'<joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="{axis}"/>{LIMIT}</joint></robot>')


def write_robot_file(tmp_path, text):
    return write(tmp_path, "r.toml", text)


@pytest.fixture
def paper():
    return adsmc.PaperTwoDof()


# -- robots ------------------------------------------------------------------------------


def bad_urdf_cases(tmp_path):
    robot = '<robot name="r"><link name="a"/>{}</robot>'
    joint = '<joint name="{n}" type="{t}"><parent link="{p}"/><child link="{c}"/><axis xyz="0 0 1"/>' + LIMIT + "</joint>"

    def unsupported(name, kind):  # a robot whose one joint is of a type adsmc refuses
        links = f'<link name="b">{INERTIAL}</link>' + joint.format(n=name, t=kind, p="a", c="b")
        path = write(tmp_path, f"{kind}.urdf", robot.format(links))
        return (path, adsmc.ModelError, f"{{path}}: joint '{name}' is of type '{kind}'; adsmc needs a fixed-base robot "
                "(joints of type revolute, continuous, prismatic or fixed)")

    return {
        "missing": (tmp_path / "missing.urdf", adsmc.RobotNotFoundError, "URDF file not found: {path}"),
        "empty": (write(tmp_path, "empty.urdf", "  \n"), adsmc.ModelError,
                  "{path}: empty file (expected a URDF <robot> document)"),
        "garbled": (write(tmp_path, "garbled.urdf", '<robot name="x"><link name="a"></robot>'), adsmc.ModelError,
                    "{path}: malformed XML: mismatched tag: line 1, column 33"),
        "not a robot": (write(tmp_path, "model.urdf", "<model/>"), adsmc.ModelError,
                        "{path}: root element is <model>, expected <robot>"),
        "floating": unsupported("free", "floating"),
        "planar": unsupported("slab", "planar"),
        "no movable joint": (
            write(tmp_path, "fixed.urdf", robot.format('<link name="b"/><joint name="weld" type="fixed">'
                  '<parent link="a"/><child link="b"/></joint>')),
            adsmc.ModelError,
            "{path}: no movable joint (expected at least one of type revolute, continuous, prismatic; found: fixed)",
        ),
        "no joints": (write(tmp_path, "lonely.urdf", robot.format("")), adsmc.ModelError,
                      "{path}: no movable joint (expected at least one of type revolute, continuous, "
                      "prismatic; found: no joints)"),
        "massless link": (
            write(tmp_path, "massless.urdf", robot.format(f'<link name="b">{INERTIAL}</link><link name="c"/>'
                  + joint.format(n="j1", t="revolute", p="a", c="b") + joint.format(n="j2", t="revolute", p="b", c="c"))),
            adsmc.ModelError,
            "{path}: the mass matrix is singular at the neutral configuration: joint(s) j2 move no mass "
            "or inertia (give every link a positive mass and inertia, or lock them: locked_joints=['j2'])",
        ),
        "non-numeric inertia": (
            write(tmp_path, "text.urdf", robot.format('<link name="b">' + INERTIAL.replace('ixx="0.1"', 'ixx="abc"')
                  + "</link>" + joint.format(n="j1", t="revolute", p="a", c="b"))),
            adsmc.ModelError,
            "{path}: link 'b': <inertia ixx='abc'> must be 1 finite number as urdfdom reads them ([+-]digits[.digits][e[+-]digits])",
        ),
        "bad axis": (
            write(tmp_path, "axis.urdf", robot.format(f'<link name="b">{INERTIAL}</link>'
                  + joint.format(n="j1", t="revolute", p="a", c="b").replace('xyz="0 0 1"', 'xyz="0 1"'))),
            adsmc.ModelError,
            "{path}: joint 'j1': <axis xyz='0 1'> must be 3 finite numbers as urdfdom reads them ([+-]digits[.digits][e[+-]digits], "
            "separated by spaces)",
        ),
    }


@pytest.mark.parametrize(
    "case",
    ["missing", "empty", "garbled", "not a robot", "floating", "planar", "no movable joint", "no joints",
     "massless link", "non-numeric inertia", "bad axis"],
)
def test_bad_urdf_is_refused_naming_the_file_and_the_fault(tmp_path, case):
    path, error, message = bad_urdf_cases(tmp_path)[case]
    with pytest.raises(error) as caught:
        adsmc.load_robot(path)
    assert str(caught.value) == message.format(path=path.resolve())
    assert isinstance(caught.value, adsmc.AdsmcError)
    assert isinstance(caught.value, FileNotFoundError if error is adsmc.RobotNotFoundError else ValueError)


def test_unknown_robot_name_is_refused():
    with pytest.raises(adsmc.UnknownRobotError) as caught:
        adsmc.load_robot("ur55")
    assert str(caught.value) == (
        "unknown robot 'ur55': expected a bundled name (mjcf_arm, panda, paper_2dof, ur5), a path to a .urdf, "
        "an MJCF (.xml, .mjcf) or a robot file (.toml)"
    )
    assert isinstance(caught.value, LookupError)


def test_existing_file_of_another_kind_is_refused(tmp_path):
    path = write(tmp_path, "robot.sdf", "<sdf/>")
    with pytest.raises(adsmc.UnknownRobotError) as caught:
        adsmc.load_robot(path)
    assert str(caught.value) == f"cannot load {path.resolve()}: expected a .urdf, an MJCF (.xml, .mjcf) or a robot file (.toml)"


def test_home_of_the_wrong_length_is_refused(tmp_path):
    shutil.copy(TREE_URDF, tmp_path / "tree.urdf")
    path = write(tmp_path, "tree.toml", 'name = "t"\ndescription = "d"\n[model]\nurdf = "tree.urdf"\n'
                 "[defaults]\nhome = [0.0]\n")
    with pytest.raises(adsmc.RobotFileError) as caught:
        adsmc.load_robot(path)
    assert str(caught.value) == f"{path.resolve()}: key 'defaults.home' must have 6 numbers (nq of tree.urdf), got 1"


def test_example_robot_data_file_that_does_not_exist(tmp_path):
    path = write(tmp_path, "ghost.toml", 'name = "g"\ndescription = "d"\n[model]\nexample_robot_data = "nope/robot.urdf"\n')
    with pytest.raises(adsmc.RobotNotFoundError) as caught:
        adsmc.load_robot(path)
    assert str(caught.value) == f"{path.resolve()}: example-robot-data has no file 'nope/robot.urdf'"


def test_a_link_without_inertia_about_its_axis_is_refused(tmp_path):
    """A point mass on the joint axis: positive mass, zero inertia, a singular M."""
    point = '<inertial><mass value="1"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>'
    path = one_link_urdf(tmp_path, "point.urdf", inertial=point)
    with pytest.raises(adsmc.ModelError) as caught:
        adsmc.load_robot(path)
    assert str(caught.value) == (f"{path.resolve()}: the mass matrix is singular at the neutral configuration: joint(s) j1 "
                                 "move no mass or inertia (give every link a positive mass and inertia)")


@pytest.mark.parametrize(
    "text, message",
    [
        ("colour = 3\n" + VALID, "unknown key 'colour' (expected one of: name, description, model, defaults, scenario, limits, mujoco, gains, eq28)"),
        (VALID + "[gains]\nc = 4\n", "key 'gains' must hold one table per controller, [gains.<controller>], got {'c': 4}"),
        (VALID + "[gains.smc]\nc = \"4\"\n", "key 'gains.smc.c' must be a finite number or a list of them (one per joint), got '4'"),
        (VALID + "[gains.smc]\nc = [4, nan]\n", "key 'gains.smc.c' must be a finite number or a list of them (one per joint), got [4, nan]"),
        (VALID + "[gains.adsmc]\ndelta = true\n", "key 'gains.adsmc.delta' must be a finite number or a list of them (one per joint), got True"),
        (VALID.replace("urdf =", "urfd ="),
         "unknown key 'model.urfd' (expected one of: urdf, mjcf, example_robot_data, package_dirs, locked_joints)"),
        (VALID + "[defaults]\nhoem = [0.0]\n", "unknown key 'defaults.hoem' (expected one of: home)"),
        (VALID.replace('name = "r"', "name = 5"), "key 'name' must be a string, got 5"),
        (VALID + "[defaults]\nhome = [0.0, \"up\"]\n", "key 'defaults.home' must be a list of finite numbers, got [0.0, 'up']"),
        (VALID + "[defaults]\nhome = [nan]\n", "key 'defaults.home' must be a list of finite numbers, got [nan]"),
        (VALID + "[defaults]\nhome = [true]\n", "key 'defaults.home' must be a list of finite numbers, got [True]"),
        (VALID.replace('urdf = "r.urdf"', "urdf = [1]"), "key 'model.urdf' must be a string, got [1]"),
        ("defaults = 1\n" + VALID, "key 'defaults' must be a table, got 1"),
        (VALID.replace('description = "a robot"\n', ""), "missing required key 'description'"),
        ('name = "r"\ndescription = "d"\n', "missing required key 'model'"),
        (VALID + "[eq28]\na_hat = [1, 2]\n", "key 'eq28.a_hat' must be a list of 8 finite numbers, got [1, 2]"),
        (VALID + "[eq28]\n", "missing required key 'eq28.a_hat'"),
        (VALID + "[eq28]\ntable1 = [1]\n", "unknown key 'eq28.table1' (expected one of: a_hat)"),
        (VALID + "[scenario]\nduration = -1\n", "key 'scenario.duration' must be a number > 0 [s], got -1"),
        (VALID + "[scenario]\nviscous = [1, true]\n",
         "key 'scenario.viscous' must be a number >= 0 [N m s/rad] or a list of them (one per joint), got [1, True]"),
        (VALID + "[scenario]\ntorque_limit = \"max\"\n", "key 'scenario.torque_limit' must be \"urdf\" or a list of numbers > 0 [N m], got 'max'"),
        (VALID + 'example_robot_data = "x.urdf"\n',
         "table 'model' must have exactly one of 'urdf', 'mjcf', 'example_robot_data', got ['urdf', 'example_robot_data']"),
        ('name = "r"\ndescription = "d"\n[model]\n', "table 'model' must have exactly one of 'urdf', 'mjcf', 'example_robot_data', got neither"),
    ],
)
def test_schema_errors_name_the_key(tmp_path, text, message):
    path = write_robot_file(tmp_path, text)
    with pytest.raises(adsmc.RobotFileError) as caught:
        read_robot_file(path)
    assert str(caught.value) == f"{path}: {message}"
    assert isinstance(caught.value, ValueError)


def test_invalid_toml_is_refused(tmp_path):
    path = write_robot_file(tmp_path, 'name = "r\n')
    with pytest.raises(adsmc.RobotFileError) as caught:
        read_robot_file(path)
    assert str(caught.value).startswith(f"{path}: not valid TOML: ")


def test_missing_robot_file(tmp_path):
    with pytest.raises(adsmc.RobotNotFoundError) as caught:
        adsmc.load_robot(tmp_path / "none.toml")
    assert str(caught.value) == f"robot file not found: {tmp_path / 'none.toml'}"
    assert isinstance(caught.value, FileNotFoundError)


# -- controllers -------------------------------------------------------------------------


def test_time_must_not_go_back(paper, rng):
    controller = adsmc.ADSMC(paper)
    state = random_reference(paper, rng, 0.1)
    controller.compute(1.0, *state)
    with pytest.raises(adsmc.AdsmcError) as caught:
        controller.compute(0.5, *state)
    assert str(caught.value) == "t must not decrease between calls: got t = 0.5, previous call at t = 1.0"


@pytest.mark.parametrize(
    "kwargs, fragments",
    [
        ({"delta": -1}, ["delta must be a number > 0 [1/s] or 2 of them (one per joint)", "got -1"]),
        ({"delta": 0}, ["delta must be a number > 0", "got 0"]),
        ({"delta": True}, ["delta must be a number > 0", "got True"]),
        ({"delta": "15"}, ["delta must be a number > 0", "got '15'"]),
        ({"c": [40, np.nan]}, ["c must be a number > 0", "got [40, nan]"]),
        ({"K": [0.5, 0.5, 0.5]}, ["K must be a number > 0 [rad/s^2] or 2 of them (one per joint)", "got [0.5, 0.5, 0.5]"]),
        ({"h": [1, -2]}, ["h must be a number > 0", "got [1, -2]"]),
        ({"boundary": -0.01}, ["boundary must be a number > 0", "got -0.01"]),
        ({"epsilon": [1, 2]}, ["epsilon must be a number > 0 [1/(rad^2 s)], got [1, 2]"]),
        ({"epsilon": float("nan")}, ["epsilon must be a number > 0", "got nan"]),
        ({"epsilon": True}, ["epsilon must be a number > 0", "got True"]),
        ({"gamma0": -0.1}, ["gamma0 must be a number >= 0 [1/s], got -0.1"]),
        ({"beta0": [0.1, np.inf]}, ["beta0 must be a finite number [rad] or 2 of them", "got [0.1, inf]"]),
        ({"switching": "tanh"}, ["switching must be one of 'sat', 'sign', got 'tanh'"]),
        ({"gamma_max": 0.001}, ["gamma_max must be >= gamma0 = 0.01, got 0.001"]),
        ({"torque_limit": [1.0, 0.0]}, ["torque_limit must be a number > 0 [N m] or 2 of them", "got [1.0, 0.0]"]),
        ({"torque_limit": True}, ["torque_limit must be a number > 0", "got True"]),
        ({"torque_limit": "max"}, ["torque_limit must be None, 'urdf' or 2 numbers > 0 [N m], got 'max'"]),
        ({"leakage": -1.0}, ["leakage must be a number >= 0", "got -1.0"]),
        ({"gamma_max": [1.0, 2.0]}, ["gamma_max must be a number > 0", "got [1.0, 2.0]"]),
    ],
)
def test_bad_gains_are_refused_naming_the_gain(paper, kwargs, fragments):
    with pytest.raises(adsmc.GainError) as caught:
        adsmc.ADSMC(paper, **kwargs)
    assert all(fragment in str(caught.value) for fragment in fragments), str(caught.value)
    assert str(caught.value).startswith(next(iter(kwargs)))
    assert isinstance(caught.value, ValueError)


@pytest.mark.parametrize(
    "index, bad, message",
    [
        (1, [0.0, np.nan], "q must be finite, got [0.0, nan] (non-finite at index [1])"),
        (2, [0.0], "v must have shape (2,), got shape (1,)"),
        (3, [np.inf, 0.0], "q_d must be finite, got [inf, 0.0] (non-finite at index [0])"),
        (5, [0.0, 0.0, 0.0], "a_d must have shape (2,), got shape (3,)"),
        (0, np.nan, "t must be a finite number [s], got nan"),
        (0, True, "t must be a finite number [s], got True"),
    ],
)
def test_bad_measurements_are_refused_never_a_nan_torque(paper, index, bad, message):
    arguments = [0.0, np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2)]
    arguments[index] = bad
    with pytest.raises(adsmc.InputError) as caught:
        adsmc.ADSMC(paper).compute(*arguments)
    assert str(caught.value) == message


@pytest.mark.parametrize(
    "make, fragments",
    [
        (lambda r: adsmc.ClassicSMC(r, kappa=0), ["kappa must be a number > 0", "got 0"]),
        (lambda r: adsmc.ClassicSMC(r, f_half=-0.1), ["f_half must be a number >= 0", "got -0.1"]),
        (lambda r: adsmc.ClassicSMC(r, c=[4, 4, 4]), ["c must be a number > 0 [1/s] or 2 of them (one per joint)", "got [4, 4, 4]"]),
        (lambda r: adsmc.ClassicSMC(r, phi=float("nan")), ["phi must be a number > 0", "got nan"]),
        (lambda r: adsmc.ComputedTorque(r, kp=-1), ["kp must be a number > 0", "got -1"]),
        (lambda r: adsmc.ComputedTorque(r, kd=[1, np.inf]), ["kd must be a number > 0", "got [1, inf]"]),
    ],
)
def test_bad_baseline_gains_are_refused(fixture_robot, make, fragments):
    with pytest.raises(adsmc.GainError) as caught:
        make(fixture_robot)
    assert all(fragment in str(caught.value) for fragment in fragments), str(caught.value)


def test_a_controller_of_something_that_is_not_a_model_is_refused():
    with pytest.raises(adsmc.InputError) as caught:
        adsmc.ADSMC("ur5")
    assert str(caught.value) == "dynamics must be an adsmc Dynamics object, got str"


# -- references --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: adsmc.Sinusoid([0, 0], [1, 2, 3], 1.0),
         "amplitude must be a finite number [rad] or 2 of them (one per joint), got [1, 2, 3]"),
        (lambda: adsmc.Sinusoid([0, np.nan], 1.0, 1.0), "center must be finite, got [0.0, nan] (non-finite at index [1])"),
        (lambda: adsmc.Sinusoid([0, 0], 1.0, -1.0), "frequency must be a number >= 0 [Hz] or 2 of them (one per joint), got -1.0"),
        (lambda: adsmc.Quintic([0, 0], [1, 1], 0.0), "duration must be a number > 0 [s], got 0.0"),
        (lambda: adsmc.Spline([0.0, 0.0], [[0, 0], [1, 1]]), "Spline times must be strictly increasing, got [0.0, 0.0]"),
        (lambda: adsmc.MultiSine([0, 0], []), "MultiSine needs at least one (amplitude, frequency, phase) component"),
    ],
)
def test_bad_references_are_refused(make, message):
    with pytest.raises(adsmc.InputError) as caught:
        make()
    assert str(caught.value) == message


def test_a_reference_beyond_the_joint_limits_is_refused_before_the_run(ur5):
    reference = adsmc.Sinusoid(ur5.home, [7.0, 0, 0, 0, 0, 0], 0.5, robot=ur5)
    with pytest.raises(adsmc.TrajectoryError) as caught:
        adsmc.simulate(ur5, adsmc.ADSMC(ur5), reference, 1.0)
    assert str(caught.value).startswith("the reference leaves the limits [-6.28319, 6.28319] of joint 'shoulder_pan_joint' at t = ")
    assert isinstance(caught.value, ValueError)


# -- simulate ----------------------------------------------------------------------------


def wrong_shape(t, q, v):
    return np.zeros(3)


def raises(t, q, v):
    raise ZeroDivisionError("division by zero")


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"duration": 0.0}, "duration must be a number > 0 [s], got 0.0"),
        ({"duration": -1}, "duration must be a number > 0 [s], got -1"),
        ({"duration": True}, "duration must be a number > 0 [s], got True"),
        ({"dt": 0.0}, "dt must be a number > 0 [s], got 0.0"),
        ({"dt": 2.0}, "dt must be <= duration = 1 s, got 2"),
        ({"q0": [0.0]}, "q0 must have shape (2,), got shape (1,)"),
        ({"v0": [0.0, np.nan]}, "v0 must be finite, got [0.0, nan] (non-finite at index [1])"),
        ({"mode": "euler"}, "mode must be one of 'sampled', 'continuous', got 'euler'"),
        ({"record_every": 0}, "record_every must be an integer >= 1, got 0"),
        ({"disturbance": adsmc.Disturbance(d2=wrong_shape)}, "disturbance d2(t = 0 s) must have shape (2,), got shape (3,)"),
        ({"disturbance": adsmc.Disturbance(d1=raises)}, "disturbance d1 raised ZeroDivisionError at t = 0 s: division by zero"),
        ({"mode": "continuous", "sensor": adsmc.Sensor(delay=1)}, "sensor noise, quantization and delay need mode='sampled'"),
        ({"friction": "viscous"}, "friction must be None, 'urdf' or an adsmc Friction, got 'viscous'"),
        # values that once meant nothing and ran anyway
        ({"dt": 0.6}, "duration must be a whole number of control periods dt = 0.6 s, got 1 s (1.66667 periods)"),
        ({"sensor": adsmc.Sensor(delay=1000)}, "sensor delay must be shorter than the run (1000 control periods), got 1000 samples"),
        ({"torque_limit": True}, "torque_limit must be a number > 0 [N m] or 2 of them (one per joint), got True"),
        ({"q0": [1 + 2j, 0.0]}, "q0 must be a vector of 2 numbers, got list [(1+2j), 0.0]"),
        ({"record_every": True}, "record_every must be an integer >= 1, got True"),
    ],
)
def test_bad_simulate_arguments_are_refused(fixture_robot, kwargs, message):
    arguments = {"duration": 1.0, **kwargs}
    with pytest.raises(adsmc.InputError) as caught:
        adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot), adsmc.Sinusoid([0, 0], 0.1, 1.0), **arguments)
    assert str(caught.value) == message


@pytest.mark.parametrize("reference, frequency", [
    (adsmc.Sinusoid([0, 0], 0.1, [1.0, 600.0]), 600),
    (adsmc.MultiSine([0, 0], [(0.1, 1.0, 0.0), (0.01, 500.0, 0.0)]), 500),
])
def test_a_reference_the_control_period_cannot_sample_is_refused(fixture_robot, reference, frequency):
    with pytest.raises(adsmc.TrajectoryError) as caught:
        adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot), reference, 1.0)
    assert str(caught.value) == ("the reference's frequency must be below the Nyquist frequency 1/(2 dt) = 500 Hz of the "
                                 f"control period, got {frequency} Hz")
    # a component that does not move (amplitude 0) is no frequency of the reference
    adsmc.simulate(fixture_robot, adsmc.ComputedTorque(fixture_robot), adsmc.Sinusoid([0, 0], [0.1, 0.0], [1.0, 900.0]), 0.01)


def test_plant_and_controller_of_different_sizes_are_refused(fixture_robot, ur5):
    with pytest.raises(adsmc.InputError) as caught:
        adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot), adsmc.Sinusoid([0, 0], 0.1, 1.0), 1.0, plant=ur5)
    assert str(caught.value) == "plant has nq = 6, nv = 6 but the robot has nq = 2, nv = 2"


# -- the viewer --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        ({"fps": 0}, adsmc.InputError, "fps must be a number in (0, 240] [frames/s], got 0"),
        ({"ghost": "yes"}, adsmc.InputError, "ghost must be True or False, got 'yes'"),
        ({"frame": "hand"}, adsmc.InputError, "robot 'paper_2dof' has no frame 'hand'"),
        ({"path": "/nonexistent-dir/x.html"}, adsmc.OutputError,
         "cannot write /nonexistent-dir/x.html: No such file or directory (/nonexistent-dir)"),
    ],
)
def test_bad_viewer_arguments_are_refused(fixture_robot, kwargs, error, message):
    import adsmc.viz

    result = adsmc.simulate(fixture_robot, adsmc.ComputedTorque(fixture_robot), adsmc.Sinusoid([0, 0], 0.1, 1.0), 0.1)
    arguments = {"path": "/tmp/adsmc-unused.html", **kwargs}
    with pytest.raises(error) as caught:
        adsmc.viz.export_html(fixture_robot, result, **arguments)
    assert str(caught.value) == message


# -- the command line --------------------------------------------------------------------


@pytest.mark.parametrize(
    "args, message",
    [
        (["robots", "ur55"], "adsmc: error: unknown robot 'ur55': expected PaperTwoDof (eq. (28) in closed form), a bundled name (mjcf_arm, panda, paper_2dof, ur5), "
         "a path to a .urdf, an MJCF (.xml, .mjcf) or a robot file (.toml)"),
        (["frobnicate"], "adsmc: error: argument command: invalid choice: 'frobnicate'"),
        (["robots", "--jsn"], "adsmc: error: unrecognized arguments: --jsn"),
        (["robots", "ur5", "--json", "/nonexistent-dir/out.json"],
         "adsmc: error: cannot write /nonexistent-dir/out.json: No such file or directory (/nonexistent-dir)"),
        ([], "adsmc: error: the following arguments are required: command"),
        (["run", "ur55"], "adsmc: error: unknown robot 'ur55': expected PaperTwoDof (eq. (28) in closed form), a bundled name (mjcf_arm, panda, paper_2dof, ur5), "
         "a path to a .urdf, an MJCF (.xml, .mjcf) or a robot file (.toml)"),
        (["run", "ur5", "--controller", "pid"], "adsmc: error: argument --controller: unknown controller 'pid': expected a "
         "short name (adsmc, smc, ctc), module:Class or file.py:Class"),
        (["run", "ur5", "--controller", "adsmc,adsmc"], "adsmc: error: argument --controller: expected distinct controllers "
         "separated by commas, got 'adsmc,adsmc'"),
        (["run", "ur5", "--controller", "no_such_module:PD"], "adsmc: error: argument --controller: controller "
         "'no_such_module:PD': cannot import 'no_such_module': ModuleNotFoundError: \"No module named 'no_such_module'\""),
        (["run", "ur5", "--controller", "nofile.py:PD"], "adsmc: error: argument --controller: controller 'nofile.py:PD': no "
         "Python file 'nofile.py'"),
        (["run", "ur5", "--controller", "adsmc:NoSuch"], "adsmc: error: argument --controller: controller 'adsmc:NoSuch': "
         "'adsmc' has no class 'NoSuch'"),
        (["run", "ur5", "--controller", "adsmc:Scenario"], "adsmc: error: argument --controller: controller "
         "'adsmc:Scenario' must be a subclass of adsmc.Controller, got <class 'adsmc.sim.scenario.Scenario'>"),
        (["run", "ur5", "--controller", "adsmc,smc", "--view"], "adsmc: error: --view plays one run: choose it with "
         "--controller NAME (default with --view: adsmc)"),
        (["run", "ur5", "--duration", "-1"], "adsmc: error: argument --duration: expected a number > 0 [s], got '-1'"),
        (["paper", "--duration", "abc"], "adsmc: error: argument --duration: expected a number > 0 [s], got 'abc'"),
        (["paper", "--duration", "nan"], "adsmc: error: argument --duration: expected a number > 0 [s], got 'nan'"),
        (["paper", "--no-figures", "--duration", "0.01", "--json", "/nonexistent-dir/p.json"],
         "adsmc: error: cannot write /nonexistent-dir/p.json: No such file or directory (/nonexistent-dir)"),
        (["run", "paper_2dof", "--html", "/nonexistent-dir/a.html"],
         "adsmc: error: cannot write /nonexistent-dir/a_adsmc.html: No such file or directory (/nonexistent-dir)"),
        (["sweep", "PaperTwoDof", "--samples", "0", "--out", "s.csv"],
         "adsmc: error: argument --samples: expected an integer >= 1, got '0'"),
        (["sweep", "PaperTwoDof", "--samples", "2", "--out", "s.csv", "--seed", "-3"],
         "adsmc: error: argument --seed: expected an integer >= 0, got '-3'"),
        (["sweep", "PaperTwoDof", "--samples", "2", "--out", "s.csv", "--controllers", "adsmc,pid"],
         "adsmc: error: argument --controllers: unknown controller 'pid': expected a short name (adsmc, smc, ctc), module:Class or "
         "file.py:Class"),
        (["sweep", "PaperTwoDof", "--samples", "2", "--out", "s.csv", "--study", "/nonexistent-dir/study.toml"],
         "adsmc: error: study file not found: /nonexistent-dir/study.toml"),
        (["sweep", "PaperTwoDof", "--samples", "2", "--out", "s.csv", "--study", "s.toml", "--duration", "1"],
         "adsmc: error: --study sets the duration, the controllers, the plant, the gains, the locked joints and the "
         "trajectory; drop --duration"),
        (["sweep", "paper_2dof", "--samples", "2", "--out", "s.csv", "--study", "s.toml", "--plant", "mujoco"],
         "adsmc: error: --study sets the duration, the controllers, the plant, the gains, the locked joints and the "
         "trajectory; drop --plant"),
        (["sweep", "PaperTwoDof", "--samples", "2", "--out", "s.csv", "--plant", "mujoco"],
         "adsmc: error: study plant 'mujoco' needs a robot with a body; PaperTwoDof is eq. (28) in closed form: use its URDF "
         "fixture paper_2dof"),
        (["run", "ur5", "--plant", "bullet"], "adsmc: error: argument --plant: invalid choice: 'bullet'"),
        (["run", "paper_2dof", "--gain", "pid.kp=1"], "adsmc: error: --gain pid.kp=1: the command runs no controller 'pid' "
         "(it runs adsmc, smc, ctc; --controller chooses them)"),
        (["run", "paper_2dof", "--gain", "adsmc.delta"], "adsmc: error: argument --gain: expected CONTROLLER.NAME=VALUE with "
         "CONTROLLER a short name (adsmc, smc, ctc), module:Class or file.py:Class, got 'adsmc.delta'"),
        (["run", "paper_2dof", "--gain", "delta=1"], "adsmc: error: argument --gain: expected CONTROLLER.NAME=VALUE with "
         "CONTROLLER a short name (adsmc, smc, ctc), module:Class or file.py:Class, got 'delta=1'"),
        (["run", "paper_2dof", "--gain", "adsmc.delta=1e999"], "adsmc: error: argument --gain: expected CONTROLLER.NAME=VALUE "
         "with VALUE a finite number, one per joint separated by commas, or urdf, got 'adsmc.delta=1e999' (1e999 is beyond "
         "the largest number a double holds (it would be read as inf))"),
        (["run", "paper_2dof", "--gain", "adsmc.delta=1e-400"], "adsmc: error: argument --gain: expected CONTROLLER.NAME=VALUE "
         "with VALUE a finite number, one per joint separated by commas, or urdf, got 'adsmc.delta=1e-400' (1e-400 is below "
         "the smallest number a double holds (it would be read as 0.0))"),
        (["run", "paper_2dof", "--gain", "adsmc.delta=1_0"], "adsmc: error: argument --gain: expected CONTROLLER.NAME=VALUE "
         "with VALUE a finite number, one per joint separated by commas, or urdf, got 'adsmc.delta=1_0'"),
        (["run", "paper_2dof", "--gain", "adsmc.K=1,1,5"],
         "adsmc: error: K must be a number > 0 [rad/s^2] or 2 of them (one per joint), got [1.0, 1.0, 5.0] "
         "(--gain adsmc.K=1,1,5)"),
        (["run", "paper_2dof", "--gain", "adsmc.delta=-0"],
         "adsmc: error: delta must be a number > 0 [1/s] or 2 of them (one per joint), got -0.0 (--gain adsmc.delta=-0)"),
        (["run", "paper_2dof", "--duration", "1e308"],
         "adsmc: error: duration / dt must be at most 9007199254740992 control periods, got 1e+308 s / 0.001 s = inf"),
        (["run", "paper_2dof", "--gain", "adsmc.foo=1"],
         "adsmc: error: adsmc has no gain 'foo' (gains: delta, epsilon, h, K, c, boundary, beta0, gamma0, gamma_max, leakage, "
         "torque_limit) (--gain adsmc.foo=1)"),
        (["paper", "--no-figures", "--gain", "smc.c=-4"],
         "adsmc: error: c must be a number > 0 [1/s] or 2 of them (one per joint), got -4.0 (--gain smc.c=-4)"),
        (["paper", "--no-figures", "--gain", "pd.kp=4"],
         "adsmc: error: --gain pd.kp=4: the command runs no controller 'pd' (it runs adsmc, smc, ctc)"),
        (["sweep", "paper_2dof", "--samples", "2", "--out", "s.csv", "--gain", "smc.kq=3"],
         "adsmc: error: smc has no gain 'kq' (gains: c, kappa, phi, f_mid, f_half, boundary, torque_limit) (--gain smc.kq=3)"),
        (["sweep", "paper_2dof", "--samples", "2", "--out", "s.csv", "--gain", "ctc.kp=3"],
         "adsmc: error: --gain ctc.kp=3: the command runs no controller 'ctc' (it runs adsmc, smc; --controllers chooses "
         "them)"),
        (["paper", "--plant", "MuJoCo"], "adsmc: error: argument --plant: invalid choice: 'MuJoCo'"),
        (["sweep", "ur55", "--samples", "2", "--out", "s.csv"], "adsmc: error: unknown robot 'ur55': expected PaperTwoDof "
         "(eq. (28) in closed form), a bundled name (mjcf_arm, panda, paper_2dof, ur5), a path to a .urdf, an MJCF (.xml, .mjcf) or a robot file (.toml)"),
        # empty strings were taken for a flag not given
        (["robots", "ur5", "--json", ""], "adsmc: error: argument --json: expected a file path, got ''"),
        (["run", ""], "adsmc: error: argument ROBOT: expected a robot, got ''"),
        (["run", "paper_2dof", "--out", ""], "adsmc: error: argument --out: expected a folder, got ''"),
        (["sweep", "PaperTwoDof", "--samples", "2", "--out", ""], "adsmc: error: argument --out: expected a file path, got ''"),
        (["sweep", "PaperTwoDof", "--samples", "2", "--out", "s.csv", "--controllers", ""],
         "adsmc: error: argument --controllers: expected distinct controllers separated by commas, got ''"),
        (["sweep", "PaperTwoDof", "--samples", "2", "--out", "s.csv", "--dask", ""],
         "adsmc: error: argument --dask: expected local or a scheduler address, got ''"),
        (["paper", "--json", ""], "adsmc: error: argument --json: expected a file path, got ''"),
        (["sweep", "PaperTwoDof", "--samples", "2", "--out", "s.csv", "--seed", "1_0"],
         "adsmc: error: argument --seed: expected an integer >= 0, got '1_0'"),
        (["sweep", "PaperTwoDof", "--samples", "\u0661", "--out", "s.csv"],
         "adsmc: error: argument --samples: expected an integer >= 1, got '\u0661'"),
        (["run", "paper_2dof", "--duration", " 1"], "adsmc: error: argument --duration: expected a number > 0 [s], got ' 1'"),
        (["run", "paper_2dof", "--duration", "0.0015"],
         "adsmc: error: duration must be a whole number of control periods dt = 0.001 s, got 0.0015 s (1.5 periods)"),
    ],
)
def test_bad_command_lines_print_one_line_and_exit_2(args, message, tmp_path):
    """Our own messages are asserted whole; argparse's up to its version-dependent tail."""
    result = run_cli(*args, cwd=tmp_path)
    assert result.returncode == 2
    assert result.stderr.startswith(message) and result.stderr.count("\n") == 1
    if not message.startswith(("adsmc: error: argument command", "adsmc: error: unrecognized", "adsmc: error: the following",
                               "adsmc: error: argument --controller", "adsmc: error: argument --plant")):
        assert result.stderr == message + "\n"
    assert "Traceback" not in result.stdout + result.stderr


@pytest.mark.slow
@pytest.mark.parametrize("args", [["robots", "ur55"], ["frobnicate"], ["paper", "--duration", "abc"],
                                  ["run", "paper_2dof", "--html", "/nonexistent-dir/a.html"]])
def test_the_console_script_prints_one_line_and_exits_2(args, tmp_path):
    """The installed command itself: one line on stderr, status 2, no traceback."""
    result = run_script(*args, cwd=tmp_path)
    assert result.returncode == 2 and result.stderr.count("\n") == 1 and result.stderr.startswith("adsmc: error: ")
    assert result.stderr == run_cli(*args, cwd=tmp_path).stderr
    assert "Traceback" not in result.stdout + result.stderr


def escaped_cases(tmp_path):
    """Inputs that once escaped as a builtin error from deep inside numpy, Boost or the
    file system, each now refused up front."""
    robot, paper = adsmc.load_robot("paper_2dof"), adsmc.PaperTwoDof()
    result = adsmc.simulate(paper, adsmc.ComputedTorque(paper), adsmc.Sinusoid([0, 0], 0.1, 1.0), 0.05)
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\xff\xfe\x00robot")
    scenario = adsmc.Scenario(paper, adsmc.Sinusoid([0, 0], 0.1, 1.0), 0.05)
    return {
        "ragged center": (lambda: adsmc.Sinusoid([[1, 2], [3]], 0.1, 1.0), adsmc.TrajectoryError, "center must be a configuration"),
        "ragged spline": (lambda: adsmc.Spline([0, 1], [[0, 0], [1]]), adsmc.InputError, "Spline waypoint 1 must have shape (2,)"),
        "text spline times": (lambda: adsmc.Spline(["a", 1], [[0, 0], [1, 1]]), adsmc.TrajectoryError, "Spline times [s] must be"),
        "metrics after text": (lambda: result.metrics(after="x"), adsmc.InputError, "after must be a finite number [s], got 'x'"),
        "study file a folder": (lambda: adsmc.Study.from_file(tmp_path), adsmc.StudyError, "is a directory, not a regular file"),
        "study file binary": (lambda: adsmc.Study.from_file(binary), adsmc.StudyError, "not valid TOML: line 1 is not UTF-8"),
        "study parameter name": (lambda: adsmc.Study("PaperTwoDof", {1: 0.5}), adsmc.StudyError, "names must be strings, got 1"),
        "scenario gain unknown": (lambda: adsmc.Scenario(paper, adsmc.Sinusoid([0, 0], 0.1, 1.0), 0.05, gains={"smc": {"nope": 1}}),
                                  adsmc.GainError, "smc has no gain 'nope'"),
        "controller gain unknown": (lambda: scenario.controller("adsmc", gain=1.0), adsmc.GainError, "adsmc has no gain 'gain'"),
        "paper disturbance of nothing": (lambda: adsmc.paper_disturbance(None), adsmc.InputError, "must be an adsmc Dynamics object"),
        "payload frame number": (lambda: robot.with_payload(1.0, 3), adsmc.InputError, "payload frame must be a string, got 3"),
        "sweep out number": (lambda: adsmc.sweep(adsmc.Study.default("PaperTwoDof", duration=0.1), 1, out=3), adsmc.InputError,
                             "out must be a path"),
        "html out number": (lambda: adsmc.viz.export_html(robot, adsmc.simulate(robot, adsmc.ComputedTorque(robot),
                            adsmc.Sinusoid([0, 0], 0.1, 1.0), 0.05), 3), adsmc.OutputError, "output must be a path"),
        "sweep progress text": (lambda: adsmc.sweep(adsmc.Study.default("PaperTwoDof", duration=0.1), 1, progress="no"),
                                adsmc.InputError, "progress must be True or False, got 'no'"),
        "sweep checkpoint text": (lambda: adsmc.sweep(adsmc.Study.default("PaperTwoDof", duration=0.1), 1, checkpoint="x"),
                                  adsmc.InputError, "checkpoint must be a number >= 0 [s], got 'x'"),
        "friction of another robot": (lambda: scenario.replace(friction=adsmc.Friction.of(adsmc.load_robot("ur5"), 1.0)),
                                      adsmc.InputError, "friction has 6 joints, the robot nv = 2"),
        # found by an outside attack
        "package_dirs a number": (lambda: adsmc.load_robot("paper_2dof", package_dirs=5), adsmc.InputError,
                                  "package_dirs must be a list of folders, got int 5"),
        "package_dirs a string": (lambda: adsmc.load_robot("paper_2dof", package_dirs="abc"), adsmc.InputError,
                                  "package_dirs must be a list of folders, got str 'abc'"),
        "executor a string": (lambda: adsmc.sweep(adsmc.Study.default("PaperTwoDof", duration=0.1), 1, executor="x"),
                              adsmc.InputError, "executor must be a concurrent.futures.Executor"),
        "page title a number": (lambda: adsmc.viz.export_html(robot, result_of(robot), tmp_path / "t.html", title=5),
                                adsmc.InputError, "title must be a string, got 5"),
        "page frame a number": (lambda: adsmc.viz.export_html(robot, result_of(robot), tmp_path / "t.html", frame=5),
                                adsmc.InputError, "frame must be a string, got 5"),
        "NUL in a robot file's path": (lambda: adsmc.load_robot(write(tmp_path, "nul.toml", VALID.replace(
            'urdf = "r.urdf"', 'urdf = "a\\u0000b.urdf"'))), adsmc.RobotFileError, "key 'model.urdf' must be a path"),
        "a robot name that is a path": (lambda: adsmc.load_robot(write(tmp_path, "up.toml", VALID.replace(
            'name = "r"', 'name = "../../escaped"'))), adsmc.RobotFileError, "key 'name' must be a name of at most 100 letters"),
    }


def result_of(robot):
    return adsmc.simulate(robot, adsmc.ComputedTorque(robot), adsmc.Sinusoid([0, 0], 0.1, 1.0), 0.05)


@pytest.mark.parametrize("case", ["ragged center", "ragged spline", "text spline times", "metrics after text",
                                  "study file a folder", "study file binary", "study parameter name", "scenario gain unknown",
                                  "controller gain unknown", "paper disturbance of nothing", "payload frame number",
                                  "sweep out number", "html out number", "sweep progress text", "sweep checkpoint text",
                                  "friction of another robot", "package_dirs a number", "package_dirs a string",
                                  "executor a string", "page title a number", "page frame a number",
                                  "NUL in a robot file's path", "a robot name that is a path"])
def test_what_once_escaped_as_a_builtin_error_is_refused_up_front(tmp_path, case):
    import adsmc.viz  # noqa: F401  (the viewer's case)

    make, error, fragment = escaped_cases(tmp_path)[case]
    with pytest.raises(error) as caught:
        make()
    assert fragment in str(caught.value) and isinstance(caught.value, adsmc.AdsmcError)


def test_every_error_class_is_an_adsmc_error_and_a_builtin():
    import adsmc.viz

    classes = [getattr(adsmc.errors, name) for name in adsmc.errors.__all__]
    classes += [adsmc.GainError, adsmc.TrajectoryError, adsmc.SimulationError, adsmc.viz.ViewerError]
    builtins = (ValueError, LookupError, OSError, RuntimeError, ImportError, MemoryError, AssertionError)
    for error in classes:
        assert issubclass(error, adsmc.AdsmcError)
        assert error is adsmc.AdsmcError or issubclass(error, builtins), error.__name__


def exported_with_mesh(tmp_path, filename):
    """The error of drawing a one-link arm whose visual is the mesh ``filename``, and its URDF."""
    import adsmc.viz

    mesh = f'<visual><geometry><mesh filename="{filename}"/></geometry></visual>'
    path = one_link_urdf(tmp_path, "mesh.urdf", visual=mesh, axis="1 0 0")
    robot = adsmc.load_robot(path)
    result = adsmc.simulate(robot, adsmc.ComputedTorque(robot), adsmc.Sinusoid([0.0], 0.1, 1.0), 0.05)
    with pytest.raises(adsmc.InputError) as caught:
        adsmc.viz.export_html(robot, result, tmp_path / "x.html")
    return caught.value, path


def test_a_mesh_that_cannot_be_found_is_refused_by_the_viewer(tmp_path):
    error, path = exported_with_mesh(tmp_path, "package://nowhere/arm.stl")
    assert str(error) == (f"cannot read the visual geometry of 'mesh' ({path.resolve()}): "
                                 "Mesh package://nowhere/arm.stl could not be found.")
    assert not (tmp_path / "x.html").exists()


def test_a_mesh_the_loader_cannot_read_is_refused_in_one_line(tmp_path, capfd):
    """The mesh loader's exception spans six lines, with its own source file and line."""
    (tmp_path / "arm.stl").write_text("not an STL file")
    error, path = exported_with_mesh(tmp_path, "arm.stl")
    stl = tmp_path.resolve() / "arm.stl"
    assert str(error) == (f"cannot read the visual geometry of 'mesh' ({path.resolve()}): Could not load resource "
                                 f"{stl}; Failed to determine STL storage representation for {stl}.; Hint: the mesh "
                                 "directory may be wrong.")
    assert capfd.readouterr().err == ""


# -- paths and files no test had tried (each once escaped as a builtin or a traceback) ---


def odd_inputs(tmp_path):
    loop = tmp_path / "loop.urdf"
    loop.symlink_to(loop.name)
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)  # reading it would block for good
    latin = write(tmp_path, "latin.toml", "")
    latin.write_bytes(b'name = "caf\xe9"\n')
    deep = write(tmp_path, "deep.toml", "a = " + "[" * 3000 + "]" * 3000 + "\n")
    long = "x" * 5000
    return {
        "symlink loop": (loop, adsmc.ModelError, f"URDF file {loop} cannot be read: a symlink loop"),
        "FIFO": (fifo, adsmc.RobotFileError, f"robot file {fifo} is a FIFO, not a regular file"),
        "folder named .urdf": (_folder(tmp_path / "arm.urdf"), adsmc.ModelError, "is a directory, not a regular file"),
        "NUL byte": ("arm\0.urdf", adsmc.InputError, "robot must be a path (a non-empty string without NUL bytes)"),
        "unknown ~user": ("~no-such-user-here/arm.urdf", adsmc.InputError, "robot must be a path whose ~user is a known user"),
        "not UTF-8": (latin, adsmc.RobotFileError, f"{latin}: not valid TOML: line 1 is not UTF-8 text"),
        "nested too deeply": (deep, adsmc.RobotFileError, f"{deep}: not valid TOML here: arrays or tables nested too deeply"),
        "5000-character name": (tmp_path / f"{long}.urdf", adsmc.ModelError, "cannot be read: File name too long"),
        "5000-character robot file": (tmp_path / f"{long}.toml", adsmc.RobotFileError, "cannot be read: File name too long"),
        "5000-character name without suffix": (long, adsmc.UnknownRobotError, "unknown robot"),
    }


def _folder(path):
    path.mkdir()
    return path


ODD_INPUTS = ["symlink loop", "FIFO", "folder named .urdf", "NUL byte", "unknown ~user", "not UTF-8", "nested too deeply",
              "5000-character name", "5000-character robot file", "5000-character name without suffix"]


@pytest.mark.parametrize("case", ODD_INPUTS)
def test_an_odd_robot_path_is_refused_by_the_api_and_the_command_line(tmp_path, case):
    name, error, fragment = odd_inputs(tmp_path)[case]
    with pytest.raises(error) as caught:
        adsmc.load_robot(name)
    assert fragment in str(caught.value) and "\n" not in str(caught.value)
    if "\0" not in str(name):  # argv cannot hold a NUL byte
        result = run_cli("robots", name)
        assert result.returncode == 2 and result.stderr.count("\n") == 1 and fragment in result.stderr


@pytest.mark.parametrize("case", ["symlink loop", "FIFO", "not UTF-8", "nested too deeply", "5000-character robot file"])
def test_an_odd_study_file_is_refused(tmp_path, case):
    name, _, fragment = odd_inputs(tmp_path)[case]
    with pytest.raises(adsmc.StudyError) as caught:
        adsmc.Study.from_file(name)
    assert fragment.replace("URDF file", "study file").replace("robot file", "study file") in str(caught.value)


def duplicate_link_urdf(tmp_path):
    """A URDF that passes adsmc's checks and that urdfdom refuses, printing why on stderr."""
    return write(tmp_path, "twice.urdf", '<robot name="r"><link name="a"/><link name="b">' + INERTIAL + '</link><link name="b"/>'
                 '<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>'
                 + LIMIT + "</joint></robot>")


def test_what_urdfdom_prints_is_condensed_into_the_one_line(tmp_path, capfd):
    """urdfdom reports on the process's stderr; the error carries it, and nothing else
    reaches the terminal."""
    with pytest.raises(adsmc.ModelError) as caught:
        adsmc.load_robot(duplicate_link_urdf(tmp_path))
    assert str(caught.value).endswith("(urdfdom: link 'b' is not unique.)")
    assert capfd.readouterr().err == ""


def test_a_model_urdfdom_read_only_in_part_is_refused(tmp_path, capfd):
    """urdfdom drops a visual whose colour it cannot read, says so on stderr and goes on."""
    visual = '<visual><geometry><box size="1 1 1"/></geometry><material name="m"><color rgba="a b c d"/></material></visual>'
    urdf = one_link_urdf(tmp_path, "colour.urdf", visual=visual)
    with pytest.raises(adsmc.ModelError) as caught:
        adsmc.load_robot(urdf)
    assert str(caught.value) == (f"{urdf}: urdfdom built the model without what it could not read (Material [m] has "
                                 "malformed color rgba values: Unable to parse component [a] to a double (while parsing a "
                                 "color value)); adsmc refuses a model read in part")
    assert capfd.readouterr().err == ""


@pytest.mark.parametrize("body, message", [
    ('<link name="a"/><link name="b">{inertial}</link><joint name="j" type="revolute"><parent link="b"/><child link="b"/>'
     '<axis xyz="0 0 1"/>{limit}</joint>', "link(s) 'b' are not reached from the root link 'a': their joints form a loop"),
    ('<link name="a"/><link name="b">{inertial}</link><joint name="j" type="revolute"><parent link="a"/><child link="c"/>'
     '<axis xyz="0 0 1"/>{limit}</joint>', "joint 'j' names the child link 'c', which the URDF does not have"),
    ('<link name="a"/><link name="b">{inertial}</link><link name="c">{inertial}</link><joint name="j" type="revolute">'
     '<parent link="a"/><child link="b"/><axis xyz="0 0 1"/>{limit}</joint><joint name="k" type="revolute"><parent link="c"/>'
     '<child link="b"/><axis xyz="0 0 1"/>{limit}</joint>', "link 'b' is the child of joints 'j' and 'k'"),
    ('<link name="a"/><link name="b">{inertial}</link><link name="c"/><joint name="j" type="revolute"><parent link="a"/>'
     '<child link="b"/><axis xyz="0 0 1"/>{limit}</joint>', "a URDF is a tree with one root link, this one has 2: 'a', 'c'"),
    ('<link name="a"/><link name="b">{inertial}</link><joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
     '<axis xyz="0 0 1"/>{limit}</joint>', None),
])
def test_links_that_are_not_one_tree_are_refused(tmp_path, body, message):
    text = f'<robot name="r">{body.format(inertial=INERTIAL, limit=LIMIT)}</robot>'
    urdf = write(tmp_path, "tree.urdf", text)
    if message is None:
        assert adsmc.load_robot(urdf).nv == 1
        return
    with pytest.raises(adsmc.ModelError) as caught:
        adsmc.load_robot(urdf)
    assert str(caught.value).startswith(f"{urdf}: {message}")


def test_xml_entities_and_overflowing_inertias_are_refused(tmp_path):
    entity = write(tmp_path, "entity.urdf", '<!DOCTYPE robot [<!ENTITY m "0.05">]><robot name="r"><link name="a"/><link name="b">'
                   + INERTIAL.replace('value="1"', 'value="&m;"') + '</link><joint name="j" type="revolute"><parent link="a"/>'
                   '<child link="b"/><axis xyz="0 0 1"/>' + LIMIT + "</joint></robot>")
    with pytest.raises(adsmc.ModelError, match="declares XML entities, which urdfdom does not expand"):
        adsmc.load_robot(entity)
    huge = INERTIAL.replace('"0.1"', '"1e308"')
    big = write(tmp_path, "big.urdf", f'<robot name="r"><link name="a"/><link name="b">{huge}</link><link name="c">{huge}'
                f'</link><joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>{LIMIT}</joint>'
                f'<joint name="k" type="fixed"><parent link="b"/><child link="c"/></joint></robot>')
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow warning printed before the error
        with pytest.raises(adsmc.ModelError, match="the mass matrix at the neutral configuration is not finite"):
            adsmc.load_robot(big)


@pytest.mark.slow
def test_the_console_script_keeps_urdfdoms_text_on_its_one_line(tmp_path):
    result = run_script("robots", duplicate_link_urdf(tmp_path))
    assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr
    assert "(urdfdom: link 'b' is not unique.)" in result.stderr


@pytest.mark.parametrize("text, shown", [
    ("\x1b[31mred.urdf", "\\x1b[31mred.urdf"),  # a terminal escape: shown, not obeyed
    ("two\nlines.urdf", "two\\nlines.urdf"),
    ("tab\there.urdf", "tab\\there.urdf"),
    ("bell\a.urdf", "bell\\x07.urdf"),
])
def test_control_characters_in_user_text_are_escaped_on_the_one_line(tmp_path, text, shown):
    result = run_cli("robots", text, cwd=tmp_path)
    assert result.returncode == 2 and result.stderr.count("\n") == 1
    assert result.stderr == f"adsmc: error: URDF file not found: {os.path.realpath(tmp_path)}/{shown}\n"


def test_a_sweep_whose_runs_all_fail_says_so_in_one_line_and_keeps_its_table(tmp_path):
    study = write(tmp_path, "fail.toml", 'robot = "PaperTwoDof"\nduration = 0.1\n[parameters]\n'
                  '"adsmc.delta" = [-2, 1e-9]\n"smc.c" = [-2, 1e-9]\n')  # refused in part: the runs are tried
    out = tmp_path / "f.csv"
    result = run_cli("sweep", "PaperTwoDof", "--samples", 2, "--study", study, "--out", out, "--workers", 1)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    errors = [line for line in result.stderr.splitlines() if line.startswith("adsmc: error:")]
    assert errors == [result.stderr.splitlines()[-1]] and errors[0].startswith(
        "adsmc: error: every run failed (4 of 4; the first: GainError: delta must be a number > 0")
    assert errors[0].endswith(f"; the table is in {out}")
    rows = out.read_text().splitlines()[1:]
    assert len(rows) == 4 and all(',"GainError: ' in row for row in rows)
    assert not (tmp_path / "f.png").exists()  # nothing to plot: the plot is not attempted


# -- a second outside attack -------------------------------------------------------------


def test_a_urdfs_file_name_gives_a_robot_name_fit_for_file_names(tmp_path):
    urdf = tmp_path / "p\u0430per 2dof$(x)\x1b[31m.urdf"  # a Cyrillic a, a space, a shell and a terminal sequence
    shutil.copy(TREE_URDF, urdf)
    robot = adsmc.load_robot(urdf)
    assert robot.name == "p_per_2dof__x___31m"


def test_a_urdf_that_is_not_utf8_is_refused(tmp_path):
    urdf = tmp_path / "latin1.urdf"
    urdf.write_bytes(TREE_URDF.read_bytes().replace(b'name="yaw"', b'name="j\xe9"'))
    with pytest.raises(adsmc.ModelError) as caught:
        adsmc.load_robot(urdf)
    assert str(caught.value).startswith(f"{urdf}: line ") and str(caught.value).endswith(
        "is not UTF-8 text (adsmc reads URDFs in UTF-8)")


def test_controller_time_and_non_finite_torques_raise_errors_with_builtins(fixture_robot):
    controller, zero = adsmc.ADSMC(fixture_robot), np.zeros(2)
    controller.compute(1.0, zero, zero, zero, zero, zero)
    with pytest.raises(adsmc.InputError, match="t must not decrease between calls: got t = 0.5"):
        controller.compute(0.5, zero, zero, zero, zero, zero)
    with pytest.raises(adsmc.SimulationError, match="ADSMC computed a non-finite torque") as caught:
        adsmc.ADSMC(fixture_robot).compute(0.0, np.full(2, 1e300), np.full(2, 1e300), zero, zero, zero)
    assert isinstance(caught.value, RuntimeError) and "np.float64" not in str(caught.value)


def test_plant_steps_finer_than_a_thousandth_of_the_period_are_refused(fixture_robot):
    reference = adsmc.Sinusoid([0, 0], 0.1, 1.0)
    with pytest.raises(adsmc.InputError, match=r"substeps must be an integer in \[1, 1000\], got 1000000000"):
        adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot), reference, 0.1, substeps=10**9)


def test_a_page_is_not_written_over_the_robots_own_files(tmp_path):
    import adsmc.viz

    shutil.copy(TREE_URDF, tmp_path / "tree.urdf")
    robot = adsmc.load_robot(tmp_path / "tree.urdf")
    before = (tmp_path / "tree.urdf").read_bytes()
    with pytest.raises(adsmc.OutputError, match="the page .* would overwrite the URDF of tree"):
        run = adsmc.simulate(robot, adsmc.ComputedTorque(robot), adsmc.Sinusoid(robot.home, 0.1, 1.0, robot=robot), 0.05)
        adsmc.viz.export_html(robot, run, tmp_path / "tree.urdf")
    assert (tmp_path / "tree.urdf").read_bytes() == before


def test_text_from_a_robot_file_is_printed_with_its_control_characters_escaped(tmp_path):
    shutil.copy(TREE_URDF, tmp_path / "tree.urdf")
    toml = write(tmp_path, "r.toml", 'name = "r"\ndescription = "line\\nadsmc: error: fake \\u001b[2J"\n[model]\nurdf = "tree.urdf"\n')
    result = run_cli("robots", toml)
    assert result.returncode == 0 and result.stdout.splitlines()[0] == "r: line\\nadsmc: error: fake \\x1b[2J"
    assert "\x1b" not in result.stdout
