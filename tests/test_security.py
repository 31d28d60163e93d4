"""Robot files and study definitions are data: nothing in them runs; their paths are
relative to the file; the package itself neither evaluates text nor unpickles files.
(The live viewer's 127.0.0.1-only binding is tested in test_viz.py.)"""

import ast
import shutil
from pathlib import Path

import pytest

import adsmc
from adsmc.studies.sweeps import Study

from conftest import TREE_URDF

PACKAGE = Path(adsmc.__file__).resolve().parent
CODE = "__import__('pathlib').Path('pwned').touch()"


def test_values_that_look_like_code_stay_strings(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    shutil.copy(TREE_URDF, tmp_path / "tree.urdf")
    robot_file = tmp_path / "r.toml"
    robot_file.write_text(f'name = "r"\ndescription = "{CODE}"\n[model]\nurdf = "tree.urdf"\n')
    assert adsmc.load_robot(robot_file).description == CODE
    robot_file.write_text(f'name = "{CODE}"\ndescription = "a robot"\n[model]\nurdf = "tree.urdf"\n')
    with pytest.raises(adsmc.RobotFileError, match="key 'name' must be a name of at most 100 letters, digits"):
        adsmc.load_robot(robot_file)  # a name names output files: no path, no code
    study_file = tmp_path / "study.toml"
    study_file.write_text(f'robot = "{CODE}"\n')
    with pytest.raises(adsmc.UnknownRobotError):
        adsmc.sweep(Study.from_file(study_file), 1, workers=1, progress=False)
    assert not (tmp_path / "pwned").exists()


def test_a_study_files_robot_path_is_relative_to_the_file(tmp_path, monkeypatch):
    (tmp_path / "studies").mkdir()
    shutil.copy(TREE_URDF, tmp_path / "tree.urdf")
    (tmp_path / "studies" / "s.toml").write_text('robot = "../tree.urdf"\n[parameters]\nmass = 0.1\n')
    monkeypatch.chdir("/")
    assert Study.from_file(tmp_path / "studies" / "s.toml").robot == str((tmp_path / "tree.urdf").resolve())


#: modules allowed to import pickle, and why: adsmc.testing pickles the objects it is given
#: and reads the bytes back at once (a sweep's workers receive objects so), never a file
PICKLES_IN_MEMORY = {"testing.py"}


def test_the_package_never_evaluates_text_or_unpickles():
    calls = set()
    for path in PACKAGE.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in ("eval", "exec", "compile"):
                calls.add(f"{path.name}: {node.func.id}")
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                names = [alias.name for alias in node.names] + [getattr(node, "module", None) or ""]
                if any(name.split(".")[0] in ("pickle", "marshal", "shelve", "dill") for name in names):
                    if not (path.name in PICKLES_IN_MEMORY and names == ["pickle", ""]):
                        calls.add(f"{path.name}: import {names}")
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "pickle":
                if node.attr not in ("loads", "dumps"):  # pickle.load(file) and the like: reading a pickle
                    calls.add(f"{path.name}: pickle.{node.attr}")
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "loads"
                    and getattr(node.func.value, "id", None) == "pickle"):
                inner = node.args[0] if node.args else None
                if not (isinstance(inner, ast.Call) and getattr(inner.func, "attr", None) == "dumps"):
                    calls.add(f"{path.name}: pickle.loads of anything but pickle.dumps(...)")
    assert not calls
