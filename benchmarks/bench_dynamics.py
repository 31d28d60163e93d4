"""Cost of the dynamics objects' methods, as ratios to one ``pin.rnea`` call measured in
the same process (a ratio, not a wall-clock time: these machines are shared and noisy).

Run: python benchmarks/bench_dynamics.py
"""

import timeit

import numpy as np
import pinocchio as pin

import adsmc


def per_call(function, number=20000, repeat=7) -> float:
    """Best of ``repeat`` timings of ``number`` calls, in seconds per call."""
    return min(timeit.repeat(function, number=number, repeat=repeat)) / number


def main() -> None:
    rng = np.random.default_rng(0)
    rows = []
    for name in ("ur5", "paper_2dof"):
        robot = adsmc.load_robot(name)
        model, data = robot.model, robot.data
        q, v, a = robot.random_configuration(rng), rng.normal(size=robot.nv), rng.normal(size=robot.nv)
        rnea = per_call(lambda: pin.rnea(model, data, q, v, a))
        rows.append((name, "pin.rnea", rnea, 1.0))
        for label, call in [
            ("inverse_dynamics", lambda: robot.inverse_dynamics(q, v, a)),
            ("nonlinear_effects", lambda: robot.nonlinear_effects(q, v)),
            ("mass_matrix", lambda: robot.mass_matrix(q)),
            ("forward_dynamics", lambda: robot.forward_dynamics(q, v, a)),
            ("pin.aba (raw)", lambda: pin.aba(model, data, q, v, a)),
        ]:
            cost = per_call(call)
            rows.append((name, label, cost, cost / rnea))
        if name == "paper_2dof":
            paper = adsmc.PaperTwoDof()
            for label, call in [
                ("PaperTwoDof.inverse_dynamics", lambda: paper.inverse_dynamics(q, v, a)),
                ("PaperTwoDof.forward_dynamics", lambda: paper.forward_dynamics(q, v, a)),
            ]:
                cost = per_call(call)
                rows.append((name, label, cost, cost / rnea))
    print(f"{'robot':<12} {'call':<30} {'µs':>8} {'× rnea':>8}")
    for robot_name, label, cost, ratio in rows:
        print(f"{robot_name:<12} {label:<30} {cost * 1e6:>8.2f} {ratio:>8.2f}")


if __name__ == "__main__":
    main()
