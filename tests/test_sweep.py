"""Monte Carlo studies (adsmc.studies.sweeps): the same table on any executor, failures recorded,
interrupted studies resumed, sampled parameters physically valid, bad studies refused."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import adsmc
from adsmc.paper import table1
from adsmc.studies.sweeps import Study, dask_executor, sweep
from adsmc.studies.sweeps.sampling import base_scenario, draw, sample_scenario

from conftest import run_cli

SMALL = Study.default("PaperTwoDof", duration=0.5)


@pytest.fixture(scope="module")
def on_processes():
    return sweep(SMALL, 4, seed=3, workers=2, progress=False)


def profiling_enabled() -> bool:
    import dask

    return dask.config.get("distributed.worker.profile.enabled")


@pytest.mark.slow
def test_processes_and_a_dask_cluster_give_the_same_table(on_processes):
    with dask_executor("local", workers=2) as executor:
        on_dask = sweep(SMALL, 4, seed=3, executor=executor, progress=False)
        assert executor.submit(profiling_enabled).result() is False  # no dashboard, so no stack sampling
    one_worker = sweep(SMALL, 4, seed=3, workers=1, progress=False)
    assert on_dask.csv() == on_processes.csv() == one_worker.csv()
    assert len(on_processes.rows) == 8 and not on_processes.failures()
    assert sweep(SMALL, 4, seed=4, workers=2, progress=False).csv() != on_processes.csv()  # the seed matters


def test_adsmc_keeps_its_advantage_over_table1s_range(on_processes):
    for joint in ("base_yaw", "elbow"):
        assert np.all(on_processes.column(f"rmse_{joint}", "adsmc") < on_processes.column(f"rmse_{joint}", "smc"))


def test_a_failing_sample_is_recorded_with_its_error():
    study = Study("PaperTwoDof", {"adsmc.delta": [-2.0, 2.0]}, duration=0.2)
    result = sweep(study, 6, workers=1, progress=False)
    adsmc_rows = [row for row in result.rows if row["controller"] == "adsmc"]
    smc_rows = [row for row in result.rows if row["controller"] == "smc"]
    failed = [row for row in adsmc_rows if row["adsmc.delta"] <= 0]
    assert 0 < len(failed) < len(adsmc_rows)
    assert all(row["error"].startswith("GainError: delta must be a number > 0") for row in failed)
    assert all(np.isnan(row["rmse_elbow"]) for row in failed)
    assert all(row["error"] == "" and row["rmse_elbow"] > 0 for row in smc_rows + [r for r in adsmc_rows if r not in failed])


def test_a_gain_range_the_controller_refuses_whole_is_refused_before_any_run(tmp_path):
    study = Study("PaperTwoDof", {"smc.c": [-5.0, -1.0]}, duration=0.2)
    with pytest.raises(adsmc.StudyError) as caught:
        sweep(study, 2, out=tmp_path / "s.csv", workers=1, progress=False)
    assert str(caught.value) == ("study parameter smc.c = [-5, -1]: every value is refused (c must be a number > 0 "
                                 "[1/s] or 2 of them (one per joint), got -5.0)")
    assert list(tmp_path.iterdir()) == []


INTERRUPTED = """
import sys
from adsmc.studies.sweeps import Study, sweep
sweep(Study.default("PaperTwoDof", duration=1.0), 40, seed=5, out=sys.argv[1], workers=1, checkpoint=0.0)
"""


@pytest.mark.slow
def test_an_interrupted_study_resumes_to_the_uninterrupted_table(tmp_path):
    partial = tmp_path / "partial.csv"
    owner = subprocess.Popen([sys.executable, "-c", INTERRUPTED, str(partial)], stderr=subprocess.PIPE, text=True)
    for line in owner.stderr:  # "sweep: 4/40 samples [...]" (a line every tenth of the samples off a terminal)
        if line.startswith("sweep: ") and int(line.split()[1].split("/")[0]) >= 4:
            break
    owner.send_signal(signal.SIGTERM)
    owner.wait(60)
    assert owner.returncode == 128 + signal.SIGTERM
    finished = {line.split(",")[0] for line in partial.read_text().splitlines()[1:]}
    assert 4 <= len(finished) < 40  # the samples done when the signal came, written on the way out
    study = Study.default("PaperTwoDof", duration=1.0)
    resumed = sweep(study, 40, seed=5, out=partial, workers=2, progress=False)
    whole = sweep(study, 40, seed=5, out=tmp_path / "whole.csv", workers=2, progress=False)
    assert partial.read_text() == (tmp_path / "whole.csv").read_text() == resumed.csv() == whole.csv()
    assert (tmp_path / "partial.csv.json").read_bytes() == (tmp_path / "whole.csv.json").read_bytes()  # no trace of the stop
    assert (tmp_path / "whole.png").stat().st_size > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"{name}.{suffix}" for name in ("partial", "whole")
                                                          for suffix in ("csv", "csv.json", "parquet", "png")]


FAILING = Study("PaperTwoDof", {"table1": 1.0, "adsmc.delta": [-2.0, 0.02]}, duration=0.2)  # some runs fail


@pytest.fixture(scope="module")
def with_failures(tmp_path_factory):
    """A table with failed runs (an error text with commas, NaN metrics), never-settled
    runs (inf) and a sampled gain; its files."""
    out = tmp_path_factory.mktemp("failing") / "s.csv"
    result = sweep(FAILING, 3, seed=1, out=out, workers=1, progress=False, plot=False)
    assert 0 < len(result.failures()) < len(result.rows) and any("," in row["error"] for row in result.failures())
    assert np.isinf(result.column("settling_time_elbow")).any()
    return result, out


def test_the_parquet_table_holds_the_csv_rows_and_the_metadata(with_failures):
    pq = pytest.importorskip("pyarrow.parquet", reason="pyarrow (the test extra) writes the Parquet table")
    result, out = with_failures
    table = pq.read_table(out.with_suffix(".parquet"))
    assert table.column_names == result.columns
    assert [str(t) for t in table.schema.types[:5]] == ["int64", "string", "string", "string", "double"]
    metadata = json.loads(table.schema.metadata[b"adsmc"])
    beside = json.loads(Path(f"{out}.json").read_text())
    assert metadata == result.metadata == {k: v for k, v in beside.items() if k not in ("csv", "csv_before")}
    assert metadata["seed"] == 1 and metadata["study"]["parameters"]["adsmc.delta"] == [-2.0, 0.02]
    assert "delta" not in metadata["gains"]["adsmc"] and metadata["gains"]["adsmc"]["c"] == [40.0, 40.0]  # sampled: a column
    for stored, row in zip(table.to_pylist(), result.rows, strict=True):
        assert stored.keys() == row.keys()
        assert stored["error"] == (row["error"] or None)  # null where the run succeeded
        assert stored["flags"] == (row["flags"] or None)  # null where nothing was flagged
        for name, value in row.items():
            if name in ("error", "flags"):
                continue
            if isinstance(value, float) and np.isnan(value):
                assert np.isnan(stored[name]), name
            else:
                assert stored[name] == value and type(stored[name]) is type(value), name  # floats bit-exact


def test_pandas_reads_the_csv_with_its_defaults_as_the_tables_dataframe(with_failures, tmp_path):
    pandas = pytest.importorskip("pandas", reason="pandas is the extra 'pandas', part of the test extra")
    result, out = with_failures
    frame = pandas.read_csv(out)
    pandas.testing.assert_frame_equal(frame, result.to_dataframe(), check_exact=True)
    assert frame["sample"].dtype == np.int64 and frame["error"].isna().sum() == len(result.rows) - len(result.failures())
    assert all(frame[name].dtype == np.float64 for name in result.columns[3:])
    assert np.isinf(frame["settling_time_elbow"]).any() and frame["rmse_elbow"].isna().sum() == len(result.failures())
    assert np.array_equal(frame["rmse_elbow"].to_numpy(), result.column("rmse_elbow"), equal_nan=True)
    clean = sweep(SMALL, 2, seed=3, out=tmp_path / "c.csv", workers=1, progress=False, plot=False)
    pandas.testing.assert_frame_equal(pandas.read_csv(tmp_path / "c.csv"), clean.to_dataframe(), check_exact=True)
    assert pandas.read_csv(tmp_path / "c.csv")["error"].isna().all()  # no run failed: nothing in the column


def test_resuming_another_study_is_refused(tmp_path):
    out = tmp_path / "s.csv"
    sweep(Study.default("PaperTwoDof", duration=0.2), 1, out=out, workers=1, progress=False, plot=False)
    with pytest.raises(adsmc.StudyError, match=r"s\.csv\.json: seed is 0 there and 1 in this sweep"):
        sweep(Study.default("PaperTwoDof", duration=0.2), 1, seed=1, out=out, workers=1, progress=False)
    resumed = sweep(Study.default("PaperTwoDof", duration=0.2), 1, seed=np.int64(0), out=out, workers=1, progress=False,
                    plot=False)
    assert resumed.csv() == out.read_text()  # a numpy seed is the same seed


def test_a_sweep_resumes_only_on_the_robot_files_it_was_made_from(tmp_path, monkeypatch):
    """A robot file edited between two runs of a sweep (its scenario, so every metric) is
    another study; the same file named by another path is the same one."""
    from adsmc.robots import bundled_dir

    robot = tmp_path / "arm.toml"
    robot.write_text(f'name = "arm"\ndescription = "d"\n[model]\nurdf = "{bundled_dir("urdf") / "paper_2dof.urdf"}"\n'
                     "[scenario]\namplitude = 0.3\n")
    out = tmp_path / "s.csv"
    monkeypatch.chdir(tmp_path)
    sweep(Study("arm.toml", {}, duration=0.1), 1, out=out, workers=1, progress=False, plot=False)
    again = sweep(Study(f"../{tmp_path.name}/arm.toml", {}, duration=0.1), 2, out=out, workers=1,
                  progress=False, plot=False)
    assert len(again.rows) == 4  # resumed: sample 0 from the table
    before = out.read_bytes()
    robot.write_text(robot.read_text().replace("amplitude = 0.3", "amplitude = 0.6"))
    with pytest.raises(adsmc.StudyError, match=r"s\.csv\.json: sources\.the robot file of arm is \"[0-9a-f]{64}\" there "
                       r"and \"[0-9a-f]{64}\" in this sweep: the table was made by another study, seed, robot file"):
        sweep(Study("arm.toml", {}, duration=0.1), 3, out=out, workers=1, progress=False, plot=False)
    assert out.read_bytes() == before


def test_table1_draws_stay_in_range_and_positive_definite():
    nominal, half_width = table1()
    base = base_scenario(SMALL)
    q2 = np.linspace(-1.2, 1.2, 241)  # sin t's range and the draw's 0.2 rad margin
    for index in range(200):
        values = draw(SMALL, np.random.default_rng([0, index]), base)
        a = np.array([values[f"a{i}"] for i in range(1, 9)])
        assert np.all(np.abs(a - nominal) <= half_width)
        plant = sample_scenario(SMALL, base, values, 0).plant
        assert all(np.all(np.linalg.eigvalsh(plant.mass_matrix([0.0, x])) > 0) for x in q2)


@pytest.mark.parametrize("robot", ["paper_2dof", "ur5"])
def test_urdf_draws_keep_every_body_physically_consistent(robot):
    study = Study(robot, {"mass": 0.3, "inertia": 0.3})
    base = base_scenario(study)
    nominal = (base.plant or base.robot).model.inertias
    for index in range(20):
        values = draw(study, np.random.default_rng([0, index]), base)
        plant = sample_scenario(study, base, values, 0).plant
        for i, body in enumerate(plant.model.inertias[1:], start=1):
            assert 0.7 - 1e-12 <= body.mass / nominal[i].mass <= 1.3 + 1e-12
            np.testing.assert_allclose(body.lever, nominal[i].lever)
            moments = np.linalg.eigvalsh(body.inertia)
            assert moments.min() > 0 and moments[0] + moments[1] >= moments[2] * (1 - 1e-9)  # triangle inequality
        assert np.all(np.linalg.eigvalsh(plant.mass_matrix(plant.home)) > 0)


@pytest.mark.parametrize(
    "robot, parameters, message",
    [
        ("PaperTwoDof", {"table": 1.0}, "unknown study parameter 'table'"),
        ("PaperTwoDof", {"table1": 2.0}, "table1 must be a number in [0, 1], got 2.0"),
        ("PaperTwoDof", {"mass": 0.1}, "mass applies to URDF robots, not PaperTwoDof"),
        ("ur5", {"table1": 1.0}, "table1 applies to PaperTwoDof only"),
        ("ur5", {"d1_scale": [0, 2]}, "d1_scale applies to the paper's 2-DOF scenario"),
        ("PaperTwoDof", {"d1_scale": [2, 1]}, "d1_scale must be a range [low, high] with low <= high, got [2, 1]"),
        ("PaperTwoDof", {"d1_scale": [0, "2"]}, "d1_scale (a range [low, high]) must be a list of 2 finite numbers, got [0, '2']"),
        ("PaperTwoDof", {"table1": True}, "table1 must be a number in [0, 1], got True"),
        ("PaperTwoDof", {"velocity_noise": [-1, 1]}, "velocity_noise must be >= 0, got [-1, 1]"),
        ("PaperTwoDof", {"ctc.kp": [1, 2]}, "ctc.kp is for ctc, which the study does not run"),
        ("PaperTwoDof", {"adsmc.gain": [1, 2]}, "adsmc.gain: adsmc has no gain 'gain' (gains: delta, epsilon, h, K, c"),
        ("PaperTwoDof", {"disturbance_frequency": [0.5, 1e9]}, "disturbance_frequency must be below the Nyquist frequency "
         "pi/dt = 3141.59 rad/s of the control period, got [0.5, 1000000000.0]"),
    ],
)
def test_bad_studies_are_refused(robot, parameters, message):
    with pytest.raises(adsmc.StudyError, match=re.escape(message)):
        Study(robot, parameters)


def test_a_study_file_is_data_and_checked(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text('robot = "PaperTwoDof"\nduration = 0.2\n[parameters]\ntable1 = 0.5\nd2_scale = [0.5, 2.0]\n')
    study = Study.from_file(path)
    assert study.parameters == {"table1": 0.5, "d2_scale": [0.5, 2.0]} and study.duration == 0.2
    path.write_text('robot = "PaperTwoDof"\nsamples = 3\n')
    with pytest.raises(adsmc.StudyError, match="unknown key 'samples'"):
        Study.from_file(path)


def test_the_command_prints_the_summary_and_refuses_bad_values(tmp_path):
    out = tmp_path / "s.csv"
    command = ["sweep", "PaperTwoDof", "--samples", "2", "--duration", "0.3", "--workers", "1", "--out", out]
    result = run_cli(*command)
    assert result.returncode == 0, result.stderr
    assert "ADSMC below SMC on base_yaw: 100.0 % of 2 samples" in result.stdout
    assert out.read_text().startswith("sample,controller,error,") and json.loads(Path(f"{out}.json").read_text())["seed"] == 0
    for bad, message in ((["--samples", "0"], "argument --samples: expected an integer >= 1, got '0'"),
                         (["--controllers", "adsmc,pid"], "argument --controllers: unknown controller 'pid'")):
        result = run_cli(*command, *bad)
        assert result.returncode == 2 and len(result.stderr.splitlines()) == 1 and message in result.stderr


def test_a_table_knows_its_joints_from_its_columns(on_processes):
    rebuilt = adsmc.SweepResult(on_processes.study, on_processes.seed, on_processes.columns, on_processes.rows)
    assert rebuilt.joint_names == on_processes.joint_names == ("base_yaw", "elbow")


def test_a_sweep_runs_the_robot_files_duration_and_knows_its_study_by_any_path(tmp_path):
    """adsmc sweep mjcf_arm runs the robot file's [scenario] duration (10 s) unless told
    otherwise, and a study file naming the robot by a relative path is the same robot."""
    from conftest import run_cli

    robot = tmp_path / "r.toml"
    robot.write_text('name = "r"\ndescription = "d"\n[model]\nurdf = "' + str(adsmc.load_robot("paper_2dof").urdf_path) +
                     '"\n[scenario]\nduration = 0.05\n')
    out = tmp_path / "s.csv"
    assert run_cli("sweep", robot, "--samples", 1, "--out", out, "--workers", 1).returncode == 0
    assert json.loads(Path(f"{out}.json").read_text())["study"]["duration"] == 0.05
    (tmp_path / "study.toml").write_text('robot = "r.toml"\nduration = 0.05\n[parameters]\nmass = 0.1\n')
    elsewhere = tmp_path / "sub"
    elsewhere.mkdir()
    result = run_cli("sweep", "../r.toml", "--samples", 1, "--out", "t.csv", "--study", "../study.toml", "--workers", 1,
                     cwd=elsewhere)
    assert result.returncode == 0, result.stderr


PROGRESS = """
import sys
from adsmc.studies.sweeps import Study, sweep
study = Study.default("PaperTwoDof", duration=0.05)
for samples in sys.argv[2:]:
    sweep(study, int(samples), out=sys.argv[1], workers=1, plot=False)
"""


@pytest.mark.slow
def test_progress_off_a_terminal_is_a_few_plain_lines_and_says_what_a_resume_took(tmp_path):
    """On a pipe: no carriage return or escape sequence, a line at the start, after each
    tenth of the samples and at the end, not one per sample; a resume counts what it took
    from the table and says so."""
    done = subprocess.run([sys.executable, "-c", PROGRESS, str(tmp_path / "s.csv"), "25", "40"], capture_output=True,
                          timeout=300)
    assert done.returncode == 0 and done.stdout == b"", done.stderr
    assert b"\r" not in done.stderr and b"\x1b" not in done.stderr and done.stderr.endswith(b"\n")
    lines = done.stderr.decode().splitlines()
    first = [line for line in lines if "from the table" not in line]
    resumed = [line for line in lines if "from the table" in line]
    assert first + resumed == lines and all(re.fullmatch(r"sweep: \d+/\d+ samples.* \[.*\]", line) for line in lines)
    assert first[0].startswith("sweep: 0/25 samples [") and first[-1].startswith("sweep: 25/25 samples [")
    assert 3 <= len(first) <= 12  # 25 samples: 0, then every 3, then the end (its last count said once)
    counts = [int(line.split()[1].split("/")[0]) for line in first]
    assert counts == sorted(set(counts))
    assert resumed[0].startswith("sweep: 25/40 samples, 25 from the table [")
    assert resumed[-1].startswith("sweep: 40/40 samples, 25 from the table [") and 3 <= len(resumed) <= 12


@pytest.mark.slow
@pytest.mark.skipif(sys.platform == "win32", reason="a pseudo-terminal")
def test_progress_on_a_terminal_is_one_bar_rewritten_in_place(tmp_path):
    """On a terminal 80 columns wide: each report returns to the line's start, is no
    wider than the terminal (a wider one would wrap and leave lines behind) and covers
    what a longer one left; one line break ends each sweep's bar."""
    import fcntl
    import struct
    import termios

    leader, follower = os.openpty()
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 80, 0, 0))
    done = subprocess.Popen([sys.executable, "-c", PROGRESS, str(tmp_path / "s.csv"), "6", "12"], stderr=follower,
                            stdout=subprocess.DEVNULL)
    os.close(follower)
    written = b""
    while True:
        try:
            chunk = os.read(leader, 4096)
        except OSError:  # the terminal's other end closed
            break
        if not chunk:
            break
        written += chunk
    os.close(leader)
    assert done.wait(300) == 0
    text = written.decode().replace("\r\n", "\n")  # the terminal writes a line's end as \r\n
    assert "\x1b" not in text and text.endswith("\n") and text.count("\n") == 2, text  # two sweeps, a line each
    for bar, samples, said in zip(text.split("\n")[:2], (6, 12), ("", ", 6 from the table")):
        reports = bar.split("\r")
        assert reports[0] == "" and len(reports) >= 3, bar
        shown = ""
        for report in reports[1:]:
            assert report.startswith("sweep: ") and len(report) <= 80, report
            shown = report + shown[len(report):]  # what the terminal's line holds now
        assert shown.rstrip() == reports[-1].rstrip()  # nothing of a longer report left over
        assert re.match(rf"sweep: 100%\|.*\| {samples}/{samples} samples{said} \[", reports[-1]), reports[-1]


class Counting(ThreadPoolExecutor):
    """An executor that counts the samples it was given."""

    submitted = 0

    def submit(self, *args, **kwargs):
        self.submitted += 1
        return super().submit(*args, **kwargs)


def test_a_base_scenario_that_cannot_run_fails_before_any_sample(tmp_path, monkeypatch):
    """A MuJoCo plant on a machine without MuJoCo: every sample would fail; the sweep
    fails at once, in one line, with no sample given to the executor and no file written
    (it had run all 200 and written a table of failures)."""
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco now raises ImportError
    study = Study("paper_2dof", {"mass": 0.1}, duration=0.5, plant="mujoco")
    start = time.monotonic()
    with Counting(2) as executor, pytest.raises(adsmc.MissingDependencyError) as caught:
        sweep(study, 200, out=tmp_path / "s.csv", executor=executor)
    assert str(caught.value) == "MuJoCoPlant needs MuJoCo: pip install 'adsmc[mujoco]'"
    assert executor.submitted == 0 and list(tmp_path.iterdir()) == []
    assert time.monotonic() - start < 10


def test_the_base_scenario_is_built_as_a_sample_is_with_the_studys_constant_gains(tmp_path):
    from adsmc.studies.sweeps.sampling import base_record

    plant, gains = base_record(Study("paper_2dof", {"mass": 0.1, "adsmc.delta": 20, "smc.c": [2, 5]}, duration=0.1))
    assert plant["engine"] == "pinocchio" and plant["substeps"] == 1
    assert gains["adsmc"]["delta"] == [20.0, 20.0] and "c" not in gains["smc"] and gains["smc"]["kappa"] == [5.0, 5.0]
    plant, _ = base_record(Study("paper_2dof", duration=0.1, plant="mujoco-euler"))
    assert plant["engine"] == "mujoco" and plant["integrator"] == "Euler"


def test_a_sweep_on_a_prismatic_joint_says_its_unit(tmp_path):
    from conftest import TREE_URDF

    study = adsmc.Study(str(TREE_URDF), {}, controllers=("adsmc",), duration=0.1)
    result = adsmc.sweep(study, 1, out=tmp_path / "t.csv", workers=1)
    assert result.joint_units == ("rad", "rad", "m", "rad")
    metadata = json.loads((tmp_path / "t.csv.json").read_text())
    assert metadata["units"] == {"yaw": "rad", "shoulder": "rad", "slide": "m", "wrist": "rad"}
    rows = [line.split() for line in adsmc.studies.summary_table(result).splitlines()[1:5]]
    assert [(row[1], row[-1]) for row in rows] == [("yaw", "rad"), ("shoulder", "rad"), ("slide", "m"), ("wrist", "rad")]
    assert [axis.get_ylabel() for axis in result.plot().axes] == ["RMSE [rad]", "RMSE [rad]", "RMSE [m]", "RMSE [rad]"]
