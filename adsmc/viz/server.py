"""The meshcat server process of :mod:`adsmc.viz.live`: meshcat's own ZMQ-to-websocket
bridge, with both of its ports bound to 127.0.0.1 (meshcat 0.3.2 listens on every
interface for its web port).

Run as ``python -m adsmc.viz.server``: prints ``zmq_url=...`` and ``web_url=...``, serves
until SIGTERM or SIGINT, and exits by itself when its standard input closes, i.e. when the
process that started it has gone, however it went (even SIGKILL): no orphan server.
"""

from __future__ import annotations

import signal
import sys
import threading

import tornado.web
from meshcat.servers.zmqserver import VIEWER_HTML, VIEWER_ROOT, StaticFileHandlerNoCache, WebSocketHandler, ZMQWebSocketBridge

HOST = "127.0.0.1"


class _LoopbackApplication(tornado.web.Application):
    def listen(self, port, address=None, **kwargs):
        return super().listen(port, address=HOST, **kwargs)


class LoopbackBridge(ZMQWebSocketBridge):
    """meshcat's bridge serving its web page on 127.0.0.1 only (its ZMQ socket binds to
    ``host``, 127.0.0.1 by default)."""

    def make_app(self):  # meshcat's routes, on the loopback application
        return _LoopbackApplication([
            (r"/static/(.*)", StaticFileHandlerNoCache, {"path": VIEWER_ROOT, "default_filename": VIEWER_HTML}),
            (r"/", WebSocketHandler, {"bridge": self}),
        ])


def main() -> None:
    bridge = LoopbackBridge(host=HOST)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)

    def stop(*_):
        bridge.ioloop.add_callback(bridge.ioloop.stop)

    def watch_parent():
        sys.stdin.buffer.read()  # returns at EOF: the parent closed the pipe or died
        stop()

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    threading.Thread(target=watch_parent, daemon=True).start()
    bridge.run()


if __name__ == "__main__":
    main()
