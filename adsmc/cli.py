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
import json
import os
import sys
import warnings
from pathlib import Path

from . import __version__, checks
from .checks import one_line
from .controllers import CONTROLLERS
from .errors import AdsmcError, InputError, MissingDependencyError, SimulationError, StudyError, UnknownRobotError
from .interrupts import sigterm_as_exit
from .io import check_file_name, check_outputs, json_ready, remove_outputs, write_atomic
from .paper import MODELS as PAPER_MODELS
from .paper import paper_model, paper_scenario
from .paper.scenario import DURATION
from .robots import bundled_robots, load_robot, source_files
from .robots.description import describe, description_text
from .sim.plants import plant_in_words
from .sim.scenario import PLANTS
from .studies.robot_scenario import robot_scenario, scenario_table

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit status 2, no usage dump
        self.exit(2, f"adsmc: error: {one_line(message)}\n")


def _paper_fixture_table(robot) -> tuple[str, list]:
    """The eq. (28) parameters the fixture realizes against Table 1: as printed, and as data."""
    from .paper import table1
    from .paper.fixture import deviation_table, deviations, eq28_parameters

    nominal, half_width = table1()
    a_hat = eq28_parameters(robot.model)
    return "  eq. (28) parameters of the fixture against Table 1:\n" + "\n".join(
        "  " + row for row in deviation_table(a_hat, nominal, half_width).splitlines()
    ), deviations(a_hat, nominal, half_width)


def _load(name: str, package_dirs=None):
    """The robot a command names: ``PaperTwoDof`` (eq. (28) in closed form), or what
    :func:`adsmc.load_robot` loads (a bundled name, a URDF, an MJCF, a robot file)."""
    if name == "PaperTwoDof":
        return paper_model(name)
    try:
        return load_robot(name, package_dirs=package_dirs)
    except UnknownRobotError as error:  # an unknown name: this one is known too
        raise UnknownRobotError(str(error).replace("expected a bundled name", "expected PaperTwoDof (eq. (28) in "
                                                   "closed form), a bundled name")) from None


def _robots(args) -> int:
    if args.robots:
        robots, missing = [_load(name) for name in args.robots], []
    else:  # every robot this installation can load (an MJCF needs the extra mujoco)
        robots, missing = [paper_model("PaperTwoDof")], []
        for name in bundled_robots():
            try:
                robots.append(load_robot(name))
            except MissingDependencyError as error:
                missing.append(f"{name}: not loaded: {error}")
    check_outputs({"--json": args.json}, [pair for robot in robots for pair in source_files(robot)])
    for line in missing:
        print(line)
    infos = []
    for robot in robots:
        info = describe(robot)
        infos.append(info)
        print(description_text(info, one_line))
        if robot.name == "paper_2dof":  # however it was named: bundled name, URDF or robot file
            table, info["eq28"] = _paper_fixture_table(robot)
            print(table)
        print()
    if args.json:
        write_atomic(args.json, json.dumps(json_ready({"robots": infos}), indent=2, allow_nan=False) + "\n")
        print(one_line(f"wrote {args.json}"))
    return 0


def _argument(parse, check, expected: str):
    """An argparse type: ``parse`` the text, then ``check`` it (a rule of
    :mod:`adsmc.checks`); a failure says what was ``expected`` and what was given."""

    def convert(text: str):
        try:
            return check(parse(text))
        except (ValueError, InputError):
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}") from None

    return convert


def _plain(parse):
    """``parse`` (float or int) of text written in ASCII without spaces or underscores
    (Python would also read ``1_0`` as 10 and ``١`` as 1)."""

    def read(text: str):
        if not text.isascii() or "_" in text or text != text.strip():
            raise ValueError(text)
        return parse(text)

    return read


def _seconds():
    return _argument(_plain(float), lambda x: checks.number("value", x, checks.POSITIVE, "s"),
                     checks.expected_number(checks.POSITIVE, "s"))


def _integer(minimum: int):
    return _argument(_plain(int), lambda x: checks.integer("value", x, minimum), f"an integer >= {minimum}")


def _gain(text: str) -> tuple:
    """An argparse type: ``CONTROLLER.NAME=VALUE`` (the controller checks name and value)."""
    target, equals, value = text.partition("=")
    controller, dot, name = target.partition(".")
    if not equals or not dot or not name or controller not in CONTROLLERS:
        raise argparse.ArgumentTypeError(f"expected CONTROLLER.NAME=VALUE with CONTROLLER one of {', '.join(CONTROLLERS)}, "
                                         f"got {text!r}")
    try:
        return controller, name, checks.number("value", _plain(float)(value), checks.FINITE)
    except (ValueError, InputError):
        raise argparse.ArgumentTypeError(f"expected CONTROLLER.NAME=VALUE with a finite number as VALUE, got {text!r}") from None


def _gains(given) -> dict:
    """The ``--gain`` options as {controller: {gain: value}} (a later one wins)."""
    gains = {}
    for controller, name, value in given or ():
        gains.setdefault(controller, {})[name] = value
    return gains


def _given(what: str):
    """An argparse type for text that must not be empty (``--json ""`` is a mistake, not
    a request for no output)."""

    def convert(value: str) -> str:
        if not value:
            raise argparse.ArgumentTypeError(f"expected {what}, got ''")
        return value

    return convert


def _figures_to_files() -> None:
    """The command line draws figures into files, on any machine: no window, no display."""
    import matplotlib

    matplotlib.use("Agg")


def _paper(args) -> int:
    from .studies.paper_study import run_paper_study

    if not args.no_figures:
        _figures_to_files()
    run_paper_study(args.out, json_path=args.json, figures=not args.no_figures, duration=args.duration, html=not args.no_html,
                    plant=args.plant, gains=_gains(args.gain))
    if args.json:
        print(one_line(f"wrote {args.json}"))
    return 0


def _run(args) -> int:
    robot = _load(args.robot, args.package_dir)
    if args.view and args.controller == "all":
        raise InputError("--view plays one run: choose it with --controller adsmc, smc or ctc (default with --view: adsmc)")
    controller = args.controller or ("adsmc" if args.view else "all")  # --view computes only the run it shows
    names = tuple(CONTROLLERS) if controller == "all" else (controller,)
    drawn = paper_model("paper_2dof") if robot.name == "PaperTwoDof" else robot  # eq. (28) on the fixture's geometry
    pages = _pages(args.html, names) if args.html else {}
    outputs = {"--json": args.json, **{f"the page of {name}": page for name, page in pages.items()}}
    inputs = source_files(robot) + (source_files(drawn) if drawn is not robot else [])
    if pages:
        from .viz.scene import mesh_files

        inputs += mesh_files(drawn)
    folder = Path(args.out) if args.out else None
    figures = {f"the figure of {name}": folder / f"{robot.name}_{name}.png" for name in names} if folder else {}
    comparison = {"the comparison figure": folder / f"{robot.name}_comparison.png"} if folder and len(names) > 1 else {}
    check_outputs({**outputs, **figures, **comparison}, inputs, folder)
    scenario = (paper_scenario(robot, args.duration or DURATION) if drawn is not robot else robot_scenario(robot, args.duration))
    given = _gains(args.gain)
    scenario = scenario.stepped_by(args.plant).with_gains(given)
    controllers = {name: scenario.controller(name) for name in names}  # bad gains fail before any run
    rows, failed = [], {}
    for name, built in controllers.items():
        try:
            rows.append((name, scenario.run(built)))
        except SimulationError as error:  # a run that fails does not hide the others'
            failed[name] = str(error)
    said = "; ".join(f"{name}'s run failed: {why}" for name, why in failed.items())
    if not rows:
        raise SimulationError(said)
    plant, engine = scenario.description, rows[0][1].info["plant"]
    print(f"{robot.name}: {rows[0][1].t[-1]:g} s on {plant_in_words(engine)}; the plant has what the controllers' model does not: "
          f"{plant}")
    print(scenario_table(rows))
    for name, values in getattr(robot, "gains", {}).items():  # the paper's gains are the default: say where others came from
        kept = {k: v for k, v in values.items() if k not in given.get(name, {})}  # --gain wins
        if name in names and kept:
            print(one_line(f"{name}'s gains from {robot.robot_file}: " + ", ".join(f"{k} = {v}" for k, v in kept.items())))
    if folder:
        from .plots import save_figure

        _figures_to_files()
        for name, result in rows:
            save_figure(result.plot(), figures[f"the figure of {name}"])
        if len(rows) > 1:
            from .plots import plot_comparison

            save_figure(plot_comparison(dict(rows), f"{robot.name}: {plant}"), comparison["the comparison figure"])
        print(one_line(f"Figures: {args.out}/"))
    if pages:
        from .viz import export_html

        for name, result in rows:
            print(one_line(f"wrote {export_html(drawn, result, pages[name])}"))
    if args.json:
        document = json_ready(
            {"robot": robot.name, "duration": rows[0][1].t[-1], "plant": plant, "engine": engine,
             "joints": list(robot.joint_names), "units": [{"position": p, "effort": f} for p, f in
                                                         zip(rows[0][1].units("position"), rows[0][1].units("effort"))],
             "runs": [{"controller": name, "gains": result.info["gains"], **result.metrics()} for name, result in rows],
             "failed": [{"controller": name, "error": why} for name, why in failed.items()]}
        )
        write_atomic(args.json, json.dumps(document, indent=2, allow_nan=False) + "\n")
        print(one_line(f"wrote {args.json}"))
    if args.view:
        from .viz import show

        name, result = rows[0]
        print(f"playing the {name} run live")
        show(drawn, result, loop=True, open_browser=args.open)
    if failed:  # no file of an earlier run stays where this one wrote none, as if it were this run's
        stale = [figures.get(f"the figure of {name}") for name in failed] + [pages.get(name) for name in failed]
        kept = remove_outputs([*stale, *(comparison.values() if len(rows) < 2 else ())])
        raise SimulationError(f"{said} (the results of {', '.join(name for name, _ in rows)} are above)"
                              + "".join(f"; {why}" for why in kept))
    return 0


def _pages(given: str, names) -> dict:
    """The offline HTML page of each controller's run: ``given`` itself for one
    controller, else ``<stem>_<controller><suffix>`` beside it."""
    path = check_file_name(given)  # a file name, to derive the others from
    if len(names) == 1:
        return {names[0]: path}
    return {name: path.with_name(f"{path.stem}_{name}{path.suffix}") for name in names}


def _sweep(args) -> int:
    from .studies.sweeps import Study, dask_executor, summary_table, sweep, sweep_outputs

    _figures_to_files()
    if args.study:
        if args.duration is not None or args.controllers is not None or args.plant is not None or args.gain:
            raise StudyError("--study sets the duration, the controllers, the plant and the gains; drop --duration, "
                             "--controllers, --plant and --gain")
        study = Study.from_file(args.study)
        if not _same_robot(study.robot, args.robot):
            raise StudyError(f"the study file is for robot {study.robot!r}, the command names {args.robot!r}")
    else:
        options = {"controllers": tuple((args.controllers or "adsmc,smc").split(","))}
        if args.duration is not None:
            options["duration"] = args.duration
        elif args.robot not in PAPER_MODELS:  # a robot file's default run length, as adsmc run has it
            options["duration"] = _load(args.robot).scenario.get("duration", options.get("duration", 10.0))
        if args.plant is not None:
            options["plant"] = args.plant
        study = Study.default(args.robot, **options)
        if args.gain:  # fixed gains: constants of the study
            study = study.with_parameters({f"{c}.{name}": value for c, values in _gains(args.gain).items()
                                           for name, value in values.items()})
    outputs = sweep_outputs(args.out)
    check_outputs(outputs, [("--study", args.study)] if args.study else [])
    if args.dask:
        with dask_executor(args.dask, args.workers) as executor:
            result = sweep(study, args.samples, args.seed, out=args.out, executor=executor)
    else:
        result = sweep(study, args.samples, args.seed, out=args.out, workers=args.workers)
    print(one_line(f"{study.robot}: {args.samples} samples of {', '.join(f'{k} = {v}' for k, v in study.parameters.items())}, "
                    f"seed {args.seed}, plant stepped by {study.plant}"))
    print(summary_table(result))
    written = [str(path) for label, path in outputs.items() if label != "its lock"]
    print(one_line(f"wrote {', '.join(written[:-1])} and {written[-1]}"))
    return 0


def _same_robot(a: str, b: str) -> bool:
    """Whether two robot names or paths name the same robot (paths compared resolved)."""
    return a == b or os.path.exists(a) and os.path.exists(b) and os.path.samefile(a, b)


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="adsmc", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"adsmc {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    paper = commands.add_parser("paper", help="reproduce the paper's study (Table 2) on both paper models")
    paper.add_argument("--out", default="adsmc-paper", type=_given("a folder"), metavar="DIR", help="folder for the figures (default ./adsmc-paper)")
    paper.add_argument("--json", type=_given("a file path"), metavar="PATH", help="also write every printed number as JSON (default: none)")
    paper.add_argument("--duration", type=_seconds(), default=10.0, metavar="S", help="run length [s] (default 10)")
    paper.add_argument("--no-figures", action="store_true", help="skip the figures")
    paper.add_argument("--no-html", action="store_true", help="skip the offline HTML playback of each run")
    paper.add_argument("--plant", choices=tuple(PLANTS), default="pinocchio",
                       help="what steps the plant: pinocchio (RK4), or MuJoCo's RK4, Euler or implicitfast (the URDF "
                            "fixture only) (default pinocchio)")
    paper.add_argument("--gain", type=_gain, action="append", metavar="CONTROLLER.NAME=VALUE",
                       help="set a gain, e.g. adsmc.delta=20 (repeatable; default: the paper's gains)")
    paper.set_defaults(run=_paper)
    run = commands.add_parser("run", help="run a robot's default scenario with each controller")
    run.add_argument("robot", type=_given("a robot"), metavar="ROBOT",
                     help="PaperTwoDof (the paper's scenario), a bundled name, .urdf, MJCF or robot file")
    run.add_argument("--controller", choices=(*CONTROLLERS, "all"),
                     help="the controller to run (default all; with --view, adsmc: it computes only the run it shows)")
    run.add_argument("--plant", choices=tuple(PLANTS), default="pinocchio",
                     help="what steps the plant: pinocchio (RK4), or MuJoCo's RK4, Euler or implicitfast (default pinocchio)")
    run.add_argument("--duration", type=_seconds(), metavar="S", help="run length [s] (default: the robot file's; PaperTwoDof 10)")
    run.add_argument("--json", type=_given("a file path"), metavar="PATH", help="also write every printed number as JSON (default: none)")
    run.add_argument("--out", type=_given("a folder"), metavar="DIR", help="write one figure per controller and their comparison into DIR (default: none)")
    run.add_argument("--html", type=_given("a file path"), metavar="PATH", help="write an offline HTML playback (one per controller: PATH with its name added; default: none)")
    run.add_argument("--view", action="store_true", help="then play the run live in the browser, the only one computed (Ctrl-C stops; default: no)")
    run.add_argument("--open", action="store_true", help="with --view, open the browser")
    run.add_argument("--package-dir", type=_given("a folder"), action="append", metavar="DIR",
                     help="a folder that resolves the meshes' package:// URIs (repeatable; default: found above the URDF)")
    run.add_argument("--gain", type=_gain, action="append", metavar="CONTROLLER.NAME=VALUE",
                     help="set a gain, e.g. adsmc.delta=20 (repeatable; default: the robot file's [gains], else the paper's)")
    run.set_defaults(run=_run)
    sweep = commands.add_parser("sweep", help="a Monte Carlo study over a robot's uncertainty, on processes or Dask")
    sweep.add_argument("robot", type=_given("a robot"), metavar="ROBOT", help="PaperTwoDof, a bundled name, .urdf, MJCF or robot file")
    sweep.add_argument("--samples", type=_integer(1), required=True, metavar="N", help="how many samples to draw (required)")
    sweep.add_argument("--seed", type=_integer(0), default=0, metavar="S", help="the same seed gives the same table (default 0)")
    sweep.add_argument("--out", required=True, type=_given("a file path"), metavar="PATH", help="the CSV table (required); rerunning with it resumes")
    sweep.add_argument("--dask", type=_given("local or a scheduler address"), metavar="local|ADDRESS", help="run on a Dask LocalCluster or an existing scheduler (default: worker processes here)")
    sweep.add_argument("--workers", type=_integer(1), metavar="K", help="worker processes (default: every core)")
    sweep.add_argument("--controllers", type=_given("a list of controllers"), metavar="LIST", help="comma-separated among adsmc, smc, ctc (default adsmc,smc)")
    sweep.add_argument("--study", type=_given("a study file"), metavar="FILE", help="a study file (TOML) instead of the robot's default study")
    sweep.add_argument("--duration", type=_seconds(), metavar="S", help="run length [s] (default: the robot file's, else 10)")
    sweep.add_argument("--plant", choices=tuple(PLANTS),
                       help="what steps the plant: pinocchio (RK4), or MuJoCo's RK4, Euler or implicitfast (default pinocchio)")
    sweep.add_argument("--gain", type=_gain, action="append", metavar="CONTROLLER.NAME=VALUE",
                       help="set a gain, e.g. adsmc.delta=20 (repeatable; default: the robot file's [gains], else the paper's)")
    sweep.set_defaults(run=_sweep)
    robots = commands.add_parser("robots", help="load and describe robots (all bundled ones by default)")
    robots.add_argument("robots", nargs="*", type=_given("a robot"), metavar="ROBOT",
                        help="PaperTwoDof, a bundled name, .urdf, MJCF or robot file (default: PaperTwoDof and every bundled robot)")
    robots.add_argument("--json", type=_given("a file path"), metavar="PATH", help="also write the descriptions as JSON (default: none)")
    robots.set_defaults(run=_robots)
    return parser


def _warning_line(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning on one line of stderr, as an error is."""
    print(f"adsmc: warning: {one_line(str(message))}", file=sys.stderr)


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        with sigterm_as_exit(), warnings.catch_warnings():  # SIGTERM, like Ctrl-C, lets outputs be written and servers stop
            warnings.showwarning = _warning_line
            return args.run(args)
    except (AdsmcError, OSError, Warning) as error:  # a Warning: one that a filter (python -W error) made an error
        print(f"adsmc: error: {one_line(str(error))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("adsmc: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
