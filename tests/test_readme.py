"""The README stays true: its snippet prints what it shows, its two commands are the
ones .ci/run runs."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def block_after(marker: str) -> str:
    match = re.search(rf"<!-- {marker} -->\n```\w*\n(.*?)```", README, flags=re.S)
    assert match, f"README has no code block after <!-- {marker} -->"
    return match.group(1)


@pytest.mark.slow
def test_snippet_prints_what_the_readme_shows(tmp_path):
    result = subprocess.run([sys.executable, "-c", block_after("snippet")], cwd=tmp_path, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout == block_after("snippet-output")


@pytest.mark.slow
def test_the_snippet_of_each_way_in_runs_and_tracks(tmp_path):
    result = subprocess.run([sys.executable, "-c", block_after("doors-snippet")], cwd=tmp_path, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert [line.split(":")[0] for line in lines] == ["samples", "waypoints", "function"]
    assert all(float(line.split("RMSE ")[1].split()[0]) < 0.05 for line in lines)


@pytest.mark.slow
def test_ci_runs_the_readme_commands():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    function = re.search(r"^readme_command\(\) \{.*?^\}", ci, flags=re.S | re.M).group(0)
    for marker in ("main-command", "test-command"):
        assert f"$(readme_command {marker})" in ci
        command = block_after(marker).strip()
        assert "\n" not in command, f"{marker} must be one command line"
        extracted = subprocess.run(
            ["bash", "-c", f"{function}\nreadme_command {marker}"], cwd=ROOT, capture_output=True, text=True
        ).stdout.strip()
        assert extracted == command
