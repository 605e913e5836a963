"""Windows for training and evaluation, from simulated datasets and real recordings alike.

Both sources go through one code path: a list of :class:`~frbd_data.recordings.Recording`
(real files from the loaders, or the rows of a ``frbd sweep`` dataset via
:meth:`~frbd_data.datasets.store.SimDataset.to_recording`) is converted to m/s^2 (when the unit is an
acceleration), optionally resampled to one rate, and cut by :func:`~frbd_data.recordings.segment`
into non-overlapping windows of ``window_s`` seconds. The windows' metadata keep each window's
own operating point (``fs``, ``speed_rpm``, ``bearing_model``) and labels (``fault_type``), and
the :class:`~frbd_data.bearings.Bearing` objects themselves are kept in ``meta.attrs["bearings"]``
(name -> Bearing), so that features follow every window's own bearing even when it is not a
catalogue one.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pandas as pd

from frbd_data.errors import FrbdError, positive_number
from frbd_data.recordings.recording import Recording, Windows, segment

__all__ = [
    "WINDOW_S",
    "as_si",
    "bearings_of",
    "dataset_recordings",
    "dataset_windows",
    "recording_windows",
    "windows_of",
]

#: Default window in s (the rule-based diagnoser's).
WINDOW_S = 1.0


def as_si(recording: Recording) -> Recording:
    """The recording in m/s^2 when its unit is an acceleration ('g' or 'm/s^2'), else unchanged."""
    if recording.unit in ("g", "m/s^2"):
        return recording.in_unit("m/s^2")
    return recording


def recording_windows(
    recordings: Recording | Iterable[Recording],
    window_s: float = WINDOW_S,
    *,
    resample_hz: float | None = None,
) -> Windows:
    """Non-overlapping windows of ``window_s`` seconds of every recording, in m/s^2.

    Parameters
    ----------
    recordings : Recording or iterable of Recording
    window_s : float
        Window duration in s (> 0).
    resample_hz : float, optional
        Resample every recording to this rate first. Without it the recordings must share one
        sampling rate (a window has ``round(window_s * fs)`` samples).

    Returns
    -------
    Windows
        ``meta.attrs["bearings"]`` maps each ``bearing_model`` to its Bearing.

    Raises
    ------
    FrbdError
        No recordings, mixed rates without ``resample_hz``, or a recording shorter than a window.
    """
    recs = [recordings] if isinstance(recordings, Recording) else list(recordings)
    if not recs:
        raise FrbdError("no recordings to cut into windows")
    w_s = positive_number("window_s", window_s, "s")
    if resample_hz is not None:
        target = positive_number("resample_hz", resample_hz, "Hz")
        recs = [r.resample(target) if r.fs_hz != target else r for r in recs]
    rates = sorted({r.fs_hz for r in recs})
    if len(rates) > 1:
        raise FrbdError(
            f"recordings mix sampling rates {', '.join(f'{r:g}' for r in rates)} Hz: resample them to one "
            "rate (resample_hz)"
        )
    n = int(round(w_s * rates[0]))
    if n < 16:
        raise FrbdError(f"window_s {w_s:g} s is only {n} samples at {rates[0]:g} Hz (at least 16 needed)")
    recs = [as_si(r) for r in recs]
    for r in recs:
        if r.n_samples < n:
            raise FrbdError(
                f"{r.recording_id or 'signal'}: {r.n_samples} samples ({r.duration_s():.3g} s) are shorter "
                f"than one window of {w_s:g} s ({n} samples at {r.fs_hz:g} Hz)"
            )
    w = segment(recs, n)
    w.meta.attrs["bearings"] = {r.bearing.name: r.bearing for r in recs}
    return w


def dataset_recordings(dataset) -> list[Recording]:
    """Every signal of a ``frbd sweep`` dataset (a folder or an open SimDataset) as a Recording."""
    from frbd_data.datasets.store import SimDataset, open_dataset

    ds = dataset if isinstance(dataset, SimDataset) else open_dataset(Path(dataset))
    if len(ds) == 0:
        raise FrbdError(f"dataset {ds.path} has no signals")
    return [ds.to_recording(i) for i in range(len(ds))]


def dataset_windows(dataset, window_s: float = WINDOW_S, *, resample_hz: float | None = None) -> Windows:
    """Windows of every signal of a ``frbd sweep`` dataset, labels from its metadata.

    Parameters
    ----------
    dataset : path or SimDataset
    window_s : float
        Window duration in s.
    resample_hz : float, optional
        As in :func:`recording_windows`.

    Returns
    -------
    Windows
    """
    return recording_windows(dataset_recordings(dataset), window_s, resample_hz=resample_hz)


def bearings_of(meta: pd.DataFrame) -> dict:
    """name -> Bearing for every ``bearing_model`` of the windows (``meta.attrs`` first, then the
    catalogue)."""
    from frbd_data.bearings import load_bearing

    known = dict(meta.attrs.get("bearings", {}) or {})
    out = {}
    for name in pd.unique(meta["bearing_model"]):
        out[name] = known[name] if name in known else load_bearing(str(name))
    return out


def _groups(meta: pd.DataFrame) -> list[tuple[tuple, np.ndarray]]:
    """Row indices of the windows sharing one operating point (fs, speed_rpm, bearing_model)."""
    keys = list(
        zip(meta["fs"].astype(float), meta["speed_rpm"].astype(float), meta["bearing_model"], strict=True)
    )
    index: dict[tuple, list[int]] = {}
    for i, k in enumerate(keys):
        index.setdefault(k, []).append(i)
    return [(k, np.asarray(v, dtype=np.intp)) for k, v in index.items()]


def windows_of(recording: Recording, window_s: float = WINDOW_S) -> np.ndarray:
    """Non-overlapping windows of ``window_s`` seconds; shape (n_windows, round(window_s fs)).

    Raises
    ------
    FrbdError
        If the signal is shorter than one window.
    """
    w_s = positive_number("window_s", window_s, "s")
    n = int(round(w_s * recording.fs_hz))
    x = np.asarray(recording.signal, dtype=np.float64)
    if x.size < n or n < 16:
        raise FrbdError(
            f"{recording.recording_id or 'signal'}: {x.size} samples ({x.size / recording.fs_hz:.3g} s) are "
            f"shorter than one analysis window of {w_s:g} s ({n} samples at {recording.fs_hz:g} Hz)"
        )
    nw = x.size // n
    return x[: nw * n].reshape(nw, n)
