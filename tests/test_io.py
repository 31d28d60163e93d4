"""Atomic output (adsmc.io)."""

import json
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
from PIL import Image

import adsmc
from adsmc.io import write_atomic


def test_write_creates_and_replaces(tmp_path):
    path = tmp_path / "out.json"
    write_atomic(path, "first")
    write_atomic(path, b"second")
    assert path.read_bytes() == b"second"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]


def test_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path, monkeypatch):
    path = tmp_path / "out.json"
    write_atomic(path, "old")

    def disk_full(descriptor):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", disk_full)
    with pytest.raises(OSError):
        write_atomic(path, "new")
    assert path.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]


def test_unwritable_folder_is_a_clear_error(tmp_path):
    target = tmp_path / "missing" / "out.json"
    with pytest.raises(adsmc.OutputError) as caught:
        write_atomic(target, "x")
    assert str(caught.value) == f"cannot write {target}: No such file or directory ({target.parent})"
    assert isinstance(caught.value, OSError)


def test_a_written_file_gets_the_mode_the_umask_gives(tmp_path):
    previous = os.umask(0o027)
    try:
        path = write_atomic(tmp_path / "out.json", "{}")
    finally:
        os.umask(previous)
    assert stat.S_IMODE(path.stat().st_mode) == 0o640  # not mkstemp's 0600


def complete(path: Path) -> bool:
    """Whether an output file is whole: a PNG that decodes, an HTML page that ends, JSON that parses."""
    if path.suffix == ".png":
        with Image.open(path) as image:
            image.load()
        return True
    if path.suffix == ".html":
        return path.read_text().endswith("</html>\n")
    if path.suffix == ".json":
        json.loads(path.read_text())
        return True
    raise AssertionError(f"unexpected output {path.name}")


def outputs_in(folder: Path) -> list[Path]:
    return [p for p in folder.iterdir() if not p.name.startswith(".")]


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGKILL])
# after 2, 4 and 6 of the 9 outputs the next one is 0.6-1 s away (measured; a run's PNG, HTML
# and the JSON come 2-60 ms apart), so the signal lands before it unless this test is held off
# the CPU that long
@pytest.mark.slow
@pytest.mark.parametrize("written", [0, 2, 4, 6])
def test_an_interrupted_adsmc_paper_leaves_only_whole_files(tmp_path, signum, written):
    """Interrupted as soon as it has written ``written`` of its 9 outputs (0: before the
    first), ``adsmc paper`` leaves every output whole; SIGTERM also removes its temporary
    file (SIGKILL cannot: a hidden .tmp may stay)."""
    command = [sys.executable, "-m", "adsmc.cli", "paper", "--duration", "2", "--out", str(tmp_path), "--json",
               str(tmp_path / "p.json")]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        while len(outputs_in(tmp_path)) < written and process.poll() is None:
            time.sleep(0.002)
        assert process.poll() is None, "adsmc paper ended before the moment to interrupt it"
        process.send_signal(signum)
        process.wait(60)
    finally:
        process.kill()
        process.wait()
    outputs = outputs_in(tmp_path)
    assert written <= len(outputs) < 9
    assert all(complete(p) for p in outputs)
    if signum == signal.SIGTERM:
        assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
