"""Cost of one sampled closed-loop step (controller at 1 kHz, plant by one RK4 step) on
UR5, as a ratio to one ``pin.rnea`` call in the same process (the project's target,
<= 12x, is not met: the breakdown per part of the step shows where the rest goes); and
the wall time of ``adsmc paper``.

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
    def rnea_call():
        return per_call(lambda: pin.rnea(robot.model, robot.data, q, v, a))

    rnea = rnea_call()
    controller = adsmc.ADSMC(robot)
    duration = 10.0
    start = time.perf_counter()
    adsmc.simulate(robot, controller, reference, duration)
    step = (time.perf_counter() - start) / (duration / 1e-3)
    rnea = min(rnea, rnea_call())  # timed before and after the run: the quieter of the two
    print(f"UR5, ADSMC, 10 s at 1 kHz: {step * 1e6:.1f} µs per step = {step / rnea:.1f} x pin.rnea ({rnea * 1e6:.2f} µs)")
    q_d, v_d, a_d = (x[0] for x in reference.sample([0.0]))
    controller.reset()
    clock = iter(np.arange(10**7) * 1e-3)
    from adsmc.sim import rk4_kernel as kernel

    out, mean = np.empty(6), np.empty(6)
    row = np.empty((1, 6))

    def rk4_arithmetic():
        for _ in range(4):
            kernel.advance(q, v, v, a, 1e-3, out, mean)
        kernel.slopes(v, v, v, v, a, a, a, a, out, mean)

    def recording():
        for _ in range(5):  # q, v, tau, d_hat, gamma_hat; time, reference and error go in a chunk at a time
            row[0] = q

    parts = {
        "controller.compute": lambda: controller.compute(next(clock), q, v, q_d, v_d, a_d),
        "4 x pin.aba (RK4 stages)": lambda: [pin.aba(robot.model, robot.data, q, v, a) for _ in range(4)],
        "RK4 arithmetic (5 compiled calls)": rk4_arithmetic,
        "recording (5 row copies)": recording,
        "divergence check": lambda: kernel.bounded(q, v, 1e6),
    }
    total = 0.0
    for name, function in parts.items():
        cost = per_call(function)
        total += cost
        print(f"  {name:<34} {cost * 1e6:>6.2f} µs = {cost / rnea:>5.1f} x rnea")
    rest = step - total
    print(f"  {'Python: calls, loop, indexing':<34} {rest * 1e6:>6.2f} µs = {rest / rnea:>5.1f} x rnea (the rest)")
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "adsmc.cli", "paper", "--no-figures"], check=True, capture_output=True)
    print(f"adsmc paper --no-figures: {time.perf_counter() - start:.1f} s wall")
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "adsmc.cli", "paper", "--out", "/tmp/adsmc-bench-paper"], check=True, capture_output=True)
    print(f"adsmc paper (with figures): {time.perf_counter() - start:.1f} s wall")


if __name__ == "__main__":
    main()
