"""Controllers: the paper's ADSMC, its classic SMC baseline (30), computed torque; each a
:class:`Controller` (:mod:`adsmc.controllers.base`: how to write one), one module each;
which one a name means (:mod:`adsmc.controllers.registry`)."""

from .adsmc import ADSMC
from .base import Controller, Evaluation
from .computed_torque import ComputedTorque
from .registry import (CONTROLLERS, build, check_gain_names, controller_class, default_gains, gain_key, gain_names,
                       gains_of, is_short_name, label_of, register)
from .smc import ClassicSMC

__all__ = ["ADSMC", "CONTROLLERS", "ClassicSMC", "ComputedTorque", "Controller", "Evaluation", "build", "check_gain_names",
           "controller_class", "default_gains", "gain_key", "gain_names", "gains_of", "is_short_name", "label_of",
           "register"]
