"""Metrics (adsmc.sim.metrics) and the paper's figures (adsmc.plots) on hand-made results."""

import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import adsmc
from adsmc.plots import save_figure


def made_result(e, tau, t, q_d, d_hat=None, d_true=None):
    n = e.shape[1]
    return adsmc.Result(
        t=t, q=q_d + e, v=np.zeros_like(e), tau=tau, q_d=q_d, v_d=np.zeros_like(e), e=e,
        d_hat=d_hat, d_true=d_true, gamma_hat=None, q_d_offset=q_d,
        joint_names=tuple(f"j{i}" for i in range(n)), robot="hand", controller="none", mode="sampled", dt=t[1] - t[0],
    )


def test_metrics_by_hand():
    t = np.linspace(0.0, 2.0, 201)
    q_d = np.column_stack([np.sin(t), 2 * np.sin(t)])  # ranges [0, 1] and [0, 2] over t in [0, 2]: bands 0.02, 0.04
    e = np.column_stack([0.1 * np.exp(-5 * t), np.where(t < 1.5, 0.2, 0.0)])
    tau = np.column_stack([np.where(np.arange(t.size) % 2, 1.0, -1.0), np.ones_like(t)])
    m = made_result(e, tau, t, q_d, d_hat=np.zeros_like(e), d_true=np.ones_like(e)).metrics()
    np.testing.assert_allclose(m["rmse"], np.sqrt(np.mean(e**2, axis=0)))
    np.testing.assert_allclose(m["mse"], np.mean(e**2, axis=0))
    np.testing.assert_allclose(m["max_error"], [0.1, 0.2])
    band = 0.04 * np.sin(t).max() / 2 * np.array([1.0, 2.0])
    first_inside = t[np.flatnonzero(0.1 * np.exp(-5 * t) <= band[0])[0]]
    np.testing.assert_allclose(m["settling_time"], [first_inside, 1.5])
    np.testing.assert_allclose(m["chattering"], [2.0 * 200 / 2.0, 0.0])  # |jump| 2 each of 200 steps over 2 s
    np.testing.assert_allclose(m["rms_torque"], [1.0, 1.0])
    np.testing.assert_allclose(m["observer_error_rms"], [1.0, 1.0])


def test_settling_never_and_absolute_bands():
    t = np.linspace(0.0, 1.0, 11)
    e = np.column_stack([np.full(11, 0.5), np.zeros(11)])
    result = made_result(e, np.zeros_like(e), t, np.column_stack([np.linspace(0, 2, 11), np.linspace(1, 0, 11)]))
    assert result.metrics()["settling_time"].tolist() == [np.inf, 0.0]
    assert result.metrics(band={"absolute": 0.6})["settling_time"].tolist() == [0.0, 0.0]
    still = made_result(e, np.zeros_like(e), t, np.ones_like(e))  # a reference that does not move has no band
    assert np.isnan(still.metrics()["settling_time"]).all()
    assert still.metrics(band={"absolute": [0.6, 0.1]})["settling_time"].tolist() == [0.0, 0.0]
    with pytest.raises(adsmc.InputError) as caught:
        result.metrics(band=1.5)
    assert str(caught.value) == "band (a fraction of the reference's motion) must be a number in (0, 1), got 1.5"
    with pytest.raises(adsmc.InputError) as caught:
        result.metrics(band={"absolute": [0.1, 0.0]})
    assert str(caught.value) == "band['absolute'] must be a number > 0 [rad or m] or 2 of them (one per joint), got [0.1, 0.0]"
    for bad in (True, "0.04", {"absolute": -1.0}, {"relative": 0.1}):
        with pytest.raises(adsmc.InputError, match="^band"):
            result.metrics(band=bad)


@given(offset=st.floats(-50, 50), amplitude=st.floats(0.01, 3), fraction=st.floats(0.001, 0.999))
def test_the_settling_band_follows_the_references_motion_not_its_offset(offset, amplitude, fraction):
    """Moving q_d by a constant (another neutral configuration) changes no settling time; the
    band is the fraction times the amplitude, so an error just inside it has settled."""
    t = np.linspace(0.0, 2 * np.pi, 401)
    q_d = amplitude * np.sin(t)[:, None]
    e = np.where(t < 1.0, 2 * fraction * amplitude, 0.999 * fraction * amplitude)[:, None]
    settle = [made_result(e, np.zeros_like(e), t, q_d + shift).metrics(band=fraction)["settling_time"][0] for shift in (0.0, offset)]
    assert settle[0] == settle[1] == t[np.flatnonzero(t >= 1.0)[0]]


def test_a_runs_torque_and_d_are_scaled_after_the_start_and_the_inset_covers_no_data():
    t = np.linspace(0.0, 2.0, 401)
    e = np.column_stack([np.exp(-t)])
    tau = np.column_stack([np.sin(3 * t)])
    tau[:4] = 1e4  # the start's spike: shown by the inset, not setting the axis
    d = np.column_stack([np.cos(t)])
    d_hat = d.copy()
    d_hat[:4] = -1e5
    figure = made_result(e, tau, t, np.zeros_like(e), d_hat=d_hat, d_true=d).plot()
    torque, disturbance = figure.axes[2], figure.axes[3]
    low, high = torque.get_ylim()
    assert high < 10 and low > -2 and disturbance.get_ylim()[0] > -2
    (inset,) = torque.child_axes
    assert inset.get_title() == "tau, t ≤ 0.1 s" and max(line.get_ydata().max() for line in inset.get_lines()) == 1e4
    inset_bottom = inset.get_position().y0  # figure coordinates
    top_of_data = torque.transData.transform((0, np.sin(3 * t[4:]).max()))[1]
    assert figure.transFigure.inverted().transform((0, top_of_data))[1] < inset_bottom


def test_the_band_of_a_continuous_joint_crossing_pi_is_its_amplitude(tree_robot):
    """yaw about pi: its offset from neutral wraps from pi to -pi, its motion is 0.3 rad."""
    centre = [np.pi, 0.0, 0.05, 0.0]  # one position per joint, angles for the continuous ones
    reference = adsmc.Sinusoid(centre, [0.3, 0.1, 0.02, 0.1], 0.5, robot=tree_robot)
    result = adsmc.simulate(tree_robot, adsmc.ComputedTorque(tree_robot), reference, 2.0, q0=reference(0.0)[0])
    assert np.ptp(result.q_d_offset[:, 0]) > 6  # wrapped
    shifted = adsmc.Result(**{**result.__dict__, "e": np.where(result.t[:, None] < 1.0, 0.013, 0.011) * np.ones_like(result.e)})
    settle = shifted.metrics(band=0.04)["settling_time"]  # bands 0.012 on yaw (0.04 x 0.3), ...
    assert settle[0] == result.t[np.flatnonzero(result.t >= 1.0)[0]]


def test_figure_of_a_run_has_the_papers_panels(tmp_path, fixture_robot):
    result = adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot), adsmc.Sinusoid([0, 0], 0.3, 0.5), 1.0, q0=[0.1, 0])
    figure = result.plot()
    assert len(figure.axes) == 4 * 2  # q, e, tau, D rows for 2 joints
    assert [len(axis.child_axes) for axis in figure.axes] == [0, 0, 0, 0, 1, 1, 0, 0]  # the torque insets
    path = save_figure(figure, tmp_path / "run.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    smc = adsmc.simulate(fixture_robot, adsmc.ClassicSMC(fixture_robot), adsmc.Sinusoid([0, 0], 0.3, 0.5), 1.0)
    assert len(smc.plot().axes) == 3 * 2  # no observer, no D row


def test_the_comparison_figure_puts_every_controller_on_the_same_axes(tmp_path, ur5):
    """|e| on a log scale, torque and D scaled to the run after its transient (a spike
    at t = 0 does not set them), joints wrapped four to a row, the gains as the caption."""
    from adsmc.plots import plot_comparison

    t = np.linspace(0.0, 2.0, 201)
    q_d = np.column_stack([np.sin(t + k) for k in range(6)])
    e = np.column_stack([np.full(201, 10.0 ** -k) for k in range(1, 7)])
    tau = np.ones((201, 6))
    tau[0] = 1e6  # the initial spike
    d = np.column_stack([np.cos(t)] * 6)
    runs = {"adsmc": made_result(e, tau, t, q_d, d_hat=d + 0.01, d_true=d), "ctc": made_result(2 * e, 2 * tau, t, q_d)}
    for result, gains in zip(runs.values(), ({"delta": [15.0] * 6, "c": [40.0, 41.0] + [40.0] * 4}, {"kp": 100.0})):
        result.info["gains"] = gains
    figure = plot_comparison(runs)
    visible = [axis for axis in figure.axes if axis.get_visible()]
    assert len(figure.axes) == 3 * 2 * 4 and len(visible) == 3 * 6  # |e|, tau, D for 6 joints in 2 rows of 4
    errors = [axis for axis in visible if axis.get_ylabel() == "|e| [rad]"]
    assert len(errors) == 6 and all(axis.get_yscale() == "log" for axis in errors)
    assert [line.get_label() for line in errors[0].get_lines()] == ["adsmc", "ctc"]
    assert errors[0].get_ylim()[0] < 0.1 and errors[5].get_ylim()[0] < 1e-6  # the steady error shows
    torques = [axis for axis in visible if axis.get_ylabel() == "tau [N·m]"]
    assert all(axis.get_ylim()[1] < 10 for axis in torques)  # 1e6 at t = 0 is clipped, not scaling
    estimates = [axis for axis in visible if axis.get_ylabel() == "D, D_hat [rad/s²]"]
    assert [line.get_label() for line in estimates[0].get_lines()] == ["D", "D_hat adsmc"]  # ctc has no observer
    caption = figure.texts[-1].get_text()
    assert caption == "gains: adsmc: delta=15, c=[40, 41, 40, 40, 40, 40]; ctc: kp=100"
    assert save_figure(figure, tmp_path / "c.png").read_bytes()[:4] == b"\x89PNG"
    long = "panda: " + "; ".join(f"a plant term number {k} the model does not know" for k in range(12))
    lines = plot_comparison(runs, long)._suptitle.get_text().split("\n")  # the robot file's plant, as adsmc run writes it
    assert len(lines) > 2 and " ".join(lines) == long and max(map(len, lines)) <= 14.4 * 72 / 6


@pytest.mark.slow
def test_adsmc_run_writes_the_comparison_beside_the_per_run_figures(tmp_path):
    from conftest import run_cli

    result = run_cli("run", "paper_2dof", "--duration", 0.2, "--out", tmp_path / "figs")
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == [
        "paper_2dof_adsmc.png", "paper_2dof_comparison.png", "paper_2dof_ctc.png", "paper_2dof_smc.png"]


def test_a_run_on_a_prismatic_joint_is_drawn_in_metres_and_newtons(tree_robot):
    from adsmc.plots import plot_comparison

    reference = adsmc.Sinusoid(tree_robot.home, [0.1, 0.1, 0.02, 0.1], 0.5, robot=tree_robot)
    runs = {name: adsmc.simulate(tree_robot, controller(tree_robot), reference, 0.2)
            for name, controller in (("adsmc", adsmc.ADSMC), ("ctc", adsmc.ComputedTorque))}
    assert runs["adsmc"].joint_units == ("rad", "rad", "m", "rad")
    assert runs["adsmc"].units("effort") == ("N·m", "N·m", "N", "N·m")
    for figure in (runs["adsmc"].plot(), plot_comparison(runs)):
        columns = [axis for axis in figure.axes if axis.get_title() in tree_robot.joint_names]
        assert [axis.get_title() for axis in columns] == list(tree_robot.joint_names)
        labelled = [axis for axis in figure.axes if axis.get_ylabel()]
        assert len(labelled) == len(figure.axes)  # every axis (the torque insets are the axes' children)
        for axis in labelled:  # the slide's column in m, N, m/s²; the others in rad, N·m, rad/s²
            slide = axis.get_position().x0 == columns[2].get_position().x0
            unit = axis.get_ylabel().split("[")[1]
            assert unit in (("m]", "N]", "m/s²]") if slide else ("rad]", "N·m]", "rad/s²]")), axis.get_ylabel()
    saved = runs["adsmc"]
    assert adsmc.Result(**{**saved.__dict__, "joint_units": ()}).joint_units == ("rad",) * 4  # made by hand: rad


@pytest.mark.slow
def test_many_joints_wrap_four_to_a_row_and_joints_picks_some():
    t = np.linspace(0.0, 1.0, 51)
    e = np.column_stack([np.full(51, 0.01)] * 17)
    result = made_result(e, np.ones_like(e), t, np.zeros_like(e))
    figure = result.plot()
    assert [axis.get_title() for axis in figure.axes if axis.get_title().startswith("j")] == [f"j{i}" for i in range(17)]
    assert figure.get_size_inches()[0] <= 4 * 3.6 + 1e-9  # 57 inches wide for 16 joints, before
    figure.canvas.draw()  # the title clears the first row's joint names
    assert figure._suptitle.get_window_extent().y0 > max(axis.title.get_window_extent().y1 for axis in figure.axes[:4])
    shown = [axis for axis in figure.axes if axis.get_visible() and axis.get_ylabel()]
    assert len(shown) == 17 * 3 and len(figure.axes) == 5 * 3 * 4  # 5 rows of 4 joints; 3 cells hidden
    some = result.plot(joints=["j3", 5])
    assert [axis.get_title() for axis in some.axes if axis.get_title().startswith("j")] == ["j3", "j5"]
    assert some.get_size_inches()[0] == 2 * 3.6
    numpy = result.plot(joints=np.array([5, 3]))  # numpy's integers are indices too
    assert [axis.get_title() for axis in numpy.axes if axis.get_title().startswith("j")] == ["j5", "j3"]
    for bad, message in (
        (["j17"], "joints must name some of j0, j1"),
        ([3, "j3"], "joints must name some of"),
        ([], "joints must name some of"),
        ("j3", "joints must be a list of joint names or indices, got 'j3'"),
        ([True], "joints must be a list of joint names or indices, got [True]"),
        ([17], "joints must name some of"),
        ((j for j in [1]), "joints must be a list of joint names or indices, got <generator"),
        ([-1], "joints must name some of"),
    ):
        with pytest.raises(adsmc.InputError, match="^" + re.escape(message)):
            result.plot(joints=bad)
