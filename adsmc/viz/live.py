"""Live playback: a meshcat server on 127.0.0.1 (:mod:`adsmc.viz.server`), the run's
scene sent to it, and the recorded motion replayed at real-time pace.

The server is a child process that exits when :meth:`Viewer.close` stops it, when this
process returns from :func:`show`, on Ctrl-C and on SIGTERM, and by itself when this
process dies any other way (it watches its standard input): no orphan server. During
playback Ctrl-C and SIGTERM are recorded and end it between two frames, so that no
exception lands inside a meshcat request.

Every command waits :data:`REPLY_TIMEOUT` seconds at most for the server's reply: a
missing reply, and a command the server refuses, are a :class:`ViewerError`, never a raw
zmq exception, and the next command is sent as usual (a late reply is dropped).
"""

from __future__ import annotations

import atexit
import contextlib
import signal
import subprocess
import sys
import tempfile
import threading
import time
import webbrowser

import meshcat
import umsgpack
import zmq
from meshcat.visualizer import ViewerWindow

from ..checks import POSITIVE, number
from ..errors import AdsmcError
from ..interrupts import StopRequest, signals_as_stop, sigterm_as_exit
from .scene import GHOST_COLOR, GHOST_OPACITY, RobotScene, check_flags, check_ghost, frames_of

__all__ = ["Viewer", "ViewerError", "show"]

#: seconds to wait for the server to start, to stop, and to answer one command
START_TIMEOUT, STOP_TIMEOUT, REPLY_TIMEOUT = 30.0, 5.0, 10.0
#: longest wait, in seconds, between two looks at a stop request
STOP_LATENCY = 0.1


class ViewerError(AdsmcError, RuntimeError):
    """The meshcat server could not be started, stopped answering, or refused a command."""


class _Socket(zmq.Socket):
    """A REQ socket whose reply missing after :data:`REPLY_TIMEOUT` seconds is a
    :class:`ViewerError`."""

    def recv(self, *args, **kwargs):
        try:
            return super().recv(*args, **kwargs)
        except zmq.Again:
            raise ViewerError(f"the meshcat server stopped answering (no reply within {REPLY_TIMEOUT:g} s)") from None


class _Window(ViewerWindow):
    """meshcat's client of the server at ``zmq_url``, through a :class:`_Socket` that may
    send again after a missing reply (``REQ_RELAXED``) and drops a late one
    (``REQ_CORRELATE``), and raising the server's refusal of a command (meshcat's drops
    the reply)."""

    def __init__(self, zmq_url: str):
        super().__init__(zmq_url, start_server=False, server_args=[])

    def connect_zmq(self):
        self.zmq_socket = _Socket(self.context, zmq.REQ)
        for option, value in ((zmq.RCVTIMEO, int(1000 * REPLY_TIMEOUT)), (zmq.LINGER, 0), (zmq.REQ_RELAXED, 1),
                              (zmq.REQ_CORRELATE, 1)):
            self.zmq_socket.setsockopt(option, value)
        self.zmq_socket.connect(self.zmq_url)

    def send(self, command):
        data = command.lower()
        self.zmq_socket.send_multipart([data["type"].encode(), data["path"].encode(), umsgpack.packb(data)])
        reply = self.zmq_socket.recv()
        if reply != b"ok":
            raise ViewerError(f"the meshcat server refused {data['type']} {data['path']!r}: {reply.decode(errors='replace')}")


class Viewer:
    """A meshcat server on 127.0.0.1 and a client connected to it; a context manager
    that stops the server on exit.

    ``url`` is the page to open; ``visualizer`` the ``meshcat.Visualizer`` client;
    ``process`` the server process.

    Raises
    ------
    ViewerError
        The server did not start within :data:`START_TIMEOUT` seconds, or did not answer
        within :data:`REPLY_TIMEOUT` seconds.
    """

    def __init__(self):
        self._log = tempfile.TemporaryFile()
        self.process = subprocess.Popen(
            [sys.executable, "-u", "-m", "adsmc.viz.server"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._log,
            start_new_session=True,  # Ctrl-C in a terminal reaches this process, which stops the server
        )
        atexit.register(self.close)
        try:
            zmq_url, self.url = self._read_urls()
            with contextlib.redirect_stdout(None):  # meshcat prints the URL; show() says it itself
                self.visualizer = meshcat.Visualizer(window=_Window(zmq_url))
        except BaseException:
            self.close()
            raise

    def _read_urls(self) -> tuple[str, str]:
        lines: list[str] = []

        def read_two_lines():
            lines.extend(self.process.stdout.readline().decode().strip() for _ in range(2))

        reader = threading.Thread(target=read_two_lines, daemon=True)
        reader.start()
        reader.join(START_TIMEOUT)
        urls = dict(line.split("=", 1) for line in lines if "=" in line)
        if "zmq_url" not in urls or "web_url" not in urls:
            self._log.seek(0)
            detail = self._log.read().decode(errors="replace").strip().splitlines()
            raise ViewerError(f"the meshcat server did not start within {START_TIMEOUT:g} s: {detail[-1] if detail else 'no output'}")
        return urls["zmq_url"], urls["web_url"]

    def wait_for_browser(self, stop: StopRequest | None = None) -> None:
        """Block until a browser has connected to :attr:`url`, or until ``stop`` is set."""
        stop = StopRequest() if stop is None else stop
        socket = self.visualizer.window.zmq_socket
        socket.send(b"wait")
        while not socket.poll(int(1000 * STOP_LATENCY)):  # no browser yet: wait while the server lives
            if stop:
                return
            if self.process.poll() is not None:
                raise ViewerError("the meshcat server exited while waiting for a browser")
        socket.recv()

    def close(self) -> None:
        """Stop the server (SIGTERM, then SIGKILL after :data:`STOP_TIMEOUT`); idempotent."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(STOP_TIMEOUT)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        for stream in (self.process.stdin, self.process.stdout):
            stream.close()
        self._log.close()
        atexit.unregister(self.close)

    def __enter__(self) -> "Viewer":
        return self

    def __exit__(self, *_) -> None:
        self.close()


def play(scene: RobotScene, frames, speed: float = 1.0, loop: bool = False, stop: StopRequest | None = None) -> None:
    """Replay ``frames`` in ``scene`` at ``speed`` times real time, once or (``loop``)
    forever; a set ``stop`` ends it before the next frame."""
    stop = StopRequest() if stop is None else stop
    while not stop:
        start = time.perf_counter()
        for t, q, q_d in zip(frames.t, frames.q, frames.q_d):
            while not stop and (delay := start + t / speed - time.perf_counter()) > 0:
                time.sleep(min(delay, STOP_LATENCY))
            if stop:
                return
            scene.pose(q, q_d)
            scene.show_time(t)
        if not loop:
            return


def show(robot, result, speed: float = 1.0, loop: bool = False, ghost: bool = True, end_effector_path: bool = True,
         frame: str | None = None, fps: float = 30.0, open_browser: bool = False, wait: bool = True,
         ghost_color=GHOST_COLOR, ghost_opacity: float = GHOST_OPACITY) -> None:
    """Play the run ``result`` of ``robot`` live in the browser.

    Starts a meshcat server on 127.0.0.1, prints its URL (``open_browser`` also opens
    it), sends the robot's visual geometry (white background, a camera fitted to the
    motion, a legend in the page's corner; the reference as a translucent ghost of
    ``ghost_color`` (RGB in [0, 1]) and ``ghost_opacity`` (in (0, 1]) and the end-effector
    paths, with a task-space reference's target path where ``result.extras`` has
    ``frame_target``, unless turned off), waits for a browser to connect (``wait``), then
    replays the motion at ``speed`` times real time, ``fps`` frames per second, once or
    (``loop``) until Ctrl-C. The server stops on return, Ctrl-C and SIGTERM; Ctrl-C then
    returns normally, SIGTERM raises ``SystemExit(128 + SIGTERM)``.

    Raises
    ------
    InputError
        A bad option, or a robot without a URDF or of another size than the run.
    ViewerError
        The meshcat server did not start, stopped answering, or refused a command.
    """
    speed = number("speed", speed, POSITIVE)
    check_flags(loop=loop, ghost=ghost, end_effector_path=end_effector_path, open_browser=open_browser, wait=wait)
    check_ghost(ghost_color, ghost_opacity)  # before the server starts
    frames = frames_of(robot, result, fps)
    with sigterm_as_exit(), Viewer() as viewer:
        scene = RobotScene(viewer.visualizer, robot, ghost=ghost, frame=frame, ghost_color=ghost_color,
                           ghost_opacity=ghost_opacity)
        scene.stage(frames, path=end_effector_path)
        with signals_as_stop(signal.SIGINT, signal.SIGTERM) as stop:  # from the printed URL on
            print(f"adsmc viewer: {viewer.url} (Ctrl-C to stop)", flush=True)
            if open_browser:
                webbrowser.open(viewer.url, new=2)
            if wait:
                print("adsmc viewer: waiting for a browser to open that page", flush=True)
                viewer.wait_for_browser(stop)
            play(scene, frames, speed, loop, stop)
    if stop.signum == signal.SIGTERM:  # the server has stopped; now leave as SIGTERM asks
        raise SystemExit(128 + signal.SIGTERM)
