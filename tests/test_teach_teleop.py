"""Teleoperation: the causal filter equals lfilter and removes tremor; the hand drives the gripper from the proposal."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from consumers.teach.lowpass import CausalLowPass
from consumers.teach.teleop import TeleopParams
from producers.leap import RATE_HZ as LEAP_RATE_HZ


def test_frame_by_frame_filter_matches_lfilter() -> None:
    rng = np.random.default_rng(1)
    x = np.cumsum(rng.normal(size=(200, 3)), axis=0) + 150.0
    for order, cutoff in ((1, 0.5), (2, 0.3), (4, 0.1)):
        f = CausalLowPass(order, cutoff)
        y = np.array([f.step(sample) for sample in x])
        b, a = signal.butter(order, cutoff)
        expected, _ = signal.lfilter(b, a, x, axis=0, zi=signal.lfilter_zi(b, a)[:, None] * x[0])
        assert np.allclose(y, expected, rtol=0, atol=1e-9)


def test_filter_starts_at_rest_and_resets() -> None:
    f = CausalLowPass(1, 0.5)
    assert np.allclose(f.step(np.array([200.0, -3.0])), [200.0, -3.0])
    step = f.step(np.array([210.0, -3.0]))
    assert 200.0 < step[0] < 210.0
    f.reset()
    assert np.allclose(f.step(np.array([5.0, 5.0])), [5.0, 5.0])
    assert math.isclose(float(f.step(np.array([5.0, 5.0]))[0]), 5.0)


@pytest.mark.parametrize("order, cutoff, why", [
    (0, 0.5, "needs order >= 1"), (1, 0.0, "cut-off between 0 and 1"), (2, 1.0, "cut-off between 0 and 1"),
    (8, 0.001, "numerically unstable"), (6, 0.9999, "numerically unstable"),
])
def test_filter_refuses_designs_it_cannot_run(order: int, cutoff: float, why: str) -> None:
    with pytest.raises(ValueError, match=why):
        CausalLowPass(order, cutoff)


def _gain(params: TeleopParams, freq_hz: float) -> float:
    """Steady amplitude ratio of a sine at ``freq_hz`` sampled at the Leap's rate through the filter."""
    t = np.arange(0.0, 3.0, 1.0 / LEAP_RATE_HZ)
    x = np.sin(2 * np.pi * freq_hz * t)[:, None]
    f = params.lowpass()
    y = np.array([f.step(sample) for sample in x])[:, 0]
    settled = t > 1.0
    return float(np.ptp(y[settled]) / np.ptp(x[settled, 0]))


@pytest.mark.parametrize("freq_hz", [8.0, 10.0, 12.0])
def test_the_hz_reading_removes_tremor_and_the_nyquist_reading_does_not(freq_hz: float) -> None:
    assert TeleopParams().rate_hz == LEAP_RATE_HZ
    assert _gain(TeleopParams(), freq_hz) < 0.5
    assert _gain(TeleopParams(cutoff=0.5), freq_hz) > 0.9


def test_the_hz_reading_passes_a_reach() -> None:
    assert _gain(TeleopParams(), 1.0) > 0.95
    assert TeleopParams(cutoff=0.5).normalised_cutoff() == 0.5
    assert TeleopParams(cutoff_hz=11.0, rate_hz=110.0).normalised_cutoff() == pytest.approx(0.2)
    with pytest.raises(ValueError, match="below the Nyquist frequency 55 Hz"):
        TeleopParams(cutoff_hz=55.0).lowpass()
