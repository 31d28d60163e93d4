"""The adsmc command (adsmc.cli): real subprocesses of the installed console script."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ADSMC = Path(sys.executable).with_name("adsmc")  # the console script of this environment


def run(*args, cwd=None):
    return subprocess.run([str(ADSMC), *args], capture_output=True, text=True, cwd=cwd, timeout=120)


def test_robots_describes_every_bundled_robot():
    result = run("robots")
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("paper_2dof: ")
    assert "\nur5: Universal Robots UR5" in result.stdout
    assert "shoulder_pan_joint" in result.stdout and "base_yaw" in result.stdout
    assert "| a5 | 2.05 | 0.15 |" in result.stdout  # the fixture against Table 1


def test_robots_json_holds_every_printed_number(tmp_path):
    out = tmp_path / "robots.json"
    result = run("robots", "ur5", "--json", str(out))
    assert result.returncode == 0, result.stderr
    data = json.loads(out.read_text())
    (ur5,) = data["robots"]
    assert ur5["name"] == "ur5" and ur5["nq"] == 6
    assert [j["effort_limit"] for j in ur5["joints"]] == [150, 150, 150, 28, 28, 28]
    assert not list(tmp_path.glob(".*.tmp"))


def test_robots_accepts_a_urdf_path(tmp_path):
    from conftest import TREE_URDF

    out = tmp_path / "tree.json"
    result = run("robots", str(TREE_URDF), "--json", str(out))
    assert result.returncode == 0, result.stderr
    assert "nq = 6, nv = 4" in result.stdout
    joints = json.loads(out.read_text())["robots"][0]["joints"]
    assert [(j["name"], j["lower"], j["upper"]) for j in joints] == [
        ("yaw", None, None), ("shoulder", -2.0, 2.0), ("slide", -0.1, 0.2), ("wrist", None, None)
    ]


@pytest.mark.parametrize(
    "args, message",
    [
        (["robots", "ur55"], "adsmc: error: unknown robot 'ur55': expected a bundled name (paper_2dof, ur5), "
         "a path to a .urdf or a path to a robot file (.toml)"),
        (["frobnicate"], "adsmc: error: argument command: invalid choice: 'frobnicate'"),
        (["robots", "--jsn"], "adsmc: error: unrecognized arguments: --jsn"),
        (["robots", "ur5", "--json", "/nonexistent-dir/out.json"],
         "adsmc: error: cannot write /nonexistent-dir/out.json: No such file or directory (/nonexistent-dir)"),
        ([], "adsmc: error: the following arguments are required: command"),
    ],
)
def test_bad_arguments_print_one_line_and_exit_2(args, message):
    """Our own messages are asserted whole; argparse's up to its version-dependent tail."""
    result = run(*args)
    assert result.returncode == 2
    assert result.stderr.startswith(message) and result.stderr.count("\n") == 1
    if not message.startswith(("adsmc: error: argument", "adsmc: error: unrecognized", "adsmc: error: the following")):
        assert result.stderr == message + "\n"
    assert "Traceback" not in result.stdout + result.stderr


def test_module_entry_point_matches_the_console_script():
    result = subprocess.run([sys.executable, "-m", "adsmc.cli", "robots", "paper_2dof"], capture_output=True, text=True)
    assert result.returncode == 0 and result.stdout.startswith("paper_2dof: ")
