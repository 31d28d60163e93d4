"""The parts of an MJCF: adsmc's reader of them (adsmc.robots.mjcf.mjcf_files) sees at
least every file MuJoCo opens for it, or refuses the MJCF before MuJoCo opens anything.
A FIFO where MuJoCo would read stands for an attack: MuJoCo would wait on it for good.
Loads that would block on today's code run in one subprocess with a timeout."""

import contextlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import adsmc
from adsmc.robots.mjcf import mjcf_files

from conftest import run_cli

mujoco = pytest.importorskip("mujoco", reason="MuJoCo is the extra 'mujoco', part of the test extra")

#: a one-joint robot both engines read alike: {model} its name, {inside} more of its body, {after} more of it
ROBOT = ('<mujoco model="{model}"><worldbody><body name="b"><joint name="j" axis="0 0 1"/>'
         '<inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>{inside}</body></worldbody>{after}</mujoco>')
#: a tetrahedron, and a pyramid of 5 vertices (another mesh, told apart by its vertex count)
TETRAHEDRON = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
PYRAMID = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 1\nf 1 3 2\nf 1 4 3\nf 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\n"
OPTION = '<mujoco><option timestep="0.004"/></mujoco>'


def robot(after="", model="t", inside=""):
    return ROBOT.format(model=model, after=after, inside=inside)


def tree(root: Path, files: dict) -> Path:
    """Write ``files`` (relative path: text, or None for a FIFO) under ``root``; the
    path of its ``A/main.xml``."""
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if text is None:
            os.mkfifo(path)
        else:
            path.write_text(text, encoding="utf-8")
    return root / "A" / "main.xml"


#: MJCFs MuJoCo 4.0.1 would block on (each names a FIFO it opens) unless adsmc refuses them first
BLOCKING = {
    "entity": {"A/main.xml": robot('<include file="pipe.xml"/>', model="t&nbsp;"), "A/pipe.xml": None},
    "entity in an include": {"A/main.xml": robot('<include file="part.xml"/>'),
                             "A/part.xml": '<mujoco model="&nbsp;"><include file="pipe.xml"/></mujoco>', "A/pipe.xml": None},
    "doctype": {"A/main.xml": '<!DOCTYPE mujoco [<!ENTITY e "part.xml">]>' + robot('<include file="&e;"/>'),
                "A/part.xml": OPTION, "A/&e;": None},  # expat reads part.xml, MuJoCo the file named &e;
    "tab": {"A/main.xml": robot('<include file="a\tb.xml"/>'), "A/a b.xml": OPTION, "A/a\tb.xml": None},
    "INCLUDE": {"A/main.xml": robot('<INCLUDE file="pipe.xml"/>'), "A/pipe.xml": None},
    "include fallback": {"A/main.xml": robot('<include file="sub/inc.xml"/>'),
                         "A/sub/inc.xml": '<mujoco><include file="inc2.xml"/></mujoco>', "A/sub/inc2.xml": None},
    "mesh in an include's folder": {"A/main.xml": robot('<include file="sub/inc.xml"/>'),
                                    "A/sub/inc.xml": '<mujoco><asset><mesh name="m" file="m.obj"/></asset></mujoco>',
                                    "A/sub/m.obj": None},
    "mesh through another compiler's assetdir": {
        "A/main.xml": robot('<compiler meshdir="m"/><compiler assetdir="a"/><asset><mesh name="m" file="t.obj"/></asset>'),
        "A/m/t.obj": TETRAHEDRON, "A/a/t.obj": None},  # found in m/, opened in a/
    "model": {"A/main.xml": robot('<asset><model name="c" file="c.xml"/></asset>'), "A/c.xml": None},
    "model's include": {"A/main.xml": robot('<asset><model name="c" file="c/c.xml"/></asset>'),
                        "A/c/c.xml": '<mujoco><include file="i.xml"/><worldbody><body name="cb"/></worldbody></mujoco>',
                        "A/c/i.xml": None},
}

#: what the load of each says: the file and why
REFUSED = {
    "entity": "{root}/A/main.xml: adsmc's XML reader cannot read it (undefined entity: line 1, column 0) but MuJoCo's can, "
              "and would go on to open files adsmc does not see; write the character itself or a character reference "
              "(&#160; for &nbsp;)",
    "entity in an include": "{root}/A/part.xml: adsmc's XML reader cannot read it (undefined entity: line 1, column 0) but "
                            "MuJoCo's can, and would go on to open files adsmc does not see; write the character itself or a "
                            "character reference (&#160; for &nbsp;)",
    "doctype": "{root}/A/main.xml, line 1: a DOCTYPE, whose entities adsmc's XML reader expands and MuJoCo's does not (the "
               "two could read different file names); remove it",
    "tab": "{root}/A/main.xml, line 1: <include file='a\\tb.xml'> holds a tab or a line break, which MuJoCo keeps in the "
           "name and adsmc's XML reader reads as a space; write the name on one line (&#9; for a tab)",
    "INCLUDE": "{root}/A/main.xml, line 1: MuJoCo reads <INCLUDE> as <include> when it gathers the included files, and as "
               "an unknown element afterwards; write <include>",
    "include fallback": "main.xml names a file, {root}/A/sub/inc2.xml is a FIFO, not a regular file",
    "mesh in an include's folder": "main.xml names a file, {root}/A/sub/m.obj is a FIFO, not a regular file",
    "mesh through another compiler's assetdir": "main.xml names a file, {root}/A/a/t.obj is a FIFO, not a regular file",
    "model": "main.xml names a file, {root}/A/c.xml is a FIFO, not a regular file",
    "model's include": "main.xml names a file, {root}/A/c/i.xml is a FIFO, not a regular file",
}

LOADS = """
import json, sys, adsmc
for case, path in json.loads(sys.argv[1]).items():
    try:
        adsmc.load_robot(path)
        said = "loaded"
    except adsmc.ModelError as error:
        said = str(error)
    print(json.dumps([case, said]), flush=True)
"""


@pytest.fixture(scope="module")
def blocking_loads(tmp_path_factory):
    """What loading each of :data:`BLOCKING` says, all in one subprocess (quick once
    none blocks), and the root of each case's folder."""
    roots = {case: Path(os.path.realpath(tmp_path_factory.mktemp("case"))) for case in BLOCKING}
    paths = {case: str(tree(roots[case], files)) for case, files in BLOCKING.items()}
    try:
        done = subprocess.run([sys.executable, "-c", LOADS, json.dumps(paths)], check=False, capture_output=True, text=True,
                              timeout=90)
        out = done.stdout
    except subprocess.TimeoutExpired as stopped:  # a load blocked: the cases after it say nothing
        out = (stopped.stdout or b"").decode()
    return dict(json.loads(line) for line in out.splitlines()), roots


@pytest.mark.slow
@pytest.mark.parametrize("case", list(BLOCKING))
def test_an_mjcf_whose_parts_mujoco_would_block_on_is_refused_first(blocking_loads, case):
    """Each case names a FIFO only MuJoCo's reading finds: an include behind an
    undefined entity, a DOCTYPE's entity or a raw tab, in ``<INCLUDE>``, through the
    including file's folder; a mesh through an include's folder or through a second
    ``<compiler>``; a ``<model>`` asset and its own include. The load ends (no process
    waits on the FIFO) with one line naming the file and why."""
    said, roots = blocking_loads
    assert said.get(case) == REFUSED[case].format(root=roots[case])


@pytest.mark.parametrize("element, named", [
    ('<include file="sub/inc.xml"/>', "A/sub/inc2.xml"),
    ('<include file="sub/mesh.xml"/>', "A/sub/m.obj"),
    ('<asset><model name="c" file="c/c.xml"/></asset>', "A/c/c.xml"),
    ('<asset><model name="c" file="c/c.xml"/></asset>', "A/c/i.xml"),
])
def test_the_command_line_never_writes_over_a_part_only_mujoco_found(tmp_path, element, named):
    """``adsmc robots FILE.xml --json PART`` for a part that MuJoCo reads: an include found
    through the including file's folder, a mesh through an include's folder, a model
    asset and its include. Refused (one line, exit 2), the part unchanged."""
    main = tree(tmp_path, {"A/main.xml": robot(element), "A/sub/inc.xml": '<mujoco><include file="inc2.xml"/></mujoco>',
                           "A/sub/inc2.xml": OPTION, "A/sub/mesh.xml": '<mujoco><asset><mesh file="m.obj"/></asset></mujoco>',
                           "A/sub/m.obj": TETRAHEDRON, "A/c/c.xml": '<mujoco><include file="i.xml"/></mujoco>',
                           "A/c/i.xml": '<mujoco><worldbody><body name="cb"/></worldbody></mujoco>'})
    before = (tmp_path / named).read_bytes()
    done = run_cli("robots", main, "--json", tmp_path / named)
    assert done.returncode == 2 and done.stderr.count("\n") == 1
    assert f"--json {tmp_path / named} would overwrite " in done.stderr
    assert (tmp_path / named).read_bytes() == before


def test_every_place_mujoco_may_read_a_mesh_from_is_listed(tmp_path):
    """MuJoCo's reader finds a mesh through the last meshdir, its compiler opens it through
    the last compiler's assetdir: both places, and the one in the main file's folder."""
    main = tree(tmp_path, {"A/main.xml": robot('<compiler meshdir="m"/><compiler assetdir="a"/>'
                                               '<asset><mesh name="m" file="t.obj"/></asset>', inside='<geom type="mesh" mesh="m"/>'),
                           "A/m/t.obj": TETRAHEDRON, "A/a/t.obj": PYRAMID, "A/t.obj": TETRAHEDRON})
    assert mujoco.MjModel.from_xml_path(str(main)).nmeshvert == 5  # the pyramid, in a/
    assert [path for _, path in mjcf_files(main)] == [(tmp_path / name).resolve() for name in ("A/t.obj", "A/m/t.obj", "A/a/t.obj")]


def test_a_name_is_read_as_mujoco_reads_it(tmp_path):
    """MuJoCo takes ``\\`` for a separator and drops ``x/..`` as text, even where ``x`` is
    a symlink to another folder (where the system would go up from that folder)."""
    main = tree(tmp_path, {"A/main.xml": robot('<asset><mesh name="a" file="x\\m.obj"/><mesh name="b" file="link/../n.obj"/>'
                                               '</asset>', inside='<geom type="mesh" mesh="a"/><geom type="mesh" mesh="b"/>'),
                           "A/x/m.obj": TETRAHEDRON, "A/n.obj": PYRAMID, "B/deep/.keep": "", "B/n.obj": TETRAHEDRON})
    (tmp_path / "A/link").symlink_to(tmp_path / "B/deep")
    assert mujoco.MjModel.from_xml_path(str(main)).nmeshvert == 4 + 5  # A/x/m.obj and A/n.obj
    assert [path for _, path in mjcf_files(main)] == [(tmp_path / "A/x/m.obj").resolve(), (tmp_path / "A/n.obj").resolve()]


def test_each_part_has_a_label_of_its_own(tmp_path):
    """A sweep records each part's SHA-256 under its label: two includes, two labels."""
    main = tree(tmp_path, {"A/main.xml": robot('<include file="a.xml"/><include file="b.xml"/><asset><mesh file="m.obj"/>'
                                               '<mesh name="n" file="n.obj"/></asset>'),
                           "A/a.xml": OPTION, "A/b.xml": OPTION, "A/m.obj": TETRAHEDRON, "A/n.obj": TETRAHEDRON})
    assert [label for label, _ in mjcf_files(main)] == ["a file main.xml includes", "a file main.xml includes (2)",
                                                        "an asset of main.xml", "an asset of main.xml (2)"]


@pytest.mark.parametrize("after, says", [
    ('<compiler meshdir="a\nb"/>', "<compiler meshdir='a\\nb'> holds a tab or a line break"),
    ('<asset><mesh file="a\r\nb.obj"/></asset>', "<mesh file='a\\r\\nb.obj'> holds a tab or a line break"),
    ('<Compiler meshdir="m"/>', "MuJoCo reads <Compiler> as <compiler> when it gathers the included files"),
    ('<asset><texture name="x" type="cube" fileup="http://host/up.png"/></asset>',
     "<texture fileup='http://host/up.png'> holds ':', which MuJoCo reads as a resource scheme or an absolute path"),
    ('<asset><model name="c" file="c.urdf"/></asset>', "<model file='c.urdf'> is not named *.xml"),
    ('<asset><model name="c" file="c.xml"/></asset>', "c.xml: a <model> asset whose root element is <robot>, not <mujoco>"),
])
def test_what_mujoco_reads_otherwise_than_adsmc_is_refused(tmp_path, after, says):
    main = tree(tmp_path, {"A/main.xml": robot(after), "A/c.xml": "<robot name='c'/>"})
    with pytest.raises(adsmc.ModelError) as caught:
        adsmc.load_robot(main)
    assert says in str(caught.value) and "\n" not in str(caught.value)


def test_a_refusal_cuts_a_long_name(tmp_path):
    main = tree(tmp_path, {"A/main.xml": robot(f'<include file="{"x" * 10_000}\t.xml"/>')})
    with pytest.raises(adsmc.ModelError) as caught:
        mjcf_files(main)
    assert len(str(caught.value)) < 400 and "x" * 100 + "...'" in str(caught.value)


def test_a_space_in_a_name_and_a_tab_written_as_a_reference_are_names_like_any(tmp_path):
    main = tree(tmp_path, {"A/main.xml": robot('<include file="a b/c&#9;d.xml"/>'), "A/a b/c\td.xml": OPTION})
    assert [path for _, path in mjcf_files(main)] == [(tmp_path / "A/a b/c\td.xml").resolve()]
    assert adsmc.load_robot(main).nv == 1


def test_a_part_neither_reader_can_parse_is_left_to_mujoco(tmp_path):
    """MuJoCo stops at an include it cannot parse (having opened nothing past it) and says
    so: its message, as for a main file that is not XML."""
    main = tree(tmp_path, {"A/main.xml": robot('<include file="part.xml"/>'), "A/part.xml": "<mujoco><a></mujoco>"})
    assert mjcf_files(main) == [("a file main.xml includes", (tmp_path / "A/part.xml").resolve())]
    with pytest.raises(adsmc.ModelError, match="MuJoCo cannot load it: XML Error: Include error"):
        adsmc.load_robot(main)


# --- the property: MuJoCo needs nothing the reader did not list --------------------------------------------------

FOLDERS = st.sampled_from(["a", "b c", "é", "日本"])
STEMS = st.sampled_from(["p", "q r", "ü"])
#: what makes an MJCF one adsmc must refuse
ODD = st.sampled_from([None, None, None, None, "doctype", "entity", "tab", "INCLUDE", "Compiler"])


@st.composite
def plans(draw):
    """An MJCF tree: the main file's folder, its compiler folders, includes (each in a
    file of another (or no) folder, found in the main file's folder, the including file's,
    or both, each with an optional mesh found either way), an optional model asset with
    an include of its own, and something adsmc must refuse, or not."""
    includes = []
    for i in range(draw(st.integers(0, 4))):
        includes.append({"parent": draw(st.just(i - 1) | st.integers(-1, i - 1)),
                         "at": draw(st.sampled_from(["main", "own", "own", "both"])),
                         "name": "/".join(draw(st.lists(FOLDERS, min_size=1, max_size=2)) + [f"{draw(STEMS)}{i}.xml"]),
                         "mesh": draw(st.sampled_from([None, "main", "own", "own", "both"])),
                         "mesh name": "/".join(draw(st.lists(FOLDERS, max_size=1)) + [f"{draw(STEMS)}{i}.obj"])})
    return {"main": draw(st.lists(FOLDERS, min_size=1, max_size=2)), "meshdir": draw(st.none() | FOLDERS),
            "assetdir": draw(st.none() | FOLDERS), "includes": includes, "mesh": draw(st.booleans()),
            "model": draw(st.none() | FOLDERS), "odd": draw(ODD)}


def written(root: Path, plan: dict) -> Path:
    """The files of ``plan`` under ``root``, placed where MuJoCo finds them (a decoy, a
    file of other bodies or another mesh, where MuJoCo looks second); the main file."""
    base = root.joinpath(*plan["main"])
    meshdir = plan["meshdir"] or plan["assetdir"] or ""
    files, folders, contents = {}, {-1: base}, {-1: []}
    for i, include in enumerate(plan["includes"]):
        first, second = base / include["name"], folders[include["parent"]] / include["name"]
        real = second if include["at"] == "own" else first
        if include["at"] == "both" and second != first:
            files[second] = f'<mujoco><worldbody><body name="d{i}"/><body name="e{i}"/></worldbody></mujoco>'
        folders[i], contents[i] = real.parent, []
        contents[include["parent"]].append(f'<include file="{include["name"]}"/>')
        files[real] = i
    for i, include in [(-1, {"mesh": "main" if plan["mesh"] else None, "mesh name": "m.obj"}), *enumerate(plan["includes"])]:
        if include["mesh"]:
            first, second = base / meshdir / include["mesh name"], folders[i] / include["mesh name"]
            files[second if include["mesh"] == "own" and i >= 0 else first] = TETRAHEDRON
            if include["mesh"] == "both" and i >= 0 and second != first:
                files[second] = PYRAMID
            contents[i].append(f'<asset><mesh name="m{i}" file="{include["mesh name"]}"/></asset>'
                               f'<worldbody><body name="g{i}"><geom type="mesh" mesh="m{i}" mass="1"/></body></worldbody>')
    for i in range(len(plan["includes"])):
        contents[i].append(f'<worldbody><body name="b{i}"><geom size="0.01" mass="1"/></body></worldbody>')
    for path, i in list(files.items()):
        if isinstance(i, int):
            files[path] = f"<mujoco>{''.join(contents[i])}</mujoco>"
    compiler = "".join(f' {key}="{plan[key]}"' for key in ("meshdir", "assetdir") if plan[key])
    after = (f"<compiler{compiler}/>" if compiler else "") + "".join(contents[-1])
    inside = ""
    if plan["model"]:
        after += f'<asset><model name="c" file="{plan["model"]}/c.xml"/></asset>'
        inside = '<attach model="c" body="cb" prefix="c_"/>'
        files[base / plan["model"] / "c.xml"] = ('<mujoco><worldbody><body name="cb"><geom size="0.01" mass="1"/>'
                                                 '<include file="ci.xml"/></body></worldbody></mujoco>')
        files[base / plan["model"] / "ci.xml"] = '<mujoco><body name="ci"><geom size="0.01" mass="1"/></body></mujoco>'
    odd = plan["odd"]
    if odd in ("tab", "INCLUDE"):
        name = "t\tb.xml" if odd == "tab" else "cap.xml"
        after += f'<{"include" if odd == "tab" else "INCLUDE"} file="{name}"/>'
        files[base / name] = OPTION
    after += '<Compiler angle="radian"/>' if odd == "Compiler" else ""
    text = robot(after, model="t&nbsp;" if odd == "entity" else "t", inside=inside)
    files[base / "main.xml"] = ("<!DOCTYPE mujoco>" if odd == "doctype" else "") + text
    for path, content in files.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(content, encoding="utf-8")
    return base / "main.xml"


def signature(path: Path) -> tuple:
    """What tells MuJoCo's models of ``path`` apart here: sizes, bodies, meshes, time step."""
    model = mujoco.MjModel.from_xml_path(str(path))
    bodies = tuple(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, i) for i in range(model.nbody))
    return model.nq, model.nv, bodies, model.nmesh, model.nmeshvert, model.opt.timestep


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(plans())
def test_mujoco_needs_no_file_the_reader_does_not_list(plan):
    """Either the reader refuses the MJCF (exactly when it holds what MuJoCo reads
    otherwise), or MuJoCo loads the same model from a copy of the main file and only the
    files the reader listed, in the same layout."""
    with tempfile.TemporaryDirectory() as scratch:
        scratch = Path(os.path.realpath(scratch))
        main = written(scratch / "tree", plan)
        (scratch / "cwd").mkdir()
        with contextlib.chdir(scratch / "cwd"):  # MuJoCo looks for a model asset in the working folder first
            if plan["odd"]:
                with pytest.raises(adsmc.ModelError):
                    mjcf_files(main)
                return
            listed = [path for _, path in mjcf_files(main)]
            for path in [main, *listed]:
                copy = scratch / "copy" / path.relative_to(scratch / "tree")
                copy.parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(path, copy)
            assert signature(scratch / "copy" / main.relative_to(scratch / "tree")) == signature(main)
