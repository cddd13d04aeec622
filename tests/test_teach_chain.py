"""The teach chain on synthetic trials: lapel model training, scores, baseline, teleoperation, VAR."""

from __future__ import annotations

import math

import numpy as np
import pytest

from consumers import ConsumerGraph
from consumers.teach import (
    BaselineGrasp,
    GraspFeatureExtractor,
    LapelScorer,
    Proposer,
    TeachEvaluator,
    Teleoperation,
    VarGrasp,
)
from consumers.teach.finddd import FindddParams
from consumers.teach.lapel import score_map
from consumers.teach.lapel_model import decode_lapel_model, train_lapel_model
from consumers.teach.training import LabelParams, training_samples
from schemas import (
    CameraCalibration,
    CollarBox,
    Event,
    FrameTransform,
    GraspPoint,
    Header,
    LeapFrame,
    LeapGesture,
    Pose,
    Quaternion,
    RawImage,
    ShirtTruth,
    TrialStart,
    Vector3,
    topics,
)
from schemas.teach import (
    BASELINE_GRASP,
    GRASP_FEATURES,
    LAPEL_SCORES,
    TEACH_COMMAND,
    TEACH_EVALUATION,
    USER_GRASP,
    VAR_GRASP,
    VAR_MODEL,
)

FX, CX, CY, W, H = 580.0, 319.5, 239.5, 640, 480
CAMERA_HEIGHT = 0.9
S2 = math.sqrt(0.5)
Events = list[tuple[str, Event]]


def hdr(stamp: int, frame: str = "") -> Header:
    return Header(seq=0, stamp_ns=stamp, frame_id=frame)


def setup_events() -> Events:
    """Calibration, camera pose (looking straight down from 0.9 m) and the Leap pose."""
    return [
        (topics.KINECT_CALIBRATION, CameraCalibration(header=hdr(0, "kinect"), width=W, height=H,
                                                       K=[FX, 0, CX, 0, FX, CY, 0, 0, 1],
                                                       P=[FX, 0, CX, 0, 0, FX, CY, 0, 0, 0, 1, 0])),
        (topics.KINECT_POSE, FrameTransform(header=hdr(0), parent_frame_id="world", child_frame_id="kinect",
                                            translation=Vector3(0, 0, CAMERA_HEIGHT),
                                            rotation=Quaternion(1.0, 0.0, 0.0, 0.0))),
        (topics.LEAP_POSE, FrameTransform(header=hdr(0), parent_frame_id="world", child_frame_id="leap",
                                          translation=Vector3(0.5, 0, 0), rotation=Quaternion(S2, 0.0, 0.0, S2))),
    ]


def pixel(x: float, y: float, height: float) -> tuple[float, float, float]:
    z = CAMERA_HEIGHT - height
    return FX * x / z + CX, -FX * y / z + CY, z


def shirt_height(x: np.ndarray, y: np.ndarray, neck: tuple[float, float]) -> np.ndarray:
    """Height above the table: a shirt body (4 mm) and a raised collar band (U round the neck)."""
    body = (np.abs(x - neck[0]) < 0.25) & (y < neck[1] + 0.08) & (y > neck[1] - 0.45)
    r = np.hypot(x - neck[0], y - neck[1])
    collar = (r > 0.05) & (r < 0.08) & (y > neck[1] - 0.03)
    return np.where(collar, 0.012, np.where(body, 0.004, 0.0))


def trial_events(trial: int, rng: np.random.Generator, t0: int, hand_move_mm: tuple[float, float] = (40.0, -60.0),
                 depth: bool = True, box_shift: int = 0) -> Events:
    """One synthetic trial: truth, three noisy depth frames, the collar box, a hand reach and a tap."""
    neck = (float(rng.uniform(-0.03, 0.03)), float(rng.uniform(-0.02, 0.02)))
    u, v = np.meshgrid(np.arange(W), np.arange(H))
    events: Events = [(topics.TRIAL, TrialStart(header=hdr(t0), trial=trial, scenario="teach", buttons=2))]
    corners = [pixel(neck[0] + dx, neck[1] + dy, 0.012) for dx in (-0.09, 0.09) for dy in (-0.04, 0.09)]
    u0, u1 = int(min(c[0] for c in corners)), int(max(c[0] for c in corners)) + 1
    v0, v1 = int(min(c[1] for c in corners)), int(max(c[1] for c in corners)) + 1
    gu, gv, gz = pixel(neck[0], neck[1] + 0.065, 0.012)
    events.append((topics.TRUTH_SHIRT, ShirtTruth(
        header=hdr(t0), trial=trial, pose=Pose(Vector3(neck[0], neck[1], 0.0)), scale=1.0, buttons=2,
        collar_u0=u0, collar_v0=v0, collar_u1=u1, collar_v1=v1, grasp_u=gu, grasp_v=gv, grasp_z=gz,
        grasp_theta=0.0, grasp_position=Vector3(neck[0], neck[1] + 0.065, 0.012))))
    for k in range(3 if depth else 0):
        # iterate: the height at a pixel depends on where its ray meets the shirt (z ~ camera height - h)
        z = np.full((H, W), CAMERA_HEIGHT)
        for _ in range(2):
            x, y = (u - CX) * z / FX, -(v - CY) * z / FX
            z = CAMERA_HEIGHT - shirt_height(x, y, neck)
        z = z + rng.normal(0.0, 0.0015, z.shape)
        mm = np.round(z * 1000.0).astype("<u2")
        mm[rng.random(mm.shape) < 0.01] = 0
        events.append((topics.KINECT_DEPTH, RawImage(header=hdr(t0 + (k + 1) * 33_000_000, "kinect"), width=W,
                                                     height=H, encoding="16UC1", step=2 * W, data=mm.tobytes())))
    t = t0 + 120_000_000
    events.append((topics.COLLAR_BOX, CollarBox(header=hdr(t, "kinect"), u0=u0 + box_shift, v0=v0, u1=u1 + box_shift,
                                                v1=v1, confidence=0.9)))
    start = np.array([0.0, 200.0, 0.0])
    for k in range(140):
        tau = min(k / 100.0, 1.0)
        s = 10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5
        palm = start + s * np.array([hand_move_mm[0], 0.0, hand_move_mm[1]]) + rng.normal(0, 0.2, 3)
        yaw = 0.3 * s
        direction = Vector3(math.sin(yaw), 0.0, -math.cos(yaw))
        t += 10_000_000
        events.append((topics.LEAP_HAND, LeapFrame(
            header=hdr(t, "leap"), palm_position=Vector3(*map(float, palm)), palm_normal=Vector3(0, -1, 0),
            palm_direction=direction, fingertips=[], grab_strength=0.0, pinch_strength=0.0)))
    events.append((topics.LEAP_GESTURE, LeapGesture(header=hdr(t + 1, "leap"), kind="key_tap", finger=1,
                                                    position=Vector3(0, 200, 0))))
    return events


def session(trials: int, seed: int, **kwargs: object) -> Events:
    rng = np.random.default_rng(seed)
    events = setup_events()
    for trial in range(trials):
        events += trial_events(trial, rng, (trial + 1) * 10_000_000_000, **kwargs)  # type: ignore[arg-type]
    return events


FINDDD = FindddParams()


def train_model() -> bytes:
    """A lapel model trained on three synthetic trials (the ``model`` fixture in conftest)."""
    labels = LabelParams(pixels=600)
    samples = [s for s in training_samples(session(3, seed=100), FINDDD, labels) if not isinstance(s, str)]
    assert len(samples) == 3
    return train_lapel_model(samples, FINDDD, labels.describe())


def chain(model: bytes) -> ConsumerGraph:
    """Every teach consumer, wired by their topics."""
    return ConsumerGraph([LapelScorer(files={"model": model}), BaselineGrasp(), GraspFeatureExtractor(),
                          Teleoperation(), VarGrasp(), TeachEvaluator()])


def run(graph: ConsumerGraph, events: Events) -> Events:
    return [d for topic, event in events for d in graph.feed(topic, event)] + graph.finish()


def of(derived: Events, topic: str) -> list[Event]:
    return [e for t, e in derived if t == topic]


def test_training_is_deterministic_and_the_model_records_its_descriptor(model: bytes) -> None:
    labels = LabelParams(pixels=600)
    samples = [s for s in training_samples(session(3, seed=100), FINDDD, labels) if not isinstance(s, str)]
    assert train_lapel_model(samples, FINDDD, labels.describe()) == model
    decoded = decode_lapel_model(model)
    assert decoded.finddd == FINDDD and len(decoded.weights) == FINDDD.dims
    assert 0 < decoded.positives < decoded.pixels


def test_scores_favour_the_lapels_and_the_baseline_lands_on_the_collar(model: bytes) -> None:
    events = session(2, seed=7)
    derived = run(chain(model), events)
    maps = of(derived, LAPEL_SCORES)
    proposals = of(derived, BASELINE_GRASP)
    assert len(maps) == 2 and len(proposals) == 2
    truths = [e for t, e in events if t == topics.TRUTH_SHIRT]
    for scores_event, proposal, truth in zip(maps, proposals, truths):
        scores, depth = score_map(scores_event)
        raised = depth < np.percentile(depth[depth > 0], 75) - 0.004
        u = np.arange(scores_event.u0, scores_event.u0 + scores_event.width)[None, :]
        front = (u - CX) * depth / FX < truth.pose.position.x  # the synthetic shirt frame is the world's
        lapel, rest = raised & front & (depth > 0), ~(raised & front) & (depth > 0)
        assert scores[lapel].mean() > scores[rest].mean() + 0.3
        assert isinstance(proposal, GraspPoint) and proposal.source == "baseline"
        i, j = int(proposal.v) - scores_event.v0, int(proposal.u) - scores_event.u0
        # on the raised collar (the synthetic ring is symmetric, so its back can look like a lapel)
        assert raised[i, j]
        # world position: back-projected through the downward camera, on the collar (12 mm high)
        assert abs(proposal.position.z - 0.012) < 0.006


def test_features_are_four_separated_maxima_strongest_first(model: bytes) -> None:
    derived = run(chain(model), session(1, seed=8))
    (features,) = of(derived, GRASP_FEATURES)
    assert len(features.row) == 16 and features.found == 4
    scores = [m.score for m in features.maxima]
    assert scores == sorted(scores, reverse=True)
    (proposal,) = of(derived, BASELINE_GRASP)
    assert (features.maxima[0].u, features.maxima[0].v) == (proposal.u, proposal.v)


def test_teleoperation_moves_half_the_hand_and_the_tap_labels_the_grasp(model: bytes) -> None:
    derived = run(chain(model), session(1, seed=9))
    (proposal,) = of(derived, BASELINE_GRASP)
    commands = of(derived, TEACH_COMMAND)
    assert [c.kind for c in commands[-2:]] == ["move_to", "close_gripper"]
    assert all(c.robot == "teach_arm" for c in commands)
    (user,) = of(derived, USER_GRASP)
    # Leap x +40 mm, z -60 mm -> world (+0.04, +0.06, 0) m, halved
    assert user.position.x == pytest.approx(proposal.position.x + 0.02, abs=1e-3)
    assert user.position.y == pytest.approx(proposal.position.y + 0.03, abs=1e-3)
    assert user.position.z == pytest.approx(proposal.position.z, abs=1e-3)
    # palm direction turned by 0.3 rad about the vertical: Leap (sin, 0, -cos) -> world (sin, cos, 0)
    assert user.theta == pytest.approx(proposal.theta - 0.3, abs=0.01)
    # the label is the gripper pose projected into the image
    u, v, z = pixel(user.position.x, user.position.y, user.position.z)
    assert (user.u, user.v, user.z) == pytest.approx((u, v, z), abs=1e-6)


def test_the_live_proposer_matches_the_replayed_chain(model: bytes) -> None:
    events = session(1, seed=10)
    derived = run(chain(model), events)
    cut = next(i for i, (t, _) in enumerate(events) if t == topics.LEAP_HAND)
    live = Proposer(model)([(t, e) for t, e in events[:cut] if not topics.is_truth(t)])
    assert live == of(derived, BASELINE_GRASP)[0]


@pytest.fixture(scope="module")
def experiment(model: bytes) -> tuple[Events, Events]:
    """21 synthetic trials through the whole chain."""
    events = session(21, seed=11)
    return events, run(chain(model), events)


def test_var_predicts_the_test_trials(experiment: tuple[Events, Events]) -> None:
    _, derived = experiment
    (var_model,) = of(derived, VAR_MODEL)
    predictions = of(derived, VAR_GRASP)
    assert len(var_model.test_trials) == 4 and len(var_model.train_trials) == 17
    assert sorted(p.trial for p in predictions) == var_model.test_trials
    users = {e.trial: e for e in of(derived, USER_GRASP)}
    for p in predictions:
        assert p.source == "var"
        if p.found:
            assert math.dist((p.u, p.v), (users[p.trial].u, users[p.trial].v)) < 60
        else:
            assert "outside the collar box" in p.reason


def test_evaluation_tables_cover_the_test_split(experiment: tuple[Events, Events]) -> None:
    _, derived = experiment
    (evaluation,) = of(derived, TEACH_EVALUATION)
    (var_model,) = of(derived, VAR_MODEL)
    assert evaluation.trials == 21 and evaluation.buttons == [2]
    assert evaluation.test_trials == var_model.test_trials
    assert sorted({(r.trial, r.source) for r in evaluation.rows}) == sorted(
        (t, s) for t in var_model.test_trials for s in ("baseline", "var"))
    summaries = {s.source: s for s in evaluation.summaries}
    assert summaries["baseline"].trials == 4 and summaries["baseline"].not_found == 0
    users = {e.trial: e for e in of(derived, USER_GRASP)}
    baselines = {e.trial: e for e in of(derived, BASELINE_GRASP)}
    for row in evaluation.rows:
        if row.source == "baseline":
            user, base = users[row.trial], baselines[row.trial]
            d = math.dist((base.position.x, base.position.y, base.position.z),
                          (user.position.x, user.position.y, user.position.z))
            assert row.error_cm == pytest.approx(100 * d)
            assert row.z_error_mm == pytest.approx(1000 * (base.z - user.z))
            assert row.on_shirt
    assert evaluation.repeated is not None and evaluation.repeated.splits == 20
    assert evaluation.skipped == {}
    assert evaluation.reason == ""


def test_predicting_consumers_read_no_truth() -> None:
    for cls in (LapelScorer, BaselineGrasp, GraspFeatureExtractor, Teleoperation, VarGrasp):
        assert not any(topics.is_truth(t) for t in cls.inputs), cls.name

