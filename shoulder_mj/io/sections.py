"""Forward-backward filtering by second-order sections over many columns in one compiled pass:
the arithmetic of ``scipy.signal.sosfiltfilt`` (direct form II transposed sections, each pass
started from ``sosfilt_zi`` times its first sample), so the same numbers, without its
per-call array handling (a residual analysis runs 150 filters over every marker coordinate)."""

from __future__ import annotations

import numpy as np
from numba import njit


def forward_backward(sections: np.ndarray, x: np.ndarray, padlen: int, padding: str
                     ) -> np.ndarray:
    """``sosfiltfilt(sections, x, axis=0, padtype=padding, padlen=padlen)`` for x (n, m),
    n > padlen: x extended at both ends by ``padlen`` samples ("odd": point reflection,
    "even": mirror), filtered forward then backward, the extension cut off."""
    from scipy.signal import sosfilt_zi

    if padlen:
        left, right = x[padlen:0:-1], x[-2:-(padlen + 2):-1]
        if padding == "odd":
            left, right = 2 * x[:1] - left, 2 * x[-1:] - right
        x = np.concatenate((left, x, right))
    return _forward_backward(np.ascontiguousarray(sections, dtype=float),
                             np.ascontiguousarray(x, dtype=float), sosfilt_zi(sections), padlen)


@njit(cache=True)
def _forward_backward(sections: np.ndarray, x: np.ndarray, zi: np.ndarray, edge: int
                      ) -> np.ndarray:
    """Every column of the extended x through the sections forward, then backward; the
    ``edge`` samples at both ends dropped. The columns advance together, sample by sample:
    their recursions are independent, so they overlap in the processor."""
    n, m = x.shape
    y = x.copy()
    state = np.empty((m, sections.shape[0], 2))
    for backward in (False, True):
        first = n - 1 if backward else 0
        for j in range(m):
            for s in range(sections.shape[0]):
                state[j, s, 0] = zi[s, 0] * y[first, j]
                state[j, s, 1] = zi[s, 1] * y[first, j]
        for k in range(n):
            i = n - 1 - k if backward else k
            for j in range(m):
                current = y[i, j]
                for s in range(sections.shape[0]):
                    new = sections[s, 0] * current + state[j, s, 0]
                    state[j, s, 0] = (sections[s, 1] * current - sections[s, 4] * new
                                      + state[j, s, 1])
                    state[j, s, 1] = sections[s, 2] * current - sections[s, 5] * new
                    current = new
                y[i, j] = current
    return y[edge:n - edge].copy()
