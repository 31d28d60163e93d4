"""The meshcat server process of :mod:`adsmc.viz.live`: meshcat's own ZMQ-to-websocket
bridge, with both of its ports bound to 127.0.0.1 (meshcat 0.3.2 listens on every
interface for its web port).

Run as ``python -m adsmc.viz.server``: prints ``zmq_url=...`` and ``web_url=...``, serves
until SIGTERM or SIGINT, and exits by itself when its standard input closes, i.e. when the
process that started it has gone, however it went (even SIGKILL): no orphan server. It
holds nothing to save, so it ends at once: the signals keep their default action, which
needs no event loop (meshcat's loop, once it has served a ZMQ request, no longer ran a
stop callback given to it from a signal handler).
"""

from __future__ import annotations

import os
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
