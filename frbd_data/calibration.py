"""Calibration of the simulator's transfer path and background to one machine.

A simulated corpus helps a classifier only if it looks like the target machine. What a
recording of a *healthy* bearing tells about that machine is its background: the spectrum of
everything but the bearing fault, shaped by the structure between bearing and accelerometer.
:func:`calibrate` estimates from one or more recordings (healthy ones are enough):

* **background level and spectrum**: the RMS of the recording (after removing the mean) and
  its smoothed amplitude spectrum, the median of the Welch PSD in bands (the median ignores
  the narrow shaft harmonics). The simulator adds noise of that RMS and that spectrum
  (:class:`~frbd_data.physics.simulator.Sensor` ``noise_std_m_s2``, ``noise_shape_hz``, ``noise_shape_db``).
* **transfer-path resonances and damping**: the strongest humps of that spectrum above
  ``min_resonance_hz`` (prominence >= 3 dB): centre frequency, damping ratio from the half-power
  (-3 dB) width, zeta = (f2 - f1) / (2 f0), and weights that reproduce their relative heights
  (a mount resonance peaks at w / (2 zeta)). These become the sensor's ``resonances_hz``,
  ``damping_ratios`` and ``weights``, through which the simulated bearing response is read.
* **fault-to-background ratio**: how strong a fault is at the sensor relative to the
  background is *not* observable in a healthy recording (it depends on the damage, the load
  and transfer-path losses the model does not know). The calibration therefore simulates a
  reference fault (an outer-race spall of 0.36 mm in the load zone, at the recording's speed,
  through the calibrated path, no noise), measures its RMS ``R``, and writes a sweep axis
  ``gain`` (log-uniform) that puts the simulated fault responses between
  ``fault_to_background_db[0]`` and ``[1]`` dB of the background RMS: the corpus spans faults
  weaker and stronger than the model's nominal ones, and no real fault recording is needed.

A recording that cannot be used (not an acceleration, shorter than 0.25 s, without spectral
content) stops :func:`calibrate` by default; with ``on_error="skip"`` it is left out with its
reason, recorded in the fragment (``calibration.skipped`` and ``notes``), and the calibration
proceeds on the others (``frbd calibrate`` does that, and skips files it cannot load likewise).

The result is written as a sweep-config *fragment* (:meth:`Calibration.to_fragment`): a
``sensor`` section, ``axes`` to add to every block (``gain``, a spread of ``noise_std_m_s2``
around the measured level) and ``drop_axes`` the fragment replaces (``resonance_hz``,
``noise_std_m_s2``), plus a ``calibration`` record of the sources (file, sha256, estimates).
:func:`frbd_data.datasets.config.apply_calibration` merges a fragment into a raw sweep config;
``frbd sweep CONFIG --calibration FRAGMENT`` and the ``calibration:`` key of a sweep config use it.

Examples
--------
>>> import numpy as np
>>> from frbd_data.recordings import Recording
>>> rng = np.random.default_rng(0)
>>> rec = Recording(signal=rng.normal(0, 0.7, 24_000), fs_hz=12_000, speed_rpm=1797,
...                 bearing="6205-2RS", unit="m/s^2")
>>> cal = calibrate([rec], n_resonances=0, reference=False)
>>> round(cal.background_rms_m_s2, 2)
0.7
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.signal
import yaml

from frbd_data.errors import FrbdError, positive_number
from frbd_data.recordings.loaders import BATCH_ERRORS, LoadFailure, RecordingFailedError, failure_reason
from frbd_data.recordings.recording import Recording

__all__ = [
    "Calibration",
    "calibrate",
    "plot_calibration",
    "write_fragment",
]

#: Default range of the fault response RMS relative to the background RMS, in dB.
FAULT_TO_BACKGROUND_DB = (-6.0, 20.0)
#: Number of bands of the background spectrum (linear in frequency up to fs/2).
N_BANDS = 96
#: Domain randomisation of the transfer path (``randomise=True``): each fitted resonance
#: frequency, damping ratio and weight becomes an axis spanning value / spread .. value * spread
#: (log-uniform). Chosen from physics and the healthy record's own fit, never from a fault record:
#: * frequency 1.25 (+-25 %, about +-2 dB in hump position): a housing/mount resonance moves with
#:   mounting torque, temperature, load and the accelerometer's stud; another motor of the same
#:   frame has its humps elsewhere by that much (and the half-power fit of a 62.5 Hz-band
#:   spectrum is itself only good to about one band at 3 kHz, 2 %);
#: * damping ratio 2 (a factor of 2 each way): the half-power width of a hump in a Welch
#:   median spectrum is uncertain by that much (bands of 62.5 Hz against widths of 120-330 Hz),
#:   and structural damping of bolted joints varies by about 2x between assemblies;
#: * weight 2: relative heights of the humps change with the sensor's position and the load path;
#: the noise level spread (``noise_spread``) and the fault-to-background range stay as given.
RANDOMISE_SPREADS = {"resonances_hz": 1.25, "damping_ratios": 2.0, "weights": 2.0}
#: Domain randomisation of the background spectrum's *shape* (``randomise=True``; the level has
#: ``noise_spread``): half-widths of uniform axes around the measured shape, in the simulator's
#: :class:`~frbd_data.physics.simulator.Sensor` terms. Set from the healthy record only, by the
#: difference between the two accelerometers of one machine (the drive- and fan-end channels of
#: the first half of CWRU 97.mat, the benchmark's calibration part), i.e. what moving the sensor
#: to another housing of the same kind of machine changes; no fault record was looked at:
#: * ``noise_tilt_db_per_octave`` 1.5 (a tilt of -1.5..+1.5 dB per octave above
#:   ``noise_tilt_from_hz`` = ``min_resonance_hz``, 1 kHz): the least-squares slopes of the two
#:   channels' band spectra above 1 kHz (where the transfer path lives) are -0.30 and +1.11
#:   dB/octave, 1.4 apart; physically the mount (stud, glue, magnet), the accelerometer's own
#:   resonance and the cable tilt a housing's high-frequency background by that order;
#: * ``noise_ripple_db`` 3.0 (each knot uniform in -3..+3 dB, one knot per octave of the band
#:   spectrum, 9 knots from 31 Hz to 6 kHz, interpolated in log-frequency): the two channels'
#:   shapes differ, after their level and tilt are taken out and smoothed over one octave, by a
#:   standard deviation of 1.73 dB; a uniform -3..+3 dB has that standard deviation (3/sqrt 3).
#: Narrower structure than an octave (the shaft harmonics, the humps) is the measured one's.
RANDOMISE_BACKGROUND = {"noise_tilt_db_per_octave": 1.5, "noise_ripple_db": 3.0}
#: Knots of the background ripple per octave of the band spectrum.
RIPPLE_KNOTS_PER_OCTAVE = 1.0


@dataclass(frozen=True)
class Calibration:
    """What :func:`calibrate` estimated (SI units), and the fragment it writes."""

    fs_hz: float
    background_rms_m_s2: float
    noise_shape_hz: tuple[float, ...]
    noise_shape_db: tuple[float, ...]
    resonances_hz: tuple[float, ...]
    damping_ratios: tuple[float, ...]
    weights: tuple[float, ...]
    sources: tuple[dict, ...] = ()
    reference_response_rms_m_s2: float | None = None
    fault_to_background_db: tuple[float, float] = FAULT_TO_BACKGROUND_DB
    noise_spread: float = 1.2
    notes: tuple[str, ...] = field(default_factory=tuple)
    skipped: tuple[dict, ...] = ()
    #: Spreads of the transfer-path axes (:data:`RANDOMISE_SPREADS`), empty: the fitted path fixed.
    randomise: tuple[tuple[str, float], ...] = ()
    #: Half-widths of the background-shape axes (:data:`RANDOMISE_BACKGROUND`), empty: the
    #: measured shape fixed.
    randomise_background: tuple[tuple[str, float], ...] = ()
    #: Lowest frequency of the background tilt (Hz): ``min_resonance_hz`` of the fit.
    tilt_from_hz: float = 1000.0
    #: Part of every recording used, as fractions (start, end) of its length.
    part: tuple[float, float] = (0.0, 1.0)

    @property
    def gain_range(self) -> tuple[float, float] | None:
        """(low, high) of the ``gain`` axis, or None without a reference simulation."""
        r = self.reference_response_rms_m_s2
        if not r:
            return None
        lo_db, hi_db = self.fault_to_background_db
        base = self.background_rms_m_s2 / r
        return base * 10 ** (lo_db / 20.0), base * 10 ** (hi_db / 20.0)

    @property
    def n_ripple_knots(self) -> int:
        """Knots of the background ripple: :data:`RIPPLE_KNOTS_PER_OCTAVE` per octave of the
        band spectrum (lowest non-zero band centre to the highest), at least 2."""
        hz = [f for f in self.noise_shape_hz if f > 0]
        if len(hz) < 2:
            return 0
        return max(2, int(round(math.log2(hz[-1] / hz[0]) * RIPPLE_KNOTS_PER_OCTAVE)) + 1)

    def to_fragment(self) -> dict:
        """The sweep-config fragment (plain YAML-able dict)."""
        sensor: dict = {
            "noise_std_m_s2": _r(self.background_rms_m_s2),
            "noise_shape_hz": [_r(f) for f in self.noise_shape_hz],
            "noise_shape_db": [round(float(v), 2) for v in self.noise_shape_db],
        }
        if self.resonances_hz:
            sensor["resonances_hz"] = [_r(f) for f in self.resonances_hz]
            sensor["damping_ratios"] = [_r(z) for z in self.damping_ratios]
            sensor["weights"] = [_r(w) for w in self.weights]
        axes: dict = {}
        gr = self.gain_range
        if gr is not None:
            axes["gain"] = {"low": _r(gr[0]), "high": _r(gr[1]), "scale": "log"}
        if self.noise_spread > 1:
            axes["noise_std_m_s2"] = {
                "low": _r(self.background_rms_m_s2 / self.noise_spread),
                "high": _r(self.background_rms_m_s2 * self.noise_spread),
                "scale": "log",
            }
        if self.resonances_hz:
            for key, spread in self.randomise:
                values = getattr(self, key)
                for i, v in enumerate(values):
                    hi = v * spread
                    if key == "damping_ratios":
                        hi = min(hi, 0.5)
                    axes[f"sensor.{key}.{i}"] = {"low": _r(v / spread), "high": _r(hi), "scale": "log"}
        bg = dict(self.randomise_background)
        if bg.get("noise_tilt_db_per_octave"):
            t = float(bg["noise_tilt_db_per_octave"])
            sensor["noise_tilt_from_hz"] = _r(self.tilt_from_hz)
            axes["sensor.noise_tilt_db_per_octave"] = {"low": -t, "high": t}
        if bg.get("noise_ripple_db"):
            a = float(bg["noise_ripple_db"])
            sensor["noise_ripple_db"] = [0.0] * self.n_ripple_knots
            for i in range(self.n_ripple_knots):
                axes[f"sensor.noise_ripple_db.{i}"] = {"low": -a, "high": a}
        drop = ["resonance_hz"] if self.resonances_hz else []
        drop.append("noise_std_m_s2")
        if gr is not None:
            drop.append("gain")
        record = {
            "fs_hz": _r(self.fs_hz),
            "background_rms_m_s2": _r(self.background_rms_m_s2),
            "reference_response_rms_m_s2": (
                None if self.reference_response_rms_m_s2 is None else _r(self.reference_response_rms_m_s2)
            ),
            "fault_to_background_db": [float(v) for v in self.fault_to_background_db],
            **({"part": [float(v) for v in self.part]} if self.part != (0.0, 1.0) else {}),
            **({"randomise": dict(self.randomise)} if self.randomise else {}),
            **({"randomise_background": bg} if bg else {}),
            "sources": [dict(s) for s in self.sources],
            "skipped": [dict(s) for s in self.skipped],
            "notes": list(self.notes),
        }
        return {"calibration": record, "sensor": sensor, "axes": axes, "drop_axes": drop}

    def summary(self) -> str:
        """A few readable lines."""
        lines = [
            f"background: {self.background_rms_m_s2:.4g} m/s^2 RMS at {self.fs_hz:g} Hz "
            f"from {len(self.sources)} recording(s)"
            + (f"; {len(self.skipped)} skipped (listed in the fragment)" if self.skipped else "")
        ]
        for f, z, w in zip(self.resonances_hz, self.damping_ratios, self.weights, strict=True):
            lines.append(f"resonance {f:7.0f} Hz  zeta {z:.3f}  weight {w:.3f}")
        if not self.resonances_hz:
            lines.append("no resonance found: the sensor's transfer path is kept")
        gr = self.gain_range
        if gr is not None:
            lo, hi = self.fault_to_background_db
            lines.append(
                f"reference fault response {self.reference_response_rms_m_s2:.4g} m/s^2 RMS -> gain "
                f"{gr[0]:.3g}..{gr[1]:.3g} (fault {lo:+g}..{hi:+g} dB re background)"
            )
        return "\n".join(lines)


def _r(v: float) -> float:
    """Round to 5 significant digits for a readable YAML file."""
    v = float(v)
    return 0.0 if v == 0 else float(f"{v:.5g}")


def _sha256(path: str | None) -> str | None:
    from frbd_data.recordings.loaders import file_sha256

    return file_sha256(path) if path and Path(path).is_file() else None


def _band_spectrum(x: np.ndarray, fs_hz: float, n_bands: int) -> tuple[np.ndarray, np.ndarray]:
    """Band centres (Hz) and the median Welch PSD in each band ((m/s^2)^2/Hz)."""
    nper = int(min(len(x), 2 ** int(round(math.log2(fs_hz / 4.0)))))  # ~4 Hz resolution
    f, p = scipy.signal.welch(x, fs=fs_hz, nperseg=nper, detrend="constant")
    edges = np.linspace(0.0, fs_hz / 2.0, n_bands + 1)
    centres = 0.5 * (edges[:-1] + edges[1:])
    med = np.empty(n_bands)
    for i in range(n_bands):
        sel = (f >= edges[i]) & (f < edges[i + 1])
        med[i] = np.median(p[sel]) if np.any(sel) else np.nan
    good = np.isfinite(med) & (med > 0)
    if not np.any(good):
        raise FrbdError("the recordings have no spectral content to calibrate from (all zero?)")
    med = np.where(good, med, np.min(med[good]))
    return centres, med


def _resonances(centres, psd, n_resonances: int, min_hz: float, max_hz: float):
    """The strongest humps of the band spectrum: (f0, zeta, height) sorted by frequency."""
    db = 10.0 * np.log10(psd)
    peaks, props = scipy.signal.find_peaks(db, prominence=3.0)
    keep = [i for i in peaks if min_hz <= centres[i] <= max_hz]
    keep.sort(key=lambda i: db[i], reverse=True)
    out = []
    df = centres[1] - centres[0]
    for i in keep[:n_resonances]:
        half = db[i] - 3.0
        lo = i
        while lo > 0 and db[lo - 1] > half:
            lo -= 1
        hi = i
        while hi < len(db) - 1 and db[hi + 1] > half:
            hi += 1
        # interpolate the -3 dB crossings between bands
        f1 = centres[lo] - (df * (db[lo] - half) / max(db[lo] - db[lo - 1], 1e-9) if lo > 0 else 0.5 * df)
        f2 = centres[hi] + (
            df * (db[hi] - half) / max(db[hi] - db[hi + 1], 1e-9) if hi < len(db) - 1 else 0.5 * df
        )
        f0 = float(centres[i])
        zeta = float(np.clip((f2 - f1) / (2.0 * f0), 0.01, 0.3))
        out.append((f0, zeta, float(psd[i])))
    out.sort()
    return out


def _skip_record(item, error: str) -> dict:
    """What the fragment records of a skipped recording (a Recording or a LoadFailure)."""
    if isinstance(item, LoadFailure):
        return {"file": item.file, "recording_id": item.recording_id or None, "error": item.error}
    if isinstance(item, Recording):
        return {
            "file": Path(item.source_file).name if item.source_file else None,
            "recording_id": item.recording_id,
            "error": error,
        }
    return {
        "file": str(item.get("file")),
        "recording_id": item.get("recording_id"),
        "error": str(item["error"]),
    }


def calibrate(
    recordings: Recording | Iterable[Recording],
    *,
    fs_hz: float | None = None,
    n_resonances: int = 3,
    min_resonance_hz: float = 1000.0,
    n_bands: int = N_BANDS,
    fault_to_background_db: tuple[float, float] = FAULT_TO_BACKGROUND_DB,
    noise_spread: float = 1.2,
    reference: bool = True,
    on_error: str = "raise",
    skipped: Iterable = (),
    part: tuple[float, float] = (0.0, 1.0),
    randomise: bool = False,
) -> Calibration:
    """Estimate the transfer path and background of a machine from its recordings.

    Parameters
    ----------
    recordings : Recording or iterable of Recording
        Acceleration recordings (g or m/s^2) of the machine; healthy ones are enough. All must
        share one bearing (the reference fault is simulated on it).
    fs_hz : float, optional
        Sampling rate of the corpus to generate (recordings are resampled to it first); default
        the rate of the first usable recording.
    n_resonances : int
        Resonances to estimate (0: keep the sensor's transfer path).
    min_resonance_hz : float
        Lowest frequency a transfer-path resonance may have: below it the spectrum of a motor
        is dominated by shaft and electrical harmonics, not by the path fault impacts ring.
    n_bands : int
        Bands of the background spectrum (>= 8).
    fault_to_background_db : (float, float)
        Range of the fault response RMS relative to the background RMS written as the ``gain``
        axis.
    noise_spread : float
        The ``noise_std_m_s2`` axis spans level / spread .. level * spread (1: no axis); the
        default 1.2 (+-1.6 dB) lets the healthy level vary a little from run to run without
        overlapping the weakest faults.
    reference : bool
        Simulate the reference fault (needed for the ``gain`` axis).
    on_error : {'raise', 'skip'}
        What a recording that cannot be used does (not an acceleration, shorter than 0.25 s,
        no spectral content, cannot be resampled): 'raise' stops with
        :class:`~frbd_data.recordings.loaders.RecordingFailedError`; 'skip' leaves it out, with its
        reason in ``Calibration.skipped`` and the notes.
    skipped : iterable of LoadFailure or dict
        Recordings the caller could not load (``frbd calibrate``): recorded in ``skipped`` too.
    part : (float, float)
        Use only this part of every recording, as fractions of its length: ``(0, 0.5)``
        calibrates on the first half and leaves the second half as an unseen test record.
    randomise : bool
        Domain randomisation: write the fitted resonances, damping ratios and weights as axes
        spanning :data:`RANDOMISE_SPREADS` around the fit instead of fixed values, and the
        background shape's tilt and ripple as axes of :data:`RANDOMISE_BACKGROUND`.

    Returns
    -------
    Calibration

    Raises
    ------
    FrbdError
        No recordings (none usable with 'skip'), mixed bearings, or a bad parameter;
        RecordingFailedError (a FrbdError) for an unusable recording with 'raise'.
    """
    if on_error not in ("raise", "skip"):
        raise FrbdError(f"on_error must be 'raise' or 'skip', got {on_error!r}")
    recs = [recordings] if isinstance(recordings, Recording) else list(recordings)
    skips = [_skip_record(s, "") for s in skipped]
    if not recs:
        if skips:
            raise FrbdError(
                f"none of the {len(skips)} recording(s) can be used to calibrate; first: "
                f"{skips[0]['file']}: {skips[0]['error']}"
            )
        raise FrbdError("calibrate needs at least one recording")
    for r in recs:
        if not isinstance(r, Recording):
            raise TypeError(f"calibrate() needs Recording objects, got {type(r).__name__}")
    if fs_hz is not None:
        positive_number("fs_hz", fs_hz, "Hz")
    if not isinstance(n_resonances, int) or n_resonances < 0:
        raise FrbdError(f"n_resonances must be an integer >= 0, got {n_resonances!r}")
    if not isinstance(n_bands, int) or n_bands < 8:
        raise FrbdError(f"n_bands must be an integer >= 8, got {n_bands!r}")
    lo_db, hi_db = (float(v) for v in fault_to_background_db)
    if not (math.isfinite(lo_db) and math.isfinite(hi_db) and hi_db > lo_db):
        raise FrbdError(
            f"fault_to_background_db must be (low, high) with high > low, got {fault_to_background_db}"
        )
    if not (math.isfinite(noise_spread) and noise_spread >= 1):
        raise FrbdError(f"noise_spread must be >= 1, got {noise_spread!r}")
    p0, p1 = (float(v) for v in part)
    if not (0.0 <= p0 < p1 <= 1.0):
        raise FrbdError(f"part must be (start, end) fractions with 0 <= start < end <= 1, got {tuple(part)}")
    bearings = {r.bearing.name for r in recs}
    if len(bearings) > 1:
        raise FrbdError(
            f"the recordings are of different bearings ({', '.join(sorted(bearings))}): calibrate one machine"
        )

    target = None if fs_hz is None else float(fs_hz)
    psds, power, sources, used = [], [], [], []
    centres = None
    for orig in recs:
        name = orig.recording_id or orig.source_file
        try:
            if orig.unit not in ("g", "m/s^2"):
                raise FrbdError(f"{name}: unit {orig.unit!r} is not an acceleration (g or m/s^2)")
            fs = float(orig.fs_hz) if target is None else target
            r = orig.in_unit("m/s^2")
            if (p0, p1) != (0.0, 1.0):
                from dataclasses import replace as _replace

                n = len(r.signal)
                r = _replace(r, signal=np.asarray(r.signal)[int(round(p0 * n)) : int(round(p1 * n))])
            if r.fs_hz != fs:
                r = r.resample(fs)
            x = np.asarray(r.signal, dtype=float) - float(np.mean(r.signal))
            if len(x) < int(fs / 4):
                raise FrbdError(f"{name}: {len(x)} samples are too short to calibrate (>= 0.25 s)")
            c, psd = _band_spectrum(x, fs, n_bands)
        except BATCH_ERRORS as exc:
            reason = failure_reason(exc)
            if on_error == "raise":
                raise RecordingFailedError(reason, name) from exc
            skips.append(_skip_record(orig, reason))
            continue
        target, centres = fs, c
        psds.append(psd)
        power.append(float(np.mean(x**2)))
        used.append(orig)
        sources.append(
            {
                "recording_id": r.recording_id,
                "file": Path(r.source_file).name if r.source_file else None,
                "sha256": _sha256(r.source_file),
                "fault_type": r.fault_type,
                "speed_rpm": float(r.speed_rpm),
                "fs_hz": float(orig.fs_hz),
                "rms_m_s2": math.sqrt(power[-1]),
                **({"part": [p0, p1]} if (p0, p1) != (0.0, 1.0) else {}),
            }
        )
    if not used:
        raise FrbdError(
            f"none of the {len(skips)} recording(s) can be used to calibrate; first: "
            f"{skips[0]['file'] or skips[0]['recording_id']}: {skips[0]['error']}"
        )
    psd = np.exp(np.mean(np.log(np.vstack(psds)), axis=0))  # geometric mean over recordings
    rms = math.sqrt(float(np.mean(power)))
    shape_db = 10.0 * np.log10(psd / np.max(psd))  # amplitude spectrum in dB re its maximum
    res = _resonances(centres, psd, n_resonances, float(min_resonance_hz), 0.45 * target)
    notes = []
    if any(r.fault_type not in ("normal", "unknown") for r in used):
        notes.append(
            "some recordings are not healthy: their fault content is part of the background estimate"
        )
    if skips:
        notes.append(
            f"skipped {len(skips)} recording(s) that could not be used: "
            + "; ".join(f"{s['file'] or s['recording_id']}: {s['error']}" for s in skips)
        )
    if res:
        f0 = tuple(f for f, _, _ in res)
        zetas = tuple(z for _, z, _ in res)
        raw_w = np.array([math.sqrt(h) * 2.0 * z for _, z, h in res])
        weights = tuple(float(w) for w in raw_w / np.max(raw_w))
    else:
        f0 = zetas = weights = ()
    cal = Calibration(
        fs_hz=target,
        background_rms_m_s2=rms,
        noise_shape_hz=tuple(float(c) for c in centres),
        noise_shape_db=tuple(float(v) for v in shape_db),
        resonances_hz=f0,
        damping_ratios=zetas,
        weights=weights,
        sources=tuple(sources),
        fault_to_background_db=(lo_db, hi_db),
        noise_spread=float(noise_spread),
        notes=tuple(notes),
        skipped=tuple(skips),
        randomise=tuple(RANDOMISE_SPREADS.items()) if randomise else (),
        randomise_background=tuple(RANDOMISE_BACKGROUND.items()) if randomise else (),
        tilt_from_hz=float(min_resonance_hz),
        part=(p0, p1),
    )
    if reference:
        from dataclasses import replace

        cal = replace(cal, reference_response_rms_m_s2=_reference_response(cal, used[0]))
    return cal


def _reference_response(cal: Calibration, rec: Recording) -> float:
    """RMS (m/s^2) of the reference fault through the calibrated path, without noise."""
    from frbd_data.physics.defects import Spall
    from frbd_data.physics.simulator import Operating, Sensor, simulate

    sensor = Sensor(noise_std_m_s2=0.0)
    if cal.resonances_hz:
        sensor = Sensor(
            resonances_hz=cal.resonances_hz,
            damping_ratios=cal.damping_ratios,
            weights=cal.weights,
            noise_std_m_s2=0.0,
        )
    res = simulate(
        rec.bearing,
        Operating(speed_rpm=float(rec.speed_rpm)),
        Spall(location="outer", length_mm=0.36, depth_mm=0.28, edge_radius_mm=0.07, angle_deg=0.0),
        duration_s=0.5,
        fs_hz=cal.fs_hz,
        seed=0,
        sensor=sensor,
    )
    return float(np.sqrt(np.mean(res.acceleration**2)))


# ---- fragments -------------------------------------------------------------------------
def background_section(recordings, part, channel: str, fragment_path) -> dict:
    """The ``background`` entry of a fragment that makes a sweep add the calibration's recording
    itself (one recording; its ``part``; ``channel`` as the calibration read it): the file relative
    to the fragment's folder, its checksum, and for a generic file its rate and unit.

    Raises
    ------
    FrbdError
        Not exactly one recording, or one without a source file.
    """
    import os

    from frbd_data.recordings.loaders import dataset_of

    recs = list(recordings)
    if len(recs) != 1:
        raise FrbdError(f"--background takes exactly one usable recording, got {len(recs)}")
    rec = recs[0]
    if not rec.source_file or not Path(rec.source_file).is_file():
        raise FrbdError(f"{rec.recording_id}: --background needs the recording's file")
    src = Path(rec.source_file).resolve()
    out = {
        "file": os.path.relpath(src, Path(fragment_path).resolve().parent),
        "channel": str(channel),
        "part": [float(v) for v in part],
        "sha256": _sha256(str(src)),
    }
    if dataset_of(src) == "generic":
        out.update(fs_hz=float(rec.extra.get("resampled_from_hz", rec.fs_hz)), unit=rec.unit)
    return out


def write_fragment(
    cal: Calibration, path, *, overwrite: bool = False, command: str | None = None, extra: dict | None = None
) -> Path:
    """Write the calibration as a YAML sweep-config fragment (refuses to replace a file); ``extra``:
    more top-level keys (``background``, see :func:`background_section`)."""
    from frbd_data.errors import check_output_path

    p = check_output_path(path, overwrite, "calibration fragment", (".yaml", ".yml"))
    head = [
        "# frbd calibration fragment: merge into a sweep config with",
        "#   frbd sweep CONFIG --calibration THIS.yaml --out DIR   (or `calibration: THIS.yaml` in CONFIG)",
    ]
    if command:
        head.append(f"# written by: {command}")
    text = (
        "\n".join(head)
        + "\n"
        + yaml.safe_dump({**cal.to_fragment(), **(extra or {})}, sort_keys=False, width=100)
    )
    p.write_text(text, encoding="utf-8")
    return p


def plot_calibration(cal: Calibration, recordings, path, *, overwrite: bool = False) -> Path:
    """PNG of the fit: the recordings' Welch PSD, the band background the noise follows and the
    calibrated transfer path (resonances marked)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from frbd_data.errors import check_output_path
    from frbd_data.physics.simulator import Sensor, _transfer_sos

    p = check_output_path(path, overwrite, "plot", (".png",))
    fig, ax = plt.subplots(figsize=(8, 4), dpi=100)
    for r in recordings:
        r = r.in_unit("m/s^2")
        r = r.resample(cal.fs_hz) if r.fs_hz != cal.fs_hz else r
        f, pxx = scipy.signal.welch(r.signal - np.mean(r.signal), fs=cal.fs_hz, nperseg=2048)
        ax.semilogy(f, pxx, lw=0.6, alpha=0.6, label=f"{r.recording_id or 'recording'} (Welch PSD)")
    shape = 10 ** (np.asarray(cal.noise_shape_db) / 10.0)
    ax.semilogy(
        cal.noise_shape_hz,
        shape * np.median(pxx) / np.median(shape),
        "k-",
        lw=1.5,
        label="background (band median)",
    )
    if cal.resonances_hz:
        s = Sensor(resonances_hz=cal.resonances_hz, damping_ratios=cal.damping_ratios, weights=cal.weights)
        fr = np.linspace(1.0, cal.fs_hz / 2, 2000)
        h = np.zeros_like(fr, dtype=complex)
        for b, a in _transfer_sos(s, cal.fs_hz):
            h += scipy.signal.freqz(b, a, worN=fr, fs=cal.fs_hz)[1]
        ax2 = ax.twinx()
        ax2.plot(fr, np.abs(h), "tab:red", lw=1.0, label="transfer path |H|")
        ax2.set_ylabel("transfer path gain")
        for f0 in cal.resonances_hz:
            ax.axvline(f0, color="tab:red", ls=":", lw=0.8)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("PSD ((m/s$^2$)$^2$/Hz)")
    ax.set_title(f"frbd calibrate: background {cal.background_rms_m_s2:.3g} m/s$^2$ RMS")
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(p)
    plt.close(fig)
    return p
