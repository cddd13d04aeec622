"""Fault 5: garbage on the bus.

Random bytes, valid JSON of the wrong schema, nesting deep enough to break a recursive decoder,
headers outside MCAP's ranges, foreign encodings, a payload over the 16 MiB limit and key
expressions with odd characters all go into one ``eventlog record`` process. Each must be kept on
``eventlog/_invalid`` or refused with a count, odd keys recorded as topics of their own, and the
recorder must live on to record what comes after; the file must then read, view and recover,
writing nowhere but the outputs asked for.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import zenoh

from eventlog.bus.recorder import MAX_PAYLOAD
from eventlog.files.codec import encode
from eventlog.files.info import describe
from eventlog.files.reader import LogReader
from eventlog.runtime.recording import FlowControl
from schemas import Header, InvalidMessage, LaserSample, LeapFrame, Vector3, topics
from tests.faults_support import laser_payload, one_line, publisher_to, run_cli, start_recorder, stop_recorder

LASER = LaserSample.__schema__
ZERO = Vector3(0.0, 0.0, 0.0)
LEAP = encode(LeapFrame(header=Header(seq=0, stamp_ns=0), palm_position=ZERO, palm_normal=ZERO, palm_direction=ZERO,
                        fingertips=[], grab_strength=0.0, pinch_strength=0.0))
INVALID = [
    ("eventlog/garbage/random", np.random.default_rng(5).bytes(300), LASER),
    ("eventlog/garbage/no_schema", b'{"header": {"seq": 0, "stamp_ns": 0}}', ""),
    ("eventlog/garbage/unknown_schema", b"[" * 100_000, "foreign.Thing"),
    ("eventlog/garbage/wrong_schema", LEAP, LASER),
    ("eventlog/garbage/null", b"null", LASER),
    ("eventlog/garbage/deep", b'{"header":' * 50_000, LASER),
    ("eventlog/garbage/negative_stamp",
     b'{"header":{"seq":0,"stamp_ns":-5},"pan_rad":0,"tilt_rad":0,"range_m":1}', LASER),
    ("eventlog/garbage/not_utf8", b'{"header":{"seq":0,"stamp_ns":0,"frame_id":"\xff\xfe"},"pan_rad":0}', LASER),
]
ODD_KEYS = ["eventlog/odd/with space", "eventlog/odd/ünïcødé", "eventlog/odd/..", "eventlog/odd/<a>|\"';",
            "eventlog/odd/%2e%2e%2f", "eventlog/odd/a\\b", "eventlog/odd/-_.~+=,@!"]
FOREIGN = [("eventlog/garbage/text", b"hello", zenoh.Encoding.TEXT_PLAIN),
           ("eventlog/garbage/octets", bytes(range(256)), zenoh.Encoding.APPLICATION_OCTET_STREAM)]
SWITCHED = "eventlog/garbage/switched"
AFTER = "eventlog/garbage/after"


def _files_under(folder: Path) -> set[Path]:
    return {p for p in folder.rglob("*")}


def test_garbage_is_kept_or_refused_and_the_recorder_lives_on(tmp_path: Path) -> None:
    output = tmp_path / "garbage.mcap"
    recorder, endpoint = start_recorder(output)
    with publisher_to(endpoint) as (session, publisher):
        flow = FlowControl(session, window=0)
        for key, payload, schema in INVALID:
            publisher.publish_bytes(key, payload, schema)
        for key, payload, encoding in FOREIGN:
            session.put(key, payload, encoding=encoding)
        publisher.publish_bytes(SWITCHED, laser_payload(0), LASER)
        publisher.publish_bytes(SWITCHED, LEAP, LeapFrame.__schema__)
        publisher.publish_bytes("eventlog/garbage/huge", b"x" * (MAX_PAYLOAD + 1), LASER)
        for key in ODD_KEYS:
            publisher.publish_bytes(key, laser_payload(0), LASER)
        publisher.publish_bytes(AFTER, laser_payload(0), LASER)
        publisher.publish_bytes(AFTER, laser_payload(1), LASER)
        flow.wait(len(INVALID) + len(FOREIGN) + 2 + len(ODD_KEYS) + 2, timeout_s=20)  # all but the huge one
        flow.close()
    code, out, err = stop_recorder(recorder)
    assert code == 0, err

    info = describe(output)
    by_topic = {t["topic"]: t for t in info["topics"]}
    expected_invalid = len(INVALID) + len(FOREIGN) + 1
    assert by_topic[topics.INVALID]["messages"] == expected_invalid
    for key, _, _ in [*INVALID, *FOREIGN]:  # nothing of theirs written on a channel, but shown with its loss
        assert by_topic[key]["messages"] == 0 and by_topic[key]["losses"] == {"invalid": 1}, key
    assert by_topic["eventlog/garbage/huge"]["losses"] == {"oversized": 1}
    assert by_topic[SWITCHED]["messages"] == 1 and by_topic[SWITCHED]["losses"] == {"invalid": 1}
    for key in ODD_KEYS:
        assert by_topic[key]["messages"] == 1, key
    assert by_topic[AFTER]["messages"] == 2
    with LogReader(output) as reader:
        kept = {e.topic: e for _, e in reader.events([topics.INVALID]) if isinstance(e, InvalidMessage)}
    assert kept["eventlog/garbage/random"].payload == INVALID[0][1]  # kept whole
    assert "foreign.Thing" in kept["eventlog/garbage/unknown_schema"].error
    assert "encoding" in kept["eventlog/garbage/text"].error
    assert "out of range" in kept["eventlog/garbage/negative_stamp"].error

    before = _files_under(tmp_path)
    outputs = tmp_path / "outputs"
    outputs.mkdir()
    for args in (["info", output], ["view", output, "-o", outputs / "garbage.rrd"],
                 ["recover", output, "-o", outputs / "recovered.mcap"]):
        result = run_cli(*args)
        assert result.returncode == 0 and one_line(result.stderr), (args, result.stderr)
    assert _files_under(tmp_path) - before == {outputs, outputs / "garbage.rrd", outputs / "recovered.mcap"}
