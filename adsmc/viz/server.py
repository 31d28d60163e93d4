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

Any local process can reach both ports, so neither trusts what arrives. meshcat's REP
socket answers one request at a time: a request it left unanswered (its handler raised on
bytes that are not UTF-8, or it waits for a browser, ``wait`` and ``capture_image``) kept
every other peer's requests unread, and the owner's next command timed out. Here a ROUTER
socket answers each peer on its own, every malformed request gets a one-line ``error: ...``
reply, a request that waits for a browser holds only its sender, and a message above
:data:`MAX_MESSAGE_SIZE` disconnects its sender unread. Standard output, which the owner
stops reading after the two URLs, goes to standard error from then on: meshcat printed each
malformed browser message there, and a full pipe blocked the server.
"""

from __future__ import annotations

import base64
import collections
import contextlib
import json
import os
import re
import signal
import sys
import threading
from pathlib import Path
from typing import Callable

import tornado.web
import tornado.websocket
import umsgpack
import zmq
from meshcat.servers.zmqserver import MESHCAT_COMMANDS, VIEWER_HTML, VIEWER_ROOT, StaticFileHandlerNoCache, ZMQWebSocketBridge
from zmq.eventloop.zmqstream import ZMQStream

HOST = "127.0.0.1"
#: the longest refusal a reply says, in characters (what it echoes of a request is cut)
REPLY_LENGTH = 500


def _error_reply(reason: str) -> bytes:
    """The reply refusing a request for ``reason``, at most :data:`REPLY_LENGTH` characters of it."""
    return ("error: " + (reason if len(reason) <= REPLY_LENGTH else f"{reason[:REPLY_LENGTH]}... ({len(reason)} "
                         "characters)")).encode()


#: the largest ZMQ message read, in bytes: 500 times the largest scene command adsmc sends
#: (a 0.5 MB mesh of UR5); a peer that announces a larger one is disconnected unread
MAX_MESSAGE_SIZE = 256 * 2**20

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


class _BrowserSocket(tornado.websocket.WebSocketHandler):
    """The websocket of one page: it receives the scene and every later command, and sends
    back the images it captures (:meth:`LoopbackBridge.captured`). meshcat's handler
    printed a malformed message and raised, which closed the socket."""

    def initialize(self, bridge: "LoopbackBridge") -> None:
        self.bridge = bridge

    def open(self):
        self.bridge.connected(self)

    def on_message(self, message):
        self.bridge.captured(message)

    def on_close(self):
        self.bridge.websocket_pool.discard(self)


class _Peer:
    """The sender of one request on the ROUTER socket: :meth:`send` answers it once,
    behind the envelope (routing id, REQ's empty delimiter) the request came with, through
    the ZMQStream that reads the requests (meshcat answered ``wait`` on the bare socket,
    outside the stream, and the stream then left the next requests unread)."""

    def __init__(self, stream: ZMQStream, envelope: list[bytes]):
        self.stream, self.envelope, self.answered = stream, envelope, False

    def send(self, reply: bytes) -> None:
        if not self.answered:
            self.answered = True
            self.stream.send_multipart([*self.envelope, reply])


def refusal(request: list[bytes]) -> str | None:
    """Why meshcat's handler cannot take ``request`` (command, then its frames), or None.

    A scene command (:data:`meshcat.servers.zmqserver.MESHCAT_COMMANDS`) or
    ``capture_image`` is three frames: the command, a UTF-8 path and the msgpack map of
    that command (its ``type``, and a scene command's ``path``), which the browsers decode:
    meshcat forwarded any bytes, and stored them for every page opened later.
    """
    if not request:
        return "an empty request"
    try:
        command = request[0].decode()
    except UnicodeDecodeError:
        return "the command is not UTF-8"
    if command not in (*MESHCAT_COMMANDS, "capture_image"):
        return None  # meshcat answers "url", "get_scene" and an unknown command; "wait" is ours
    if len(request) != 3:
        return f"{command} takes 3 frames (command, path, data), not {len(request)}"
    try:
        path = request[1].decode()
    except UnicodeDecodeError:
        return f"the path of {command} is not UTF-8"
    try:
        data = umsgpack.unpackb(request[2])
    except (umsgpack.UnpackException, RecursionError):
        return f"the data of {command} is not msgpack"
    if not isinstance(data, dict) or data.get("type") != command or (command != "capture_image" and data.get("path") != path):
        return f"the data of {command} is not a {command} command of its path"
    return None


class LoopbackBridge(ZMQWebSocketBridge):
    """meshcat's bridge serving its web page, with :data:`OVERLAY_JS`, on 127.0.0.1 only
    (its ZMQ socket binds to ``host``, 127.0.0.1 by default), answering every peer on its
    own (see the module's docstring)."""

    def __init__(self, **kwargs):
        self.waiting: list[Callable[[], None]] = []  # what waits for a browser, in order
        self.capturing: collections.deque[_Peer] = collections.deque()  # capture_image sent to the browsers, oldest first
        super().__init__(**kwargs)

    def make_app(self):  # meshcat's routes, on the loopback application
        return _LoopbackApplication([
            (rf"/static/(?:{re.escape(VIEWER_HTML)})?", _PageHandler),
            (r"/static/(.*)", StaticFileHandlerNoCache, {"path": VIEWER_ROOT, "default_filename": VIEWER_HTML}),
            (r"/", _BrowserSocket, {"bridge": self}),
        ])

    def setup_zmq(self, url):
        """A ROUTER socket where meshcat binds a REP one: REQ clients (meshcat's) see no
        difference, and a request left unanswered holds only its sender."""
        zmq_socket = self.context.socket(zmq.ROUTER)
        zmq_socket.setsockopt(zmq.MAXMSGSIZE, MAX_MESSAGE_SIZE)
        zmq_socket.bind(url)
        zmq_stream = ZMQStream(zmq_socket)
        zmq_stream.on_recv(self.handle_zmq)
        return zmq_socket, zmq_stream, url

    def handle_zmq(self, frames):
        """Answer one request from the ROUTER socket: a malformed one (:func:`refusal`) or one
        the handler fails on with ``error: ...``, ``wait`` with ``ok`` once a browser is
        connected, ``capture_image`` with the image a browser captures, any other through
        meshcat's handler, which answers at once through ``self.zmq_socket``: here the
        request's sender. A message without a REQ envelope (from no REQ socket, e.g. bytes
        that parsed as ZMTP/1.0) waits for no answer and is dropped."""
        if b"" not in frames[1:]:
            return
        split = frames.index(b"", 1) + 1
        peer, request = _Peer(self.zmq_stream, frames[:split]), frames[split:]
        try:
            if reason := refusal(request):
                peer.send(_error_reply(reason))
            elif request[0] == b"wait":
                self.when_connected(lambda: peer.send(b"ok"))
            elif request[0] == b"capture_image":
                self.when_connected(lambda: self.capture(peer, request))
            else:
                self.zmq_socket = peer
                super().handle_zmq(request)
        except Exception as error:  # a REQ peer waits for its answer: it gets one, whatever failed
            peer.send(_error_reply(f"{type(error).__name__}: {error}"))

    def when_connected(self, action: Callable[[], None]) -> None:
        """Run ``action`` now if a browser is connected, else once one connects."""
        if self.websocket_pool:
            action()
        else:
            self.waiting.append(action)

    def connected(self, websocket: _BrowserSocket) -> None:
        """A page opened its websocket: send it the scene, then run what waited for it."""
        self.websocket_pool.add(websocket)
        self.send_scene(websocket)
        waiting, self.waiting = self.waiting, []
        for action in waiting:
            action()

    def capture(self, peer: _Peer, request: list[bytes]) -> None:
        """Ask the browsers for an image, for ``peer``."""
        self.capturing.append(peer)
        self.forward_to_websockets(request)

    def captured(self, message) -> None:
        """Answer the oldest ``capture_image`` with a browser's image (meshcat's JSON
        ``{"data": "<data URL>"}``); anything else from a page is dropped."""
        try:
            image = base64.b64decode(json.loads(message)["data"].split(",", 1)[1], validate=True)
        except (ValueError, LookupError, TypeError, AttributeError, RecursionError):
            return
        if self.capturing:
            self.capturing.popleft().send(image)

    def forward_to_websockets(self, frames):
        """Send a command's data to every browser but one whose websocket is closing
        (meshcat's raised there, before it answered the request)."""
        for websocket in list(self.websocket_pool):
            with contextlib.suppress(tornado.websocket.WebSocketClosedError):
                websocket.write_message(frames[2], binary=True)


def main() -> None:
    bridge = LoopbackBridge(host=HOST)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())  # the owner has read what it reads: see the module's docstring
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # like SIGTERM: the end of the process, no KeyboardInterrupt

    def watch_parent():
        sys.stdin.buffer.read()  # returns at EOF: the parent closed the pipe or died
        os._exit(0)

    threading.Thread(target=watch_parent, daemon=True).start()
    bridge.run()


if __name__ == "__main__":
    main()
