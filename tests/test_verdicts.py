"""Honest verdicts (adsmc.sim.verdicts): a run that leaves its joint limits or saturates its
actuators is flagged in Result, `adsmc run`, sweeps and their tables, and strict mode makes
a flag a failure; a run within its limits is not flagged."""

import json

import numpy as np
import pytest

import adsmc
from adsmc.sim.verdicts import POSITION_TOLERANCE, SATURATION_SHARE, VELOCITY_TOLERANCE
from adsmc.studies.sweeps import Study, sweep

from conftest import run_cli


def record(q, v, tau, lower, upper, velocity, effort, names=("a", "b")):
    """A Result of hand-made samples (q = q_d + e, q_d = 0, neutral 0) with these limits."""
    q, v, tau = (np.asarray(x, dtype=float) for x in (q, v, tau))
    n = len(q)
    zeros = np.zeros_like(q)
    return adsmc.Result(t=np.arange(n) * 1e-3, q=q, v=v, tau=tau, q_d=zeros, v_d=zeros, e=q, d_hat=None, d_true=None,
                        gamma_hat=None, q_d_offset=zeros, joint_names=names, robot="r", controller="c", mode="sampled",
                        dt=1e-3, lower_limit=np.asarray(lower, dtype=float), upper_limit=np.asarray(upper, dtype=float),
                        velocity_limit=np.asarray(velocity, dtype=float), effort_limit=np.asarray(effort, dtype=float))


def test_the_limit_metrics_are_the_largest_excess_and_the_share_at_the_effort_limit():
    result = record(q=[[0.0, 0.5], [1.3, -2.5], [0.9, 0.0], [-1.1, 0.0]], v=[[0, 0], [2.5, -0.1], [0, 0], [0, 3.0]],
                    tau=[[10.0, 1.0], [-10.0, 1.0], [9.9, 5.0], [3.0, -5.0]],
                    lower=[-1.0, -np.inf], upper=[1.0, np.inf], velocity=[2.0, 0.0], effort=[10.0, np.inf])
    m = result.metrics()
    np.testing.assert_allclose(m["position_excess"], [0.3, 0.0])  # b has no limit (a continuous joint's -inf, inf)
    np.testing.assert_allclose(m["velocity_excess"], [0.5, 0.0])  # a velocity limit of 0 is none
    np.testing.assert_allclose(m["saturation"], [0.5, 0.0])  # two of four samples at |tau| = 10
    assert [(flag.metric, flag.joint) for flag in result.flags] == [("position_excess", "a"), ("velocity_excess", "a"),
                                                                    ("saturation", "a")]
    assert str(result.flags[0]) == "a beyond its position limits by 0.3 rad"
    assert str(result.flags[2]) == "a at its effort limit in 50 % of the control periods"


@pytest.mark.parametrize("metric, samples, flagged", [
    ("position_excess", {"q": [[1.0 + 0.9 * POSITION_TOLERANCE, 0.0]]}, False),
    ("position_excess", {"q": [[1.0 + 1.1 * POSITION_TOLERANCE, 0.0]]}, True),
    ("velocity_excess", {"v": [[2.0 + 0.9 * VELOCITY_TOLERANCE, 0.0]]}, False),
    ("velocity_excess", {"v": [[2.0 + 1.1 * VELOCITY_TOLERANCE, 0.0]]}, True),
])
def test_a_flag_needs_more_than_its_tolerance(metric, samples, flagged):
    given = {"q": [[0.0, 0.0]], "v": [[0.0, 0.0]], "tau": [[0.0, 0.0]], **samples}
    result = record(**given, lower=[-1.0, -1.0], upper=[1.0, 1.0], velocity=[2.0, 2.0], effort=[10.0, 10.0])
    assert bool(result.flags) is flagged and all(flag.metric == metric for flag in result.flags)


def test_saturation_is_flagged_above_its_share():
    n = 1000
    at_limit = int(SATURATION_SHARE * n)  # exactly the share: not above it
    tau = np.zeros((n, 2))
    tau[:at_limit, 0] = 10.0
    quiet = dict(q=np.zeros((n, 2)), v=np.zeros((n, 2)), lower=[-1, -1], upper=[1, 1], velocity=[2, 2], effort=[10.0, 10.0])
    assert not record(tau=tau, **quiet).flags
    tau[at_limit, 0] = -10.0
    assert [flag.metric for flag in record(tau=tau, **quiet).flags] == ["saturation"]


def test_a_run_saved_before_limits_were_kept_has_no_limit_metrics_and_no_flags():
    result = record(q=[[5.0, 5.0]], v=[[9.0, 9.0]], tau=[[99.0, 99.0]], lower=[0, 0], upper=[0, 0], velocity=[1, 1], effort=[1, 1])
    result.lower_limit = result.upper_limit = result.velocity_limit = result.effort_limit = None
    assert np.isnan(result.metrics()["position_excess"]).all() and not result.flags


@pytest.fixture(scope="module")
def panda():
    return adsmc.load_robot("panda")


def test_a_panda_with_too_little_torque_falls_past_its_limits_and_is_flagged(panda):
    reference = adsmc.Sinusoid(panda.home, 0.1, 0.25, robot=panda)
    result = adsmc.simulate(panda, adsmc.ADSMC(panda), reference, 1.0, torque_limit=[5.0] * 7)
    m = result.metrics()
    assert m["position_excess"][3] > 0.5 and m["saturation"][3] > 0.9  # joint4 falls through its -0.07 rad stop
    assert result.flagged and {flag.metric for flag in result.flags} == {"position_excess", "velocity_excess", "saturation"}
    np.testing.assert_array_equal(result.effort_limit, [5.0] * 7)  # the actuators' limits, where the run has them
    with pytest.raises(adsmc.errors.LimitError) as caught:
        adsmc.simulate(panda, adsmc.ADSMC(panda), reference, 1.0, torque_limit=[5.0] * 7, strict=True)
    assert isinstance(caught.value, adsmc.SimulationError) and caught.value.result.flags == result.flags
    assert str(caught.value).startswith("ADSMC's run on panda is flagged: panda_joint1 beyond its position limits by ")


def test_a_run_within_its_limits_is_not_flagged_and_its_file_keeps_the_limits(panda, tmp_path):
    result = adsmc.robot_scenario(panda, 1.0).run(adsmc.ADSMC(panda))
    m = result.metrics()
    assert not result.flags and (m["position_excess"] == 0).all() and (m["saturation"] == 0).all()
    saved = adsmc.load_result(result.save(tmp_path / "r.npz"))
    np.testing.assert_array_equal(saved.effort_limit, panda.effort_limit)  # the URDF's, as the scenario's: 87 and 12 N·m
    np.testing.assert_array_equal(saved.metrics()["velocity_excess"], m["velocity_excess"])


def weak_panda(tmp_path):
    """A robot file of the Panda whose actuators give 5 N·m."""
    path = tmp_path / "weak.toml"
    path.write_text('name = "weak"\ndescription = "a Panda with weak motors"\n[model]\n'
                    'example_robot_data = "panda_description/urdf/panda.urdf"\nlocked_joints = ["panda_finger_joint1"]\n'
                    "[defaults]\nhome = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785, 0.02]\n"
                    "[scenario]\nduration = 0.5\namplitude = 0.1\ntorque_limit = [5, 5, 5, 5, 5, 5, 5]\n")
    return path


def test_run_warns_of_each_flagged_run_in_one_line_and_its_json_holds_the_flags(tmp_path):
    done = run_cli("run", weak_panda(tmp_path), "--controller", "adsmc", "--json", tmp_path / "r.json")
    assert done.returncode == 0, done.stderr
    warnings = done.stderr.splitlines()
    assert len(warnings) == 1 and warnings[0].startswith("adsmc: warning: adsmc's run is flagged: panda_joint4 beyond its "
                                                         "position limits by ")
    assert warnings[0].endswith("(--strict makes it a failure)")
    flags = json.loads((tmp_path / "r.json").read_text())["runs"][0]["flags"]
    assert {"metric": "saturation", "joint": "panda_joint4", "tolerance": SATURATION_SHARE, "unit": "share"}.items() <= \
        next(flag for flag in flags if flag["metric"] == "saturation" and flag["joint"] == "panda_joint4").items()


def test_run_strict_makes_a_flag_a_failure(tmp_path):
    done = run_cli("run", weak_panda(tmp_path), "--controller", "adsmc", "--strict", "--json", tmp_path / "r.json")
    assert done.returncode == 2 and done.stderr.count("\n") == 1
    assert done.stderr.startswith("adsmc: error: adsmc's run failed: ADSMC's run on weak is flagged: panda_joint4 beyond")
    assert not (tmp_path / "r.json").exists()  # nothing ran to the end: nothing written


def test_a_sweep_counts_its_flagged_runs_and_strict_fails_them_with_their_metrics(tmp_path):
    study = Study(str(weak_panda(tmp_path)), {"mass": 0.05}, controllers=("adsmc", "ctc"), duration=0.3)
    result = sweep(study, 2, out=tmp_path / "s.csv", workers=1, progress=False, plot=False)
    assert all(row["flags"] and not row["error"] for row in result.rows)
    frame = result.to_dataframe()
    assert frame["flags"].str.contains("panda_joint4 at its effort limit in").all()
    from adsmc.studies.sweeps import summary_table

    header, first = summary_table(result).splitlines()[:2]
    assert header.split()[-3:] == ["failed", "flagged", "unit"] and first.split()[-3:] == ["0", "2", "rad"]
    with pytest.raises(adsmc.StudyError, match=r"every run failed \(4 of 4; the first: LimitError: ADSMC's run on weak"):
        sweep(Study(**{**study.__dict__, "strict": True}), 2, out=tmp_path / "t.csv", workers=1, progress=False, plot=False)
    import pandas

    table = pandas.read_csv(tmp_path / "t.csv")  # written first: every row failed, its metrics kept
    assert table["error"].str.startswith("LimitError: ").all() and (table["saturation_panda_joint4"] > 0.9).all()
    assert json.loads((tmp_path / "t.csv.json").read_text())["study"]["strict"] is True


def test_a_study_file_may_be_strict(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(f'robot = "{weak_panda(tmp_path)}"\nstrict = true\nduration = 0.3\ncontrollers = ["ctc"]\n')
    study = Study.from_file(path)
    assert study.strict
    with pytest.raises(adsmc.StudyError, match="every run failed .* LimitError: "):
        sweep(study, 1, workers=1, progress=False)
    path.write_text('robot = "panda"\nstrict = "yes"\n')
    with pytest.raises(adsmc.StudyError, match="study strict must be True or False, got 'yes'"):
        Study.from_file(path)


@pytest.mark.slow
@pytest.mark.parametrize("name", adsmc.bundled_robots())
def test_the_bundled_robots_default_scenarios_are_not_flagged(name):
    robot = adsmc.load_robot(name)
    scenario = adsmc.robot_scenario(robot)
    for controller in ("adsmc", "smc", "ctc"):
        result = scenario.run(scenario.controller(controller))
        assert not result.flags, (controller, [str(flag) for flag in result.flags])


@pytest.mark.slow
def test_the_papers_study_is_not_flagged(tmp_path):
    from adsmc.studies.paper_study import run_paper_study

    document = run_paper_study(tmp_path, figures=False, html=False, echo=lambda *_: None)
    assert len(document["runs"]) == 4 and all(row["flags"] == [] for row in document["runs"])
