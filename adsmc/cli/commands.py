"""The commands of ``adsmc``: ``paper``, ``run``, ``sweep`` and ``robots``, each a function
of its parsed arguments that prints what it did and returns the exit status (0), or
raises an :class:`adsmc.errors.AdsmcError` that :func:`adsmc.cli.main` prints in one line."""

from __future__ import annotations

import dataclasses
import json
import os
import sys
from pathlib import Path

from ..checks import cut, one_line, shown
from ..controllers import CONTROLLERS, is_short_name
from ..errors import AdsmcError, GainError, InputError, MissingDependencyError, SimulationError, StudyError, UnknownRobotError
from ..io import check_file_name, check_outputs, json_ready, remove_outputs, write_atomic
from ..paper import MODELS as PAPER_MODELS
from ..paper import paper_model, paper_scenario
from ..paper.scenario import DURATION
from ..robots import bundled_robots, load_robot, source_files
from ..robots.description import describe, description_text
from ..sim.plants import plant_in_words
from ..sim.verdicts import flags_text
from ..studies.robot_scenario import plant_text, robot_scenario, scenario_table
from .arguments import gains

__all__ = ["named_gains", "paper", "robots", "run", "sweep", "with_gain_options"]


def _paper_fixture_table(robot) -> tuple[str, list]:
    """The eq. (28) parameters the fixture realizes against Table 1: as printed, and as data."""
    from ..paper import table1
    from ..paper.fixture import deviation_table, deviations, eq28_parameters

    nominal, half_width = table1()
    a_hat = eq28_parameters(robot.model)
    return "  eq. (28) parameters of the fixture against Table 1:\n" + "\n".join(
        "  " + row for row in deviation_table(a_hat, nominal, half_width).splitlines()
    ), deviations(a_hat, nominal, half_width)


def _load(name: str, package_dirs=None, locked=None):
    """The robot a command names: ``PaperTwoDof`` (eq. (28) in closed form), or what
    :func:`adsmc.load_robot` loads (a bundled name, a URDF, an MJCF, a robot file), with
    the joints of ``locked`` locked."""
    if name == "PaperTwoDof":
        if locked:
            raise InputError("--locked-joints: PaperTwoDof is eq. (28) in closed form, it has no joint to lock")
        return paper_model(name)
    try:
        return load_robot(name, package_dirs=package_dirs, locked_joints=locked)
    except UnknownRobotError as error:  # an unknown name: this one is known too
        raise UnknownRobotError(str(error).replace("expected a bundled name", "expected PaperTwoDof (eq. (28) in "
                                                   "closed form), a bundled name")) from None


def robots(args) -> int:
    """``adsmc robots [ROBOT ...]``: load and describe robots (all bundled ones by default)."""
    if args.robots:
        loaded, missing = [_load(name, locked=args.locked_joints) for name in args.robots], []
    elif args.locked_joints:
        raise InputError("--locked-joints locks joints of the robots named: name them (adsmc robots ROBOT ...)")
    else:  # every robot this installation can load (an MJCF needs the extra mujoco)
        loaded, missing = [paper_model("PaperTwoDof")], []
        for name in bundled_robots():
            try:
                loaded.append(load_robot(name))
            except MissingDependencyError as error:
                missing.append(f"{name}: not loaded: {error}")
    check_outputs({"--json": args.json}, [pair for robot in loaded for pair in source_files(robot)])
    for line in missing:
        print(line)
    infos = []
    for robot in loaded:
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


def _figures_to_files() -> None:
    """The command line draws figures into files, on any machine: no window, no display."""
    import matplotlib

    matplotlib.use("Agg")


def paper(args) -> int:
    """``adsmc paper``: the paper's study (Table 2) on both paper models."""
    from ..studies.paper_study import run_paper_study

    with_gain_options(paper_scenario(paper_model("PaperTwoDof"), args.duration), args.gain, tuple(CONTROLLERS), None)
    if not args.no_figures:
        _figures_to_files()
    run_paper_study(args.out, json_path=args.json, figures=not args.no_figures, duration=args.duration, html=not args.no_html,
                    plant=args.plant, gains=gains(args.gain))
    if args.json:
        print(one_line(f"wrote {args.json}"))
    return 0


def run(args) -> int:
    """``adsmc run ROBOT``: a robot file's default scenario with each controller."""
    robot = _load(args.robot, args.package_dir, args.locked_joints)
    specs = args.controller or (("adsmc",) if args.view else tuple(CONTROLLERS))  # --view computes only the run it shows
    if args.view and len(specs) > 1:
        raise InputError("--view plays one run: choose it with --controller NAME (default with --view: adsmc)")
    names = _shown_names(specs)
    drawn = paper_model("paper_2dof") if robot.name == "PaperTwoDof" else robot  # eq. (28) on the fixture's geometry
    if args.trajectory and drawn is not robot:
        raise InputError("--trajectory: PaperTwoDof runs the paper's study, whose reference is q_d = (sin t, sin t); its "
                         "URDF fixture paper_2dof follows a trajectory (adsmc run paper_2dof --trajectory FILE)")
    pages = _pages(args.html, names) if args.html else {}
    outputs = {"--json": args.json, **{f"the page of {name}": page for name, page in pages.items()}}
    inputs = source_files(robot) + (source_files(drawn) if drawn is not robot else [])
    trajectory = args.trajectory or getattr(robot, "scenario", {}).get("trajectory")  # the run's, or its robot file's
    inputs += [("--trajectory" if args.trajectory else "the robot file's trajectory", trajectory)] if trajectory else []
    inputs += [("--controller's file", spec.rpartition(":")[0]) for spec in specs if spec.rpartition(":")[0].endswith(".py")]
    if pages:
        from ..viz.scene import mesh_files

        inputs += mesh_files(drawn)
    folder = Path(args.out) if args.out else None
    figures = {f"the figure of {name}": folder / f"{robot.name}_{name}.png" for name in names} if folder else {}
    comparison = {"the comparison figure": folder / f"{robot.name}_comparison.png"} if folder and len(names) > 1 else {}
    check_outputs({**outputs, **figures, **comparison}, inputs, folder)
    if drawn is not robot:
        scenario = paper_scenario(robot, args.duration or DURATION)
    else:
        scenario = robot_scenario(robot, args.duration, trajectory=args.trajectory)
    scenario = scenario.stepped_by(args.plant).replace(strict=args.strict, file_friction=not args.no_file_friction)
    scenario = with_gain_options(scenario, args.gain, specs)
    controllers = {name: scenario.controller(spec) for name, spec in zip(names, specs)}  # bad gains fail before any run
    rows, failed = [], {}
    for name, built in controllers.items():
        try:
            rows.append((name, scenario.run(built)))
        except AdsmcError as error:  # a run that fails (a diverging loop, a user's law that raised) hides no other
            failed[name] = str(error)
    said = "; ".join(f"{name}'s run failed: {why}" for name, why in failed.items())
    if not rows:
        raise SimulationError(said)
    flags = {name: result.flags for name, result in rows}
    plant, engine = plant_text(scenario), rows[0][1].info["plant"]
    print(f"{robot.name}: {rows[0][1].t[-1]:g} s on {plant_in_words(engine)}; the plant has what the controllers' model does not: "
          f"{plant}")
    print(scenario_table(rows))
    for name, found in flags.items():  # a run beyond its limits is no success, whatever its error
        if found:
            print(one_line(cut(f"adsmc: warning: {name}'s run is flagged: {flags_text(found)}", 1200)
                           + " (--strict makes it a failure)"), file=sys.stderr)
    given = gains(args.gain)
    for name, values in getattr(robot, "gains", {}).items():  # the paper's gains are the default: say where others came from
        kept = {k: v for k, v in values.items() if k not in given.get(name, {})}  # --gain wins
        if name in specs and kept:
            print(one_line(f"{name}'s gains from {robot.robot_file}: " + ", ".join(f"{k} = {v}" for k, v in kept.items())))
    if folder:
        from ..plots import save_figure

        _figures_to_files()
        for name, result in rows:
            save_figure(result.plot(), figures[f"the figure of {name}"])
        if len(rows) > 1:
            from ..plots import plot_comparison

            save_figure(plot_comparison(dict(rows), f"{robot.name}: {plant}"), comparison["the comparison figure"])
        print(one_line(f"Figures: {args.out}/"))
    if pages:
        from ..viz import export_html

        for name, result in rows:
            print(one_line(f"wrote {export_html(drawn, result, pages[name])}"))
    if args.json:
        spec_of = dict(zip(names, specs))
        document = json_ready(
            {"robot": robot.name, "duration": rows[0][1].t[-1], "plant": plant, "engine": engine,
             "file_terms": scenario.file_terms, "trajectory": trajectory and os.path.realpath(trajectory),
             "joints": list(robot.joint_names), "units": [{"position": p, "effort": f} for p, f in
                                                         zip(rows[0][1].units("position"), rows[0][1].units("effort"))],
             "runs": [{"controller": name, "spec": spec_of[name], "gains": result.info["gains"], **result.metrics(),
                       "flags": [flag.as_data() for flag in flags[name]]} for name, result in rows],
             "failed": [{"controller": name, "error": why} for name, why in failed.items()]}
        )
        write_atomic(args.json, json.dumps(document, indent=2, allow_nan=False) + "\n")
        print(one_line(f"wrote {args.json}"))
    if args.view:
        from ..viz import show

        name, result = rows[0]
        print(f"playing the {name} run live")
        show(drawn, result, loop=True, open_browser=args.open)
    if failed:  # no file of an earlier run stays where this one wrote none, as if it were this run's
        stale = [figures.get(f"the figure of {name}") for name in failed] + [pages.get(name) for name in failed]
        kept = remove_outputs([*stale, *(comparison.values() if len(rows) < 2 else ())])
        raise SimulationError(f"{said} (the results of {', '.join(name for name, _ in rows)} are above)"
                              + "".join(f"; {why}" for why in kept))
    return 0


def _shown_names(specs) -> tuple:
    """How tables, figures and file names call each controller of ``specs``: a short name
    as it is, ``module:Class`` or ``file.py:Class`` by its class's name.

    Raises
    ------
    InputError
        Two controllers would be called alike.
    """
    names = tuple(spec if is_short_name(spec) else spec.rpartition(":")[2] for spec in specs)
    for name in names:
        if names.count(name) > 1:
            alike = [spec for spec, other in zip(specs, names) if other == name]
            raise InputError(f"--controller: {' and '.join(shown(spec) for spec in alike)} would both be called "
                             f"{shown(name)} in the tables and file names; run them apart")
    return names


def with_gain_options(scenario, options, specs, chooser: str | None = "--controller"):
    """``scenario`` with the ``--gain`` ``options`` (:func:`adsmc.cli.arguments.gain`) set,
    each tried alone first so that a value a controller refuses is named by the option
    that gave it; ``specs``: the controllers the command runs (a gain for another is
    refused), which the option ``chooser`` chooses.

    Raises
    ------
    InputError
        A gain for a controller the command does not run; GainError: one it has not, or
        a value it refuses (the option appended as given).
    """
    named = named_gains(options, specs, chooser)
    for controller, name, value, text in named:
        try:
            scenario.with_gains({controller: {name: value}}).controller(controller)
        except GainError as error:
            raise GainError(f"{error} (--gain {text})") from None
    return scenario.with_gains(gains(named))


def named_gains(options, specs, chooser: str | None = "--controller") -> list:
    """The ``--gain`` ``options``, each for the controller of ``specs`` it names (a
    ``file.py:Class`` by any path to the file).

    Raises
    ------
    InputError
        An option for a controller the command does not run.
    """
    same = {_canonical(spec): spec for spec in specs}
    named = []
    for controller, name, value, text in options or ():
        controller = same.get(_canonical(controller), controller)
        if controller not in specs:
            raise InputError(f"--gain {text}: the command runs no controller {shown(controller)} (it runs "
                             f"{', '.join(specs)}" + (f"; {chooser} chooses them)" if chooser else ")"))
        named.append((controller, name, value, text))
    return named


def _canonical(spec: str) -> str:
    """``spec`` with the path of a ``file.py:Class`` resolved (``./pd.py`` and its absolute
    path name one controller)."""
    where, colon, name = spec.rpartition(":")
    return f"{os.path.realpath(os.path.expanduser(where))}:{name}" if colon and where.endswith(".py") else spec


def _pages(given: str, names) -> dict:
    """The offline HTML page of each controller's run: ``given`` itself for one
    controller, else ``<stem>_<controller><suffix>`` beside it."""
    path = check_file_name(given)  # a file name, to derive the others from
    if len(names) == 1:
        return {names[0]: path}
    return {name: path.with_name(f"{path.stem}_{name}{path.suffix}") for name in names}


def sweep(args) -> int:
    """``adsmc sweep ROBOT``: a Monte Carlo study, on processes or Dask."""
    from ..studies.sweeps import Study, dask_executor, summary_table, sweep, sweep_outputs
    from ..studies.sweeps.sampling import base_scenario

    _figures_to_files()
    if args.study:
        given = {"--duration": args.duration, "--controllers": args.controllers, "--plant": args.plant,
                 "--gain": args.gain, "--locked-joints": args.locked_joints, "--trajectory": args.trajectory}
        if any(value is not None for value in given.values()):
            raise StudyError("--study sets the duration, the controllers, the plant, the gains, the locked joints and the "
                             "trajectory; drop " + ", ".join(name for name, value in given.items() if value is not None))
        study = Study.from_file(args.study)
        if not _same_robot(study.robot, args.robot):
            raise StudyError(f"the study file is for robot {shown(study.robot)}, the command names {shown(args.robot)}")
        study = dataclasses.replace(study, strict=study.strict or args.strict,
                                    file_friction=study.file_friction and not args.no_file_friction)
    else:
        options = {"controllers": args.controllers or ("adsmc", "smc"), "locked_joints": args.locked_joints or [],
                   "strict": args.strict, "file_friction": not args.no_file_friction, "trajectory": args.trajectory,
                   "duration": args.duration}  # None: the robot file's, or the trajectory's
        if args.plant is not None:
            options["plant"] = args.plant
        if args.robot not in PAPER_MODELS:  # the robot, or a message that names the paper's models too
            _load(args.robot, locked=args.locked_joints)
        study = Study.default(args.robot, **options)
        if args.gain:  # each --gain tried on the base scenario, to name the one a controller refuses
            with_gain_options(base_scenario(study), args.gain, study.controllers, "--controllers")
            study = dataclasses.replace(study, gains=gains(named_gains(args.gain, study.controllers, "--controllers")))
    outputs = sweep_outputs(args.out)
    check_outputs(outputs, [("--study", args.study)] if args.study else [])
    if args.dask:
        with dask_executor(args.dask, args.workers) as executor:
            result = sweep(study, args.samples, args.seed, out=args.out, executor=executor)
    else:
        result = sweep(study, args.samples, args.seed, out=args.out, workers=args.workers)
    sampled = ", ".join(f"{k} = {v}" for k, v in study.parameters.items()) or "nothing (no parameters: every sample alike)"
    print(one_line(f"{study.robot}: {args.samples} samples of {sampled}, "
                    f"seed {args.seed}, plant stepped by {study.plant}"))
    print(summary_table(result))
    written = [str(path) for label, path in outputs.items() if label != "its lock"]
    print(one_line(f"wrote {', '.join(written[:-1])} and {written[-1]}"))
    return 0


def _same_robot(a: str, b: str) -> bool:
    """Whether two robot names or paths name the same robot (paths compared resolved)."""
    return a == b or os.path.exists(a) and os.path.exists(b) and os.path.samefile(a, b)
