"""One self-contained offline HTML file of a run: meshcat's viewer code and the scene's
commands inlined (each command msgpack-packed, gzip-compressed and base64-encoded; the
browser inflates them locally with ``DecompressionStream``), no network fetch.

The page replays the commands one per browser tick, the scene first and the animation
last (meshcat 0.3.2's own ``static_html`` writes the animation before the scene, which
freezes links in mixed poses; one synchronous script for everything hangs headless
screenshots). It opens paused at t = 0 with meshcat's animation controls (play, pause,
reset, a time scrubber, the speed) under "Animations" in the control panel; a link to
``file.html#t=2.5`` opens paused at 2.5 s. Paused, the same file renders the same image
every time. When the last command has run and two frames have been drawn,
``window.adsmcReady`` is true. The page also runs the live page's overlay
(:data:`adsmc.viz.server.OVERLAY_JS`: the legend, and the camera kept whole in a narrow
page).
"""

from __future__ import annotations

import base64
import gzip
import html
import json
import math
from pathlib import Path

import meshcat
import umsgpack

from ..checks import text
from ..io import check_outputs, write_atomic
from ..robots import source_files
from .scene import GHOST_COLOR, GHOST_OPACITY, Recorder, RobotScene, check_flags, frames_of, mesh_files
from .server import OVERLAY_JS

__all__ = ["export_html", "page"]

VIEWER_JS = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"

_PLAYER = """
(function () {
  var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  window.viewer = viewer;
  var commands = JSON.parse(document.getElementById("adsmc-commands").textContent);
  function inflate(text) {  // base64 of gzip of msgpack -> msgpack bytes, decompressed locally
    var raw = atob(text), packed = new Uint8Array(raw.length);
    for (var i = 0; i < raw.length; i++) packed[i] = raw.charCodeAt(i);
    var stream = new Blob([packed]).stream().pipeThrough(new DecompressionStream("gzip"));
    return new Response(stream).arrayBuffer();
  }
  function ready() {
    var match = /[#&]t=([0-9.eE+-]+)/.exec(location.hash);
    if (match && viewer.animator.actions.length) {
      var t = parseFloat(match[1]);
      viewer.animator.play();
      viewer.animator.pause();
      viewer.animator.seek(t);
      viewer.animator.display_progress(t);
    }
    viewer.set_dirty();
    requestAnimationFrame(function () { requestAnimationFrame(function () { window.adsmcReady = true; }); });
  }
  var next = 0;
  function step() {
    if (next === commands.length) return ready();
    inflate(commands[next++]).then(function (buffer) {
      viewer.handle_command_bytearray(new Uint8Array(buffer));
      setTimeout(step, 0);
    });
  }
  step();
})();
"""


def page(commands: list[dict], title: str) -> str:
    """The offline page that replays meshcat ``commands`` (lowered dicts) in order."""
    encoded = [base64.b64encode(gzip.compress(umsgpack.packb(command), mtime=0)).decode("ascii") for command in commands]
    return (
        "<!DOCTYPE html>\n<html>\n<head>\n<meta charset=\"utf-8\">\n"
        f"<title>{html.escape(title)}</title>\n"
        "<style>body { margin: 0; } #meshcat-pane { width: 100vw; height: 100vh; overflow: hidden; }</style>\n"
        "</head>\n<body>\n<div id=\"meshcat-pane\"></div>\n"
        f"<script>\n{VIEWER_JS.read_text(encoding='utf-8')}\n</script>\n"
        f"<script id=\"adsmc-commands\" type=\"application/json\">{json.dumps(encoded)}</script>\n"
        f"<script>{_PLAYER}</script>\n<script>{OVERLAY_JS}</script>\n</body>\n</html>\n"
    )


def export_html(robot, result, path, fps: float = 30.0, ghost: bool = True, end_effector_path: bool = True,
                frame: str | None = None, autoplay: bool = False, loop: bool = True, title: str | None = None,
                ghost_color=GHOST_COLOR, ghost_opacity: float = GHOST_OPACITY) -> Path:
    """Write the run ``result`` of ``robot`` as one offline HTML file at ``path``
    (atomically) and return its path.

    fps : display frames per second; the run is decimated to it (the file stays small).
    ghost : draw the reference as a translucent robot.
    ghost_color, ghost_opacity : its colour (RGB, each in [0, 1]) and opacity (in (0, 1]).
    end_effector_path : draw the paths of ``frame`` (default: the model's last frame) on
        the run (red) and on the reference (blue), and, where the run tracked a
        task-space reference (``result.extras`` has ``frame_target``,
        :mod:`adsmc.sim.cartesian`), its target path (green).
    autoplay : start playing on load (then two renders may differ); default paused at t = 0.
    loop : repeat the animation.
    title : the page's title (default "<controller> on <robot>").

    The camera is fitted to the robot, the ghost and the paths (the target's too) over the
    whole run (:func:`adsmc.viz.scene.framing`); a legend in the page's corner names what
    is drawn, in its colours, with the controller and the time.

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    InputError
        A bad option, a robot without a URDF or of another size than the run, a mesh that
        cannot be read.
    OutputError
        ``path`` cannot be written (checked before the work).
    """
    check_flags(ghost=ghost, end_effector_path=end_effector_path, autoplay=autoplay, loop=loop)
    title = f"{result.controller} on {robot.name}" if title is None else text("title", title)
    frames = frames_of(robot, result, fps)
    check_outputs({"the page": path}, source_files(robot) + mesh_files(robot))
    recorder = Recorder()
    scene = RobotScene(meshcat.Visualizer(window=recorder), robot, ghost=ghost, frame=frame, ghost_color=ghost_color,
                       ghost_opacity=ghost_opacity)
    scene.stage(frames, path=end_effector_path)
    scene.viewer.set_animation(scene.animation(frames), play=autoplay, repetitions=math.inf if loop else 1)
    return write_atomic(path, page(recorder.commands, title))
