"""Meshcat playback (adsmc.viz) in a real headless Chromium: the exported page draws the
robot, moves it, renders the same twice and fetches nothing; the live server listens on
127.0.0.1 only, a connected browser receives the robot, and no server outlives its owner."""

import io
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import adsmc
import adsmc.viz
from adsmc.viz.scene import RobotScene, frames_of

from conftest import run_cli

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (CI installs Debian's chromium)")

# software WebGL in headless Chromium (--use-gl=swiftshader renders blank), no background network
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-quic",
                 "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync"]
VIEWPORT = {"width": 800, "height": 600}
#: a pixel differs when one of its channels differs by more than this (of 255)
PIXEL_TOLERANCE = 30


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield browser
        browser.close()


@pytest.fixture(scope="module")
def runs(ur5, fixture_robot, tmp_path_factory):
    """One exported page per robot: a 4 s sinusoid of 0.5 rad at 0.25 Hz (q_d(1 s) is the peak)."""
    folder = tmp_path_factory.mktemp("html")
    pages = {}
    for robot in (ur5, fixture_robot):
        reference = adsmc.Sinusoid(robot.home, 0.5, 0.25, robot=robot)
        result = adsmc.simulate(robot, adsmc.ComputedTorque(robot), reference, 4.0)
        pages[robot.name] = adsmc.viz.export_html(robot, result, folder / f"{robot.name}.html")
    return pages


def differing(a: np.ndarray, b: np.ndarray) -> float:
    """Fraction of pixels that differ between two RGB images."""
    return float((np.abs(a.astype(int) - b.astype(int)).max(axis=-1) > PIXEL_TOLERANCE).mean())


def screenshot(page) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB"))


def open_page(browser, path: Path, t: float, requests=None):
    page = browser.new_page(viewport=VIEWPORT)
    if requests is not None:
        page.on("request", lambda request: requests.append(request.url))
    page.goto(f"{path.resolve().as_uri()}#t={t}")
    page.wait_for_function("window.adsmcReady === true", timeout=120_000)
    return page


def render(browser, path: Path, t: float) -> np.ndarray:
    page = open_page(browser, path, t)
    image = screenshot(page)
    page.close()
    return image


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ur5", "paper_2dof"])
def test_the_exported_page_draws_the_robot_and_moves_it(browser, runs, name):
    page = open_page(browser, runs[name], 1.0)
    at_peak = screenshot(page)
    page.evaluate("""() => {
        for (const name of ["robot", "reference", "paths"]) viewer.scene_tree.find(["meshcat", name]).object.visible = false;
        viewer.set_dirty();
    }""")
    page.wait_for_timeout(500)
    blank = screenshot(page)  # the same page and camera without robot, ghost and paths
    page.close()
    at_start = render(browser, runs[name], 0.0)
    # measured: UR5 robot against blank 2.2 %, the fixture 11 %; poses at 0 s and 1 s differ in 3.7 % and 8.1 %
    assert differing(at_peak, blank) > 0.01
    assert differing(at_start, at_peak) > 0.005


@pytest.mark.slow
def test_the_same_file_renders_the_same_image(browser, runs):
    first, second = (render(browser, runs["ur5"], 1.0) for _ in range(2))
    assert differing(first, second) < 0.001


def test_the_same_run_exports_the_same_bytes(fixture_robot, tmp_path):
    reference = adsmc.Sinusoid(fixture_robot.home, 0.5, 0.25, robot=fixture_robot)
    result = adsmc.simulate(fixture_robot, adsmc.ComputedTorque(fixture_robot), reference, 1.0)
    first, second = (adsmc.viz.export_html(fixture_robot, result, tmp_path / f"{i}.html").read_bytes() for i in range(2))
    assert first == second  # meshcat's random UUIDs are renumbered


@pytest.mark.slow
def test_the_page_fetches_nothing_and_references_no_web_resource(browser, runs):
    requests = []
    open_page(browser, runs["ur5"], 0.0, requests).close()
    assert requests and all(url.startswith(("file:", "data:", "blob:")) for url in requests)
    text = runs["ur5"].read_text()
    # the only http string is the XHTML namespace name inside three.js, which is never fetched
    assert set(re.findall(r"https?://[^\s\"'`)]*", text)) == {"http://www.w3.org/1999/xhtml"}
    assert not re.search(r"<(script|link|img|iframe)[^>]*\s(src|href)=", text)


def test_exported_sizes_stay_small(runs):
    sizes = {name: path.stat().st_size / 1e6 for name, path in runs.items()}
    # measured: UR5 3.1 MB (its meshes, twice with the ghost, gzip-compressed), the fixture 0.93 MB (mostly viewer code)
    assert sizes["ur5"] < 4.0 and sizes["paper_2dof"] < 1.2


def listening_addresses(pid: int) -> set[str]:
    """Local addresses of the TCP sockets process ``pid`` listens on (from /proc)."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except FileNotFoundError:  # closed between the listing and the read: not a listening socket
            continue
        match = re.fullmatch(r"socket:\[(\d+)\]", target)
        if match:
            inodes.add(match.group(1))
    addresses = set()
    for table in ("tcp", "tcp6"):
        for line in Path(f"/proc/{pid}/net/{table}").read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == "0A" and fields[9] in inodes:  # 0A: LISTEN
                host, port = fields[1].split(":")
                addresses.add(f"{'.'.join(str(int(host[i:i + 2], 16)) for i in (6, 4, 2, 0)) if len(host) == 8 else host}:{int(port, 16)}")
    return addresses


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(") ")[1][0]
    except FileNotFoundError:
        return False
    return state != "Z"


def server_of(owner) -> int:
    """The pid of the one child process (the meshcat server) of ``owner``."""
    children = Path(f"/proc/{owner.pid}/task/{owner.pid}/children").read_text().split()
    assert len(children) == 1
    return int(children[0])


def gone_within(pid: int, seconds: float = 10.0) -> bool:
    deadline = time.monotonic() + seconds
    while alive(pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    return not alive(pid)


@pytest.mark.slow
def test_the_live_server_listens_on_loopback_and_the_browser_receives_the_robot(browser, ur5):
    reference = adsmc.Sinusoid(ur5.home, 0.5, 0.25, robot=ur5)
    frames = frames_of(ur5, adsmc.simulate(ur5, adsmc.ComputedTorque(ur5), reference, 1.0))
    with adsmc.viz.Viewer() as viewer:
        pid = viewer.process.pid
        addresses = listening_addresses(pid)
        assert len(addresses) == 2 and all(a.startswith("127.0.0.1:") for a in addresses)  # the web and ZMQ ports
        scene = RobotScene(viewer.visualizer, ur5, ghost=False)
        scene.stage(frames)
        page = browser.new_page(viewport=VIEWPORT)
        page.goto(viewer.url)
        count_vertices = """() => {
            let count = 0;
            viewer.scene_tree.find(["meshcat", "robot"]).object.traverse(node => {
                if (node.isMesh) count += node.geometry.attributes.position.count;
            });
            return count;
        }"""
        page.wait_for_function(f"({count_vertices})() === {scene.vertices}", timeout=60_000)
        wrist = """() => viewer.scene_tree.find(["meshcat", "robot", "visuals", "wrist_3_link_0"]).object.position.toArray()"""
        before = page.evaluate(wrist)
        scene.pose(frames.q[-1])  # a live update reaches the page
        page.wait_for_function(f"({wrist})()[0] !== {before[0]!r}", timeout=10_000)
        page.close()
    assert not alive(pid) and viewer.process.returncode == -signal.SIGTERM  # it stopped when asked, no SIGKILL needed


SHOW_SCRIPT = """
import faulthandler, signal, sys
faulthandler.register(signal.SIGUSR1, all_threads=True)  # its stacks, should a test find it stuck
import adsmc, adsmc.viz
robot = adsmc.load_robot("paper_2dof")
result = adsmc.simulate(robot, adsmc.ComputedTorque(robot), adsmc.Sinusoid(robot.home, 0.5, 0.25, robot=robot), 1.0)
adsmc.viz.show(robot, result, loop=True, wait=sys.argv[1] == "wait")
"""


def start_show(tmp_path, wait: bool = False) -> subprocess.Popen:
    """A process playing a run live (SHOW_SCRIPT), its standard error in ``tmp_path``."""
    with open(tmp_path / "stderr.txt", "w") as stderr:
        return subprocess.Popen([sys.executable, "-c", SHOW_SCRIPT, "wait" if wait else "play"], stdout=subprocess.PIPE,
                                stderr=stderr, text=True)


def exit_code(owner: subprocess.Popen, tmp_path, seconds: float = 30.0) -> int:
    """``owner``'s exit code; if it is still running after ``seconds``, the test fails with
    its threads' stacks."""
    try:
        return owner.wait(seconds)
    except subprocess.TimeoutExpired:
        owner.send_signal(signal.SIGUSR1)
        time.sleep(2)
        owner.kill()
        owner.wait()
        pytest.fail(f"still running {seconds:g} s after it was asked to stop:\n{(tmp_path / 'stderr.txt').read_text()}")


@pytest.mark.slow
@pytest.mark.parametrize("wait", [False, True], ids=["playing", "waiting for a browser"])
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT, signal.SIGKILL])
def test_no_server_outlives_the_process_that_started_it(signum, wait, tmp_path):
    owner = start_show(tmp_path, wait)
    try:
        line = owner.stdout.readline()
        assert line.startswith("adsmc viewer: http://127.0.0.1:")
        if wait:  # it says what it is waiting for
            assert owner.stdout.readline() == "adsmc viewer: waiting for a browser to open that page\n"
        server = server_of(owner)
        assert alive(server)
        owner.send_signal(signum)
        # Ctrl-C ends the playback and show returns normally; SIGTERM exits as SIGTERM asks
        assert exit_code(owner, tmp_path) == {signal.SIGTERM: 128 + signal.SIGTERM, signal.SIGINT: 0,
                                              signal.SIGKILL: -signal.SIGKILL}[signum]
        assert gone_within(server)
    finally:
        owner.kill()
        owner.wait()


def test_a_robot_without_geometry_or_of_another_size_is_refused(ur5, fixture_robot, tmp_path):
    paper = adsmc.PaperTwoDof()
    result = adsmc.simulate(paper, adsmc.ComputedTorque(paper), adsmc.Sinusoid([0, 0], 0.1, 0.5), 0.1)
    with pytest.raises(adsmc.InputError, match="must be an adsmc RobotDynamics .* got PaperTwoDof"):
        adsmc.viz.export_html(paper, result, tmp_path / "x.html")
    with pytest.raises(adsmc.InputError, match="the result has 2 coordinates per sample, robot 'ur5' has nq = 6"):
        adsmc.viz.export_html(ur5, result, tmp_path / "x.html")
    with pytest.raises(adsmc.InputError, match="fps must be a number in"):
        adsmc.viz.export_html(fixture_robot, result, tmp_path / "x.html", fps=0)
    with pytest.raises(adsmc.OutputError, match="No such file or directory"):
        adsmc.viz.export_html(fixture_robot, result, tmp_path / "missing" / "x.html")
    assert not list(tmp_path.iterdir())


def test_run_writes_one_page_per_controller(tmp_path):
    result = run_cli("run", "paper_2dof", "--duration", "0.5", "--controller", "all", "--html", tmp_path / "arm.html")
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm_adsmc.html", "arm_ctc.html", "arm_smc.html"]
    assert "<title>ClassicSMC on paper_2dof</title>" in (tmp_path / "arm_smc.html").read_text()


@pytest.mark.slow
def test_run_view_serves_the_robot_live_until_sigterm(browser):
    command = [sys.executable, "-m", "adsmc.cli", "run", "paper_2dof", "--duration", "1", "--controller", "adsmc", "--view"]
    owner = subprocess.Popen(command, stdout=subprocess.PIPE, text=True)
    try:
        lines = iter(owner.stdout.readline, "")
        url = next(line for line in lines if line.startswith("adsmc viewer: ")).split()[2]
        server = server_of(owner)
        page = browser.new_page(viewport=VIEWPORT)
        page.goto(url)
        # the fixture is all primitives: one mesh per visual, robot and ghost
        page.wait_for_function("""() => {
            let meshes = 0;
            viewer.scene_tree.find(["meshcat", "robot"]).object.traverse(node => { if (node.isMesh) meshes += 1; });
            return meshes === 7;
        }""", timeout=60_000)
        places = """() => {
            const places = [];
            viewer.scene_tree.find(["meshcat", "robot"]).object.traverse(node => {
                if (node.isMesh) places.push(...node.getWorldPosition(node.position.clone()).toArray());
            });
            return JSON.stringify(places);
        }"""
        first = page.evaluate(places)
        for _ in range(3):  # the playback runs on after the browser connected: the robot moves
            page.wait_for_function(f"({places})() !== {first!r}", timeout=10_000)
            first = page.evaluate(places)
        page.close()
        owner.send_signal(signal.SIGTERM)
        assert owner.wait(30) == 128 + signal.SIGTERM
        assert gone_within(server)
    finally:
        owner.kill()
        owner.wait()


@pytest.mark.slow
def test_a_server_that_dies_during_playback_is_an_error_not_a_hang(tmp_path):
    owner = start_show(tmp_path)
    try:
        assert owner.stdout.readline().startswith("adsmc viewer: ")
        os.kill(server_of(owner), signal.SIGKILL)
        assert exit_code(owner, tmp_path, 60) == 1
        assert (tmp_path / "stderr.txt").read_text().strip().splitlines()[-1] == (
            "adsmc.viz.live.ViewerError: the meshcat server stopped answering (no reply within 10 s)")
    finally:
        owner.kill()
        owner.wait()
