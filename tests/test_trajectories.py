"""References (adsmc.sim.trajectories): exact derivatives, continuous joints, limit checks."""

import numpy as np
import pytest

import adsmc

REFERENCES = {
    "sinusoid": lambda: adsmc.Sinusoid([0.1, -0.2], [0.5, 0.3], [0.4, 1.1], phase=[0.0, 0.7]),
    "multisine": lambda: adsmc.MultiSine([0.0, 0.1], [(0.3, 0.5, 0.0), ([0.1, 0.2], 2.0, 1.0)]),
    "quintic": lambda: adsmc.Quintic([0.0, 0.5], [1.0, -0.5], 2.0),
    "spline": lambda: adsmc.Spline([0.0, 1.0, 2.5, 4.0], [[0, 0], [0.5, -0.3], [0.2, 0.4], [0.0, 0.0]]),
}


@pytest.mark.parametrize("name", REFERENCES)
def test_velocity_and_acceleration_are_the_exact_derivatives(name):
    reference = REFERENCES[name]()
    times = np.linspace(0.05, 1.9, 40)
    h = 1e-5
    q, v, a = reference.sample(times)
    q_plus, v_plus, _ = reference.sample(times + h)
    q_minus, v_minus, _ = reference.sample(times - h)
    np.testing.assert_allclose(v, (q_plus - q_minus) / (2 * h), atol=1e-8)
    np.testing.assert_allclose(a, (v_plus - v_minus) / (2 * h), atol=1e-6)
    q0, v0, a0 = reference(times[3])
    np.testing.assert_array_equal(q0, q[3])


def test_point_to_point_references_hold_their_end_points():
    quintic = REFERENCES["quintic"]()
    q, v, a = quintic.sample([-1.0, 0.0, 2.0, 5.0])
    np.testing.assert_allclose(q, [[0, 0.5], [0, 0.5], [1, -0.5], [1, -0.5]], atol=1e-15)
    assert np.all(v == 0) and np.all(a == 0)
    spline = REFERENCES["spline"]()
    np.testing.assert_allclose(spline(1.0)[0], [0.5, -0.3])  # through the waypoints
    np.testing.assert_array_equal(spline(9.0)[1], [0.0, 0.0])


def test_continuous_joints_move_on_the_circle(tree_robot):
    center = tree_robot.neutral()
    reference = adsmc.Sinusoid(center, 2.0, 0.25, robot=tree_robot)  # 2 rad on a continuous joint
    q_d, v_d, _ = reference(1.0)
    np.testing.assert_allclose(tree_robot.difference(center, q_d), np.full(tree_robot.nv, 2.0), atol=1e-12)
    with pytest.raises(adsmc.InputError) as caught:
        adsmc.Sinusoid(center, [2.0] * 4, 0.25)  # 4 velocities for 6 coordinates needs robot=
    assert str(caught.value).startswith("amplitude must be a finite number [rad] or 6 of them (one per joint)")
    unbound = adsmc.Sinusoid(center, 2.0, 0.25)  # taken as 6 plain coordinates
    with pytest.raises(adsmc.InputError) as caught:
        adsmc.simulate(tree_robot, adsmc.ComputedTorque(tree_robot), unbound, 1.0)
    assert str(caught.value) == ("the reference has 6 coordinates and 6 velocities, the robot nq = 6, nv = 4; a robot with "
                                 "continuous joints needs its reference built with robot=")
    off_circle = center.copy()
    layout = tree_robot.tangent_layout()
    continuous = next(i for i in range(tree_robot.nv) if layout[i, 1] == 1)
    off_circle[layout[continuous, 0]: layout[continuous, 0] + 2] = 0.0  # (cos, sin) = (0, 0): an RMSE of pi/2 came of it
    with pytest.raises(adsmc.TrajectoryError) as caught:
        adsmc.Sinusoid(off_circle, 0.1, 0.25, robot=tree_robot)
    assert str(caught.value) == (f"the configuration's (cos, sin) of continuous joint {tree_robot.joint_names[continuous]!r} "
                                 "must be on the unit circle, got (0, 0)")


def test_a_reference_beyond_the_joint_limits_is_refused(fixture_robot):
    reference = adsmc.Sinusoid([0.0, 0.0], [1.0, 2.5], 0.5)  # the elbow's limits are +-2.0
    with pytest.raises(adsmc.TrajectoryError) as caught:
        reference.check_limits(fixture_robot, np.linspace(0, 2, 201))
    assert str(caught.value) == "the reference leaves the limits [-2, 2] of joint 'elbow' at t = 0.3 s: q_d = 2.02254"  # 2.5 sin(pi t) > 2 from t = 0.2952
    assert isinstance(caught.value, ValueError)


def test_continuous_joints_centres_may_be_given_as_angles(tree_robot):
    """With robot=, one position per joint (continuous joints' as angles) is the same
    reference as the configuration with their (cos, sin)."""
    angles = [0.5, 0.2, 0.05, -2.5]
    q = np.array([np.cos(0.5), np.sin(0.5), 0.2, 0.05, np.cos(-2.5), np.sin(-2.5)])
    times = np.linspace(0, 2, 9)
    for by_angle, by_configuration in (
        (adsmc.Sinusoid(angles, 0.1, 0.5, robot=tree_robot), adsmc.Sinusoid(q, 0.1, 0.5, robot=tree_robot)),
        (adsmc.MultiSine(angles, [(0.1, 0.5)], robot=tree_robot), adsmc.MultiSine(q, [(0.1, 0.5)], robot=tree_robot)),
        (adsmc.Quintic(angles, [0.6, 0.1, 0.0, 3.0], 1.0, robot=tree_robot),
         adsmc.Quintic(q, [np.cos(0.6), np.sin(0.6), 0.1, 0.0, np.cos(3.0), np.sin(3.0)], 1.0, robot=tree_robot)),
        (adsmc.Spline([0, 1], [angles, [0.6, 0.1, 0.0, 3.0]], robot=tree_robot),
         adsmc.Spline([0, 1], [q, [np.cos(0.6), np.sin(0.6), 0.1, 0.0, np.cos(3.0), np.sin(3.0)]], robot=tree_robot)),
    ):
        for a, b in zip(by_angle.sample(times), by_configuration.sample(times)):
            np.testing.assert_allclose(a, b, atol=1e-12)
    with pytest.raises(adsmc.InputError, match=r"^configuration must have shape \(6,\), got shape \(5,\)"):
        adsmc.Sinusoid([0.5, 0.2, 0.05, -2.5, 0.0], 0.1, 0.5, robot=tree_robot)
