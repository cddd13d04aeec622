"""``eventlog bridge``: a real zenoh bus, the foxglove-sdk server, and a WebSocket client speaking the Foxglove
WebSocket protocol v1 that reads the advertised channels, subscribes and decodes the messages.

The foxglove-sdk server names the protocol ``foxglove.sdk.v1`` (the same messages as ``foxglove.websocket.v1``
under a new name; Foxglove and recent Lichtblick offer both), so the client offers both, as they do."""

from __future__ import annotations

import base64
import json
import socket
import struct
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import pytest
import zenoh
from websockets.sync.client import ClientConnection, connect

from eventlog.bus.session import EventPublisher, free_endpoint
from eventlog.files.codec import decode, encode
from eventlog.files.writer import schema_record
from eventlog.runtime.recording import wait_until_connected
from eventlog.view.bridge import Bridge, BridgeStats
from schemas import FrameTransform, LaserSample, LeapFrame, Quaternion, Vector3, topics
from tests.conftest import CliResult
from tests.view_logs import header

SUBPROTOCOLS = ["foxglove.websocket.v1", "foxglove.sdk.v1"]
MESSAGE_DATA = 0x01
"""Opcode of a binary message-data frame: uint32 subscription id, uint64 log time, payload."""


def sample(seq: int) -> LaserSample:
    return LaserSample(header=header(seq, 1_000_000 * (seq + 1), "laser"), pan_rad=0.1 * seq, tilt_rad=-0.5,
                       range_m=0.9)


@pytest.fixture
def bridge(bus: tuple[zenoh.Session, zenoh.Session]) -> Iterator[tuple[Bridge, EventPublisher]]:
    """A bridge on a free port watching the connected peer, and a publisher on the listening one."""
    stop, ready, result = threading.Event(), threading.Event(), {}
    server = Bridge(bus[1], "127.0.0.1", 0)
    thread = threading.Thread(target=lambda: result.update(stats=server.serve(stop, ready.set)))
    thread.start()
    assert ready.wait(10)
    wait_until_connected(bus[0])
    publisher = EventPublisher(bus[0])
    yield server, publisher
    publisher.close()
    stop.set()
    thread.join(10)
    assert isinstance(result["stats"], BridgeStats)


def receive_json(ws: ClientConnection, op: str) -> dict[str, Any]:
    """The next JSON message with this ``op`` (skipping others, e.g. ``serverInfo``)."""
    while True:
        frame = ws.recv(timeout=10)
        if isinstance(frame, str) and json.loads(frame)["op"] == op:
            return json.loads(frame)


def advertised(ws: ClientConnection, topic: str) -> dict[str, Any]:
    while True:
        for channel in receive_json(ws, "advertise")["channels"]:
            if channel["topic"] == topic:
                return channel


def subscribe(ws: ClientConnection, server: Bridge, channel_id: int, topic: str) -> None:
    """Subscribe as subscription 7 and wait until the server has it (a subscription sent right after the advertise
    can reach the server before the channel does, and is refused: then it is sent again)."""
    for _ in range(20):
        ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": channel_id}]}))
        deadline = time.monotonic() + 0.5
        while time.monotonic() < deadline:
            if server.subscribed(topic):
                return
            time.sleep(0.01)
    raise AssertionError("the subscription never reached the server")


def test_a_foxglove_client_receives_channels_and_messages(bridge: tuple[Bridge, EventPublisher]) -> None:
    server, publisher = bridge
    with connect(f"ws://127.0.0.1:{server.port}", subprotocols=SUBPROTOCOLS) as ws:
        assert ws.subprotocol == "foxglove.sdk.v1"
        assert receive_json(ws, "serverInfo")["name"] == "eventlog"
        publisher.publish(topics.LASER_SAMPLE, sample(0))  # the channel is advertised on the topic's first sample
        channel = advertised(ws, topics.LASER_SAMPLE)
        assert (channel["encoding"], channel["schemaName"], channel["schemaEncoding"]) == (
            "json", "eventlog.LaserSample", "jsonschema")
        assert channel["schema"].encode() == schema_record(LaserSample)[1]  # the schema a recorded file holds
        subscribe(ws, server, channel["id"], topics.LASER_SAMPLE)
        sent = [sample(seq) for seq in range(1, 6)]
        for event in sent:
            publisher.publish(topics.LASER_SAMPLE, event)
        received = []
        while not received or received[-1][1] != sent[-1].header.stamp_ns:
            frame = ws.recv(timeout=10)
            if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
                subscription, stamp = struct.unpack_from("<IQ", frame, 1)
                received.append((subscription, stamp, frame[13:]))
    expected = [(7, e.header.stamp_ns, encode(e)) for e in [sample(0), *sent]]
    assert received in (expected, expected[1:])  # the first sample too when the subscription came before it
    assert server.stats.messages == {topics.LASER_SAMPLE: 6}


def test_foxglove_types_are_advertised_as_protobuf(bridge: tuple[Bridge, EventPublisher]) -> None:
    """A FrameTransform travels as protobuf: its channel carries Foxglove's FileDescriptorSet (base64, as the
    protocol sends binary schemas) and its messages decode with it."""
    server, publisher = bridge
    pose = FrameTransform(header=header(0, 5_000_000), parent_frame_id="world", child_frame_id="kinect",
                          translation=Vector3(0.0, 0.0, 1.5), rotation=Quaternion(1.0, 0.0, 0.0, 0.0))
    with connect(f"ws://127.0.0.1:{server.port}", subprotocols=SUBPROTOCOLS) as ws:
        receive_json(ws, "serverInfo")
        publisher.publish(topics.KINECT_POSE, pose)
        channel = advertised(ws, topics.KINECT_POSE)
        assert (channel["encoding"], channel["schemaName"], channel["schemaEncoding"]) == (
            "protobuf", "foxglove.FrameTransform", "protobuf")
        assert base64.b64decode(channel["schema"]) == schema_record(FrameTransform)[1]
        subscribe(ws, server, channel["id"], topics.KINECT_POSE)
        publisher.publish(topics.KINECT_POSE, pose)
        while not isinstance(frame := ws.recv(timeout=10), bytes):
            pass
    assert struct.unpack_from("<IQ", frame, 1) == (7, pose.header.stamp_ns)
    assert decode(FrameTransform.__schema__, frame[13:], "protobuf", 0) == pose


def test_topics_outside_the_selection_are_not_advertised(bus: tuple[zenoh.Session, zenoh.Session]) -> None:
    server = Bridge(bus[1], "127.0.0.1", 0, ["eventlog/leap/*"])
    try:
        wait_until_connected(bus[0])
        publisher = EventPublisher(bus[0])
        with connect(f"ws://127.0.0.1:{server.port}", subprotocols=SUBPROTOCOLS) as ws:
            receive_json(ws, "serverInfo")  # the server knows the client once it has greeted it
            publisher.publish(topics.LASER_SAMPLE, sample(0))
            zero = Vector3(0.0, 0.0, 0.0)
            publisher.publish(topics.LEAP_HAND, LeapFrame(header=header(0, 1, "leap"), palm_position=zero,
                                                          palm_normal=zero, palm_direction=zero, fingertips=[],
                                                          grab_strength=0.0, pinch_strength=0.0))
            assert advertised(ws, topics.LEAP_HAND)["schemaName"] == "eventlog.LeapFrame"
        assert server.stats.messages == {topics.LEAP_HAND: 1}
        publisher.close()
    finally:
        server.close()


@pytest.fixture
def busy_port() -> Iterator[int]:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        yield s.getsockname()[1]


def test_bridge_cli_runs_and_stops(cli: Callable[..., CliResult], bus: tuple[zenoh.Session, zenoh.Session],
                                   endpoint: str) -> None:
    port = free_endpoint().rsplit(":", 1)[1]
    result = cli("bridge", "--connect", endpoint, "--port", port, "--duration", "0.3").ok()
    assert "republished 0 messages on 0 topics" in result.flat


@pytest.mark.parametrize(("args", "expected"), [
    (["--port", "{busy}"], "cannot serve Foxglove on 127.0.0.1:{busy}: Failed to bind port"),
    (["--port", "70000"], "--port must be a port number in 1..65535"),
    (["--duration", "inf"], "--duration must be a finite number"),
])
def test_bridge_cli_bad_input(cli: Callable[..., CliResult], bus: tuple[zenoh.Session, zenoh.Session],
                              endpoint: str, busy_port: int, args: list[str], expected: str) -> None:
    args = [a.format(busy=busy_port) for a in args]
    error = cli("bridge", "--connect", endpoint, "--duration", "5", *args).one_line_error()
    assert expected.format(busy=busy_port) in error


def test_bridge_cli_nothing_on_the_endpoint(cli: Callable[..., CliResult]) -> None:
    assert "nothing answers on" in cli("bridge", "--connect", free_endpoint()).one_line_error()
