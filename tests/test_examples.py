"""Every example runs as is."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.py"))


@pytest.mark.slow
@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(script, tmp_path):
    result = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip()


@pytest.mark.slow
def test_load_robots_example_shows_the_fixture_equal_to_eq28(tmp_path):
    script = next(p for p in EXAMPLES if p.name == "load_robots.py")
    lines = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True).stdout.splitlines()
    assert lines[0].split("M =")[1] == lines[1].split("M =")[1]
