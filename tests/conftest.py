"""Shared fixtures: the bundled robots, a tree-shaped test URDF and the fixture's a_hat."""

from pathlib import Path

import numpy as np
import pytest

import adsmc
from adsmc.robots import bundled_dir
from adsmc.robots import read_robot_file

DATA = Path(__file__).parent / "data"
TREE_URDF = DATA / "tree_arm.urdf"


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
