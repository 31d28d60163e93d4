"""Atomic output (adsmc.io)."""

import os
import stat

import pytest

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
