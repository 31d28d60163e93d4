"""Atomic output (adsmc.io)."""

import json
import os
import shutil
import signal
import socket
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
from PIL import Image

import adsmc
from adsmc.io import write_atomic

from conftest import run_cli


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


# -- what is at an output path -----------------------------------------------------------
# (issue: writing by rename replaced a symlink with a file, a FIFO or device with a file,
# reset an existing file's mode, and --json onto a folder failed after all the work)


def test_a_symlink_is_followed_and_stays_a_symlink(tmp_path):
    target, link = tmp_path / "real.json", tmp_path / "link.json"
    target.write_text("old")
    link.symlink_to(target.name)
    write_atomic(link, "new")
    assert link.is_symlink() and os.readlink(link) == "real.json"
    assert target.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.json", "real.json"]


def test_a_dangling_symlink_writes_its_target(tmp_path):
    (tmp_path / "sub").mkdir()
    link = tmp_path / "link.json"
    link.symlink_to(tmp_path / "sub" / "new.json")
    write_atomic(link, "made")
    assert link.is_symlink() and (tmp_path / "sub" / "new.json").read_text() == "made"


def test_an_existing_file_keeps_its_mode(tmp_path):
    path = tmp_path / "out.json"
    path.write_text("old")
    path.chmod(0o604)
    write_atomic(path, "new")
    assert stat.S_IMODE(path.stat().st_mode) == 0o604 and path.read_text() == "new"


def special_paths(tmp_path):
    fifo, folder, loop = tmp_path / "fifo", tmp_path / "folder", tmp_path / "loop"
    os.mkfifo(fifo)
    folder.mkdir()
    loop.symlink_to("loop")
    server = socket.socket(socket.AF_UNIX)
    server.bind(str(tmp_path / "sock"))
    return {
        "FIFO": (fifo, "it is a FIFO, not a regular file"),
        "directory": (folder, "it is a directory, not a regular file"),
        "character device": (Path("/dev/null"), "it is a character device, not a regular file"),
        "socket": (tmp_path / "sock", "it is a socket, not a regular file"),
        "symlink loop": (loop, "a symlink loop"),
        "symlink to a folder": (_link(tmp_path / "to-folder", folder), "it is a directory, not a regular file"),
        "name too long": (tmp_path / ("x" * 300), "File name too long"),
    }


def _link(link: Path, target: Path) -> Path:
    link.symlink_to(target)
    return link


@pytest.mark.parametrize("kind", ["FIFO", "directory", "character device", "socket", "symlink loop", "symlink to a folder",
                                  "name too long"])
def test_what_is_not_a_regular_file_is_refused_and_left_as_it_was(tmp_path, kind):
    path, reason = special_paths(tmp_path)[kind]
    before = os.lstat(path) if os.path.lexists(path) else None
    with pytest.raises(adsmc.OutputError) as caught:
        write_atomic(path, "x")
    assert str(caught.value) == f"cannot write {path}: {reason}"
    if before is not None:
        after = os.lstat(path)
        assert (after.st_ino, after.st_mode) == (before.st_ino, before.st_mode)
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


@pytest.mark.parametrize("kind", ["FIFO", "directory", "symlink loop"])
def test_the_command_line_refuses_such_an_output_before_any_work(tmp_path, kind):
    path, reason = special_paths(tmp_path)[kind]
    result = run_cli("run", "paper_2dof", "--duration", "0.2", "--json", path)
    assert result.returncode == 2 and result.stdout == ""  # the table is printed after the runs: none ran
    assert result.stderr == f"adsmc: error: cannot write {path}: {reason}\n"


def test_a_read_only_file_is_not_replaced(tmp_path):
    path = tmp_path / "kept.json"
    path.write_text("mine")
    path.chmod(0o444)
    if os.access(path, os.W_OK):
        pytest.skip("root may write any file")
    with pytest.raises(adsmc.OutputError, match="Permission denied"):
        write_atomic(path, "x")
    assert path.read_text() == "mine"


# -- temporaries of killed writers -------------------------------------------------------


def test_the_temporary_of_a_sigkilled_writer_is_removed_by_the_next_write(tmp_path):
    """A writer killed between creating its temporary and the rename leaves it; the
    next write of the same file removes it (its pid no longer runs), and a live
    writer's temporary is left alone."""
    path = tmp_path / "out.json"
    stuck = "\n".join(["import os, time", "from adsmc.io import write_atomic", "def hang(descriptor):",
                       "    print('writing', flush=True)", "    time.sleep(600)", "os.fsync = hang",
                       f"write_atomic({str(path)!r}, 'never')"])
    writer = subprocess.Popen([sys.executable, "-c", stuck], stdout=subprocess.PIPE, text=True)
    assert writer.stdout.readline() == "writing\n"
    writer.kill()
    writer.wait(timeout=30)
    left = [p.name for p in tmp_path.iterdir()]
    assert len(left) == 1 and left[0].startswith(".out.json.adsmc-") and left[0].endswith(f".{writer.pid}.tmp")
    live = tmp_path / f".out.json.adsmc-abcdefgh.{os.getpid()}.tmp"
    live.write_text("a write under way")
    mine = [tmp_path / ".out.json.mine.4000000.tmp", tmp_path / ".out.json.bak.tmp.99999999.tmp"]  # a user's files
    for path_of_mine in mine:
        path_of_mine.write_text("keep me")
    write_atomic(path, "second")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["out.json", live.name] + [p.name for p in mine])
    assert path.read_text() == "second"


# -- derived outputs never overwrite an input or each other -------------------------------


def test_a_sweep_table_named_like_its_own_figure_is_refused(tmp_path):
    result = run_cli("sweep", "PaperTwoDof", "--samples", "1", "--duration", "0.1", "--out", tmp_path / "s.png")
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr == f"adsmc: error: its figure {tmp_path / 's.png'} would overwrite --out {tmp_path / 's.png'}; " \
                            "choose another output path\n"
    assert list(tmp_path.iterdir()) == []


def collisions(tmp_path):
    urdf = tmp_path / "arm.urdf"
    shutil.copy(Path(adsmc.load_robot("paper_2dof").urdf_path), urdf)
    study = tmp_path / "study.toml"
    study.write_text('robot = "PaperTwoDof"\nduration = 0.1\n')
    hard = tmp_path / "hard.json"
    os.link(urdf, hard)
    return {
        "sweep over its URDF": (["sweep", urdf, "--samples", "1", "--duration", "0.1", "--out", urdf],
                                f"--out {urdf} would overwrite the URDF of arm {urdf}"),
        "sweep Parquet": (["sweep", "PaperTwoDof", "--samples", "1", "--out", tmp_path / "s.parquet"],
                          f"its Parquet table {tmp_path / 's.parquet'} would overwrite --out"),
        "sweep over its study": (["sweep", "PaperTwoDof", "--samples", "1", "--study", study, "--out", study],
                                 f"--out {study} would overwrite --study {study}"),
        "run JSON over its URDF": (["run", urdf, "--duration", "0.1", "--json", urdf],
                                   f"--json {urdf} would overwrite the URDF of arm {urdf}"),
        "run JSON over a hard link of its URDF": (["run", urdf, "--duration", "0.1", "--json", hard],
                                                  f"--json {hard} would overwrite the URDF of arm {urdf}"),
        "run JSON over a page": (["run", "paper_2dof", "--html", tmp_path / "p.html", "--json", tmp_path / "p_smc.html"],
                                 f"the page of smc {tmp_path / 'p_smc.html'} would overwrite --json"),
        "run JSON over a figure": (["run", "paper_2dof", "--out", tmp_path, "--json", tmp_path / "paper_2dof_ctc.png"],
                                   "the figure of ctc"),
        "robots JSON over the URDF": (["robots", urdf, "--json", urdf], f"--json {urdf} would overwrite the URDF of arm {urdf}"),
        "paper JSON over a figure": (["paper", "--out", tmp_path, "--json", tmp_path / "paper_2dof_smc.png"],
                                     "would overwrite the JSON"),
    }


@pytest.mark.parametrize("case", ["sweep over its URDF", "sweep Parquet", "sweep over its study", "run JSON over its URDF",
                                  "run JSON over a hard link of its URDF", "run JSON over a page", "run JSON over a figure",
                                  "robots JSON over the URDF", "paper JSON over a figure"])
def test_an_output_that_is_an_input_or_another_output_is_refused_before_any_work(tmp_path, case):
    args, fragment = collisions(tmp_path)[case]
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    result = run_cli(*args)
    assert result.returncode == 2 and result.stdout == "", result.stdout
    assert fragment in result.stderr and result.stderr.count("\n") == 1, result.stderr
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()} == before


# -- what an outside attack found ------------------------------------------------------


@pytest.mark.parametrize("name", [".", "/", "folder/", "missing-folder/"])
def test_a_path_that_names_a_folder_is_refused_as_an_output(tmp_path, name):
    (tmp_path / "folder").mkdir()
    for args in (["sweep", "PaperTwoDof", "--samples", "1", "--duration", "0.1", "--out", name],
                 ["run", "paper_2dof", "--duration", "0.1", "--html", name],
                 ["robots", "paper_2dof", "--json", name]):
        result = run_cli(*args, cwd=tmp_path)
        assert result.returncode == 2 and result.stdout == "", (args, result.stdout)
        assert result.stderr == f"adsmc: error: cannot write {name}: it names a folder (it ends in / or has no file name); " \
                                "give a file name\n", args
    with pytest.raises(adsmc.OutputError, match="it names a folder|it is a directory"):
        adsmc.sweep(adsmc.Study.default("PaperTwoDof", duration=0.1), 1, out=f"{tmp_path}/{name}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["folder"] and not any((tmp_path / "folder").iterdir())


def test_the_files_of_a_bundled_robot_are_inputs_no_output_may_overwrite():
    from adsmc.io import check_outputs
    from adsmc.robots import source_files

    robot = adsmc.load_robot("paper_2dof")
    for path in (robot.robot_file, robot.urdf_path):
        with pytest.raises(adsmc.OutputError, match=f"--json {path} would overwrite the (robot file|URDF) of paper_2dof"):
            check_outputs({"--json": path}, source_files(robot))


def robot_copy(tmp_path):
    """A robot file and its URDF, as a bundled robot has them."""
    shutil.copy(Path(adsmc.load_robot("paper_2dof").urdf_path), tmp_path / "arm.urdf")
    (tmp_path / "arm.toml").write_text('name = "arm"\ndescription = "a copy"\n[model]\nurdf = "arm.urdf"\n')
    return tmp_path / "arm.toml", tmp_path / "arm.urdf"


@pytest.mark.parametrize("command", [["robots", "{toml}", "--json", "{toml}"], ["robots", "{toml}", "--json", "{urdf}"],
                                     ["run", "{toml}", "--duration", "0.1", "--json", "{toml}"]])
def test_a_robot_named_by_its_robot_file_keeps_both_files(tmp_path, command):
    toml, urdf = robot_copy(tmp_path)
    before = toml.read_bytes(), urdf.read_bytes()
    result = run_cli(*[part.format(toml=toml, urdf=urdf) for part in command])
    assert result.returncode == 2 and "would overwrite the" in result.stderr and result.stdout == ""
    assert (toml.read_bytes(), urdf.read_bytes()) == before


def test_the_paper_study_does_not_write_over_the_fixture():
    from adsmc.paper import paper_model

    urdf = paper_model("paper_2dof").urdf_path
    before = Path(urdf).read_bytes()
    result = run_cli("paper", "--no-figures", "--no-html", "--duration", "0.05", "--json", urdf)
    assert result.returncode == 2 and result.stderr.startswith(f"adsmc: error: the JSON {urdf} would overwrite the URDF")
    assert Path(urdf).read_bytes() == before


def test_a_mesh_the_page_reads_is_an_input(tmp_path):
    shutil.copy(Path(__file__).parent / "data" / "tree_arm.urdf", tmp_path / "tree.urdf")
    (tmp_path / "tri.stl").write_text("solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\n"
                                      "vertex 0 0.1 0\nendloop\nendfacet\nendsolid t\n")
    text = (tmp_path / "tree.urdf").read_text().replace("</link>", '<visual><geometry><mesh filename="tri.stl"/></geometry>'
                                                        "</visual></link>", 1)
    (tmp_path / "tree.urdf").write_text(text)
    mesh = (tmp_path / "tri.stl").read_bytes()
    result = run_cli("run", tmp_path / "tree.urdf", "--duration", "0.1", "--controller", "ctc", "--html", tmp_path / "p.html",
                     "--json", tmp_path / "tri.stl")
    assert result.returncode == 2 and "would overwrite a mesh of tree" in result.stderr, result.stderr
    assert (tmp_path / "tri.stl").read_bytes() == mesh and not (tmp_path / "p.html").exists()


def test_a_refused_command_makes_no_folder(tmp_path):
    (tmp_path / "taken").mkdir()
    for args in (["run", "paper_2dof", "--duration", "0.1", "--out", tmp_path / "new" / "a", "--json", tmp_path / "taken"],
                 ["paper", "--no-figures", "--duration", "0.05", "--out", tmp_path / "new" / "b", "--json", tmp_path / "taken"]):
        result = run_cli(*args)
        assert result.returncode == 2 and "it is a directory" in result.stderr
    assert not (tmp_path / "new").exists()


@pytest.mark.parametrize("through", ["nope/../", "nope/nope/../../"])
def test_a_folder_that_does_not_exist_is_not_stepped_out_of(tmp_path, through):
    """``nope/../x`` is no path when nope does not exist; read as text it is x, which a
    check by the system and a write by text would let through onto x."""
    precious = tmp_path / "precious.csv"
    precious.write_text("precious")
    toml, urdf = robot_copy(tmp_path)
    before = precious.read_bytes(), toml.read_bytes()
    for args in (["sweep", "PaperTwoDof", "--samples", "1", "--duration", "0.1", "--out", f"{tmp_path}/{through}precious.csv"],
                 ["run", toml, "--duration", "0.1", "--json", f"{tmp_path}/{through}arm.toml"],
                 ["run", "paper_2dof", "--controller", "adsmc", "--duration", "0.1", "--json", f"{tmp_path}/{through}b.json",
                  "--html", tmp_path / "b.json"]):
        result = run_cli(*args)
        assert result.returncode == 2 and "No such file or directory" in result.stderr and result.stdout == "", args
    assert (precious.read_bytes(), toml.read_bytes()) == before and not (tmp_path / "b.json").exists()
    with pytest.raises(adsmc.OutputError, match="No such file or directory"):
        write_atomic(f"{tmp_path}/{through}precious.csv", "x")


def test_removing_an_earlier_output_removes_a_symlink_not_its_file_and_says_what_it_cannot(tmp_path):
    from adsmc.io import remove_outputs

    elsewhere = tmp_path / "thesis" / "figure.png"
    elsewhere.parent.mkdir()
    elsewhere.write_bytes(b"the thesis's figure")
    (tmp_path / "linked.png").symlink_to(elsewhere)
    (tmp_path / "dangling.png").symlink_to(tmp_path / "gone.png")
    (tmp_path / "old.png").write_bytes(b"an earlier run's")
    (tmp_path / "folder").mkdir()
    paths = [tmp_path / name for name in ("linked.png", "dangling.png", "old.png", "folder", "missing.png")]
    # /proc's files cannot be removed, by root either
    assert remove_outputs([*paths, None, "/proc/version"]) == [
        "cannot remove the earlier /proc/version: Operation not permitted"]
    assert elsewhere.read_bytes() == b"the thesis's figure"
    assert sorted(path.name for path in tmp_path.iterdir()) == ["folder", "thesis"]
