"""Shared fixtures: the bundled robots, a tree-shaped test URDF and the fixture's a_hat;
and the command line run in this process (quick) or as the installed console script
(a real subprocess, marked slow where it is used)."""

import contextlib
import io
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import adsmc
from adsmc.cli import main
from adsmc.robots import bundled_dir, read_robot_file

DATA = Path(__file__).parent / "data"
TREE_URDF = DATA / "tree_arm.urdf"
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
ADSMC = Path(sys.executable).with_name("adsmc")  # the console script of this environment


def example(name: str):
    """The module of ``examples/<name>.py`` (its ``__main__`` part not run), imported once."""
    import importlib.util

    if f"example_{name}" not in sys.modules:  # kept there: its classes pickle
        spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
        sys.modules[spec.name] = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(sys.modules[spec.name])
    return sys.modules[f"example_{name}"]


def run_cli(*args, cwd=None) -> subprocess.CompletedProcess:
    """``adsmc ARGS`` in this process: its exit status, standard output and error."""
    out, err, here = io.StringIO(), io.StringIO(), os.getcwd()
    try:
        os.chdir(cwd or here)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main([str(arg) for arg in args])
            except SystemExit as leaving:  # argparse's errors
                code = leaving.code
    finally:
        os.chdir(here)
    return subprocess.CompletedProcess(args, code, out.getvalue(), err.getvalue())


def run_script(*args, cwd=None) -> subprocess.CompletedProcess:
    """``adsmc ARGS`` as a subprocess of the installed console script."""
    return subprocess.run([str(ADSMC), *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=300)


@pytest.fixture(scope="session")
def ur5():
    return adsmc.load_robot("ur5")


@pytest.fixture(scope="session")
def fixture_robot():
    return adsmc.load_robot("paper_2dof")


@pytest.fixture(scope="session")
def tree_robot():
    return adsmc.load_robot(TREE_URDF)


@pytest.fixture(scope="session")
def a_hat():
    return np.array(read_robot_file(bundled_dir("robots") / "paper_2dof.toml").eq28["a_hat"])


@pytest.fixture
def rng():
    return np.random.default_rng(20201)
