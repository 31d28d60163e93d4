"""Loading robots (adsmc.robots.load): bundled names, robot files, URDFs, and every bad case."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import adsmc
from adsmc.robots import bundled_dir

from conftest import TREE_URDF, run_cli

INERTIAL = '<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>'
LIMIT = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_bundled_robots_are_listed_and_load():
    assert adsmc.bundled_robots() == ("mjcf_arm", "panda", "paper_2dof", "ur5")
    for name in adsmc.bundled_robots():
        robot = adsmc.load_robot(name)
        assert robot.name == name
        assert (robot.urdf_path or robot.mjcf_path).is_file() and (robot.urdf_path is None) != (robot.mjcf_path is None)
        assert robot.home.shape == (robot.nq,)


def test_ur5_comes_from_example_robot_data(ur5):
    assert (ur5.nq, ur5.nv) == (6, 6)
    assert ur5.joint_names[0] == "shoulder_pan_joint" and ur5.joint_names[-1] == "wrist_3_joint"
    assert "example-robot-data" in str(ur5.urdf_path)
    np.testing.assert_array_equal(ur5.effort_limit, [150, 150, 150, 28, 28, 28])
    mesh_root = ur5.package_dirs[-1]
    assert (mesh_root / "example-robot-data" / "robots" / "ur_description" / "meshes").is_dir()
    np.testing.assert_array_equal(ur5.home, [0.0, -1.2, 1.4, -1.8, -1.57, 0.0])


def test_fixture_is_loaded_by_name_and_by_path(fixture_robot):
    by_path = adsmc.load_robot(bundled_dir("urdf") / "paper_2dof.urdf")
    by_file = adsmc.load_robot(bundled_dir("robots") / "paper_2dof.toml")
    q = np.array([0.3, -0.7])
    for robot in (by_path, by_file):
        np.testing.assert_array_equal(robot.mass_matrix(q), fixture_robot.mass_matrix(q))
    assert by_path.name == "paper_2dof" and by_file.name == "paper_2dof"


def test_urdf_with_continuous_prismatic_joints_and_branches(tree_robot):
    assert (tree_robot.nq, tree_robot.nv) == (6, 4)
    parents = [tree_robot.model.parents[j] for j in range(1, tree_robot.model.njoints)]
    assert parents == [0, 1, 2, 1]  # wrist hangs off the trunk: a tree, not a chain


def test_package_dirs_are_kept_first(tmp_path):
    robot = adsmc.load_robot(TREE_URDF, package_dirs=[tmp_path])
    assert robot.package_dirs[0] == tmp_path.resolve()
    assert robot.package_dirs[-1] == TREE_URDF.parent.resolve()


def test_user_adds_a_robot_with_one_file(tmp_path):
    shutil.copy(TREE_URDF, tmp_path / "tree.urdf")
    robot_file = write(
        tmp_path,
        "tree.toml",
        'name = "tree"\ndescription = "a test tree"\n[model]\nurdf = "tree.urdf"\n'
        "[defaults]\nhome = [1.0, 0.0, 0.5, 0.1, 1.0, 0.0]\n",
    )
    robot = adsmc.load_robot(robot_file)
    assert robot.name == "tree" and robot.description == "a test tree"
    assert robot.urdf_path == (tmp_path / "tree.urdf").resolve()
    np.testing.assert_array_equal(robot.home, [1.0, 0.0, 0.5, 0.1, 1.0, 0.0])


def mesh_package(tmp_path, package: str):
    """A URDF at ``tmp_path/<package>/urdf/arm.urdf`` whose link is drawn by a mesh of
    UR5's, named ``package://<package>/meshes/base.dae``."""
    ur5_meshes = adsmc.load_robot("ur5").urdf_path.parents[1] / "meshes" / "ur5" / "visual"
    (tmp_path / package / "meshes").mkdir(parents=True)
    (tmp_path / package / "urdf").mkdir()
    shutil.copy(ur5_meshes / "base.dae", tmp_path / package / "meshes" / "base.dae")
    visual = f'<visual><geometry><mesh filename="package://{package}/meshes/base.dae"/></geometry></visual>'
    return write(tmp_path / package / "urdf", "arm.urdf",
                 f'<robot name="r"><link name="a"/><link name="b">{INERTIAL}{visual}</link><joint name="j1" type="revolute">'
                 f'<parent link="a"/><child link="b"/><axis xyz="0 0 1"/>{LIMIT}</joint></robot>')


def test_the_meshes_of_a_urdf_loaded_by_path_are_found_above_it(tmp_path):
    from adsmc.viz.scene import mesh_files

    urdf = mesh_package(tmp_path, "my_arm")
    robot = adsmc.load_robot(urdf)
    assert robot.package_dirs == (urdf.parent, tmp_path)
    assert [path for _, path in mesh_files(robot)] == [str(tmp_path / "my_arm" / "meshes" / "base.dae")]
    # an example-robot-data URDF by path, as a user finds it in the installed package
    ur5 = adsmc.load_robot(adsmc.load_robot("ur5").urdf_path)
    assert ur5.package_dirs[-1].name == "share" and len(mesh_files(ur5)) == 7


def test_a_package_dir_that_is_no_folder_is_refused(tmp_path):
    for given, why in ((tmp_path / "nope", "not found"), (TREE_URDF, "a file")):
        with pytest.raises(adsmc.InputError) as caught:
            adsmc.load_robot(TREE_URDF, package_dirs=[given])
        assert str(caught.value) == f"package_dirs entry must be a folder, got {str(given)!r} ({why})"
    result = run_cli("run", TREE_URDF, "--package-dir", tmp_path / "nope")
    assert result.returncode == 2 and result.stderr.startswith("adsmc: error: package_dirs entry must be a folder, got ")


def test_package_dir_finds_meshes_the_urdf_does_not_say_where(tmp_path):
    urdf = mesh_package(tmp_path / "elsewhere", "my_arm")
    moved = tmp_path / "arm.urdf"
    urdf.rename(moved)  # no folder my_arm above it now
    page = tmp_path / "arm.html"
    result = run_cli("run", moved, "--controller", "ctc", "--duration", "0.05", "--html", page)
    assert result.returncode == 2 and result.stderr.startswith("adsmc: error: cannot read the visual geometry of 'arm'")
    result = run_cli("run", moved, "--controller", "ctc", "--duration", "0.05", "--html", page,
                     "--package-dir", tmp_path / "elsewhere")
    assert result.returncode == 0, result.stderr
    assert page.stat().st_size > 10_000  # the mesh is in the page


def test_locked_joints_leave_the_free_joints_dynamics_of_the_full_robot(tree_robot, rng):
    """With slide and wrist locked, M and C v + G of the reduced robot are the full robot's
    restricted to yaw and shoulder, at the locked positions with their velocity 0."""
    robot = adsmc.load_robot(TREE_URDF, locked_joints={"slide": 0.15, "wrist": 2.0})
    assert robot.joint_names == ("yaw", "shoulder") and (robot.nq, robot.nv) == (3, 2)
    assert robot.locked_joints == {"slide": 0.15, "wrist": 2.0}
    for _ in range(20):
        yaw, shoulder, v = rng.uniform(-np.pi, np.pi), rng.uniform(-2, 2), rng.normal(size=2)
        q = np.array([np.cos(yaw), np.sin(yaw), shoulder])
        q_full = np.concatenate([q, [0.15, np.cos(2.0), np.sin(2.0)]])
        v_full = np.concatenate([v, [0.0, 0.0]])
        np.testing.assert_allclose(robot.mass_matrix(q), tree_robot.mass_matrix(q_full)[:2, :2], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(robot.nonlinear_effects(q, v), tree_robot.nonlinear_effects(q_full, v_full)[:2],
                                   rtol=1e-12, atol=1e-12)


def robot_file_locking(tmp_path, name: str, locked: str) -> Path:
    """A robot file of the bundled robot ``name``'s model with ``[model] locked_joints = locked``."""
    bundled = (bundled_dir("robots") / f"{name}.toml").read_text()
    path = tmp_path / f"{name}_locked.toml"
    path.write_text(bundled.replace('name = "ur5"', 'name = "ur5_locked"').replace("[model]\n", f"[model]\nlocked_joints = {locked}\n"))
    return path


def test_a_locked_ur5_wrist_tracks_and_is_drawn_whole(tmp_path):
    from adsmc.viz.scene import visual_model

    robot = adsmc.load_robot("ur5", locked_joints=["wrist_3_joint"])  # at home, 0 rad
    assert robot.nv == 5 and robot.locked_joints == {"wrist_3_joint": 0.0}
    np.testing.assert_array_equal(robot.home, [0.0, -1.2, 1.4, -1.8, -1.57])
    result = adsmc.simulate(robot, adsmc.ADSMC(robot), adsmc.Sinusoid(robot.home, 0.2, 0.5), 2.0)
    assert result.metrics(after=1.0)["max_error"].max() < 1e-3
    assert len(visual_model(robot).geometryObjects) == 7  # the locked wrist's link is still there
    described = run_cli("robots", robot_file_locking(tmp_path, "ur5", '["wrist_3_joint"]'), "--json", tmp_path / "r.json")
    assert "\n  locked: wrist_3_joint at 0\n" in described.stdout
    assert json.loads((tmp_path / "r.json").read_text())["robots"][0]["locked_joints"] == {"wrist_3_joint": 0.0}


def test_a_robot_file_locks_joints_and_names_itself_in_errors(tmp_path):
    shutil.copy(TREE_URDF, tmp_path / "tree.urdf")
    text = 'name = "tree"\ndescription = "d"\n[model]\nurdf = "tree.urdf"\nlocked_joints = LOCKED\n[scenario]\namplitude = [0.1, 0.2]\n'
    robot = adsmc.load_robot(write(tmp_path, "tree.toml", text.replace("LOCKED", '["wrist", "slide"]')))
    assert robot.joint_names == ("yaw", "shoulder") and robot.locked_joints == {"wrist": 0.0, "slide": 0.05}
    adsmc.robot_scenario(robot)  # the per-joint amplitude is the two free joints'
    table = write(tmp_path, "table.toml", text.replace("LOCKED", "{ slide = 0.2 }"))
    assert adsmc.load_robot(table).locked_joints == {"slide": 0.2}
    assert adsmc.load_robot(table, locked_joints={"slide": -0.1, "wrist": 1.0}).locked_joints == {"slide": -0.1, "wrist": 1.0}
    twice = write(tmp_path, "twice.toml", text.replace("LOCKED", '["slide", "slide"]'))
    with pytest.raises(adsmc.RobotFileError) as caught:
        adsmc.load_robot(twice, locked_joints=["wrist"])  # the file's own mistake, named as such
    assert str(caught.value) == f"{twice}: key 'model.locked_joints' must name each joint once, got ['slide', 'slide']"
    with pytest.raises(adsmc.InputError) as caught:
        adsmc.load_robot(table, locked_joints=["yaw", "shoulder", "wrist"])
    assert str(caught.value) == "locked_joints and the robot file's must leave at least one joint of tree free, got all of them"
    bad = write(tmp_path, "bad.toml", text.replace("LOCKED", '["elbow"]'))
    with pytest.raises(adsmc.RobotFileError) as caught:
        adsmc.load_robot(bad)
    assert str(caught.value) == f"{bad}: key 'model.locked_joints' must name joints of tree (yaw, shoulder, slide, wrist), got 'elbow'"
    typed = write(tmp_path, "typed.toml", text.replace("LOCKED", "{ slide = true }"))
    with pytest.raises(adsmc.RobotFileError) as caught:
        adsmc.load_robot(typed)
    assert str(caught.value) == f"{typed}: key 'model.locked_joints.slide' must be a finite number [rad or m], got True"


@pytest.mark.parametrize("locked, message", [
    (["nope"], "locked_joints must name joints of tree_arm (yaw, shoulder, slide, wrist), got 'nope'"),
    (["slide", "slide"], "locked_joints must name each joint once, got ['slide', 'slide']"),
    ({"slide": 0.5}, "locked_joints['slide'] must be within the joint's limits [-0.1, 0.2], got 0.5"),
    ({"slide": float("nan")}, "locked_joints['slide'] must be a finite number [rad or m], got nan"),
    ({"wrist": "0"}, "locked_joints['wrist'] must be a finite number [rad or m], got '0'"),
    (["yaw", "shoulder", "slide", "wrist"], "locked_joints must leave at least one joint of tree_arm free, got all of them"),
    ("slide", "locked_joints must be a list of joint names or a dict of joint name to position, got 'slide'"),
    ([3], "locked_joints must name joints of tree_arm (yaw, shoulder, slide, wrist), got 3"),
])
def test_bad_locked_joints_are_refused(locked, message):
    with pytest.raises(adsmc.InputError) as caught:
        adsmc.load_robot(TREE_URDF, locked_joints=locked)
    assert str(caught.value) == message


def test_mujoco_steps_a_urdf_with_its_locked_joints_fixed_where_they_are_locked(tree_robot, rng):
    """MuJoCo's M and bias forces of the tree with its slide and a continuous joint locked
    equal the reduced model's; an MJCF's joints are not locked, so it is refused."""
    pytest.importorskip("mujoco")
    from adsmc.robots.mujoco_bridge import dynamics_difference

    for robot in (adsmc.load_robot(TREE_URDF, locked_joints={"slide": 0.15, "wrist": 2.0, "yaw": -1.0}),
                  adsmc.load_robot("ur5", locked_joints={"wrist_1_joint": -1.5})):
        plant = adsmc.MuJoCoPlant(robot)
        assert plant.model.nv == robot.nv
        assert dynamics_difference(robot, plant.model, plant.layout, states=200) < 1e-12
    ur5 = robot
    reference = adsmc.Sinusoid(ur5.home, 0.2, 0.5)
    runs = [adsmc.simulate(ur5, adsmc.ADSMC(ur5), reference, 1.0, plant=plant) for plant in (None, adsmc.MuJoCoPlant(ur5))]
    assert np.abs(runs[0].q - runs[1].q).max() < 1e-8  # the same closed loop on either engine
    arm = adsmc.load_robot("mjcf_arm", locked_joints=["tool_slide"])
    assert arm.mujoco["armature"] == [0.01, 0.01, 0.005]  # the file's four values, the slide's dropped
    assert adsmc.robot_scenario(arm).reference.nv == 3
    with pytest.raises(adsmc.InputError) as caught:
        adsmc.MuJoCoPlant(arm)
    assert str(caught.value) == ("robot 'mjcf_arm' has locked joints (tool_slide); an MJCF's joints cannot be locked for MuJoCo "
                                 "yet (a URDF's can): use the Pinocchio plant")


def test_a_gripper_whose_joint_and_link_share_a_name_is_locked(tmp_path):
    """example-robot-data's so100 names a joint and a link "gripper", which stops
    Pinocchio's buildReducedModel; its jaw is locked all the same, and drawn whole."""
    from example_robot_data.utils import getModelPath

    from adsmc.viz.scene import visual_model

    path = Path(getModelPath("so_arm_description/urdf/so100.urdf")) / "so_arm_description/urdf/so100.urdf"
    full = adsmc.load_robot(path)
    robot = adsmc.load_robot(path, locked_joints={"gripper": 0.3})
    assert robot.joint_names == full.joint_names[:5]
    q = full.home.copy()
    q[5] = 0.3
    np.testing.assert_allclose(robot.mass_matrix(q[:5]), full.mass_matrix(q)[:5, :5], rtol=1e-12, atol=1e-15)
    assert [frame.name for frame in robot.model.frames].count("gripper") == 2  # the names given back
    assert len(visual_model(robot).geometryObjects) == len(visual_model(full).geometryObjects)
