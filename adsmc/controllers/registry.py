"""Which controller a name means, how it is built, and its gains: the bundled ones by
their short names, a user's by its class, or by where its class is, wherever a
controller is named (the API, studies, the command line).

A controller is named by

- a short name of :data:`CONTROLLERS` (``adsmc``, ``smc``, ``ctc``, and any a user adds:
  :func:`register`, or ``CONTROLLERS["pd"] = MyPD``: known in this process and the
  workers it forks, not in a Dask cluster's, which know only what they import);
- ``package.module:ClassName``, a class of an importable module;
- ``path/to/file.py:ClassName``, a class of a Python file (run once, as Python runs an
  imported module, with its folder on ``sys.path`` so that it imports the files beside
  it; kept as a module of its own, so a sweep's forked workers have it);
- or, in the API, the class itself (then named ``module:ClassName``).

Each must be a subclass of :class:`adsmc.Controller`. A study file names controllers by
short name only: it is data, and naming a file of code in it would run that code.
"""

from __future__ import annotations

import hashlib
import importlib
import inspect
import importlib.util
import os
import re
import sys
from pathlib import Path

from ..checks import cut, shown
from ..errors import AdsmcError, GainError, InputError
from .adsmc import ADSMC
from .base import Controller
from .computed_torque import ComputedTorque
from .smc import ClassicSMC

__all__ = ["CONTROLLERS", "build", "check_gain_names", "controller_class", "default_gains", "gain_key", "gain_names",
           "gains_of", "is_short_name", "label_of", "register"]

#: the controllers by their short names (the command line's and the studies'), each with
#: the paper's gains by default; a user's class may join (:func:`register`)
CONTROLLERS = {"adsmc": ADSMC, "smc": ClassicSMC, "ctc": ComputedTorque}

_SHORT = re.compile(r"[a-z][a-z0-9_]*")


def register(name: str, controller: type) -> type:
    """Add ``controller`` to :data:`CONTROLLERS` as ``name`` (lowercase letters, digits,
    _), so every command and study names it so; returns the class.

    Raises
    ------
    InputError
        ``name`` is not such a name, or ``controller`` is not a Controller subclass.
    """
    if not isinstance(name, str) or not _SHORT.fullmatch(name):
        raise InputError(f"a controller's short name must be lowercase letters, digits and _, got {shown(name)}")
    CONTROLLERS[name] = _checked_class(controller, name)
    return controller


def is_short_name(name) -> bool:
    """Whether ``name`` is a short name of :data:`CONTROLLERS`."""
    return isinstance(name, str) and name in CONTROLLERS


def label_of(controller) -> str:
    """How ``controller`` (a name, a ``module:Class`` or ``file.py:Class``, or a class) is
    named in tables, files and messages: a name as given, a class as ``module:Class``
    (its short name where it has one in :data:`CONTROLLERS`)."""
    if isinstance(controller, str):
        return controller
    for name, known in CONTROLLERS.items():
        if known is controller:
            return name
    return f"{controller.__module__}:{controller.__qualname__}"


def controller_class(controller) -> type:
    """The class ``controller`` names (module doc).

    Raises
    ------
    InputError
        An unknown short name (the message lists the known ones), a module or file that
        cannot be imported or run (why), no such class in it, or not a Controller.
    """
    if isinstance(controller, type):
        return _checked_class(controller, label_of(controller))
    if not isinstance(controller, str) or not controller:
        raise InputError(f"a controller must be a short name ({', '.join(CONTROLLERS)}), module:Class, file.py:Class or a "
                         f"Controller class, got {shown(controller)}")
    if controller in CONTROLLERS:
        return CONTROLLERS[controller]
    where, colon, name = controller.rpartition(":")
    if not colon or not where or not name.isidentifier():
        raise InputError(f"unknown controller {shown(controller)}: expected a short name ({', '.join(CONTROLLERS)}), "
                         "module:Class or file.py:Class")
    module = _module_of_file(where, controller) if where.endswith(".py") else _module(where, controller)
    found = getattr(module, name, None)
    if found is None:
        raise InputError(f"controller {shown(controller)}: {shown(where)} has no class {shown(name)}")
    return _checked_class(found, controller)


def _module(name: str, spec: str):
    try:
        return importlib.import_module(name)
    except (Exception, SystemExit) as error:  # the user's module: say which and why
        raise InputError(f"controller {shown(spec)}: cannot import {shown(name)}: {type(error).__name__}: "
                         f"{shown(str(error))}") from None


def _module_of_file(path: str, spec: str):
    """The module of the Python file ``path``, run once and kept in ``sys.modules`` under
    a name of its own (its path's hash), so that pickling its classes works where the
    process forks."""
    file = Path(os.path.realpath(os.path.expanduser(path)))
    if not file.is_file():
        raise InputError(f"controller {shown(spec)}: no Python file {shown(path)}")
    name = f"adsmc_user_{file.stem if file.stem.isidentifier() else 'module'}_{hashlib.sha256(str(file).encode()).hexdigest()[:12]}"
    if name in sys.modules:
        return sys.modules[name]
    module_spec = importlib.util.spec_from_file_location(name, file)
    module = importlib.util.module_from_spec(module_spec)
    sys.modules[name] = module
    if str(file.parent) not in sys.path:  # it imports the files beside it, as a script run from there does
        sys.path.append(str(file.parent))
    try:
        module_spec.loader.exec_module(module)
    except (Exception, SystemExit) as error:  # the user's file: say which and why
        del sys.modules[name]
        raise InputError(f"controller {shown(spec)}: running {shown(path)} raised {type(error).__name__}: "
                         f"{shown(str(error))}") from None
    return module


def _checked_class(controller, spec: str) -> type:
    if not (isinstance(controller, type) and issubclass(controller, Controller)):
        raise InputError(f"controller {shown(spec)} must be a subclass of adsmc.Controller, got {shown(controller)}")
    if controller.law is Controller.law:
        raise InputError(f"controller {shown(spec)} implements no law(t, q, v, q_d, v_d, a_d) -> tau (adsmc.Controller's "
                         "doc: how to write a controller)")
    return controller


def gain_key(key: str) -> tuple[str, str]:
    """``"<controller>.<gain>"`` (``adsmc.delta``, ``examples/pd.py:PD.kp``) as (the
    controller's name, the gain's): the gain is after the last dot."""
    controller, _, gain = key.rpartition(".")
    return controller, gain


def check_gain_names(controller, gains: dict) -> None:
    """Refuse, naming it, a gain of ``gains`` that ``controller`` (any name or class of the
    module doc) has not among its :func:`adsmc.controllers.gain_names`.

    Raises
    ------
    GainError
        The first such gain, and the controller's gains.
    """
    known = gain_names(controller_class(controller))
    unknown = sorted(set(gains) - set(known), key=str)
    if unknown:
        raise GainError(f"{cut(label_of(controller))} has no gain {shown(unknown[0])} (gains: {', '.join(known)})")


def build(controller, dynamics, gains: dict) -> Controller:
    """The controller ``controller`` names on the model ``dynamics`` with ``gains`` (by
    name, over its defaults), its gains checked before and read back after.

    Raises
    ------
    InputError
        ``controller`` names no controller, or its constructor raised (the message says
        how); GainError for a gain it has not, a value it refuses, or a gain it takes but
        keeps under no attribute of its name (its runs could not record it).
    """
    check_gain_names(controller, gains)
    try:
        built = controller_class(controller)(dynamics, **gains)
    except AdsmcError:
        raise
    except (Exception, SystemExit) as error:  # the user's class: say whose, and how it failed
        raise InputError(f"building {cut(label_of(controller))} raised {type(error).__name__}: {shown(str(error))}") from error
    unkept = [gain for gain in gains if not hasattr(built, gain)]
    if unkept:
        raise GainError(f"{cut(label_of(controller))} takes the gain {shown(unkept[0])} but keeps no attribute of that name, "
                        "so its runs could not record it (adsmc.Controller's doc, step 2)")
    return built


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
