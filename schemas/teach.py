"""Derived events of the teaching-grasps experiment: lapel score maps, grasp features, the VAR
model, skipped inputs and the evaluation tables (their topics are named in ``schemas.topics``)."""

from __future__ import annotations

import msgspec

from ._base import Event
from .topics import (  # noqa: F401
    BASELINE_GRASP,
    GRASP_FEATURES,
    LAPEL_SCORES,
    SKIPPED_PREFIX,
    TEACH_COMMAND,
    TEACH_EVALUATION,
    USER_GRASP,
    VAR_GRASP,
    VAR_MODEL,
    skipped_topic,
)


class LapelScores(Event, kw_only=True):
    """Per-pixel lapel probability over the collar box, laid out like foxglove.RawImage 32FC1.

    Pixel (i, j) of ``data`` is image pixel (u0 + j, v0 + i). ``depth`` holds the fused depth the
    scores were computed from over the same pixels (32FC1, metres, 0 = missing).
    """

    trial: int
    u0: int
    v0: int
    width: int
    height: int
    encoding: str = "32FC1"
    step: int
    data: bytes
    depth: bytes
    frames: int
    """Depth frames fused (per-pixel median of valid readings)."""
    model_sha256: str
    """SHA-256 of the lapel model file the scores came from."""


class ScoreMaximum(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """A local maximum of a lapel score map: image pixel, camera depth (m), score."""

    u: float
    v: float
    z: float
    score: float


class GraspFeatures(Event, kw_only=True):
    """The feature row Y of a trial: the strongest local maxima of its score map, strongest first.

    ``row`` is [u1..u4, v1..v4, z1..z4, score1..score4] (paper Eq. 4); when fewer than four
    maxima exist (``found``), the weakest found one is repeated.
    """

    trial: int
    maxima: list[ScoreMaximum]
    row: list[float]
    found: int


class VarModel(Event, kw_only=True):
    """The least-squares map X = Y A fitted on the training trials of a seeded split."""

    seed: int
    test_fraction: float
    train_trials: list[int]
    test_trials: list[int]
    rows: int
    cols: int
    A: list[float]
    """Row-major ``rows`` x ``cols``; the last row is the intercept when ``intercept``."""
    intercept: bool
    train_rms: list[float]
    """RMS residual of each output column (u px, v px, z m, theta rad) on the training trials."""


class TeachSkip(Event, kw_only=True):
    """An input a teach consumer could not use, and why; the other trials still go through."""

    consumer: str
    trial: int
    """-1 when the input came before any trial started."""
    topic: str
    reason: str


class GraspError(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """How far one predicted grasp is from the user's (the paper's Tables 1-4) and from truth."""

    trial: int
    source: str
    found: bool
    reason: str = ""
    error_cm: float = 0.0
    """3D distance to the user's grasp."""
    z_error_mm: float = 0.0
    """Signed camera depth difference, prediction minus user."""
    theta_error_rad: float = 0.0
    """Signed yaw difference, prediction minus user, wrapped to [-pi/2, pi/2)."""
    truth_error_cm: float = 0.0
    """3D distance to the true good grasp."""
    on_shirt: bool = False
    near_upper_centre: bool = False


class SourceSummary(msgspec.Struct, frozen=True, forbid_unknown_fields=True, kw_only=True, omit_defaults=True):
    """One grasp source over the test trials: the paper's averages (over the grasps found; None
    when none was) and its good-result share (over all trials)."""

    source: str
    trials: int
    not_found: int
    mean_error_cm: float | None = None
    std_error_cm: float | None = None
    mean_abs_z_error_mm: float | None = None
    mean_abs_theta_error_rad: float | None = None
    mean_truth_error_cm: float | None = None
    on_shirt_share: float
    good_share: float
    """Share of trials whose grasp is on the shirt and near the upper centre of the collar."""


class SplitStatistics(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Mean and spread of per-split mean errors over repeated seeded random splits."""

    splits: int
    baseline_mean_cm: float
    baseline_std_cm: float
    var_mean_cm: float
    var_std_cm: float
    ratio_mean: float
    """Mean over splits of VAR error / baseline error."""
    ratio_std: float
    var_not_found_mean: float
    var_wins: int
    """Splits in which the VAR mean error is below the baseline's."""


class TeachEvaluation(Event, kw_only=True):
    """The teach experiment's tables: per-trial errors on the test split, summaries, repeats."""

    buttons: list[int]
    """Button cases (1, 2) of the trials evaluated."""
    trials: int
    """Trials with a user grasp, features and truth (the ones the split draws from)."""
    seed: int
    test_trials: list[int]
    rows: list[GraspError]
    summaries: list[SourceSummary]
    repeated: SplitStatistics | None = None
    skipped: dict[str, int] = msgspec.field(default_factory=dict)
    """Skip reports received, by consumer."""
    reason: str = ""
    """Why the evaluation is incomplete, empty when it is not."""
