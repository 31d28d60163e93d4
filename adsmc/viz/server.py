"""The meshcat server process of :mod:`adsmc.viz.live`: meshcat's own ZMQ-to-websocket
bridge, with both of its ports bound to 127.0.0.1 (meshcat 0.3.2 listens on every
interface for its web port), serving meshcat's page with :data:`OVERLAY_JS` added (the
offline page of :mod:`adsmc.viz.html` runs the same script).

Run as ``python -m adsmc.viz.server``: prints ``zmq_url=...`` and ``web_url=...``, serves
until SIGTERM or SIGINT, and exits by itself when its standard input closes, i.e. when the
process that started it has gone, however it went (even SIGKILL): no orphan server. It
holds nothing to save, so it ends at once: the signals keep their default action, which
needs no event loop (meshcat's loop, once it has served a ZMQ request, no longer ran a
stop callback given to it from a signal handler).
"""

from __future__ import annotations

import os
import re
import signal
import sys
import threading
from pathlib import Path

import tornado.web
from meshcat.servers.zmqserver import VIEWER_HTML, VIEWER_ROOT, StaticFileHandlerNoCache, WebSocketHandler, ZMQWebSocketBridge

HOST = "127.0.0.1"

#: The script both pages run beside meshcat's viewer (``window.viewer``), once per frame,
#: reading what the scene (:meth:`adsmc.viz.scene.RobotScene.stage`) put on its nodes:
#:
#: - the legend the ``/Legend`` node's ``legend`` describes (the controller, one entry per
#:   thing drawn with its colours), with the time (the animation's, else the node's
#:   ``time``), in the page's bottom-left corner while that node is visible;
#: - the orbit controls' target, the camera's ``orbit_target`` (three.js's world, y-up):
#:   meshcat's controls look at the world origin and its API cannot move them;
#: - a zoom that keeps the fitted view whole in a page narrower than the camera's
#:   ``fitted_aspect``: three.js divides the view's tangents by ``zoom``, so ``zoom =
#:   aspect / fitted`` keeps the fitted width exactly.
OVERLAY_JS = """
(function () {
  var box = document.createElement("div"), built = null, time = null, aimed = null;
  box.id = "adsmc-legend";
  box.style.cssText = "position: absolute; left: 6px; bottom: 6px; display: none; flex-wrap: wrap; align-items: center;" +
    " gap: 4px 10px; max-width: calc(100vw - 24px); padding: 3px 7px; font: 12px/16px sans-serif; color: #222;" +
    " background: rgba(255, 255, 255, 0.85); border: 1px solid #ccc; border-radius: 3px; pointer-events: none;";
  document.body.appendChild(box);
  function item(entry) {
    var span = document.createElement("span");
    span.className = "adsmc-entry";
    entry.colors.forEach(function (color) {
      var swatch = document.createElement("i");
      swatch.style.cssText = "display: inline-block; margin-right: 1px; vertical-align: middle; " + (entry.kind === "line" ?
        "width: 16px; border-top: 2px solid " + color : "width: 10px; height: 10px; background: " + color);
      span.appendChild(swatch);
    });
    span.appendChild(document.createTextNode(" " + entry.label));
    return span;
  }
  function build(data) {
    box.textContent = "";
    var title = document.createElement("b");
    title.textContent = data.controller;
    time = document.createElement("span");
    box.append(title, time);
    data.entries.forEach(function (entry) { box.appendChild(item(entry)); });
    built = data;
  }
  function update() {
    requestAnimationFrame(update);
    var viewer = window.viewer;
    if (!viewer) return;
    var camera = viewer.camera, zoom = camera.fitted_aspect ? Math.min(1, camera.aspect / camera.fitted_aspect) : camera.zoom;
    if (camera.orbit_target && camera.orbit_target !== aimed) {
      aimed = camera.orbit_target;
      viewer.controls.target.fromArray(aimed);
      viewer.set_dirty();
    }
    if (zoom !== camera.zoom) {
      camera.zoom = zoom;
      viewer.set_dirty();
    }
    var node = viewer.scene_tree.children.Legend;
    if (node && node.object.legend && node.object.legend !== built) build(node.object.legend);
    box.style.display = built && node.object.visible ? "flex" : "none";
    if (built) {
      var animator = viewer.animator, t = animator.actions.length ? animator.time : node.object.time || 0;
      time.textContent = "t = " + t.toFixed(2) + " s";
    }
  }
  update();
})();
"""


class _LoopbackApplication(tornado.web.Application):
    def listen(self, port, address=None, **kwargs):
        return super().listen(port, address=HOST, **kwargs)


class _PageHandler(tornado.web.RequestHandler):
    """meshcat's page with :data:`OVERLAY_JS` after its viewer."""

    def get(self):
        viewer_page = (Path(VIEWER_ROOT) / VIEWER_HTML).read_text(encoding="utf-8")
        self.set_header("Cache-Control", "no-store")
        self.write(viewer_page.replace("</body>", f"<script>{OVERLAY_JS}</script>\n</body>", 1))


class LoopbackBridge(ZMQWebSocketBridge):
    """meshcat's bridge serving its web page, with :data:`OVERLAY_JS`, on 127.0.0.1 only
    (its ZMQ socket binds to ``host``, 127.0.0.1 by default)."""

    def make_app(self):  # meshcat's routes, on the loopback application
        return _LoopbackApplication([
            (rf"/static/(?:{re.escape(VIEWER_HTML)})?", _PageHandler),
            (r"/static/(.*)", StaticFileHandlerNoCache, {"path": VIEWER_ROOT, "default_filename": VIEWER_HTML}),
            (r"/", WebSocketHandler, {"bridge": self}),
        ])

    def wait_for_websockets(self):
        """Answer ``wait`` once a browser is connected, through the ZMQStream that reads
        the requests. meshcat answers on the bare socket from this timer, outside the
        stream, and the stream then left the next requests unread: ``adsmc run --view``
        never moved the robot and failed after 10 s without a reply."""
        if self.websocket_pool:
            self.zmq_stream.send(b"ok")
        else:
            self.ioloop.call_later(0.1, self.wait_for_websockets)


def main() -> None:
    bridge = LoopbackBridge(host=HOST)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # like SIGTERM: the end of the process, no KeyboardInterrupt

    def watch_parent():
        sys.stdin.buffer.read()  # returns at EOF: the parent closed the pipe or died
        os._exit(0)

    threading.Thread(target=watch_parent, daemon=True).start()
    bridge.run()


if __name__ == "__main__":
    main()
