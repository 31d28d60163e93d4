"""Waypoints (adsmc.sim.waypoints): ruckig's jerk-limited motion, segment by segment from
rest to rest, evaluated exactly as ruckig's at_time; never past a limit; through every
waypoint; continuous joints the short way; refusals; a closed-loop run on UR5."""

import copy
import shutil

import numpy as np
import pytest
import ruckig
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import adsmc
from adsmc.sim.waypoints import Waypoints

from conftest import TREE_URDF

FINITE = dict(allow_nan=False, allow_infinity=False)
STEP = 1e-4  # [s]: the grid the limits are checked on
TOLERANCE = 1e-9  # relative, on every limit


def ur5_waypoints(ur5):
    return [ur5.home, ur5.home + [0.4, -0.3, 0.3, 0.4, -0.4, 0.5], ur5.home + [-0.2, 0.2, -0.3, 0.0, 0.3, -0.5]]


def assert_as_ruckig(waypoints, instants=97):
    """``offset`` equals ruckig's ``at_time`` of each segment, to 1e-12."""
    for begin, segment in zip(waypoints.arrival_times, waypoints.segments):
        taus = np.linspace(0.0, segment.duration, instants)
        expected = np.array([segment.at_time(tau) for tau in taus])  # (instants, 3, nv): p, v, a
        got = np.stack(waypoints.offset(begin + taus), axis=1)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)


def assert_within_limits_and_through_the_waypoints(waypoints, robot):
    times = np.arange(0.0, waypoints.duration + 2 * STEP, STEP)  # and a step at rest after it
    _, v, a = waypoints.offset(times)
    jerk = np.diff(a, axis=0) / np.diff(times)[:, None]  # each an average of the phases' jerks over one step
    for name, values, limit in (("velocity", v, waypoints.max_velocity), ("acceleration", a, waypoints.max_acceleration),
                                ("jerk", jerk, waypoints.max_jerk)):
        worst = np.abs(values).max(axis=0) / limit
        assert np.all(worst <= 1 + TOLERANCE), f"{name} beyond its limit: {worst}"
    q_d, v_d, a_d = waypoints.sample(waypoints.arrival_times)
    offsets = np.array([robot.difference(waypoints.waypoints[0], q) for q in waypoints.waypoints])
    np.testing.assert_allclose(waypoints.offset(waypoints.arrival_times)[0], np.cumsum(np.diff(offsets, axis=0, prepend=0), axis=0),
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(q_d, waypoints.waypoints, rtol=0, atol=1e-12)
    assert not np.any(v_d) and not np.any(a_d)  # at rest at each waypoint
    assert waypoints.duration == pytest.approx(sum(segment.duration for segment in waypoints.segments), rel=1e-15, abs=0)
    np.testing.assert_allclose(np.diff(waypoints.arrival_times), [segment.duration for segment in waypoints.segments],
                               rtol=1e-12)


def test_the_motion_is_ruckigs_within_its_limits_through_the_waypoints(ur5):
    waypoints = Waypoints(ur5, ur5_waypoints(ur5), max_acceleration=[3.0, 3.0, 4.0, 6.0, 6.0, 6.0], max_jerk=30.0)
    np.testing.assert_array_equal(waypoints.max_velocity, ur5.velocity_limit)  # the URDF's
    assert len(waypoints.segments) == 2 and waypoints.arrival_times[0] == 0.0
    assert_as_ruckig(waypoints)
    assert_within_limits_and_through_the_waypoints(waypoints, ur5)
    assert waypoints.highest_frequency() is None


def test_it_holds_the_ends(ur5):
    stops = ur5_waypoints(ur5)
    waypoints = Waypoints(ur5, stops, max_acceleration=3.0, max_jerk=30.0)
    q_d, v_d, a_d = waypoints.sample([-1.0, 0.0, waypoints.duration, waypoints.duration + 1e-9, 100.0])
    np.testing.assert_allclose(q_d, [stops[0], stops[0], stops[-1], stops[-1], stops[-1]], rtol=0, atol=1e-12)
    assert not np.any(v_d) and not np.any(a_d)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data(), count=st.integers(2, 4))
def test_random_waypoints_and_limits_are_never_exceeded(ur5, data, count):
    def per_joint(low, high):
        return np.array(data.draw(st.lists(st.floats(low, high, **FINITE), min_size=ur5.nv, max_size=ur5.nv)))

    stops = [ur5.home + per_joint(-1.5, 1.5) for _ in range(count)]
    waypoints = Waypoints(ur5, stops, per_joint(0.5, 3.0), per_joint(1.0, 10.0), per_joint(5.0, 100.0))
    assert_within_limits_and_through_the_waypoints(waypoints, ur5)
    assert_as_ruckig(waypoints, instants=31)


def test_waypoints_that_do_not_move_give_a_still_reference(ur5):
    waypoints = Waypoints(ur5, [ur5.home, ur5.home + 0.2, ur5.home + 0.2, ur5.home + 0.2], max_acceleration=3.0, max_jerk=30.0)
    assert waypoints.arrival_times[2] == waypoints.arrival_times[3] == waypoints.duration > 0  # no time for a still segment
    assert_within_limits_and_through_the_waypoints(waypoints, ur5)
    still = Waypoints(ur5, [ur5.home, ur5.home], max_acceleration=3.0, max_jerk=30.0)
    q_d, v_d, a_d = still.sample([0.0, 1.0])
    assert still.duration == 0.0 and not np.any(v_d) and not np.any(a_d)
    np.testing.assert_array_equal(q_d, [ur5.home, ur5.home])


def test_continuous_joints_turn_the_short_way(tree_robot):
    stops = [[3.0, 0.0, 0.0, -3.0], [-3.0, 0.5, 0.1, 3.0], [-2.5, 0.0, 0.05, -3.1]]  # yaw through pi, wrist through -pi
    waypoints = Waypoints(tree_robot, stops, max_acceleration=2.0, max_jerk=10.0)
    turn = 2 * np.pi - 6.0
    np.testing.assert_allclose(waypoints.offset(waypoints.arrival_times)[0],
                               [[0, 0, 0, 0], [turn, 0.5, 0.1, -turn], [turn + 0.5, 0.0, 0.05, -turn + (2 * np.pi - 6.1)]],
                               atol=1e-12)
    q_d = waypoints.sample(waypoints.arrival_times)[0]
    np.testing.assert_allclose(np.arctan2(q_d[:, 1], q_d[:, 0]), [3.0, -3.0, -2.5], atol=1e-12)
    assert_as_ruckig(waypoints)
    assert_within_limits_and_through_the_waypoints(waypoints, tree_robot)


def test_ruckig_is_asked_state_to_state_only(ur5, monkeypatch):
    """No intermediate positions and no waypoint capacity: ruckig's cloud mode is never
    reached."""
    made, real = [], ruckig.Ruckig

    class Recording:
        def __init__(self, *arguments):
            made.append(arguments)
            self.planner = real(*arguments)

        def calculate(self, timing, segment):
            assert len(timing.intermediate_positions) == 0
            assert not any(timing.current_velocity) and not any(timing.target_velocity)
            return self.planner.calculate(timing, segment)

    monkeypatch.setattr(ruckig, "Ruckig", Recording)
    Waypoints(ur5, ur5_waypoints(ur5), max_acceleration=3.0, max_jerk=30.0)
    assert made == [(ur5.nv,), (ur5.nv,)]


def test_default_limits_come_from_the_model_and_the_robot_file(tmp_path):
    shutil.copy(TREE_URDF, tmp_path / "tree.urdf")
    (tmp_path / "tree.toml").write_text('name = "tree"\ndescription = "d"\n[model]\nurdf = "tree.urdf"\n'
                                        '[limits]\nacceleration = [2.0, 3.0, 1.0, 4.0]\njerk = 20.0\n')
    robot = adsmc.load_robot(tmp_path / "tree.toml")
    waypoints = Waypoints(robot, [[0.0, 0.0, 0.0, 0.0], [1.0, 1.0, 0.1, -1.0]])
    np.testing.assert_array_equal(waypoints.max_velocity, [4.0, 3.0, 0.5, 6.0])
    np.testing.assert_array_equal(waypoints.max_acceleration, [2.0, 3.0, 1.0, 4.0])
    np.testing.assert_array_equal(waypoints.max_jerk, [20.0] * 4)
    assert_within_limits_and_through_the_waypoints(waypoints, robot)


def broken(home, waypoint, joint, value, count=2):
    """``count`` waypoints about ``home`` (moving 0.1 rad a step), one number changed."""
    stops = home + 0.1 * np.arange(count)[:, None] * np.ones(home.size)
    stops[waypoint, joint] = value
    return stops


REFUSALS = {  # the arguments for UR5's home, and the message
    "one waypoint": (lambda home: dict(waypoints=[home]), "Waypoints needs at least 2 waypoints, got 1"),
    "one flat list": (lambda home: dict(waypoints=home),
                      "waypoints must be an array of one row per waypoint, each of 6 numbers, got shape (6,)"),
    "another size": (lambda home: dict(waypoints=[home[:5], home[:5]]),
                     "waypoints must be an array of one row per waypoint, each of 6 numbers, got shape (2, 5)"),
    "ragged": (lambda home: dict(waypoints=[home, home[:5]]),
               "waypoints must be an array of one row per waypoint, each of 6 numbers, got rows of different lengths"),
    "not finite": (lambda home: dict(waypoints=broken(home, 1, 2, np.nan)),
                   "waypoints must be finite, got nan at waypoint 1, joint 'elbow_joint'"),
    "outside the limits": (lambda home: dict(waypoints=broken(home, 2, 2, 3.5, count=3)),
                           "waypoint 2 puts joint 'elbow_joint' at 3.5, outside its limits [-3.14159, 3.14159]"),
    "a limit not > 0": (lambda home: dict(waypoints=broken(home, 1, 0, 1.0), max_jerk=0.0),
                        "max_jerk must be a number > 0 [rad/s^3, m/s^3] or 6 of them (one per joint), got 0.0"),
    "limits of another length": (lambda home: dict(waypoints=broken(home, 1, 0, 1.0), max_velocity=[1.0, 2.0]),
                                 "max_velocity must be a number > 0 [rad/s, m/s] or 6 of them (one per joint), got [1.0, 2.0]"),
    "no acceleration limit": (lambda home: dict(waypoints=broken(home, 1, 0, 1.0), max_acceleration=None),
                              "Waypoints needs max_acceleration [rad/s^2, m/s^2]: the robot file of 'ur5' gives none; give it "
                              "(a number or one per joint: Waypoints(..., max_acceleration=...), or `max_acceleration = ...` "
                              "in a waypoints file) or add `[limits] acceleration = ...` to the robot file"),
    "no jerk limit": (lambda home: dict(waypoints=broken(home, 1, 0, 1.0), max_jerk=None),
                      "Waypoints needs max_jerk [rad/s^3, m/s^3]: the robot file of 'ur5' gives none; give it (a number "
                      "or one per joint: Waypoints(..., max_jerk=...), or `max_jerk = ...` in a waypoints file) or add "
                      "`[limits] jerk = ...` to the robot file"),
    "limits ruckig cannot time": (lambda home: dict(waypoints=broken(home, 1, 0, 1.0), max_acceleration=1e-300),
                                  "ruckig cannot time segment 0 (waypoint 0 to 1): it answers 'error in step 1, dof: 0'"),
}


@pytest.mark.parametrize("case", REFUSALS)
def test_malformed_waypoints_and_limits_are_refused(ur5, case):
    arguments, message = REFUSALS[case]
    with pytest.raises(adsmc.TrajectoryError) as caught:
        Waypoints(ur5, **{"max_acceleration": 3.0, "max_jerk": 30.0} | arguments(ur5.home))
    assert str(caught.value) == message


def test_a_joint_without_a_velocity_limit_needs_one_given(ur5):
    unlimited = copy.copy(ur5)
    unlimited.velocity_limit = ur5.velocity_limit.copy()
    unlimited.velocity_limit[3] = 0.0
    stops = [ur5.home, ur5.home + 0.1]
    with pytest.raises(adsmc.TrajectoryError) as caught:
        Waypoints(unlimited, stops, max_acceleration=3.0, max_jerk=30.0)
    assert str(caught.value) == ("Waypoints needs max_velocity [rad/s, m/s]: the model file gives joint 'wrist_1_joint' no velocity "
                                 "limit (0); give it (a number or one per joint: Waypoints(..., max_velocity=...), or "
                                 "`max_velocity = ...` in a waypoints file)")
    assert Waypoints(unlimited, stops, 2.0, 3.0, 30.0).duration > 0
    with pytest.raises(adsmc.TrajectoryError) as caught:
        Waypoints("ur5", stops)
    assert str(caught.value) == "robot must be an adsmc Dynamics object (adsmc.load_robot), got str"


def test_ur5_tracks_its_waypoints(ur5):
    """Worst-joint RMSE measured 5.9e-6 rad (2 segments in 2.18 s, then 0.5 s at rest); the
    bound leaves a factor of 3."""
    waypoints = Waypoints(ur5, ur5_waypoints(ur5), max_acceleration=3.0, max_jerk=30.0)
    duration = np.ceil(waypoints.duration / 1e-3) * 1e-3 + 0.5
    rmse = adsmc.simulate(ur5, adsmc.ADSMC(ur5), waypoints, duration).metrics()["rmse"]
    assert rmse.max() < 2e-5, f"RMSE {rmse}"
