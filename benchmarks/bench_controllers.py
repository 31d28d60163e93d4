"""Cost of one controller step (``compute``: torque plus observer/adaptation update) as a
ratio to one ``pin.rnea`` call measured in the same process (issue target for ADSMC:
<= 2.5x on UR5, <= 3x on the 2-DOF fixture).

Run: python benchmarks/bench_controllers.py
"""

import itertools
import timeit

import numpy as np
import pinocchio as pin

import adsmc


def per_call(function, number=20000, repeat=7) -> float:
    return min(timeit.repeat(function, number=number, repeat=repeat)) / number


def main() -> None:
    rng = np.random.default_rng(0)
    print(f"{'robot':<12} {'controller':<16} {'µs':>8} {'× rnea':>8}")
    for name in ("ur5", "paper_2dof"):
        robot = adsmc.load_robot(name)
        q_d = robot.random_configuration(rng)
        q = robot.integrate(q_d, 0.01 * rng.normal(size=robot.nv))
        v, v_d, a_d = rng.normal(size=(3, robot.nv))
        rnea = per_call(lambda: pin.rnea(robot.model, robot.data, q, v, a_d))
        print(f"{name:<12} {'pin.rnea':<16} {rnea * 1e6:>8.2f} {1.0:>8.2f}")
        for label, controller in [
            ("ADSMC", adsmc.ADSMC(robot)),
            ("ClassicSMC", adsmc.ClassicSMC(robot)),
            ("ComputedTorque", adsmc.ComputedTorque(robot)),
        ]:
            clock = itertools.count(0.0, 1e-3)  # 1 kHz sample times, so the observer advances
            cost = per_call(lambda: controller.compute(next(clock), q, v, q_d, v_d, a_d))
            print(f"{name:<12} {label:<16} {cost * 1e6:>8.2f} {cost / rnea:>8.2f}")


if __name__ == "__main__":
    main()
