"""Controllers: the paper's ADSMC, its classic SMC baseline (30), computed torque."""

from .adsmc import ADSMC
from .base import Controller
from .computed_torque import ComputedTorque
from .gains import GainError
from .smc import ClassicSMC

__all__ = ["ADSMC", "ClassicSMC", "ComputedTorque", "Controller", "GainError"]
