"""Property-based fuzzing of every input format and of the command line: generated URDFs,
robot files, study files and command lines either work or end in an adsmc error of one
line, and harm no file. (Corrupted sweep tables: tests/test_resume.py.)

Each property runs a bounded number of examples so that the suite stays quick; the
inputs mix valid structure with every spelling and type that once broke a promise.
"""

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import adsmc
from adsmc.robots import read_robot_file

from conftest import run_cli

FUZZ = settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

#: number spellings: plain, and each kind that Python and urdfdom read differently
SPELLINGS = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False, min_value=-10, max_value=10).map(repr),
    st.sampled_from(["0", "1", "0.1", "-1", "1e-9", "1e400", "nan", "inf", "-inf", "2_5", " 1", "1 ", "\t1", "٣", "0x10",
                     "", "abc", "1,5", "1.2.3", "-0.0", "1e-320"]),
)
VECTORS = st.lists(SPELLINGS, min_size=2, max_size=4).map(" ".join)
JOINT_TYPES = st.sampled_from(["revolute", "revolute", "continuous", "prismatic", "fixed", "floating", "planar", "spherical"])


def one_line_adsmc_error(error: BaseException) -> bool:
    return isinstance(error, adsmc.AdsmcError) and "\n" not in str(error) and str(error) != ""


def mutated(draw, values: list, bad) -> list:
    """``values`` with 0 to 2 of them replaced by what ``bad`` draws: about a third of the
    inputs are valid, the rest have a fault or two somewhere."""
    values = list(values)
    for _ in range(draw(st.sampled_from([0, 1, 1, 2]))):
        values[draw(st.integers(0, len(values) - 1))] = draw(bad)
    return values


@st.composite
def urdfs(draw) -> str:
    """A chain or tree of 1-4 bodies with valid random numbers, then a fault or two: a
    number spelled badly, a joint of a type adsmc refuses, a mimic joint, a missing parent."""
    count = draw(st.integers(1, 4))
    positive = st.floats(0.05, 5.0).map(repr)
    template, values = ['<robot name="fuzz"><link name="base"/>'], []

    def slot(value):
        values.append(value)
        return "{" + str(len(values) - 1) + "}"

    for i in range(count):
        ixx, iyy = draw(st.floats(0.01, 1.0)), draw(st.floats(0.01, 1.0))
        izz = draw(st.floats(abs(ixx - iyy) + 0.01, ixx + iyy))  # the triangle inequality holds
        template.append(f'<link name="l{i}"><inertial><origin xyz="{slot("0 0 0.1")}"/><mass value="{slot(draw(positive))}"/>'
                        f'<inertia ixx="{slot(repr(ixx))}" ixy="{slot("0")}" ixz="0" iyy="{slot(repr(iyy))}" iyz="0" '
                        f'izz="{slot(repr(izz))}"/></inertial></link>')
        parent = "base" if i == 0 else f"l{draw(st.integers(0, i - 1))}"
        kind = draw(st.sampled_from(["revolute", "continuous", "prismatic"]))
        template.append(f'<joint name="j{i}" type="{slot(kind)}"><parent link="{slot(parent)}"/><child link="l{i}"/>'
                        f'<origin xyz="{slot("0 0 0.3")}"/><axis xyz="{slot(draw(st.sampled_from(["0 0 1", "1 0 0", "0 1 0"])))}"/>'
                        f'<limit lower="{slot("-1")}" upper="{slot("1")}" effort="{slot(draw(positive))}" '
                        f'velocity="{slot(draw(positive))}"/>{slot("")}</joint>')
    template.append("</robot>")
    bad = st.one_of(SPELLINGS, VECTORS, JOINT_TYPES, st.just("nowhere"), st.just('<mimic joint="j0"/>'))
    return _fill("".join(template), mutated(draw, values, bad))


def _fill(template: str, values: list) -> str:
    for index, value in enumerate(values):  # "{1}" is no part of "{10}"
        template = template.replace("{" + str(index) + "}", value)
    return template


@FUZZ
@given(text=urdfs())
def test_a_generated_urdf_loads_with_valid_dynamics_or_is_refused_in_one_line(tmp_path, capfd, text):
    path = tmp_path / "fuzz.urdf"
    path.write_text(text)
    try:
        robot = adsmc.load_robot(path)
    except Exception as error:
        event(type(error).__name__)  # hypothesis's statistics show what each property met
        assert one_line_adsmc_error(error), (type(error), str(error))
    else:  # whatever loaded is physical: a symmetric positive definite M and finite gravity
        event("loaded")
        q = robot.neutral()
        M = robot.mass_matrix(q)
        assert np.allclose(M, M.T) and np.linalg.eigvalsh(M).min() > 0
        assert np.isfinite(robot.gravity(q)).all()
    assert capfd.readouterr().err == ""  # urdfdom's own text went into the error, not the terminal
    assert path.read_text() == text


TOML_VALUES = st.recursive(
    st.one_of(st.text(max_size=6), st.integers(-10**20, 10**20), st.floats(), st.booleans()),
    lambda inner: st.lists(inner, max_size=3),
    max_leaves=4,
)


def toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string is a TOML basic string
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return str(value)


def toml(document: dict) -> str:
    """A TOML text of top-level keys and one level of tables."""
    lines = [f"{json.dumps(k)} = {toml_value(v)}" for k, v in document.items() if not isinstance(v, dict)]
    for name, table in document.items():
        if isinstance(table, dict):
            lines.append(f"[{json.dumps(name)}]")
            lines += [f"{json.dumps(k)} = {toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def maybe(strategy, value):
    """Mostly ``value``, sometimes anything ``strategy`` gives."""
    return st.one_of(st.just(value), st.just(value), strategy)


@st.composite
def robot_files(draw) -> dict:
    """A valid robot file of the 2-DOF arm, then a fault or two: a value of any TOML
    type, a model of another kind or place, an unknown key."""
    keys = [("name", "r"), ("description", "a robot"), ("model.urdf", "arm.urdf"), ("defaults.home", [0.1, 0.2]),
            ("scenario.duration", 1.0), ("scenario.amplitude", 0.1), ("scenario.frequency", [0.5, 0.25]),
            ("scenario.payload_mass", 0.2), ("scenario.payload_frame", "tool"), ("scenario.viscous", 0.1),
            ("scenario.coulomb", [0.1, 0.05]), ("scenario.torque_limit", "urdf")]
    keys = keys[:3] + draw(st.lists(st.sampled_from(keys[3:]), unique_by=lambda pair: pair[0], max_size=4))
    bad_key = st.sampled_from(["model.example_robot_data", "model.mjcf", "scenario.unknown", "extra", "model.package_dirs"])
    bad = st.one_of(TOML_VALUES, st.sampled_from(["missing.urdf", ".", "r.toml", "ur_description/urdf/ur5_robot.urdf"]))
    names = mutated(draw, [name for name, _ in keys], bad_key)
    values = mutated(draw, [value for _, value in keys], bad)
    document = {}
    for name, value in zip(names, values):
        table, _, key = name.rpartition(".")
        (document.setdefault(table, {}) if table else document)[key] = value
    return document


@FUZZ
@given(document=robot_files())
def test_a_generated_robot_file_loads_or_is_refused_in_one_line(tmp_path, fixture_robot, document):
    arm = tmp_path / "arm.urdf"
    arm.write_bytes(Path(fixture_robot.urdf_path).read_bytes())
    path = tmp_path / "r.toml"
    path.write_text(toml(document))
    before = arm.read_bytes()
    try:
        robot = adsmc.load_robot(path)
        read_robot_file(path)
    except Exception as error:
        event(type(error).__name__)
        assert one_line_adsmc_error(error), (type(error), str(error))
    else:
        event("loaded")
        assert robot.nv >= 1 and np.isfinite(robot.mass_matrix(robot.home)).all()
    assert arm.read_bytes() == before


@st.composite
def study_files(draw) -> dict:
    """A valid study file, then a fault or two: a value of any TOML type, a parameter
    that does not apply or does not exist, an unknown key."""
    robot = draw(st.sampled_from(["PaperTwoDof", "paper_2dof", "arm.urdf"]))
    keys = [("robot", robot), ("controllers", ["adsmc", "smc"]), ("duration", 1.0), ("dt", 0.001)]
    parameters = [("parameters.table1", 1.0)] if robot == "PaperTwoDof" else [("parameters.mass", 0.1),
                                                                               ("parameters.inertia", 0.1)]
    parameters += [("parameters.adsmc.delta", [10.0, 20.0]), ("parameters.smc.c", [5.0, 15.0]),
                   ("parameters.velocity_noise", [0.0, 0.01])]
    keys += draw(st.lists(st.sampled_from(parameters), unique_by=lambda pair: pair[0], max_size=3))
    bad_key = st.sampled_from(["parameters.d1_scale", "parameters.x", "parameters.pid.kp", "parameters.adsmc.nope",
                               "parameters.ctc.kp", "seed", "robot"])
    bad = st.one_of(TOML_VALUES, st.sampled_from(["nope", "ur5", [0.9, 1.1], [1.1, 0.9], 0.5, ["adsmc", "adsmc"]]))
    names = mutated(draw, [name for name, _ in keys], bad_key)
    values = mutated(draw, [value for _, value in keys], bad)
    document = {}
    for name, value in zip(names, values):
        table, _, key = name.partition(".") if name.startswith("parameters.") else ("", "", name)
        (document.setdefault(table, {}) if table else document)[key] = value
    return document


@FUZZ
@given(document=study_files())
def test_a_generated_study_file_is_read_or_refused_in_one_line(tmp_path, fixture_robot, document):
    (tmp_path / "arm.urdf").write_bytes(Path(fixture_robot.urdf_path).read_bytes())
    path = tmp_path / "study.toml"
    path.write_text(toml(document))
    try:
        study = adsmc.Study.from_file(path)
    except Exception as error:
        event(type(error).__name__)
        assert isinstance(error, adsmc.StudyError) and one_line_adsmc_error(error), (type(error), str(error))
    else:
        event("read")
        assert study.duration >= study.dt > 0 and set(study.controllers) <= {"adsmc", "smc", "ctc"}


@pytest.fixture
def odd_paths(tmp_path):
    """Output paths of every kind that once broke a promise, in a folder of their own."""
    folder = tmp_path / "odd"
    folder.mkdir()
    os.mkfifo(folder / "fifo")
    (folder / "loop").symlink_to("loop")
    (folder / "dir").mkdir()
    return [str(folder / "out.json"), str(folder / "table.csv"), str(folder / "table.csv"), str(folder / "fifo"), str(folder / "loop"), str(folder / "dir"), "/nonexistent/x.json",
            "~no-such-user-here/x", str(folder / ("x" * 300)), str(folder / "\x1b[31m.json"), str(folder / "out.png"), ""]


def command_lines(paths):
    durations = st.sampled_from(["0.05", "0.05", "0.01", "0.05", "0", "-1", "abc", "nan", "inf", "1e300", "0.0015", ""])
    robots = st.sampled_from(["paper_2dof", "PaperTwoDof", "robot.toml", "arm.urdf", "ur5", "nope", "", "\x1b[2J"])
    path = st.sampled_from(paths)
    run = st.tuples(st.just("run"), robots, st.just("--duration"), durations,
                    st.lists(st.sampled_from([("--json",), ("--out",), ("--html",), ("--controller", "smc"),
                                              ("--controller", "pid")]), max_size=2)).map(
        lambda t: [t[0], t[1], t[2], t[3]] + [x for option in t[4] for x in option])
    sweep = st.tuples(st.just("sweep"), robots, st.sampled_from(["1", "2", "1", "0", "x", "", "1000000000000000"]),
                      st.sampled_from(["1", "1", "0", "300", "x"]), durations, path).map(
        lambda t: [t[0], t[1], "--samples", t[2], "--workers", t[3], "--duration", t[4], "--out", t[5]])
    robots_command = st.tuples(st.just("robots"), st.lists(robots, max_size=2), path).map(
        lambda t: [t[0], *t[1], "--json", t[2]])
    paper = st.tuples(durations, path).map(lambda t: ["paper", "--no-figures", "--no-html", "--duration", t[0], "--json", t[1]])
    garbage = st.lists(st.text(max_size=8), max_size=4)
    return st.one_of(run, sweep, robots_command, paper, garbage)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_a_generated_command_line_works_or_fails_in_one_line_and_harms_no_file(tmp_path, fixture_robot, odd_paths, data):
    (tmp_path / "arm.urdf").write_bytes(Path(fixture_robot.urdf_path).read_bytes())
    (tmp_path / "robot.toml").write_text('name = "r"\ndescription = "a robot"\n[model]\nurdf = "arm.urdf"\n')
    args = data.draw(command_lines(odd_paths))
    if args[:1] == ["run"]:  # an option that takes a value gets one of the odd paths
        args = [x for a in args for x in ([a, data.draw(st.sampled_from(odd_paths))] if a in ("--json", "--out", "--html") else [a])]
    inputs = {p: p.read_bytes() for p in (tmp_path / "arm.urdf", tmp_path / "robot.toml")}
    result = run_cli(*args, cwd=tmp_path)
    event(f"{args[0] if args else 'nothing'}: exit {result.returncode}")
    assert result.returncode in (0, 2), (args, result.returncode, result.stderr)
    assert "Traceback" not in result.stdout + result.stderr
    if result.returncode == 2:
        lines = result.stderr.splitlines()
        assert lines and lines[-1].startswith("adsmc: error: "), (args, result.stderr)
        assert all(line.startswith("sweep: ") for line in lines[:-1]), (args, result.stderr)  # progress before a late failure
        assert all(c.isprintable() for c in lines[-1])
    assert {p: p.read_bytes() for p in inputs} == inputs
    assert (tmp_path / "odd" / "fifo").is_fifo() and (tmp_path / "odd" / "dir").is_dir()
