"""Loading robots (adsmc.robots.load): bundled names, robot files, URDFs, and every bad case."""

import shutil

import numpy as np

import adsmc
from adsmc.robots import bundled_dir

from conftest import TREE_URDF

INERTIAL = '<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>'
LIMIT = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_bundled_robots_are_listed_and_load():
    assert adsmc.bundled_robots() == ("mjcf_arm", "paper_2dof", "ur5")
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
