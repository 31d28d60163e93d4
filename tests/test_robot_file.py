"""Robot files (adsmc.robots.robot_file): the schema, and errors that name the key."""

from pathlib import Path


from adsmc.robots import bundled_dir
from adsmc.robots import read_robot_file

VALID = 'name = "r"\ndescription = "a robot"\n[model]\nurdf = "r.urdf"\n'


def write(tmp_path, text):
    path = tmp_path / "r.toml"
    path.write_text(text)
    return path


def test_every_bundled_robot_file_is_valid_and_named_after_itself():
    files = sorted(bundled_dir("robots").glob("*.toml"))
    assert [f.stem for f in files] == ["mjcf_arm", "paper_2dof", "ur5"]
    for path in files:
        spec = read_robot_file(path)
        assert spec.name == path.stem
        assert [spec.urdf, spec.mjcf, spec.example_robot_data].count(None) == 2


def test_paths_are_resolved_relative_to_the_robot_file(tmp_path, monkeypatch):
    (tmp_path / "sub").mkdir()
    path = tmp_path / "sub" / "r.toml"
    path.write_text(VALID + 'package_dirs = ["../meshes"]\n')
    monkeypatch.chdir(Path("/"))
    spec = read_robot_file(path)
    assert spec.urdf == tmp_path / "sub" / "r.urdf"
    assert spec.package_dirs == (tmp_path / "meshes",)
