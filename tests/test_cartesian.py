"""The task-space reference (adsmc.sim.cartesian): UR5's tool0 on a circle of radius
0.1 m in the vertical x-z plane, centred on its position at home, one turn in 4 s at rest
at both ends, with and without its orientation held. The CLIK grid puts the frame on the
path, its v_d and a_d are the derivatives of q_d and v_d, and a_d needs both J' q' and the
pseudo-inverse's rate (redundant task); every path the robot cannot follow is refused,
naming the time and why; a closed-loop run records the frame error, which survives
save/load, the per-run figure draws it and the playback scene draws the target path.

Measured on the grid (dt = 1 ms, K = 100/s, lambda = 1e-3), pose task (position task):
the frame within 6.0e-8 m (3.2e-8 m) and 1.3e-8 rad of the path; |v_d - dq_d/dt| 8.1e-8
(7.4e-8) rad/s and |a_d - dv_d/dt| 2.8e-4 (2.1e-4) rad/s^2, |a_d| up to 3.2 (2.5) rad/s^2
(central differences); ADSMC on the nominal UR5 keeps tool0 within 5.6e-6 m RMS, 7.4e-5 m
max, 1.1e-5 rad RMS, 1.5e-4 rad max."""

import dataclasses
from types import SimpleNamespace

import meshcat
import numpy as np
import pinocchio as pin
import pytest

import adsmc
from adsmc.sim.cartesian import CartesianReference, frame_error
from adsmc.viz.scene import TARGET_PATH_COLOR, Recorder, RobotScene, css_color, frames_of, framing

WORLD = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: the circle: its samples, one turn in 4 s, a minimum-jerk angle (at rest at both ends)
TIMES = np.linspace(0.0, 4.0, 201)
_s = TIMES / 4.0
ANGLE = 2 * np.pi * _s**3 * (10 - 15 * _s + 6 * _s**2)


def tool_pose(robot, q) -> pin.SE3:
    data = pin.Data(robot.model)
    pin.framesForwardKinematics(robot.model, data, np.asarray(q, dtype=float))
    return data.oMf[robot.model.getFrameId("tool0")].copy()


@pytest.fixture(scope="module")
def home(ur5):
    return tool_pose(ur5, ur5.home)


@pytest.fixture(scope="module")
def circles(ur5, home):
    """The circle as a pose path (orientation held) and as a position path, by name."""
    positions = home.translation + 0.1 * np.column_stack([np.cos(ANGLE), np.zeros_like(ANGLE), np.sin(ANGLE)])
    held = np.repeat(home.rotation[None], TIMES.size, axis=0)
    return {"pose": CartesianReference(ur5, "tool0", TIMES, positions, held),
            "position": CartesianReference(ur5, "tool0", TIMES, positions)}


@pytest.fixture(scope="module")
def run(ur5, circles):
    """ADSMC on the nominal UR5 tracking the pose circle for 5 s (1 s held at its end)."""
    return adsmc.simulate(ur5, adsmc.ADSMC(ur5), circles["pose"], 5.0)


def poses(robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """tool0's positions (N, 3) and rotations (N, 3, 3) over the rows of q."""
    placed = [tool_pose(robot, row) for row in q]
    return np.array([m.translation for m in placed]), np.array([m.rotation for m in placed])


def rotation_angles(R_d: np.ndarray, R: np.ndarray) -> np.ndarray:
    return np.array([np.linalg.norm(pin.log3(a @ b.T)) for a, b in zip(R_d, R)])


@pytest.mark.parametrize("task", ["pose", "position"])
def test_the_grid_puts_the_frame_on_the_path(ur5, circles, task):
    """On the grid and between its points (the quintic Hermite interpolation), within
    1e-6 m and 1e-6 rad (measured 6.0e-8 m, 1.3e-8 rad)."""
    reference = circles[task]
    assert reference.grid[0] == 0.0 and reference.grid[-1] == 4.0 and reference.step == pytest.approx(1e-3)
    assert reference.task_error < 1e-6
    between = reference.grid[:-1:7] + 0.37 * reference.step
    for times, q in ((reference.grid, reference.q_grid), (between, reference.sample(between)[0])):
        p_d, R_d, _, _ = reference.task(times)
        p, R = poses(ur5, q)
        assert np.linalg.norm(p - p_d, axis=1).max() < 1e-6
        if task == "pose":
            assert rotation_angles(R_d, R).max() < 1e-6
    assert np.abs(reference.q_grid[0] - ur5.home).max() > 0.05  # the IK moved it from home onto the circle's start


@pytest.mark.parametrize("task", ["pose", "position"])
def test_v_d_and_a_d_are_the_derivatives_of_q_d_and_v_d(circles, task):
    """Central differences on the grid: v_d within 1e-6 rad/s of dq_d/dt (measured 8.1e-8),
    a_d within 1e-3 rad/s^2 of dv_d/dt (measured 2.8e-4, of |a_d| up to 3.2 rad/s^2); the
    sampled reference is the grid at grid times, holds its ends, and between grid points
    its v_d and a_d are again the derivatives of its q_d and v_d."""
    reference = circles[task]
    q, v, a, h = reference.q_grid, reference.v_grid, reference.a_grid, reference.step
    assert np.abs(v[1:-1] - (q[2:] - q[:-2]) / (2 * h)).max() < 1e-6
    assert np.abs(a[1:-1] - (v[2:] - v[:-2]) / (2 * h)).max() < 1e-3
    assert np.abs(a).max() > 1.0  # a_d is not small: the bound above means something
    sampled = reference.sample(reference.grid)
    for ours, grid in zip(sampled, (q, v, a)):
        np.testing.assert_allclose(ours, grid, rtol=0, atol=1e-12)
    between, dt = reference.grid[100:-100:50] + 0.41 * h, 1e-5
    (q0, v0, _), (q1, v1, a1), (q2, v2, _) = (reference.sample(between + d) for d in (-dt, 0.0, dt))
    assert np.abs((q2 - q0) / (2 * dt) - v1).max() < 1e-6 and np.abs((v2 - v0) / (2 * dt) - a1).max() < 1e-3
    held_q, held_v, held_a = reference.sample(np.array([-1.0, 4.5, 100.0]))
    np.testing.assert_allclose(held_q, [q[0], q[-1], q[-1]], rtol=0, atol=1e-12)
    assert not held_v.any() and not held_a.any()
    assert reference.duration == 4.0


def terms(robot, reference, k: int) -> tuple:
    """At grid point k: J+ J' v (J' v the frame's classical acceleration at (q, v, 0), as
    Pinocchio gives it) and the pseudo-inverse's rate term (I - J+ J) J'^T y."""
    model, data, frame = robot.model, pin.Data(robot.model), robot.model.getFrameId("tool0")
    p_d, R_d, dx_d, _ = reference.task(reference.grid[k:k + 1])
    q, v, rows = reference.q_grid[k], reference.v_grid[k], 3 if R_d is None else 6
    J = pin.computeFrameJacobian(model, data, q, frame, WORLD)[:rows]
    A = J @ J.T + reference.damping**2 * np.eye(rows)
    pin.forwardKinematics(model, data, q, v, 0 * v)
    classical = pin.getFrameClassicalAcceleration(model, data, frame, WORLD)
    J_dot_v = np.concatenate([classical.linear, classical.angular])[:rows]
    placed = pin.updateFramePlacement(model, data, frame)
    e = np.concatenate([p_d[0] - placed.translation] + ([] if R_d is None else [pin.log3(R_d[0] @ placed.rotation.T)]))
    y = np.linalg.solve(A, dx_d[0] + reference.gain * e)
    pin.computeJointJacobiansTimeVariation(model, data, q, v)
    J_dot = pin.getFrameJacobianTimeVariation(model, data, frame, WORLD)[:rows]
    np.testing.assert_allclose(J_dot @ v, J_dot_v, atol=1e-12)  # the J' the CLIK uses gives the classical acceleration
    pseudo_inverse = J.T @ np.linalg.inv(A)
    return pseudo_inverse @ J_dot_v, (np.eye(robot.nv) - pseudo_inverse @ J) @ (J_dot.T @ y)


def test_a_d_needs_the_J_dot_v_term_and_for_a_redundant_task_the_pseudo_inverses_rate(ur5, circles):
    """At every 20th grid point: a_d without J+ J' v is off dv/dt by 0.76 rad/s^2 (pose
    task) and 0.41 rad/s^2 (position task), against 1.6e-4 and 1.5e-4 with it; the
    position task (3 rows, 6 joints) without the pseudo-inverse's rate by 0.027 rad/s^2;
    the pose task's (J square) is of order lambda^2 / sigma^2 (measured 1.8e-5 rad/s^2)."""
    for task, null_space_matters in (("pose", False), ("position", True)):
        reference = circles[task]
        points = np.arange(1, reference.grid.size - 1, 20)
        fd = (reference.v_grid[points + 1] - reference.v_grid[points - 1]) / (2 * reference.step)
        with_both = np.abs(reference.a_grid[points] - fd).max()
        J_dot_term, null_term = map(np.array, zip(*(terms(ur5, reference, k) for k in points)))
        assert np.abs(reference.a_grid[points] + J_dot_term - fd).max() > 0.3 > 1000 * with_both
        without_null = np.abs(reference.a_grid[points] - null_term - fd).max()
        assert without_null > 0.02 > 50 * with_both if null_space_matters else np.abs(null_term).max() < 1e-4


def test_a_robot_with_continuous_and_prismatic_joints_follows_a_path(tree_robot):
    """The test tree's slider (under the continuous yaw, the shoulder and the slide) on a
    circle of radius 0.02 m in 2 s: its q_d keeps the yaw's (cos, sin) on the unit circle
    and puts the frame on the path, also between grid points, within 1e-6 m (measured
    7e-9 m)."""
    data, frame = pin.Data(tree_robot.model), tree_robot.model.getFrameId("slider")
    pin.framesForwardKinematics(tree_robot.model, data, tree_robot.home)
    times = np.linspace(0.0, 2.0, 41)
    s = times / 2.0
    angle = 2 * np.pi * s**3 * (10 - 15 * s + 6 * s**2)
    path = data.oMf[frame].translation + 0.02 * np.column_stack([np.cos(angle) - 1, np.sin(angle), np.zeros_like(angle)])
    reference = CartesianReference(tree_robot, "slider", times, path)
    sampled = np.linspace(0.0, 2.0, 777)
    q_d = reference.sample(sampled)[0]
    assert np.abs(np.hypot(q_d[:, 0], q_d[:, 1]) - 1).max() < 1e-12
    assert np.ptp(np.arctan2(q_d[:, 1], q_d[:, 0])) > 0.02  # the yaw turns
    assert np.linalg.norm(reference.extras(sampled, q_d)["frame_position_error"], axis=1).max() < 1e-6


def straight_to(home: pin.SE3, goal: pin.SE3, duration: float = 2.0, rotations: bool = True) -> tuple:
    """A path from the home pose to ``goal`` in ``duration``, at rest at both ends."""
    times = np.linspace(0.0, duration, 21)
    s = times / duration
    s = s**3 * (10 - 15 * s + 6 * s**2)
    positions = home.translation + s[:, None] * (goal.translation - home.translation)
    turn = pin.log3(goal.rotation @ home.rotation.T)
    return times, positions, np.array([pin.exp3(x * turn) @ home.rotation for x in s]) if rotations else None


def test_paths_the_robot_cannot_follow_are_refused_naming_the_time(ur5, home):
    """Out of reach (a point 3 m away: from the start; or moved to during the path),
    through a singularity (UR5 stretched straight up), past a joint's limits (the tool
    turned 7 rad about its own axis: wrist 3 past 2 pi)."""
    far = pin.SE3(home.rotation, home.translation + [3.0, 0.0, 0.0])
    times = np.linspace(0.0, 2.0, 21)
    with pytest.raises(adsmc.TrajectoryError, match=r"^the frame's path is unreachable at t = 0 s: the inverse kinematics "
                                                    r"from q0 ends 2\.\d+ m and .* rad from the path's start after 50 steps"):
        CartesianReference(ur5, "tool0", times, np.repeat(far.translation[None], 21, axis=0),
                           np.repeat(home.rotation[None], 21, axis=0))
    with pytest.raises(adsmc.TrajectoryError, match=r"^the frame's path is unreachable at t = 0\.\d+ s: the inverse "
                                                    r"kinematics leaves the frame .* m from it \(tolerance 0\.0001\)"):
        CartesianReference(ur5, "tool0", *straight_to(home, far, rotations=False))
    upright = tool_pose(ur5, [0.0, -np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.0])
    with pytest.raises(adsmc.TrajectoryError, match=r"^the frame's path passes through a singularity at t = 1\.\d+ s: "
                                                    r"the smallest singular value of J is 0\.00\d+, below 0\.01$"):
        CartesianReference(ur5, "tool0", *straight_to(home, upright))
    s = times / 2.0
    turned = [home.rotation @ pin.exp3(np.array([0.0, 0.0, 7.0 * x])) for x in s**3 * (10 - 15 * s + 6 * s**2)]
    with pytest.raises(adsmc.TrajectoryError, match=r"^the frame's path takes joint 'wrist_3_joint' past its limits "
                                                    r"\[-6\.28319, 6\.28319\] at t = 1\.\d+ s: q_d = 6\.28\d+$"):
        CartesianReference(ur5, "tool0", times, np.repeat(home.translation[None], 21, axis=0), np.array(turned))


@pytest.mark.parametrize("change, message", [
    ({"frame": "tool"}, r"frame must be a frame of 'ur5', got 'tool' \(its frames include \.\.\., .*, ee_link, tool0\)$"),
    ({"frame": 3}, r"frame must be a string, got 3"),
    ({"positions": np.zeros((5, 2))}, r"positions must have shape \(5, 3\) \(one row per time\), got shape \(5, 2\)$"),
    ({"positions": np.zeros((4, 3))}, r"positions must have shape \(5, 3\) \(one row per time\), got shape \(4, 3\)$"),
    ({"positions": [["a", "b", "c"]] * 5}, r"positions must be an array of numbers of shape \(5, 3\)"),
    ({"positions": np.where(np.arange(15).reshape(5, 3) == 7, np.nan, 0.5)}, r"positions must be finite, got nan at row 2$"),
    ({"rotations": np.zeros((5, 3))}, r"rotations must have shape \(5, 3, 3\) \(one row per time\), got shape \(5, 3\)$"),
    ({"rotations": np.repeat(2 * np.eye(3)[None], 5, axis=0)},
     r"rotations\[0\] \(t = 0 s\) must be a rotation matrix \(orthonormal, determinant \+1\), got one with max "
     r"\|R\^T R - I\| = 3"),
    ({"rotations": np.repeat(np.diag([1.0, 1.0, -1.0])[None], 5, axis=0)}, r"rotations\[0\] .* and determinant -1$"),
    ({"times": [0.0, 1.0, 1.0, 2.0, 3.0]}, r"times must be at least 2 strictly increasing times \[s\], got \[0\.0, 1\.0, 1\.0"),
    ({"times": [0.0, 1.0, np.inf, 2.0, 3.0]}, r"times \[s\] must be a list of finite numbers, got"),
    ({"gain": 2000.0},
     r"gain \* dt must be <= 1 \(the CLIK error decays by 1 - gain dt per step\), got 2000 1/s \* 0\.001 s = 2$"),
    ({"damping": 0.0}, r"damping must be a number > 0, got 0\.0$"),
    ({"dt": -1.0}, r"dt must be a number > 0 \[s\], got -1\.0$"),
])
def test_malformed_paths_are_refused(ur5, home, change, message):
    arguments = {"frame": "tool0", "times": np.arange(5.0), "positions": np.repeat(home.translation[None], 5, axis=0),
                 "rotations": np.repeat(home.rotation[None], 5, axis=0), **change}
    with pytest.raises(adsmc.TrajectoryError, match="^" + message):
        CartesianReference(ur5, **arguments)


def test_a_robot_that_is_not_a_robot_dynamics_is_refused(home):
    with pytest.raises(adsmc.InputError, match=r"^robot must be an adsmc RobotDynamics \(adsmc.load_robot\), got PaperTwoDof$"):
        CartesianReference(adsmc.PaperTwoDof(), "tool0", [0.0, 1.0], np.zeros((2, 3)))


def test_a_closed_loop_run_records_the_frame_error(ur5, circles, run):
    """ADSMC on the nominal UR5: tool0 within 1e-5 m RMS and 1.5e-4 m max of the circle,
    2e-5 rad RMS and 3e-4 rad max of its orientation (measured 5.6e-6 m, 7.4e-5 m,
    1.1e-5 rad, 1.5e-4 rad); the extras are the target and p_d - p(q) of the run's q."""
    extras = run.extras
    assert {name: values.shape for name, values in extras.items()} == {
        name: (5001, 3) for name in ("frame_position_error", "frame_rotation_error", "frame_target")}
    rows = np.arange(0, 5001, 250)
    p, R = poses(ur5, run.q[rows])
    target, R_d, _, _ = circles["pose"].task(np.minimum(run.t[rows], 4.0))  # held at its end after 4 s
    np.testing.assert_allclose(extras["frame_target"][rows], target, atol=1e-15)
    np.testing.assert_allclose(extras["frame_position_error"][rows], target - p, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(extras["frame_rotation_error"][rows], axis=1), rotation_angles(R_d, R), atol=1e-9)
    error = frame_error(run)
    assert error["position_rms"] < 1e-5 and error["position_max"] < 1.5e-4
    assert error["rotation_rms"] < 2e-5 and error["rotation_max"] < 3e-4
    assert error["position_max"] == pytest.approx(np.linalg.norm(extras["frame_position_error"], axis=1).max())
    position_only = dataclasses.replace(run, extras={k: v for k, v in extras.items() if k != "frame_rotation_error"})
    assert sorted(frame_error(position_only)) == ["position_max", "position_rms"]


def test_frame_error_of_a_run_without_one_says_so(fixture_robot):
    result = adsmc.simulate(fixture_robot, adsmc.ComputedTorque(fixture_robot), adsmc.Sinusoid([0, 0], 0.3, 0.5), 0.01)
    with pytest.raises(adsmc.InputError, match=r"^frame_error needs a run that tracked a CartesianReference \(its extras "
                                               r"hold frame_position_error\), got a Result whose extras hold nothing$"):
        frame_error(result)


@pytest.mark.slow
def test_adsmc_tracks_the_circle_on_the_robot_files_plant(ur5, circles):
    """examples/cartesian_circle.py's run: a 2 kg payload, friction and the URDF's torque
    limits the model does not know; within 1.5 mm RMS and 2.5 mm max, 2 mrad RMS and 3.5
    mrad max (measured 1.17, 1.94 mm; 1.49, 2.68 mrad)."""
    scenario = adsmc.robot_scenario(ur5).replace(reference=circles["pose"], duration=5.0)
    error = frame_error(scenario.run(scenario.controller("adsmc")))
    assert error["position_rms"] < 1.5e-3 and error["position_max"] < 2.5e-3
    assert error["rotation_rms"] < 2e-3 and error["rotation_max"] < 3.5e-3


def test_save_and_load_keep_the_frame_error(run, tmp_path):
    loaded = adsmc.load_result(run.save(tmp_path / "run.npz"))
    assert sorted(loaded.extras) == sorted(run.extras)
    for name, values in run.extras.items():
        np.testing.assert_array_equal(loaded.extras[name], values)
    columns = loaded.to_dataframe().columns
    assert all(f"{name}_{i}" in columns for name in run.extras for i in range(3))


def test_the_figure_has_the_frame_panel(run):
    """Below the joints' grid, the figure's width: |p_d - p| [m] and, on a second axis,
    the rotation angle [rad]; a position task's run has the first alone; every text drawn
    as given (not mathtext)."""
    import matplotlib.pyplot as plt

    for extras, twins in ((run.extras, 2), ({k: v for k, v in run.extras.items() if k != "frame_rotation_error"}, 1)):
        figure = dataclasses.replace(run, extras=extras).plot(joints=[0])
        assert len(figure.axes) == 4 + twins  # q, e, tau, D of the joint; the panel (and its second axis)
        panel = next(axis for axis in figure.axes if axis.get_ylabel() == "|p_d - p| [m]")
        assert panel.get_title() == "frame tracking error"
        grid = figure.axes[:4]  # the joint's q, e, tau, D
        assert panel.get_position().y1 < min(axis.get_position().y0 for axis in grid)  # below every joint's axes
        left, right = min(axis.get_position().x0 for axis in grid), max(axis.get_position().x1 for axis in grid)
        assert panel.get_position().x0 == pytest.approx(left, abs=0.02) and panel.get_position().x1 > right - 0.15
        (line,) = panel.get_lines()
        np.testing.assert_array_equal(line.get_ydata(), np.linalg.norm(run.extras["frame_position_error"], axis=1))
        legend = panel.get_legend().get_texts()
        drawn = [panel.title, panel.xaxis.label, panel.yaxis.label, *legend]
        if twins == 2:
            angle = next(axis for axis in figure.axes if axis.get_ylabel() == "rotation angle [rad]")
            np.testing.assert_array_equal(angle.get_lines()[0].get_ydata(),
                                          np.linalg.norm(run.extras["frame_rotation_error"], axis=1))
            drawn.append(angle.yaxis.label)
        assert [text.get_text() for text in legend] == ["|p_d - p|", "rotation angle"][:twins]
        assert not [text.get_text() for text in drawn if text.get_parse_math()]
        plt.close(figure)


def test_the_scene_draws_the_target_path(ur5, run):
    """As export_html stages it: the target path's line holds the run's frame_target at
    the display frames, in its own colour, in the legend, and the camera is fitted to it
    with the rest."""
    recorder = Recorder()
    scene = RobotScene(meshcat.Visualizer(window=recorder), ur5)
    frames = frames_of(ur5, run)
    scene.stage(frames)
    commands = {(c["type"], c["path"], c.get("property")): c for c in recorder.commands}
    line = commands[("set_object", "/meshcat/paths/target", None)]["object"]
    points = np.frombuffer(line["geometries"][0]["data"]["attributes"]["position"]["array"].data, np.float32).reshape(-1, 3)
    index = np.rint(frames.t / run.dt).astype(int)  # the recorded sample each frame shows (every run.dt)
    np.testing.assert_array_equal(points, run.extras["frame_target"][index].astype(np.float32))
    assert np.ptp(points, axis=0) == pytest.approx([0.2, 0.0, 0.2], abs=1e-3)  # the circle, in the x-z plane
    assert (line["object"]["type"], line["materials"][0]["color"]) == ("Line", TARGET_PATH_COLOR)
    legend = commands[("set_property", "/Legend", "legend")]["value"]["entries"]
    assert [(e["label"], e["colors"], e["kind"]) for e in legend[-3:]] == [
        ("actual path", ["#d62728"], "line"), ("reference path", ["#3366cc"], "line"),
        ("target path", [css_color(TARGET_PATH_COLOR)], "line")]
    (run_path, robot), (reference, ghost) = scene.sweep(frames.q), scene.sweep(frames.q_d)
    target, offset = framing(np.concatenate([robot, ghost, run_path, reference, frames.target]))
    camera = "/Cameras/default/rotated/<object>"
    x, z, minus_y = commands[("set_property", camera, "position")]["value"]
    np.testing.assert_allclose([x, -minus_y, z], target + offset, atol=1e-9)



def test_a_scene_without_paths_draws_no_target_and_a_malformed_target_is_refused(fixture_robot):
    q = np.array([fixture_robot.home] * 2)
    run = SimpleNamespace(t=np.array([0.0, 1.0]), q=q, q_d=q, controller="test", extras={"frame_target": np.zeros((2, 3))})
    recorder = Recorder()
    RobotScene(meshcat.Visualizer(window=recorder), fixture_robot).stage(frames_of(fixture_robot, run), path=False)
    assert not [c for c in recorder.commands if c["path"].startswith("/meshcat/paths")]
    run.extras["frame_target"] = np.zeros((2, 2))
    with pytest.raises(adsmc.InputError, match=r"^the result's extra 'frame_target' must have shape \(2, 3\) \(one position "
                                               r"per sample\), got shape \(2, 2\)$"):
        frames_of(fixture_robot, run)
