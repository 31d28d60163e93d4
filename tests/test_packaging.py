"""The wheel carries urdf/ and robots/: build it, install it into a fresh virtual
environment and load the bundled robots from another folder."""

import subprocess
import sys
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

CHECK = """
import numpy as np, adsmc
from adsmc.robots import bundled_dir
assert "site-packages" in str(bundled_dir("urdf")), bundled_dir("urdf")
fixture, ur5 = adsmc.load_robot("paper_2dof"), adsmc.load_robot("ur5")
assert (fixture.nq, ur5.nq) == (2, 6)
assert "site-packages" in str(fixture.urdf_path)
paper = adsmc.PaperTwoDof()
print(fixture.mass_matrix([0.1, 0.2])[1, 1], paper.mass_matrix([0.1, 0.2])[1, 1])
"""


@pytest.mark.slow
def test_wheel_installs_and_finds_its_data_from_another_folder(tmp_path):
    dist = tmp_path / "dist"
    subprocess.run(
        [sys.executable, "-m", "build", "--wheel", "--no-isolation", "--outdir", str(dist), str(ROOT)],
        check=True, capture_output=True, text=True, timeout=300,
    )
    (wheel,) = dist.glob("adsmc-*.whl")
    environment = tmp_path / "venv"
    venv.create(environment, with_pip=True)
    python = environment / "bin" / "python"
    install = subprocess.run([str(python), "-m", "pip", "install", "-q", str(wheel)], capture_output=True, text=True, timeout=900)
    assert install.returncode == 0, install.stderr[-3000:]
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    check = subprocess.run([str(python), "-c", CHECK], cwd=elsewhere, capture_output=True, text=True, timeout=300)
    assert check.returncode == 0, check.stderr
    m22_fixture, m22_paper = map(float, check.stdout.split())
    assert m22_paper == pytest.approx(1.92e-3) and 1e-3 < m22_fixture < 3e-3
    cli = subprocess.run([str(environment / "bin" / "adsmc"), "robots"], cwd=elsewhere, capture_output=True, text=True, timeout=300)
    assert cli.returncode == 0, cli.stderr
    assert "ur5: Universal Robots UR5" in cli.stdout
    # the bundled MJCF needs the extra mujoco, which this installation does not have
    assert "mjcf_arm: not loaded: loading an MJCF needs MuJoCo: pip install 'adsmc[mujoco]'\n" in cli.stdout
