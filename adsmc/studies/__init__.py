"""Studies built on Scenarios: the paper's (:mod:`~adsmc.studies.paper_study`), a robot
file's (:mod:`~adsmc.studies.robot_scenario`), the fault matrix
(:mod:`~adsmc.studies.faults`, run as ``python -m adsmc.studies.faults``) and Monte Carlo sweeps (:mod:`~adsmc.studies.sweeps`)."""

from .paper_study import paper_runs, run_paper_study
from .robot_scenario import robot_scenario
from .sweeps import Study, SweepResult, dask_executor, summary_table, sweep

__all__ = [
    "Study",
    "SweepResult",
    "dask_executor",
    "paper_runs",
    "robot_scenario",
    "run_paper_study",
    "summary_table",
    "sweep",
]
