"""The teach experiment's tables (paper Tables 1-4 and the good-result share), from truth and grasps.

Errors are measured against the user's grasp, as in the paper: 3D distance (cm), signed depth
difference (mm) and signed yaw difference (rad). A grasp is on the shirt when the surface under it
(the fused depth of the trial's score map, back-projected) stands ``shirt_min_height_mm`` above the
table, i.e. the shirt's base plane from ShirtTruth; it is near the upper centre of the collar when
it lies within ``near_cm`` of the true good grasp. Beyond the paper, the VAR model is refitted on
``splits`` further seeded random splits, for the mean and spread of both errors.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Annotated

import msgspec
import numpy as np

from schemas import CollarBox, Event, GraspPoint, Header, ShirtTruth, TrialStart, topics
from schemas.conventions.rotations import wrap_half_turn
from schemas.conventions.transforms import array
from schemas.teach import (
    BASELINE_GRASP,
    GRASP_FEATURES,
    LAPEL_SCORES,
    TEACH_EVALUATION,
    USER_GRASP,
    VAR_GRASP,
    VAR_MODEL,
    GraspError,
    GraspFeatures,
    LapelScores,
    SourceSummary,
    SplitStatistics,
    TeachEvaluation,
    TeachSkip,
    VarModel,
    skipped_topic,
)

from ..base import Output
from .camera_state import CAMERA_TOPICS, CameraState
from .lapel import score_map
from .skips import TeachConsumer
from .var import fit_split, user_label, var_grasp

PREDICTING = ("teach.lapel", "teach.baseline", "teach.features", "teach.teleop", "teach.var")
"""The consumers whose skip reports the evaluation counts."""


class EvaluationParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Parameters of ``teach.evaluation``: what counts as a good grasp, and the further random splits."""

    near_cm: Annotated[float, msgspec.Meta(ge=0.0)] = 3.0
    """Radius round the true good grasp that counts as the upper centre of the collar, cm."""
    shirt_min_height_mm: Annotated[float, msgspec.Meta(ge=0.0)] = 1.0
    """Height above the table from which the surface under a grasp counts as the shirt, mm."""
    splits: Annotated[int, msgspec.Meta(ge=0, le=1000)] = 20
    """Further random splits for the mean and spread (0: none; at most 1000, each refits the model)."""
    seed: Annotated[int, msgspec.Meta(ge=0)] = 1
    """Seed of the further splits (>= 0)."""


class TeachEvaluator(TeachConsumer):
    """Collects every trial's truth and grasps; at the end emits the experiment's tables."""

    name = "teach.evaluation"
    version = "1"
    Params = EvaluationParams
    params: EvaluationParams
    inputs = (topics.TRIAL, topics.TRUTH_SHIRT, topics.COLLAR_BOX, *CAMERA_TOPICS, LAPEL_SCORES, GRASP_FEATURES,
              BASELINE_GRASP, USER_GRASP, VAR_GRASP, VAR_MODEL, *(skipped_topic(n) for n in PREDICTING))
    outputs = {TEACH_EVALUATION: TeachEvaluation}

    def __init__(self, params: EvaluationParams | None = None, files: Mapping[str, bytes] | None = None):
        super().__init__(params, files)
        self.camera = CameraState()
        self.buttons: dict[int, int] = {}
        self.truth: dict[int, ShirtTruth] = {}
        self.boxes: dict[int, CollarBox] = {}
        self.maps: dict[int, LapelScores] = {}
        self.rows: dict[int, np.ndarray] = {}
        self.grasps: dict[str, dict[int, GraspPoint]] = {"baseline": {}, "user": {}, "var": {}}
        self.var_model: VarModel | None = None
        self.skipped: dict[str, int] = {}
        self.last_stamp = 0

    def on_event(self, topic: str, event: Event) -> Iterable[Output]:
        self.last_stamp = max(self.last_stamp, event.header.stamp_ns)
        if isinstance(event, TrialStart):
            self.start_trial(event)
            if self.trial >= 0:
                self.buttons[self.trial] = event.buttons
        elif topic in CAMERA_TOPICS:
            error = self.camera.take(event)
            return [self.skip(topic, error, event.header.stamp_ns)] if error else ()
        elif isinstance(event, ShirtTruth):
            self.truth[event.trial] = event
        elif isinstance(event, CollarBox) and self.trial >= 0:
            self.boxes.setdefault(self.trial, event)
        elif isinstance(event, LapelScores):
            self.maps[event.trial] = event
        elif isinstance(event, GraspFeatures):
            self.rows[event.trial] = np.asarray(event.row, float)
        elif isinstance(event, GraspPoint):
            self.grasps[event.source][event.trial] = event
        elif isinstance(event, VarModel):
            self.var_model = event
        elif isinstance(event, TeachSkip):
            self.skipped[event.consumer] = self.skipped.get(event.consumer, 0) + 1
        return ()

    def finish(self) -> Iterable[Output]:
        if not self.teach_trials:
            return ()
        users = self.grasps["user"]
        trials = sorted(t for t in users if t in self.truth and t in self.rows)
        missing = self.camera.missing()
        reason = ""
        if missing:
            reason = f"{missing}: no errors can be measured"
            test: list[int] = []
        elif self.var_model is None:
            reason = "no VAR model (see the teach.var skip reports): baseline rows for every trial"
            test = [t for t in sorted(users) if t in self.truth]
        else:
            test = self.var_model.test_trials
        rows = [] if missing else [r for t in test for r in self._rows(t)]
        summaries = [summarise(source, [r for r in rows if r.source == source]) for source in ("baseline", "var")
                     if any(r.source == source for r in rows)]
        repeated = None if missing or self.var_model is None else self._repeated(trials)
        event = TeachEvaluation(
            header=self.header(TEACH_EVALUATION, self.last_stamp), buttons=sorted(set(self.buttons.values())),
            trials=len(trials), seed=self.var_model.seed if self.var_model else -1, test_trials=list(test),
            rows=rows, summaries=summaries, repeated=repeated, skipped=dict(sorted(self.skipped.items())),
            reason=reason)
        return [(TEACH_EVALUATION, event)]

    def _rows(self, trial: int) -> list[GraspError]:
        user, truth = self.grasps["user"].get(trial), self.truth.get(trial)
        out = []
        for source in ("baseline", "var"):
            grasp = self.grasps[source].get(trial)
            if grasp is None:
                continue
            if user is None or truth is None:
                out.append(GraspError(trial=trial, source=source, found=False,
                                      reason="no user grasp" if user is None else "no ShirtTruth"))
            else:
                out.append(self._error(grasp, user, truth))
        return out

    def _error(self, grasp: GraspPoint, user: GraspPoint, truth: ShirtTruth) -> GraspError:
        if not grasp.found:
            return GraspError(trial=grasp.trial, source=grasp.source, found=False, reason=grasp.reason)
        p = array(grasp.position)
        truth_cm = 100.0 * float(np.linalg.norm(p - array(truth.grasp_position)))
        on_shirt = self._on_shirt(grasp, truth)
        return GraspError(
            trial=grasp.trial, source=grasp.source, found=True,
            error_cm=100.0 * float(np.linalg.norm(p - array(user.position))),
            z_error_mm=1000.0 * (grasp.z - user.z), theta_error_rad=wrap_half_turn(grasp.theta - user.theta),
            truth_error_cm=truth_cm, on_shirt=on_shirt, near_upper_centre=truth_cm <= self.params.near_cm)

    def _on_shirt(self, grasp: GraspPoint, truth: ShirtTruth) -> bool:
        scores = self.maps.get(grasp.trial)
        if scores is None:
            return False
        _, depth = score_map(scores)
        i, j = int(round(grasp.v)) - scores.v0, int(round(grasp.u)) - scores.u0
        if not (0 <= i < depth.shape[0] and 0 <= j < depth.shape[1]):
            return False
        window = depth[max(i - 2, 0):i + 3, max(j - 2, 0):j + 3]
        valid = window[window > 0]
        if valid.size == 0:
            return False
        surface = self.camera.world(grasp.u, grasp.v, float(np.median(valid)))
        return bool(surface[2] - truth.pose.position.z >= self.params.shirt_min_height_mm / 1000.0)

    def _repeated(self, trials: list[int]) -> SplitStatistics | None:
        assert self.var_model is not None
        labels = {t: user_label(self.grasps["user"][t]) for t in trials}
        rows = {t: self.rows[t] for t in trials}
        base, var, ratio, not_found = [], [], [], []
        header = Header(seq=0, stamp_ns=self.last_stamp)
        for k in range(self.params.splits):
            fit = fit_split(rows, labels, self.var_model.test_fraction, [self.params.seed, k], self.var_model.intercept)
            user = self.grasps["user"]
            predicted = [var_grasp(self.camera, header, t, fit.predictions[t], self.boxes.get(t)) for t in fit.test]
            found = [g for g in predicted if g.found]
            errors_var = [_distance_cm(g, user[g.trial]) for g in found]
            errors_base = [_distance_cm(self.grasps["baseline"][t], user[t]) for t in fit.test
                           if t in self.grasps["baseline"]]
            if not errors_var or not errors_base or np.mean(errors_base) == 0.0:
                continue
            base.append(float(np.mean(errors_base)))
            var.append(float(np.mean(errors_var)))
            ratio.append(var[-1] / base[-1])
            not_found.append(len(predicted) - len(found))
        if not base:
            return None
        return SplitStatistics(splits=len(base), baseline_mean_cm=float(np.mean(base)),
                               baseline_std_cm=float(np.std(base)),
                               var_mean_cm=float(np.mean(var)), var_std_cm=float(np.std(var)),
                               ratio_mean=float(np.mean(ratio)), ratio_std=float(np.std(ratio)),
                               var_not_found_mean=float(np.mean(not_found)),
                               var_wins=int(sum(v < b for v, b in zip(var, base))))


def _distance_cm(a: GraspPoint, b: GraspPoint) -> float:
    return 100.0 * float(np.linalg.norm(array(a.position) - array(b.position)))


def summarise(source: str, rows: list[GraspError]) -> SourceSummary:
    """The averages of one source's rows; errors over the found grasps, shares over all rows."""
    found = [r for r in rows if r.found]

    def mean(values: list[float]) -> float | None:
        return float(np.mean(values)) if values else None

    n = len(rows)
    return SourceSummary(
        source=source, trials=n, not_found=n - len(found), mean_error_cm=mean([r.error_cm for r in found]),
        std_error_cm=float(np.std([r.error_cm for r in found])) if found else None,
        mean_abs_z_error_mm=mean([abs(r.z_error_mm) for r in found]),
        mean_abs_theta_error_rad=mean([abs(r.theta_error_rad) for r in found]),
        mean_truth_error_cm=mean([r.truth_error_cm for r in found]),
        on_shirt_share=sum(r.on_shirt for r in found) / n if n else 0.0,
        good_share=sum(r.on_shirt and r.near_upper_centre for r in found) / n if n else 0.0)
