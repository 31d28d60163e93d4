"""The paper's 2-DOF robot: ADSMC against classic SMC under the paper's matched and
mismatched disturbances, on eq. (28) with Table 1; writes the paper's figures.

Run: python examples/paper_2dof.py   (figures in ./paper_2dof_*.png)
"""

import numpy as np

import adsmc
from adsmc.plots import save_figure

robot = adsmc.PaperTwoDof()
reference = adsmc.Sinusoid(center=[0.0, 0.0], amplitude=1.0, frequency=1 / (2 * np.pi))  # q_d = (sin t, sin t)
disturbance = adsmc.paper_disturbance(robot)
# classic SMC's f_half: the bound of |d2| = 0.01 / m_ii along q_d (q2 in [-1, 1])
m11_min = min(robot.m11(q2) for q2 in np.linspace(-1.0, 1.0, 201))
controllers = {
    "adsmc": adsmc.ADSMC(robot),  # the paper's gains
    "smc": adsmc.ClassicSMC(robot, f_half=[0.01 / m11_min, 0.01 / robot.mass_matrix([0, 0])[1, 1]]),
}
for name, controller in controllers.items():
    result = adsmc.simulate(robot, controller, reference, 10.0, q0=[0.05, 0.1], v0=[0.0, 0.0], disturbance=disturbance)
    m = result.metrics()
    print(f"{name:<6} RMSE {np.round(m['rmse'], 5)} rad, settling {np.round(m['settling_time'], 3)} s")
    save_figure(result.plot(zoom=(0.0, 0.5)), f"paper_2dof_{name}.png")
