"""The laser one-drag experiment: the spot, drags (inliers and outliers apart), plane, region, Gp, grasp frame."""

from __future__ import annotations

import numpy as np
import rerun as rr
from scipy.spatial import cKDTree

from eventlog.files.reader import LogMessage
from eventlog.view.frames import AXIS_LENGTH, LASER, transform
from eventlog.view.registry import shows
from eventlog.view.scene import LOG, PLOTS, REPORTS, Scene, entity_path
from schemas import DragPoints, LaserButton, LaserEvaluation, LaserGrasp, LaserGraspResult, LaserSample, Vector3
from schemas.conventions.laser import point_from_sample
from schemas.conventions.rotations import quaternion

SPOT = f"{LASER}/spot"
RAY = f"{LASER}/ray"
RAY_COLOR = (255, 40, 40)
DRAG = f"{LASER}/drag"
GRASP = f"{LASER}/grasp"
RANGE_SERIES = f"{PLOTS}/laser_range_m/range"
BUTTON_SERIES = f"{PLOTS}/laser_button_0-1/pressed"
RESULT_LOG = f"{LOG}/laser/result"
MATCH_M = 1e-6
"""A drag spot is an inlier when its projection on the plane is a region vertex (to float precision)."""
PATCH_MARGIN_M = 0.01
"""The drawn plane patch reaches this far beyond the region."""
POINT_COLOR = (200, 200, 200)
INLIER_COLOR = (60, 220, 90)
OUTLIER_COLOR = (240, 50, 50)
REGION_COLOR = (255, 200, 0)
PLANE_COLOR = (80, 160, 255, 90)


class LaserState:
    """The latest drag of each (trial, object), waiting for its grasp."""

    def __init__(self) -> None:
        self.drags: dict[tuple[int, str], np.ndarray] = {}
        self.pressed = False
        """Whether the button is held: the ray is drawn while dragging."""


def _array(vectors: list[Vector3]) -> np.ndarray:
    return np.array([[v.x, v.y, v.z] for v in vectors], dtype=float).reshape(-1, 3)


@shows(LaserSample.__schema__)
def laser_sample(scene: Scene, message: LogMessage, event: LaserSample) -> None:
    """A range reading: the spot in the pan-tilt frame (none on a lost return) and the range series."""
    scene.scalars(RANGE_SERIES, [event.range_m])
    if event.range_m > 0:
        spot = point_from_sample(event.pan_rad, event.tilt_rad, event.range_m).reshape(1, 3)
        scene.points(SPOT, spot)
        if scene.state(LaserState).pressed:
            scene.strips(RAY, np.vstack([np.zeros((1, 3)), spot]))


@shows(LaserButton.__schema__)
def laser_button(scene: Scene, message: LogMessage, event: LaserButton) -> None:
    """The pointer's button: a drag starts or ends."""
    scene.scalars(BUTTON_SERIES, [1.0 if event.pressed else 0.0])
    scene.state(LaserState).pressed = event.pressed
    if event.pressed:
        scene.log(RAY, rr.LineStrips3D.from_fields(colors=[RAY_COLOR], radii=[0.0015]), static=True)
    else:
        scene.log(RAY, rr.Clear(recursive=False))
    scene.log(entity_path(LOG, "laser", "button"),
              rr.TextLog(f"{'pressed' if event.pressed else 'released'} ({event.mode} drag)"))


@shows(DragPoints.__schema__)
def drag_points(scene: Scene, message: LogMessage, event: DragPoints) -> None:
    """The spots of one drag, before the grasp splits them into inliers and outliers."""
    points = _array(event.points)
    scene.state(LaserState).drags[(event.trial, event.object_id)] = points
    for part in ("inliers", "outliers"):
        scene.log(f"{DRAG}/{part}", rr.Clear(recursive=False))
    scene.log(f"{DRAG}/points", rr.Points3D(points, colors=POINT_COLOR, radii=0.002))
    if not event.released:
        scene.log(RESULT_LOG, rr.TextLog(f"trial {event.trial}: drag on {event.object_id} closed without a release",
                                         level=rr.TextLogLevel.WARN))


def inlier_mask(points: np.ndarray, region: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Which drag spots the grasp kept: those whose projection on the plane is a vertex of the region."""
    if len(points) == 0 or len(region) == 0:
        return np.zeros(len(points), dtype=bool)
    projected = points - np.outer((points - region[0]) @ normal, normal)
    distance, _ = cKDTree(region).query(projected)
    return distance <= MATCH_M


def plane_patch(region: np.ndarray, normal: np.ndarray, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """The four corners of a rectangle in the plane around the region, its sides along S -> E."""
    along = end - start
    along = along - (along @ normal) * normal
    if np.linalg.norm(along) == 0:
        raise ValueError("start and end coincide: no plane patch")
    along /= np.linalg.norm(along)
    across = np.cross(normal, along)
    centre = region.mean(axis=0)
    a, b = (region - centre) @ along, (region - centre) @ across
    (a0, a1), (b0, b1) = (a.min() - PATCH_MARGIN_M, a.max() + PATCH_MARGIN_M), (b.min() - PATCH_MARGIN_M,
                                                                                b.max() + PATCH_MARGIN_M)
    return np.array([centre + a0 * along + b0 * across, centre + a1 * along + b0 * across,
                     centre + a1 * along + b1 * across, centre + a0 * along + b1 * across])


@shows(LaserGrasp.__schema__)
def laser_grasp(scene: Scene, message: LogMessage, event: LaserGrasp) -> None:
    """The instructed grasp: inliers and outliers, plane patch, region outline, S, E, Gp and the grasp frame."""
    region, normal = _array(event.region), _array([event.plane_normal])[0]
    points = scene.state(LaserState).drags.pop((event.trial, event.object_id), None)
    if points is not None and len(region) and np.linalg.norm(normal) > 0:
        keep = inlier_mask(points, region, normal)
        scene.log(f"{DRAG}/inliers", rr.Points3D(points[keep], colors=INLIER_COLOR, radii=0.003))
        scene.log(f"{DRAG}/outliers", rr.Points3D(points[~keep], colors=OUTLIER_COLOR, radii=0.004))
    scene.clear(GRASP)
    if len(region) >= 2:
        scene.log(f"{GRASP}/region", rr.LineStrips3D([np.vstack([region, region[:1]])], colors=REGION_COLOR,
                                                     radii=0.002, labels=[f"{event.region_area_m2 * 1e4:.1f} cm²"]))
    start, end = _array([event.start])[0], _array([event.end])[0]
    if len(region) >= 3 and np.linalg.norm(normal) > 0 and np.linalg.norm(end - start) > 0:
        scene.log(f"{GRASP}/plane", rr.Mesh3D(vertex_positions=plane_patch(region, normal, start, end),
                                              triangle_indices=[[0, 1, 2], [0, 2, 3]], albedo_factor=PLANE_COLOR))
    gp = event.pose.position
    scene.log(f"{GRASP}/points", rr.Points3D([[gp.x, gp.y, gp.z], start, end], colors=REGION_COLOR, radii=0.006,
                                             labels=["Gp", "S", "E"]))
    if event.found and len(event.rotation) == 9:
        orientation = quaternion(np.asarray(event.rotation, dtype=float).reshape(3, 3))
        scene.log(f"{GRASP}/frame", transform(gp, orientation), rr.TransformAxes3D(AXIS_LENGTH / 2))
    if not event.found:
        scene.log(RESULT_LOG, rr.TextLog(f"trial {event.trial}: no grasp on {event.object_id}: {event.reason}",
                                         level=rr.TextLogLevel.WARN))


@shows(LaserGraspResult.__schema__)
def laser_result(scene: Scene, message: LogMessage, event: LaserGraspResult) -> None:
    """How the robot did on a trial."""
    if event.success:
        line = (f"trial {event.trial}: grasped {event.object_id} ({event.mode} drag), lifted "
                f"{event.object_lift_m:.2f} m in {event.duration_s:.1f} s")
    else:
        line = f"trial {event.trial}: {event.object_id} failed at {event.stage}: {event.reason}"
    scene.log(RESULT_LOG, rr.TextLog(line, level=rr.TextLogLevel.INFO if event.success else rr.TextLogLevel.WARN))


@shows(LaserEvaluation.__schema__)
def laser_evaluation(scene: Scene, message: LogMessage, event: LaserEvaluation) -> None:
    """Per-object success beside the paper's figures, as a document."""
    lines = [f"# Laser evaluation ({event.population})", "",
             f"{event.successes} of {event.trials} grasps ({event.rate:.0%}; paper {event.paper_rate:.0%})", "",
             "| object | trials | successes | rate | paper | failures |", "|---|---|---|---|---|---|"]
    lines += [f"| {o.object_id} | {o.trials} | {o.successes} | {o.rate:.0%} | "
              f"{'' if o.paper_rate is None else f'{o.paper_rate:.0%}'} | "
              f"{', '.join(f'{k} {v}' for k, v in sorted(o.failures.items()))} |" for o in event.objects]
    scene.log(entity_path(REPORTS, "laser", event.population), rr.TextDocument("\n".join(lines),
                                                                              media_type=rr.MediaType.MARKDOWN))
