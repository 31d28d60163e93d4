"""What the robot's file says, the plant does: a URDF's <dynamics damping friction> and an
MJCF's joint damping and frictionloss act on both plants alike, as friction the
controllers' model does not know, unless turned off; every run says which terms acted."""

import json

import numpy as np
import pytest

import adsmc
from adsmc.sim.disturbances import Friction

from conftest import run_cli

ARM = """<mujoco><compiler angle="radian"/><worldbody><body name="l1">
  <joint name="j1" type="hinge" axis="0 0 1" range="-2 2" damping="0.3" frictionloss="{loss}"/>
  <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1"/>
  <body name="l2" pos="0.3 0 0"><joint name="j2" type="hinge" axis="0 1 0" damping="0.1"/>
    <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.03" mass="0.5"/></body></body></worldbody></mujoco>"""


def damped_urdf(tmp_path, friction="0"):
    """The bundled 2-DOF fixture with joint damping (and Coulomb friction) in its file."""
    text = (adsmc.robots.bundled_dir("urdf") / "paper_2dof.urdf").read_text()
    text = text.replace('<dynamics damping="0.0" friction="0.0"/>', f'<dynamics damping="0.02" friction="{friction}"/>')
    path = tmp_path / "damped.urdf"
    path.write_text(text)
    return path


def test_the_files_damping_acts_on_the_plant_unless_turned_off(tmp_path):
    robot = adsmc.load_robot(damped_urdf(tmp_path))
    reference = adsmc.Sinusoid(robot.home, 0.5, 0.5)
    felt = adsmc.Scenario(robot, reference, 1.0)
    assert felt.file_terms == {"damping": [0.02, 0.02]}
    np.testing.assert_array_equal(felt.plant_friction.viscous, [0.02, 0.02])
    run = felt.run(adsmc.ComputedTorque(robot))
    assert run.info["file_terms"] == {"damping": [0.02, 0.02]}
    off = felt.replace(file_friction=False)
    assert off.file_terms == {} and off.plant_friction is None
    free = off.run(adsmc.ComputedTorque(robot))
    assert np.abs(run.e - free.e).max() > 1e-5  # the damping the model does not know moves the run
    by_hand = adsmc.Scenario(robot, reference, 1.0, friction=Friction.of(robot, 0.02), file_friction=False)
    np.testing.assert_allclose(by_hand.run(adsmc.ComputedTorque(robot)).q, run.q, rtol=0, atol=1e-15)


def test_the_files_friction_is_not_applied_twice(tmp_path):
    robot = adsmc.load_robot(damped_urdf(tmp_path, friction="0.01"))
    reference = adsmc.Sinusoid(robot.home, 0.5, 0.5)
    for friction in ("urdf", None):
        scenario = adsmc.Scenario(robot, reference, 0.1, friction=friction)
        np.testing.assert_array_equal(scenario.plant_friction.viscous, [0.02, 0.02])
        np.testing.assert_array_equal(scenario.plant_friction.coulomb, [0.01, 0.01])
    more = adsmc.Scenario(robot, reference, 0.1, friction=Friction.of(robot, 0.5, 0.1))
    np.testing.assert_allclose(more.plant_friction.viscous, [0.52, 0.52])
    np.testing.assert_allclose(more.plant_friction.coulomb, [0.11, 0.11])


def test_both_plants_feel_the_files_damping_alike(tmp_path):
    """The viscous part is MuJoCo's joint damping, evaluated at each stage of its RK4 as
    ours is: the two plants agree as closely as without it (1e-11)."""
    robot = adsmc.load_robot(damped_urdf(tmp_path))
    reference = adsmc.Sinusoid(robot.home, 0.5, 0.5)
    on_pinocchio = adsmc.simulate(robot, adsmc.ADSMC(robot), reference, 1.0)
    on_mujoco = adsmc.simulate(robot, adsmc.ADSMC(robot), reference, 1.0, plant=adsmc.MuJoCoPlant(robot))
    assert on_mujoco.info["file_terms"] == on_pinocchio.info["file_terms"] == {"damping": [0.02, 0.02]}
    assert np.abs(on_mujoco.q - on_pinocchio.q).max() < 1e-11


def test_the_tree_arms_coulomb_friction_acts_on_both_plants_to_first_order_in_dt(tree_robot):
    """Coulomb friction is held over the control period on MuJoCo (a torque), evaluated at
    each stage on our RK4: the two differ only where a velocity changes sign within a
    period, by a first-order amount (measured over 2 s: 1.1e-4 rad at dt = 2 ms, 6.5e-5
    at 1 ms, 1.9e-5 at 0.5 ms)."""
    reference = adsmc.Sinusoid(tree_robot.home, [0.2, 0.2, 0.05, 0.2], 0.5, robot=tree_robot)
    gaps = []
    for dt in (2e-3, 1e-3):
        runs = [adsmc.simulate(tree_robot, adsmc.ComputedTorque(tree_robot), reference, 2.0, dt=dt, plant=plant)
                for plant in (None, adsmc.MuJoCoPlant(tree_robot))]
        gaps.append(np.abs(runs[0].e - runs[1].e).max())
    assert runs[0].info["file_terms"] == {"damping": [0.1, 0.05, 1.0, 0.0], "friction": [0.2, 0.1, 0.5, 0.0]}
    assert gaps[1] < 1e-4 and 1.4 < gaps[0] / gaps[1] < 3.5


def test_an_mjcfs_damping_and_frictionloss_are_read_from_mujoco_and_act(tmp_path):
    path = tmp_path / "arm.xml"
    path.write_text(ARM.format(loss=0.05))
    robot = adsmc.load_robot(path)
    np.testing.assert_array_equal(robot.damping, [0.3, 0.1])
    np.testing.assert_array_equal(robot.friction, [0.05, 0.0])
    scenario = adsmc.Scenario(robot, adsmc.Sinusoid(robot.home, 0.3, 0.5), 0.2)
    assert scenario.file_terms == {"damping": [0.3, 0.1], "friction": [0.05, 0.0]}


def test_run_says_which_of_the_files_terms_acted(tmp_path):
    done = run_cli("run", damped_urdf(tmp_path), "--duration", 0.2, "--controller", "ctc", "--json", tmp_path / "r.json")
    assert done.returncode == 0, done.stderr
    header = done.stdout.splitlines()[0]
    assert header.endswith("the plant has what the controllers' model does not: the URDF's joint damping [0.02, 0.02] "
                           "N·m·s/rad")
    document = json.loads((tmp_path / "r.json").read_text())
    assert document["file_terms"] == {"damping": [0.02, 0.02]} and document["plant"].startswith("the URDF's joint damping")


def test_the_paper_study_feels_nothing_from_its_fixtures_file(tmp_path):
    """The fixture declares damping 0 and friction 0: Table 2's numbers do not move."""
    from adsmc.studies.paper_study import run_paper_study

    document = run_paper_study(tmp_path, figures=False, html=False, duration=0.2, echo=lambda *_: None)
    assert all(row["file_terms"] == {} and row["flags"] == [] for row in document["runs"])


@pytest.mark.parametrize("value", [True, 0, "no"])
def test_file_friction_must_be_true_or_false(fixture_robot, value):
    reference = adsmc.Sinusoid(fixture_robot.home, 0.1, 0.5)
    if value is True:
        adsmc.Scenario(fixture_robot, reference, 0.1, file_friction=value)
        return
    with pytest.raises(adsmc.InputError, match=f"file_friction must be True or False, got {value!r}"):
        adsmc.Scenario(fixture_robot, reference, 0.1, file_friction=value)


def test_the_fastest_decay_of_viscous_friction_is_its_rate_on_the_joints_inertia(fixture_robot):
    from adsmc.sim.plants import RK4_STABLE, damping_rate, stable_substeps

    q = fixture_robot.home
    M = fixture_robot.mass_matrix(q)  # the fixture's M is diagonal (eq. (28)'s structure)
    assert damping_rate(fixture_robot, q, [0.02, 0.5]) == pytest.approx(max(0.02 / M[0, 0], 0.5 / M[1, 1]), rel=1e-12)
    assert damping_rate(fixture_robot, q, 0.0) == 0.0
    assert stable_substeps(RK4_STABLE / 1e-3, 1e-3) == 1 and stable_substeps(1.01 * RK4_STABLE / 1e-3, 1e-3) == 2
    with pytest.raises(adsmc.InputError, match="which RK4 steps only 1000 per period of 0.001 s cannot follow stably"):
        stable_substeps(1e9, 1e-3)


def test_a_file_whose_damping_is_fast_for_the_period_is_stepped_finer_on_both_plants():
    """xArm7's URDF damps its light wrist at 1.4e4 1/s: one RK4 step per millisecond
    diverged within 2 ms; the plants now take as many as stability needs, and say so."""
    from example_robot_data import getModelPath

    xarm = adsmc.load_robot(getModelPath("xarm_description/urdf/xarm7.urdf") + "/xarm_description/urdf/xarm7.urdf")
    scenario = adsmc.robot_scenario(xarm, 0.05)
    run = scenario.run(adsmc.ADSMC(xarm))
    assert run.info["substeps"] == run.info["plant"]["substeps"] > 1
    assert scenario.replace(file_friction=False).run(adsmc.ADSMC(xarm)).info["substeps"] == 1
    on_mujoco = scenario.stepped_by("mujoco").run(adsmc.ADSMC(xarm))
    assert on_mujoco.info["plant"]["timestep"].startswith("dt/")
    assert np.abs(on_mujoco.e - run.e).max() < 5e-3  # its 1 N·m Coulomb friction, held over the period on MuJoCo
