"""``eventlog view`` conversion: a known synthetic log read back from the .rrd with rerun's dataframe API."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import ChunkStore, RrdReader

from eventlog.errors import EventlogError
from eventlog.files.writer import LogWriter
from eventlog.view import convert, kinect, room
from eventlog.view.blueprint import eye, plot_name
from eventlog.view.laser import inlier_mask
from schemas import RawImage, topics
from tests.view_logs import (
    DEPTH_FRAMES,
    FOREIGN_TOPIC,
    HEIGHT,
    LEAP_FRAMES,
    SAMPLES,
    TRIALS,
    UNKNOWN_TOPIC,
    WIDTH,
    drag,
    header,
    write_session,
)


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_session(tmp_path_factory.mktemp("view") / "session.mcap")


@pytest.fixture(scope="module")
def store(session: Path, tmp_path_factory: pytest.TempPathFactory) -> ChunkStore:
    output = tmp_path_factory.mktemp("rrd") / "session.rrd"
    convert([session], output)
    return RrdReader(output).stream().collect()


def table(store: ChunkStore, entity: str, index: str = "sim_time") -> pa.Table:
    return store.reader(index=index, contents=entity).to_arrow_table()


EXPECTED_ROWS = {
    "/world/kinect/image/depth": TRIALS * DEPTH_FRAMES,
    "/world/kinect/points": TRIALS * DEPTH_FRAMES,
    "/world/kinect/image/collar_box": TRIALS,
    "/world/kinect/image/lapel_scores": TRIALS,
    "/world/kinect/image/maxima": TRIALS,
    "/world/kinect/maxima": TRIALS,
    "/world/grasps/user": TRIALS,
    "/world/kinect/image/grasps/user/axis": TRIALS,
    "/world/leap/palm": TRIALS * LEAP_FRAMES,
    "/world/leap/trajectory/raw": TRIALS,
    "/world/leap/trajectory/filtered": TRIALS,
    "/plots/leap_palm_mm/filtered": TRIALS * LEAP_FRAMES + TRIALS - 1,  # a clear between trials
    "/world/leap/taps": TRIALS,
    "/plots/leap_palm_mm/raw": TRIALS * LEAP_FRAMES + TRIALS - 1,
    "/plots/laser_range_m/range": TRIALS * SAMPLES + TRIALS - 1,
    "/world/laser/spot": TRIALS * (SAMPLES - SAMPLES // 10),
    "/world/laser/drag/inliers": TRIALS,
    "/world/laser/grasp/frame": TRIALS,
    "/world/laser/grasp/plane": TRIALS,
    "/world/laser/grasp/region": TRIALS,
    "/plots/mobile_joints/j1": TRIALS + TRIALS - 1,
    "/world/robots/teach_arm/target": TRIALS * LEAP_FRAMES,
    "/world/robots/teach_arm/target_path": TRIALS,
    "/world/truth/shirt": TRIALS,
    "/world/truth/object/box": TRIALS,
    "/world/kinect/image/truth/collar_box": TRIALS,
    "/log/trial": TRIALS,
    "/log/eventlog/_invalid": TRIALS,
    f"/log/{UNKNOWN_TOPIC}": TRIALS,
    f"/log/{FOREIGN_TOPIC}": TRIALS,
    "/world/kinect": 1,
    "/world/kinect/image": 1,
    "/world/kinect/poses/other/pose": 1,
}


@pytest.mark.parametrize("entity", sorted(EXPECTED_ROWS))
def test_entities_hold_the_expected_rows(store: ChunkStore, entity: str) -> None:
    assert table(store, entity).num_rows == EXPECTED_ROWS[entity]


def test_rows_sit_on_the_trial_timeline(store: ChunkStore) -> None:
    palm = table(store, "/world/leap/palm", index="trial")
    assert sorted(set(palm.column("trial").to_pylist())) == list(range(TRIALS))
    assert table(store, "/world/kinect", index="trial").num_rows == 0  # the pose came before any trial


def test_sim_time_is_the_header_stamp(store: ChunkStore) -> None:
    stamps = table(store, "/world/kinect/image/depth").column("sim_time").cast(pa.int64()).to_pylist()
    assert stamps == [(1 + 10 * t) * 10**9 + i * 33 * 10**6 for t in range(TRIALS) for i in range(DEPTH_FRAMES)]


def test_point_cloud_is_the_valid_subsampled_depth(store: ChunkStore) -> None:
    cloud = table(store, "/world/kinect/points").column("/world/kinect/points:Points3D:positions").to_pylist()[0]
    points = np.array(cloud)
    assert len(points) == (HEIGHT // 4) * (WIDTH // 4 - 1)  # the first column has no depth
    assert points[:, 2].min() == pytest.approx(1.004) and points[:, 2].max() == pytest.approx(1.060)


def test_unknown_and_foreign_channels_are_text(store: ChunkStore) -> None:
    status = table(store, f"/log/{UNKNOWN_TOPIC}").column(f"/log/{UNKNOWN_TOPIC}:TextLog:text").to_pylist()
    assert status[0] == ['acme.Status: {"ok": true, "trial": 0}']
    blob = table(store, f"/log/{FOREIGN_TOPIC}").column(f"/log/{FOREIGN_TOPIC}:TextLog:text").to_pylist()
    assert blob[0] == ["protobuf message, schema acme.Blob, 4 B"]


def test_the_file_carries_a_blueprint(session: Path, tmp_path: Path) -> None:
    output = tmp_path / "out.rrd"
    convert([session], output)
    assert len(RrdReader(output).blueprints()) == 1


def test_drag_spots_split_into_inliers_and_outliers() -> None:
    group, grasp = drag(0, 0)
    points = np.array([[p.x, p.y, p.z] for p in group.points])
    region = np.array([[p.x, p.y, p.z] for p in grasp.region])
    keep = inlier_mask(points, region, np.array([1.0, 0.0, 0.0]))
    assert keep.sum() == len(region) and keep.size - keep.sum() == grasp.outliers
    assert not keep[5] and not keep[-1]


def test_topic_filter_keeps_only_matching_topics(session: Path, tmp_path: Path) -> None:
    stats = convert([session], tmp_path / "leap.rrd", topics=["eventlog/leap/*"])
    assert set(stats.drawn) == {"eventlog.LeapFrame", "eventlog.LeapGesture", "foxglove.FrameTransform"}
    assert stats.messages == TRIALS * (LEAP_FRAMES + 1) + 1


def test_topic_filter_matching_nothing_is_an_error(session: Path, tmp_path: Path) -> None:
    with pytest.raises(EventlogError, match="no topic .* matches --topics nothing/here"):
        convert([session], tmp_path / "none.rrd", topics=["nothing/here"])
    assert not list(tmp_path.iterdir())


def test_several_files_merge_in_time(session: Path, tmp_path: Path) -> None:
    results = tmp_path / "results.mcap"
    with LogWriter(results) as w:
        w.write(topics.KINECT_DEPTH, RawImage(header=header(99, 5 * 10**9), width=2, height=1, encoding="16UC1",
                                              step=4, data=b"\x01\x00\x02\x00"))
    stats = convert([session, results], tmp_path / "both.rrd")
    assert stats.rows["world/kinect/image/depth"] == TRIALS * DEPTH_FRAMES + 1


def test_cut_file_shows_what_precedes_the_cut(tmp_path: Path) -> None:
    cut = write_session(tmp_path / "cut.mcap", cut=True)
    whole = write_session(tmp_path / "whole.mcap")
    stats = convert([cut], tmp_path / "cut.rrd")
    assert "cut short" in stats.cut[cut]
    assert 0 < stats.messages < convert([whole], tmp_path / "whole.rrd").messages
    notes = table(RrdReader(tmp_path / "cut.rrd").stream().collect(), "/log/eventlog_view")
    assert "shown up to the cut" in notes.column("/log/eventlog_view:TextLog:text").to_pylist()[0][0]


def test_undrawable_event_becomes_a_warning(tmp_path: Path) -> None:
    bad = tmp_path / "bad.mcap"
    with LogWriter(bad) as w:
        w.write(topics.KINECT_DEPTH, RawImage(header=header(0, 0), width=640, height=480, encoding="16UC1",
                                              step=1280, data=b"\x00" * 10))
    stats = convert([bad], tmp_path / "bad.rrd")
    assert stats.as_text == {"foxglove.RawImage": 1}
    text = table(RrdReader(tmp_path / "bad.rrd").stream().collect(), "/log/eventlog/kinect/depth")
    assert "10 bytes, 614400 expected" in text.column("/log/eventlog/kinect/depth:TextLog:text").to_pylist()[0][0]


def test_not_an_mcap_file_is_an_error(tmp_path: Path) -> None:
    text = tmp_path / "notes.txt"
    text.write_text("hello")
    with pytest.raises(EventlogError, match="not an MCAP file"):
        convert([text], tmp_path / "x.rrd")


def test_output_that_cannot_be_written_is_an_error(session: Path, tmp_path: Path) -> None:
    with pytest.raises(EventlogError, match="no such directory"):
        convert([session], tmp_path / "missing" / "x.rrd")
    existing = tmp_path / "x.rrd"
    existing.write_bytes(b"keep")
    with pytest.raises(EventlogError, match="already exists"):
        convert([session], existing)
    assert existing.read_bytes() == b"keep"
    convert([session], existing, force=True)
    assert RrdReader(existing).recordings() and sorted(p.name for p in tmp_path.iterdir()) == ["x.rrd"]
    with pytest.raises(EventlogError, match="is also an input"):
        convert([session], session, force=True)


def test_grasp_axis_is_projected_into_the_image(store: ChunkStore) -> None:
    entity = "/world/kinect/image/grasps/user/axis"
    origin = table(store, entity).column(f"{entity}:Arrows2D:origins").to_pylist()[0][0]
    vector = table(store, entity).column(f"{entity}:Arrows2D:vectors").to_pylist()[0][0]
    # user grasp at world (0.1, 0.05, 0.05), theta 0.2; camera 1.5 m up looking down: x_cam = x, y_cam = -y
    assert origin == pytest.approx([60 * 0.1 / 1.45 + 32, -60 * 0.05 / 1.45 + 24], abs=1e-4)
    assert vector == pytest.approx([60 * 0.06 * np.cos(0.2) / 1.45, -60 * 0.06 * np.sin(0.2) / 1.45], abs=1e-4)


def test_grasp_frame_has_the_instructed_rotation(store: ChunkStore) -> None:
    entity = "/world/laser/grasp/frame"
    q = table(store, entity).column(f"{entity}:Transform3D:quaternion").to_pylist()[0][0]
    # R_Obj columns x = (0, 0, -1), y = (0, 1, 0), z = (1, 0, 0): a quarter turn about +y
    assert np.abs(q) == pytest.approx([0.0, np.sqrt(0.5), 0.0, np.sqrt(0.5)], abs=1e-6)
    assert q[1] * q[3] > 0


def test_trajectories_are_one_strip_per_trial_from_its_first_frame(store: ChunkStore) -> None:
    entity = "/world/leap/trajectory/filtered"
    rows = table(store, entity)
    assert rows.column("sim_time").cast(pa.int64()).to_pylist() == [(1 + 10 * t) * 10**9 + 300 * 10**6
                                                                      for t in range(TRIALS)]
    raw = np.array(table(store, "/world/leap/trajectory/raw").column(
        "/world/leap/trajectory/raw:LineStrips3D:strips").to_pylist()[0][0])
    smooth = np.array(rows.column(f"{entity}:LineStrips3D:strips").to_pylist()[0][0])
    assert raw.shape == smooth.shape == (LEAP_FRAMES, 3)
    assert smooth[0] == pytest.approx(raw[0])  # the filter starts at rest on the first sample
    assert 0 < smooth[-1][0] < raw[-1][0]  # and lags the hand moving along +x


def test_file_metadata_is_a_document(store: ChunkStore) -> None:
    entity = "/reports/files/session.mcap"
    doc = store.reader(index=None, contents=entity).to_arrow_table().column(f"{entity}:TextDocument:text")
    assert "- **scenario**: teach" in doc.to_pylist()[0][0] and "- **seed**: 7" in doc.to_pylist()[0][0]


def test_no_line_joins_two_trials(store: ChunkStore) -> None:
    """A series' first row of a trial follows a clear (an empty row 1 ns before it), the only empty row."""
    series = table(store, "/plots/laser_range_m/range")
    stamps = series.column("sim_time").cast(pa.int64()).to_pylist()
    values = series.column("/plots/laser_range_m/range:Scalars:scalars").to_pylist()
    gaps = [stamps[i] for i, v in enumerate(values) if v is None]
    first_of_trial_1 = 11 * 10**9 + 700 * 10**6
    assert gaps == [first_of_trial_1 - 1]


def test_the_depth_colormap_spans_the_scene() -> None:
    """A table at 1000 mm and a shirt 10-25 mm above it: the range follows them, not the empty pixels."""
    depth = np.full((48, 64), 1000, dtype=np.uint16)
    depth[10:30, 10:40] = np.linspace(975, 990, 30, dtype=np.uint16)
    depth[0, :] = 0
    low, high = kinect.depth_range(depth)
    assert 975 <= low < 990 and high == 1000
    assert kinect.depth_range(np.full((8, 8), 1000, dtype=np.uint16)) == (995.0, 1005.0)  # at least 10 mm
    assert kinect.depth_range(np.zeros((8, 8), dtype=np.uint16)) == (0.0, kinect.MIN_RANGE_MM)


def test_the_cloud_is_coloured_like_the_depth_image(store: ChunkStore) -> None:
    colors = table(store, "/world/kinect/points").column("/world/kinect/points:Points3D:colors").to_pylist()
    assert all(row for row in colors)  # one colour per point, from the depth colormap


def test_plot_titles_carry_their_units() -> None:
    assert plot_name("plots/leap_palm_mm") == "leap palm (mm)"
    assert plot_name("plots/leap_grab_0-1") == "leap grab (0-1)"
    assert plot_name("plots/teach_arm_joints") == "teach arm joints"


def test_the_camera_frames_the_focus_points() -> None:
    assert eye([]) is None
    assert eye([(0.0, 0.0, 1.2), (0.4, 0.0, 0.2)]) is not None


def test_the_trials_room_has_its_table(store: ChunkStore) -> None:
    """The synthetic session's trials say "teach": its table stands from the first frame (static)."""
    tables = store.reader(index=None, contents="/world/room/table").to_arrow_table()
    (half_sizes,) = tables.column("/world/room/table:Boxes3D:half_sizes").to_pylist()
    assert np.allclose(half_sizes, [[0.7, 0.5, (0.22 - room.TOP_GAP_M) / 2]])
