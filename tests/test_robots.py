"""Loading robots (adsmc.robots): bundled names, robot files, URDFs, and every bad case."""

import shutil

import numpy as np
import pytest

import adsmc
from adsmc.resources import bundled_dir

from conftest import TREE_URDF

INERTIAL = '<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>'
LIMIT = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_bundled_robots_are_listed_and_load():
    assert adsmc.bundled_robots() == ("paper_2dof", "ur5")
    for name in adsmc.bundled_robots():
        robot = adsmc.load_robot(name)
        assert robot.name == name
        assert robot.urdf_path.is_file()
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


def bad_urdf_cases(tmp_path):
    robot = '<robot name="r"><link name="a"/>{}</robot>'
    joint = '<joint name="{n}" type="{t}"><parent link="{p}"/><child link="{c}"/><axis xyz="0 0 1"/>' + LIMIT + "</joint>"
    return {
        "missing": (tmp_path / "missing.urdf", adsmc.RobotNotFoundError, "URDF file not found: {path}"),
        "empty": (write(tmp_path, "empty.urdf", "  \n"), adsmc.ModelError,
                  "{path}: empty file (expected a URDF <robot> document)"),
        "garbled": (write(tmp_path, "garbled.urdf", '<robot name="x"><link name="a"></robot>'), adsmc.ModelError,
                    "{path}: malformed XML: mismatched tag: line 1, column 33"),
        "not a robot": (write(tmp_path, "model.urdf", "<model/>"), adsmc.ModelError,
                        "{path}: root element is <model>, expected <robot>"),
        "floating": (
            write(tmp_path, "floating.urdf", robot.format(f'<link name="b">{INERTIAL}</link>'
                  + joint.format(n="free", t="floating", p="a", c="b"))),
            adsmc.ModelError,
            "{path}: joint 'free' is of type 'floating'; adsmc needs a fixed-base robot "
            "(joints of type revolute, continuous, prismatic or fixed)",
        ),
        "planar": (
            write(tmp_path, "planar.urdf", robot.format(f'<link name="b">{INERTIAL}</link>'
                  + joint.format(n="slab", t="planar", p="a", c="b"))),
            adsmc.ModelError,
            "{path}: joint 'slab' is of type 'planar'; adsmc needs a fixed-base robot "
            "(joints of type revolute, continuous, prismatic or fixed)",
        ),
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
            "or inertia (give every link a positive mass and inertia)",
        ),
        "non-numeric inertia": (
            write(tmp_path, "text.urdf", robot.format('<link name="b">' + INERTIAL.replace('ixx="0.1"', 'ixx="abc"')
                  + "</link>" + joint.format(n="j1", t="revolute", p="a", c="b"))),
            adsmc.ModelError,
            "{path}: link 'b': <inertia ixx=\"abc\"> must be 1 finite number",
        ),
        "bad axis": (
            write(tmp_path, "axis.urdf", robot.format(f'<link name="b">{INERTIAL}</link>'
                  + joint.format(n="j1", t="revolute", p="a", c="b").replace('xyz="0 0 1"', 'xyz="0 1"'))),
            adsmc.ModelError,
            "{path}: joint 'j1': <axis xyz=\"0 1\"> must be 3 finite numbers",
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
        "unknown robot 'ur55': expected a bundled name (paper_2dof, ur5), a path to a .urdf "
        "or a path to a robot file (.toml)"
    )
    assert isinstance(caught.value, LookupError)


def test_existing_file_of_another_kind_is_refused(tmp_path):
    path = write(tmp_path, "robot.sdf", "<sdf/>")
    with pytest.raises(adsmc.UnknownRobotError) as caught:
        adsmc.load_robot(path)
    assert str(caught.value) == f"cannot load {path.resolve()}: expected a .urdf or a robot file (.toml)"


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
