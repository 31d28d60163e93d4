"""Load the bundled robots and set the URDF fixture against eq. (28) of the paper.

Run: python examples/load_robots.py
"""

import numpy as np

import adsmc
from adsmc.paper.fixture import eq28_parameters

fixture = adsmc.load_robot("paper_2dof")  # Pinocchio on urdf/paper_2dof.urdf
paper = adsmc.PaperTwoDof()  # eq. (28) with Table 1, as printed
realized = adsmc.PaperTwoDof(a=eq28_parameters(fixture.model), form="christoffel")

q, v = np.array([0.3, -0.5]), np.array([1.0, 2.0])
np.set_printoptions(precision=5, suppress=False)
print("fixture (Pinocchio)  M =", fixture.mass_matrix(q).diagonal(), " n =", fixture.nonlinear_effects(q, v))
print("eq. (28) at a_hat    M =", realized.mass_matrix(q).diagonal(), " n =", realized.nonlinear_effects(q, v))
print("eq. (28), Table 1    M =", paper.mass_matrix(q).diagonal(), " n =", paper.nonlinear_effects(q, v))

ur5 = adsmc.load_robot("ur5")
tau = ur5.inverse_dynamics(ur5.home, np.zeros(ur5.nv), np.zeros(ur5.nv))
print(f"UR5 holding its home pose needs tau = {np.round(tau, 2)} N·m")
a = ur5.forward_dynamics(ur5.home, np.zeros(ur5.nv), np.zeros(ur5.nv))
print(f"and falls with joint accelerations {np.round(a, 1)} rad/s^2 when released")
