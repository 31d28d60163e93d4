"""A controller of your own, compared with ADSMC on the same task: PD feedback with
gravity compensation, written through the public protocol only (adsmc.Controller).

    tau = kp (q_d (-) q) + kd (v_d - v) + g(q),   kp = m omega², kd = 2 zeta omega m

It runs wherever a bundled controller runs, by where its class is:

    adsmc run ur5 --controller examples/pd_gravity.py:PDGravity,adsmc --out figures
    adsmc run ur5 --controller examples/pd_gravity.py:PDGravity --gain examples/pd_gravity.py:PDGravity.omega=40

Run: python examples/pd_gravity.py [FOLDER]   (the comparison figure goes there; default .)
"""

import sys
from pathlib import Path

import numpy as np

import adsmc
from adsmc.checks import per_joint


class PDGravity(adsmc.Controller):
    """PD + gravity compensation, each joint's gains from its own inertia: kp = m omega²,
    kd = 2 zeta omega m [N·m/rad, N·m·s/rad], m the diagonal of the model's M at home
    [kg·m²], so that each joint alone closes at natural frequency ``omega`` [rad/s] with
    damping ratio ``zeta``, each a number or one per joint, > 0; the model's gravity g(q)
    fed forward (no inertia, no Coriolis)."""

    gain_names = ("omega", "zeta", "torque_limit")  # settable by --gain, a robot file's [gains.*] and studies

    def __init__(self, dynamics, omega=20.0, zeta=1.0, torque_limit=None):
        super().__init__(dynamics, torque_limit)
        self.omega = per_joint("omega", omega, dynamics.nv, unit="rad/s", error=adsmc.GainError)
        self.zeta = per_joint("zeta", zeta, dynamics.nv, error=adsmc.GainError)
        inertia = np.diag(dynamics.mass_matrix(getattr(dynamics, "home", dynamics.neutral())))
        self.kp, self.kd = inertia * self.omega**2, 2 * self.zeta * self.omega * inertia

    def law(self, t, q, v, q_d, v_d, a_d):
        e = self.dynamics.difference_unchecked(q, q_d)  # q_d (-) q
        return self.kp * e + self.kd * (v_d - v) + self.dynamics.gravity(q)


if __name__ == "__main__":
    import matplotlib

    matplotlib.use("Agg")
    from adsmc.plots import plot_comparison, save_figure

    folder = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(".")
    robot = adsmc.load_robot("ur5")
    scenario = adsmc.robot_scenario(robot, duration=5.0)  # robots/ur5.toml: payload, friction, torque limits
    runs = {name: scenario.run(controller) for name, controller in
            (("PD + gravity", PDGravity(robot)), ("ADSMC", scenario.controller("adsmc")))}
    for name, result in runs.items():
        rmse = result.metrics()["rmse"]
        print(f"{name:<13} worst-joint RMSE {rmse.max():.3g} rad, per joint {np.round(rmse, 4)}")
    figure = save_figure(plot_comparison(runs, "UR5: PD + gravity against ADSMC"), folder / "pd_gravity_vs_adsmc.png")
    print(f"wrote {figure}")
