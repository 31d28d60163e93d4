"""The URDF fixture (adsmc.paper.fixture, urdf/paper_2dof.urdf): Pinocchio against eq. (28)."""

import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import adsmc
from adsmc.paper import table1
from adsmc.paper.fixture import (
    BOUNDS,
    LINK_LENGTH,
    arm_inertials,
    deviation_table,
    eq28_parameters,
    fit_table1,
    urdf_text,
)

README = Path(__file__).resolve().parents[1] / "README.md"


def relative_error(actual, expected):
    return np.abs(actual - expected).max() / max(np.abs(expected).max(), 1e-300)


def test_pinocchio_matches_eq28_at_a_hat_over_1000_states(fixture_robot, a_hat, rng):
    closed_form = adsmc.PaperTwoDof(a=a_hat, form="christoffel")
    for _ in range(1000):
        q, v = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-10, 10, 2)
        M = fixture_robot.mass_matrix(q)
        assert relative_error(M, closed_form.mass_matrix(q)) <= 1e-10
        assert abs(M[0, 1]) <= 1e-15 * M[1, 1] and M[0, 1] == M[1, 0]
        G = fixture_robot.gravity(q)
        assert relative_error(G, closed_form.gravity(q)) <= 1e-10
        assert abs(G[0]) <= 1e-15
        assert relative_error(fixture_robot.nonlinear_effects(q, v), closed_form.nonlinear_effects(q, v)) <= 1e-10


def test_m22_is_constant(fixture_robot, rng):
    values = [fixture_robot.mass_matrix(fixture_robot.random_configuration(rng))[1, 1] for _ in range(50)]
    assert np.ptp(values) <= 1e-15 * values[0]


def test_a_hat_in_the_robot_file_is_the_closed_form_of_the_urdf(fixture_robot, a_hat):
    np.testing.assert_allclose(eq28_parameters(fixture_robot.model), a_hat, rtol=1e-12)


def test_inertials_are_physically_consistent(fixture_robot):
    model = fixture_robot.model
    for joint in (1, 2):
        inertia = model.inertias[joint]
        assert inertia.mass > 0
        eigenvalues = np.linalg.eigvalsh(inertia.inertia)
        assert eigenvalues.min() > 0
        a, b, c = eigenvalues
        assert a + b >= c and b + c >= a and a + c >= b  # triangle inequality


def test_geometry_is_the_reduced_omni(fixture_robot):
    model = fixture_robot.model
    assert [model.joints[j].shortname() for j in (1, 2)] == ["JointModelRZ", "JointModelRY"]
    np.testing.assert_allclose(model.jointPlacements[2].translation, [LINK_LENGTH, 0, 0])
    masses = [model.inertias[j].mass for j in (1, 2)]
    assert all(0.05 <= m <= 0.5 for m in masses)
    assert fixture_robot.model.existFrame("tip")


def test_closed_form_explains_why_table1_cannot_be_met(rng):
    """For every arm in the bounds: a4/a8 = a5/a7 = -2 px / g and sqrt(a2^2 + a3^2) <= a6/2."""
    lower, upper = (np.array(side) for side in zip(*BOUNDS.values()))
    for _ in range(500):
        a = arm_inertials(rng.uniform(lower, upper)).eq28()
        assert a[3] / a[7] == pytest.approx(-2 * LINK_LENGTH / 9.81, rel=1e-12)
        assert a[4] / a[6] == pytest.approx(-2 * LINK_LENGTH / 9.81, rel=1e-12)
        assert np.hypot(a[1], a[2]) <= a[5] / 2 * (1 + 1e-12)
    nominal, _ = table1()
    assert nominal[3] / nominal[7] < 0 < nominal[4] / nominal[6]
    assert np.hypot(nominal[1], nominal[2]) > 5 * nominal[5] / 2


@pytest.mark.slow
def test_refit_reproduces_the_shipped_urdf(a_hat, tmp_path):
    theta, refit = fit_table1()
    np.testing.assert_allclose(refit, a_hat, rtol=1e-6)
    urdf = tmp_path / "refit.urdf"
    urdf.write_text(urdf_text(arm_inertials(theta)))
    np.testing.assert_allclose(eq28_parameters(pin.buildModelFromUrdf(str(urdf))), a_hat, rtol=1e-6)


def test_readme_tabulates_a_hat_against_table1(a_hat):
    nominal, half_width = table1()
    table = deviation_table(a_hat, nominal, half_width)
    assert table in README.read_text(encoding="utf-8")
    deviations = (a_hat - nominal) / half_width
    assert np.sum(np.abs(deviations) >= 4) >= 3  # physics, not a bad fit: see the test above


def test_models_without_the_structure_of_eq28_are_refused(ur5, tree_robot):
    with pytest.raises(adsmc.ModelError) as caught:
        eq28_parameters(ur5.model)
    assert str(caught.value) == "model 'ur5' does not have the structure of eq. (28): needs 2 joints, has 6"
    text = urdf_text(arm_inertials([0.1, 0.2, 0.05, 0.0, 0.05, 0.01, 0.01, 0.3]))
    shifted = re.sub(r'(<joint name="elbow".*?<origin xyz=")([^ ]+) 0\.0', r"\g<1>\g<2> 0.01", text, flags=re.S)
    model = pin.buildModelFromXML(shifted)
    with pytest.raises(adsmc.ModelError) as caught:
        eq28_parameters(model)
    assert str(caught.value).endswith("joint 2 is offset along y")
