"""The live viewer's server (adsmc.viz.server) on its two 127.0.0.1 ports, which any local
process can reach: after garbage on either port (raw bytes, bytes that libzmq reads as
ZMTP/1.0 frames, malformed requests from another REQ client, requests that wait for a
browser, a message over the size limit, malformed websocket messages, a flood of them),
the owner's next scene command through adsmc's client is acknowledged and is in the
scene the server serves; a server that stops answering is a ViewerError, and once it
answers again the owner's next command works."""

import asyncio
import base64
import contextlib
import json
import os
import re
import signal
import socket
import time

import meshcat.geometry
import pytest
import tornado.websocket
import umsgpack
import zmq
from hypothesis import given, settings
from hypothesis import strategies as st
from meshcat.commands import CaptureImage
from meshcat.servers.zmqserver import MESHCAT_COMMANDS

import adsmc.viz
import adsmc.viz.live
from adsmc.viz.server import HOST, MAX_MESSAGE_SIZE

#: the owner's reply timeout in these tests: a wedged server fails a test in 2 s, not 10
REPLY_TIMEOUT = 2.0
#: seconds garbage is given to reach the server before the owner's command
SETTLE = 0.05
GARBAGE = settings(max_examples=40, deadline=None)


@contextlib.contextmanager
def started_viewer(reply_timeout: float = REPLY_TIMEOUT):
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(adsmc.viz.live, "REPLY_TIMEOUT", reply_timeout)
        with adsmc.viz.Viewer() as viewer:
            yield viewer


@pytest.fixture(scope="module")
def viewer():
    """One server for the module: garbage piles up on it test after test."""
    with started_viewer() as viewer:
        yield viewer


def port(url: str) -> int:
    return int(re.search(r":(\d+)", url.split("//", 1)[1]).group(1))


def ports(viewer) -> dict[str, int]:
    return {"zmq": port(viewer.visualizer.window.zmq_url), "web": port(viewer.url)}


def scene(viewer) -> dict[str, dict]:
    """The scene the server serves (meshcat's ``get_scene``): its commands by path."""
    page = viewer.visualizer.window.get_scene()
    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]*)"\)', page)
    return {command["path"]: command for command in map(umsgpack.unpackb, map(base64.b64decode, blobs))}


def assert_the_owner_is_served(viewer) -> None:
    """The owner's next scene command is acknowledged (adsmc's client raises a ViewerError
    on a missing reply or a refusal) and is the scene's object at its path."""
    box = meshcat.geometry.Box([0.1, 0.2, 0.3])
    viewer.visualizer["probe"].set_object(box)
    assert scene(viewer)["/meshcat/probe"]["object"]["geometries"][0]["uuid"] == box.uuid


def send_raw(viewer, which: str, data: bytes) -> None:
    """``data`` on a TCP connection to the server's ``which`` port, open :data:`SETTLE`
    seconds while the server reads it (the server may reset it sooner)."""
    with socket.create_connection((HOST, ports(viewer)[which]), timeout=5) as connection:
        with contextlib.suppress(OSError):
            connection.sendall(data)
            time.sleep(SETTLE)


def zmtp1(*messages: list[bytes]) -> bytes:
    """What a ZMTP/1.0 peer sends, which libzmq reads when the first byte is not 0xFF: an
    empty identity, then each message's frames (length, flags with 1 = more, body)."""
    def frame(body: bytes, more: bool) -> bytes:
        size = len(body) + 1
        return (bytes([size]) if size < 255 else b"\xff" + size.to_bytes(8, "big")) + bytes([more]) + body

    return frame(b"", False) + b"".join(frame(body, i < len(message) - 1) for message in messages
                                        for i, body in enumerate(message))


@contextlib.contextmanager
def client(viewer):
    """Another REQ client of the server's ZMQ port."""
    peer = zmq.Context.instance().socket(zmq.REQ)
    peer.setsockopt(zmq.LINGER, 0)
    peer.connect(viewer.visualizer.window.zmq_url)
    try:
        yield peer
    finally:
        peer.close()


def ask(viewer, frames: list[bytes], timeout: float = 5.0) -> bytes | None:
    """The server's reply to ``frames`` from another REQ client, None if none within ``timeout`` s."""
    with client(viewer) as peer:
        peer.send_multipart(frames)
        return peer.recv() if peer.poll(int(1000 * timeout)) else None


def websocket_url(viewer) -> str:
    return f"ws://{HOST}:{ports(viewer)['web']}/"


def run(coroutine, timeout: float = 60.0):
    return asyncio.run(asyncio.wait_for(coroutine, timeout))


# ---- the ZMQ port

@pytest.mark.parametrize("data", [
    zmtp1([b"", b"\xff\xfe"]),  # a request whose command is not UTF-8: meshcat's handler raised, no reply
    zmtp1([b"", b"set_object", b"\xff", b"x"]),  # its path not UTF-8
    zmtp1([b"", b"wait"]),  # waits for a browser: meshcat's REP socket read nothing else meanwhile
    zmtp1([b"", b"capture_image", b"", umsgpack.packb(CaptureImage().lower())]),  # likewise
    zmtp1([b""]),  # an empty request
    zmtp1([b"no envelope"], [b"\xff"] * 3),  # not REQ-shaped: dropped
    bytes([7]) + bytes(range(256)) * 16,  # 4 kB read as ZMTP/1.0
    b"\xff" * 4096,
], ids=["command not UTF-8", "path not UTF-8", "wait", "capture_image", "empty", "no envelope", "4 kB", "0xFF"])
def test_bytes_on_the_zmq_port_leave_the_owner_served(viewer, data):
    send_raw(viewer, "zmq", data)
    assert_the_owner_is_served(viewer)


def zmtp1_messages():
    frames = st.one_of(st.binary(max_size=40), st.sampled_from([b"", b"wait", b"url", b"set_object", b"capture_image"]))
    return st.lists(st.lists(frames, min_size=1, max_size=5), min_size=1, max_size=4).map(lambda messages: zmtp1(*messages))


@pytest.mark.slow
@GARBAGE
@given(data=st.one_of(st.binary(max_size=4096), zmtp1_messages()))
def test_random_bytes_on_the_zmq_port_leave_the_owner_served(viewer, data):
    send_raw(viewer, "zmq", data)
    assert_the_owner_is_served(viewer)


def test_a_message_over_the_size_limit_disconnects_its_sender_unread(viewer):
    with socket.create_connection((HOST, ports(viewer)["zmq"]), timeout=5) as connection:
        size = MAX_MESSAGE_SIZE + 2  # flags and body: a body one byte too long
        connection.sendall(zmtp1()[:2] + b"\xff" + size.to_bytes(8, "big") + b"\x00" + b"x" * 1000)
        with contextlib.suppress(ConnectionResetError):
            while connection.recv(4096):  # the server's greeting, then the end
                pass
    assert_the_owner_is_served(viewer)


def packed(**command) -> bytes:
    return umsgpack.packb(command)


@pytest.mark.parametrize("frames, reply", [
    ([b"nope", b"/meshcat/a", b"x"], b"error: unrecognized comand"),  # meshcat's words
    ([b""], b"error: unrecognized comand"),
    ([b"\xff\xfe"], b"error: the command is not UTF-8"),
    ([b"set_object", b"/meshcat/a"], b"error: set_object takes 3 frames (command, path, data), not 2"),
    ([b"delete", b"/meshcat/a", b"x", b"y"], b"error: delete takes 3 frames (command, path, data), not 4"),
    ([b"set_object", b"\xff", packed(type="set_object", path="/meshcat/a")], b"error: the path of set_object is not UTF-8"),
    ([b"set_object", b"/meshcat/a", b"\xc1"], b"error: the data of set_object is not msgpack"),
    ([b"set_object", b"/meshcat/a", b"\x91" * 100_000], b"error: the data of set_object is not msgpack"),  # nested too deep
    ([b"set_object", b"/meshcat/a", b"\xc1" * (16 * 2**20)], b"error: the data of set_object is not msgpack"),  # 16 MB
    ([b"set_object", b"/meshcat/a", b"\xc6\xff\xff\xff\xff"], b"error: the data of set_object is not msgpack"),  # 4 GB announced
    ([b"set_transform", b"/meshcat/a", packed(type="delete", path="/meshcat")],
     b"error: the data of set_transform is not a set_transform command of its path"),  # browsers obey the data's type
    ([b"set_object", b"/meshcat/a", packed(type="set_object", path="/meshcat/b")],
     b"error: the data of set_object is not a set_object command of its path"),
    ([b"set_property", b"/meshcat/a", umsgpack.packb([1, 2])],
     b"error: the data of set_property is not a set_property command of its path"),
    ([b"capture_image", b"", b"\xc1"], b"error: the data of capture_image is not msgpack"),
    ([b"capture_image"], b"error: capture_image takes 3 frames (command, path, data), not 1"),
], ids=lambda value: None if isinstance(value, list) else value.decode()[7:])
def test_a_malformed_request_is_answered_with_an_error_and_not_applied(viewer, frames, reply):
    assert ask(viewer, frames) == reply
    assert "/meshcat/a" not in scene(viewer)
    assert_the_owner_is_served(viewer)


def requests():
    command = st.sampled_from([b"url", b"wait", b"get_scene", b"capture_image", b"", *(c.encode() for c in MESHCAT_COMMANDS)])
    data = st.one_of(st.binary(max_size=64), st.builds(packed, type=st.sampled_from(MESHCAT_COMMANDS), path=st.text(max_size=8)))
    return st.tuples(st.one_of(command, st.binary(max_size=16)), st.lists(st.one_of(st.binary(max_size=16), data), max_size=3))


@pytest.mark.slow
@GARBAGE
@given(request=requests())
def test_random_requests_are_answered_and_leave_the_owner_served(viewer, request):
    command, frames = request
    reply = ask(viewer, [command, *frames], timeout=1.0)
    assert (reply is None) == (command == b"wait")  # every request is answered; "wait" once a browser connects
    assert_the_owner_is_served(viewer)


def test_a_request_waiting_for_a_browser_holds_only_its_sender():
    with started_viewer() as viewer, client(viewer) as waiter, client(viewer) as capturer:
        waiter.send(b"wait")
        capturer.send_multipart([b"capture_image", b"", umsgpack.packb(CaptureImage().lower())])
        assert_the_owner_is_served(viewer)
        assert not waiter.poll(200) and not capturer.poll(0)
        image = b"\x89PNG\r\n\x1a\n an image"

        async def browse():
            page = await tornado.websocket.websocket_connect(websocket_url(viewer))
            while umsgpack.unpackb(await page.read_message())["type"] != "capture_image":  # the scene first
                pass
            for garbage in ["not JSON", b"\xff\xfe", "[1]", '{"data": 5}', '{"data": "no comma"}', '{"data": "x,!!"}',
                            "[" * 100_000]:  # dropped: they answer nothing
                await page.write_message(garbage, binary=isinstance(garbage, bytes))
            await page.write_message(json.dumps({"data": "data:image/png;base64," + base64.b64encode(image).decode()}))
            assert capturer.poll(5000) and capturer.recv() == image  # the image, not the garbage before it
            page.close()

        run(browse())
        assert waiter.poll(5000) and waiter.recv() == b"ok"
        assert_the_owner_is_served(viewer)


@pytest.mark.slow
def test_a_server_that_stops_answering_is_a_viewer_error_and_the_owner_is_served_once_it_answers():
    with started_viewer(reply_timeout=1.0) as viewer:
        os.kill(viewer.process.pid, signal.SIGSTOP)
        try:
            for _ in range(2):  # one error each, the second command sent as usual
                with pytest.raises(adsmc.viz.ViewerError, match=r"^the meshcat server stopped answering \(no reply within 1 s\)$"):
                    viewer.visualizer["probe"].set_object(meshcat.geometry.Box([1, 1, 1]))
        finally:
            os.kill(viewer.process.pid, signal.SIGCONT)
        assert_the_owner_is_served(viewer)  # the late replies are dropped


def test_a_command_the_server_refuses_is_a_viewer_error(viewer):
    class Unknown:
        def lower(self):
            return {"type": "set_everything", "path": "/meshcat/a"}

    with pytest.raises(adsmc.viz.ViewerError, match=r"^the meshcat server refused set_everything '/meshcat/a': "
                                                    r"error: unrecognized comand$"):
        viewer.visualizer.window.send(Unknown())
    assert_the_owner_is_served(viewer)


# ---- the web port

HANDSHAKE = ("GET / HTTP/1.1\r\nHost: {host}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
             "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n")


@pytest.mark.slow
@GARBAGE
@given(data=st.binary(max_size=4096), upgraded=st.booleans())
def test_random_bytes_on_the_web_port_leave_the_owner_served(viewer, data, upgraded):
    handshake = HANDSHAKE.format(host=f"{HOST}:{ports(viewer)['web']}").encode() if upgraded else b""
    send_raw(viewer, "web", handshake + data)  # upgraded: the bytes are websocket frames
    assert_the_owner_is_served(viewer)


def test_the_server_writes_nothing_more_to_the_pipe_the_owner_stops_reading(viewer):
    fds = f"/proc/{viewer.process.pid}/fd"
    assert os.readlink(f"{fds}/1") == os.readlink(f"{fds}/2")  # its log, not the pipe


@pytest.mark.slow
def test_a_flood_of_malformed_websocket_messages_leaves_the_owner_served(viewer):
    handshake = HANDSHAKE.format(host=f"{HOST}:{ports(viewer)['web']}").encode()
    message = b"\x82\xe4" + b"\0" * 4 + b"\xff" * 100  # a binary frame of 100 bytes, masked by zeros: not JSON
    for _ in range(2000):  # meshcat printed each to the owner's pipe, and raised: 64 kB of them blocked the server
        with socket.create_connection((HOST, ports(viewer)["web"]), timeout=5) as connection:
            connection.sendall(handshake + message)
            connection.shutdown(socket.SHUT_WR)
            while connection.recv(65536):  # the scene, then the end
                pass
    assert_the_owner_is_served(viewer)
