"""Cost of one sampled closed-loop step (controller at 1 kHz, plant by one RK4 step) on
UR5, as a ratio to one ``pin.rnea`` call in the same process (issue target: <= 12x), with
the breakdown per part of the step; and the wall time of ``adsmc paper``.

Run: python benchmarks/bench_simulate.py
"""

import subprocess
import sys
import time
import timeit

import numpy as np
import pinocchio as pin

import adsmc


def per_call(function, number=5000) -> float:
    return min(timeit.repeat(function, number=number, repeat=7)) / number


def main() -> None:
    robot = adsmc.load_robot("ur5")
    reference = adsmc.Sinusoid(robot.home, 0.3, 0.5, robot=robot)
    q, v, a = robot.home, np.full(6, 0.1), np.zeros(6)
    rnea = per_call(lambda: pin.rnea(robot.model, robot.data, q, v, a))
    controller = adsmc.ADSMC(robot)
    duration = 10.0
    start = time.perf_counter()
    adsmc.simulate(robot, controller, reference, duration)
    step = (time.perf_counter() - start) / (duration / 1e-3)
    print(f"UR5, ADSMC, 10 s at 1 kHz: {step * 1e6:.1f} µs per step = {step / rnea:.1f} x pin.rnea ({rnea * 1e6:.2f} µs)")
    q_d, v_d, a_d = (x[0] for x in reference.sample([0.0]))
    controller.reset()
    clock = iter(np.arange(10**7) * 1e-3)
    parts = {
        "controller.compute": lambda: controller.compute(next(clock), q, v, q_d, v_d, a_d),
        "4 x pin.aba (RK4 stages)": lambda: [pin.aba(robot.model, robot.data, q, v, a) for _ in range(4)],
        "RK4 vector glue (22 numpy ops)": lambda: [v + 0.5 * v for _ in range(11)],
        "recording (8 row copies)": lambda: [a.copy() for _ in range(8)],
        "extra ABA for the recorded d_true": lambda: pin.aba(robot.model, robot.data, q, v, a),
        "pin.difference (error)": lambda: pin.difference(robot.model, q_d, q),
    }
    for name, function in parts.items():
        cost = per_call(function)
        print(f"  {name:<32} {cost * 1e6:>6.2f} µs = {cost / rnea:>5.1f} x rnea")
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "adsmc.cli", "paper", "--no-figures"], check=True, capture_output=True)
    print(f"adsmc paper --no-figures: {time.perf_counter() - start:.1f} s wall")
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "adsmc.cli", "paper", "--out", "/tmp/adsmc-bench-paper"], check=True, capture_output=True)
    print(f"adsmc paper (with figures): {time.perf_counter() - start:.1f} s wall")


if __name__ == "__main__":
    main()
