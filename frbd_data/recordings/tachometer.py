"""Rising edges of a tachometer pulse train (what order tracking and the loaders' mean speed use)."""

from __future__ import annotations

import numpy as np

from frbd_data.errors import FrbdError, positive_number

__all__ = ["mean_speed_rpm", "rising_edges"]


def rising_edges(tachometer, fs_hz: float) -> np.ndarray:
    """Times in s of the rising edges of a pulse train, interpolated between samples.

    The threshold is the mid level ``(min + max) / 2``; an edge is the first sample at or above it
    after the signal has been below the lower quarter level ``min + (max - min) / 4`` (hysteresis:
    noise on a pulse's top or bottom gives no extra edge). The edge time is the linear
    interpolation of the two samples around the mid level: ``(i - 1 + (mid - x[i-1]) / (x[i] -
    x[i-1])) / fs``.

    Raises
    ------
    FrbdError
        If the train is not finite or constant.
    """
    fs = positive_number("fs_hz", fs_hz, "Hz")
    x = np.asarray(tachometer, dtype=np.float64).ravel()
    if x.size < 2 or not np.isfinite(x).all():
        raise FrbdError("tachometer: needs at least 2 finite samples")
    lo, hi = float(x.min()), float(x.max())
    if hi == lo:
        raise FrbdError(f"tachometer: the pulse train is constant ({lo:g}): no pulses")
    mid = 0.5 * (lo + hi)
    low = lo + 0.25 * (hi - lo)
    up = np.flatnonzero((x[:-1] < mid) & (x[1:] >= mid)) + 1  # first sample at/above mid
    below = x < low
    # index of the last sample below the low level at or before each sample
    last_low = np.maximum.accumulate(np.where(below, np.arange(x.size), -1))
    keep, prev = [], -1
    for i in up:
        if last_low[i - 1] > prev:  # re-armed since the previous edge
            keep.append(i)
            prev = i
    idx = np.asarray(keep, dtype=np.int64)
    if idx.size == 0:
        return np.empty(0)
    a, b = x[idx - 1], x[idx]
    return (idx - 1 + (mid - a) / (b - a)) / fs


def mean_speed_rpm(tachometer, fs_hz: float, pulses_per_revolution: int = 1) -> float:
    """Mean shaft speed in rpm between the first and the last rising edge.

    Raises
    ------
    FrbdError
        With fewer than 2 rising edges.
    """
    e = rising_edges(tachometer, fs_hz)
    if e.size < 2:
        raise FrbdError(f"tachometer: {e.size} rising edge(s); the speed needs at least 2 pulses")
    return 60.0 * (e.size - 1) / int(pulses_per_revolution) / float(e[-1] - e[0])
