"""Every controller tracks a sinusoid on the nominal plant (simulate: controller at 1 kHz
with zero-order hold, plant by RK4), from rest on the reference."""

import pytest

import adsmc

CONTROLLERS = {"adsmc": adsmc.ADSMC, "smc": adsmc.ClassicSMC, "ctc": adsmc.ComputedTorque}
# worst-joint RMSE bounds [rad] over 3 s, 3x the measured values: what is left is the 1 ms
# zero-order hold (measured, fixture / UR5: ADSMC 4.5e-6 / 6.1e-6, SMC 9.6e-6 / 7.7e-6,
# CTC 2.7e-5 / 9.3e-5 rad)
BOUNDS = {("adsmc", "paper_2dof"): 1.4e-5, ("adsmc", "ur5"): 1.8e-5, ("smc", "paper_2dof"): 2.9e-5,
          ("smc", "ur5"): 2.3e-5, ("ctc", "paper_2dof"): 8.1e-5, ("ctc", "ur5"): 2.8e-4}


@pytest.mark.parametrize("name", CONTROLLERS)
@pytest.mark.parametrize("robot_name", ["fixture_robot", "ur5"])
def test_controller_tracks_a_sinusoid(request, name, robot_name):
    robot = request.getfixturevalue(robot_name)
    reference = adsmc.Sinusoid(robot.home, 0.3, 0.5, robot=robot)
    rmse = adsmc.simulate(robot, CONTROLLERS[name](robot), reference, 3.0).metrics()["rmse"]
    assert rmse.max() < BOUNDS[name, robot.name], f"{name} on {robot.name}: RMSE {rmse}"
