"""Cost of one sampled closed-loop step on UR5 (ADSMC at 1 kHz, recording included) with
each plant, as a ratio to one ``pin.rnea`` call in the same process: the Pinocchio RK4
plant and MuJoCo's RK4, Euler and implicitfast (targets: MuJoCo RK4 <= 13, Euler <= 7).
The plants run in turns, three rounds; each row gives the lowest and the highest ratio.

Run: python benchmarks/bench_mujoco.py
"""

import time
import timeit

import numpy as np
import pinocchio as pin

import adsmc


def rnea_time(robot) -> float:
    q, v, a = robot.home, np.full(robot.nv, 0.1), np.zeros(robot.nv)
    return min(timeit.repeat(lambda: pin.rnea(robot.model, robot.data, q, v, a), number=5000, repeat=7)) / 5000


def step_time(robot, reference, plant, duration=5.0) -> float:
    start = time.perf_counter()
    adsmc.simulate(robot, adsmc.ADSMC(robot), reference, duration, plant=plant)
    return (time.perf_counter() - start) / (duration / 1e-3)


def main() -> None:
    robot = adsmc.load_robot("ur5")
    reference = adsmc.Sinusoid(robot.home, 0.3, 0.5, robot=robot)
    plants = {"Pinocchio RK4": lambda: None}
    plants.update({f"MuJoCo {name}": (lambda name=name: adsmc.MuJoCoPlant(robot, integrator=name))
                   for name in ("RK4", "Euler", "implicitfast")})
    for make in plants.values():  # compile and warm every path once
        step_time(robot, reference, make(), duration=0.5)
    ratios = {name: [] for name in plants}
    for _ in range(3):
        for name, make in plants.items():
            rnea = rnea_time(robot)
            ratios[name].append(step_time(robot, reference, make()) / rnea)
    print(f"UR5, ADSMC, sampled at 1 kHz with recording; ratio to one pin.rnea ({rnea_time(robot) * 1e6:.2f} µs):")
    for name, values in ratios.items():
        print(f"  {name:<20} {min(values):5.1f} - {max(values):5.1f}")


if __name__ == "__main__":
    main()
