"""Meshcat playback (adsmc.viz) in a real headless Chromium: the exported page draws the
robot, moves it, renders the same twice and fetches nothing; the camera frames the motion
(where the robot's pixels fall), the legend says what is drawn in the colours drawn, the
ghost takes its options and never z-fights; the live server listens on 127.0.0.1 only, a
connected browser receives the robot framed, and no server outlives its owner.

Run as a script, it writes the README's screenshot, docs/figures/viewer_paper_2dof.png."""

import contextlib
import io
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import meshcat
import numpy as np
import pytest
from PIL import Image

import adsmc
import adsmc.viz
from adsmc.viz.scene import FILL, FIT_ASPECT, FOV, VIEW, Recorder, RobotScene, framing, frames_of

from conftest import run_cli

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (CI installs Debian's chromium)")

# software WebGL in headless Chromium (--use-gl=swiftshader renders blank), no background network
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-quic",
                 "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync"]
VIEWPORT = {"width": 800, "height": 600}
#: a pixel differs when one of its channels differs by more than this (of 255)
PIXEL_TOLERANCE = 30


@contextlib.contextmanager
def headless_chromium():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield browser
        browser.close()


@pytest.fixture(scope="module")
def browser():
    with headless_chromium() as browser:
        yield browser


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
    # measured: UR5 robot against blank 3.6 %, the fixture 8.5 %; poses at 0 s and 1 s differ in 6.1 % and 7.2 %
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


#: show only some of robot, ghost and paths; the legend hidden (its time changes with a seek)
SHOW = """(shown) => {
    for (const name of ["robot", "reference", "paths"]) viewer.scene_tree.find(["meshcat", name]).object.visible = shown.includes(name);
    document.getElementById("adsmc-legend").style.visibility = "hidden";
    viewer.set_dirty();
}"""
SEEK = "(t) => { viewer.animator.seek(t); viewer.animator.display_progress(t); viewer.set_dirty(); }"
TWO_FRAMES = "() => new Promise(done => requestAnimationFrame(() => requestAnimationFrame(done)))"
RECT = "(selector) => { const r = document.querySelector(selector).getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; }"
#: what the page draws, in three.js: each material's colour and opacity under robot, reference and paths
DRAWN_COLORS = """() => Object.fromEntries(["robot", "reference", "paths"].map(name => {
    const found = [];
    viewer.scene_tree.find(["meshcat", name]).object.traverse(node => {
        if (node.material) found.push([node.parent.name, "#" + node.material.color.getHexString(), node.material.opacity]);
    });
    return [name, found];
}))"""
#: what the legend shows: each entry's label and the CSS colours of its swatches
LEGEND_COLORS = """() => [...document.querySelectorAll("#adsmc-legend .adsmc-entry")].map(entry => [entry.textContent.trim(),
    [...entry.querySelectorAll("i")].map(i => { const s = getComputedStyle(i); return s.height === "0px" ? s.borderTopColor : s.backgroundColor; })])"""


def drawn(page, shown=("robot", "reference", "paths")) -> np.ndarray:
    """A screenshot of ``page`` with only ``shown`` of the robot, the ghost and the paths
    (and no legend)."""
    page.evaluate(SHOW, list(shown))
    page.evaluate(TWO_FRAMES)
    return screenshot(page)


def pixel_box(images, blank) -> np.ndarray:
    """The box (left, top, right, bottom, as fractions of the frame) of the pixels where any
    of ``images`` differs from ``blank``."""
    mask = np.any([np.abs(image.astype(int) - blank.astype(int)).max(axis=-1) > PIXEL_TOLERANCE for image in images], axis=0)
    rows, columns = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    height, width = mask.shape
    return np.array([columns[0] / width, rows[0] / height, (columns[-1] + 1) / width, (rows[-1] + 1) / height])


def assert_framed(page, motion: np.ndarray, robot: np.ndarray) -> None:
    """The ``motion``'s box (robot, ghost and paths over the run) is inside the frame with
    a margin, below meshcat's controls bar, above the legend, centred, and spans most of
    the frame's height or width; the ``robot``'s box alone a good part of it."""
    size = np.array([VIEWPORT["width"], VIEWPORT["height"]] * 2)
    bar, legend = (np.array(page.evaluate(RECT, selector)) / size for selector in (".dg.main .close-button", "#adsmc-legend"))
    left, top, right, bottom = motion
    assert min(left, top, 1 - right, 1 - bottom) > 0.04
    assert top > bar[3] and bottom < legend[1]  # nothing under the controls bar or the legend
    assert abs((left + right) / 2 - 0.5) < 0.05 and abs((top + bottom) / 2 - 0.5) < 0.05
    assert max(right - left, bottom - top) > 0.6
    assert max(robot[2] - robot[0], robot[3] - robot[1]) > 0.25


def assert_legend_colors_are_drawn(page) -> None:
    """Each legend swatch has the colour the page draws its thing in."""
    materials, legend = page.evaluate(DRAWN_COLORS), dict(page.evaluate(LEGEND_COLORS))
    rgb = {key: [f"#{int(a):02x}{int(b):02x}{int(c):02x}" for a, b, c in (re.findall(r"[\d.]+", color)[:3] for color in colors)]
           for key, colors in legend.items()}
    assert set(rgb["robot"]) == {color for _, color, _ in materials["robot"]}
    assert {(color, opacity) for _, color, opacity in materials["reference"]} == {
        (rgb["reference (ghost)"][0], float(re.findall(r"[\d.]+", legend["reference (ghost)"][0])[3]))}
    paths = {name: color for name, color, _ in materials["paths"]}
    assert [rgb["actual path"][0], rgb["reference path"][0]] == [paths["end_effector"], paths["reference"]]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ur5", "paper_2dof"])
def test_the_exported_page_frames_the_motion_and_says_what_it_draws(browser, runs, name):
    page = open_page(browser, runs[name], 1.0)
    robot = drawn(page, ["robot"])
    legend = page.evaluate("() => document.getElementById('adsmc-legend').textContent")
    moving = [drawn(page)]
    for t in (0.0, 2.0, 3.0):
        page.evaluate(SEEK, t)
        moving.append(drawn(page))
    blank = drawn(page, [])
    assert_framed(page, pixel_box(moving, blank), pixel_box([robot], blank))
    assert legend.startswith("ComputedTorquet = 1.00 s") and legend.endswith("robot reference (ghost) actual path reference path")
    assert_legend_colors_are_drawn(page)
    page.set_viewport_size({"width": 360, "height": 600})  # a page narrower than the camera was fitted for: zoomed out
    left, _, right, _ = pixel_box([drawn(page)], drawn(page, []))
    assert left > 0.04 and right < 0.96
    page.close()


def fake_run(robot, q, q_d) -> SimpleNamespace:
    """A run of one held pose: the robot at ``q``, the reference at ``q_d``, for 1 s."""
    return SimpleNamespace(t=np.array([0.0, 1.0]), q=np.array([q, q], float), q_d=np.array([q_d, q_d], float), controller="test")


GREEN = (0.0, 1.0, 0.0)


def green_fraction(image: np.ndarray) -> float:
    """Fraction of green pixels (meshcat's own y axis, a thin line, has 0.04 %)."""
    image = image.astype(int)
    return float((image[..., 1] - np.maximum(image[..., 0], image[..., 2]) > 50).mean())


@pytest.mark.slow
def test_the_ghost_takes_its_options_and_never_z_fights_with_the_robot(browser, fixture_robot, tmp_path):
    q = fixture_robot.home + 0.3
    apart, coincident = fake_run(fixture_robot, q, q + 0.5), fake_run(fixture_robot, q, q)
    greens, other = {}, {}
    for opacity in (0.3, 0.9):
        page = open_page(browser, adsmc.viz.export_html(fixture_robot, apart, tmp_path / f"{opacity}.html", ghost_color=GREEN,
                                                       ghost_opacity=opacity), 0.0)
        with_ghost, without = drawn(page), drawn(page, ["robot", "paths"])
        ghost = with_ghost[np.abs(with_ghost.astype(int) - without).max(axis=-1) > PIXEL_TOLERANCE].astype(int)
        greens[opacity], other[opacity] = green_fraction(with_ghost), np.maximum(ghost[:, 0], ghost[:, 2]).mean()
        assert green_fraction(without) < 0.001
        page.close()
    page = open_page(browser, adsmc.viz.export_html(fixture_robot, apart, tmp_path / "default.html"), 0.0)
    assert green_fraction(drawn(page)) < 0.001  # the default ghost is blue
    page.close()
    # measured: 2.9 % of the pixels green at either opacity; over the ghost, the brighter of
    # red and blue averages 120 at opacity 0.3 and 10 at 0.9 (of 255)
    assert min(greens.values()) > 0.02
    assert other[0.9] < other[0.3] / 2  # the more opaque ghost lets less of the white behind it through
    # a ghost where the robot is: the robot's surface wins each depth test, whatever the opacity,
    # so the page is the same with the ghost and without, frame after frame (without the
    # ghost's polygon offset, 8.5 % of the pixels changed at opacity 0.3, 18 % at 1)
    for opacity in (0.3, 1.0):
        page = open_page(browser, adsmc.viz.export_html(fixture_robot, coincident, tmp_path / "same.html", ghost_opacity=opacity), 0.0)
        with_ghost, again, without = drawn(page), drawn(page), drawn(page, ["robot", "paths"])
        assert differing(with_ghost, without) == 0.0 and differing(with_ghost, again) == 0.0
        page.close()


def project(points: np.ndarray, target: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """``points`` (N, 3) [m] through a three.js camera at ``target + offset`` looking at
    ``target`` (up z), as normalized device coordinates (N, 2): the page is [-1, 1]^2."""
    back = offset / np.linalg.norm(offset)
    right = np.cross([0.0, 0.0, 1.0], back)
    right /= np.linalg.norm(right)
    relative = points - (target + offset)
    depth = -relative @ back
    assert depth.min() > 0.01  # in front of meshcat's near plane
    tangent = np.tan(np.radians(FOV) / 2)
    return np.column_stack([relative @ right / depth / (tangent * FIT_ASPECT), relative @ np.cross(back, right) / depth / tangent])


@pytest.mark.parametrize("cloud", ["robot", "random", "flat"])
def test_framing_centres_every_point_and_fills_the_page(fixture_robot, rng, cloud):
    if cloud == "robot":
        scene = RobotScene(meshcat.Visualizer(window=Recorder()), fixture_robot)
        q = fixture_robot.home + rng.uniform(-1, 1, (50, 2))
        points = np.concatenate(scene.sweep(q))
    else:
        points = rng.normal([0.3, -0.2, 0.5], [0.4, 0.1, 1.5 if cloud == "random" else 0.0], (500, 3))
    ndc = project(points, *framing(points))
    assert np.abs(ndc).max() == pytest.approx(FILL, abs=1e-9)  # spans FILL of the binding side, no more
    assert np.abs(ndc.max(axis=0) + ndc.min(axis=0)).max() < 1e-9  # centred both ways


def recorded_scene(robot, **options) -> tuple:
    """A scene staged for a 1 s run of ``robot`` into a Recorder, the run's frames, and
    the scene's commands by (type, path, property)."""
    recorder = Recorder()
    scene = RobotScene(meshcat.Visualizer(window=recorder), robot, **options)
    reference = adsmc.Sinusoid(robot.home, 0.5, 0.25, robot=robot)
    frames = frames_of(robot, adsmc.simulate(robot, adsmc.ComputedTorque(robot), reference, 1.0))
    scene.stage(frames)
    return scene, frames, {(c["type"], c["path"], c.get("property")): c for c in recorder.commands}


def materials(commands: dict, root: str) -> list:
    """The material of each mesh set under ``root``."""
    return [c["object"]["materials"][0] for (kind, path, _), c in commands.items() if kind == "set_object" and path.startswith(root)]


def test_the_scene_sends_the_camera_the_legend_and_the_ghost_material(fixture_robot):
    scene, frames, commands = recorded_scene(fixture_robot, ghost_color=[1, 0.5, 0], ghost_opacity=0.6)
    camera = "/Cameras/default/rotated/<object>"
    position, target = (np.array(commands[("set_property", camera, key)]["value"]) for key in ("position", "orbit_target"))
    assert commands[("set_property", camera, "fitted_aspect")]["value"] == FIT_ASPECT
    position, target = (np.array([x, -minus_y, z]) for x, z, minus_y in (position, target))  # three.js y-up to z-up
    assert np.cross(position - target, VIEW) == pytest.approx(np.zeros(3), abs=1e-12)  # from the front right, above
    (run, robot), (reference, ghost) = scene.sweep(frames.q), scene.sweep(frames.q_d)
    assert np.abs(project(np.concatenate([run, robot, reference, ghost]), target, position - target)).max() == pytest.approx(FILL)
    legend = commands[("set_property", "/Legend", "legend")]["value"]
    assert legend["controller"] == "ComputedTorque"
    assert [(e["label"], e["colors"]) for e in legend["entries"]] == [
        ("robot", ["#8c9199", "#333338", "#2666cc", "#f27f19"]), ("reference (ghost)", ["rgba(255, 127, 0, 0.6)"]),
        ("actual path", ["#d62728"]), ("reference path", ["#3366cc"])]
    ghost_materials = materials(commands, "/meshcat/reference")
    assert {(m["color"], m["opacity"], m["transparent"], m["polygonOffset"]) for m in ghost_materials} == {(0xFF7F00, 0.6, True, True)}
    assert not any("polygonOffset" in m for m in materials(commands, "/meshcat/robot"))  # only the ghost gives way


@pytest.mark.parametrize("options, message", [
    ({"ghost_color": [1, 0]}, r"ghost_color must be a list of 3 numbers in \[0, 1\], got \[1, 0\]"),
    ({"ghost_color": (0, 2, 0)}, r"ghost_color must be a list of 3 numbers in \[0, 1\], got \(0, 2, 0\)"),
    ({"ghost_color": "blue"}, r"ghost_color must be a list of 3 numbers in \[0, 1\], got 'blue'"),
    ({"ghost_opacity": 0}, r"ghost_opacity must be a number in \(0, 1\], got 0"),
    ({"ghost_opacity": True}, r"ghost_opacity must be a number in \(0, 1\], got True"),
])
def test_bad_ghost_options_are_refused(fixture_robot, tmp_path, options, message):
    result = fake_run(fixture_robot, fixture_robot.home, fixture_robot.home)
    with pytest.raises(adsmc.InputError, match=message):
        adsmc.viz.export_html(fixture_robot, result, tmp_path / "x.html", **options)
    with pytest.raises(adsmc.InputError, match=message):  # before a server starts
        adsmc.viz.show(fixture_robot, result, **options)
    assert not list(tmp_path.iterdir())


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


@pytest.mark.slow
def test_the_live_page_frames_the_motion_and_says_what_it_draws(browser, fixture_robot):
    reference = adsmc.Sinusoid(fixture_robot.home, 0.5, 0.25, robot=fixture_robot)
    frames = frames_of(fixture_robot, adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot), reference, 4.0))
    with adsmc.viz.Viewer() as viewer:
        scene = RobotScene(viewer.visualizer, fixture_robot)
        scene.stage(frames)
        page = browser.new_page(viewport=VIEWPORT)
        page.goto(viewer.url)
        legend = "() => (document.getElementById('adsmc-legend') || {}).textContent"
        page.wait_for_function(f"({legend})() === 'ADSMCt = 0.00 s robot reference (ghost) actual path reference path'")
        scene.show_time(1.5)  # the playback says the time it shows
        page.wait_for_function(f"({legend})().startsWith('ADSMCt = 1.50 s')", timeout=10_000)
        robot, moving = drawn(page, ["robot"]), []
        tip = "() => JSON.stringify(viewer.scene_tree.find(['meshcat', 'robot', 'visuals', 'link2_2']).object.matrix.elements)"
        for i in np.searchsorted(frames.t, [1.0, 2.0, 3.0]):  # the poses playback sends
            before = page.evaluate(tip)
            scene.pose(frames.q[i], frames.q_d[i])
            page.wait_for_function(f"({tip})() !== {before!r}", timeout=10_000)
            moving.append(drawn(page))
        assert_framed(page, pixel_box(moving, blank := drawn(page, [])), pixel_box([robot], blank))
        assert_legend_colors_are_drawn(page)
        page.close()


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
            page.wait_for_function(f"({places})() !== {first!r}", timeout=30_000)  # a loaded machine lags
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


FIGURE = Path(__file__).resolve().parents[1] / "docs" / "figures" / "viewer_paper_2dof.png"


def write_figure(path: Path = FIGURE) -> None:
    """The README's screenshot of the offline page: the paper's arm under ClassicSMC, 0.3 s
    after a start 0.6 and 0.7 rad off the reference (the ghost apart, both paths seen)."""
    robot = adsmc.load_robot("paper_2dof")
    reference = adsmc.Sinusoid(robot.home, 0.5, 0.25, robot=robot)
    result = adsmc.simulate(robot, adsmc.ClassicSMC(robot), reference, 4.0, q0=robot.home + np.array([-0.6, 0.7]))
    with tempfile.TemporaryDirectory() as folder, headless_chromium() as browser:
        page = open_page(browser, adsmc.viz.export_html(robot, result, Path(folder) / "viewer.html"), 0.3)
        Image.fromarray(screenshot(page)).save(path, optimize=True)


if __name__ == "__main__":
    write_figure()
    print(f"wrote {FIGURE} ({FIGURE.stat().st_size / 1e3:.0f} kB)")
