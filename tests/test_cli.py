"""The adsmc command (adsmc.cli): in this process for the quick suite, and as the installed
console script (slow: a real subprocess)."""

import json
import subprocess
import re
import sys
from pathlib import Path

import numpy as np
import pytest

import adsmc

from conftest import TREE_URDF, run_cli, run_script


def test_robots_describes_every_bundled_robot():
    result = run_cli("robots")
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("PaperTwoDof: ") and "\n\nmjcf_arm: Hand-written 4-joint MJCF arm" in result.stdout
    assert f"\n  mjcf: {adsmc.load_robot('mjcf_arm').mjcf_path}\n" in result.stdout
    assert "\npaper_2dof: " in result.stdout and "\nur5: Universal Robots UR5" in result.stdout
    assert "shoulder_pan_joint" in result.stdout and "base_yaw" in result.stdout
    assert "| a5 | 2.05 | 0.15 |" in result.stdout  # the fixture against Table 1


def test_robots_json_holds_every_printed_number(tmp_path):
    out = tmp_path / "robots.json"
    result = run_cli("robots", "ur5", "--json", out)
    assert result.returncode == 0, result.stderr
    data = json.loads(out.read_text())
    (ur5,) = data["robots"]
    assert ur5["name"] == "ur5" and ur5["nq"] == 6
    assert [j["effort_limit"] for j in ur5["joints"]] == [150, 150, 150, 28, 28, 28]
    assert not list(tmp_path.glob(".*.tmp"))


def test_robots_json_is_strict_json_with_the_fixtures_table(tmp_path):
    """No bare Infinity or NaN (JSON has none): an infinite limit is the text "inf"; the
    fixture's eq. (28) table printed is in the JSON too."""
    out = tmp_path / "robots.json"
    result = run_cli("robots", "PaperTwoDof", "paper_2dof", "--json", out)
    assert result.returncode == 0, result.stderr

    def refuse(constant):
        raise AssertionError(f"bare {constant} in the JSON")

    paper, fixture = json.loads(out.read_text(), parse_constant=refuse)["robots"]
    assert paper["joints"][0]["velocity_limit"] == "inf" and paper["joints"][0]["lower"] is None
    assert [row["parameter"] for row in fixture["eq28"]] == [f"a{i}" for i in range(1, 9)]
    for row in fixture["eq28"]:
        assert (f"| {row['parameter']} | {row['table1'] * 1e3:.2f} | {row['half_width'] * 1e3:.2f} | {row['a_hat'] * 1e3:.4f} | "
                f"{row['deviation']:+.2f} |") in result.stdout


def test_robots_accepts_a_urdf_path(tmp_path):
    out = tmp_path / "tree.json"
    result = run_cli("robots", TREE_URDF, "--json", out)
    assert result.returncode == 0, result.stderr
    assert "nq = 6, nv = 4" in result.stdout
    joints = json.loads(out.read_text())["robots"][0]["joints"]
    assert [(j["name"], j["lower"], j["upper"]) for j in joints] == [
        ("yaw", None, None), ("shoulder", -2.0, 2.0), ("slide", -0.1, 0.2), ("wrist", None, None)
    ]


def paper_json(result, out) -> dict:
    assert result.returncode == 0, result.stderr
    document = json.loads(out.read_text())
    runs = {(run["model"], run["controller"]): run for run in document["runs"]}
    assert set(runs) == {(m, c) for m in ("PaperTwoDof", "paper_2dof") for c in ("adsmc", "smc")}
    for run in runs.values():
        for key in ("rmse", "mse", "settling_time", "rmse_transient", "rmse_steady"):
            assert len(run[key]) == 2
        assert run["joints"] == ["base_yaw", "elbow"]
        lines = [line.split() for line in result.stdout.splitlines() if line.startswith(f"{run['model']} ")]
        for joint in range(2):  # every number printed is in the JSON: RMSE, MSE, ... and the estimate
            printed = next(line for line in lines if line[1] == run["controller"] and line[2] == str(joint + 1))
            assert printed[5] == f"{run['rmse'][joint]:.4g}" and printed[-1] == f"{run['estimate'][joint]:.3g}"
            assert printed[3] == ("never" if run["settling_time"][joint] == "inf" else f"{run['settling_time'][joint]:.4g}")
    assert all(runs[m, "adsmc"]["rmse"][j] < runs[m, "smc"]["rmse"][j] for m in ("PaperTwoDof", "paper_2dof") for j in range(2))
    assert "desired trajectory q_d(t) = (sin t, sin t) rad" in result.stdout
    return runs


def test_paper_prints_table2_and_writes_every_printed_number(tmp_path):
    out = tmp_path / "paper.json"
    result = run_cli("paper", "--duration", "2", "--no-figures", "--no-html", "--json", out, cwd=tmp_path)
    paper_json(result, out)
    said = "run length 2 s, controller at 1 kHz with zero-order hold, plant stepped by Pinocchio"  # what was run
    assert said in result.stdout and json.loads(out.read_text())["choices"][1].startswith(said)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["paper.json"]


@pytest.mark.slow
def test_the_console_script_reproduces_the_papers_study_with_its_outputs(tmp_path):
    out = tmp_path / "paper.json"
    runs = paper_json(run_script("paper", "--json", out, cwd=tmp_path), out)
    assert runs["PaperTwoDof", "adsmc"]["rmse"] == pytest.approx([0.00207, 0.00495], rel=0.01)  # the README's table
    outputs = sorted(p.name for p in (tmp_path / "adsmc-paper").iterdir())
    names = ["PaperTwoDof_adsmc", "PaperTwoDof_smc", "paper_2dof_adsmc", "paper_2dof_smc"]
    assert outputs == sorted([f"{name}.{kind}" for name in names for kind in ("html", "png")]
                             + ["PaperTwoDof_comparison.png", "paper_2dof_comparison.png"])
    page = (tmp_path / "adsmc-paper" / "PaperTwoDof_adsmc.html").read_text()
    assert "<title>ADSMC on PaperTwoDof</title>" in page


def test_run_compares_the_controllers_on_a_robot_files_scenario(tmp_path):
    out = tmp_path / "run.json"
    result = run_cli("run", "ur5", "--duration", "0.3", "--json", out)
    assert result.returncode == 0, result.stderr
    assert "2 kg payload at tool0" in result.stdout and "torque limits from the URDF" in result.stdout
    assert f"\nsmc's gains from {adsmc.load_robot('ur5').robot_file}: c = 40.0, kappa = 200.0\n" in result.stdout
    document = json.loads(out.read_text())
    assert [r["controller"] for r in document["runs"]] == ["adsmc", "smc", "ctc"]
    assert all(len(r["rmse"]) == 6 for r in document["runs"])
    assert document["joints"][0] == "shoulder_pan_joint" and document["duration"] == 0.3
    assert document["units"][0] == {"position": "rad", "effort": "N·m"}
    printed = {tuple(line.split()[:2]): line.split() for line in result.stdout.splitlines()[2:]}
    for run in document["runs"]:  # every printed number is in the JSON
        for j, joint in enumerate(document["joints"]):
            line = printed[run["controller"], joint]
            assert line[2:4] == [f"{run['rmse'][j]:.4g}", f"{run['max_error'][j]:.4g}"]
            assert line[4] == ("never" if run["settling_time"][j] == "inf" else f"{run['settling_time'][j]:.3g}")
            assert line[5:7] == [f"{run['rms_torque'][j]:.4g}", f"{run['chattering'][j]:.4g}"]


@pytest.mark.slow
def test_module_entry_point_matches_the_console_script():
    module = subprocess.run([sys.executable, "-m", "adsmc.cli", "robots", "paper_2dof"], capture_output=True, text=True)
    script = run_script("robots", "paper_2dof")
    assert module.returncode == script.returncode == 0 and module.stdout == script.stdout
    assert module.stdout.startswith("paper_2dof: ")


def test_version_is_the_packages():
    result = run_cli("--version")
    assert result.returncode == 0 and result.stdout == f"adsmc {adsmc.__version__}\n"
    project = (Path(__file__).parents[1] / "pyproject.toml").read_text()
    assert re.search(r'^version = "([^"]+)"$', project, re.MULTILINE).group(1) == adsmc.__version__


def test_gains_are_set_from_the_command_line_and_recorded(tmp_path):
    out = tmp_path / "run.json"
    result = run_cli("run", "paper_2dof", "--duration", 0.2, "--gain", "adsmc.delta=20", "--gain", "smc.c=8",
                     "--gain", "adsmc.delta=25", "--json", out)  # the later of two wins
    assert result.returncode == 0, result.stderr
    runs = {run["controller"]: run for run in json.loads(out.read_text())["runs"]}
    assert runs["adsmc"]["gains"]["delta"] == [25.0, 25.0] and runs["adsmc"]["gains"]["epsilon"] == 10.0  # the rest: the paper's
    assert runs["smc"]["gains"]["c"] == [8.0, 8.0] and runs["ctc"]["gains"] == {"kp": [100.0, 100.0], "kd": [20.0, 20.0], "torque_limit": None}
    default = tmp_path / "default.json"
    assert run_cli("run", "paper_2dof", "--duration", 0.2, "--json", default).returncode == 0
    before = {run["controller"]: run for run in json.loads(default.read_text())["runs"]}
    assert before["smc"]["rmse"] != runs["smc"]["rmse"] and before["ctc"]["rmse"] == runs["ctc"]["rmse"]


def test_the_paper_study_takes_gains_and_records_them(tmp_path):
    out = tmp_path / "paper.json"
    result = run_cli("paper", "--duration", 0.2, "--no-figures", "--no-html", "--gain", "smc.kappa=9", "--json", out)
    assert result.returncode == 0, result.stderr
    rows = json.loads(out.read_text())["runs"]
    assert len(rows) == 4 and all(row["gains"]["kappa"] == [9.0, 9.0] for row in rows if row["controller"] == "smc")
    assert all(row["gains"]["f_half"][0] > 0 for row in rows if row["controller"] == "smc")  # the paper scenario's own
    estimates = {row["controller"]: row["estimate"] for row in rows}
    assert estimates["smc"] == pytest.approx([0.1 / 4 / 2**0.5, 0.05 / 4 / 2**0.5])  # c = 4: kappa does not enter
    result = run_cli("paper", "--duration", 0.2, "--no-figures", "--no-html", "--gain", "smc.c=8", "--json", out)
    rows = json.loads(out.read_text())["runs"]
    assert [row["estimate"] for row in rows if row["controller"] == "smc"][0] == pytest.approx([0.1 / 8 / 2**0.5, 0.05 / 8 / 2**0.5])


def test_json_writes_never_as_the_csv_does():
    """A settling time never reached, and a metric that does not apply, are the text the
    CSV holds: "inf" and "nan" (JSON has no such numbers); float() reads them back."""
    from adsmc.io import json_ready

    document = json.loads(json.dumps(json_ready({"settling_time": np.array([0.5, np.inf]), "observer": [np.nan, -np.inf]}),
                                     allow_nan=False))
    assert document == {"settling_time": [0.5, "inf"], "observer": ["nan", "-inf"]}
    assert [float(x) for x in document["settling_time"]] == [0.5, np.inf]


def test_a_sweep_takes_gains_as_constants_of_its_study(tmp_path):
    out = tmp_path / "s.csv"
    result = run_cli("sweep", "paper_2dof", "--samples", 1, "--duration", 0.1, "--gain", "adsmc.delta=20", "--out", out,
                     "--workers", 1)
    assert result.returncode == 0, result.stderr
    metadata = json.loads(Path(f"{out}.json").read_text())  # the table's metadata, beside it
    assert metadata["study"]["gains"]["adsmc"]["delta"] == 20.0
    assert metadata["gains"]["adsmc"]["delta"] == [20.0, 20.0]  # the gain the runs had
    study = tmp_path / "study.toml"
    study.write_text('robot = "paper_2dof"\nduration = 0.1\n[parameters]\n"adsmc.delta" = 20\n')
    assert adsmc.Study.from_file(study).parameters == {"adsmc.delta": [20.0, 20.0]}  # a number is a constant


def test_one_robot_naming_across_the_commands(tmp_path):
    """PaperTwoDof, the name a sweep takes for eq. (28), is a robot for run and robots too:
    run gives it the paper's scenario, and draws it on the fixture's geometry."""
    out = tmp_path / "run.json"
    result = run_cli("run", "PaperTwoDof", "--duration", 0.5, "--controller", "adsmc", "--json", out, "--html", tmp_path / "p.html")
    assert result.returncode == 0, result.stderr
    assert "the paper's d1 (mismatched) and d2 (matched)" in result.stdout.splitlines()[0]
    assert json.loads(out.read_text())["joints"] == ["base_yaw", "elbow"]
    assert (tmp_path / "p.html").stat().st_size > 0
    described = run_cli("robots", "PaperTwoDof", "--json", tmp_path / "robots.json")
    assert described.returncode == 0, described.stderr
    assert described.stdout.startswith("PaperTwoDof: the paper's 2-DOF arm as eq. (28) in closed form")
    (info,) = json.loads((tmp_path / "robots.json").read_text())["robots"]
    assert info["total_mass"] is None and [j["type"] for j in info["joints"]] == ["eq. (28)", "eq. (28)"]
    np.testing.assert_allclose(info["mass_matrix_eigenvalues_at_home"], np.linalg.eigvalsh(adsmc.PaperTwoDof().mass_matrix([0, 0])))
    fixture = adsmc.load_robot("paper_2dof").urdf_path  # PaperTwoDof is drawn from it: no output may be it
    overwrite = run_cli("run", "PaperTwoDof", "--duration", 0.1, "--controller", "adsmc", "--html", fixture)
    assert overwrite.returncode == 2 and f"would overwrite the URDF of paper_2dof {fixture}" in overwrite.stderr
    listed = run_cli("robots")
    assert listed.stdout.startswith("PaperTwoDof: ") and "\nur5: " in listed.stdout
    unknown = run_cli("run", "PaperTwoDOF")
    assert unknown.returncode == 2 and unknown.stderr.startswith(
        "adsmc: error: unknown robot 'PaperTwoDOF': expected PaperTwoDof (eq. (28) in closed form), a bundled name (mjcf_arm, ")


@pytest.mark.slow
def test_view_plays_one_run_and_computes_only_that_one(tmp_path):
    refused = run_cli("run", "paper_2dof", "--view", "--controller", "all")
    assert refused.returncode == 2 and refused.stderr == (
        "adsmc: error: --view plays one run: choose it with --controller NAME (default with --view: adsmc)\n")
    process = subprocess.Popen([str(Path(sys.executable).with_name("adsmc")), "run", "paper_2dof", "--view", "--duration", "0.2"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        lines = []
        while not lines or "waiting for a browser" not in lines[-1]:
            line = process.stdout.readline()
            assert line, process.stderr.read()
            lines.append(line)
    finally:
        process.terminate()
        process.wait(timeout=60)
    rows = [line.split()[:2] for line in lines[2:] if not line.startswith(("playing", "adsmc viewer"))]
    assert rows == [["adsmc", "base_yaw"], ["adsmc", "elbow"]]  # one run, the one shown
    assert any(line.startswith("playing the adsmc run live") for line in lines)


def test_every_command_and_option_says_what_it_does_and_its_default():
    import argparse

    from adsmc.cli import _parser

    (commands,) = [action for action in _parser()._actions if isinstance(action, argparse._SubParsersAction)]
    assert {action.dest: bool(action.help) for action in commands._choices_actions} == dict.fromkeys(commands.choices, True)
    for name, command in commands.choices.items():
        for action in command._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            assert action.help, (name, action.dest)
            optional = action.option_strings and not action.required and not isinstance(action, argparse._StoreTrueAction)
            assert not optional or "default" in action.help, (name, action.option_strings)
    assert run_cli("run", "--help").stdout.count("default") >= 8


def test_what_the_command_wrote_is_said_on_one_line_escaped(tmp_path):
    odd = tmp_path / "e\x1b[31mx\nnew.json"
    result = run_cli("robots", "paper_2dof", "--json", odd)
    assert result.returncode == 0 and odd.exists()
    assert result.stdout.splitlines()[-1] == f"wrote {tmp_path}/e\\x1b[31mx\\nnew.json" and "\x1b" not in result.stdout


def test_the_papers_output_folder_is_said_on_one_line_escaped(tmp_path):
    odd = tmp_path / "p\x1b[31m\nout"
    result = run_cli("paper", "--duration", 0.2, "--no-figures", "--out", odd)
    assert result.returncode == 0 and (odd / "PaperTwoDof_adsmc.html").exists()
    assert result.stdout.splitlines()[-1] == f"HTML playback: {tmp_path}/p\\x1b[31m\\nout/" and "\x1b" not in result.stdout


@pytest.mark.slow  # three runs of the command, with figures and pages
def test_a_run_that_fails_does_not_hide_the_others(tmp_path):
    """CTC with kp = 1e9 diverges within milliseconds at 1 kHz; ADSMC's and SMC's rows,
    figures, pages and JSON are still written, what an earlier command wrote for CTC is
    removed, and the command ends in one line, exit 2."""
    out, figures = tmp_path / "run.json", tmp_path / "figs"
    command = ("run", "paper_2dof", "--duration", 0.3, "--json", out, "--out", figures, "--html", tmp_path / "page.html")
    assert run_cli(*command).returncode == 0
    result = run_cli(*command, "--gain", "ctc.kp=1e9")
    assert result.returncode == 2
    assert [line.split()[0] for line in result.stdout.splitlines()[2:6]] == ["adsmc", "adsmc", "smc", "smc"]
    assert "ctc " not in result.stdout
    [line] = result.stderr.splitlines()
    assert line.startswith("adsmc: error: ctc's run failed: the closed loop diverged at t = ")
    assert line.endswith(" (the results of adsmc, smc are above)")
    document = json.loads(out.read_text())
    assert [run["controller"] for run in document["runs"]] == ["adsmc", "smc"]
    [failed] = document["failed"]
    assert failed["controller"] == "ctc" and failed["error"].startswith("the closed loop diverged at t = ")
    assert sorted(path.name for path in figures.iterdir()) == [
        "paper_2dof_adsmc.png", "paper_2dof_comparison.png", "paper_2dof_smc.png"]
    assert sorted(path.name for path in tmp_path.glob("page_*.html")) == ["page_adsmc.html", "page_smc.html"]
    alone = run_cli(*command, "--gain", "ctc.kp=1e9", "--gain", "smc.c=1e9")  # one run left: no comparison either
    assert alone.returncode == 2 and alone.stderr.rstrip().endswith("(the results of adsmc are above)")
    assert sorted(path.name for path in figures.iterdir()) == ["paper_2dof_adsmc.png"]


def test_gains_are_checked_before_any_run(monkeypatch, capsys):
    from adsmc import cli
    from adsmc.sim.scenario import Scenario

    runs = []
    monkeypatch.setattr(Scenario, "run", lambda self, controller: runs.append(controller))
    assert cli.main(["run", "paper_2dof", "--duration", "0.2", "--gain", "ctc.kp=-1"]) == 2
    assert runs == [] and capsys.readouterr().err.startswith("adsmc: error: ")


def test_a_run_whose_every_controller_fails_writes_nothing(tmp_path):
    out = tmp_path / "run.json"
    result = run_cli("run", "paper_2dof", "--duration", 0.5, "--controller", "ctc", "--gain", "ctc.kp=1e9", "--json", out)
    assert result.returncode == 2 and result.stdout == "" and not out.exists()
    [line] = result.stderr.splitlines()
    assert line.startswith("adsmc: error: ctc's run failed: the closed loop diverged at t = ") and "above" not in line
