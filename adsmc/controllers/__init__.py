"""Controllers: the paper's ADSMC, its classic SMC baseline (30), computed torque; each a
:class:`Controller` (:mod:`adsmc.controllers.base`: how to write one), one module each;
which one a name means (:mod:`adsmc.controllers.registry`)."""

import inspect

from .adsmc import ADSMC
from .base import Controller, Evaluation
from .computed_torque import ComputedTorque
from .registry import CONTROLLERS, controller_class, gain_key, is_short_name, label_of, register
from .smc import ClassicSMC

__all__ = ["ADSMC", "CONTROLLERS", "ClassicSMC", "ComputedTorque", "Controller", "Evaluation", "controller_class",
           "default_gains", "gain_key", "gain_names", "gains_of", "is_short_name", "label_of", "register"]


def default_gains(controller: type) -> dict:
    """A controller class's gains (:func:`gain_names`) with their defaults (the paper's
    values; None for an option that is off, such as ADSMC's ``gamma_max``)."""
    parameters = inspect.signature(controller).parameters
    return {name: parameters[name].default for name in gain_names(controller)}


def gain_names(controller: type) -> tuple:
    """The names of a controller class's gains: its constructor's keyword arguments that
    are gains or bounds (a number, or one per joint), as the class declares them in
    ``gain_names`` (:class:`Controller`'s doc); for a class that declares none, those
    whose default is a number, and ``torque_limit`` where it takes one."""
    declared = getattr(controller, "gain_names", None)
    if declared is not None:
        return tuple(declared)
    parameters = inspect.signature(controller).parameters.values()
    return tuple(p.name for p in parameters if p.name == "torque_limit" or isinstance(p.default, (int, float))
                 and not isinstance(p.default, bool))


def gains_of(controller: Controller) -> dict:
    """The gains a controller runs with, as plain data (a number, one per joint as a list,
    or None for an option that is off): its class's :func:`gain_names` read off the
    instance; a gain it does not keep under its name is left out."""
    kept = {name: getattr(controller, name) for name in gain_names(type(controller)) if hasattr(controller, name)}
    return {name: value.tolist() if hasattr(value, "tolist") else value for name, value in kept.items()}
