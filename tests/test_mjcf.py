"""MJCF robots: load_robot reads MuJoCo's format through Pinocchio's MJCF parser, checked
against MuJoCo's own reading; what the project cannot represent is refused by name; a
URDF saved as MJCF by MuJoCo loads back with the URDF's dynamics."""

import contextlib
import os
import pickle
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pinocchio as pin
import pytest

import adsmc
from adsmc.robots.mjcf import CHECKED_STATES
from adsmc.robots.mujoco_bridge import Layout, dynamics_difference, mujoco_model

from conftest import run_cli

mujoco = pytest.importorskip("mujoco", reason="MuJoCo is the extra 'mujoco', part of the test extra")

ARM = """
<mujoco model="two">
  <compiler angle="radian"/>
  <worldbody>
    <body name="a" pos="0 0 0.1">
      <joint name="j1" axis="0 0 1" range="-2 2" armature="0.05" damping="0.5" actuatorfrcrange="-7 7"/>
      <inertial pos="0.2 0 0" mass="1.5" diaginertia="0.002 0.02 0.02"/>
      {extra}
      <body name="b" pos="0.4 0 0">
        <joint name="j2" axis="0 1 0"/>
        <inertial pos="0.15 0 0" mass="1.0" diaginertia="0.001 0.01 0.01"/>
      </body>
    </body>
  </worldbody>
  {after}
</mujoco>
"""
J1 = '<joint name="j1" axis="0 0 1" range="-2 2" armature="0.05" damping="0.5" actuatorfrcrange="-7 7"/>'


def write(tmp_path, text, name="arm.xml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def arm(tmp_path, extra="", after="", name="arm.xml"):
    return write(tmp_path, ARM.format(extra=extra, after=after), name)


def test_the_bundled_mjcf_arm_is_read_as_mujoco_reads_it():
    robot = adsmc.load_robot("mjcf_arm")
    assert robot.joint_names == ("base_yaw", "shoulder", "elbow", "tool_slide")
    assert robot.mjcf_path.name == "mjcf_arm.xml" and robot.urdf_path is None
    assert np.array_equal(robot.model.armature, [0.05, 0.04, 0.02, 0.1])
    assert np.array_equal(robot.damping, [0.4, 0.3, 0.2, 2.0])
    assert np.array_equal(robot.effort_limit, [60.0, 80.0, 40.0, 30.0])
    assert np.array_equal(robot.lower_position_limit, [-3.1, -2.0, -2.4, -0.05])
    model = mujoco_model(robot)
    # armature in both: M(q) of the two engines, 1000 random states, relative to the largest entry
    assert dynamics_difference(robot, model, Layout(robot, model), states=1000) < 1e-12
    assert robot.mujoco == {"armature": [0.01, 0.01, 0.005, 0.02]}  # the robot file's [mujoco] table
    assert adsmc.MuJoCoPlant(robot).extras["armature"].tolist() == [0.01, 0.01, 0.005, 0.02]
    assert "tool" in [frame.name for frame in robot.model.frames]  # its site: the payload's frame


@pytest.mark.parametrize("suffix", [".xml", ".mjcf", ".XML"])
def test_an_mjcf_loads_by_path(tmp_path, suffix):
    robot = adsmc.load_robot(arm(tmp_path, name="two" + suffix))
    assert robot.name == "two" and robot.joint_names == ("j1", "j2") and robot.description == f"MJCF two{suffix}"
    assert robot.effort_limit[0] == 7.0 and robot.effort_limit[1] == np.inf
    assert robot.lower_position_limit[0] == -2.0 and robot.upper_position_limit[1] == np.inf


def test_limits_and_gravity_are_mujocos_where_pinocchios_parser_reads_them_otherwise(tmp_path):
    """Pinocchio 4.1 ignores <option gravity> and converts a slide joint's range as if it
    were an angle under angle="degree"; MuJoCo's reading is taken, and then M and the
    bias forces agree."""
    path = write(tmp_path, """
        <mujoco>
          <compiler angle="degree"/>
          <option gravity="0 0 -3"/>
          <worldbody>
            <body name="a"><joint name="turn" axis="0 0 1" range="-90 90"/>
              <inertial pos="0.2 0 0" mass="1" diaginertia="0.01 0.02 0.03"/>
              <body name="b"><joint name="push" type="slide" axis="0 0 1" range="-0.1 0.2"/>
                <inertial pos="0 0 0" mass="0.5" diaginertia="0.01 0.01 0.01"/></body></body>
          </worldbody>
        </mujoco>""")
    robot = adsmc.load_robot(path)
    assert np.allclose(robot.lower_position_limit, [-np.pi / 2, -0.1]) and np.allclose(robot.upper_position_limit, [np.pi / 2, 0.2])
    assert np.array_equal(robot.model.gravity.linear, [0.0, 0.0, -3.0])
    assert np.allclose(robot.gravity(np.zeros(2)), [0.0, 1.5])  # the vertical slide carries 0.5 kg at 3 m/s^2


def test_motor_actuators_give_the_effort_limit(tmp_path):
    robot = adsmc.load_robot(arm(tmp_path, after='<actuator><motor joint="j2" gear="10" ctrlrange="-2 2"/>'
                                                  '<position joint="j1" kp="5" forcerange="-3 3"/></actuator>'))
    assert robot.effort_limit.tolist() == [7.0, 20.0]  # j1's actuatorfrcrange wins over its actuator's forcerange


@pytest.mark.parametrize("xml, says", [
    (ARM.replace(J1, '<freejoint name="float"/>'), "free joints (a floating base) ('float')"),
    (ARM.replace('<joint name="j2" axis="0 1 0"/>', '<joint name="j2" type="ball"/>'), "ball joints ('j2')"),
    (ARM.replace('<joint name="j2" axis="0 1 0"/>', '<joint name="j2" axis="0 1 0"/><joint name="j3" axis="1 0 0"/>'),
     "bodies on several joints ('b')"),
    (ARM.format(extra="", after='<tendon><fixed name="couple"><joint joint="j1" coef="1"/><joint joint="j2" coef="-1"/>'
                                '</fixed></tendon>'), "tendons ('couple')"),
    (ARM.format(extra="", after='<equality><joint name="lock" joint1="j1" joint2="j2"/></equality>'),
     "equality constraints ('lock')"),
    (ARM.replace('<joint name="j2" axis="0 1 0"/>', '<joint name="j2" axis="0 1 0" stiffness="10"/>'),
     "joint springs (stiffness) ('j2')"),
    (ARM.replace('<body name="b" pos="0.4 0 0">', '<body name="b" pos="0.4 0 0" gravcomp="1">'),
     "gravity compensation (gravcomp) ('b')"),
    (ARM.replace('<compiler angle="radian"/>', '<compiler angle="radian"/><option density="1.2"/>'),
     "fluid forces (option density, viscosity or wind)"),
    (ARM.replace('<joint name="j2" axis="0 1 0"/>', '<joint axis="0 1 0"/>'), "unnamed joints (#1 in body 'b')"),
])
def test_what_adsmc_cannot_represent_is_refused_by_name(tmp_path, xml, says):
    path = write(tmp_path, xml.format(extra="", after="") if "{extra}" in xml else xml)
    with pytest.raises(adsmc.ModelError) as caught:
        adsmc.load_robot(path)
    assert str(caught.value) == (f"{path.resolve()}: adsmc cannot represent {says} in a fixed-base rigid-body model; "
                                 "remove them from the MJCF")


def test_several_unsupported_constructs_are_named_together(tmp_path):
    xml = ARM.replace('<joint name="j2" axis="0 1 0"/>', '<joint name="j2" type="ball"/>').replace(J1, '<freejoint name="float"/>')
    with pytest.raises(adsmc.ModelError, match=r"free joints \(a floating base\) \('float'\); ball joints \('j2'\) in"):
        adsmc.load_robot(write(tmp_path, xml.format(extra="", after="")))


def test_an_mjcf_the_two_engines_read_differently_is_refused(tmp_path):
    """MuJoCo scales every mass to settotalmass; Pinocchio's parser does not."""
    path = write(tmp_path, ARM.format(extra="", after="").replace('<compiler angle="radian"/>',
                                                                  '<compiler angle="radian" settotalmass="10"/>'))
    with pytest.warns(RuntimeWarning, match="MuJoCo: compiler attribute 'settotalmass' is deprecated"):
        with pytest.raises(adsmc.ModelError) as caught:
            adsmc.load_robot(path)
    assert str(caught.value).startswith(f"{path.resolve()}: Pinocchio's MJCF parser and MuJoCo read different dynamics "
                                        "(largest relative difference of M(q) and bias forces ")
    assert str(caught.value).endswith(", allowed 1e-09); adsmc refuses a model the two engines disagree on")
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists() and CHECKED_STATES >= 10


@pytest.mark.parametrize("text, says", [
    ("<mujoco><worldbody><body name='a'></mujoco>", "MuJoCo cannot load it: XML parse error 14"),
    ("<mujoco><worldbody><body name='a'><inertial mass='1' pos='0 0 0' diaginertia='1 1 1'/></body></worldbody></mujoco>",
     "the MJCF has no movable joint"),
    ("<robot name='r'/>", "not an MJCF: its root element is <robot>, not <mujoco> (a URDF must end in .urdf)"),
    ("<sdf version='1.6'/>", "not an MJCF: its root element is <sdf>, not <mujoco>"),
    ("", "MuJoCo cannot load it:"),
    ("<mujoco><worldbody><frame pos='0 0 1'><body name='a'><joint name='j'/><inertial mass='1' pos='0 0 0' "
     "diaginertia='1 1 1'/></body></frame></worldbody></mujoco>", "Pinocchio could not build the model: No such node (body)"),
])
def test_a_broken_mjcf_gets_one_line(tmp_path, text, says):
    path = write(tmp_path, text)
    with pytest.raises(adsmc.ModelError) as caught:
        adsmc.load_robot(path)
    assert str(caught.value).startswith(f"{path.resolve()}: ") and says in str(caught.value)
    assert "\n" not in str(caught.value)


def test_a_file_mujoco_reads_otherwise_than_pinocchio_is_refused_not_overwritten(ur5):
    """Only a robot changed in code (a payload) has its inertias copied into MuJoCo; a
    Pinocchio model that differs from what MuJoCo reads in the same file is refused."""
    model = pin.Model(ur5.model)
    model.inertias[2] = pin.Inertia(model.inertias[2].mass * 2, model.inertias[2].lever, model.inertias[2].inertia)
    other = adsmc.RobotDynamics(model, name="other", urdf_path=ur5.urdf_path)
    with pytest.raises(adsmc.InputError) as caught:
        adsmc.MuJoCoPlant(other)
    assert str(caught.value).startswith(f"MuJoCo reads the file of 'other' ({ur5.urdf_path}) as other dynamics than Pinocchio "
                                        "does (relative difference ")


def test_a_missing_or_odd_mjcf_path_is_refused(tmp_path):
    with pytest.raises(adsmc.RobotNotFoundError, match=r"MJCF not found: .*nope\.xml"):
        adsmc.load_robot(tmp_path / "nope.xml")
    (tmp_path / "dir.xml").mkdir()
    with pytest.raises(adsmc.ModelError, match=r"MJCF .*dir\.xml is a directory, not a regular file"):
        adsmc.load_robot(tmp_path / "dir.xml")
    result = run_cli("robots", tmp_path / "nope.xml")
    assert result.returncode == 2 and result.stderr.count("\n") == 1 and "MJCF not found" in result.stderr


def test_without_mujoco_an_mjcf_says_how_to_install_it(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(adsmc.MissingDependencyError) as caught:
        adsmc.load_robot(arm(tmp_path))
    assert str(caught.value) == "loading an MJCF needs MuJoCo: pip install 'adsmc[mujoco]'"


def angles(robot, q):
    """q of ``robot`` with each continuous joint's (cos, sin) as its angle."""
    out = []
    for joint in robot.model.joints[1:]:
        i = joint.idx_q
        out.append(np.arctan2(q[i + 1], q[i]) if joint.nq == 2 else q[i])
    return np.array(out)


@pytest.mark.parametrize("name", ["ur5", "paper_2dof", "tree"])
def test_a_urdf_saved_as_mjcf_by_mujoco_loads_back_with_the_urdfs_dynamics(tmp_path, name, tree_robot):
    """URDF -> MuJoCo -> mj_saveLastXML -> load_robot. MuJoCo writes 6 significant
    digits, so M and the bias forces agree to 1e-5 relative, not to round-off."""
    urdf_robot = tree_robot if name == "tree" else adsmc.load_robot(name)
    model = mujoco_model(urdf_robot)
    saved = tmp_path / f"{name}_saved.xml"
    mujoco.mj_saveLastXML(str(saved), model)
    robot = adsmc.load_robot(saved)
    assert robot.joint_names == urdf_robot.joint_names and robot.nv == urdf_robot.nv
    rng, worst = np.random.default_rng(3), 0.0
    for _ in range(200):
        q, v = urdf_robot.random_configuration(rng), rng.uniform(-2, 2, robot.nv)
        q_saved = angles(urdf_robot, q)  # MuJoCo saves a continuous joint as a hinge without limits
        M, M_saved = urdf_robot.mass_matrix(q), robot.mass_matrix(q_saved)
        n, n_saved = urdf_robot.nonlinear_effects(q, v), robot.nonlinear_effects(q_saved, v)
        worst = max(worst, np.abs(M - M_saved).max() / np.abs(M).max(), np.abs(n - n_saved).max() / max(1, np.abs(n).max()))
    assert worst < 1e-5, worst


def robot_file(tmp_path, body):
    arm(tmp_path)
    path = tmp_path / "two.toml"
    path.write_text('name = "two"\ndescription = "d"\n[model]\nmjcf = "arm.xml"\n' + body)
    return path


def test_a_robot_file_names_an_mjcf_and_what_mujoco_adds(tmp_path):
    robot = adsmc.load_robot(robot_file(tmp_path, "[mujoco]\narmature = 0.5\ndamping = [1.0, 2.0]\nlimits = true\n"))
    assert robot.mjcf_path == (tmp_path / "arm.xml").resolve() and robot.robot_file == (tmp_path / "two.toml").resolve()
    plant = adsmc.MuJoCoPlant(robot)
    assert plant.limits and plant.extras["armature"].tolist() == [0.5, 0.5] and plant.extras["damping"].tolist() == [1.0, 2.0]
    assert plant.model.dof_armature.tolist() == [0.55, 0.5]  # added to the MJCF's own
    assert adsmc.MuJoCoPlant(robot, armature=0.0, damping=0.0, limits=False).extras == {}  # arguments win


@pytest.mark.parametrize("body, says", [
    ("[mujoco]\narmature = -1.0\n", "key 'mujoco.armature' must be"),
    ("[mujoco]\nlimits = 1\n", "key 'mujoco.limits' must be True or False, got 1"),
    ("[mujoco]\nstiffness = 1.0\n", "unknown key 'mujoco.stiffness' (expected one of: armature, damping, frictionloss, limits)"),
    # the length is checked against the robot once it is loaded, whichever plant runs
    ("[mujoco]\ndamping = [1.0, 2.0, 3.0]\n",
     "key 'mujoco.damping' must be a number >= 0 or 2 of them (one per joint), got [1.0, 2.0, 3.0]"),
])
def test_a_bad_mujoco_table_is_refused(tmp_path, body, says):
    path = robot_file(tmp_path, body)
    with pytest.raises(adsmc.RobotFileError) as caught:
        adsmc.load_robot(path)
    assert str(caught.value).startswith(f"{path.resolve()}: ") and says in str(caught.value)


def test_an_mjcf_robot_is_drawn_from_its_own_geometry(tmp_path):
    from adsmc.viz.scene import visual_model

    robot = adsmc.load_robot("mjcf_arm")
    geometry = visual_model(robot)
    # the base's cylinder on the universe, then one shape per moving body
    assert geometry.ngeoms == 5 and sorted(g.parentJoint for g in geometry.geometryObjects) == [0, 1, 2, 3, 4]
    reference = adsmc.Sinusoid(robot.home, [0.2, 0.2, 0.2, 0.02], 0.5, robot=robot)
    result = adsmc.simulate(robot, adsmc.ADSMC(robot), reference, 0.2)
    assert adsmc.viz.export_html(robot, result, tmp_path / "arm.html").is_file()


# -- what an outside trial found (each loaded silently wrong, crashed or hung before) --------


@pytest.mark.parametrize("xml, says", [
    (ARM.replace('name="j2"', 'name="universe"'),  # Pinocchio's parser corrupted its heap: the process aborted
     "a joint named 'universe' (Pinocchio's name for the world) (rename it)"),
    (ARM.replace('armature="0.05"', 'armature="nan"'), "numbers that are not finite (dof_armature)"),
    (ARM.replace('<compiler angle="radian"/>', '<compiler angle="radian"/><option gravity="0 0 nan"/>'),
     "numbers that are not finite (option gravity)"),
    (ARM.replace('range="-2 2"', 'range="2 -2"'), "limits whose lower end is above the upper ('j1')"),
])
def test_what_an_outside_trial_loaded_wrong_is_refused(tmp_path, xml, says):
    path = write(tmp_path, xml.format(extra="", after=""))
    with pytest.warns() if "nan" in xml else contextlib.nullcontext():  # MuJoCo warns of a NaN in the file
        with pytest.raises(adsmc.ModelError) as caught:
            adsmc.load_robot(path)
    assert says in str(caught.value)


def test_a_light_link_beside_a_heavy_one_is_checked_on_its_own_scale(tmp_path):
    """Pinocchio ignores eulerseq; relative to the heavy link's entries the light link's
    1e-6 kg made the difference 1e-11, within 1e-9: each entry is now compared on its own
    joints' scale."""
    path = write(tmp_path, """
        <mujoco><compiler angle="radian" eulerseq="XYZ"/><worldbody>
          <body name="b1" pos="0 0 0.1"><joint name="j1" axis="0 1 0"/>
            <inertial pos="0.2 0 0" mass="1000" diaginertia="100 100 100"/>
            <body name="b2" pos="0.4 0 0" euler="0.9 1.1 0.7"><joint name="j2" axis="0 1 0"/>
              <inertial pos="0.15 0 0" mass="1e-6" diaginertia="1e-9 1e-9 1e-9"/></body></body>
        </worldbody></mujoco>""")
    with pytest.raises(adsmc.ModelError, match="Pinocchio's MJCF parser and MuJoCo read different dynamics"):
        adsmc.load_robot(path)
    adsmc.load_robot(write(tmp_path, path.read_text().replace(' eulerseq="XYZ"', ""), "same.xml"))  # xyz: both agree


def test_mjcf_actuators_do_not_act_in_the_plant(tmp_path):
    """A position servo and an affine bias act at zero control: MuJoCo's actuators are off,
    the plant's torque is the controllers' alone."""
    robot = adsmc.load_robot(arm(tmp_path, after='<actuator><position joint="j1" kp="200"/><velocity joint="j2" kv="5"/>'
                                                  '<general joint="j2" biastype="affine" biasprm="3 -40 0"/></actuator>'))
    reference = adsmc.Sinusoid(robot.home, 0.2, 0.5)
    on_pinocchio = adsmc.simulate(robot, adsmc.ComputedTorque(robot), reference, 0.5)
    on_mujoco = adsmc.simulate(robot, adsmc.ComputedTorque(robot), reference, 0.5, plant=adsmc.MuJoCoPlant(robot))
    assert np.abs(on_mujoco.q - on_pinocchio.q).max() < 1e-12  # the servo alone moved it by 0.18 rad


def test_an_include_and_an_asset_are_inputs_no_output_may_overwrite(tmp_path):
    (tmp_path / "part.xml").write_text('<mujoco><option gravity="0 0 -9.81"/></mujoco>')
    main = arm(tmp_path, after='<include file="part.xml"/>', name="main.xml")
    before = (tmp_path / "part.xml").read_bytes()
    result = run_cli("run", main, "--plant", "mujoco", "--duration", 0.1, "--controller", "ctc", "--json", tmp_path / "part.xml")
    assert result.returncode == 2 and "a file main.xml includes" in result.stderr
    assert (tmp_path / "part.xml").read_bytes() == before
    robot = adsmc.load_robot(main)
    labels = dict((str(path), label) for label, path in adsmc.robots.source_files(robot))
    assert labels[str((tmp_path / "part.xml").resolve())] == "a file main.xml includes"


@pytest.mark.parametrize("element", ['<include file="pipe.xml"/>', '<asset><mesh name="m" file="pipe.stl"/></asset>'])
def test_a_fifo_the_mjcf_names_is_refused_not_waited_on(tmp_path, element):
    name = "pipe.xml" if "include" in element else "pipe.stl"
    os.mkfifo(tmp_path / name)
    path = arm(tmp_path, after=element)
    with pytest.raises(adsmc.ModelError) as caught:  # MuJoCo would block on it for good
        adsmc.load_robot(path)
    assert str(caught.value) == f"arm.xml names a file, {(tmp_path / name).resolve()} is a FIFO, not a regular file"


def test_a_payload_frame_that_names_two_frames_is_refused(tmp_path):
    robot = adsmc.load_robot(arm(tmp_path, extra='<site name="j1"/>'))  # a joint and a site named j1
    with pytest.raises(adsmc.InputError) as caught:
        robot.with_payload(1.0, "j1")
    assert str(caught.value) == "payload frame 'j1' names 2 frames of 'arm' (joint, op_frame); rename one in the model file"


@pytest.mark.parametrize("integrator, kick", [("Euler", 0.1), ("implicitfast", 0.1), ("Euler", 0.0), ("RK4", 0.1)])
def test_a_run_that_makes_mujoco_reset_its_state_is_a_diverged_run(tmp_path, integrator, kick):
    """MuJoCo resets its state, time included, on a non-finite or huge acceleration (with
    a warning); the run was going on from the reset state as if nothing had happened, in
    the first period too. (MuJoCo's RK4 does not reset: the loop's bound on |v| stops it.)
    The error says what the warning meant: no warning is issued besides it."""
    robot = adsmc.load_robot(arm(tmp_path))

    class Kick(adsmc.ComputedTorque):
        def compute(self, t, q, v, q_d, v_d, a_d):
            return super().compute(t, q, v, q_d, v_d, a_d) + (1e13 if abs(t - kick) < 1e-9 else 0.0)

    says = "diverged at t = 0.101 s" if integrator == "RK4" else f"diverged between t = {kick:g} s and the next sample: MuJoCo"
    with warnings.catch_warnings(record=True) as issued:
        warnings.simplefilter("always")
        with pytest.raises(adsmc.SimulationError, match=says):
            adsmc.simulate(robot, Kick(robot), adsmc.Sinusoid(robot.home, 0.2, 0.5), 0.3,
                           plant=adsmc.MuJoCoPlant(robot, integrator=integrator))
    assert [str(warning.message) for warning in issued] == []
    from adsmc.robots.mujoco_bridge import held_warnings

    assert held_warnings == []  # nothing of that run is raised by a later call


def test_warnings_made_errors_never_abort_the_process(tmp_path):
    """MuJoCo's warning handler runs inside C, where an exception aborted the process
    (SIGABRT): a warning a filter makes an error is raised once MuJoCo has returned, and
    the command line prints it in one line."""
    path = write(tmp_path, ARM.format(extra="", after="").replace('armature="0.05"', 'armature="nan"'))
    script = (f"import warnings, adsmc\nwarnings.simplefilter('error')\ntry:\n    adsmc.load_robot({str(path)!r})\n"
              "except RuntimeWarning as warning:\n    print('raised:', warning)\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and done.stdout == "raised: MuJoCo: XML contains a 'NaN'. Please check it carefully.\n"
    cli = subprocess.run([sys.executable, "-W", "error", "-m", "adsmc.cli", "robots", str(path)], capture_output=True,
                         text=True, timeout=120)
    assert cli.returncode == 2 and cli.stderr == "adsmc: error: MuJoCo: XML contains a 'NaN'. Please check it carefully.\n"


def test_an_asymmetric_force_range_gives_its_smaller_side(tmp_path):
    robot = adsmc.load_robot(write(tmp_path, ARM.format(extra="", after="").replace('actuatorfrcrange="-7 7"',
                                                                                    'actuatorfrcrange="-5 3"')))
    assert robot.effort_limit[0] == 3.0  # the symmetric saturation never exceeds either side


def test_a_urdf_named_as_an_mjcf_in_a_robot_file_is_told_so(tmp_path):
    (tmp_path / "r.urdf").write_text("<robot name='r'/>")
    path = tmp_path / "r.toml"
    path.write_text('name = "r"\ndescription = "d"\n[model]\nmjcf = "r.urdf"\n')
    with pytest.raises(adsmc.ModelError, match=r"its root element is <robot>, not <mujoco> \(a URDF: name it in \[model\] urdf\)"):
        adsmc.load_robot(path)


def test_an_actuators_gear_scales_its_force_range(tmp_path):
    """MuJoCo clamps an actuator's force to forcerange, then applies the gear: 3 N x 10."""
    robot = adsmc.load_robot(arm(tmp_path, after='<actuator><motor joint="j2" gear="10" forcerange="-3 3"/>'
                                                  '<motor joint="j2" gear="-2" ctrlrange="-1 1" forcerange="-5 5"/></actuator>'))
    assert robot.effort_limit[1] == 30.0 + 2.0  # the second: ctrlrange 1 x gain 1 below its forcerange 5, then gear 2
    model = mujoco_model(robot)
    model.opt.disableflags = 0  # actuation on: what MuJoCo applies at full control
    data = mujoco.MjData(model)
    data.ctrl[:] = [1e3, 1.0]
    mujoco.mj_forward(model, data)
    assert data.qfrc_actuator[1] == pytest.approx(30.0 - 2.0)  # the gears' signs aside, the same magnitudes


def test_the_command_line_gives_a_warning_one_line_of_its_own(tmp_path):
    path = write(tmp_path, ARM.format(extra="", after="").replace('armature="0.05"', 'armature="nan"'))
    done = run_cli("robots", path)
    assert done.returncode == 2 and done.stderr.splitlines() == [
        "adsmc: warning: MuJoCo: XML contains a 'NaN'. Please check it carefully.",
        f"adsmc: error: {path}: adsmc cannot represent numbers that are not finite (dof_armature) in a fixed-base "
        "rigid-body model; remove them from the MJCF"]


def test_a_warning_of_a_failed_load_is_not_held_for_a_later_call(tmp_path):
    """A filter that makes warnings errors holds MuJoCo's (it cannot raise inside C); a
    load that then fails drops them with its error, and no later call issues them."""
    from adsmc.robots.mujoco_bridge import held_warnings

    broken = ARM.format(extra='<geom type="nosuchtype" size="0.1"/>', after="").replace('armature="0.05"', 'armature="nan"')
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(adsmc.ModelError, match="MuJoCo cannot load it"):
            adsmc.load_robot(write(tmp_path, broken))
        assert held_warnings == []
        adsmc.load_robot("mjcf_arm")  # issues nothing of the failed load


def test_mujocos_warnings_in_the_users_own_calls_are_issued_there(fixture_robot):
    """The plant holds MuJoCo's warnings only during its own step: a user's mj_step on
    their own data, after a plant was made, warns at that call."""
    import mujoco

    plant = adsmc.MuJoCoPlant(fixture_robot, integrator="Euler")
    data = mujoco.MjData(plant.model)
    data.qvel[:] = np.nan
    with warnings.catch_warnings(record=True) as issued:
        warnings.simplefilter("always")
        mujoco.mj_step(plant.model, data)
    assert [str(warning.message)[:30] for warning in issued] == ["MuJoCo: Nan, Inf or huge value"]
    from adsmc.robots.mujoco_bridge import held_warnings

    assert held_warnings == []


def test_a_plant_unpickled_in_a_new_process_keeps_mujocos_output_to_python(tmp_path, fixture_robot):
    """MuJoCo's own handler prints to stdout and writes MUJOCO_LOG.TXT into the working
    folder; a plant unpickled in another process (a spawned pool's, Dask's) installs the
    project's, so a diverged run there is only its error."""
    saved = tmp_path / "plant.pickle"
    saved.write_bytes(pickle.dumps(adsmc.MuJoCoPlant(fixture_robot, integrator="Euler")))
    script = textwrap.dedent(f"""
        import pickle, numpy as np, adsmc
        from adsmc.sim.disturbances import Disturbance
        plant = pickle.loads(open({str(saved)!r}, "rb").read())
        plant.start(plant.dynamics.neutral(), np.zeros(plant.dynamics.nv), Disturbance(), None)
        try:
            plant.step(0.0, np.full(plant.dynamics.nv, 1e300), 1e-3)
        except adsmc.SimulationError as error:
            print("raised:", str(error)[:32])
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert done.stdout == "raised: the closed loop diverged between\n" and done.stderr == ""
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_an_interrupted_step_leaves_no_warning_held(fixture_robot):
    """Ctrl-C during MuJoCo's step (here raised by the step itself) must not leave the
    plant's hold on: the user's own MuJoCo calls would then keep their warnings."""
    from adsmc.robots import mujoco_bridge
    from adsmc.sim.disturbances import Disturbance

    plant = adsmc.MuJoCoPlant(fixture_robot, integrator="Euler")
    plant.start(fixture_robot.neutral(), np.zeros(fixture_robot.nv), Disturbance(), None)

    def interrupted(model, data):
        assert mujoco_bridge.holding
        raise KeyboardInterrupt

    plant._step = interrupted
    with pytest.raises(KeyboardInterrupt):
        plant.step(0.0, np.zeros(fixture_robot.nv), 1e-3)
    assert mujoco_bridge.holding is False
