"""Controllers: the paper's ADSMC, its classic SMC baseline (30), computed torque; each a
:class:`Controller` (:mod:`adsmc.controllers.base`), one module each."""

from .adsmc import ADSMC
from .base import Controller, Evaluation
from .computed_torque import ComputedTorque
from .smc import ClassicSMC

__all__ = ["ADSMC", "CONTROLLERS", "ClassicSMC", "ComputedTorque", "Controller", "Evaluation"]

#: the controllers by their short names (the command line's and the studies'), each with
#: the paper's gains by default
CONTROLLERS = {"adsmc": ADSMC, "smc": ClassicSMC, "ctc": ComputedTorque}
