"""A causal Butterworth low-pass run one sample at a time, with its state carried between calls."""

from __future__ import annotations

import numpy as np


class CausalLowPass:
    """Butterworth low-pass (``scipy.signal.butter``) applied frame by frame to a vector signal.

    The difference equation runs in transposed direct form II, as ``scipy.signal.lfilter`` does.
    The state starts at the steady state of the first sample (``lfilter_zi`` times it), so a hand
    held still passes unchanged instead of rising from zero. A design whose poles are not inside
    the unit circle (a high order with a cut-off near 0 or 1, in floating point) is refused.
    """

    def __init__(self, order: int, cutoff: float):
        if not (order >= 1 and 0.0 < cutoff < 1.0):
            raise ValueError(f"a Butterworth low-pass needs order >= 1 and a cut-off between 0 and 1, "
                             f"not order {order}, cut-off {cutoff}")
        from scipy import signal  # here, not at the top: scipy.signal takes 1.4 s to import, the laser needs none

        b, a = signal.butter(order, cutoff)
        if not np.all(np.abs(np.roots(a)) < 1.0):
            raise ValueError(f"a Butterworth low-pass of order {order} with cut-off {cutoff} is numerically "
                             f"unstable (a pole on or outside the unit circle): lower the order or move the "
                             f"cut-off away from 0 and 1")
        self.b = np.asarray(b, float)
        self.a = np.asarray(a, float)
        self.zi = signal.lfilter_zi(self.b, self.a)
        self.state: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the signal; the next sample starts the filter afresh."""
        self.state = None

    def step(self, x: np.ndarray) -> np.ndarray:
        """Filter one sample (channels,) and return the output sample."""
        x = np.asarray(x, float)
        if self.state is None:
            self.state = np.outer(self.zi, x)
        z = self.state
        y = self.b[0] * x + z[0]
        n = len(z)
        for i in range(n - 1):
            z[i] = self.b[i + 1] * x + z[i + 1] - self.a[i + 1] * y
        z[n - 1] = self.b[n] * x - self.a[n] * y
        return y
