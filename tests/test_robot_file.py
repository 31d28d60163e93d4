"""Robot files (adsmc.robot_file): the schema, and errors that name the key."""

from pathlib import Path

import pytest

import adsmc
from adsmc.resources import bundled_dir
from adsmc.robot_file import read_robot_file

VALID = 'name = "r"\ndescription = "a robot"\n[model]\nurdf = "r.urdf"\n'


def write(tmp_path, text):
    path = tmp_path / "r.toml"
    path.write_text(text)
    return path


def test_every_bundled_robot_file_is_valid_and_named_after_itself():
    files = sorted(bundled_dir("robots").glob("*.toml"))
    assert [f.stem for f in files] == ["paper_2dof", "ur5"]
    for path in files:
        spec = read_robot_file(path)
        assert spec.name == path.stem
        assert (spec.urdf is None) != (spec.example_robot_data is None)


def test_paths_are_resolved_relative_to_the_robot_file(tmp_path, monkeypatch):
    (tmp_path / "sub").mkdir()
    path = tmp_path / "sub" / "r.toml"
    path.write_text(VALID + 'package_dirs = ["../meshes"]\n')
    monkeypatch.chdir(Path("/"))
    spec = read_robot_file(path)
    assert spec.urdf == tmp_path / "sub" / "r.urdf"
    assert spec.package_dirs == (tmp_path / "meshes",)


@pytest.mark.parametrize(
    "text, message",
    [
        ("colour = 3\n" + VALID, "unknown key 'colour' (expected one of: name, description, model, defaults, scenario, eq28)"),
        (VALID.replace("urdf =", "urfd ="),
         "unknown key 'model.urfd' (expected one of: urdf, example_robot_data, package_dirs)"),
        (VALID + "[defaults]\nhoem = [0.0]\n", "unknown key 'defaults.hoem' (expected one of: home)"),
        (VALID.replace('name = "r"', "name = 5"), "key 'name' must be a string, got int 5"),
        (VALID + "[defaults]\nhome = [0.0, \"up\"]\n", "key 'defaults.home' must be a list of finite numbers, got list [0.0, 'up']"),
        (VALID + "[defaults]\nhome = [nan]\n", "key 'defaults.home' must be a list of finite numbers, got list [nan]"),
        (VALID + "[defaults]\nhome = [true]\n", "key 'defaults.home' must be a list of finite numbers, got list [True]"),
        (VALID.replace('urdf = "r.urdf"', "urdf = [1]"), "key 'model.urdf' must be a string (a path relative to the robot file), got list [1]"),
        ("defaults = 1\n" + VALID, "key 'defaults' must be a table, got int 1"),
        (VALID.replace('description = "a robot"\n', ""), "missing required key 'description'"),
        ('name = "r"\ndescription = "d"\n', "missing required key 'model'"),
        (VALID + "[eq28]\ntable1 = [1, 2]\n", "key 'eq28.table1' must be a list of 8 finite numbers, got list [1, 2]"),
        (VALID + "[eq28]\ntable1 = [1, 2, 3, 4, 5, 6, 7, 8]\n", "missing required key 'eq28.table1_range'"),
        (VALID + 'example_robot_data = "x.urdf"\n',
         "table 'model' must have exactly one of 'urdf', 'example_robot_data', got ['urdf', 'example_robot_data']"),
        ('name = "r"\ndescription = "d"\n[model]\n', "table 'model' must have exactly one of 'urdf', 'example_robot_data', got neither"),
    ],
)
def test_schema_errors_name_the_key(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(adsmc.RobotFileError) as caught:
        read_robot_file(path)
    assert str(caught.value) == f"{path}: {message}"
    assert isinstance(caught.value, ValueError)


def test_invalid_toml_is_refused(tmp_path):
    path = write(tmp_path, 'name = "r\n')
    with pytest.raises(adsmc.RobotFileError) as caught:
        read_robot_file(path)
    assert str(caught.value).startswith(f"{path}: not valid TOML: ")


def test_missing_robot_file(tmp_path):
    with pytest.raises(adsmc.RobotNotFoundError) as caught:
        adsmc.load_robot(tmp_path / "none.toml")
    assert str(caught.value) == f"robot file not found: {tmp_path / 'none.toml'}"
    assert isinstance(caught.value, FileNotFoundError)
