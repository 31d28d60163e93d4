"""The adsmc command (adsmc.cli): real subprocesses of the installed console script."""

import json
import subprocess
import sys
from pathlib import Path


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


def test_module_entry_point_matches_the_console_script():
    result = subprocess.run([sys.executable, "-m", "adsmc.cli", "robots", "paper_2dof"], capture_output=True, text=True)
    assert result.returncode == 0 and result.stdout.startswith("paper_2dof: ")


def test_paper_prints_table2_beside_the_papers_values_and_writes_every_number(tmp_path):
    out = tmp_path / "paper.json"
    result = subprocess.run([sys.executable, "-m", "adsmc.cli", "paper", "--json", str(out)], cwd=tmp_path,
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    document = json.loads(out.read_text())
    runs = {(run["model"], run["controller"]): run for run in document["runs"]}
    assert set(runs) == {(m, c) for m in ("PaperTwoDof", "paper_2dof") for c in ("adsmc", "smc")}
    for (model, controller), run in runs.items():
        for key in ("rmse", "mse", "settling_time", "rmse_transient", "rmse_steady"):
            assert len(run[key]) == 2
        for joint in range(2):  # every number in the JSON is the one printed
            assert f"{run['rmse'][joint]:.4g}" in result.stdout
    assert all(runs[m, "adsmc"]["rmse"][j] < runs[m, "smc"]["rmse"][j] for m in ("PaperTwoDof", "paper_2dof") for j in range(2))
    assert "desired trajectory q_d(t) = (sin t, sin t) rad" in result.stdout
    outputs = sorted(p.name for p in (tmp_path / "adsmc-paper").iterdir())
    runs = ["PaperTwoDof_adsmc", "PaperTwoDof_smc", "paper_2dof_adsmc", "paper_2dof_smc"]
    assert outputs == sorted(f"{run}.{kind}" for run in runs for kind in ("html", "png"))
    page = (tmp_path / "adsmc-paper" / "PaperTwoDof_adsmc.html").read_text()
    assert "<title>ADSMC on PaperTwoDof</title>" in page


def test_run_compares_the_controllers_on_a_robot_files_scenario(tmp_path):
    out = tmp_path / "run.json"
    result = run("run", "ur5", "--duration", "0.3", "--json", str(out))
    assert result.returncode == 0, result.stderr
    assert "2 kg payload at tool0" in result.stdout and "torque limits from the URDF" in result.stdout
    document = json.loads(out.read_text())
    assert [r["controller"] for r in document["runs"]] == ["adsmc", "smc", "ctc"]
    assert all(len(r["rmse"]) == 6 for r in document["runs"])
