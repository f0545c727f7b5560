"""Validation shared by sampled signals (marker trajectories, EMG recordings): labels, a time
base, values of one row per sample, a sampling rate; arrays are copied and frozen."""

from __future__ import annotations

import numpy as np

from shoulder_mj.errors import InvalidParameterError


def checked_samples(labels, time, values, rate: float, *, kind: str, row_shape: tuple[int, ...],
                    min_samples: int = 1, where: str = "",
                    ) -> tuple[tuple[str, ...], np.ndarray, np.ndarray, float]:
    """(labels, time, values, rate) validated: unique labels, values of shape
    (n_samples, n_labels, *row_shape), time finite and strictly increasing, rate > 0 [Hz].
    `kind` names the labels in messages ("marker", "channel"); `where` prefixes them."""
    prefix = f"{where}: " if where else ""
    labels = tuple(labels)
    duplicates = sorted({c for c in labels if labels.count(c) > 1})
    if duplicates:
        raise InvalidParameterError(f"{prefix}duplicate {kind} names: {', '.join(duplicates)}")
    time = np.array(time, dtype=float)
    values = np.array(values, dtype=float)
    expected = (time.size, len(labels), *row_shape)
    if time.ndim != 1 or values.shape != expected:
        dims = ", ".join(["n_samples", f"n_{kind}s", *map(str, row_shape)])
        raise InvalidParameterError(f"{prefix}values of shape {values.shape} and time of shape "
                                    f"{time.shape} do not match {len(labels)} {kind}s (need "
                                    f"({dims}) and (n_samples,))")
    if time.size < min_samples or not np.all(np.isfinite(time)) or np.any(np.diff(time) <= 0):
        raise InvalidParameterError(f"{prefix}time must be finite and strictly increasing, with "
                                    f"at least {min_samples} sample(s)")
    if not (np.isfinite(rate) and rate > 0):
        raise InvalidParameterError(f"{prefix}sampling rate must be positive, got {rate} Hz")
    time.setflags(write=False)
    values.setflags(write=False)
    return labels, time, values, float(rate)
