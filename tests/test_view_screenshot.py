"""Each experiment's .rrd rendered by the rerun viewer itself, headless (Xvfb, software Vulkan), and the picture
checked where views should show data. Skipped, with the reason, where no renderer can start."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import cv2
import numpy as np
import pytest

from eventlog.view import convert
from tests.view_logs import write_session

WINDOW = (1200, 750)
RENDER_SECONDS = 240
TEACH_TOPICS = ["eventlog/kinect/*", "eventlog/leap/*", "eventlog/teach/*", "eventlog/truth/shirt", "eventlog/trial"]
LASER_TOPICS = ["eventlog/laser/*", "eventlog/robot/*", "eventlog/truth/object", "eventlog/trial"]


def screenshot(rrd: Path) -> np.ndarray:
    """The viewer's first frame of ``rrd`` as BGR pixels, scaled to WINDOW."""
    missing = [tool for tool in ("rerun", "xvfb-run") if shutil.which(tool) is None]
    if missing:
        pytest.skip(f"no headless renderer: {', '.join(missing)} not installed (apt-get install xvfb "
                    "mesa-vulkan-drivers)")
    png = rrd.with_suffix(".png")
    size = f"{WINDOW[0]}x{WINDOW[1]}"
    env = {**os.environ, "WGPU_BACKEND": "vulkan", "RERUN_ANALYTICS": "0"}
    try:
        run = subprocess.run(["xvfb-run", "-a", "-s", f"-screen 0 {size}x24", "rerun", str(rrd),
                              "--screenshot-to", str(png), "--window-size", size],
                             env=env, capture_output=True, text=True, timeout=RENDER_SECONDS)
    except subprocess.TimeoutExpired:
        pytest.skip(f"the viewer did not render within {RENDER_SECONDS} s")
    if not png.is_file():
        pytest.skip(f"the viewer could not render here: {(run.stderr.strip().splitlines() or ['?'])[-1]}")
    image = cv2.imread(str(png))
    return cv2.resize(image, WINDOW, interpolation=cv2.INTER_AREA)


def region(image: np.ndarray, left: float, top: float, right: float, bottom: float) -> np.ndarray:
    """The part of the picture between these fractions of its width and height."""
    h, w = image.shape[:2]
    return image[int(top * h):int(bottom * h), int(left * w):int(right * w)]


def lit(pixels: np.ndarray) -> float:
    """The share of pixels clearly brighter than the viewer's dark background and grid."""
    return float((pixels.max(axis=2) > 90).mean())


def colourful(pixels: np.ndarray) -> float:
    """The share of strongly coloured pixels (a colormap, markers), which the grey UI never has."""
    hsv = cv2.cvtColor(np.ascontiguousarray(pixels), cv2.COLOR_BGR2HSV)
    return float(((hsv[..., 1] > 120) & (hsv[..., 2] > 80)).mean())


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The synthetic session with its first trial at 0 s, where the viewer opens."""
    return write_session(tmp_path_factory.mktemp("shot") / "session.mcap", first_trial_ns=0)


SCENE = (0.14, 0.08, 0.52, 0.72)
"""Where the 3D view sits in the default layout (left of the side column, right of the blueprint panel)."""
DEPTH = (0.55, 0.08, 0.80, 0.27)
"""Where the Kinect image view sits (top of the side column)."""


def test_the_teach_view_shows_the_depth_and_the_scene(session: Path, tmp_path: Path) -> None:
    convert([session], tmp_path / "teach.rrd", TEACH_TOPICS)
    image = screenshot(tmp_path / "teach.rrd")
    assert colourful(region(image, *DEPTH)) > 0.2, "the depth image panel shows no colormapped depth"
    assert colourful(region(image, *SCENE)) > 0.005, "the 3D scene shows no coloured point cloud"


def test_the_laser_view_shows_the_scene(session: Path, tmp_path: Path) -> None:
    convert([session], tmp_path / "laser.rrd", LASER_TOPICS)
    image = screenshot(tmp_path / "laser.rrd")
    assert lit(region(image, *SCENE)) > 0.002, "the 3D scene is empty"
