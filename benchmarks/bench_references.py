"""Cost of a reference per control period, as a ratio to one ``pin.rnea`` call on UR5
measured in the same process (the target for the planned references: <= 0.5 rnea per
period), and what it costs to build each.

A run samples its reference a chunk of 4096 control periods at a time
(:mod:`adsmc.sim.loop`); here ``sample()`` goes over a 10 s run's 1 ms grid in such
chunks, and its time is divided by the run's periods. Each ratio is the best over
rounds of (reference time / rnea time) measured back to back, so a noisy neighbour on a
shared machine moves both together.

Run: python benchmarks/bench_references.py
"""

import functools
import timeit

import numpy as np
import pinocchio as pin

import adsmc
from adsmc.sim.loop import CHUNK
from adsmc.sim.sampled import Trajectory
from adsmc.sim.waypoints import Waypoints

DURATION, DT = 10.0, 1e-3


def run_grid(reference, grid) -> None:
    """Sample ``reference`` over ``grid`` as the sampled loop does, a chunk at a time."""
    for start in range(0, grid.size, CHUNK):
        reference.sample(grid[start: start + CHUNK])


def ratio(function, baseline, periods: int, rounds: int = 7) -> tuple[float, float]:
    """(best time of ``function`` per control period [s], best ratio of that to one
    ``baseline`` call), interleaved."""
    times, ratios = [], []
    for _ in range(rounds):
        base = timeit.timeit(baseline, number=20000) / 20000
        cost = timeit.timeit(function, number=3) / 3 / periods
        times.append(cost)
        ratios.append(cost / base)
    return min(times), min(ratios)


def references(robot, rng) -> dict:
    """The references compared, each a function that builds it."""
    t = np.linspace(0.0, DURATION, 1000)
    frequencies = np.linspace(0.2, 0.45, robot.nv)
    phase = 2 * np.pi * np.outer(t, frequencies)
    q = robot.home + 0.3 * np.sin(phase)
    v = 0.3 * 2 * np.pi * frequencies * np.cos(phase)
    a = -0.3 * (2 * np.pi * frequencies) ** 2 * np.sin(phase)
    waypoints = [robot.home] + [robot.home + rng.uniform(-0.5, 0.5, robot.nv) for _ in range(4)]
    return {
        "Trajectory, 1000 samples (q)": lambda: Trajectory.from_samples(t, q, robot=robot),
        "Trajectory, 1000 samples (q, v, a)": lambda: Trajectory.from_samples(t, q, v, a, robot=robot),
        "Waypoints, 5 waypoints": lambda: Waypoints(robot, waypoints, max_acceleration=4.0, max_jerk=40.0),
        "Sinusoid": lambda: adsmc.Sinusoid(robot.home, 0.3, frequencies, robot=robot),
    }


def main() -> None:
    rng = np.random.default_rng(0)
    robot = adsmc.load_robot("ur5")
    q = robot.random_configuration(rng)
    v, a = rng.normal(size=(2, robot.nv))

    def rnea():
        pin.rnea(robot.model, robot.data, q, v, a)

    grid = np.arange(round(DURATION / DT) + 1) * DT
    base = min(timeit.repeat(rnea, number=20000, repeat=5)) / 20000
    print(f"UR5, sample() over a {DURATION:g} s run at {DT * 1e3:g} ms in chunks of {CHUNK}; pin.rnea {base * 1e6:.2f} µs")
    print(f"{'reference':<36} {'build ms':>9} {'µs/period':>10} {'× rnea':>8}")
    for label, build in references(robot, rng).items():
        built = min(timeit.repeat(build, number=1, repeat=5))
        reference = build()
        cost, times_rnea = ratio(functools.partial(run_grid, reference, grid), rnea, grid.size)
        print(f"{label:<36} {built * 1e3:>9.2f} {cost * 1e6:>10.3f} {times_rnea:>8.3f}")


if __name__ == "__main__":
    main()
