"""The paper's 2-DOF robot: ADSMC against classic SMC under the paper's matched and
mismatched disturbances, on eq. (28) with Table 1; writes the paper's figures.

The paper's study is one Scenario (adsmc.paper_scenario): q_d = (sin t, sin t), q(0) =
(0.05, 0.1), the paper's d1 and d2, the sensor v = x2, and classic SMC's f_half, the bound
of |d2| along q_d. Each controller is run on it.

Run: python examples/paper_2dof.py   (figures in ./paper_2dof_*.png)
"""

import numpy as np

import adsmc
from adsmc.plots import save_figure

robot = adsmc.PaperTwoDof()
scenario = adsmc.paper_scenario(robot)
print(f"SMC's f_half = {np.round(scenario.gains['smc']['f_half'], 3)} rad/s^2")
for name in ("adsmc", "smc"):
    result = scenario.run(scenario.controller(name))  # the paper's gains
    m = result.metrics()
    print(f"{name:<6} RMSE {np.round(m['rmse'], 5)} rad, settling {np.round(m['settling_time'], 3)} s")
    save_figure(result.plot(zoom=(0.0, 0.5)), f"paper_2dof_{name}.png")
