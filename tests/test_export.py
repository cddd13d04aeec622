"""``eventlog export`` and ``log.to_arrow``: one table per topic, flattened fields, images kept out or referenced."""

from __future__ import annotations

import base64
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

import eventlog
from eventlog.files import export as export_module
from schemas import Header, RawImage, topics
from tests.log_support import laser, stream, write_log


def _image(seq: int) -> RawImage:
    pixels = (np.arange(12, dtype=np.uint16).reshape(3, 4) + seq).tobytes()
    return RawImage(header=Header(seq=seq, stamp_ns=1_000 + seq, frame_id="kinect"), width=4, height=3,
                    encoding="16UC1", step=8, data=pixels)


def test_parquet_tables_hold_flattened_fields_and_log_time(cli, tmp_path: Path) -> None:
    path = write_log(tmp_path / "a.mcap", stream(30, 1_000_000))
    cli("export", path, "-o", tmp_path / "out").ok()
    samples = pq.read_table(tmp_path / "out" / "eventlog.laser.sample.parquet")
    assert samples.num_rows == 30
    assert samples.column_names == ["log_time", "header.seq", "header.stamp_ns", "header.frame_id", "pan_rad",
                                    "tilt_rad", "range_m"]
    gestures = pd.read_parquet(tmp_path / "out" / "eventlog.leap.gesture.parquet")
    assert list(gestures["position.z"]) == [0.0, 1.0, 2.0]
    assert (gestures["log_time"] == gestures["header.stamp_ns"]).all()


def test_images_are_left_out_inline_or_written_as_files(cli, tmp_path: Path) -> None:
    path = write_log(tmp_path / "i.mcap", [(topics.KINECT_DEPTH, _image(s)) for s in range(3)])
    cli("export", path, "-o", tmp_path / "none").ok()
    assert "data" not in pq.read_table(tmp_path / "none" / "eventlog.kinect.depth.parquet").column_names
    cli("export", path, "-o", tmp_path / "inline", "--images", "inline").ok()
    inline = pq.read_table(tmp_path / "inline" / "eventlog.kinect.depth.parquet")
    assert inline.column("data").to_pylist()[2] == _image(2).data
    cli("export", path, "-o", tmp_path / "csv", "--format", "csv", "--images", "files").ok()
    frame = pd.read_csv(tmp_path / "csv" / "eventlog.kinect.depth.csv")
    assert (tmp_path / "csv" / frame["data"][1]).read_bytes() == _image(1).data
    with eventlog.open(path) as log:
        stamps, pixels = zip(*log.images(topics.KINECT_DEPTH))
        assert pixels[2].shape == (3, 4) and pixels[2].dtype == np.uint16 and pixels[2][2, 3] == 13
        assert log.to_arrow(topics.KINECT_DEPTH, images=True).column("data").to_pylist()[0] == _image(0).data


def test_lists_are_json_in_csv(cli, tmp_path: Path) -> None:
    from schemas import CameraCalibration

    calibration = CameraCalibration(header=Header(seq=0, stamp_ns=5), width=4, height=3, K=[1.0] * 9, P=[2.0] * 12)
    path = write_log(tmp_path / "c.mcap", [(topics.KINECT_CALIBRATION, calibration)])
    cli("export", path, "-o", tmp_path / "out", "--format", "csv").ok()
    frame = pd.read_csv(tmp_path / "out" / "eventlog.kinect.calibration.csv")
    assert json.loads(frame["K"][0]) == [1.0] * 9


def test_batches_are_bounded_and_tables_streamed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(export_module, "BATCH_ROWS", 7)
    path = write_log(tmp_path / "a.mcap", stream(50, 1_000_000))
    written = export_module.export(path, tmp_path / "out", topics=[topics.LASER_SAMPLE])
    assert [(w.topic, w.rows) for w in written] == [(topics.LASER_SAMPLE, 50)]
    parquet = pq.ParquetFile(tmp_path / "out" / "eventlog.laser.sample.parquet")
    assert parquet.metadata.num_row_groups == 8  # 7 full batches of 7 and the last one


@pytest.mark.parametrize("fmt", ["parquet", "csv"])
def test_stamps_up_to_the_mcap_maximum_export_as_uint64(cli, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                        fmt: str) -> None:
    monkeypatch.setattr(export_module, "BATCH_ROWS", 2)  # the largest stamps come after the columns are typed
    stamps = [1_000, 5_000, 2**63 - 1, 2**63, 2**64 - 1]
    path = write_log(tmp_path / "s.mcap", [(topics.LASER_SAMPLE, laser(seq, st)) for seq, st in enumerate(stamps)])
    cli("export", path, "-o", tmp_path / "out", "--format", fmt).ok()
    table = tmp_path / "out" / f"eventlog.laser.sample.{fmt}"
    if fmt == "parquet":
        read = pq.read_table(table)
        assert str(read.schema.field("log_time").type) == str(read.schema.field("header.stamp_ns").type) == "uint64"
        assert read.column("header.stamp_ns").to_pylist() == read.column("log_time").to_pylist() == stamps
    else:
        lines = table.read_text().splitlines()[1:]
        assert [int(line.split(",")[0]) for line in lines] == stamps
    with eventlog.open(path) as log:
        assert log.to_arrow(topics.LASER_SAMPLE).column("log_time").to_pylist() == stamps


@pytest.mark.parametrize(("args", "message"), [
    (["--format", "xlsx"], "--format must be one of parquet, csv"),
    (["--images", "all"], "--images must be one of none, inline, files"),
    (["--format", "csv", "--images", "inline"], "needs --format parquet"),
    (["--topics", "nope"], "no topic nope"),
])
def test_bad_options_are_one_line_errors(cli, tmp_path: Path, args: list[str], message: str) -> None:
    path = write_log(tmp_path / "a.mcap", stream(3, 1_000_000))
    assert message in cli("export", path, "-o", tmp_path / "out", *args).one_line_error()


def test_existing_tables_are_kept_without_force(cli, tmp_path: Path) -> None:
    path = write_log(tmp_path / "a.mcap", stream(3, 1_000_000))
    cli("export", path, "-o", tmp_path / "out").ok()
    assert "already exists" in cli("export", path, "-o", tmp_path / "out").one_line_error()
    cli("export", path, "-o", tmp_path / "out", "--force").ok()
    (tmp_path / "file").write_text("x")
    assert "is not a directory" in cli("export", path, "-o", tmp_path / "file").one_line_error()


def test_topics_that_make_one_table_name_are_refused_before_anything_is_written(cli, tmp_path: Path) -> None:
    path = write_log(tmp_path / "a.mcap", [("a/b", laser(0, 1_000)), ("a.b", laser(1, 2_000)), ("c", laser(2, 3_000))])
    message = cli("export", path, "-o", tmp_path / "out").one_line_error()
    assert "topics 'a.b' and 'a/b' make one table name (a.b): export them to separate folders" in message
    assert not (tmp_path / "out").exists()
    cli("export", path, "-o", tmp_path / "one", "--topics", "a/b", "--topics", "c").ok()
    assert sorted(p.name for p in (tmp_path / "one").iterdir()) == ["a.b.parquet", "c.parquet"]


def test_a_payload_no_reader_decodes_is_exported_whole(cli, tmp_path: Path) -> None:
    """A CBOR channel (a foreign encoding): its payloads are the table's ``data`` column, binary in Parquet and
    base64 in CSV, not left out."""
    from mcap.writer import Writer

    payloads = [bytes([0xA1, 0x61, 0x78, i]) for i in range(3)]
    with open(tmp_path / "cbor.mcap", "wb") as f:
        writer = Writer(f)
        writer.start()
        channel = writer.register_channel("odd", "cbor", 0)
        for i, data in enumerate(payloads):
            writer.add_message(channel, log_time=i + 1, data=data, publish_time=i + 1)
        writer.finish()
    cli("export", tmp_path / "cbor.mcap", "-o", tmp_path / "pq").ok()
    assert pq.read_table(tmp_path / "pq" / "odd.parquet").to_pylist() == [
        {"log_time": i + 1, "data": data} for i, data in enumerate(payloads)]
    cli("export", tmp_path / "cbor.mcap", "-o", tmp_path / "csv", "--format", "csv").ok()
    assert list(pd.read_csv(tmp_path / "csv" / "odd.csv")["data"]) == [base64.b64encode(d).decode() for d in payloads]
