"""Pinocchio-backed dynamics (adsmc.dynamics.robot): identities that hold for any robot."""

import numpy as np
import pytest

import adsmc

ROBOTS = ["ur5", "fixture_robot", "tree_robot"]


@pytest.fixture(params=ROBOTS)
def robot(request):
    return request.getfixturevalue(request.param)


def states(robot, rng, count=50):
    for _ in range(count):
        yield robot.random_configuration(rng), rng.uniform(-2, 2, robot.nv), rng.uniform(-5, 5, robot.nv)


def mass_matrix_rate(robot, q, v, h=1e-6):
    """dM/dt along v by central differences on the configuration manifold."""
    return (robot.mass_matrix(robot.integrate(q, h * v)) - robot.mass_matrix(robot.integrate(q, -h * v))) / (2 * h)


def test_mass_matrix_is_symmetric_positive_definite(robot, rng):
    for q, _, _ in states(robot, rng):
        M = robot.mass_matrix(q)
        assert M.shape == (robot.nv, robot.nv)
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0


def test_nonlinear_effects_is_inverse_dynamics_at_zero_acceleration(robot, rng):
    for q, v, _ in states(robot, rng):
        np.testing.assert_allclose(robot.nonlinear_effects(q, v), robot.inverse_dynamics(q, v, np.zeros(robot.nv)), atol=1e-12)


def test_gravity_is_nonlinear_effects_at_rest(robot, rng):
    for q, _, _ in states(robot, rng):
        np.testing.assert_allclose(robot.gravity(q), robot.nonlinear_effects(q, np.zeros(robot.nv)), atol=1e-12)


def test_inverse_dynamics_is_mass_matrix_times_acceleration_plus_nonlinear_effects(robot, rng):
    for q, v, a in states(robot, rng):
        expected = robot.mass_matrix(q) @ a + robot.nonlinear_effects(q, v)
        np.testing.assert_allclose(robot.inverse_dynamics(q, v, a), expected, rtol=1e-10, atol=1e-10)


def test_forward_dynamics_inverts_inverse_dynamics(robot, rng):
    for q, v, a in states(robot, rng):
        tau = robot.inverse_dynamics(q, v, a)
        np.testing.assert_allclose(robot.forward_dynamics(q, v, tau), a, rtol=1e-8, atol=1e-8)


def test_coriolis_matrix_gives_the_velocity_terms(robot, rng):
    for q, v, _ in states(robot, rng):
        C = robot.coriolis_matrix(q, v)
        np.testing.assert_allclose(C @ v, robot.nonlinear_effects(q, v) - robot.gravity(q), atol=1e-10)


def test_mass_matrix_rate_minus_twice_coriolis_is_skew_symmetric(robot, rng):
    for q, v, _ in states(robot, rng):
        N = mass_matrix_rate(robot, q, v) - 2 * robot.coriolis_matrix(q, v)
        scale = np.abs(mass_matrix_rate(robot, q, v)).max() + 1e-12
        for x in rng.normal(size=(5, robot.nv)):
            assert abs(x @ N @ x) <= 1e-6 * scale * (x @ x)
        np.testing.assert_allclose(N, -N.T, atol=1e-6 * scale)


def test_difference_and_integrate_are_inverse(robot, rng):
    for q, v, _ in states(robot, rng, count=20):
        q1 = robot.integrate(q, 0.3 * v)
        np.testing.assert_allclose(robot.difference(q, q1), 0.3 * v, atol=1e-10)


def test_continuous_joints_have_two_coordinates(tree_robot):
    assert (tree_robot.nq, tree_robot.nv) == (6, 4)
    assert tree_robot.joint_names == ("yaw", "shoulder", "slide", "wrist")
    q = tree_robot.integrate(tree_robot.neutral(), np.array([np.pi - 0.1, 0, 0, 0]))
    q_across = tree_robot.integrate(tree_robot.neutral(), np.array([-np.pi + 0.1, 0, 0, 0]))
    # the shortest way from just below +pi to just above -pi is +0.2 rad, not -6.08
    np.testing.assert_allclose(tree_robot.difference(q, q_across), [0.2, 0, 0, 0], atol=1e-12)


def test_urdf_limits_damping_and_friction_are_read(tree_robot):
    np.testing.assert_array_equal(tree_robot.effort_limit, [20, 15, 50, 5])
    np.testing.assert_array_equal(tree_robot.velocity_limit, [4, 3, 0.5, 6])
    np.testing.assert_array_equal(tree_robot.damping, [0.1, 0.05, 1.0, 0.0])
    np.testing.assert_array_equal(tree_robot.friction, [0.2, 0.1, 0.5, 0.0])
    assert tree_robot.lower_position_limit[2] == -2 and tree_robot.upper_position_limit[2] == 2
    assert tree_robot.lower_position_limit[3] == -0.1 and tree_robot.upper_position_limit[3] == 0.2


def test_random_configuration_respects_limits_and_seed(tree_robot):
    draws = np.array([tree_robot.random_configuration(seed) for seed in range(200)])
    assert np.all(draws[:, 2] >= -2) and np.all(draws[:, 2] <= 2)
    assert np.all(draws[:, 3] >= -0.1) and np.all(draws[:, 3] <= 0.2)
    np.testing.assert_allclose(draws[:, 0] ** 2 + draws[:, 1] ** 2, 1.0)
    np.testing.assert_array_equal(tree_robot.random_configuration(7), tree_robot.random_configuration(7))


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda r: r.mass_matrix(np.zeros(5)), "q must have shape (6,), got shape (5,)"),
        (lambda r: r.nonlinear_effects(np.zeros(6), np.zeros((6, 1))), "v must have shape (6,), got shape (6, 1)"),
        (lambda r: r.inverse_dynamics(np.zeros(6), np.zeros(6), [0, 0, np.nan, 0, 0, 0]),
         "a must be finite, got [0.0, 0.0, nan, 0.0, 0.0, 0.0] (non-finite at index [2])"),
        (lambda r: r.forward_dynamics(np.zeros(6), np.zeros(6), "x"), "tau must be a vector of 6 numbers, got str 'x'"),
        (lambda r: r.difference(np.zeros(6), np.full(6, np.inf)),
         "q1 must be finite, got [inf, inf, inf, inf, inf, inf] (non-finite at index [0, 1, 2, 3, 4, 5])"),
    ],
)
def test_bad_arguments_are_refused_with_a_clear_message(ur5, call, message):
    with pytest.raises(adsmc.InputError) as caught:
        call(ur5)
    assert str(caught.value) == message
    assert isinstance(caught.value, ValueError) and isinstance(caught.value, adsmc.AdsmcError)


def test_the_payload_goes_on_the_last_frame_by_default(ur5):
    assert ur5.last_frame == "tool0"
    default, named = ur5.with_payload(2.0), ur5.with_payload(2.0, "tool0")
    assert default.name == named.name == "ur5 + 2 kg at tool0"
    np.testing.assert_allclose(default.mass_matrix(ur5.home), named.mass_matrix(ur5.home), rtol=0, atol=0)
    assert not np.allclose(default.mass_matrix(ur5.home), ur5.mass_matrix(ur5.home))


LINK = ('<link name="{name}"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>'
        '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>')
JOINT = ('<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
         '<origin xyz="0.2 0 0"/><axis xyz="0 0 1"/>{limit}</joint>')


def test_a_robot_without_a_home_starts_in_the_middle_of_its_limits(tmp_path):
    """Many arms' neutral configuration lies outside their limits (here 0 for a joint
    limited to [0.5, 2.5]): without a home in a robot file, home is the middle of the
    limits, so the default scenario starts inside them; a continuous joint at angle 0."""
    limit = '<limit lower="{0}" upper="{1}" effort="10" velocity="2"/>'
    urdf = "".join(['<robot name="offset">', *(LINK.format(name=n) for n in ("a", "b", "c", "d")),
                    JOINT.format(name="turn", kind="revolute", parent="a", child="b", limit=limit.format(0.5, 2.5)),
                    JOINT.format(name="push", kind="prismatic", parent="b", child="c", limit=limit.format(0.1, 0.3)),
                    JOINT.format(name="spin", kind="continuous", parent="c", child="d", limit=""), "</robot>"])
    path = tmp_path / "offset.urdf"
    path.write_text(urdf)
    robot = adsmc.load_robot(path)
    assert np.allclose(robot.home, [1.5, 0.2, 1.0, 0.0]) and np.array_equal(robot.home, robot.mid_configuration())
    from conftest import run_cli

    result = run_cli("run", path, "--duration", 0.1, "--controller", "ctc")
    assert result.returncode == 0, result.stderr  # from the neutral configuration, q_d left [0.5, 2.5] at t = 0
    assert np.array_equal(adsmc.load_robot("ur5").home, [0.0, -1.2, 1.4, -1.8, -1.57, 0.0])  # a robot file's home wins
