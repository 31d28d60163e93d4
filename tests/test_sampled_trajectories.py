"""Trajectory (adsmc.sim.sampled): a planner's samples as a C2 reference, exact at the
samples; continuous joints across ±pi; CSV and npz files, and every malformed one;
closed-loop runs on UR5 and the Panda."""

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.interpolate import BPoly, CubicSpline

import adsmc
from adsmc.sim.sampled import Trajectory

GIVEN = ("q", "q, v", "q, v, a")
FINITE = dict(allow_nan=False, allow_infinity=False, allow_subnormal=False)  # a subnormal a loses its last bit in a / 2


def samples(robot, given="q, v, a", count=21, duration=2.0):
    """(t, q, v, a) of a smooth motion about ``robot``'s home, sampled at ``count``
    unevenly spaced times; v and a None where not ``given``."""
    t = np.linspace(0.0, duration, count) ** 1.2 / duration**0.2
    frequencies = np.linspace(0.3, 0.6, robot.nv)
    phase = 2 * np.pi * np.outer(t, frequencies)
    q = robot.home + 0.2 * np.sin(phase)
    v = 0.2 * 2 * np.pi * frequencies * np.cos(phase)
    a = -0.2 * (2 * np.pi * frequencies) ** 2 * np.sin(phase)
    return t, q, v if "v" in given else None, a if "a" in given else None


def one_sided(reference, knots, eps):
    """(dq, v, a) just left and just right of each knot: linear extrapolation from eps
    and 2 eps away, exact for a function linear there, so a jump at the knot shows."""
    def limit(step):
        near, far = reference.offset(knots + step), reference.offset(knots + 2 * step)
        return [2 * x - y for x, y in zip(near, far)]

    return limit(-eps), limit(eps)


def assert_c2(reference, knots, rtol=1e-7):
    """q, v and a continuous across the interior ``knots``."""
    eps = 1e-6 * np.diff(knots).min()
    left, right = one_sided(reference, knots[1:-1], eps)
    scales = reference.offset((knots[:-1] + np.linspace(0.0, 1.0, 33)[:, None] * np.diff(knots)).ravel())
    for name, x, y, over in zip(("q", "v", "a"), left, right, scales):
        scale = 1.0 + np.abs(over).max()
        assert np.abs(x - y).max() <= rtol * scale, f"{name} jumps by {np.abs(x - y).max():.3g} at a knot"


def write_csv(path, robot, t, q, v=None, a=None, order=None):
    """The samples as a trajectory CSV file, columns in ``order`` (default: as listed),
    each number as its shortest repr, which float reads back exactly."""
    columns = {"t": t} | {name: q[:, i] for i, name in enumerate(robot.joint_names)}
    for quantity, values in (("velocity", v), ("acceleration", a)):
        if values is not None:
            columns |= {f"{name}.{quantity}": values[:, i] for i, name in enumerate(robot.joint_names)}
    names = order or list(columns)
    lines = [",".join(names)] + [",".join(repr(float(columns[name][k])) for name in names) for k in range(len(t))]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def panda():
    return adsmc.load_robot("panda")


@pytest.mark.parametrize("given", GIVEN)
def test_exact_at_the_samples_and_held_outside(ur5, given):
    t, q, v, a = samples(ur5, given)
    trajectory = Trajectory.from_samples(t, q, v, a, robot=ur5)
    q_d, v_d, a_d = trajectory.sample(t)
    np.testing.assert_allclose(q_d, q, rtol=0, atol=1e-12)
    if v is not None:  # reproduced at the knots, the first and the last included
        np.testing.assert_array_equal(v_d, v)
    if a is not None:
        np.testing.assert_array_equal(a_d, a)
    assert trajectory.duration == t[-1] and trajectory.highest_frequency() is None
    before, after = trajectory.sample([-1.0]), trajectory.sample([t[-1] + 1e-9, 50.0])
    np.testing.assert_allclose(before[0][0], q[0], atol=1e-12)
    np.testing.assert_allclose(after[0], [q[-1], q[-1]], atol=1e-12)
    assert not np.any(before[1]) and not np.any(before[2]) and not np.any(after[1]) and not np.any(after[2])
    np.testing.assert_array_equal(trajectory.samples.t, t)  # what was given, as given
    assert (trajectory.samples.v is None) == (v is None) and not trajectory.samples.q.flags.writeable


@pytest.mark.parametrize("given", GIVEN)
def test_twice_continuously_differentiable(ur5, given):
    t, q, v, a = samples(ur5, given)
    assert_c2(Trajectory.from_samples(t, q, v, a, robot=ur5), t)


@pytest.mark.parametrize("given", GIVEN)
def test_velocity_and_acceleration_are_the_derivatives(ur5, given):
    t, q, v, a = samples(ur5, given)
    trajectory = Trajectory.from_samples(t, q, v, a, robot=ur5)
    inside = np.concatenate([t[:-1] + fraction * np.diff(t) for fraction in (0.13, 0.5, 0.81)])
    h = 1e-5
    _, v_d, a_d = trajectory.sample(inside)
    (q_plus, v_plus, _), (q_minus, v_minus, _) = trajectory.sample(inside + h), trajectory.sample(inside - h)
    np.testing.assert_allclose(v_d, (q_plus - q_minus) / (2 * h), rtol=0, atol=1e-7)
    np.testing.assert_allclose(a_d, (v_plus - v_minus) / (2 * h), rtol=0, atol=1e-6)


def test_the_pieces_are_the_stated_interpolants(fixture_robot):
    """q, v, a: scipy's quintic Hermite (BPoly.from_derivatives); q, v: the same with a
    the slope of the not-a-knot cubic spline of v; q: the clamped cubic spline."""
    t, q, v, a = samples(fixture_robot, count=9)
    times = np.linspace(0.0, t[-1], 301)
    hermite = BPoly.from_derivatives(t, np.stack([q, v, a], axis=1))
    np.testing.assert_allclose(Trajectory(t, q, v, a).sample(times)[0], hermite(times), rtol=0, atol=1e-12)
    a_of_v = CubicSpline(t, v)(t, 1)
    np.testing.assert_allclose(Trajectory(t, q, v).sample(times)[0],
                               BPoly.from_derivatives(t, np.stack([q, v, a_of_v], axis=1))(times), rtol=0, atol=1e-12)
    clamped = CubicSpline(t, q, bc_type="clamped")
    for nu, values in enumerate(Trajectory(t, q).sample(times)):
        np.testing.assert_allclose(values, clamped(times, nu), rtol=0, atol=1e-12)


def test_a_continuous_joint_turns_past_pi(tmp_path, tree_robot):
    """Angles wrapped into (-pi, pi], as a planner writes them: the joint moves on through
    pi at constant speed instead of turning back the long way."""
    t = np.linspace(0.0, 2.0, 41)
    turning = 2.8 + 0.5 * t  # through pi at t = 0.68 s
    wrapped = np.angle(np.exp(1j * turning))
    positions = np.stack([wrapped, 0.3 * t, 0.05 + 0.05 * t, -2 * wrapped], axis=1)  # the wrist at twice the speed back
    velocities = np.tile([0.5, 0.3, 0.05, -1.0], (t.size, 1))
    trajectory = Trajectory.from_samples(t, positions, velocities, robot=tree_robot)
    times = np.linspace(0.0, 2.0, 801)
    dq, v, _ = trajectory.offset(times)
    np.testing.assert_allclose(dq[:, [0, 3]], np.outer(times, [0.5, -1.0]), atol=1e-12)  # unwrapped: the offsets go on
    np.testing.assert_allclose(v[:, [0, 3]], np.tile([0.5, -1.0], (times.size, 1)), atol=1e-12)
    q_d = trajectory.sample(t)[0]
    np.testing.assert_allclose(np.arctan2(q_d[:, 1], q_d[:, 0]), wrapped, atol=1e-12)  # (cos, sin) of the given angles
    configurations = trajectory.samples.q
    same = Trajectory.from_samples(t, configurations, velocities, robot=tree_robot)  # as configurations: the same
    np.testing.assert_allclose(same.sample(times)[0], trajectory.sample(times)[0], atol=1e-12)
    read = Trajectory.from_csv(write_csv(tmp_path / "turn.csv", tree_robot, t, positions, velocities), tree_robot)
    np.testing.assert_array_equal(read.sample(times)[0], trajectory.sample(times)[0])  # a file gives the angles so too
    q_d, v_d, _ = trajectory.sample(times)
    h = 1e-6
    forward = np.array([tree_robot.difference(a, b) for a, b in zip(trajectory.sample(times - h)[0],
                                                                    trajectory.sample(times + h)[0])])
    np.testing.assert_allclose(v_d[1:-1], forward[1:-1] / (2 * h), atol=1e-6)  # v_d is dq/dt on the circle
    assert_c2(trajectory, t)


def test_a_continuous_joints_cos_sin_must_be_on_the_circle(tree_robot):
    configurations = np.tile(tree_robot.neutral(), (3, 1))
    configurations[2, 4:6] = (0.5, 0.5)
    with pytest.raises(adsmc.TrajectoryError) as caught:
        Trajectory.from_samples([0.0, 1.0, 2.0], configurations, robot=tree_robot)
    assert str(caught.value) == "q: the (cos, sin) of continuous joint 'wrist' must be on the unit circle, got (0.5, 0.5) at sample 2"


@pytest.mark.parametrize("given", GIVEN)
def test_files_read_back_the_same_trajectory(tmp_path, ur5, given):
    t, q, v, a = samples(ur5, given)
    expected = Trajectory.from_samples(t, q, v, a, robot=ur5)
    names = ["t", *ur5.joint_names] + [f"{name}.{quantity}" for quantity, values in (("velocity", v), ("acceleration", a))
                                       if values is not None for name in ur5.joint_names]
    shuffled = [names[i] for i in np.random.default_rng(3).permutation(len(names))]
    csv = write_csv(tmp_path / "plan.csv", ur5, t, q, v, a, order=shuffled)
    arrays = {"t": t, "q": q, "joint_names": np.array(ur5.joint_names)} | {
        name: values for name, values in (("v", v), ("a", a)) if values is not None}
    np.savez(tmp_path / "plan.npz", **arrays)
    times = np.linspace(-0.5, t[-1] + 0.5, 777)
    for read in (Trajectory.from_csv(csv, ur5), Trajectory.from_npz(tmp_path / "plan.npz", ur5),
                 Trajectory.from_file(str(csv), ur5), Trajectory.from_file(tmp_path / "plan.npz", ur5)):
        for got, want in zip(read.sample(times), expected.sample(times)):
            np.testing.assert_array_equal(got, want)


def test_a_csv_file_may_have_spaces_a_byte_order_mark_and_blank_lines(tmp_path, fixture_robot):
    path = tmp_path / "plan.csv"
    path.write_bytes("\ufefft, elbow ,base_yaw\n0.0, 0.1, -2e-1\n\n 1.5 ,+.5,0.\n\n".encode())
    trajectory = Trajectory.from_csv(path, fixture_robot)
    np.testing.assert_array_equal(trajectory.samples.q, [[-0.2, 0.1], [0.0, 0.5]])
    np.testing.assert_array_equal(trajectory.samples.t, [0.0, 1.5])


HEADER = "t,base_yaw,elbow\n"
CSV_CASES = {
    "empty": (b"", ": empty; expected a header line ('t' and one column per joint of 'paper_2dof') and at least 2 lines"),
    "not UTF-8": (HEADER.encode() + b"0,0,0\n1,\xff,0\n", ", line 3: expected UTF-8 text, got bytes that are not"),
    "not CSV": (HEADER + '0,0,0\n1,"0,0\n', ", line 3: expected CSV, got 'unexpected end of data'"),
    "another column": ("t,base_yaw,elbow,torque\n0,0,0,0\n1,0,0,0\n",
                       ", line 1, column 4: expected 't' or a joint of 'paper_2dof' (['base_yaw', 'elbow']), as is or with "
                       "'.velocity' or '.acceleration', got 'torque'"),
    "a repeated column": ("t,base_yaw,elbow,elbow\n", ", line 1, column 4: expected each column once, got 'elbow' again (column 3)"),
    "no t": ("base_yaw,elbow\n0,0\n1,0\n", ", line 1: expected a column 't' (the sample times [s]), got none"),
    "a missing joint": ("t,base_yaw\n0,0\n1,0\n", ", line 1: expected a column for each joint of 'paper_2dof', got none for joint 'elbow'"),
    "velocities of one joint": ("t,base_yaw,elbow,elbow.velocity\n",
                                ", line 1: expected a '<joint>.velocity' column for every joint or for none, got 1 of 2: none for "
                                "joint 'base_yaw'"),
    "accelerations without velocities": ("t,base_yaw,elbow,base_yaw.acceleration,elbow.acceleration\n0,0,0,0,0\n1,0,0,0,0\n",
                                         ", line 1: expected '<joint>.velocity' columns with the '<joint>.acceleration' ones, got none"),
    "header only": (HEADER, ": expected at least 2 lines of samples below the header, got 0"),
    "one sample": (HEADER + "0,0,0\n", ": expected at least 2 lines of samples below the header, got 1"),
    "a short line": (HEADER + "0,0,0\n1,0\n", ", line 3: expected 3 values (one per column of line 1), got 2"),
    "a word": (HEADER + "0,0,0\n1,abc,0\n", ", line 3, column 2 ('base_yaw'): expected a finite number in plain decimal text, got 'abc'"),
    "an empty value": (HEADER + "0,0,0\n1,0,\n", ", line 3, column 3 ('elbow'): expected a finite number in plain decimal text, got ''"),
    "nan": (HEADER + "0,0,0\n1,nan,0\n", ", line 3, column 2 ('base_yaw'): expected a finite number in plain decimal text, got 'nan'"),
    "inf": (HEADER + "0,0,0\ninf,0,0\n", ", line 3, column 1 ('t'): expected a finite number in plain decimal text, got 'inf'"),
    "underscores": (HEADER + "0,0,0\n1,1_0,0\n", ", line 3, column 2 ('base_yaw'): expected a finite number in plain decimal text, got '1_0'"),
    "hexadecimal": (HEADER + "0,0,0\n1,0x1,0\n", ", line 3, column 2 ('base_yaw'): expected a finite number in plain decimal text, got '0x1'"),
    "beyond a double": (HEADER + "0,0,0\n1,1e400,0\n",
                        ", line 3, column 2 ('base_yaw'): expected a finite number in plain decimal text, got '1e400' (1e400 is "
                        "beyond the largest number a double holds (it would be read as inf))"),
    "a negative time": (HEADER + "-1,0,0\n0,0,0\n", ", line 2, column 1 ('t'): expected a time >= 0 s, got -1.0"),
    "a time not after the last": (HEADER + "0,0,0\n1,0,0\n\n1.0,0,0\n", ", line 5, column 1 ('t'): expected a time after 1.0 s (the one before it), got 1.0"),
    "a long name": ("t,base_yaw,elbow," + "x" * 500 + "\n", ", line 1, column 4: expected 't' or a joint of 'paper_2dof'"),
}


@pytest.mark.parametrize("case", CSV_CASES)
def test_a_malformed_csv_file_is_refused_saying_where_and_why(tmp_path, fixture_robot, case):
    content, message = CSV_CASES[case]
    path = tmp_path / "plan.csv"
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    with pytest.raises(adsmc.TrajectoryError) as caught:
        Trajectory.from_csv(path, fixture_robot)
    assert str(caught.value).startswith(f"{path}{message}")
    assert len(str(caught.value)) - len(str(path)) < 500 and isinstance(caught.value, ValueError)


def npz_cases(tmp_path):
    t, q = np.array([0.0, 1.0, 2.0]), np.zeros((3, 2))
    broken = q.copy()
    broken[1, 1] = np.nan
    return {
        "not an archive": (b"t,base_yaw,elbow\n", ": expected an npz archive (numpy.savez) of arrays t, q and optionally v, a, "
                                                 "joint_names, got a file numpy cannot read as one: "),
        "object arrays": (dict(t=t, q=np.array([None, 1], dtype=object)), ": expected an npz archive (numpy.savez)"),
        "another array": (dict(t=t, q=q, tau=q), ": expected arrays t, q and optionally v, a, joint_names, got an array 'tau'"),
        "no q": (dict(t=t), ": expected an array 'q', got none (arrays: ['t'])"),
        "a without v": (dict(t=t, q=q, a=q), ": expected an array 'v' with the accelerations 'a', got none"),
        "joint names in another order": (dict(t=t, q=q, joint_names=np.array(["elbow", "base_yaw"])),
                                         ": expected joint_names ['base_yaw', 'elbow'] (the joints of 'paper_2dof', in order), "
                                         "got ['elbow', 'base_yaw']"),
        "joint names as numbers": (dict(t=t, q=q, joint_names=np.arange(2)), ": expected joint_names ['base_yaw', 'elbow'] (the "
                                                                            "joints of 'paper_2dof', in order), got an array of dtype int64"),
        "one time": (dict(t=t[:1], q=q[:1]), ": expected an array 't' of at least 2 sample times [s], got shape (1,)"),
        "times as text": (dict(t=np.array(["0", "1"]), q=q[:2]), ": expected an array 't' of at least 2 sample times [s], got dtype <U1"),
        "q of another shape": (dict(t=t, q=np.zeros((3, 3))), ": array 'q' must be an array of one row per sample (3), each of 2 "
                                                               "numbers, got shape (3, 3)"),
        "v of another shape": (dict(t=t, q=q, v=np.zeros(3)), ": array 'v' must be an array of one row per sample (3), each of 2 "
                                                              "numbers, got shape (3,)"),
        "q not finite": (dict(t=t, q=broken), ": array 'q' must be finite, got nan at sample 1, joint 'elbow'"),
        "t not finite": (dict(t=np.array([0.0, np.inf, 2.0]), q=q), ": array 't', row 1: expected a finite time, got inf"),
        "a negative time": (dict(t=t - 1, q=q), ": array 't', row 0: expected a time >= 0 s, got -1.0"),
        "a time not after the last": (dict(t=np.array([0.0, 1.0, 1.0]), q=q), ": array 't', row 2: expected a time after 1.0 s "
                                                                                "(the one before it), got 1.0"),
    }


@pytest.mark.parametrize("case", list(npz_cases(None)))
def test_a_malformed_npz_archive_is_refused_saying_where_and_why(tmp_path, fixture_robot, case):
    content, message = npz_cases(tmp_path)[case]
    path = tmp_path / "plan.npz"
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        np.savez(path, **content)
    with pytest.raises(adsmc.TrajectoryError) as caught:
        Trajectory.from_npz(path, fixture_robot)
    assert str(caught.value).startswith(f"{path}{message}")
    assert len(str(caught.value)) - len(str(path)) < 500


def test_only_regular_files_with_a_known_suffix_are_read(tmp_path, fixture_robot):
    fifo = tmp_path / "plan.csv"
    os.mkfifo(fifo)  # a reader of a FIFO would wait for a writer forever
    with pytest.raises(adsmc.TrajectoryError) as caught:
        Trajectory.from_file(fifo, fixture_robot)
    assert str(caught.value) == f"trajectory file {fifo} is a FIFO, not a regular file"
    with pytest.raises(adsmc.TrajectoryError) as caught:
        Trajectory.from_file(tmp_path / "missing.npz", fixture_robot)
    assert str(caught.value) == f"trajectory file not found: {tmp_path / 'missing.npz'}"
    for name, suffix in (("plan.json", "'.json'"), ("plan", "none")):
        with pytest.raises(adsmc.TrajectoryError) as caught:
            Trajectory.from_file(tmp_path / name, fixture_robot)
        assert str(caught.value) == f"trajectory file {tmp_path / name}: expected a name ending in .csv or .npz, got {suffix}"
    with pytest.raises(adsmc.TrajectoryError) as caught:
        Trajectory.from_csv(fifo, "ur5")
    assert str(caught.value) == "robot must be an adsmc Dynamics object (adsmc.load_robot), got str"


ARGUMENT_CASES = {
    "one sample": (dict(t=[0.0], q=[[0.0, 0.0]]), "a Trajectory needs at least 2 samples, got 1"),
    "times not increasing": (dict(t=[0.0, 1.0, 1.0], q=np.zeros((3, 2))),
                             "Trajectory times t[2]: expected a time after 1.0 s (the one before it), got 1.0"),
    "a negative time": (dict(t=[-1.0, 1.0], q=np.zeros((2, 2))), "Trajectory times t[0]: expected a time >= 0 s, got -1.0"),
    "times not finite": (dict(t=[0.0, np.nan], q=np.zeros((2, 2))),
                         "Trajectory times t must be a list of finite numbers [s], got [0.0, nan]"),
    "times as text": (dict(t="0 1", q=np.zeros((2, 2))), "Trajectory times t must be a list of finite numbers [s], got '0 1'"),
    "q of another size": (dict(t=[0.0, 1.0], q=np.zeros((2, 3))),
                          "q must be an array of one row per sample (2), each of 2 numbers, got shape (2, 3)"),
    "q of another length": (dict(t=[0.0, 1.0], q=np.zeros((3, 2))),
                            "q must be an array of one row per sample (2), each of 2 numbers, got shape (3, 2)"),
    "q ragged": (dict(t=[0.0, 1.0], q=[[0.0, 0.0], [0.0]]),
                 "q must be an array of one row per sample (2), each of 2 numbers, got rows of different lengths"),
    "q of words": (dict(t=[0.0, 1.0], q=[["a", "b"], ["c", "d"]]),
                   "q must be an array of one row per sample (2), each of 2 numbers, got list [['a', 'b'], ['c', 'd']]"),
    "q not finite": (dict(t=[0.0, 1.0], q=[[0.0, 0.0], [0.0, np.nan]]), "q must be finite, got nan at sample 1, joint 'elbow'"),
    "a without v": (dict(t=[0.0, 1.0], q=np.zeros((2, 2)), a=np.zeros((2, 2))),
                    "a Trajectory given accelerations a needs the velocities v too"),
    "v of another size": (dict(t=[0.0, 1.0], q=np.zeros((2, 2)), v=np.zeros((2, 1))),
                          "v must be an array of one row per sample (2), each of 2 numbers, got shape (2, 1)"),
    "a not finite": (dict(t=[0.0, 1.0], q=np.zeros((2, 2)), v=np.zeros((2, 2)), a=[[0.0, np.inf], [0.0, 0.0]]),
                     "a must be finite, got inf at sample 0, joint 'elbow'"),
}


@pytest.mark.parametrize("case", ARGUMENT_CASES)
def test_malformed_samples_are_refused(fixture_robot, case):
    arguments, message = ARGUMENT_CASES[case]
    with pytest.raises(adsmc.TrajectoryError) as caught:
        Trajectory.from_samples(**arguments, robot=fixture_robot)
    assert str(caught.value) == message


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data(), count=st.integers(2, 10), given_=st.sampled_from(GIVEN))
def test_random_samples_give_a_c2_reference_exact_at_the_knots(data, count, given_):
    steps = data.draw(st.lists(st.floats(0.01, 1.0, **FINITE), min_size=count - 1, max_size=count - 1))
    t = np.concatenate([[data.draw(st.floats(0.0, 2.0, **FINITE))], np.zeros(count - 1)])
    t[1:] = t[0] + np.cumsum(steps)
    if np.any(np.diff(t) <= 0):  # steps lost to rounding far from 0
        return
    values = st.floats(-3.0, 3.0, **FINITE)
    q, v, a = (np.array(data.draw(st.lists(st.lists(values, min_size=2, max_size=2), min_size=count, max_size=count)))
               for _ in range(3))
    v, a = (v if "v" in given_ else None), (a if "a" in given_ else None)
    trajectory = Trajectory(t, q, v, a)
    q_d, v_d, a_d = trajectory.sample(t)
    np.testing.assert_allclose(q_d, q, rtol=0, atol=1e-12)
    if v is not None:
        np.testing.assert_array_equal(v_d, v)
    if a is not None:
        np.testing.assert_array_equal(a_d, a)
    if count > 2:
        assert_c2(trajectory, t)


def test_ur5_tracks_a_planned_csv_trajectory(tmp_path, ur5):
    """Worst-joint RMSE measured 5.2e-6 rad (positions and velocities at 20 Hz, 3 s); the
    bound leaves a factor of 4."""
    t, q, v, _ = samples(ur5, "q, v", count=61, duration=3.0)
    trajectory = Trajectory.from_file(write_csv(tmp_path / "plan.csv", ur5, t, q, v), ur5)
    rmse = adsmc.simulate(ur5, adsmc.ADSMC(ur5), trajectory, 3.0).metrics()["rmse"]
    assert rmse.max() < 2e-5, f"RMSE {rmse}"


def test_panda_tracks_planned_samples(panda):
    """Worst-joint RMSE measured 7.9e-5 rad, on joint 7 (q, v and a at 10 Hz, 3 s; 7 joints,
    the fingers locked); the bound leaves a factor of 3."""
    t, q, v, a = samples(panda, count=31, duration=3.0)
    trajectory = Trajectory.from_samples(t, q, v, a, robot=panda)
    rmse = adsmc.simulate(panda, adsmc.ADSMC(panda), trajectory, 3.0).metrics()["rmse"]
    assert panda.nv == 7 and rmse.max() < 2.5e-4, f"RMSE {rmse}"


def test_an_npz_archive_is_judged_by_its_headers_before_its_arrays_are_read(tmp_path, fixture_robot):
    """A compressed archive may hold a huge array in a small file, or Python objects that
    only unpickling reads: both are refused before any array is loaded."""
    huge = tmp_path / "huge.npz"
    np.savez_compressed(huge, t=np.array([0.0, 1.0]), q=np.zeros((100_000, 2)))
    assert huge.stat().st_size < 10_000
    with pytest.raises(adsmc.TrajectoryError) as caught:
        Trajectory.from_npz(huge, fixture_robot)
    assert str(caught.value) == f"{huge}: array 'q' must have one row per sample (2) of 2 joints, got shape (100000, 2)"
    objects = tmp_path / "objects.npz"
    np.savez(objects, t=np.array([0.0, 1.0]), q=np.array([[0.0, 0.0], [0.1, None]], dtype=object))
    with pytest.raises(adsmc.TrajectoryError) as caught:
        Trajectory.from_npz(objects, fixture_robot)
    assert str(caught.value).endswith("got an array 'q.npy' of Python objects, which only unpickling reads (adsmc never "
                                      "unpickles a file)")
