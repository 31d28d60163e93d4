"""adsmc: the paper's adaptive sliding mode controller (ADSMC) on any fixed-base robot, with its baselines, studies and playback.

``adsmc paper`` reproduces the paper's study (Table 2) on eq. (28) and on the URDF
fixture, with figures and playback pages; ``adsmc run ROBOT`` runs a robot file's default
scenario with each controller; ``adsmc sweep ROBOT`` runs a Monte Carlo study on
processes or Dask; ``adsmc robots`` loads and describes robots. ``--plant`` chooses what
steps the plant, ``--gain CONTROLLER.NAME=VALUE`` sets a gain; ``adsmc COMMAND --help``
lists every option with its default. Bad arguments and bad robots print one line on
stderr and exit with status 2.
"""

from __future__ import annotations

import argparse
import sys
import warnings

from .. import __version__
from ..checks import cut, one_line
from ..controllers import CONTROLLERS
from ..errors import AdsmcError
from ..interrupts import sigterm_as_exit
from ..sim.scenario import PLANTS
from . import commands
from .arguments import controllers, gain, given, integer, locked, seconds

__all__ = ["main"]

#: the longest error line the command prints, in characters: a longer one keeps this many
#: of its start and half as many of its end (which says why), and says how long it was.
#: What each message echoes is bounded already; this bounds the whole
MESSAGE_LENGTH = 1500


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit status 2, no usage dump
        self.exit(2, f"adsmc: error: {one_line(message)}\n")


GAIN_HELP = ("set a gain or bound of a controller as --controller names it, e.g. adsmc.delta=20, adsmc.K=1,1,1,1,1,1,5 (one per joint), adsmc.gamma_max=5, "
             "adsmc.torque_limit=urdf (repeatable; default: the robot file's [gains], else the paper's)")
LOCKED_HELP = ("hold joints still, at home or at J=POSITION [rad, m]; a mimic joint locks with its leader (default: the "
               "robot file's)")
STRICT_HELP = "make a run that leaves its joint limits or saturates its actuators a failure (default: a warning)"
CONTROLLER_HELP = ("controllers separated by commas: short names (" + ", ".join(CONTROLLERS) + "), module:Class or "
                   "file.py:Class (a subclass of adsmc.Controller), or all")
TRAJECTORY_HELP = ("follow this reference: samples (.csv, .npz) or waypoints timed by ruckig (.toml); the run lasts as "
                   "long unless --duration says otherwise (default: the robot file's)")
FILE_FRICTION_HELP = "leave out the damping and friction the robot's file declares (default: they act on the plant)"


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="adsmc", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"adsmc {__version__}")
    subcommands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    paper = subcommands.add_parser("paper", help="reproduce the paper's study (Table 2) on both paper models")
    paper.add_argument("--out", default="adsmc-paper", type=given("a folder"), metavar="DIR", help="folder for the figures (default ./adsmc-paper)")
    paper.add_argument("--json", type=given("a file path"), metavar="PATH", help="also write every printed number as JSON (default: none)")
    paper.add_argument("--duration", type=seconds(), default=10.0, metavar="S", help="run length [s] (default 10)")
    paper.add_argument("--no-figures", action="store_true", help="skip the figures")
    paper.add_argument("--no-html", action="store_true", help="skip the offline HTML playback of each run")
    paper.add_argument("--plant", choices=tuple(PLANTS), default="pinocchio",
                       help="what steps the plant: pinocchio (RK4), or MuJoCo's RK4, Euler or implicitfast (the URDF "
                            "fixture only) (default pinocchio)")
    paper.add_argument("--gain", type=gain, action="append", metavar="CONTROLLER.NAME=VALUE",
                       help="set a gain or bound, e.g. adsmc.delta=20, adsmc.gamma_max=5 (repeatable; default: the paper's gains)")
    paper.set_defaults(run=commands.paper)
    run = subcommands.add_parser("run", help="run a robot's default scenario with each controller")
    run.add_argument("robot", type=given("a robot"), metavar="ROBOT",
                     help="PaperTwoDof (the paper's scenario), a bundled name, .urdf, MJCF or robot file")
    run.add_argument("--controller", type=controllers, metavar="LIST", help=CONTROLLER_HELP
                     + " (default all; with --view, adsmc: it computes only the run it shows)")
    run.add_argument("--plant", choices=tuple(PLANTS), default="pinocchio",
                     help="what steps the plant: pinocchio (RK4), or MuJoCo's RK4, Euler or implicitfast (default pinocchio)")
    run.add_argument("--duration", type=seconds(), metavar="S", help="run length [s] (default: the robot file's; PaperTwoDof 10)")
    run.add_argument("--json", type=given("a file path"), metavar="PATH", help="also write every printed number as JSON (default: none)")
    run.add_argument("--out", type=given("a folder"), metavar="DIR", help="write one figure per controller and their comparison into DIR (default: none)")
    run.add_argument("--html", type=given("a file path"), metavar="PATH", help="write an offline HTML playback (one per controller: PATH with its name added; default: none)")
    run.add_argument("--view", action="store_true", help="then play the run live in the browser, the only one computed (Ctrl-C stops; default: no)")
    run.add_argument("--open", action="store_true", help="with --view, open the browser")
    run.add_argument("--package-dir", type=given("a folder"), action="append", metavar="DIR",
                     help="a folder that resolves the meshes' package:// URIs (repeatable; default: found above the URDF)")
    run.add_argument("--gain", type=gain, action="append", metavar="CONTROLLER.NAME=VALUE", help=GAIN_HELP)
    run.add_argument("--locked-joints", type=locked, metavar="J1,J2", help=LOCKED_HELP)
    run.add_argument("--strict", action="store_true", help=STRICT_HELP)
    run.add_argument("--trajectory", type=given("a trajectory file"), metavar="FILE", help=TRAJECTORY_HELP)
    run.add_argument("--no-file-friction", action="store_true", help=FILE_FRICTION_HELP)
    run.set_defaults(run=commands.run)
    sweep = subcommands.add_parser("sweep", help="a Monte Carlo study over a robot's uncertainty, on processes or Dask")
    sweep.add_argument("robot", type=given("a robot"), metavar="ROBOT", help="PaperTwoDof, a bundled name, .urdf, MJCF or robot file")
    sweep.add_argument("--samples", type=integer(1), required=True, metavar="N", help="how many samples to draw (required)")
    sweep.add_argument("--seed", type=integer(0), default=0, metavar="S", help="the same seed gives the same table (default 0)")
    sweep.add_argument("--out", required=True, type=given("a file path"), metavar="PATH", help="the CSV table (required); rerunning with it resumes")
    sweep.add_argument("--dask", type=given("local or a scheduler address"), metavar="local|ADDRESS", help="run on a Dask LocalCluster or an existing scheduler (default: worker processes here)")
    sweep.add_argument("--workers", type=integer(1), metavar="K", help="worker processes (default: every core)")
    sweep.add_argument("--controllers", type=controllers, metavar="LIST", help=CONTROLLER_HELP + " (default adsmc,smc)")
    sweep.add_argument("--study", type=given("a study file"), metavar="FILE", help="a study file (TOML) instead of the robot's default study")
    sweep.add_argument("--duration", type=seconds(), metavar="S", help="run length [s] (default: the robot file's, else 10)")
    sweep.add_argument("--plant", choices=tuple(PLANTS),
                       help="what steps the plant: pinocchio (RK4), or MuJoCo's RK4, Euler or implicitfast (default pinocchio)")
    sweep.add_argument("--gain", type=gain, action="append", metavar="CONTROLLER.NAME=VALUE", help=GAIN_HELP)
    sweep.add_argument("--locked-joints", type=locked, metavar="J1,J2", help=LOCKED_HELP)
    sweep.add_argument("--strict", action="store_true", help=STRICT_HELP)
    sweep.add_argument("--trajectory", type=given("a trajectory file"), metavar="FILE", help=TRAJECTORY_HELP)
    sweep.add_argument("--no-file-friction", action="store_true", help=FILE_FRICTION_HELP)
    sweep.set_defaults(run=commands.sweep)
    robots = subcommands.add_parser("robots", help="load and describe robots (all bundled ones by default)")
    robots.add_argument("robots", nargs="*", type=given("a robot"), metavar="ROBOT",
                        help="PaperTwoDof, a bundled name, .urdf, MJCF or robot file (default: PaperTwoDof and every bundled robot)")
    robots.add_argument("--json", type=given("a file path"), metavar="PATH", help="also write the descriptions as JSON (default: none)")
    robots.add_argument("--locked-joints", type=locked, metavar="J1,J2", help=LOCKED_HELP)
    robots.set_defaults(run=commands.robots)
    return parser


def _warning_line(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning on one line of stderr, as an error is."""
    print(f"adsmc: warning: {one_line(str(message))}", file=sys.stderr)


def main(argv=None) -> int:
    try:
        args = _parser().parse_args(argv)  # --controller imports a user's module: a Ctrl-C there is an interruption too
        with sigterm_as_exit(), warnings.catch_warnings():  # SIGTERM, like Ctrl-C, lets outputs be written and servers stop
            warnings.showwarning = _warning_line
            return args.run(args)
    except (AdsmcError, OSError, Warning) as error:  # a Warning: one that a filter (python -W error) made an error
        print(f"adsmc: error: {one_line(cut(str(error), MESSAGE_LENGTH, MESSAGE_LENGTH // 2))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("adsmc: interrupted", file=sys.stderr)
        return 130
