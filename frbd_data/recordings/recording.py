"""One type for every vibration recording (measured or simulated), and its segmentation into windows.

A :class:`Recording` is one channel of one acquisition: the samples, the sampling rate in Hz, the
shaft speed in rpm, the bearing the fault frequencies refer to, and its labels. Its
:meth:`Recording.metadata` uses the column names and vocabularies of the bearing-datasets package
(``fault_type``, ``fault_size_mm``, ``speed_rpm``, ``fs``, ``bearing_model``, ``bpfo`` ... in
shaft orders), so that measured and simulated data share one code path.

:func:`segment` cuts recordings into windows (:class:`Windows`) whose metadata keep each window's
``recording_id`` and ``bearing_id``, so that train/test splits can keep one physical bearing on
one side.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from fractions import Fraction

import numpy as np
import pandas as pd
from bearing_datasets.schema import FAULT_TYPES as _BD_FAULT_TYPES

from frbd_data.bearings import Bearing, KinematicBearing, is_bearing
from frbd_data.errors import FrbdError, UnknownNameError, positive_number

__all__ = [
    "FAULT_TYPES",
    "G_M_S2",
    "canonical_unit",
    "check_signal",
    "COLUMN_NOTES",
    "Recording",
    "Windows",
    "segment",
    "to_si",
]

#: Fault types a :class:`Recording` may carry: bearing-datasets' ``FAULT_TYPES`` ('+'-joined for
#: several faults).
FAULT_TYPES: tuple[str, ...] = tuple(_BD_FAULT_TYPES)

#: Standard gravity, m/s^2 per g (CGPM 1901).
G_M_S2 = 9.80665

# unit -> factor to m/s^2 (None: not an acceleration, cannot be converted); names of bearing-datasets
_UNITS: dict[str, float | None] = {
    "g": G_M_S2,
    "m/s^2": 1.0,
    "V": None,
    "counts": None,
    "normalized": None,
    "unknown": None,
}
_UNIT_ALIASES = {"m/s2": "m/s^2", "m/s**2": "m/s^2", "ms-2": "m/s^2", "m s-2": "m/s^2", "G": "g"}
_OR_POSITIONS = ("", "3:00", "6:00", "12:00")

#: Descriptions of the metadata columns frbd adds to the bearing-datasets standard ones: pass them
#: as ``notes`` to ``bearing_datasets.schema.validate``.
COLUMN_NOTES: dict[str, str] = {
    "or_position": "position of an outer-race fault relative to the load zone (6:00 centred, 3:00 "
    "orthogonal, 12:00 opposite); 'none' for other faults",
    "source_file": "file the samples were read from",
    "speed_source": "where speed_rpm comes from: measured (recorded with the signal), nominal (the "
    "dataset's table), user (given by the user) or simulated",
    "duration_s": "length of the signal (or window) in s",
    "window_index": "index of the window within its recording (0 = first)",
    "start_sample": "index of the window's first sample in its recording",
}


def canonical_unit(unit: str) -> str:
    """The bearing-datasets spelling of a signal unit ('m/s2' -> 'm/s^2').

    Raises
    ------
    UnknownNameError
        If the unit is not one of ``g``, ``m/s^2`` (``m/s2``), ``V``, ``counts``, ``normalized``,
        ``unknown``.
    """
    u = _UNIT_ALIASES.get(str(unit).strip(), str(unit).strip())
    if u not in _UNITS:
        raise UnknownNameError("unit", str(unit), [*_UNITS, "m/s2"])
    return u


_NO_SAMPLES = np.empty(0)
_NO_SAMPLES.flags.writeable = False


def check_signal(signal, what: str = "signal") -> np.ndarray:
    """The samples as a read-only 1-D float64 array, or a one-line :class:`FrbdError`.

    Rejects non-numeric, multi-dimensional, empty and constant signals and NaN/inf samples
    (reporting how many and where the first one is).
    """
    if np.iscomplexobj(signal):
        raise FrbdError(f"{what}: samples must be real numbers, got complex values")
    try:
        x = np.array(signal, dtype=np.float64)  # always a copy: the recording owns its samples
    except (TypeError, ValueError):
        raise FrbdError(f"{what}: samples must be numbers, got {type(signal).__name__}") from None
    if x.ndim == 2 and 1 in x.shape:
        x = x.ravel()
    if x.ndim != 1:
        raise FrbdError(f"{what}: signal must be 1-D, got an array of shape {x.shape}")
    if x.size == 0:
        raise FrbdError(f"{what}: signal is empty (0 samples)")
    bad = ~np.isfinite(x)
    if bad.any():
        first = int(np.argmax(bad))
        raise FrbdError(
            f"{what}: {int(bad.sum())} of {x.size} samples are NaN or infinite "
            f"(first at sample {first}: {x[first]})"
        )
    if x.size == 1 or float(np.ptp(x)) == 0.0:
        raise FrbdError(f"{what}: signal is constant ({x.size} samples all equal to {x[0]:.6g})")
    x.flags.writeable = False
    return x


def _check_channel(values, what: str, n: int, *, constant_ok: bool = False) -> np.ndarray:
    """A speed channel as a read-only 1-D float64 array of ``n`` samples, or a one-line FrbdError."""
    try:
        v = np.array(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise FrbdError(f"{what}: samples must be numbers, got {type(values).__name__}") from None
    if v.ndim == 2 and 1 in v.shape:
        v = v.ravel()
    if v.ndim != 1 or v.size != n:
        raise FrbdError(f"{what}: must have the signal's shape ({n},), got shape {v.shape}")
    bad = ~np.isfinite(v)
    if bad.any():
        raise FrbdError(
            f"{what}: {int(bad.sum())} of {v.size} samples are NaN or infinite "
            f"(first at sample {int(np.argmax(bad))})"
        )
    if not constant_ok and float(np.ptp(v)) == 0.0:
        raise FrbdError(f"{what}: is constant ({v[0]:.6g}): no pulses")
    v.flags.writeable = False
    return v


def _fault_at_sensor(sensor_location: str, fault_location: str) -> bool:
    """bearing-datasets' ``sensor_at_fault``: the sensor location is, contains or is in a fault location."""

    def contains(a: str, b: str) -> bool:
        return a == b or (b.startswith(a + "_") and not b.endswith("_supply"))

    if sensor_location == "unknown":
        return False
    return any(
        contains(sensor_location, f) or contains(f, sensor_location)
        for f in fault_location.split("+")
        if f not in ("none", "unknown")
    )


@dataclass(frozen=True, eq=False)
class Recording:
    """One channel of one vibration recording, with its operating point and labels.

    Parameters
    ----------
    signal : ndarray of shape (n_samples,)
        Samples in ``unit`` (stored as a read-only float64 copy; must be finite, not constant).
    fs_hz : float
        Sampling rate in Hz (> 0).
    speed_rpm : float
        Shaft speed in rpm (> 0): measured when the dataset records it, else nominal
        (``extra['speed_source']`` says which).
    bearing : Bearing or KinematicBearing
        The bearing the fault frequencies refer to (the one nearest the sensor).
    fault_type : str
        bearing-datasets ``FAULT_TYPES`` value: 'normal', 'inner', 'outer', 'rolling_element',
        or 'unknown'.
    fault_size_mm : float
        Fault size in mm; 0 if normal, NaN if not known.
    fault_location : str
        bearing-datasets location of the faulty part ('motor_bearing_de', 'motor_bearing_nde',
        'test_bearing', ...); 'none' exactly when ``fault_type`` is 'normal', 'unknown' when not
        known. The default (None) picks 'none' for normal and 'unknown' otherwise.
    or_position : str
        '3:00', '6:00' or '12:00' for an outer-race fault, '' otherwise.
    load_hp : float or None
        Motor load in hp when the dataset gives one (CWRU); other loads go in ``extra``
        (``load``, ``load_unit``).
    channel : str
        Channel name as the dataset names it ('DE', 'FE', 'BA', a column name ...).
    sensor_location : str
        bearing-datasets location of the sensor ('motor_bearing_de', 'base', 'test_bearing',
        'unknown' ...).
    unit : str
        'g' or 'm/s^2' ('m/s2' is accepted); 'V', 'counts', 'normalized' or 'unknown' for raw data.
    dataset : str
        'cwru', 'mfpt', 'generic' or 'frbd_sim'.
    recording_id : str
        Unique id of this recording and channel, e.g. 'cwru/105/DE'.
    bearing_id : str
        Id of the physical bearing: recordings of one bearing (all loads and channels) share it.
    source_file : str
        File the samples were read from.
    label : str
        The dataset's own label, e.g. 'IR007_1'.
    extra : dict
        Anything else (e.g. ``speed_source``, ``cwru_variable``, ``resampled_from_hz``).
    tachometer : ndarray of shape (n_samples,), optional
        A once-per-revolution pulse train sampled with the signal (any unit, e.g. 5 V TTL): each
        rising edge marks one shaft revolution. Stored read-only; must be finite, not constant.
    speed_trace_rpm : ndarray of shape (n_samples,), optional
        Instantaneous shaft speed in rpm at each sample (finite, >= 0, not all 0).

    With a tachometer or a speed trace, ``speed_rpm`` is the mean speed (what a constant-speed
    analysis assumes). Order tracking (:mod:`classify.features.order_tracking`) works on the whole
    recording, before it is cut into windows: :func:`segment` keeps only the samples, and
    :meth:`crop` / :meth:`resample` carry both arrays along.
    """

    signal: np.ndarray
    fs_hz: float
    speed_rpm: float
    bearing: Bearing | KinematicBearing
    fault_type: str
    fault_size_mm: float = 0.0
    fault_location: str | None = None
    or_position: str = ""
    load_hp: float | None = None
    channel: str = "DE"
    sensor_location: str = ""
    unit: str = "g"
    dataset: str = "generic"
    recording_id: str = ""
    bearing_id: str = ""
    source_file: str = ""
    label: str = ""
    extra: dict = field(default_factory=dict)
    tachometer: np.ndarray | None = None
    speed_trace_rpm: np.ndarray | None = None

    def __post_init__(self) -> None:
        what = self.recording_id or self.source_file or "recording"
        set_ = object.__setattr__
        set_(self, "signal", check_signal(self.signal, what))
        set_(self, "fs_hz", positive_number(f"{what}: fs_hz", self.fs_hz, "Hz"))
        set_(self, "speed_rpm", positive_number(f"{what}: speed_rpm", self.speed_rpm, "rpm"))
        if not is_bearing(self.bearing):
            raise TypeError(
                f"{what}: bearing must be a frbd_data.Bearing or KinematicBearing, "
                f"got {type(self.bearing).__name__}"
            )
        if not all(part in FAULT_TYPES for part in str(self.fault_type).split("+")):  # '+'-joined: several
            raise UnknownNameError("fault_type", self.fault_type, list(FAULT_TYPES))
        size = float(self.fault_size_mm)
        if size < 0 or math.isinf(size):
            raise FrbdError(f"{what}: fault_size_mm must be >= 0 mm (NaN if unknown), got {size}")
        if self.fault_type == "normal" and not size == 0:
            raise FrbdError(f"{what}: a normal recording must have fault_size_mm 0, got {size}")
        set_(self, "fault_size_mm", size)
        loc = self.fault_location
        if loc is None:
            loc = "none" if self.fault_type == "normal" else "unknown"
        if (self.fault_type == "normal") != (loc == "none"):
            raise FrbdError(
                f"{what}: fault_location must be 'none' exactly for fault_type 'normal', got "
                f"fault_type {self.fault_type!r} with fault_location {loc!r}"
            )
        set_(self, "fault_location", loc)
        if self.or_position not in _OR_POSITIONS:
            raise UnknownNameError("outer-race position", self.or_position, list(_OR_POSITIONS))
        if self.or_position and self.fault_type != "outer":
            raise FrbdError(f"{what}: or_position {self.or_position!r} is only for outer-race faults")
        if self.load_hp is not None:
            load = float(self.load_hp)
            if not math.isfinite(load) or load < 0:
                raise FrbdError(f"{what}: load_hp must be a finite number >= 0 hp, got {self.load_hp}")
            set_(self, "load_hp", load)
        set_(self, "unit", canonical_unit(self.unit))
        if not self.sensor_location:
            set_(self, "sensor_location", "unknown")
        set_(self, "extra", dict(self.extra))
        n = self.signal.size
        if self.tachometer is not None:
            set_(self, "tachometer", _check_channel(self.tachometer, f"{what}: tachometer", n))
        if self.speed_trace_rpm is not None:
            v = _check_channel(self.speed_trace_rpm, f"{what}: speed_trace_rpm", n, constant_ok=True)
            if (v < 0).any() or not (v > 0).any():
                raise FrbdError(
                    f"{what}: speed_trace_rpm must be >= 0 rpm and not all 0, got values from "
                    f"{v.min():.6g} to {v.max():.6g} rpm"
                )
            set_(self, "speed_trace_rpm", v)

    @property
    def has_speed_information(self) -> bool:
        """True when the recording carries a tachometer or a speed trace."""
        return self.tachometer is not None or self.speed_trace_rpm is not None

    def crop(self, start: int, stop: int) -> Recording:
        """Samples ``[start, stop)`` (with the tachometer and speed trace cut alike)."""
        sl = slice(int(start), int(stop))
        return replace(
            self,
            signal=self.signal[sl],
            tachometer=None if self.tachometer is None else self.tachometer[sl],
            speed_trace_rpm=None if self.speed_trace_rpm is None else self.speed_trace_rpm[sl],
        )

    # ---- basic properties ----------------------------------------------------------------
    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.signal.size)

    def duration_s(self) -> float:
        """Length of the signal in s (``n_samples / fs_hz``)."""
        return self.signal.size / self.fs_hz

    def without_samples(self) -> Recording:
        """This recording's description without its samples (``signal`` is an empty array).

        What a table of results needs, so that a batch need not keep every signal in memory; it
        is not a recording to analyse (``n_samples`` is 0; the tachometer and speed trace are
        dropped too).
        """
        import copy

        out = copy.copy(self)  # no __post_init__: every field was checked already
        object.__setattr__(out, "signal", _NO_SAMPLES)
        object.__setattr__(out, "tachometer", None)
        object.__setattr__(out, "speed_trace_rpm", None)
        return out

    @property
    def shaft_hz(self) -> float:
        """Shaft rotation frequency in Hz (``speed_rpm / 60``)."""
        return self.speed_rpm / 60.0

    def fault_frequencies_hz(self) -> dict[str, float]:
        """FTF, BPFO, BPFI and BSF of the bearing at this speed, in Hz (keys of ``fault_orders``)."""
        return {k: v * self.shaft_hz for k, v in self.bearing.fault_orders().items()}

    def __repr__(self) -> str:
        return (
            f"Recording({self.recording_id or self.source_file!r}, {self.fault_type}, "
            f"{self.n_samples} samples at {self.fs_hz:g} Hz, {self.speed_rpm:g} rpm, "
            f"{self.bearing.name}, {self.channel}, {self.unit})"
        )

    # ---- conversions ---------------------------------------------------------------------
    def resample(self, fs_hz: float) -> Recording:
        """The same recording at another sampling rate (polyphase, anti-aliased).

        Uses :func:`scipy.signal.resample_poly` with the exact rational ratio of the two rates
        (e.g. 48 kHz -> 12 kHz is up 1, down 4; the new length is ``ceil(n * up / down)``).
        ``recording_id`` and ``bearing_id`` are unchanged; ``extra['resampled_from_hz']`` keeps
        the original rate.

        Parameters
        ----------
        fs_hz : float
            New sampling rate in Hz (> 0).

        Raises
        ------
        FrbdError
            If the rate is not positive or the ratio needs factors above 10000.
        """
        from scipy.signal import resample_poly

        new = positive_number("fs_hz", fs_hz, "Hz")
        if new == self.fs_hz:
            return self
        ratio = _exact_fraction(new) / _exact_fraction(self.fs_hz)
        up, down = ratio.numerator, ratio.denominator
        if max(up, down) > 10_000:
            raise FrbdError(
                f"cannot resample {self.fs_hz:g} Hz to {new:g} Hz: the ratio {up}/{down} is not a "
                "small rational number (factors must be <= 10000)"
            )
        y = resample_poly(self.signal, up, down)
        extra = dict(self.extra)
        extra.setdefault("resampled_from_hz", self.fs_hz)
        # the speed channels are interpolated linearly (a tachometer edge keeps its time to a
        # fraction of a sample; a polyphase filter would make the pulses ring)
        t_old = np.arange(self.n_samples) / self.fs_hz
        t_new = np.arange(y.size) / new

        def interp(v):
            return None if v is None else np.interp(t_new, t_old, v)

        return replace(
            self,
            signal=y,
            fs_hz=new,
            extra=extra,
            tachometer=interp(self.tachometer),
            speed_trace_rpm=interp(self.speed_trace_rpm),
        )

    def in_unit(self, unit: str) -> Recording:
        """The same recording in another acceleration unit ('g' or 'm/s^2'; 1 g = 9.80665 m/s^2).

        Raises
        ------
        FrbdError
            If either unit is not an acceleration (raw volts, counts ...).
        """
        target = canonical_unit(unit)
        if target == self.unit:
            return self
        a, b = _UNITS[self.unit], _UNITS[target]
        if a is None or b is None:
            raise FrbdError(f"cannot convert a signal in {self.unit!r} to {target!r}: only g <-> m/s^2")
        return replace(self, signal=self.signal * (a / b), unit=target)

    # ---- metadata ------------------------------------------------------------------------
    def metadata(self) -> dict:
        """One row of bearing-datasets metadata (plus frbd's own columns, see :data:`COLUMN_NOTES`).

        Keys: dataset, signal_id (= recording_id), recording_id, native_label, channel,
        sensor_location, fs (Hz), n_samples, fault_type, fault_location, sensor_at_fault,
        quantity, unit, speed_rpm, load and load_unit (when known), fault_origin, fault_size_mm,
        bearing_id, bearing_model, bpfo, bpfi, bsf, ftf (shaft orders), or_position, source_file,
        speed_source, duration_s. The storage columns of a bearing-datasets build (signal_file,
        signal_row_group, signal_row) are not included.
        """
        orders = self.bearing.fault_orders()
        origin = self.extra.get("fault_origin")
        if origin is None:
            origin = "none" if self.fault_type == "normal" else "unknown"
        row = {
            "dataset": self.dataset,
            "signal_id": self.recording_id,
            "recording_id": self.recording_id,
            "native_label": self.label,
            "channel": self.channel,
            "sensor_location": self.sensor_location,
            "fs": self.fs_hz,
            "n_samples": self.n_samples,
            "fault_type": self.fault_type,
            "fault_location": self.fault_location,
            "sensor_at_fault": _fault_at_sensor(self.sensor_location, self.fault_location),
            "quantity": "acceleration" if _UNITS[self.unit] is not None else "unknown",
            "unit": self.unit,
            "speed_rpm": self.speed_rpm,
        }
        if self.load_hp is not None:
            row["load"], row["load_unit"] = self.load_hp, "hp"
        elif "load" in self.extra and "load_unit" in self.extra:
            row["load"], row["load_unit"] = float(self.extra["load"]), str(self.extra["load_unit"])
        row.update(
            {
                "fault_origin": origin,
                "fault_size_mm": self.fault_size_mm,
                "bearing_id": self.bearing_id,
                "bearing_model": self.bearing.name,
                "bpfo": orders["bpfo"],
                "bpfi": orders["bpfi"],
                "bsf": orders["bsf"],
                "ftf": orders["ftf"],
                "or_position": self.or_position or "none",
                "source_file": self.source_file,
                "speed_source": str(self.extra.get("speed_source", "unknown")),
                "duration_s": self.duration_s(),
            }
        )
        return row


def to_si(recording: Recording) -> Recording:
    """The recording in m/s^2 (a signal in g is multiplied by 9.80665)."""
    return recording.in_unit("m/s^2")


def _exact_fraction(x: float) -> Fraction:
    f = Fraction(x).limit_denominator(1000)
    if abs(float(f) - x) > 1e-9 * abs(x):
        raise FrbdError(f"sampling rate {x!r} Hz is not a simple rational number; cannot resample exactly")
    return f


# ---- windows -----------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Windows:
    """Fixed-length windows cut from recordings, with one metadata row per window.

    Attributes
    ----------
    X : ndarray of shape (n_windows, window)
        Samples (float64), in each recording's unit.
    meta : DataFrame
        One row per window: every :meth:`Recording.metadata` column, with ``signal_id`` made unique
        per window ('<recording_id>/w<index>'), ``n_samples`` and ``duration_s`` of the window, plus
        ``window_index`` and ``start_sample``.
    """

    X: np.ndarray
    meta: pd.DataFrame

    def __post_init__(self) -> None:
        if self.X.ndim != 2:
            raise FrbdError(f"Windows.X must be 2-D (n_windows, window), got shape {self.X.shape}")
        if len(self.meta) != self.X.shape[0]:
            raise FrbdError(f"Windows.meta has {len(self.meta)} rows for {self.X.shape[0]} windows")

    def __len__(self) -> int:
        return int(self.X.shape[0])

    @property
    def window(self) -> int:
        """Window length in samples."""
        return int(self.X.shape[1])

    @property
    def fs_hz(self) -> float:
        """The common sampling rate in Hz; a :class:`FrbdError` if the windows mix rates."""
        rates = sorted(set(self.meta["fs"].astype(float)))
        if len(rates) != 1:
            raise FrbdError(
                f"windows mix sampling rates {', '.join(f'{r:g}' for r in rates)} Hz: resample the "
                "recordings to one rate first (Recording.resample)"
            )
        return rates[0]

    @property
    def y(self) -> np.ndarray:
        """``fault_type`` of every window, shape (n_windows,)."""
        return self.meta["fault_type"].to_numpy()

    @property
    def speed_rpm(self) -> np.ndarray:
        """Shaft speed of every window in rpm, shape (n_windows,)."""
        return self.meta["speed_rpm"].to_numpy(dtype=float)

    def groups(self, key: str = "bearing_id") -> np.ndarray:
        """Group label of every window (default: the physical bearing), for grouped splits."""
        if key not in self.meta.columns:
            raise UnknownNameError("metadata column", key, list(self.meta.columns))
        return self.meta[key].to_numpy()


def segment(recordings: Recording | Iterable[Recording], window: int, hop: int | None = None) -> Windows:
    """Cut recordings into windows of ``window`` samples, every ``hop`` samples.

    Parameters
    ----------
    recordings : Recording or iterable of Recording
    window : int
        Window length in samples (> 0).
    hop : int, optional
        Step between window starts in samples (> 0); default ``window`` (no overlap). The tail
        shorter than a window is dropped.

    Returns
    -------
    Windows

    Raises
    ------
    FrbdError
        If there are no recordings, or a signal is shorter than one window.
    """
    if isinstance(recordings, Recording):
        recordings = [recordings]
    recordings = list(recordings)
    window = _positive_int("window", window)
    hop = window if hop is None else _positive_int("hop", hop)
    if not recordings:
        raise FrbdError("no recordings to segment")
    blocks, rows = [], []
    for rec in recordings:
        if not isinstance(rec, Recording):
            raise TypeError(f"segment() needs Recording objects, got {type(rec).__name__}")
        n = rec.n_samples
        if n < window:
            raise FrbdError(
                f"{rec.recording_id or rec.source_file}: signal of {n} samples "
                f"({rec.duration_s():.4g} s) is shorter than one window of {window} samples"
            )
        starts = np.arange(0, n - window + 1, hop)
        view = np.lib.stride_tricks.sliding_window_view(rec.signal, window)[::hop]
        blocks.append(view)
        base = rec.metadata()
        base["n_samples"] = window
        base["duration_s"] = window / rec.fs_hz
        for i, s in enumerate(starts):
            row = dict(base)
            row["signal_id"] = f"{rec.recording_id}/w{i}"
            row["window_index"] = i
            row["start_sample"] = int(s)
            rows.append(row)
    X = np.ascontiguousarray(np.concatenate(blocks, axis=0), dtype=np.float64)
    meta = pd.DataFrame(rows)
    for col in ("window_index", "start_sample", "n_samples"):
        meta[col] = meta[col].astype(np.int64)
    return Windows(X=X, meta=meta)


def _positive_int(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an int number of samples, got {type(value).__name__}")
    if value <= 0:
        raise FrbdError(f"{name} must be > 0 samples, got {value}")
    return int(value)
