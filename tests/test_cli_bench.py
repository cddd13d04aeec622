"""``eventlog bench record``: its JSON report (depth frames in protobuf and in JSON), and depth frames that look like
a Kinect's, not noise."""

from __future__ import annotations

import json

import numpy as np

from eventlog.bench.record import HEIGHT, WIDTH, depth_frames, depth_surface, kinect_depth, small_events


def test_bench_record_prints_json_with_the_machine_versions_and_both_workloads(cli) -> None:
    report = json.loads(cli("bench", "record", "--small", "300", "--frames", "3", "--runs", "1").ok().stdout)
    assert report["bench"] == "record"
    modes = report["record_modes"]
    assert all(modes[m]["recorded_messages"] == 300 for m in ("plain", "split", "snapshot"))
    assert modes["split"]["files"] >= 2 and modes["snapshot"]["files"] == 1
    assert modes["split"]["ratio_to_plain"] > 0 and modes["snapshot"]["ratio_to_plain"] > 0
    assert report["machine"]["cpu_count"] >= 1 and report["machine"]["python"].startswith("CPython 3.")
    assert {"eventlog", "eclipse-zenoh", "mcap", "msgspec"} <= set(report["versions"])
    for name, count in (("small_events", 300), ("depth_frames", 3), ("depth_frames_json", 3)):
        result = report["results"][name]
        assert result["messages"] == count and result["recorder"]["recorded_messages"] == count
        assert result["recorder"]["messages_per_s"] > 0 and result["mcap_writer"]["mb_per_s"] > 0
        ratio = result["recorder"]["messages_per_s"] / result["mcap_writer"]["messages_per_s"]
        assert result["ratio"] == round(ratio, 3)
        assert result["meets_goal"] == (result["ratio"] >= result["goal"])
        for reference in ("foxglove_writer", "bare_subscriber"):  # the issue 18.1 references, in the same run
            assert result[f"ratio_to_{reference}"] == round(result["recorder"]["messages_per_s"] /
                                                            result[reference]["messages_per_s"], 3)
        assert result["foxglove_writer"]["file_bytes"] > 0
    small = report["results"]["small_events"]
    assert small["meets_bare_subscriber_goal"] == (small["ratio_to_bare_subscriber"] >= small["bare_subscriber_goal"])
    assert report["load_average_1min"] >= 0
    protobuf, json_frames = report["results"]["depth_frames"], report["results"]["depth_frames_json"]
    compared = report["protobuf_vs_json"]
    assert compared["payload_bytes_ratio"] == round(protobuf["payload_bytes"] / json_frames["payload_bytes"], 3)
    assert 0.7 < compared["payload_bytes_ratio"] < 0.8  # raw 16-bit pixels instead of base64 (4/3 as many bytes)
    assert compared["file_bytes_ratio"] == round(protobuf["recorder"]["file_bytes"] /
                                                 json_frames["recorder"]["file_bytes"], 3)
    for step in ("encode", "decode"):
        assert compared[f"{step}_speed_ratio"] == round(json_frames["codec_ms_per_frame"][step] /
                                                        protobuf["codec_ms_per_frame"][step], 3)
        assert protobuf["codec_ms_per_frame"][step] > 0


def test_bench_record_refuses_an_empty_workload(cli) -> None:
    assert cli("bench", "record", "--frames", "0").one_line_error() == "eventlog: --frames must be >= 1, not 0"


def test_small_events_are_about_a_hundred_bytes() -> None:
    sizes = [len(p) for p in small_events(200, seed=1).payloads]
    assert 90 <= np.mean(sizes) <= 130


def test_depth_frames_are_a_smooth_surface_with_kinect_noise_not_random_bytes() -> None:
    rng = np.random.default_rng(3)
    surface = depth_surface(rng)
    a, b = kinect_depth(surface, rng).astype(float), kinect_depth(surface, rng).astype(float)
    assert a.shape == (HEIGHT, WIDTH)
    valid = (a > 0) & (b > 0)
    assert 0.001 < 1 - valid.mean() < 0.05  # holes only beside depth edges
    assert 900 < np.median(a[valid]) < 1100  # the table about 1 m below the camera
    steps = np.abs(np.diff(a, axis=1))[valid[:, 1:] & valid[:, :-1]]
    assert np.median(steps) <= 3 and np.percentile(steps, 99) < 15  # smooth: neighbours within the noise
    change = np.abs(a - b)[valid]
    assert 0.2 < np.mean(change > 0) < 0.97 and np.max(change) < 20  # fresh noise each frame, quantised
    assert len({p for p in depth_frames(3, seed=0).payloads}) == 3
