"""Any MCAP plays, and a played file records back to the same topics, encodings and schemas (issue 14's bugs)."""

from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

from google.protobuf import descriptor_pb2, timestamp_pb2
from mcap.writer import Writer

from eventlog.bus.player import Player
from eventlog.bus.recorder import Recorder
from eventlog.bus.session import EventPublisher, free_endpoint, open_session
from eventlog.files.reader import LogReader
from eventlog.runtime.recording import wait_until_connected
from tests.faults_support import STOP_TIMEOUT_S, tracked
from tests.log_support import START_NS, laser, stream, write_log

ROOT = Path(__file__).resolve().parent.parent


def _descriptor_set() -> bytes:
    files = descriptor_pb2.FileDescriptorSet()
    timestamp_pb2.DESCRIPTOR.CopyToProto(files.file.add())
    return files.SerializeToString()


def _foreign_log(path: Path) -> Path:
    """A file as the Foxglove SDK or a ROS bridge writes: ``/tf`` in JSON, a protobuf channel, odd topics."""
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start(profile="", library="test")
        tf = writer.register_schema("foxglove.FrameTransforms", "jsonschema", b'{"type":"object"}')
        image = writer.register_schema("foxglove.RawImage", "protobuf", _descriptor_set())
        channels = [writer.register_channel("/tf", "json", tf),
                    writer.register_channel("/camera/image", "protobuf", image),
                    writer.register_channel("odd//topic*?", "cbor", 0)]
        for i in range(30):
            channel = channels[i % 3]
            data = [b'{"transforms":[%d]}' % i, timestamp_pb2.Timestamp(seconds=i).SerializeToString(),
                    bytes([0xA1, 0x61, 0x78, i])][i % 3]
            writer.add_message(channel, log_time=START_NS + i * 1_000_000, data=data,
                               publish_time=START_NS + i * 1_000_000, sequence=i)
        writer.add_metadata("origin", {"by": "test"})
        writer.finish()
    return path


def _channels(path: Path) -> dict[str, tuple[str, str, str, bytes, list[bytes]]]:
    """topic -> (message encoding, schema name, schema encoding, schema data, payloads in order)."""
    found: dict[str, tuple[str, str, str, bytes, list[bytes]]] = {}
    with LogReader(path) as reader:
        contents = reader.contents
        for channel in contents.channels.values():
            schema = contents.schemas.get(channel.schema_id)
            found[channel.topic] = (channel.message_encoding, schema.name if schema else "",
                                    schema.encoding if schema else "", schema.data if schema else b"", [])
        for m in reader.messages(raw=True):
            found[m.topic][4].append(m.data)
    return found


def _wait_taken(recorder: Recorder, count: int) -> None:
    deadline = time.monotonic() + 10
    while recorder.taken < count:
        assert time.monotonic() < deadline, f"{recorder.taken} of {count} arrived"
        time.sleep(0.01)


def test_a_foreign_file_plays_and_records_back_to_the_same_topics_encodings_and_schemas(bus, tmp_path: Path) -> None:
    listener, connector = bus
    source = _foreign_log(tmp_path / "foreign.mcap")
    seen: list[tuple[str, str]] = []
    subscriber = listener.declare_subscriber("**", lambda s: seen.append((str(s.key_expr), str(s.encoding))))
    recorder = Recorder(listener, tmp_path / "again.mcap", ["**"])
    wait_until_connected(connector)
    assert Player(source, connector).run() == 30
    _wait_taken(recorder, 30)
    time.sleep(0.2)  # the player's last-seq announcements, which a foreign topic's account must not take
    stats = recorder.stop()
    subscriber.undeclare()
    assert _channels(tmp_path / "again.mcap") == _channels(source)
    assert {t: (s.messages, s.gaps) for t, s in stats.items() if not t.startswith("eventlog/")} == {
        "/tf": (10, 0), "/camera/image": (10, 0), "odd//topic*?": (10, 0)}
    assert {k: e for k, e in seen if not k.startswith("_eventlog")} == {
        "%2Ftf": "application/json;foxglove.FrameTransforms",
        "%2Fcamera/image": "application/protobuf;foxglove.RawImage",
        "odd%2F/topic%2A%3F": "application/cbor"}


def test_the_recorder_never_records_its_own_control_traffic(bus, tmp_path: Path) -> None:
    listener, connector = bus
    recorder = Recorder(listener, tmp_path / "all.mcap", ["**"])
    publisher = EventPublisher(connector)
    wait_until_connected(connector)
    events = stream(50, 1_000_000)
    for topic, event in events:
        publisher.publish(topic, event)
    _wait_taken(recorder, len(events))
    time.sleep(0.3)  # the recorder's progress messages would arrive meanwhile
    publisher.close()
    stats = recorder.stop()
    assert sorted(stats) == sorted({t for t, _ in events})
    with LogReader(tmp_path / "all.mcap") as reader:
        assert sorted(c.topic for c in reader.contents.channels.values()) == sorted(stats)


def _laser_log(path: Path) -> Path:
    return write_log(path, [("eventlog/laser/sample", laser(i, START_NS + i * 20_000_000)) for i in range(80)])


def test_play_connecting_to_nothing_fails_in_one_line(cli, tmp_path: Path) -> None:
    source = _laser_log(tmp_path / "log.mcap")
    nowhere = free_endpoint()
    error = cli("play", source, "--connect", nowhere).one_line_error()
    assert error.startswith(f"eventlog: nothing answers on {nowhere}")


def test_play_warns_when_no_subscriber_matches(cli, endpoint: str, tmp_path: Path) -> None:
    source = _laser_log(tmp_path / "log.mcap")
    other = open_session([endpoint])  # a peer, but it subscribes to nothing
    try:
        result = cli("play", source, "--connect", endpoint).ok()
    finally:
        other.close()
    assert "warning: no subscriber matches the 1 topics played" in " ".join(result.stderr.split())


def test_record_scenario_listens_where_told_and_sigterm_finishes_the_file(tmp_path: Path) -> None:
    from eventlog.bench.record import recorder_command

    endpoint = free_endpoint()
    output = tmp_path / "scenario.mcap"
    process = tracked(subprocess.Popen(recorder_command("record", "--scenario", "laser", "--realtime", "-o", output,
                                                        "--listen", endpoint), cwd=ROOT, stdout=subprocess.PIPE,
                                       stderr=subprocess.PIPE, text=True))
    said = process.stderr.readline()
    while endpoint not in said and said.count("\n") < 6:  # rich wraps the long line
        said += process.stderr.readline()
    assert "recording scenario laser" in said and f"published on {endpoint}" in " ".join(said.split()), said
    received: list[str] = []
    session = open_session([], [endpoint])
    subscriber = session.declare_subscriber("eventlog/**", lambda s: received.append(str(s.key_expr)))
    deadline = time.monotonic() + 15
    while len(received) < 20 and time.monotonic() < deadline:
        time.sleep(0.05)
    process.send_signal(signal.SIGTERM)
    out, err = process.communicate(timeout=STOP_TIMEOUT_S)
    subscriber.undeclare()
    session.close()
    assert len(received) >= 20, err
    assert process.returncode == 0 and "Traceback" not in out + err, err
    with LogReader(output) as reader:
        assert reader.indexed and not reader.contents.cut and reader.summary.statistics.message_count > 0
