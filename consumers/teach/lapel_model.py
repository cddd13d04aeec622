"""The lapel model: logistic regression on FINDDD descriptors, its JSON file, and its training.

The model file carries the FINDDD parameters its descriptors were computed with, so a scorer
always describes pixels the way the model was trained. Training is a deterministic Newton
(IRLS) solve of the L2-regularised, class-balanced log-likelihood.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final, Literal

import msgspec
import numpy as np

from .finddd import FindddParams, hemisphere_bins

MODEL_KIND: Final = "eventlog.teach.lapel-logistic"
MAX_MARGIN = 640
"""Pixels round a pixel that its descriptor may depend on: at most the Kinect's image width."""


class ModelError(ValueError):
    """A model file that cannot be used; the message says why."""


class LapelModel(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Contents of a lapel model file (JSON)."""

    kind: Literal["eventlog.teach.lapel-logistic"]
    finddd: FindddParams
    weights: list[float]
    bias: float
    labels: str
    """How the training labels were defined."""
    trials: int
    pixels: int
    positives: int
    l2: float


@dataclass(frozen=True, slots=True)
class LapelSample:
    """Training pixels of one trial: descriptors (N, D) and lapel labels (N,)."""

    trial: int
    descriptors: np.ndarray
    labels: np.ndarray


def model_sha256(data: bytes) -> str:
    """The hash that names a model file in results and provenance."""
    return hashlib.sha256(data).hexdigest()


def decode_lapel_model(data: bytes) -> LapelModel:
    """Parse and check a model file."""
    if not data:
        raise ModelError("lapel model file is empty")
    try:
        model = msgspec.json.decode(data, type=LapelModel)
    except (msgspec.DecodeError, msgspec.ValidationError) as e:
        raise ModelError(f"not a lapel model file ({e})") from None
    problem = finddd_problem(model.finddd)
    if problem:
        raise ModelError(f"lapel model FINDDD parameters are unusable: {problem}")
    if len(model.weights) != model.finddd.dims:
        raise ModelError(f"lapel model has {len(model.weights)} weights but its FINDDD descriptor has "
                         f"{model.finddd.dims} components")
    try:
        hemisphere_bins(model.finddd.rings)
    except ValueError as e:
        raise ModelError(f"lapel model FINDDD parameters are unusable: {e}") from None
    return model


def finddd_problem(params: FindddParams) -> str:
    """Why FINDDD cannot describe pixels with these cell, grid, step and smooth sizes, or '' when it
    can (``hemisphere_bins`` checks the rings)."""
    for name in ("cell", "grid", "step"):
        if getattr(params, name) < 1:
            return f"{name} {getattr(params, name)} must be at least 1"
    if params.smooth < 0:
        return f"smooth {params.smooth} must be at least 0 (0: no smoothing)"
    if params.margin > MAX_MARGIN:
        return (f"a descriptor would depend on pixels {params.margin} px away (grid x cell / 2 + smooth + step), "
                f"beyond the {MAX_MARGIN} px image")
    return ""


def lapel_probability(model: LapelModel, descriptors: np.ndarray) -> np.ndarray:
    """Lapel probability (h, w) of channel-first descriptors (D, h, w)."""
    d, h, w = descriptors.shape
    logits = np.asarray(model.weights, np.float32) @ descriptors.reshape(d, h * w) + np.float32(model.bias)
    return _sigmoid(logits).reshape(h, w).astype(np.float32)


def train_lapel_model(samples: Sequence[LapelSample], finddd: FindddParams, labels: str,
                      l2: float = 1e-3, iterations: int = 30) -> bytes:
    """Fit the model on labelled pixels and return the model file's bytes (JSON).

    Both classes carry equal total weight; the bias is not regularised. Same samples, same bytes.
    """
    if not samples:
        raise ModelError("no training samples")
    x = np.concatenate([s.descriptors for s in samples]).astype(np.float64)
    y = np.concatenate([s.labels for s in samples]).astype(np.float64)
    if x.shape[1] != finddd.dims:
        raise ModelError(f"descriptors have {x.shape[1]} components, FINDDD params give {finddd.dims}")
    positives = int(y.sum())
    if positives == 0 or positives == len(y):
        raise ModelError(f"training labels are all {'positive' if positives else 'negative'}; need both classes")
    weight = np.where(y > 0, 0.5 / positives, 0.5 / (len(y) - positives))
    coef = _newton_logistic(np.hstack([x, np.ones((len(x), 1))]), y, weight, l2, iterations)
    model = LapelModel(kind=MODEL_KIND, finddd=finddd, weights=[float(c) for c in coef[:-1]],
                       bias=float(coef[-1]), labels=labels, trials=len(samples), pixels=len(y),
                       positives=positives, l2=l2)
    return msgspec.json.format(msgspec.json.encode(model), indent=1)


def _newton_logistic(x: np.ndarray, y: np.ndarray, weight: np.ndarray, l2: float, iterations: int) -> np.ndarray:
    ridge = np.full(x.shape[1], l2)
    ridge[-1] = 0.0
    coef = np.zeros(x.shape[1])
    for _ in range(iterations):
        p = _sigmoid(x @ coef)
        grad = x.T @ (weight * (p - y)) + ridge * coef
        hess = (x * (weight * p * (1 - p))[:, None]).T @ x + np.diag(ridge + 1e-12)
        delta = np.linalg.solve(hess, grad)
        coef -= delta
        if np.max(np.abs(delta)) < 1e-9:
            break
    return coef


def _sigmoid(t: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * t))
