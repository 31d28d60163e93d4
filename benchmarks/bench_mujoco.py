"""Cost of one sampled closed-loop step on UR5 (ADSMC at 1 kHz, recording included) with
each plant, as a ratio to one ``pin.rnea`` call in the same process: the Pinocchio RK4
plant and MuJoCo's RK4, Euler and implicitfast (targets: MuJoCo RK4 <= 13, Euler <= 7).
A step's cost is the difference of a 10 s and a 2 s run over their 8000 steps, so what a
run costs once (building and checking the scenario) is left out; each run is timed three
times and the fastest kept, as ``timeit`` does for ``pin.rnea``, so that both sides of
the ratio are a best case on a shared machine. The plants run in turns, five rounds;
each row gives the lowest and the highest ratio.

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


def run_time(robot, reference, plant, duration) -> float:
    start = time.perf_counter()
    adsmc.simulate(robot, adsmc.ADSMC(robot), reference, duration, plant=plant)
    return time.perf_counter() - start


#: timings of each run, the fastest kept
REPEAT = 3


def step_time(robot, reference, make) -> float:
    long, short = (min(run_time(robot, reference, make(), duration) for _ in range(REPEAT)) for duration in (10.0, 2.0))
    return (long - short) / 8000


def floor_time(robot, reference, integrator, record=False) -> float:
    """One period of compute + mj_step in a bare loop (the difference of 10 s and 2 s,
    each the fastest of REPEAT); with ``record``, the state, torque and the observer's
    estimate stored too, into preallocated rows: the least any loop that records costs."""
    import mujoco

    def bare(steps):
        plant, controller = adsmc.MuJoCoPlant(robot, integrator=integrator), adsmc.ADSMC(robot)
        model, data = plant.model, plant.data
        model.opt.timestep = 1e-3
        times = np.arange(steps + 1) * 1e-3
        Q_d, V_d, A_d = reference.sample(times)
        qpos, qvel, force = data.qpos, data.qvel, data.qfrc_applied
        Q, V, tau, d_hat = (np.empty((steps + 1, robot.nv)) for _ in range(4))
        gamma_hat = np.empty(steps + 1)
        qpos[:], qvel[:] = Q_d[0], V_d[0]
        Q[0], V[0] = qpos, qvel
        start = time.perf_counter()
        if record:
            for k in range(steps):
                tau[k] = force[:] = controller.compute(times[k], Q[k], V[k], Q_d[k], V_d[k], A_d[k])
                d_hat[k], gamma_hat[k] = controller.d_hat, controller.gamma_hat
                mujoco.mj_step(model, data)
                Q[k + 1], V[k + 1] = qpos, qvel
        else:
            for k in range(steps):
                force[:] = controller.compute(times[k], qpos.copy(), qvel.copy(), Q_d[k], V_d[k], A_d[k])
                mujoco.mj_step(model, data)
        return time.perf_counter() - start

    return (min(bare(10000) for _ in range(REPEAT)) - min(bare(2000) for _ in range(REPEAT))) / 8000


def main() -> None:
    robot = adsmc.load_robot("ur5")
    reference = adsmc.Sinusoid(robot.home, 0.3, 0.5, robot=robot)
    plants = {"Pinocchio RK4": lambda: None}
    plants.update({f"MuJoCo {name}": (lambda name=name: adsmc.MuJoCoPlant(robot, integrator=name))
                   for name in ("RK4", "Euler", "implicitfast")})
    for make in plants.values():  # compile and warm every path once
        run_time(robot, reference, make(), 0.5)
    floors = {f"{what}: {integrator}": (integrator, what == "floor + recording")
              for what in ("floor", "floor + recording") for integrator in ("RK4", "Euler")}
    ratios = {name: [] for name in [*plants, *floors]}
    for _ in range(5):
        for name, make in plants.items():
            rnea = rnea_time(robot)
            ratios[name].append(step_time(robot, reference, make) / rnea)
        for name, (integrator, record) in floors.items():
            rnea = rnea_time(robot)
            ratios[name].append(floor_time(robot, reference, integrator, record) / rnea)
    print(f"UR5, ADSMC, sampled at 1 kHz with recording; ratio to one pin.rnea ({rnea_time(robot) * 1e6:.2f} µs):")
    for name, values in ratios.items():
        print(f"  {name:<26} {min(values):5.1f} - {max(values):5.1f}")
    engines = ("pinocchio", "mujoco", "mujoco-euler")
    rates = {engine: [] for engine in engines}
    for _ in range(3):  # in turns, so that each round's ratios share the machine's state
        for engine in engines:
            rates[engine].append(sweep_rate(engine))
    print("Sweep on one worker, UR5's default study, 2 s runs: runs per second, and the ratio to the Pinocchio plant "
          "in the same round (lowest - highest of 3 rounds):")
    for engine in engines:
        speedups = [rate / base for rate, base in zip(rates[engine], rates["pinocchio"])]
        print(f"  {engine:<14} {min(rates[engine]):5.2f} - {max(rates[engine]):5.2f} runs/s, "
              f"{min(speedups):4.2f} - {max(speedups):4.2f}x")


def sweep_rate(plant: str, samples: int = 8) -> float:
    from adsmc.studies.sweeps import Study, sweep

    study = Study.default("ur5", duration=2.0, plant=plant)
    sweep(study, 1, seed=99, workers=1, progress=False)  # warm: the base scenario, numba's cache
    start = time.perf_counter()
    sweep(study, samples, seed=1, workers=1, progress=False)
    return samples * len(study.controllers) / (time.perf_counter() - start)


if __name__ == "__main__":
    main()
