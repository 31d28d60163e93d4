"""The fault matrix (adsmc.studies.faults) on the fixture and on UR5: under each fault the closed
loop stays finite and raises nothing, gamma_hat stays within gamma_max when it is set,
and the tracking error stays within the bound each fault allows (measured values in the
README's fault table)."""

import contextlib
import io

import numpy as np
import pytest

import adsmc

from adsmc.studies.faults import FAULTS, GAMMA_MAX, fault_run, fault_scenario, task_torque

#: worst |e| after 1 s [rad] each fault may leave on each robot, with gamma_max set: 3 times
#: the values measured by `python -m adsmc.studies.faults` (the README's table)
ERROR_BOUND = {
    "nominal": {"paper_2dof": 5.5e-7, "ur5": 9.3e-6},  # measured 1.86e-7, 3.13e-6
    "noise": {"paper_2dof": 3.3e-4, "ur5": 3.6e-4},  # 1.13e-4, 1.21e-4
    "quantization": {"paper_2dof": 2.1e-3, "ur5": 3.0e-3},  # 7.07e-4, 1.03e-3
    "delay": {"paper_2dof": 1.4e-3, "ur5": 1.4e-3},  # 4.72e-4, 4.78e-4
    "model_error": {"paper_2dof": 2.7e-3, "ur5": 3.9e-3},  # 9.31e-4, 1.3e-3
    "payload_change": {"paper_2dof": 7.1e-3, "ur5": 1.0e-2},  # 2.38e-3, 3.45e-3
    "ten_minutes": {"paper_2dof": 5.5e-7, "ur5": 9.3e-6},  # 1.86e-7, 3.13e-6
}


def faults():
    for robot in ("fixture_robot", "ur5"):
        for fault in FAULTS:
            marks = [pytest.mark.slow] if fault == "ten_minutes" else []
            yield pytest.param(robot, fault, marks=marks, id=f"{robot}-{fault}")


@pytest.mark.parametrize("robot_name, fault", list(faults()))
def test_the_controller_survives_the_fault(request, robot_name, fault):
    robot = request.getfixturevalue(robot_name)
    result = fault_run(robot, fault)
    for name in ("q", "v", "tau", "d_hat", "gamma_hat"):
        assert np.all(np.isfinite(getattr(result, name))), name
    assert result.gamma_hat.max() <= GAMMA_MAX * (1 + 1e-12)
    late = result.metrics(after=1.0)["max_error"]
    if fault == "saturation":  # half the needed torque cannot track; the applied torque is the limit
        assert np.all(np.abs(result.tau) <= 0.5 * task_torque(robot) * (1 + 1e-12))
        assert late.max() > 0.1
    else:
        assert late.max() < ERROR_BOUND[fault][robot.name]


@pytest.mark.parametrize("robot_name", ["fixture_robot", "ur5"])
def test_without_gamma_max_the_estimate_drifts_where_the_fault_is_persistent(request, robot_name):
    """Under saturation the paper's law (11) lets gamma_hat grow without bound (measured:
    1.6e3 and 1.2e4 1/s after 10 s); gamma_max = 2 holds it."""
    robot = request.getfixturevalue(robot_name)
    unbounded = fault_run(robot, "saturation", gamma_max=None)
    assert unbounded.gamma_hat[-1] > 100 * GAMMA_MAX
    assert np.all(np.diff(unbounded.gamma_hat) >= 0)  # (11) never decreases


def test_the_fault_table_has_a_command_line():
    from adsmc.studies.faults import main

    with pytest.raises(SystemExit) as leaving:
        with contextlib.redirect_stdout(io.StringIO()) as out:
            main(["--help"])
    assert leaving.value.code == 0 and out.getvalue().startswith("usage: python -m adsmc.studies.faults [-h] [ROBOT ...]")
    with contextlib.redirect_stderr(io.StringIO()) as err:
        assert main(["nope"]) == 2
    assert err.getvalue().startswith("python -m adsmc.studies.faults: error: unknown robot 'nope'") and err.getvalue().count("\n") == 1


def test_a_fault_on_a_short_prismatic_stroke_stays_in_its_limits(tree_robot):
    """The faults' sinusoid is the robot's default one: 0.3 rad, or less where a joint has
    less room (the tree's slide, limits -0.1 to 0.2 m: 0.075 m)."""
    from adsmc.studies.faults import _summary

    scenario = fault_scenario(tree_robot, "noise")
    np.testing.assert_allclose(scenario.reference.amplitude, [0.3, 0.3, 0.075, 0.3])
    result = scenario.replace(duration=1.5).run(adsmc.ADSMC(tree_robot))
    rmse, max_error, _ = _summary(result)
    worst = int(np.argmax(result.metrics(after=1.0)["rmse"]))
    assert rmse.endswith(" " + result.joint_units[worst]) and max_error.split()[1] in ("rad", "m")
