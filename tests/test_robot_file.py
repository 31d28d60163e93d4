"""Robot files (adsmc.robots.robot_file): the schema, and errors that name the key."""

import json
from pathlib import Path

import pytest

import adsmc
from adsmc.robots import bundled_dir
from adsmc.robots import read_robot_file

from conftest import run_cli

VALID = 'name = "r"\ndescription = "a robot"\n[model]\nurdf = "r.urdf"\n'


def write(tmp_path, text):
    path = tmp_path / "r.toml"
    path.write_text(text)
    return path


def test_every_bundled_robot_file_is_valid_and_named_after_itself():
    files = sorted(bundled_dir("robots").glob("*.toml"))
    assert [f.stem for f in files] == ["mjcf_arm", "panda", "paper_2dof", "ur5"]
    for path in files:
        spec = read_robot_file(path)
        assert spec.name == path.stem
        assert [spec.urdf, spec.mjcf, spec.example_robot_data].count(None) == 2


def test_paths_are_resolved_relative_to_the_robot_file(tmp_path, monkeypatch):
    (tmp_path / "sub").mkdir()
    (tmp_path / "meshes").mkdir()
    path = tmp_path / "sub" / "r.toml"
    path.write_text(VALID + 'package_dirs = ["../meshes"]\n')
    monkeypatch.chdir(Path("/"))
    spec = read_robot_file(path)
    assert spec.urdf == tmp_path / "sub" / "r.urdf"
    assert spec.package_dirs == (tmp_path / "meshes",)


def gains_robot_file(tmp_path, gains: str) -> Path:
    """A robot file of the bundled fixture arm with the ``[gains...]`` tables ``gains``."""
    path = tmp_path / "arm.toml"
    path.write_text(f'name = "arm"\ndescription = "d"\n[model]\nurdf = "{bundled_dir("urdf") / "paper_2dof.urdf"}"\n'
                    f"[scenario]\nduration = 0.2\n{gains}")
    return path


def test_a_robot_files_gains_replace_the_papers_and_the_command_line_overrides_them(tmp_path):
    path = gains_robot_file(tmp_path, "[gains.smc]\nc = 10\nkappa = [20, 30]\n[gains.adsmc]\ndelta = 12\n")
    robot = adsmc.load_robot(path)
    assert robot.gains == {"smc": {"c": 10, "kappa": [20, 30]}, "adsmc": {"delta": 12}}
    scenario = adsmc.robot_scenario(robot)
    smc = scenario.controller("smc")
    assert smc.c.tolist() == [10, 10] and smc.kappa.tolist() == [20, 30] and smc.phi.tolist() == [0.5, 0.5]
    assert scenario.controller("adsmc").delta.tolist() == [12, 12]
    assert scenario.controller("ctc").kp.tolist() == [100, 100]  # no table: the defaults
    out = tmp_path / "run.json"
    result = run_cli("run", path, "--controller", "smc", "--gain", "smc.c=7", "--json", out)
    assert result.returncode == 0, result.stderr
    (run,) = json.loads(out.read_text())["runs"]
    assert run["gains"]["c"] == [7, 7] and run["gains"]["kappa"] == [20, 30]
    assert f"\nsmc's gains from {path}: kappa = [20, 30]\n" in result.stdout  # c is --gain's


@pytest.mark.parametrize("gains, message", [
    ("[gains.smc]\ncee = 10\n", "smc has no gain 'cee' (gains: c, kappa, phi, f_mid, f_half, boundary, torque_limit)"),
    ("[gains.pid]\nkp = 10\n", "there is no controller 'pid' (controllers: adsmc, smc, ctc)"),
    ("[gains.smc]\nc = -1\n", "c must be a number > 0 [1/s] or 2 of them (one per joint), got -1"),
    ("[gains.ctc]\nkp = [1, 2, 3]\n", "kp must be a number > 0 [1/s^2] or 2 of them (one per joint), got [1, 2, 3]"),
])
def test_a_bad_gain_in_a_robot_file_is_refused_naming_the_file(tmp_path, gains, message):
    path = gains_robot_file(tmp_path, gains)
    robot = adsmc.load_robot(path)
    with pytest.raises(adsmc.RobotFileError) as caught:
        adsmc.robot_scenario(robot)
    assert str(caught.value).startswith(f"{path}: table 'gains': {message}")
    result = run_cli("run", path)
    assert result.returncode == 2 and result.stderr.startswith(f"adsmc: error: {path}: table 'gains': ")
    assert len(result.stderr.splitlines()) == 1
