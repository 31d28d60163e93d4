"""The compiled ADSMC step (adsmc.controllers.adsmc_kernel) against the numpy reference."""

import os
import subprocess
import sys
from pathlib import Path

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


def test_the_compiled_step_writes_where_the_controller_reads():
    """The kernel and the controller share adsmc_state's one layout: what the compiled step
    writes (alpha of (9), its observer time) is what the controller's views show."""
    from adsmc.controllers import adsmc_state

    controller = adsmc.ADSMC(adsmc.PaperTwoDof(), beta0=[0.25, -0.5], gamma0=0.75, backend="numba")
    q, v, q_d, v_d, a_d = np.array([[0.3, 0.1], [1.0, -2.0], [0.1, 0.2], [0.5, 0.5], [0.0, 0.0]])
    controller.compute(0.125, q, v, q_d, v_d, a_d)
    np.testing.assert_allclose(controller.alpha, (q - q_d) + (v - v_d) - [0.25, -0.5], rtol=1e-15)
    assert controller._state["last_t"] == 0.125 and controller.gamma_hat == 0.75
    start = adsmc_state.block_start("d_hat", 2)
    np.testing.assert_array_equal(controller._state.work[start: start + 2], controller.d_hat)


GAMMA_AFTER_STEPS = """
import numpy as np, adsmc
paper, rng = adsmc.PaperTwoDof(), np.random.default_rng(1)
calls = [rng.uniform(-0.5, 0.5, (5, 2)) for _ in range(20)]
for backend in ("numba", "numpy"):
    controller = adsmc.ADSMC(paper, backend=backend)
    for k, call in enumerate(calls):
        controller.compute(k * 1e-3, *call)
    print(repr(controller.gamma_hat))
"""


@pytest.mark.slow
def test_a_changed_observer_update_is_compiled_anew_despite_the_cache(tmp_path):
    """numba's cache follows adsmc_kernel.py only; editing the observer update it compiles
    in (adsmc_hold.py) must not leave a stale step behind."""
    import shutil

    package = tmp_path / "adsmc"
    shutil.copytree(Path(adsmc.__file__).parent, package, ignore=shutil.ignore_patterns("__pycache__"))

    def gammas():
        run = subprocess.run([sys.executable, "-c", GAMMA_AFTER_STEPS], capture_output=True, text=True, check=True, cwd=tmp_path,
                             env={**os.environ, "PYTHONPATH": str(tmp_path), "NUMBA_CACHE_DIR": str(tmp_path / "cache")})
        return [float(x) for x in run.stdout.split()]

    first = gammas()  # compiles and caches
    assert first[0] == pytest.approx(first[1], rel=1e-12)
    hold = package / "controllers" / "adsmc_hold.py"
    hold.write_text(hold.read_text().replace("+ epsilon * integral", "+ 2.0 * epsilon * integral"))
    second = gammas()
    assert second[0] == pytest.approx(second[1], rel=1e-12)  # the compiled step has the edit too
    assert second[1] > first[1] * 1.1
