"""The default layout written into the .rrd: views only for what the recording holds."""

from __future__ import annotations

from pathlib import Path

from rerun.chunk import RrdReader

from eventlog.view import convert
from tests.view_logs import write_session


def views(rrd: Path) -> list[tuple[str, str]]:
    """(view class, origin) of every view in the file's blueprint."""
    reader = RrdReader(rrd)
    found = []
    for chunk in reader.stream(store=reader.blueprints()[0]):
        if chunk.entity_path.startswith("/view/") and chunk.entity_path.count("/") == 2:  # not its properties
            batch = chunk.to_record_batch()
            cell = {name.split(":")[-1]: batch.column(name).to_pylist()[0][0] for name in batch.schema.names
                    if name.startswith("ViewBlueprint:")}
            found.append((cell["class_identifier"], cell["space_origin"]))
    return sorted(found)


def test_the_layout_has_scene_image_series_and_logs(tmp_path: Path) -> None:
    convert([write_session(tmp_path / "s.mcap")], tmp_path / "s.rrd")
    assert views(tmp_path / "s.rrd") == [("2D", "world/kinect/image"), ("3D", "world"), ("TextDocument", "reports"),
                                         ("TextLog", "log"), ("TimeSeries", "plots/laser_button_0-1"),
                                         ("TimeSeries", "plots/laser_range_m"), ("TimeSeries", "plots/leap_grab_0-1"),
                                         ("TimeSeries", "plots/leap_palm_mm"),
                                         ("TimeSeries", "plots/mobile_joints")]


def test_the_layout_leaves_out_empty_views(tmp_path: Path) -> None:
    session = write_session(tmp_path / "s.mcap")
    convert([session], tmp_path / "leap.rrd", topics=["eventlog/leap/hand"])
    assert views(tmp_path / "leap.rrd") == [("3D", "world"), ("TextDocument", "reports"),
                                            ("TimeSeries", "plots/leap_grab_0-1"), ("TimeSeries", "plots/leap_palm_mm")]
