"""UR5's tool on a circle, given in the world instead of joint by joint: a task-space
reference (adsmc.sim.cartesian) moves tool0 once round a circle of radius 0.1 m in the
vertical x-z plane, centred on its position at home, keeping its orientation, in 4 s (at
rest at both ends); ADSMC tracks it for 5 s on the robot file's plant (a 2 kg payload,
friction and the URDF's torque limits its model does not know).

Run: python examples/cartesian_circle.py [FOLDER]   (the figure goes there; default .)
"""

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

import adsmc
from adsmc.plots import save_figure
from adsmc.sim import CartesianReference, frame_error

ur5 = adsmc.load_robot("ur5")
pin.framesForwardKinematics(ur5.model, ur5.data, ur5.home)
home = ur5.data.oMf[ur5.model.getFrameId("tool0")]  # the tool's pose at home

times = np.linspace(0.0, 4.0, 201)
s = times / 4.0
angle = 2 * np.pi * s**3 * (10 - 15 * s + 6 * s**2)  # one turn, a minimum-jerk profile: at rest at both ends
circle = home.translation + 0.1 * np.column_stack([np.cos(angle), np.zeros_like(angle), np.sin(angle)])
reference = CartesianReference(ur5, "tool0", times, circle, rotations=np.repeat(home.rotation[None], times.size, axis=0))

scenario = adsmc.robot_scenario(ur5).replace(reference=reference, duration=5.0)
result = scenario.run(scenario.controller("adsmc"))
error = frame_error(result)
print(f"ADSMC, tool0 on the circle ({scenario.description}): position error RMS {1e3 * error['position_rms']:.3f} mm, "
      f"max {1e3 * error['position_max']:.3f} mm; rotation RMS {1e3 * error['rotation_rms']:.3f} mrad, "
      f"max {1e3 * error['rotation_max']:.3f} mrad")
folder = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(".")
print(f"wrote {save_figure(result.plot(), folder / 'cartesian_circle.png')}")
