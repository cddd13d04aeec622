"""The VAR grasp model (paper Sec. 2.3): X = Y A fitted by least squares on a seeded 80/20 split."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Annotated

import msgspec
import numpy as np

from schemas import CollarBox, Event, GraspPoint, Header, TrialStart, topics
from schemas.conventions.rng import seeded_rng
from schemas.teach import GRASP_FEATURES, USER_GRASP, VAR_GRASP, VAR_MODEL, GraspFeatures, VarModel

from ..base import Output
from .camera_state import CAMERA_TOPICS, CameraState
from .skips import TeachConsumer


def fit_var(y: np.ndarray, x: np.ndarray, intercept: bool = False) -> np.ndarray:
    """A minimising |Y A - X| (paper Eq. 3, A = (Y^T Y)^-1 Y^T X), solved by SVD-based least
    squares rather than by inverting Y^T Y. With ``intercept`` a column of ones is appended to Y."""
    return np.linalg.lstsq(_design(y, intercept), x, rcond=None)[0]


def predict_var(y: np.ndarray, a: np.ndarray, intercept: bool = False) -> np.ndarray:
    """X = Y A."""
    return _design(y, intercept) @ a


def _design(y: np.ndarray, intercept: bool) -> np.ndarray:
    y = np.asarray(y, float)
    return np.hstack([y, np.ones((len(y), 1))]) if intercept else y


def split_trials(trials: Sequence[int], test_fraction: float, seed: int | Sequence[int]) -> tuple[list[int], list[int]]:
    """A seeded random split of trial numbers into (train, test), each sorted; the test part has
    round(test_fraction * n) trials, at least one. ``seed`` is one number or (seed, keys...)."""
    ordered = sorted(trials)
    n_test = max(1, int(round(test_fraction * len(ordered))))
    perm = seeded_rng(*([seed] if isinstance(seed, int) else seed)).permutation(len(ordered))
    test = sorted(ordered[i] for i in perm[:n_test])
    train = sorted(ordered[i] for i in perm[n_test:])
    return train, test


def minimum_trials(columns: int, test_fraction: float) -> int:
    """The fewest trials whose split leaves as many training rows as unknowns per output column.

    The training rows n - max(1, round(f n)) never fall as n grows (f < 1), so a bisection finds
    the first n that has enough, also when f is so close to 1 that it is astronomically large."""
    if not 0.0 < test_fraction < 1.0:
        raise ValueError(f"test fraction {test_fraction} is not between 0 and 1")

    def enough(n: int) -> bool:
        return n - max(1, int(round(test_fraction * n))) >= columns

    lo, hi = columns, columns + 1
    while not enough(hi):
        lo, hi = hi, 2 * hi
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if enough(mid) else (mid, hi)
    return hi


@dataclass(frozen=True, slots=True)
class VarFit:
    """A fitted split: the matrix, which trials trained and tested it, and the test predictions."""

    a: np.ndarray
    train: list[int]
    test: list[int]
    predictions: dict[int, np.ndarray]
    train_rms: np.ndarray


def fit_split(rows: Mapping[int, np.ndarray], labels: Mapping[int, np.ndarray], test_fraction: float,
              seed: int | Sequence[int], intercept: bool) -> VarFit:
    """Split the trials having both a feature row and a user label, fit A on the training part
    and predict (u, v, z, theta) for the test part."""
    trials = sorted(set(rows) & set(labels))
    train, test = split_trials(trials, test_fraction, seed)
    y = np.array([rows[t] for t in train])
    x = np.array([labels[t] for t in train])
    a = fit_var(y, x, intercept)
    residual = predict_var(y, a, intercept) - x
    predicted = predict_var(np.array([rows[t] for t in test]), a, intercept)
    return VarFit(a, train, test, dict(zip(test, predicted)), np.sqrt(np.mean(residual ** 2, axis=0)))


class VarParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Parameters of ``teach.var``: the seeded train/test split of the trials and the optional intercept."""

    seed: Annotated[int, msgspec.Meta(ge=0)] = 0
    """Seed of the random train/test split (>= 0)."""
    test_fraction: Annotated[float, msgspec.Meta(gt=0.0, lt=1.0)] = 0.2
    """Share of the trials held out for testing (0.2: the paper's 80/20 split)."""
    intercept: bool = False
    """Append a constant feature (the paper's Y has none)."""


def user_label(grasp: GraspPoint) -> np.ndarray:
    """The label row X of a user grasp: (u, v, z, theta)."""
    return np.array([grasp.u, grasp.v, grasp.z, grasp.theta])


def in_box(u: float, v: float, box: CollarBox) -> bool:
    """Whether pixel (u, v) lies in the collar box."""
    return box.u0 <= u < box.u1 and box.v0 <= v < box.v1


def var_grasp(camera: CameraState, header: Header, trial: int, x: np.ndarray, box: CollarBox | None) -> GraspPoint:
    """The grasp event of a VAR prediction x = (u, v, z, theta): not found outside the collar box."""
    u, v, z, theta = (float(c) for c in x)
    found, reason = True, ""
    if box is None:
        found, reason = False, "not found: no collar box was seen in the trial"
    elif not in_box(u, v, box):
        found, reason = False, (f"not found: predicted pixel ({u:.1f}, {v:.1f}) lies outside the collar box "
                                f"u {box.u0}..{box.u1} v {box.v0}..{box.v1}")
    return camera.grasp(header, trial, "var", u, v, z, theta, found, reason)


class VarGrasp(TeachConsumer):
    """Collects every trial's features and user grasp; at the end fits A and predicts the test trials."""

    name = "teach.var"
    version = "1"
    Params = VarParams
    params: VarParams
    inputs = (topics.TRIAL, topics.COLLAR_BOX, GRASP_FEATURES, USER_GRASP, *CAMERA_TOPICS)
    outputs = {VAR_MODEL: VarModel, VAR_GRASP: GraspPoint}

    def __init__(self, params: VarParams | None = None, files: Mapping[str, bytes] | None = None):
        super().__init__(params, files)
        self.camera = CameraState()
        self.rows: dict[int, np.ndarray] = {}
        self.labels: dict[int, np.ndarray] = {}
        self.boxes: dict[int, CollarBox] = {}
        self.last_stamp = 0

    def on_event(self, topic: str, event: Event) -> Iterable[Output]:
        self.last_stamp = max(self.last_stamp, event.header.stamp_ns)
        if isinstance(event, TrialStart):
            self.start_trial(event)
        elif topic in CAMERA_TOPICS:
            error = self.camera.take(event)
            return [self.skip(topic, error, event.header.stamp_ns)] if error else ()
        elif isinstance(event, CollarBox) and self.trial >= 0:
            self.boxes.setdefault(self.trial, event)
        elif isinstance(event, GraspFeatures):
            self.rows[event.trial] = np.asarray(event.row, float)
        elif isinstance(event, GraspPoint) and event.found:
            self.labels[event.trial] = user_label(event)
        return ()

    def finish(self) -> Iterable[Output]:
        if not self.teach_trials:
            return ()
        stamp = self.last_stamp
        usable = sorted(set(self.rows) & set(self.labels))
        out: list[Output] = [self.skip(USER_GRASP if t in self.rows else GRASP_FEATURES,
                                       "no user grasp" if t in self.rows else "no grasp features", stamp, t)
                             for t in sorted(set(self.rows) ^ set(self.labels))]
        columns = (len(next(iter(self.rows.values()))) if self.rows else 16) + int(self.params.intercept)
        needed = minimum_trials(columns, self.params.test_fraction)
        if len(usable) < needed:
            return out + [self.skip(GRASP_FEATURES, f"only {len(usable)} trials have both features and a user "
                                    f"grasp; the split needs at least {needed}", stamp, -1)]
        missing = self.camera.missing()
        if missing:
            return out + [self.skip(topics.KINECT_POSE, f"{missing}, cannot place VAR grasps", stamp, -1)]
        fit = fit_split(self.rows, self.labels, self.params.test_fraction, self.params.seed, self.params.intercept)
        model = VarModel(header=self.header(VAR_MODEL, stamp), seed=self.params.seed,
                         test_fraction=self.params.test_fraction, train_trials=fit.train,
                         test_trials=fit.test, rows=fit.a.shape[0], cols=fit.a.shape[1],
                         A=[float(a) for a in fit.a.ravel()], intercept=self.params.intercept,
                         train_rms=[float(r) for r in fit.train_rms])
        out.append((VAR_MODEL, model))
        for t in fit.test:
            header = self.header(VAR_GRASP, stamp, self.camera.world_frame)
            out.append((VAR_GRASP, var_grasp(self.camera, header, t, fit.predictions[t], self.boxes.get(t))))
        return out

