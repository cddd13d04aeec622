"""The teach experiment's results: the lapel score map over the depth, its maxima, the grasps, VAR and tables."""

from __future__ import annotations

from functools import cache

import numpy as np
import rerun as rr
from matplotlib import colormaps

from consumers.teach.camera import Rigid
from eventlog.files.reader import LogMessage
from eventlog.view.frames import KINECT, Frames
from eventlog.view.kinect import KinectState
from eventlog.view.registry import shows
from eventlog.view.scene import IMAGE, LEGEND, LOG, REPORTS, WORLD, Scene, entity_path
from eventlog.view.text import topic_log
from schemas import GraspPoint, topics
from schemas.teach import GraspFeatures, LapelScores, TeachEvaluation, TeachSkip, VarModel

SCORES = f"{IMAGE}/lapel_scores"
MAXIMA_2D = f"{IMAGE}/maxima"
MAXIMA_3D = f"{KINECT}/maxima"
GRASPS_2D = f"{IMAGE}/grasps"
GRASPS_3D = f"{WORLD}/grasps"
SOURCE_COLORS = {"baseline": (255, 150, 40), "var": (60, 140, 255), "user": (60, 220, 90), "truth": (255, 255, 255)}
"""One colour per grasp source, in the image and the scene."""
AXIS_M = 0.06
"""Length of a drawn closing axis, m."""
MAXIMA_COLOR = (255, 60, 60)
SCORE_OPACITY = 0.7


@cache
def _palette() -> np.ndarray:
    """256 RGBA colours of the 'inferno' map, alpha growing with the score so low scores stay see-through."""
    colors = (colormaps["inferno"](np.linspace(0.0, 1.0, 256)) * 255).astype(np.uint8)
    colors[:, 3] = np.linspace(0, 255, 256).astype(np.uint8)
    return colors


def score_image(event: LapelScores, width: int, height: int) -> np.ndarray:
    """The score map as an RGBA image of the whole depth frame (transparent outside the collar box)."""
    if event.encoding != "32FC1" or event.step < 4 * event.width or len(event.data) < event.step * event.height:
        raise ValueError(f"score map {event.width}x{event.height} {event.encoding} with step {event.step} and "
                         f"{len(event.data)} bytes is malformed")
    scores = np.frombuffer(event.data, dtype="<f4", count=event.step * event.height // 4)
    scores = scores.reshape(event.height, event.step // 4)[:, :event.width]
    index = (np.nan_to_num(np.clip(scores, 0.0, 1.0)) * 255).astype(np.uint8)
    rgba = np.zeros((max(height, event.v0 + event.height), max(width, event.u0 + event.width), 4), dtype=np.uint8)
    rgba[event.v0:event.v0 + event.height, event.u0:event.u0 + event.width] = _palette()[index]
    return rgba


@shows(LapelScores.__schema__)
def lapel_scores(scene: Scene, message: LogMessage, event: LapelScores) -> None:
    """The lapel score map as a heat map over the depth image."""
    k = scene.state(KinectState).intrinsics
    width, height = (k.width, k.height) if k is not None else (0, 0)
    scene.log(SCORES, rr.Image(score_image(event, width, height), color_model="RGBA", opacity=SCORE_OPACITY,
                               draw_order=1.0))


@shows(GraspFeatures.__schema__)
def grasp_features(scene: Scene, message: LogMessage, event: GraspFeatures) -> None:
    """The strongest score maxima: markers in the image and points in the camera frame."""
    if not event.maxima:
        scene.log(MAXIMA_2D, rr.Clear(recursive=False))
        return
    labels = [f"{i + 1}: {m.score:.2f}" for i, m in enumerate(event.maxima)]
    scene.log(MAXIMA_2D, rr.Points2D([[m.u, m.v] for m in event.maxima], colors=MAXIMA_COLOR, radii=3.0,
                                     labels=labels, show_labels=False))
    k = scene.state(KinectState).intrinsics
    if k is not None:
        points = [k.back_project(m.u, m.v, m.z) for m in event.maxima]
        scene.log(MAXIMA_3D, rr.Points3D(points, colors=MAXIMA_COLOR, radii=0.004, labels=labels, show_labels=False))


class LegendState:
    """Whether the grasp sources' legend is drawn."""

    drawn = False


LEGEND_PLACE = (0.03, 0.05, 0.1)
"""The legend's first row (x, y) and the step between rows, as fractions of the image width and height (so rows
stay apart at the size the image panel is drawn)."""
DEFAULT_IMAGE = (640, 480)


def legend(scene: Scene) -> None:
    """Once: a legend of the grasp sources' colours in the image's top-left corner (the markers' own labels show
    on hover)."""
    state = scene.state(LegendState)
    if state.drawn:
        return
    state.drawn = True
    k = scene.state(KinectState).intrinsics
    width, height = (k.width, k.height) if k is not None else DEFAULT_IMAGE
    x, y, step = LEGEND_PLACE[0] * width, LEGEND_PLACE[1] * height, LEGEND_PLACE[2] * height
    scene.log(LEGEND, rr.Points2D([[x, y + i * step] for i in range(len(SOURCE_COLORS))],
                                  colors=list(SOURCE_COLORS.values()), radii=0.008 * width, labels=list(SOURCE_COLORS),
                                  show_labels=True, draw_order=10.0), static=True)


def closing_axis(theta: float) -> np.ndarray:
    """The world direction of a gripper yaw theta about the vertical."""
    return np.array([np.cos(theta), np.sin(theta), 0.0])


def draw_grasp(scene: Scene, entity_3d: str, entity_2d: str, color: tuple[int, int, int], u: float, v: float,
               position: np.ndarray, theta: float, label: str) -> None:
    """A grasp as an arrow along its closing axis in the scene, and a marker and axis in the image."""
    legend(scene)
    tip = position + AXIS_M * closing_axis(theta)
    scene.log(entity_3d, rr.Arrows3D(origins=[position], vectors=[tip - position], colors=color, labels=[label],
                                     radii=0.003, show_labels=False))
    scene.log(entity_2d, rr.Points2D([[u, v]], colors=color, radii=4.0, labels=[label], show_labels=False))
    k = scene.state(KinectState).intrinsics
    pose = scene.state(Frames).poses.get(topics.KINECT_POSE)
    if k is None or pose is None:
        return
    camera = Rigid.from_transform(pose)
    (u0, v0, _), (u1, v1, _) = (k.project(camera.inverse_apply(p)) for p in (position, tip))
    scene.log(f"{entity_2d}/axis", rr.Arrows2D(origins=[[u0, v0]], vectors=[[u1 - u0, v1 - v0]], colors=color))


@shows(GraspPoint.__schema__)
def grasp_point(scene: Scene, message: LogMessage, event: GraspPoint) -> None:
    """A baseline, VAR or user grasp; a grasp not found clears its markers and says why."""
    if not event.found:
        for root in (GRASPS_2D, GRASPS_3D):
            scene.clear(entity_path(root, event.source))
        scene.log(entity_path(LOG, "grasps", event.source),
                  rr.TextLog(f"trial {event.trial}: no {event.source} grasp: {event.reason}",
                             level=rr.TextLogLevel.WARN))
        return
    p = event.position
    draw_grasp(scene, entity_path(GRASPS_3D, event.source), entity_path(GRASPS_2D, event.source),
               SOURCE_COLORS.get(event.source, SOURCE_COLORS["truth"]), event.u, event.v, np.array([p.x, p.y, p.z]),
               event.theta, f"{event.source} {np.degrees(event.theta):.0f}°")


@shows(VarModel.__schema__)
def var_model(scene: Scene, message: LogMessage, event: VarModel) -> None:
    """The fitted VAR map: its split and training residuals."""
    rms = ", ".join(f"{name} {value:.3g}" for name, value in zip(("u px", "v px", "z m", "theta rad"), event.train_rms))
    scene.log(topic_log(message.topic), rr.TextLog(
        f"VAR model (seed {event.seed}): {len(event.train_trials)} training, {len(event.test_trials)} test trials, "
        f"{event.rows}x{event.cols}{' with intercept' if event.intercept else ''}; training RMS {rms}"))


@shows(TeachSkip.__schema__)
def teach_skip(scene: Scene, message: LogMessage, event: TeachSkip) -> None:
    """An input a teach consumer skipped, and why."""
    scene.log(topic_log(message.topic), rr.TextLog(
        f"{event.consumer} skipped {event.topic} (trial {event.trial}): {event.reason}", level=rr.TextLogLevel.WARN))


def _number(value: float | None, spec: str) -> str:
    """A table cell: the number formatted, or a dash when there is none."""
    return "–" if value is None else format(value, spec)


@shows(TeachEvaluation.__schema__)
def teach_evaluation(scene: Scene, message: LogMessage, event: TeachEvaluation) -> None:
    """The teach experiment's summary table as a document."""
    lines = [f"# Teach evaluation (seed {event.seed})", "",
             f"{event.trials} trials, {len(event.test_trials)} on test, buttons {event.buttons}",
             *([f"**Incomplete:** {event.reason}"] if event.reason else []), "",
             "| source | trials | not found | error cm | sd cm | abs z mm | abs theta rad | truth cm | good |",
             "|---|---|---|---|---|---|---|---|---|"]
    lines += [f"| {s.source} | {s.trials} | {s.not_found} | {_number(s.mean_error_cm, '.2f')} | "
              f"{_number(s.std_error_cm, '.2f')} | {_number(s.mean_abs_z_error_mm, '.1f')} | "
              f"{_number(s.mean_abs_theta_error_rad, '.3f')} | {_number(s.mean_truth_error_cm, '.2f')} | "
              f"{s.good_share:.0%} |" for s in event.summaries]
    if event.repeated is not None:
        r = event.repeated
        lines += ["", f"Over {r.splits} splits: baseline {r.baseline_mean_cm:.2f} ± {r.baseline_std_cm:.2f} cm, "
                  f"VAR {r.var_mean_cm:.2f} ± {r.var_std_cm:.2f} cm, VAR better in {r.var_wins}"]
    scene.log(entity_path(REPORTS, "teach"), rr.TextDocument("\n".join(lines), media_type=rr.MediaType.MARKDOWN))
