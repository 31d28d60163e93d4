"""Runs per second of the paper scenario (10 s at 1 kHz, ADSMC and classic SMC on
PaperTwoDof under Table 1's ±) on local processes and on a Dask LocalCluster of
single-threaded workers, 1 against 2 workers (the project's target: Dask's 2-worker
speed-up at least 80 % of the ideal 2x).

Run: python benchmarks/bench_sweep.py [--samples N]
"""

import argparse
import time

from adsmc.studies.sweeps import Study, dask_executor, sweep

STUDY = Study.default("PaperTwoDof")


def runs_per_second(samples: int, **where) -> float:
    sweep(STUDY, 2, seed=99, progress=False, **where)  # warm the workers: imports and numba's cache
    start = time.perf_counter()
    sweep(STUDY, samples, seed=1, progress=False, **where)
    return samples * len(STUDY.controllers) / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--samples", type=int, default=24)
    samples = parser.parse_args().samples
    rates = {}
    for workers in (1, 2):
        rates["processes", workers] = runs_per_second(samples, workers=workers)
        with dask_executor("local", workers=workers) as executor:
            rates["dask", workers] = runs_per_second(samples, executor=executor)
    for kind in ("processes", "dask"):
        one, two = rates[kind, 1], rates[kind, 2]
        print(f"{kind:<9}: 1 worker {one:.2f} runs/s, 2 workers {two:.2f} runs/s, "
              f"speed-up {two / one:.2f}x = {50 * two / one:.0f} % of the ideal 2x")


if __name__ == "__main__":
    main()
