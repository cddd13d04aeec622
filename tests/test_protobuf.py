"""Foxglove's types as protobuf: a teach session recorded over zenoh, read by rerun's MCAP import, by plain
protobuf from the file's own schemas, and by our reader (the published Structs, identical)."""

from __future__ import annotations

import time
from pathlib import Path

import foxglove.messages
import pytest
import zenoh
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import make_reader
from rerun.chunk import McapReader

from eventlog.bench.replay import as_json
from eventlog.bus.player import play
from eventlog.bus.recorder import Recorder
from eventlog.bus.session import EventPublisher
from eventlog.errors import EventlogError
from eventlog.files.codec import decode, decode_header, encode, encode_json
from eventlog.files.protobuf import SCHEMAS as PROTOBUF_SCHEMAS
from eventlog.files.reader import LogReader
from eventlog.files.writer import LogWriter
from eventlog.runtime.recording import record_session, wait_until_connected
from eventlog.runtime.scenarios import ScenarioArgs, scenario_events
from schemas import (
    IDENTITY,
    CameraCalibration,
    Event,
    FrameTransform,
    Header,
    InvalidMessage,
    RawImage,
    Vector3,
    topics,
)

ARGS = ScenarioArgs("teach", seed=3, trials=1, frames_per_trial=2)


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory) -> tuple[list[tuple[str, Event]], Path]:
    """The events of a one-trial teach session, and the file the recorder made of them over zenoh."""
    events = list(scenario_events(ARGS))
    path = tmp_path_factory.mktemp("proto") / "teach.mcap"
    report = record_session(iter(events), path, scenario="teach", seed=ARGS.seed, extra=ARGS.metadata())
    assert sum(s.invalid for s in report.recorded.values()) == 0
    return events, path


def _by_topic(events: list[tuple[str, Event]]) -> dict[str, list[Event]]:
    found: dict[str, list[Event]] = {}
    for topic, event in events:
        found.setdefault(topic, []).append(event)
    return found


def test_our_reader_gives_back_the_published_structs(session) -> None:
    events, path = session
    with LogReader(path) as reader:
        read = list(reader.messages())
        channels = {c.topic: c.message_encoding for c in reader.contents.channels.values()}
    assert _by_topic([(m.topic, m.event) for m in read]) == _by_topic(events)
    assert {t: type(e[0]).__schema__ for t, e in _by_topic(events).items() if type(e[0]).__schema__ in
            PROTOBUF_SCHEMAS} == {topics.KINECT_DEPTH: "foxglove.RawImage", topics.KINECT_CALIBRATION:
                                  "foxglove.CameraCalibration", topics.KINECT_POSE: "foxglove.FrameTransform",
                                  topics.LEAP_POSE: "foxglove.FrameTransform"}
    assert channels == {t: "protobuf" if type(e[0]).__schema__ in PROTOBUF_SCHEMAS else "json"
                        for t, e in _by_topic(events).items()}
    assert all(m.sequence == m.event.header.seq and m.log_time == m.event.header.stamp_ns for m in read)


def test_plain_protobuf_decodes_the_file_with_its_embedded_schemas(session) -> None:
    events, path = session
    expected = {t: e for t, e in _by_topic(events).items() if type(e[0]).__schema__ in PROTOBUF_SCHEMAS}
    decoded: dict[str, list[object]] = {}
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(topics=list(expected), log_time_order=True):
            assert (channel.message_encoding, schema.encoding) == ("protobuf", "protobuf")
            assert schema.data == getattr(foxglove.messages, schema.name.removeprefix("foxglove.")).get_schema().data
            pool = descriptor_pool.DescriptorPool()
            for file in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
                pool.Add(file)
            cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))
            decoded.setdefault(channel.topic, []).append(cls.FromString(message.data))
    depth, image = decoded[topics.KINECT_DEPTH], expected[topics.KINECT_DEPTH]
    assert [(d.width, d.height, d.encoding, d.step, d.data, d.frame_id) for d in depth] == [
        (e.width, e.height, e.encoding, e.step, e.data, "kinect") for e in image]
    assert [d.timestamp.seconds * 10**9 + d.timestamp.nanos for d in depth] == [e.header.stamp_ns for e in image]
    (calibration,), (intrinsics,) = decoded[topics.KINECT_CALIBRATION], expected[topics.KINECT_CALIBRATION]
    assert (list(calibration.K), list(calibration.P), calibration.width) == (intrinsics.K, intrinsics.P,
                                                                            intrinsics.width)
    (pose,), (transform,) = decoded[topics.KINECT_POSE], expected[topics.KINECT_POSE]
    assert (pose.parent_frame_id, pose.child_frame_id, pose.translation.z, pose.rotation.w) == (
        "world", "kinect", transform.translation.z, transform.rotation.w)


def _rerun_columns(path: Path) -> dict[str, dict[str, list[object]]]:
    """Entity path -> column -> values of rerun's own MCAP import (temporal chunks only)."""
    found: dict[str, dict[str, list[object]]] = {}
    for chunk in McapReader(path).stream():
        if chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        columns = found.setdefault(chunk.entity_path, {})
        for name, column in zip(batch.schema.names, batch.columns):
            columns.setdefault(name, []).extend(column.to_pylist())
    return found


def test_rerun_imports_depth_as_image_calibration_as_pinhole_transforms_as_transform3d(session) -> None:
    events, path = session
    entities = _rerun_columns(path)
    depth = entities[f"/{topics.KINECT_DEPTH}"]
    images = _by_topic(events)[topics.KINECT_DEPTH]
    assert len(depth["Image:buffer"]) == len(images)
    assert [bytes(b[0]) for b in depth["Image:buffer"]] == [e.data for e in images]
    pinhole = entities[f"/{topics.KINECT_CALIBRATION}"]
    (intrinsics,) = _by_topic(events)[topics.KINECT_CALIBRATION]
    (matrix,) = pinhole["Pinhole:image_from_camera"]
    assert pytest.approx(sorted(matrix[0])) == sorted(intrinsics.K)  # rerun stores the 3x3 column-major
    assert pinhole["Pinhole:resolution"] == [[[float(intrinsics.width), float(intrinsics.height)]]]
    for topic in (topics.KINECT_POSE, topics.LEAP_POSE):
        (transform,) = _by_topic(events)[topic]
        columns = entities[f"/{topic}"]
        t = transform.translation
        ((translation,),) = columns["Transform3D:translation"]
        assert translation == pytest.approx([t.x, t.y, t.z], rel=1e-6)  # rerun keeps float32
        assert columns["Transform3D:parent_frame"] == [[transform.parent_frame_id]]
        assert columns["Transform3D:child_frame"] == [[transform.child_frame_id]]
    assert not any("Image:buffer" in c or "Transform3D:translation" in c for e, c in entities.items()
                   if e.removeprefix("/") not in (topics.KINECT_DEPTH, topics.KINECT_POSE, topics.LEAP_POSE))


def _record_from(bus: tuple[zenoh.Session, zenoh.Session], output: Path, send) -> dict[str, object]:
    listener, connector = bus
    recorder = Recorder(listener, output, scenario="test", seed=0)
    wait_until_connected(connector)
    sent = send(connector)
    deadline = time.monotonic() + 10
    while recorder.taken < sent:
        assert time.monotonic() < deadline, f"{recorder.taken} of {sent} samples arrived"
        time.sleep(0.005)
    return recorder.stop()


def test_a_played_back_log_records_back_to_the_same_structs(session, bus, tmp_path: Path) -> None:
    events, path = session
    wanted = [topics.KINECT_DEPTH, topics.KINECT_CALIBRATION, topics.KINECT_POSE, topics.LEAP_POSE,
              topics.TRIAL]
    _record_from(bus, tmp_path / "again.mcap", lambda connector: play(path, connector, rate=0, topics=wanted))
    with LogReader(tmp_path / "again.mcap") as again:
        assert _by_topic(list(again.events())) == {t: e for t, e in _by_topic(events).items() if t in wanted}


def test_the_recorder_keeps_each_topic_in_the_encoding_it_came_in_and_bad_protobuf_as_invalid(
        bus, tmp_path: Path) -> None:
    image = RawImage(header=Header(4, 1_000, "kinect"), width=2, height=1, encoding="16UC1", step=4, data=b"abcd")
    calibration = CameraCalibration(header=Header(0, 2_000, "kinect"), width=2, height=1, K=[1.0] * 9, P=[2.0] * 12)
    transform = FrameTransform(header=Header(0, 3_000, "world"), parent_frame_id="world", child_frame_id="laser",
                               translation=Vector3(1.0, 2.0, 3.0), rotation=IDENTITY)

    def send(connector: zenoh.Session) -> int:
        publisher = EventPublisher(connector)
        publisher.publish(topics.KINECT_DEPTH, image)
        publisher.publish_bytes(topics.KINECT_DEPTH, encode_json(image), RawImage.__schema__, "json")
        publisher.publish_bytes(topics.KINECT_CALIBRATION, encode_json(calibration), CameraCalibration.__schema__,
                                "json")
        publisher.publish_bytes(topics.LASER_POSE, encode(transform), FrameTransform.__schema__, "protobuf")
        publisher.publish_bytes(topics.LASER_POSE, b"\xff\xff", FrameTransform.__schema__, "protobuf", seq=1)
        publisher.publish_bytes(topics.LASER_POSE, encode(transform), FrameTransform.__schema__, "protobuf", 2**32)
        publisher.close()
        return 6

    stats = _record_from(bus, tmp_path / "log.mcap", send)
    assert (stats[topics.KINECT_DEPTH].messages, stats[topics.KINECT_DEPTH].invalid) == (1, 1)
    assert (stats[topics.LASER_POSE].messages, stats[topics.LASER_POSE].invalid) == (0, 3)
    with LogReader(tmp_path / "log.mcap") as reader:
        channels = {c.topic: c.message_encoding for c in reader.contents.channels.values()}
        schemas = {s.name: s.encoding for s in reader.contents.schemas.values()}
        assert [e for _, e in reader.events([topics.KINECT_DEPTH, topics.KINECT_CALIBRATION])] == [
            image, calibration]
        errors = [e.error for _, e in reader.events([topics.INVALID])]
    assert channels == {topics.KINECT_DEPTH: "protobuf", topics.KINECT_CALIBRATION: "json", topics.INVALID: "json"}
    assert schemas == {RawImage.__schema__: "protobuf", CameraCalibration.__schema__: "jsonschema",
                       InvalidMessage.__schema__: "jsonschema"}
    assert [("json message on a topic recorded as protobuf" in errors[0]), "no seq attachment" in errors[1],
            "not a foxglove.FrameTransform" in errors[2], "'4294967296' is not a sequence number" in errors[3]] == [
        True, True, True, True]


def test_a_protobuf_event_whose_seq_does_not_fit_the_mcap_sequence_is_refused(tmp_path: Path) -> None:
    image = RawImage(header=Header(2**32, 1_000, "kinect"), width=1, height=1, encoding="mono8", step=1, data=b"x")
    with LogWriter(tmp_path / "log.mcap") as writer:
        with pytest.raises(EventlogError, match="seq 4294967296 does not fit the MCAP sequence"):
            writer.write(topics.KINECT_DEPTH, image)
        writer.write("eventlog/kinect/depth_json", image, message_encoding="json")  # JSON keeps its own seq
    with LogReader(tmp_path / "log.mcap") as reader:
        assert list(reader.events()) == [("eventlog/kinect/depth_json", image)]


def test_the_replay_bench_json_copy_holds_the_same_events_all_in_json(session, tmp_path: Path) -> None:
    events, path = session
    as_json(path, tmp_path / "json.mcap")
    with LogReader(path) as original, LogReader(tmp_path / "json.mcap") as copy:
        assert {c.message_encoding for c in copy.contents.channels.values()} == {"json"}
        assert {s.encoding for s in copy.contents.schemas.values()} == {"jsonschema"}
        assert [m.name for m in copy.contents.metadata] == [m.name for m in original.contents.metadata]
        assert _by_topic(list(copy.events())) == _by_topic(events)


def test_the_recorders_header_check_parses_as_decode_does_without_the_other_fields(session) -> None:
    events, _ = session
    for _, event in events[:40]:
        data, schema = encode(event), type(event).__schema__
        encoding = "protobuf" if schema in PROTOBUF_SCHEMAS else "json"
        assert decode_header(schema, data, encoding, event.header.seq) == \
            decode(schema, data, encoding, event.header.seq).header == event.header  # type: ignore[union-attr]
    image = encode(RawImage(header=Header(0, 1_000, "kinect"), width=1, height=1, encoding="mono8", step=1,
                            data=b"x"))
    nanos_past_a_second = b"\x0a\x06\x10\x80\x94\xeb\xdc\x03"  # timestamp {nanos: 1e9}
    for broken in (image[:-1], b"\xff" + image, nanos_past_a_second):
        with pytest.raises(ValueError) as by_decode:
            decode(RawImage.__schema__, broken, "protobuf", 0)
        with pytest.raises(ValueError, match=str(by_decode.value)[:20]):
            decode_header(RawImage.__schema__, broken, "protobuf", 0)
    with pytest.raises(ValueError, match="unknown schema"):
        decode_header("no.such.Schema", b"{}", "json")
