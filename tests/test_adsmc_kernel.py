"""The compiled ADSMC step (adsmc.controllers.adsmc_kernel) against the numpy reference."""

import subprocess
import sys

import numpy as np
import pytest

import adsmc

OPTIONS = [
    {},
    {"switching": "sign"},
    {"leakage": 2.0, "gamma_max": 0.5},
    {"delta": 20.0, "h": 1.0, "K": 2.0, "c": 30.0, "boundary": 0.05, "beta0": -0.02, "gamma0": 0.3},
]


def paired_run(model, rng, steps=200, **options):
    """The same random sequence of calls (irregular sample times) through both backends."""
    compiled = adsmc.ADSMC(model, backend="numba", **options)
    reference = adsmc.ADSMC(model, backend="numpy", **options)
    t = 0.0
    q_d = model.random_configuration(rng) if hasattr(model, "random_configuration") else rng.uniform(-1, 1, 2)
    for _ in range(steps):
        t += rng.choice([0.0, 1e-4, 1e-3, 5e-3])
        spread = rng.choice([0.003, 0.3])
        q = model.integrate(q_d, rng.uniform(-spread, spread, model.nv))
        v, v_d, a_d = rng.uniform(-1, 1, (3, model.nv))
        yield compiled.compute(t, q, v, q_d, v_d, a_d), reference.compute(t, q, v, q_d, v_d, a_d), compiled, reference


@pytest.fixture(params=["paper", "fixture_robot", "ur5", "tree_robot"])
def model(request):
    if request.param == "paper":
        return adsmc.PaperTwoDof()
    return request.getfixturevalue(request.param)


@pytest.mark.parametrize("options", OPTIONS, ids=["paper gains", "sign", "leakage and gamma_max", "other gains"])
def test_compiled_step_equals_the_numpy_reference(model, rng, options):
    for tau, expected, compiled, reference in paired_run(model, rng, **options):
        np.testing.assert_allclose(tau, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())
        for name in ("beta", "alpha", "d_hat", "s", "sigma"):
            np.testing.assert_allclose(getattr(compiled, name), getattr(reference, name), rtol=1e-12, atol=1e-13)
        assert compiled.gamma_hat == pytest.approx(reference.gamma_hat, rel=1e-12)
    assert compiled.gamma_hat > compiled.gamma0 or options.get("leakage")


def test_compiled_step_under_saturation_equals_the_reference(fixture_robot, rng):
    for tau, expected, compiled, _ in paired_run(fixture_robot, rng, torque_limit=[0.05, 0.02]):
        np.testing.assert_allclose(tau, expected, rtol=1e-12, atol=1e-15)
    assert np.abs(tau).max() == pytest.approx(0.05)  # saturation was active


def test_continuous_joints_use_the_angle_on_the_circle(tree_robot):
    """q and q_d on either side of the angle pi: the error is small, not 2 pi."""
    q_d, q = tree_robot.neutral(), tree_robot.neutral()
    q_d[:2], q[:2] = [np.cos(np.pi - 0.01), np.sin(np.pi - 0.01)], [np.cos(-np.pi + 0.01), np.sin(-np.pi + 0.01)]
    zeros = np.zeros(tree_robot.nv)
    controller = adsmc.ADSMC(tree_robot, backend="numba", beta0=0.0)
    controller.compute(0.0, q, zeros, q_d, zeros, zeros)
    assert controller.alpha[0] == pytest.approx(0.02, abs=1e-12)  # alpha = e + de - beta0


def test_lists_and_integer_times_take_the_checked_path(paper, rng):
    arrays = [rng.uniform(-1, 1, 2) for _ in range(5)]
    compiled, reference = adsmc.ADSMC(paper), adsmc.ADSMC(paper, backend="numpy")
    np.testing.assert_array_equal(compiled.compute(0, *[a.tolist() for a in arrays]), reference.compute(0.0, *arrays))
    np.testing.assert_allclose(compiled.compute(1, *arrays), reference.compute(1.0, *arrays), rtol=1e-12)


@pytest.mark.filterwarnings("ignore:overflow:RuntimeWarning")
def test_extreme_values_are_checked_not_trusted(paper):
    """Past adsmc_kernel.SAFE the torque is checked: finite ones pass, overflow is refused."""
    zeros = np.zeros(2)
    large = np.array([1e101, 0.0])
    compiled, reference = adsmc.ADSMC(paper), adsmc.ADSMC(paper, backend="numpy")
    np.testing.assert_array_equal(compiled.compute(0.0, zeros, large, zeros, zeros, zeros), reference.compute(0.0, zeros, large, zeros, zeros, zeros))
    overflow = np.array([1e200, 1e200])
    for controller in (adsmc.ADSMC(paper), adsmc.ADSMC(paper, backend="numpy")):
        with pytest.raises(adsmc.AdsmcError, match="ADSMC computed a non-finite torque"):
            controller.compute(0.0, zeros, overflow, zeros, zeros, zeros)


def test_the_compiled_backend_is_the_default_where_it_applies(fixture_robot):
    assert adsmc.ADSMC(fixture_robot).backend == "numba"
    assert adsmc.ADSMC(fixture_robot, backend="numpy").backend == "numpy"
    with pytest.raises(adsmc.InputError) as caught:
        adsmc.ADSMC(fixture_robot, backend="jax")
    assert str(caught.value) == "backend must be one of 'auto', 'numba', 'numpy', got 'jax'"


@pytest.fixture
def paper():
    return adsmc.PaperTwoDof()


NUMPY_ONLY = """
import sys, numpy as np, adsmc
robot = adsmc.load_robot("paper_2dof")
controller = adsmc.ADSMC(robot, backend="numpy")
for k in range(3):
    controller.compute(k * 1e-3, *np.zeros((5, 2)))
print("numba" in sys.modules)
"""


@pytest.mark.slow
def test_the_numpy_reference_imports_no_numba():
    """A fresh process running the reference backend never loads numba."""
    out = subprocess.run([sys.executable, "-c", NUMPY_ONLY], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def test_the_state_layout_is_declared_once():
    """The kernel's offsets are derived from adsmc_state's two tuples, and a view of the
    controller is the block the kernel writes."""
    from adsmc.controllers import adsmc_kernel, adsmc_state

    assert adsmc_kernel._BETA == adsmc_state.BLOCKS.index("beta") and adsmc_kernel._GAMMA == adsmc_state.SCALARS.index("gamma")
    controller = adsmc.ADSMC(adsmc.PaperTwoDof(), beta0=[0.25, -0.5], gamma0=0.75)
    start = adsmc_state.block_start("beta", 2)
    assert controller._state.work[start: start + 2].tolist() == [0.25, -0.5]
    assert controller._state.work[adsmc_state.SCALARS.index("gamma")] == 0.75
