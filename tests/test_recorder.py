"""The recorder over a real zenoh pair: nothing lost silently, bad payloads kept, every loss counted."""

from __future__ import annotations

import json
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

import msgspec
import pytest
import zenoh

from eventlog import __version__
from eventlog.bus.recorder import Recorder, TopicStats
from eventlog.bus.session import LAST_SEQ_ROOT, EventPublisher
from eventlog.files.codec import encode
from eventlog.files.reader import LogReader
from eventlog.files.writer import RECORDING_METADATA
from eventlog.runtime.recording import wait_until_connected
from schemas import Header, InvalidMessage, LaserSample, RawImage, topics
from tests.log_support import START_NS, laser, stream

ROOT = Path(__file__).resolve().parent.parent


def _image(seq: int, size: int) -> RawImage:
    width = 32
    return RawImage(header=Header(seq=seq, stamp_ns=START_NS + seq * 33_333_333, frame_id="kinect"), width=width,
                    height=size // (2 * width), encoding="16UC1", step=2 * width,
                    data=bytes(range(256)) * (size // 256))


def _record(bus: tuple[zenoh.Session, zenoh.Session], output: Path, publish: Callable[[EventPublisher], int],
            **options: object) -> dict[str, TopicStats]:
    """Start a recorder on the listening peer, publish from the other, wait for every sample, stop."""
    listener, connector = bus
    recorder = Recorder(listener, output, scenario="test", seed=7, **options)
    publisher = EventPublisher(connector)
    wait_until_connected(connector)
    sent = publish(publisher)
    deadline = time.monotonic() + 10
    while recorder.taken + sum(s.dropped + s.oversized for s in list(recorder.stats.values())) < sent:
        assert time.monotonic() < deadline, f"{recorder.taken} of {sent} samples arrived"
        time.sleep(0.005)
    publisher.close()
    return recorder.stop()


def _metadata(path: Path) -> dict[str, dict[str, str]]:
    with LogReader(path) as reader:
        return {m.name: dict(m.metadata) for m in reader.contents.metadata}


def test_n_events_published_are_n_events_read_back_in_order_typed(bus, tmp_path: Path) -> None:
    events = stream(300, 5_000_000) + [(topics.KINECT_DEPTH, _image(i, 4096)) for i in range(5)]
    events.sort(key=lambda e: e[1].header.stamp_ns)
    before = time.time_ns()

    def publish(publisher: EventPublisher) -> int:
        for topic, event in events:
            publisher.publish(topic, event)
        return len(events)

    stats = _record(bus, tmp_path / "log.mcap", publish)
    after = time.time_ns()
    with LogReader(tmp_path / "log.mcap") as reader:
        assert reader.indexed
        read = list(reader.messages())
    assert [(m.topic, m.event) for m in read] == sorted(
        events, key=lambda e: (e[1].header.stamp_ns, e[0], e[1].header.seq))
    assert all(m.log_time == m.event.header.stamp_ns and before <= m.publish_time <= after for m in read)
    assert {t: s.messages for t, s in stats.items()} == {topics.LASER_SAMPLE: 300, topics.LEAP_GESTURE: 30,
                                                        topics.KINECT_DEPTH: 5}
    session = _metadata(tmp_path / "log.mcap")["session"]
    assert (session["scenario"], session["seed"], session["eventlog_version"]) == ("test", "7", __version__)
    revision = f"{session['git_revision']}^{{commit}}"
    assert subprocess.run(["git", "-C", ROOT, "cat-file", "-e", revision]).returncode == 0
    recording = {t: json.loads(v) for t, v in _metadata(tmp_path / "log.mcap")[RECORDING_METADATA].items()}
    assert recording[topics.LASER_SAMPLE]["messages"] == 300
    assert recording[topics.KINECT_DEPTH]["bytes"] == sum(len(encode(e)) for t, e in events if t == topics.KINECT_DEPTH)


def test_bad_payloads_go_to_the_invalid_channel_with_topic_error_and_raw_bytes(bus, cli, tmp_path: Path) -> None:
    schema = LaserSample.__schema__
    bad = [
        (topics.LASER_SAMPLE, b'{"header":{"seq":1,"stamp_ns":5},"pan_rad":"left","tilt_rad":0,"range_m":1}', schema,
         "json", "Expected `float`, got `str`"),
        ("eventlog/other", b'{"x": 1}', "eventlog.NoSuchEvent", "json", "missing required field `header`"),
        (topics.LASER_SAMPLE, b"\x00\xff not json at all", schema, "json", "malformed"),
        (topics.LASER_SAMPLE, b"pan=0.1", schema, "text/plain", "unsupported encoding 'text/plain'"),
        (topics.LASER_SAMPLE, encode(laser(2, START_NS)).replace(b'"seq":2', b'"seq":-2'), schema, "json",
         "header out of range"),
    ]

    def publish(publisher: EventPublisher) -> int:
        publisher.publish(topics.LASER_SAMPLE, laser(0, START_NS))
        for topic, payload, schema_name, encoding, _ in bad:
            publisher.publish_bytes(topic, payload, schema_name, encoding)
        publisher.publish(topics.LASER_SAMPLE, laser(1, START_NS + 1))
        # a schema this recorder has no plugin for, with a valid header: kept as it came, not invalid
        publisher.publish_bytes("eventlog/other", b'{"header":{"seq":1,"stamp_ns":5},"x":2}', "eventlog.NoSuchEvent",
                                "json", 1)
        return 3 + len(bad)

    stats = _record(bus, tmp_path / "log.mcap", publish)
    assert (stats[topics.LASER_SAMPLE].messages, stats[topics.LASER_SAMPLE].invalid) == (2, 4)
    assert (stats["eventlog/other"].messages, stats["eventlog/other"].invalid) == (1, 1)
    assert stats[topics.LASER_SAMPLE].gaps == 0
    with LogReader(tmp_path / "log.mcap") as reader:
        invalid = [e for _, e in reader.events([topics.INVALID])]
        assert [e.header.seq for _, e in reader.events([topics.LASER_SAMPLE])] == [0, 1]
    with LogReader(tmp_path / "log.mcap") as reader:
        (kept,) = list(reader.messages(["eventlog/other"], raw=True))
    assert (kept.data, kept.schema, kept.log_time, kept.sequence) == (b'{"header":{"seq":1,"stamp_ns":5},"x":2}',
                                                                      "eventlog.NoSuchEvent", 5, 1)
    assert all(isinstance(e, InvalidMessage) for e in invalid)
    assert [(e.topic, e.payload) for e in invalid] == [(t, p) for t, p, *_ in bad]
    for event, (_, _, schema_name, _, reason) in zip(invalid, bad):
        assert event.schema == schema_name and reason in event.error
    info = json.loads(cli("info", "--json", tmp_path / "log.mcap").ok().stdout)
    losses = {t["topic"]: t["losses"] for t in info["topics"]}
    assert losses == {topics.INVALID: {}, topics.LASER_SAMPLE: {"invalid": 4}, "eventlog/other": {"invalid": 1}}


@pytest.mark.parametrize("damage", ["garbage", "stamp 2^64-1", "stamp 2^63", "stamp before 1970"])
def test_an_invalid_payload_is_counted_once_as_invalid_not_also_as_a_gap(bus, cli, tmp_path: Path,
                                                                         damage: str) -> None:
    """Seq 0-9 with 3 and 4 invalid: 8 messages, 2 invalid, no gap (the attachment carries an unreadable
    payload's seq); an invalid message is logged at its receive time on the session's clock, not at a stamp."""
    stamps = {"stamp 2^64-1": 2**64 - 1, "stamp 2^63": 2**63, "stamp before 1970": -1}

    def payload(seq: int) -> bytes:
        if seq not in (3, 4):
            return encode(laser(seq, START_NS + seq * 1_000_000))
        if damage == "garbage":
            return b"\x00\xff not json"
        return encode(laser(seq, START_NS)).replace(b'"stamp_ns":%d' % START_NS, b'"stamp_ns":%d' % stamps[damage])

    def publish(publisher: EventPublisher) -> int:
        for seq in range(10):
            publisher.publish_bytes(topics.LASER_SAMPLE, payload(seq), LaserSample.__schema__, seq=seq)
        return 10

    stats = _record(bus, tmp_path / "log.mcap", publish)
    laser_stats = stats[topics.LASER_SAMPLE]
    assert (laser_stats.messages, laser_stats.invalid, laser_stats.gaps, laser_stats.restarts) == (8, 2, 0, 0)
    topic = {t["topic"]: t for t in json.loads(cli("info", "--json", tmp_path / "log.mcap").ok().stdout)["topics"]}
    assert topic[topics.LASER_SAMPLE]["losses"] == {"invalid": 2}
    with LogReader(tmp_path / "log.mcap") as reader:
        invalid = list(reader.messages([topics.INVALID]))
        assert reader.contents.statistics.message_end_time < START_NS + 60 * 10**9
    assert len(invalid) == 2
    for m in invalid:
        assert START_NS <= m.log_time == m.event.header.stamp_ns < START_NS + 60 * 10**9
        assert damage == "garbage" or "stamp_ns" in m.event.error


def test_gaps_and_restarts_in_a_topics_seq_are_counted_and_shown_by_info(bus, cli, tmp_path: Path) -> None:
    seqs = [0, 1, 2, 5, 6, 9, 0, 1]

    def publish(publisher: EventPublisher) -> int:
        for i, seq in enumerate(seqs):
            publisher.publish(topics.LASER_SAMPLE, laser(seq, START_NS + i * 1_000_000))
        return len(seqs)

    stats = _record(bus, tmp_path / "log.mcap", publish)
    assert (stats[topics.LASER_SAMPLE].gaps, stats[topics.LASER_SAMPLE].restarts) == (4, 1)
    recording = json.loads(_metadata(tmp_path / "log.mcap")[RECORDING_METADATA][topics.LASER_SAMPLE])
    assert (recording["gaps"], recording["restarts"], recording["messages"]) == (4, 1, 8)
    assert "gaps 4, restarts 1" in cli("info", tmp_path / "log.mcap").ok().flat
    topic = json.loads(cli("info", "--json", tmp_path / "log.mcap").ok().stdout)["topics"][0]
    assert topic["losses"] == {"gaps": 4, "restarts": 1} and topic["messages"] == 8


def test_queue_full_drops_are_counted_exactly_and_shown_by_info(bus, cli, tmp_path: Path) -> None:
    def publish(publisher: EventPublisher) -> int:
        for seq in range(40):
            publisher.publish(topics.LASER_SAMPLE, laser(seq, START_NS + seq * 1_000_000))
            if seq % 8 == 0:
                publisher.publish(topics.KINECT_DEPTH, _image(seq // 8, 8192))  # never fits the queue
        return 45

    stats = _record(bus, tmp_path / "log.mcap", publish, queue_bytes=4096)
    depth, samples = stats[topics.KINECT_DEPTH], stats[topics.LASER_SAMPLE]
    assert (depth.messages, depth.dropped) == (0, 5)
    assert samples.messages + samples.dropped == 40 and samples.gaps == 0
    recording = json.loads(_metadata(tmp_path / "log.mcap")[RECORDING_METADATA][topics.KINECT_DEPTH])
    assert recording["dropped"] == 5
    assert "dropped 5" in cli("info", tmp_path / "log.mcap").ok().flat
    info = json.loads(cli("info", "--json", tmp_path / "log.mcap").ok().stdout)
    losses = {t["topic"]: t["losses"] for t in info["topics"]}
    assert losses[topics.KINECT_DEPTH] == {"dropped": 5}


def test_a_burst_into_a_small_queue_loses_nothing_silently(bus, tmp_path: Path) -> None:
    payloads = [encode(laser(seq, START_NS + seq * 1_000_000)) for seq in range(3000)]

    def publish(publisher: EventPublisher) -> int:
        for payload in payloads:
            publisher.publish_bytes(topics.LASER_SAMPLE, payload, LaserSample.__schema__)
        return len(payloads)

    stats = _record(bus, tmp_path / "log.mcap", publish, queue_bytes=2000)[topics.LASER_SAMPLE]
    with LogReader(tmp_path / "log.mcap") as reader:
        kept = [m.sequence for m in reader.messages(raw=True)]
    assert stats.messages == len(kept) and stats.messages + stats.dropped == 3000
    assert kept == sorted(kept) and stats.gaps == 0  # each loss counted once, under its cause: the queue


def test_payloads_over_the_size_limit_are_refused_and_counted(bus, tmp_path: Path) -> None:
    def publish(publisher: EventPublisher) -> int:
        publisher.publish(topics.KINECT_DEPTH, _image(0, 512))
        publisher.publish(topics.KINECT_DEPTH, _image(1, 4096))
        return 2

    stats = _record(bus, tmp_path / "log.mcap", publish, max_payload=2048)[topics.KINECT_DEPTH]
    assert (stats.messages, stats.oversized, stats.dropped) == (1, 1, 0)
    recording = msgspec.json.decode(_metadata(tmp_path / "log.mcap")[RECORDING_METADATA][topics.KINECT_DEPTH])
    assert recording["oversized"] == 1


def test_a_publisher_on_the_invalid_channel_is_kept_as_invalid_and_recording_goes_on(bus, tmp_path: Path) -> None:
    def publish(publisher: EventPublisher) -> int:
        publisher.publish(topics.INVALID, laser(0, START_NS))
        publisher.publish_bytes(topics.LASER_SAMPLE, b"not json", LaserSample.__schema__)
        for seq in range(5):
            publisher.publish(topics.LASER_SAMPLE, laser(seq, START_NS + seq))
        return 7

    stats = _record(bus, tmp_path / "log.mcap", publish)
    assert stats[topics.LASER_SAMPLE].messages == 5 and stats[topics.LASER_SAMPLE].invalid == 1
    with LogReader(tmp_path / "log.mcap") as reader:
        invalid = [e for _, e in reader.events([topics.INVALID])]
    assert [e.topic for e in invalid] == [topics.INVALID, topics.LASER_SAMPLE]
    assert "recorder's own channel" in invalid[0].error and invalid[0].payload == encode(laser(0, START_NS))


def test_losses_at_the_tail_are_counted_from_the_announced_last_seq(bus, cli, tmp_path: Path) -> None:
    listener, connector = bus

    def publish(publisher: EventPublisher) -> int:
        for seq in range(5):  # put without the publisher's own announcements (the seq is in the header) ...
            publisher.publish_bytes(topics.LASER_SAMPLE, encode(laser(seq, START_NS + seq)), LaserSample.__schema__)
        # ... so this one stands for its end-of-stream record: seqs 5..9 were lost upstream, only it tells of them
        connector.put(f"{LAST_SEQ_ROOT}/{topics.LASER_SAMPLE}", b"9")
        connector.put("eventlog/foreign", b'{"header":{"seq":0,"stamp_ns":1}}',
                      encoding=zenoh.Encoding.APPLICATION_JSON.with_schema(LaserSample.__schema__))
        return 6

    stats = _record(bus, tmp_path / "log.mcap", publish)
    sample = stats[topics.LASER_SAMPLE]
    assert (sample.messages, sample.gaps, sample.dropped, sample.tail_known) == (5, 5, 0, True)
    assert not stats["eventlog/foreign"].tail_known
    info = {t["topic"]: t for t in json.loads(cli("info", "--json", tmp_path / "log.mcap").ok().stdout)["topics"]}
    assert info[topics.LASER_SAMPLE]["losses"] == {"gaps": 5} and info[topics.LASER_SAMPLE]["tail_known"]
    assert info["eventlog/foreign"]["tail_known"] is False
    assert "tail unknown" in cli("info", tmp_path / "log.mcap").ok().flat


def test_an_announcement_before_a_restart_is_not_the_new_run_s_end(bus, tmp_path: Path) -> None:
    """A producer ran seqs 0-99 and announced 99; it started again from 0 and the recording ended before the new
    run announced its end: one restart, no gap (the old run's 99 says nothing of where the new one ended)."""
    listener, connector = bus

    def publish(publisher: EventPublisher) -> int:
        for seq in range(100):
            publisher.publish_bytes(topics.LASER_SAMPLE, encode(laser(seq, START_NS + seq)), LaserSample.__schema__)
        connector.put(f"{LAST_SEQ_ROOT}/{topics.LASER_SAMPLE}", b"99")
        time.sleep(0.3)  # taken before the new run's first message
        for seq in range(30):
            publisher.publish_bytes(topics.LASER_SAMPLE, encode(laser(seq, START_NS + 1000 + seq)),
                                    LaserSample.__schema__)
        return 130

    sample = _record(bus, tmp_path / "log.mcap", publish)[topics.LASER_SAMPLE]
    assert (sample.messages, sample.restarts, sample.gaps) == (130, 1, 0)  # (its close may announce 29 in time)


def test_topics_past_the_channel_cap_are_refused_counted_and_recording_goes_on(bus, tmp_path: Path) -> None:
    def publish(publisher: EventPublisher) -> int:
        for i in range(6):
            publisher.publish(f"eventlog/many/{i}", laser(0, START_NS + i))
        for seq in range(1, 4):
            publisher.publish("eventlog/many/0", laser(seq, START_NS + 10 + seq))
        return 9

    listener, connector = bus
    recorder = Recorder(listener, tmp_path / "log.mcap", max_channels=3)
    publisher = EventPublisher(connector)
    wait_until_connected(connector)
    publish(publisher)
    deadline = time.monotonic() + 10
    while recorder.taken + recorder.refused["channels"] < 9:
        assert time.monotonic() < deadline
        time.sleep(0.01)
    publisher.close()
    stats = recorder.stop()
    assert sorted(stats) == ["eventlog/many/0", "eventlog/many/1", "eventlog/many/2"]
    assert stats["eventlog/many/0"].messages == 4 and recorder.refused["channels"] == 3
    assert _metadata(tmp_path / "log.mcap")["recorder"]["refused_channels"] == "3"


def test_a_flood_from_a_plain_dropping_publisher_counts_every_loss_once(bus, tmp_path: Path) -> None:
    listener, connector = bus
    count = 20_000
    recorder = Recorder(listener, tmp_path / "flood.mcap", queue_bytes=20_000)
    publisher = connector.declare_publisher(topics.LASER_SAMPLE, congestion_control=zenoh.CongestionControl.DROP)
    wait_until_connected(connector)
    encoding = zenoh.Encoding.APPLICATION_JSON.with_schema(LaserSample.__schema__)
    for seq in range(count):
        publisher.put(encode(laser(seq, START_NS + seq * 1000)), encoding=encoding)
    # the end-of-stream record, blocking as eventlog's publishers send it (dropped, the tail would be unknown)
    connector.put(f"{LAST_SEQ_ROOT}/{topics.LASER_SAMPLE}", str(count - 1).encode(),
                  congestion_control=zenoh.CongestionControl.BLOCK)
    time.sleep(1.0)
    publisher.undeclare()
    s = recorder.stop()[topics.LASER_SAMPLE]
    assert s.dropped > 0 and s.tail_known and s.restarts == 0
    assert s.messages + s.dropped + s.gaps == count, s


def test_foreign_schemas_past_the_cap_are_refused_counted_and_recording_goes_on(bus, tmp_path: Path) -> None:
    listener, connector = bus
    recorder = Recorder(listener, tmp_path / "schemas.mcap", ["**"], max_schemas=2)
    wait_until_connected(connector)
    for i in range(4):
        for _ in range(2):
            connector.put(f"foreign/{i}", b"{}", encoding=zenoh.Encoding.APPLICATION_JSON.with_schema(f"x.Type{i}"))
    deadline = time.monotonic() + 10
    while recorder.taken < 8:
        assert time.monotonic() < deadline, recorder.taken
        time.sleep(0.01)
    stats = recorder.stop()
    assert recorder.refused["schemas"] == 4
    assert {t: s.messages for t, s in stats.items()} == {"foreign/0": 2, "foreign/1": 2, "foreign/2": 0, "foreign/3": 0}
    with LogReader(tmp_path / "schemas.mcap") as reader:
        assert sorted(s.name for s in reader.contents.schemas.values()) == ["x.Type0", "x.Type1"]
