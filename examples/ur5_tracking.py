"""UR5 (example-robot-data) tracking a multi-joint sinusoid while the plant carries a
2 kg payload, joint friction and the URDF's torque limits that the controllers' model
does not know.

Run: python examples/ur5_tracking.py
"""

import numpy as np

import adsmc

robot = adsmc.load_robot("ur5")
plant = robot.with_payload(2.0, "tool0")
reference = adsmc.Sinusoid(robot.home, amplitude=0.3, frequency=[0.2, 0.25, 0.3, 0.35, 0.4, 0.45], robot=robot)
friction = adsmc.Friction.of(plant, viscous=1.0, coulomb=0.5)
for controller in (adsmc.ADSMC(robot), adsmc.ClassicSMC(robot), adsmc.ComputedTorque(robot)):
    result = adsmc.simulate(robot, controller, reference, 3.0, plant=plant, friction=friction, torque_limit="urdf")
    rmse = result.metrics()["rmse"]
    print(f"{type(controller).__name__:<15} worst-joint RMSE {rmse.max():.2e} rad, per joint {np.round(rmse, 4)}")
