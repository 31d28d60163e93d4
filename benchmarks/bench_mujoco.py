"""Cost of one sampled closed-loop step on UR5 (ADSMC at 1 kHz, recording included) with
each plant, as a ratio to one ``pin.rnea`` call in the same process: the Pinocchio RK4
plant and MuJoCo's RK4, Euler and implicitfast (targets: MuJoCo RK4 <= 13, Euler <= 7);
then a sweep's runs per second on each plant, and one plant step alone.
A step's cost is a 10 s run's time, less that of a 10 ms run (what a run costs once:
building and checking the scenario, the metrics), over the 9990 steps between them; each
run is timed three times and the fastest kept, as ``timeit`` does for ``pin.rnea``, so
that both sides of the ratio are a best case on a shared machine. The plants run in
turns, five rounds; each row gives the lowest and the highest ratio.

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
    long, short = (min(run_time(robot, reference, make(), duration) for _ in range(REPEAT)) for duration in (10.0, 0.01))
    return (long - short) / 9990


def floor_time(robot, reference, integrator, record=False) -> float:
    """One period of compute + mj_step in a bare loop (10 s timed after the setup, the
    fastest of REPEAT); with ``record``, the state, torque and the observer's estimate
    (read through the controller's public ``d_hat``, ``gamma_hat``) stored too, into
    preallocated rows: the least a loop that records through the public API costs."""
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

    return min(bare(10000) for _ in range(REPEAT)) / 10000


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
    costs, rneas = {name: [] for name in [*plants, *floors]}, []
    for _ in range(5):
        for name, make in plants.items():
            rneas.append(rnea_time(robot))
            costs[name].append(step_time(robot, reference, make))
        for name, (integrator, record) in floors.items():
            rneas.append(rnea_time(robot))
            costs[name].append(floor_time(robot, reference, integrator, record))
    rnea = min(rneas)  # each step's cost over the best rnea of the whole benchmark: best case over best case
    print(f"UR5, ADSMC, sampled at 1 kHz with recording; ratio to one pin.rnea ({rnea * 1e6:.2f} µs, the fastest "
          f"of {len(rneas)} timings; the slowest {max(rneas) * 1e6:.2f} µs); lowest - highest of 5 rounds:")
    for name, values in costs.items():
        print(f"  {name:<26} {min(values) / rnea:5.1f} - {max(values) / rnea:5.1f}")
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
    plant_steps(robot)


def plant_steps(robot) -> None:
    """One plant step alone, without and with the sweep study's friction (viscous 1 N m
    s/rad, Coulomb 0.5 N m), lowest of 3 rounds over the fastest rnea: what each plant
    costs on its own."""
    import mujoco

    from adsmc.sim.disturbances import Disturbance, Friction
    from adsmc.sim.plants import RigidBodyPlant

    q, v, tau = robot.home, np.full(robot.nv, 0.1), np.zeros(robot.nv)
    makes = {"Pinocchio RK4": lambda: RigidBodyPlant(robot), "MuJoCo RK4": lambda: adsmc.MuJoCoPlant(robot, integrator="RK4"),
             "MuJoCo Euler": lambda: adsmc.MuJoCoPlant(robot, integrator="Euler")}
    costs, rneas = {}, []
    for _ in range(3):
        for name, make in makes.items():
            for friction in (None, Friction.of(robot, 1.0, 0.5)):
                plant = make()
                plant.start(q, v, Disturbance(), friction)
                rneas.append(rnea_time(robot))
                cost = min(timeit.repeat(lambda: plant.step(0.0, tau, 1e-3), number=1000, repeat=20)) / 1000
                costs.setdefault((name, "with friction" if friction else "no friction"), []).append(cost)
            if name.startswith("MuJoCo"):  # the engine's own step, for the plant's overhead beyond it
                model, data = plant.model, plant.data
                cost = min(timeit.repeat(lambda: mujoco.mj_step(model, data), number=1000, repeat=20)) / 1000
                costs.setdefault((name, "bare mj_step"), []).append(cost)
    print("One plant step alone on UR5, ratio to one pin.rnea (the fastest of each; lowest of 3 rounds):")
    for (name, what), values in costs.items():
        print(f"  {name:<14} {what:<14} {min(values) / min(rneas):5.1f}")


def sweep_rate(plant: str, samples: int = 8) -> float:
    from adsmc.studies.sweeps import Study, sweep

    study = Study.default("ur5", duration=2.0, plant=plant)
    sweep(study, 1, seed=99, workers=1, progress=False)  # warm: the base scenario, numba's cache
    start = time.perf_counter()
    sweep(study, samples, seed=1, workers=1, progress=False)
    return samples * len(study.controllers) / (time.perf_counter() - start)


if __name__ == "__main__":
    main()
