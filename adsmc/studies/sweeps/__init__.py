"""Monte Carlo and parameter studies: a base scenario plus distributions
(:mod:`~adsmc.studies.sweeps.study`), one sample's runs (:mod:`~adsmc.studies.sweeps.sampling`),
the table (:mod:`~adsmc.studies.sweeps.table`) and its metadata
(:mod:`~adsmc.studies.sweeps.metadata`), and the running of it all on processes or
Dask (:mod:`~adsmc.studies.sweeps.run`)."""

from .run import dask_executor, sweep, sweep_outputs
from .sampling import base_scenario, run_sample
from .study import Study
from .table import SweepResult, summary_table

__all__ = ["Study", "SweepResult", "base_scenario", "dask_executor", "run_sample", "summary_table", "sweep", "sweep_outputs"]
