"""References and signals through the public doors: any callable is a reference, checked
at each instant with the time and the joint named; a Reference of one's own that forgets
its sizes is told so; what a reference says of the run and what a controller reports
are recorded in Result.extras, its DataFrame and its file; a CSV trajectory runs from the
command line on UR5 and the Panda."""

import json

import numpy as np
import pytest

import adsmc

from conftest import run_cli


def sinusoid(t):
    """The paper's q_d = (sin t, sin t) as a plain function."""
    return np.array([np.sin(t), np.sin(t)]), np.array([np.cos(t), np.cos(t)]), -np.array([np.sin(t), np.sin(t)])


def test_a_plain_callable_is_a_reference_and_runs_as_its_class_does(fixture_robot):
    as_class = adsmc.Sinusoid([0.0, 0.0], 1.0, 1 / (2 * np.pi))
    runs = [adsmc.simulate(fixture_robot, adsmc.ComputedTorque(fixture_robot), reference, 0.5, q0=[0.05, 0.1])
            for reference in (sinusoid, as_class)]
    np.testing.assert_allclose(runs[0].q, runs[1].q, atol=1e-12)
    assert isinstance(adsmc.Scenario(fixture_robot, sinusoid, 0.1).reference, adsmc.FunctionReference)


@pytest.mark.parametrize("function, message", [
    (lambda t: (np.zeros(2), np.zeros(3), np.zeros(2)), "the reference function's v_d at t = 0 s must have 2 values, got "
     "shape (3,)"),
    (lambda t: (np.zeros(2), np.zeros(2)), "the reference function must return (q_d, v_d, a_d), at t = 0 s got"),
    (lambda t: (np.array([0.0, np.nan if t > 0.05 else 0.0]), np.zeros(2), np.zeros(2)),
     "the reference's q_d is not finite at t = 0.051 s on joint 'elbow': nan"),
    (lambda t: 1 / 0, "the reference function raised ZeroDivisionError at t = 0 s: 'division by zero'"),
    (lambda t: (np.array([3.0 * t, 0.0]), np.zeros(2), np.zeros(2)),
     "the reference leaves the limits [-1.75, 1.75] of joint 'base_yaw' at t = 0.584 s: q_d = 1.752"),
])
def test_a_callable_that_returns_the_wrong_thing_is_refused_naming_the_time(fixture_robot, function, message):
    with pytest.raises(adsmc.TrajectoryError) as caught:
        adsmc.Scenario(fixture_robot, function, 2.0)
    assert message in str(caught.value), str(caught.value)


class Sizeless(adsmc.Reference):
    """A reference of one's own that never calls Reference.__init__."""

    def __init__(self):
        pass

    def sample(self, times):
        return np.zeros((len(times), 2)), np.zeros((len(times), 2)), np.zeros((len(times), 2))


class Chirp(adsmc.Reference):
    """A reference of one's own, not an offset: a chirp on the first joint, and what it says
    of the run (the first joint's distance to the reference)."""

    def __init__(self, robot):
        super().__init__(robot=robot)

    def sample(self, times):
        times = np.asarray(times, dtype=float)
        q = np.zeros((times.size, 2))
        q[:, 0] = 0.2 * np.sin(times**2)
        v, a = np.zeros_like(q), np.zeros_like(q)
        v[:, 0] = 0.4 * times * np.cos(times**2)
        a[:, 0] = 0.4 * np.cos(times**2) - 0.8 * times**2 * np.sin(times**2)
        return q, v, a

    def extras(self, t, q):
        return {"chirp_gap": np.abs(q[:, 0] - self.sample(t)[0][:, 0])}


def test_a_reference_that_forgets_its_sizes_is_told_how_to_give_them(fixture_robot):
    with pytest.raises(adsmc.TrajectoryError) as caught:
        adsmc.Scenario(fixture_robot, Sizeless(), 0.1)
    assert str(caught.value) == ("Sizeless must set its sizes nq and nv (Reference.__init__(self, nq, nv) or robot=), as "
                                 "adsmc.Reference's doc says")


class Reporting(adsmc.ComputedTorque):
    """A controller of one's own that reports two signals: a number and one per joint."""

    signal_names = ("effort", "error")

    def law(self, t, q, v, q_d, v_d, a_d):
        tau = super().law(t, q, v, q_d, v_d, a_d)
        self.effort, self.error = float(np.abs(tau).sum()), self.dynamics.difference_unchecked(q, q_d)
        return tau


class Silent(adsmc.ComputedTorque):
    signal_names = ("effort",)


def test_a_references_and_a_controllers_signals_are_recorded_with_the_run(fixture_robot, tmp_path):
    result = adsmc.simulate(fixture_robot, Reporting(fixture_robot), Chirp(fixture_robot), 0.3, record_every=2)
    assert set(result.extras) == {"chirp_gap", "effort", "error"}
    assert result.extras["effort"].shape == (result.t.size,) and result.extras["error"].shape == (result.t.size, 2)
    np.testing.assert_allclose(result.extras["effort"], np.abs(result.tau).sum(axis=1), rtol=1e-12)
    np.testing.assert_allclose(result.extras["chirp_gap"], np.abs(result.e[:, 0]), atol=1e-12)
    frame = result.to_dataframe()
    assert {"effort", "error_base_yaw", "error_elbow", "chirp_gap"} <= set(frame.columns)
    result.save(tmp_path / "r.npz")
    loaded = adsmc.load_result(tmp_path / "r.npz")
    assert set(loaded.extras) == set(result.extras)
    np.testing.assert_array_equal(loaded.extras["error"], result.extras["error"])


def test_a_signal_declared_and_never_set_is_named(fixture_robot):
    with pytest.raises(adsmc.InputError) as caught:
        adsmc.simulate(fixture_robot, Silent(fixture_robot), Chirp(fixture_robot), 0.01)
    assert str(caught.value) == "Silent declares the signal 'effort' (signal_names) but has no attribute 'effort' after compute"


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_a_csv_trajectory_runs_from_the_command_line(tmp_path, robot):
    loaded = adsmc.load_robot(robot)
    t = np.linspace(0.0, 0.5, 26)
    q = loaded.home[None, :] + 0.05 * (1 - np.cos(2 * np.pi * t))[:, None]  # from rest, as a planner's path starts
    path = tmp_path / "q.csv"
    path.write_text("\n".join([",".join(["t", *loaded.joint_names])]
                              + [",".join(f"{x:.17g}" for x in (ti, *qi)) for ti, qi in zip(t, q)]) + "\n")
    done = run_cli("run", robot, "--trajectory", path, "--controller", "adsmc", "--json", tmp_path / "r.json")
    assert done.returncode == 0, done.stderr
    written = json.loads((tmp_path / "r.json").read_text())
    assert written["duration"] == pytest.approx(0.5) and max(written["runs"][0]["rmse"]) < 0.02  # UR5's wrist 3 the worst
    assert not written["runs"][0]["flags"]
