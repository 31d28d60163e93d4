"""Cost of one controller step (``compute``: torque plus observer/adaptation update) as a
ratio to one ``pin.rnea`` call measured in the same process (the project's target for
ADSMC: <= 2.2x on UR5, <= 3x on the 2-DOF fixture), and the start-up cost of the compiled
ADSMC.

Each ratio is the median over repeats of (controller time / rnea time) measured back to
back, so a noisy neighbour on a shared machine moves both together.

Run: python benchmarks/bench_controllers.py
"""

import itertools
import statistics
import subprocess
import sys
import timeit

import numpy as np
import pinocchio as pin

import adsmc


def ratio(function, baseline, number=20000, repeat=15) -> tuple[float, float]:
    """(median time of ``function`` [s], median ratio to ``baseline``), interleaved."""
    times, ratios = [], []
    for _ in range(repeat):
        base = timeit.timeit(baseline, number=number) / number
        cost = timeit.timeit(function, number=number) / number
        times.append(cost)
        ratios.append(cost / base)
    return statistics.median(times), statistics.median(ratios)


def startup() -> None:
    """Seconds for ``import adsmc``, then for the first ADSMC (loads numba and the cached
    compiled step) and its first call, each in a fresh interpreter."""
    script = (
        "import time; t0 = time.perf_counter(); import adsmc; t1 = time.perf_counter(); "
        "r = adsmc.load_robot('paper_2dof'); t2 = time.perf_counter(); c = adsmc.ADSMC(r); "
        "import numpy as np; c.compute(0.0, *np.zeros((5, 2))); t3 = time.perf_counter(); "
        "print(f'import adsmc {t1 - t0:.2f} s, first ADSMC + first compute {t3 - t2:.2f} s')"
    )
    print(subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True).stdout.strip())


def main() -> None:
    rng = np.random.default_rng(0)
    print(f"{'robot':<12} {'controller':<22} {'µs':>8} {'× rnea':>8}")
    for name in ("ur5", "paper_2dof"):
        robot = adsmc.load_robot(name)
        q_d = robot.random_configuration(rng)
        q = robot.integrate(q_d, 0.01 * rng.normal(size=robot.nv))
        v, v_d, a_d = rng.normal(size=(3, robot.nv))

        def rnea():
            pin.rnea(robot.model, robot.data, q, v, a_d)

        base = timeit.timeit(rnea, number=20000) / 20000
        print(f"{name:<12} {'pin.rnea':<22} {base * 1e6:>8.2f} {1.0:>8.2f}")
        for label, controller in [
            ("ADSMC", adsmc.ADSMC(robot)),
            ("ADSMC backend=numpy", adsmc.ADSMC(robot, backend="numpy")),
            ("ClassicSMC", adsmc.ClassicSMC(robot)),
            ("ComputedTorque", adsmc.ComputedTorque(robot)),
        ]:
            clock = itertools.count(0.0, 1e-3)  # 1 kHz sample times, so the observer advances
            cost, times_rnea = ratio(lambda: controller.compute(next(clock), q, v, q_d, v_d, a_d), rnea)
            print(f"{name:<12} {label:<22} {cost * 1e6:>8.2f} {times_rnea:>8.2f}")
    startup()


if __name__ == "__main__":
    main()
