"""The command line's argument types: each reads an option's text and checks it by the
rules of :mod:`adsmc.checks`; a failure says what was expected and what was given, in
one line (argparse prints it and exits with status 2)."""

from __future__ import annotations

import argparse

from .. import checks
from ..checks import shown
from ..controllers import CONTROLLERS, controller_class
from ..errors import InputError

__all__ = ["argument", "controllers", "gain", "gains", "given", "integer", "locked", "plain", "seconds"]


def argument(parse, check, expected: str):
    """An argparse type: ``parse`` the text, then ``check`` it (a rule of
    :mod:`adsmc.checks`); a failure says what was ``expected`` and what was given."""

    def convert(text: str):
        try:
            return check(parse(text))
        except (ValueError, InputError):
            raise argparse.ArgumentTypeError(f"expected {expected}, got {shown(text)}") from None

    return convert


def plain(parse):
    """``parse`` (float or int) of text written in ASCII without spaces or underscores
    (Python would also read ``1_0`` as 10 and ``١`` as 1); a float as the double that is
    the number written (:func:`adsmc.checks.float_text`: ``1e-400`` is no 0.0)."""

    def read(text: str):
        if not text.isascii() or "_" in text or text != text.strip():
            raise ValueError(text)
        return checks.float_text(text) if parse is float else parse(text)

    return read


def seconds():
    return argument(plain(float), lambda x: checks.number("value", x, checks.POSITIVE, "s"),
                     checks.expected_number(checks.POSITIVE, "s"))


def integer(minimum: int):
    return argument(plain(int), lambda x: checks.integer("value", x, minimum), f"an integer >= {minimum}")


def gain(text: str) -> tuple:
    """An argparse type: ``CONTROLLER.NAME=VALUE``, CONTROLLER as ``--controller`` names it
    (a short name, ``module:Class`` or ``file.py:Class``; the gain's name is after its last
    dot), VALUE a number, one per joint separated by commas, or ``urdf`` (a torque limit
    from the robot's file); the controller checks the name and the value. Returns
    (controller, gain, value, the option as given)."""
    target, equals, value = text.rpartition("=")  # a value has no "=", a path may
    controller, dot, name = target.rpartition(".")
    if not equals or not dot or not controller or not name.isidentifier():
        raise argparse.ArgumentTypeError(f"expected CONTROLLER.NAME=VALUE with CONTROLLER a short name ({', '.join(CONTROLLERS)}), "
                                         f"module:Class or file.py:Class, got {checks.shown(text)}")
    if value == "urdf":
        return controller, name, value, text
    try:
        numbers = [checks.number("value", plain(float)(part), checks.FINITE) for part in value.split(",")]
    except (ValueError, InputError) as why:
        beyond = f" ({why})" if "double" in str(why) else ""
        raise argparse.ArgumentTypeError(f"expected CONTROLLER.NAME=VALUE with VALUE a finite number, one per joint "
                                         f"separated by commas, or urdf, got {checks.shown(text)}{beyond}") from None
    return controller, name, numbers[0] if len(numbers) == 1 and "," not in value else numbers, text


def gains(given) -> dict:
    """The ``--gain`` options as {controller: {gain: value}} (a later one wins)."""
    gains = {}
    for controller, name, value, _ in given or ():
        gains.setdefault(controller, {})[name] = value
    return gains


def controllers(text: str) -> tuple:
    """An argparse type: controllers separated by commas, each a short name, ``module:Class``
    or ``file.py:Class`` (:mod:`adsmc.controllers.registry`), each once; or ``all``, every
    short name. The classes are found (a user's module imported) as the option is read."""
    if text == "all":
        return tuple(CONTROLLERS)
    names = tuple(text.split(","))
    if any(not name for name in names) or len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f"expected distinct controllers separated by commas, got {checks.shown(text)}")
    for name in names:
        try:
            controller_class(name)
        except InputError as error:
            raise argparse.ArgumentTypeError(str(error)) from None
    return names


def locked(text: str) -> list | dict:
    """An argparse type: ``--locked-joints J1,J2`` (each locked at the robot's home) or
    ``J1=POSITION,J2=POSITION`` [rad, m] (:func:`adsmc.load_robot`)."""
    names, positions = [], {}
    for item in text.split(","):
        name, equals, position = item.partition("=")
        if not name or (equals and not position):
            raise argparse.ArgumentTypeError(f"expected joint names separated by commas, each NAME or NAME=POSITION, "
                                             f"got {checks.shown(text)}")
        if equals:
            try:
                positions[name] = checks.number("position", plain(float)(position), checks.FINITE)
            except (ValueError, InputError):
                raise argparse.ArgumentTypeError(f"expected NAME=POSITION with POSITION a finite number [rad, m], got "
                                                 f"{checks.shown(item)}") from None
        if name in names:
            raise argparse.ArgumentTypeError(f"expected each joint named once, got {checks.shown(name)} twice in "
                                             f"{checks.shown(text)}")
        names.append(name)
    if positions and len(positions) != len(names):
        raise argparse.ArgumentTypeError(f"expected every joint with a position or none, got {checks.shown(text)}")
    return positions or names


def given(what: str):
    """An argparse type for text that must not be empty (``--json ""`` is a mistake, not
    a request for no output)."""

    def convert(value: str) -> str:
        if not value:
            raise argparse.ArgumentTypeError(f"expected {what}, got ''")
        return value

    return convert
