"""Closed-loop simulation (adsmc.simulate, adsmc.sim.loop): the paper scenario, both modes, sensors,
actuators, friction, payload, divergence, decimation and bad arguments."""

import subprocess
import sys

import numpy as np
import pytest

import adsmc
from adsmc.studies.paper_study import paper_runs

SIN_T = adsmc.Sinusoid([0.0, 0.0], 1.0, 1 / (2 * np.pi))  # the paper scenario's q_d = (sin t, sin t)


@pytest.fixture(scope="module")
def paper_results():
    return {(model, controller): result for model, controller, result in paper_runs()}


@pytest.mark.parametrize("model", ["PaperTwoDof", "paper_2dof"])
def test_adsmc_beats_classic_smc_on_the_paper_scenario(paper_results, model):
    adsmc_rmse = paper_results[model, "adsmc"].metrics()["rmse"]
    smc_rmse = paper_results[model, "smc"].metrics()["rmse"]
    assert np.all(adsmc_rmse < smc_rmse)
    # measured 0.12 and 0.34 (the paper's ratios: 0.14 and 0.25)
    assert np.all(adsmc_rmse / smc_rmse < [0.2, 0.5])


# With v = x2, SMC holds s = c e + (v - v_d) = 0 while e' = (v - v_d) + d1: e' = -c e + d1, so
# e follows d1 = A cos 0.5t through a first-order lag, peak A / sqrt(c^2 + 0.25) ~ d1 / c
# (docs/paper-notes.md, "Classic SMC keeps a steady error under d1")
D1_PEAK = np.array([0.1, 0.05]) / np.sqrt(4.0**2 + 0.5**2)


def test_classic_smc_keeps_the_steady_error_d1_over_c(paper_results):
    """With v = x2, d1 = 0.1 cos 0.5t is invisible to SMC's velocity feedback."""
    steady = paper_results["PaperTwoDof", "smc"].metrics(after=2.0)["max_error"][0]
    assert steady == pytest.approx(D1_PEAK[0], rel=0.1)


def test_the_observer_tracks_the_true_lumped_disturbance(paper_results):
    result = paper_results["PaperTwoDof", "adsmc"]
    late = result.t >= 1.0
    size = np.sqrt(np.mean(result.d_true[late] ** 2, axis=0))
    error = result.metrics(after=1.0)["observer_error_rms"]
    assert np.all(error <= 0.06 * size)  # measured 3 % and 4 %: the lag |D'| / delta


def test_sampled_and_continuous_modes_agree_on_the_paper_scenario():
    paper = adsmc.PaperTwoDof()
    runs = {
        mode: adsmc.simulate(paper, adsmc.ADSMC(paper), SIN_T, 3.0, q0=[0.05, 0.1], v0=[0, 0],
                             disturbance=adsmc.paper_disturbance(paper), mode=mode)
        for mode in ("sampled", "continuous")
    }
    sampled, continuous = runs["sampled"], runs["continuous"]
    gap = np.abs(sampled.q - continuous.q)
    assert gap.max() <= 2e-3  # the 1 ms zero-order hold during the initial transient (measured 8e-4)
    assert gap[sampled.t >= 1.0].max() <= 1e-5  # then the two coincide (measured 7e-7)
    np.testing.assert_allclose(sampled.metrics()["rmse"], continuous.metrics()["rmse"], rtol=0.02)
    np.testing.assert_allclose(sampled.d_hat[-1], continuous.d_hat[-1], rtol=5e-3)  # measured 2.6e-3


def test_a_velocity_sensor_on_dq_dt_sees_the_mismatched_disturbance():
    paper = adsmc.PaperTwoDof()
    d1_only = adsmc.Disturbance(d1=lambda t, q, v: np.array([0.1 * np.cos(0.5 * t), 0.05 * np.cos(0.5 * t)]))
    peak = {  # over t in [2, 8] s, which holds the peak of |cos 0.5t| at t = 2 pi
        sensor: adsmc.simulate(paper, adsmc.ClassicSMC(paper), SIN_T, 8.0, disturbance=d1_only,
                               sensor=adsmc.Sensor(velocity=sensor)).metrics(after=2.0)["max_error"]
        for sensor in ("state", "derivative")
    }
    np.testing.assert_allclose(peak["state"], D1_PEAK, rtol=0.05)
    assert np.all(peak["derivative"] < 0.1 * peak["state"])


def test_actuator_saturation_bounds_the_applied_torque(fixture_robot):
    result = adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot), adsmc.Sinusoid([0, 0], 0.5, 1.0), 1.0,
                            q0=[0.2, -0.2], torque_limit=[0.05, 0.05])
    assert np.abs(result.tau).max() == pytest.approx(0.05)
    free = adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot), adsmc.Sinusoid([0, 0], 0.5, 1.0), 1.0, q0=[0.2, -0.2])
    assert np.abs(free.tau).max() > 0.1  # the limit was active


def test_friction_and_payload_are_felt_by_the_plant_only(ur5):
    reference = adsmc.Sinusoid(ur5.home, 0.2, 0.5, robot=ur5)
    nominal = adsmc.simulate(ur5, adsmc.ComputedTorque(ur5), reference, 1.0)
    loaded = adsmc.simulate(ur5, adsmc.ComputedTorque(ur5), reference, 1.0, plant=ur5.with_payload(2.0, "tool0"),
                            friction=adsmc.Friction.of(ur5, viscous=1.0, coulomb=0.5))
    assert nominal.metrics()["rmse"].max() < 1e-3
    assert loaded.metrics()["rmse"].max() > 10 * nominal.metrics()["rmse"].max()
    robust = adsmc.simulate(ur5, adsmc.ADSMC(ur5), reference, 1.0, plant=ur5.with_payload(2.0, "tool0"),
                            friction=adsmc.Friction.of(ur5, viscous=1.0, coulomb=0.5))
    assert robust.metrics()["rmse"].max() < 0.3 * loaded.metrics()["rmse"].max()  # measured 0.23


def test_noise_quantization_and_delay_reach_the_controller(fixture_robot):
    reference = adsmc.Sinusoid([0, 0], 0.3, 0.5)
    runs = {
        name: adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot, gamma_max=5.0), reference, 1.0, sensor=sensor)
        for name, sensor in {
            "exact": None,
            "noise": adsmc.Sensor(position_noise=1e-4, velocity_noise=1e-2, seed=1),
            "12 bit": adsmc.Sensor(bits_per_turn=12),
            "delay": adsmc.Sensor(delay=1),
        }.items()
    }
    exact = runs.pop("exact").metrics()["rmse"]
    for name, result in runs.items():
        assert np.all(np.isfinite(result.tau)), name
        assert np.all(result.metrics()["rmse"] > 1.5 * exact), name
        assert np.nanmax(result.gamma_hat) <= 5.0


class Unstable(adsmc.Controller):
    """Positive position feedback: the loop runs away."""

    def law(self, t, q, v, q_d, v_d, a_d):
        return 50.0 * (q - q_d) + self.dynamics.gravity(q)


def test_a_diverging_run_stops_with_the_time_and_state(fixture_robot):
    with pytest.raises(adsmc.SimulationError) as caught:
        adsmc.simulate(fixture_robot, Unstable(fixture_robot), adsmc.Sinusoid([0, 0], 0.1, 1.0), 100.0, q0=[0.01, 0.01])
    message = str(caught.value)
    assert message.startswith("the closed loop diverged at t = ") and ", v = [" in message
    assert isinstance(caught.value, RuntimeError)


def test_decimated_recording_keeps_every_kth_sample(fixture_robot):
    reference = adsmc.Sinusoid([0, 0], 0.3, 0.5)
    full = adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot), reference, 1.0)
    thin = adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot), reference, 1.0, record_every=10)
    assert thin.t.size == 101
    np.testing.assert_array_equal(thin.q, full.q[::10])
    np.testing.assert_array_equal(thin.d_hat, full.d_hat[::10])


TEN_MINUTES = """
import resource, numpy as np, adsmc
robot = adsmc.load_robot("paper_2dof")
def run(duration):
    return adsmc.simulate(robot, adsmc.ADSMC(robot, gamma_max=1.0), adsmc.Sinusoid([0, 0], 0.3, 0.5), duration,
                          record_every=100, sensor=adsmc.Sensor(position_noise=1e-5, seed=2))
run(1.0)  # imports and first calls: the libraries' own memory
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
result = run(600.0)
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(result.t.size, bool(np.isfinite(result.q).all()), before * 1024, after * 1024)
"""


@pytest.mark.slow
def test_ten_minutes_at_1khz_with_decimation_stays_small():
    """Peak resident memory of a fresh process, before and after 600 s at 1 kHz
    (measured: 232 MB after the imports, + 2 MB for the run)."""
    out = subprocess.run([sys.executable, "-c", TEN_MINUTES], capture_output=True, text=True, check=True).stdout.split()
    samples, finite, before, after = int(out[0]), out[1] == "True", float(out[2]), float(out[3])
    assert samples == 6001 and finite
    assert after - before < 200e6, f"the run added {(after - before) / 1e6:.0f} MB"


@pytest.mark.parametrize("robot_name", ["fixture_robot", "tree_robot"])
def test_the_plant_step_is_fourth_order(request, robot_name):
    """Halving RK4's sub-step divides the plant's error by about 2**4, on a vector-space
    plant and on one with a continuous joint (the stepping on the circle)."""
    robot = request.getfixturevalue(robot_name)
    reference = adsmc.Sinusoid(robot.neutral(), 0.2, 1.0, robot=robot)
    final = {}
    for substeps in (1, 2, 4):
        result = adsmc.simulate(robot, adsmc.ComputedTorque(robot), reference, 0.2, v0=np.ones(robot.nv),
                                dt=0.02, substeps=substeps)
        final[substeps] = np.concatenate([result.q[-1], result.v[-1]])
    ratio = np.linalg.norm(final[1] - final[2]) / np.linalg.norm(final[2] - final[4])
    assert 10 < ratio < 25


def test_the_lumped_disturbance_shortcut_matches_the_model_evaluation():
    """With the model as plant, d_true = d1 + d2 without an ABA; an equal but separate
    plant takes the general path d1 + v' - M^-1 (tau - n): the two agree."""
    model = adsmc.PaperTwoDof()
    runs = [
        adsmc.simulate(model, adsmc.ADSMC(model), SIN_T, 1.0, q0=[0.05, 0.1], v0=[0, 0], plant=plant,
                       disturbance=adsmc.paper_disturbance(model))
        for plant in (None, adsmc.PaperTwoDof())
    ]
    np.testing.assert_array_equal(runs[0].q, runs[1].q)
    np.testing.assert_allclose(runs[0].d_true, runs[1].d_true, rtol=0, atol=1e-9)
    assert np.abs(runs[0].d_true).max() > 0.05


def test_a_plant_change_takes_effect_at_its_time(ur5):
    """Picking up 2 kg halfway: the run is the nominal one until then, then differs."""
    reference = adsmc.Sinusoid(ur5.home, 0.3, 0.5, robot=ur5)
    runs = [adsmc.simulate(ur5, adsmc.ComputedTorque(ur5), reference, 1.0, plant_change=change)
            for change in (None, (0.5, ur5.with_payload(2.0, "tool0")))]
    before = runs[0].t < 0.5
    np.testing.assert_array_equal(runs[0].q[before], runs[1].q[before])
    assert np.abs(runs[0].q[~before] - runs[1].q[~before]).max() > 1e-4
    assert runs[1].robot == "ur5"
    with pytest.raises(adsmc.InputError, match=r"plant_change time must be in \(0, duration = 1\) s, got 2"):
        adsmc.simulate(ur5, adsmc.ComputedTorque(ur5), reference, 1.0, plant_change=(2, ur5))


def test_a_result_is_a_table_pandas_reads(fixture_robot, tree_robot):
    pandas = pytest.importorskip("pandas", reason="pandas is the extra 'pandas', part of the test extra")
    result = adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot), adsmc.Sinusoid([0, 0], 0.1, 1.0), 0.05)
    frame = result.to_dataframe()
    assert isinstance(frame, pandas.DataFrame) and len(frame) == 51
    names = fixture_robot.joint_names
    assert list(frame.columns) == ["t", *[f"{column}_{joint}" for column in ("q", "v", "tau", "q_d", "v_d", "e", "d_hat", "d_true")
                                          for joint in names], "gamma_hat"]
    assert np.array_equal(frame[f"tau_{names[1]}"].to_numpy(), result.tau[:, 1])
    assert np.array_equal(frame["gamma_hat"].to_numpy(), result.gamma_hat)
    # continuous joints: more coordinates than joints; no observer: no estimate columns
    tree = adsmc.simulate(tree_robot, adsmc.ComputedTorque(tree_robot),
                          adsmc.Sinusoid(tree_robot.home, 0.1, 1.0, robot=tree_robot), 0.05).to_dataframe()
    assert [c for c in tree.columns if c.startswith("q_") and not c.startswith("q_d")] == [f"q_{i}" for i in range(tree_robot.nq)]
    assert not [c for c in tree.columns if c.startswith(("d_hat", "d_true", "gamma"))]


def test_without_pandas_to_dataframe_says_how_to_install_it(fixture_robot, monkeypatch):
    import sys

    result = adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot), adsmc.Sinusoid([0, 0], 0.1, 1.0), 0.01)
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(adsmc.MissingDependencyError) as caught:
        result.to_dataframe()
    assert str(caught.value) == "Result.to_dataframe needs pandas: pip install 'adsmc[pandas]'"


def test_a_result_saved_loads_back_the_same(tmp_path, fixture_robot, tree_robot):
    runs = [adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot), adsmc.Sinusoid([0, 0], 0.1, 1.0), 0.05),
            adsmc.simulate(tree_robot, adsmc.ComputedTorque(tree_robot),  # no observer; continuous joints: nq != nv
                           adsmc.Sinusoid(tree_robot.home, 0.1, 1.0, robot=tree_robot), 0.05)]
    for i, result in enumerate(runs):
        path = result.save(tmp_path / f"run{i}.npz")
        back = adsmc.load_result(path)
        for name in ("t", "q", "v", "tau", "q_d", "v_d", "e", "d_hat", "d_true", "gamma_hat", "q_d_offset"):
            original, loaded = getattr(result, name), getattr(back, name)
            assert (original is None and loaded is None) or np.array_equal(original, loaded), name  # bit for bit
        assert (back.joint_names, back.joint_units, back.robot, back.controller, back.mode, back.dt) == (
            result.joint_names, result.joint_units, result.robot, result.controller, result.mode, result.dt)
        assert back.info == result.info and back.metrics()["rmse"].tolist() == result.metrics()["rmse"].tolist()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run0.npz", "run1.npz"]  # no temporary left


def rewritten_meta(path, change) -> None:
    """Rewrite the metadata of the saved Result at ``path`` by ``change(meta)``."""
    import json

    with np.load(path) as archive:
        arrays = {name: archive[name] for name in archive.files}
    meta = json.loads(bytes(arrays.pop("meta")).decode())
    change(meta)
    np.savez(path, meta=np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8), **arrays)


def test_joint_units_are_kept_and_checked_in_a_saved_result(tmp_path, tree_robot):
    result = adsmc.simulate(tree_robot, adsmc.ComputedTorque(tree_robot), adsmc.Sinusoid(tree_robot.home, 0.01, 1.0, robot=tree_robot), 0.02)
    path = result.save(tmp_path / "r.npz")
    assert adsmc.load_result(path).units("effort") == ("N·m", "N·m", "N", "N·m")
    rewritten_meta(path, lambda meta: meta.pop("joint_units"))  # as saved before units were kept: rad on every joint
    assert adsmc.load_result(path).joint_units == ("rad",) * 4
    for bad in (["rad"], [["rad"], "rad", "m", "rad"], ["rad", "rad", "mm", "rad"], "radm"):
        rewritten_meta(path, lambda meta: meta.update(joint_units=bad))
        with pytest.raises(adsmc.InputError) as caught:
            adsmc.load_result(path)
        assert str(caught.value) == f"{path} is not a saved adsmc Result: its joint_units are not one of rad, m per joint"


def test_a_dynamics_that_gives_no_units_runs_in_rad():
    """A Dynamics that says nothing of units (eq. (28), as a user's own model) has rad on
    every joint: the interface's default."""
    model = adsmc.PaperTwoDof()
    assert "joint_units" not in vars(type(model)) and model.joint_units == ("rad", "rad")
    result = adsmc.simulate(model, adsmc.ComputedTorque(model), adsmc.Sinusoid([0, 0], 0.1, 1.0), 0.02)
    assert result.units("effort") == ("N·m", "N·m")


@pytest.mark.parametrize("content, says", [
    (b"", "is not a saved adsmc Result"),
    (b"PK\x03\x04 not a zip", "is not a saved adsmc Result"),
    (None, "its metadata is not 'adsmc result 1'"),  # an .npz of something else
    ("pickle", "Object arrays cannot be loaded when allow_pickle=False"),  # never unpickled
])
def test_a_file_that_is_not_a_saved_result_is_refused(tmp_path, content, says):
    path = tmp_path / "r.npz"
    if content is None:
        np.savez(path, meta=np.frombuffer(b'{"kind": "other"}', dtype=np.uint8), t=np.zeros(3))
    elif content == "pickle":
        np.savez(path, meta=np.array([{"kind": "adsmc result 1"}], dtype=object), t=np.zeros(3))
    else:
        path.write_bytes(content)
    with pytest.raises(adsmc.InputError) as caught:
        adsmc.load_result(path)
    assert str(caught.value).startswith(f"{path} ") and says in str(caught.value) and "\n" not in str(caught.value)
    with pytest.raises(adsmc.InputError, match="result file not found"):
        adsmc.load_result(tmp_path / "nope.npz")


def test_a_disturbance_sees_the_sampled_clock_as_numpy_numbers(fixture_robot):
    """The sampled loop gives signals its time as numpy's float64, as it always has: 1/t
    at t = 0 is inf (with numpy's warning), not a ZeroDivisionError, so a signal that
    caps it runs."""
    seen = []

    def d2(t, q, v):
        seen.append(type(t))
        with np.errstate(divide="ignore"):
            return np.full(2, 0.01 * min(1.0 / t, 5.0))

    result = adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot), adsmc.Sinusoid([0.0, 0.0], 0.1, 0.5), 0.01,
                            disturbance=adsmc.Disturbance(d2=d2))
    assert result.t.size == 11 and set(seen) == {np.float64}
