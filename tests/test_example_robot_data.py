"""Every fixed-base robot of the installed example-robot-data is tried, and
docs/example-robot-data.md says what each one does: it loads and runs a short closed
loop on both plants, or it is refused with a message that names the construct. A row
the package no longer gives, or a robot the table lacks, fails."""

import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from example_robot_data import getModelPath
from example_robot_data.robots_loader import ROBOTS

import adsmc

TABLE = Path(__file__).resolve().parents[1] / "docs" / "example-robot-data.md"
ROW = re.compile(r"^\| `(?P<name>[^`]+)` \| `(?P<urdf>[^`]+)` \| (?P<joints>[^|]+) \| (?P<outcome>[^|]+) \| (?P<mujoco>[^|]+) \|$")


def table() -> dict:
    return {match["name"]: match.groupdict() for line in TABLE.read_text(encoding="utf-8").splitlines()
            if (match := ROW.match(line))}


FIXED_BASE = sorted(name for name, loader in ROBOTS.items() if not loader.free_flyer and loader.urdf_filename)


def test_the_table_has_every_fixed_base_robot_the_package_ships():
    assert sorted(table()) == FIXED_BASE


@pytest.mark.slow
@pytest.mark.parametrize("name", FIXED_BASE)
def test_each_robot_does_what_the_table_says(name):
    row, loader = table()[name], ROBOTS[name]
    subpath = f"{loader.path}/{loader.urdf_subpath}/{loader.urdf_filename}"
    assert row["urdf"] == subpath
    path = f"{getModelPath(subpath)}/{subpath}"
    if row["outcome"].startswith("refused: "):
        with pytest.raises(adsmc.ModelError) as caught:
            adsmc.load_robot(path)
        assert row["outcome"].removeprefix("refused: ").strip() in str(caught.value)
        return
    robot = adsmc.load_robot(path)
    joints = re.fullmatch(r"(\d+)(?: \(\+(\d+) mimic\))?", row["joints"])
    assert (robot.nv, len(robot.mimics)) == (int(joints[1]), int(joints[2] or 0))
    scenario = adsmc.robot_scenario(robot, 0.05)
    run = scenario.run(adsmc.ADSMC(robot))
    stated = float(re.search(r"RMSE (\S+) rad", row["outcome"])[1])
    assert run.metrics()["rmse"].max() == pytest.approx(stated, rel=0.05)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # MuJoCo says what it ignores of some files (equal limits)
        if row["mujoco"].startswith("refused: "):
            with pytest.raises(adsmc.InputError, match="MuJoCo reads"):
                scenario.stepped_by("mujoco").run(adsmc.ADSMC(robot))
            return
        on_mujoco = scenario.stepped_by("mujoco").run(adsmc.ADSMC(robot))
    agreement = float(re.search(r"agrees to (\S+) rad", row["mujoco"])[1])
    assert np.abs(on_mujoco.e - run.e).max() <= max(1.5 * agreement, 1e-15)


ARMS = {"panda": "panda", "talos_arm": f"{getModelPath('talos_data/robots/talos_left_arm.urdf')}/talos_data/robots/talos_left_arm.urdf",
        "baxter": f"{getModelPath('baxter_description/urdf/baxter.urdf')}/baxter_description/urdf/baxter.urdf"}


@pytest.mark.parametrize("arm", sorted(ARMS))
def test_the_arms_researchers_use_run_every_controller_on_both_plants_from_the_api(arm):
    robot = adsmc.load_robot(ARMS[arm])
    scenario = adsmc.robot_scenario(robot, 0.2)
    for name in ("adsmc", "smc", "ctc"):
        on_pinocchio = scenario.run(scenario.controller(name))
        on_mujoco = scenario.stepped_by("mujoco").run(scenario.controller(name))
        assert np.isfinite(on_pinocchio.metrics()["rmse"]).all() and on_mujoco.t[-1] == pytest.approx(0.2)


@pytest.mark.slow
@pytest.mark.parametrize("arm", sorted(ARMS))
@pytest.mark.parametrize("plant", ["pinocchio", "mujoco"])
def test_the_arms_researchers_use_run_every_controller_from_the_command_line(arm, plant, tmp_path):
    from conftest import run_script

    done = run_script("run", ARMS[arm], "--plant", plant, "--duration", 0.2, "--json", tmp_path / "r.json")
    assert done.returncode == 0, done.stderr
    import json

    runs = json.loads((tmp_path / "r.json").read_text())["runs"]
    assert [run["controller"] for run in runs] == ["adsmc", "smc", "ctc"]
