"""Everything specific to the paper (Liu, Liu, Sheng 2020): its 2-DOF robot in closed
form (eq. (28), :class:`PaperTwoDof`), Table 1 and Table 2 as data, its disturbances,
its simulation study as a Scenario, and the fit of the URDF fixture (:mod:`adsmc.paper.fixture`).
What the paper gets wrong and what we chose: docs/paper-notes.md."""

from .disturbance import paper_disturbance
from .model import FORMS, PaperTwoDof
from .scenario import CHOICES, MODELS, choices, paper_model, paper_reference, paper_scenario, smc_f_half
from .tables import TABLE1, TABLE1_RANGE, TABLE2, table1

__all__ = [
    "CHOICES",
    "choices",
    "FORMS",
    "MODELS",
    "PaperTwoDof",
    "TABLE1",
    "TABLE1_RANGE",
    "TABLE2",
    "paper_disturbance",
    "paper_model",
    "paper_reference",
    "paper_scenario",
    "smc_f_half",
    "table1",
]
