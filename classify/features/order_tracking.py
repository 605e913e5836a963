"""Computed order tracking: the shaft angle of every sample, and signals resampled to it.

Under a varying speed the fault frequencies move with the shaft, so the harmonics of BPFO, BPFI and
2xBSF smear over a band of the squared envelope spectrum (SES) and no comb stands above the floor.
They are fixed *orders* (cycles per shaft revolution): resampled to uniform shaft angle, they are
lines again. This module gives the shaft angle (:class:`ShaftAngle`) from

* a **tachometer** (:func:`angle_from_tachometer`): the rising edges of a once-per-revolution pulse
  train, each timed to a fraction of a sample by linear interpolation between the two samples
  around the mid level; the angle is a cubic spline of the revolution count against the edge time
  (the monotone PCHIP where the spline would overshoot);
* a **speed trace** (:func:`angle_from_speed_trace`): the cumulative trapezoidal integral of the
  speed;
* the **signal itself** (:func:`estimate_shaft_angle`, tacholess order tracking after Bonnardot
  et al. 2005): a ridge of the shaft-order line in a short-time spectrum around the nominal speed,
  refined by phase demodulation of that line; when the line does not stand out, the estimate is
  refused and the constant speed kept.

:func:`shaft_angle` picks the source of a :class:`~frbd_data.recordings.Recording` (tachometer, then
speed trace; the estimate only when asked). :func:`resample_to_angle` resamples a recording to a
constant angular rate at its mean speed (for the feature models, which expect a constant speed);
:func:`order_envelope_spectra` is the rules' path: the band is demodulated in the **time domain**
(the structural resonance does not move with speed), and the **squared envelope** is resampled to
uniform angle before its spectrum is taken, in orders expressed at the mean speed (Hz = order x
mean shaft frequency), so that the evidence code of :mod:`classify.features.envelope` applies
unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.fft as sfft

from frbd_data.errors import FrbdError, positive_number
from frbd_data.recordings.tachometer import rising_edges

__all__ = [
    "MODES",
    "ShaftAngle",
    "angle_from_speed_trace",
    "angle_from_tachometer",
    "estimate_shaft_angle",
    "order_envelope_spectra",
    "resample_to_angle",
    "rising_edges",
    "shaft_angle",
]

#: ``mode`` values of :func:`shaft_angle` (and of ``frbd diagnose --order-tracking``).
MODES: tuple[str, ...] = ("auto", "off", "tacho", "trace", "estimate")

#: Smallest ratio of consecutive tachometer intervals accepted (and its inverse the largest): a
#: shaft cannot halve or double its speed within one revolution on any machine a vibration
#: diagnosis is made on, so a jump of that size is a missing or extra pulse.
_MAX_INTERVAL_JUMP = 2.0

#: Oversampling of the low-passed squared envelope before the cubic interpolation to uniform angle:
#: 8 samples per period of the highest order kept; the cubic spline's error on a sinusoid at
#: 8 samples per period is below 0.1 % in amplitude (checked in tests/test_order_tracking.py).
_ENVELOPE_OVERSAMPLING = 4


@dataclass(frozen=True)
class ShaftAngle:
    """The shaft angle of every sample of a recording.

    Attributes
    ----------
    revolutions : ndarray of shape (n_samples,)
        Shaft angle in revolutions at each sample (0 at the first), strictly increasing.
    fs_hz : float
        Sampling rate in Hz.
    source : str
        'tachometer', 'speed_trace' or 'estimate'.
    """

    revolutions: np.ndarray
    fs_hz: float
    source: str

    @property
    def n_samples(self) -> int:
        return int(self.revolutions.size)

    @property
    def duration_s(self) -> float:
        return self.n_samples / self.fs_hz

    def end_revolutions(self) -> float:
        """Angle one sample after the last (the end of the recording), extrapolated linearly."""
        r = self.revolutions
        return float(r[-1] + (r[-1] - r[-2]))

    @property
    def mean_speed_rpm(self) -> float:
        """Revolutions over the recording's duration, in rpm."""
        return 60.0 * self.end_revolutions() / self.duration_s

    def speed_rpm(self) -> np.ndarray:
        """Instantaneous speed at each sample in rpm (the gradient of the angle)."""
        return np.gradient(self.revolutions) * self.fs_hz * 60.0

    def speed_range_rpm(self) -> tuple[float, float]:
        v = self.speed_rpm()
        return float(v.min()), float(v.max())

    def time_at(self, revolutions: np.ndarray) -> np.ndarray:
        """Time in s at which the shaft reaches each angle (inverse of the angle, linear between samples)."""
        r = np.append(self.revolutions, self.end_revolutions())
        t = np.arange(r.size) / self.fs_hz
        return np.interp(revolutions, r, t)

    def to_dict(self) -> dict:
        lo, hi = self.speed_range_rpm()
        return {
            "source": self.source,
            "order_tracked": True,
            "mean_speed_rpm": self.mean_speed_rpm,
            "min_speed_rpm": lo,
            "max_speed_rpm": hi,
        }


def _check_angle(rev: np.ndarray, fs_hz: float, source: str) -> ShaftAngle:
    d = np.diff(rev)
    if rev.size < 3 or not (d > 0).all():
        i = int(np.argmax(d <= 0)) if rev.size >= 3 else 0
        raise FrbdError(
            f"{source}: the shaft angle does not increase at sample {i}: order tracking needs a turning shaft"
        )
    rev = rev - rev[0]
    rev.flags.writeable = False
    return ShaftAngle(rev, float(fs_hz), source)


# ---- tachometer ---------------------------------------------------------------------------
def angle_from_tachometer(tachometer, fs_hz: float, *, pulses_per_revolution: int = 1) -> ShaftAngle:
    """The shaft angle from a tachometer pulse train sampled with the signal.

    Revolution ``k / pulses_per_revolution`` at the ``k``-th rising edge (:func:`rising_edges`), a
    cubic spline (not-a-knot: exact for the quadratic angle of a linear run-up), its end cubics
    continued over the part revolution before the first and after the last edge; if that spline's
    speed is not positive everywhere, the monotone PCHIP, continued linearly at the end speeds.

    Raises
    ------
    FrbdError
        Fewer than 4 rising edges, or an interval between edges less than half or more than twice
        the one before (a missing or extra pulse, :data:`_MAX_INTERVAL_JUMP`).
    """
    from scipy.interpolate import CubicSpline, PchipInterpolator

    fs = positive_number("fs_hz", fs_hz, "Hz")
    x = np.asarray(tachometer, dtype=np.float64).ravel()
    ppr = int(pulses_per_revolution)
    if ppr < 1:
        raise FrbdError(f"pulses_per_revolution must be >= 1, got {pulses_per_revolution}")
    edges = rising_edges(x, fs)
    if edges.size < 4:
        raise FrbdError(
            f"tachometer: {edges.size} rising edge(s) in {x.size / fs:.3g} s; order tracking needs at least "
            "4 pulses (one per revolution)"
        )
    dt = np.diff(edges)
    ratio = dt[1:] / dt[:-1]
    bad = (ratio > _MAX_INTERVAL_JUMP) | (ratio < 1.0 / _MAX_INTERVAL_JUMP)
    if bad.any():
        i = int(np.argmax(bad)) + 1
        raise FrbdError(
            f"tachometer: the pulse interval jumps from {dt[i - 1] * 1e3:.4g} ms to {dt[i] * 1e3:.4g} ms at "
            f"{edges[i]:.4g} s (a missing or extra pulse?)"
        )
    revs = np.arange(edges.size) / ppr
    t = np.arange(x.size) / fs
    p = CubicSpline(edges, revs)  # not-a-knot: exact for a linear run-up (a quadratic angle)
    rev = p(t)  # its end cubics extend it to the samples before the first and after the last edge
    if not (p(t, 1) > 0).all():  # an overshoot between uneven edges: monotone PCHIP, linear outside
        p = PchipInterpolator(edges, revs)
        rev = p(t)
        s0, s1 = p.derivative()(edges[[0, -1]])
        first, last = t < edges[0], t > edges[-1]
        rev[first] = revs[0] + s0 * (t[first] - edges[0])
        rev[last] = revs[-1] + s1 * (t[last] - edges[-1])
    return _check_angle(rev, fs, "tachometer")


# ---- speed trace ------------------------------------------------------------------------------
def angle_from_speed_trace(speed_trace_rpm, fs_hz: float) -> ShaftAngle:
    """The shaft angle as the cumulative trapezoidal integral of the speed (rpm / 60 per s).

    Raises
    ------
    FrbdError
        If the trace is not finite or not > 0 rpm at every sample.
    """
    fs = positive_number("fs_hz", fs_hz, "Hz")
    v = np.asarray(speed_trace_rpm, dtype=np.float64).ravel()
    if v.size < 3 or not np.isfinite(v).all():
        raise FrbdError("speed_trace_rpm: needs at least 3 finite samples")
    if (v <= 0).any():
        raise FrbdError(
            f"speed_trace_rpm: {int((v <= 0).sum())} samples at or below 0 rpm (first at sample "
            f"{int(np.argmax(v <= 0))}): order tracking needs a turning shaft"
        )
    f = v / 60.0
    rev = np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) / fs)])
    return _check_angle(rev, fs, "speed_trace")


# ---- estimate from the signal ------------------------------------------------------------------
#: Search range of the shaft-line ridge, as a factor of the nominal speed (0.4 to 2.5: a run-up of
#: 3:1 around its mean, the 600 -> 1800 rpm of the target, fits with room to spare).
_ESTIMATE_RANGE = (0.4, 2.5)
#: Largest speed change between frames of the ridge, relative (10 % per 0.25 s frame: 40 %/s,
#: twice the 20 %/s of a 600 -> 1800 rpm run-up in 10 s at its start).
_ESTIMATE_MAX_STEP = 0.10
#: The shaft line must stand this many dB above the median of the frame's spectrum over the search
#: range in at least 90 % of frames. For noise alone a bin over its median is exponential with
#: P(r > t) = 2^-t; 10 dB (t = 10) picked from ~100 candidate bins is exceeded by chance with
#: probability ~10 %, and requiring it in 90 % of frames makes a chance ridge impossible.
_ESTIMATE_MIN_DB = 10.0


def estimate_shaft_angle(
    signal, fs_hz: float, nominal_rpm: float, *, frame_s: float = 0.25
) -> ShaftAngle | None:
    """Tacholess order tracking: the shaft angle from the shaft-order line of the signal itself.

    1. **Ridge.** A short-time spectrum (Hann frames of ``4 frame_s``, hop ``frame_s``, zero-padded
       to 0.25 Hz bins) is searched between 0.4 and 2.5 times the nominal shaft frequency for the
       frequency path that maximises the summed log power of the 1st and 2nd shaft orders, with at
       most 10 % change between frames (dynamic programming).
    2. **Phase.** The signal is demodulated by the ridge's phase, low-passed to a tenth of the
       lowest shaft frequency (the ridge, refined by a parabola through the peak, is within a bin of
       0.25 Hz of the line) and the residual phase added: the angle is then as smooth and as
       exact as the shaft line's own phase (Bonnardot, Randall & Guillet 2005).
    3. **Reliability.** The line must stand 10 dB above its frame's median in 90 % of the frames;
       otherwise None (the caller keeps the constant speed).

    Returns
    -------
    ShaftAngle or None
    """
    import scipy.signal as ss

    fs = positive_number("fs_hz", fs_hz, "Hz")
    f_nom = positive_number("nominal_rpm", nominal_rpm, "rpm") / 60.0
    x = np.asarray(signal, dtype=np.float64).ravel()
    hop = int(round(frame_s * fs))
    nper = 4 * hop
    if x.size < 2 * nper:
        return None
    nfft = max(sfft.next_fast_len(int(math.ceil(4.0 * fs))), nper)  # 0.25 Hz bins
    f, t, Z = ss.stft(x - x.mean(), fs, window="hann", nperseg=nper, noverlap=nper - hop, nfft=nfft,
                      boundary=None, padded=False)  # fmt: skip
    P = np.abs(Z) ** 2  # (n_f, n_frames)
    lo, hi = _ESTIMATE_RANGE[0] * f_nom, _ESTIMATE_RANGE[1] * f_nom
    if 2 * hi >= fs / 2:
        return None
    df = f[1] - f[0]
    cand = np.arange(math.ceil(lo / df), math.floor(hi / df) + 1)
    # log power over the frame's median in the searched range; the 2nd order only as a bonus when it
    # stands out (a machine without a 2x line is not penalised by its noise)
    med = np.maximum(np.median(P[cand], axis=0), 1e-300)
    L1 = np.log10(np.maximum(P[cand], 1e-300) / med)
    L2 = np.log10(np.maximum(P[np.minimum(2 * cand, P.shape[0] - 1)], 1e-300) / med)
    score = L1 + np.maximum(L2, 0.0)  # (n_c, n_frames)
    n_c, n_fr = score.shape
    # dynamic programming: best path with |f_k - f_{k-1}| <= max_step * f_{k-1}
    acc = score[:, 0].copy()
    back = np.zeros((n_fr, n_c), dtype=np.int64)
    fc = cand * df
    for k in range(1, n_fr):
        best = np.empty(n_c)
        arg = np.empty(n_c, dtype=np.int64)
        for i in range(n_c):
            j0 = np.searchsorted(fc, fc[i] / (1 + _ESTIMATE_MAX_STEP))
            j1 = np.searchsorted(fc, fc[i] * (1 + _ESTIMATE_MAX_STEP), side="right")
            j = j0 + int(np.argmax(acc[j0:j1]))
            best[i], arg[i] = acc[j], j
        back[k] = arg
        acc = best + score[:, k]
    path = np.empty(n_fr, dtype=np.int64)
    path[-1] = int(np.argmax(acc))
    for k in range(n_fr - 1, 0, -1):
        path[k - 1] = back[k, path[k]]
    # reliability: the line over the median of the searched range, per frame
    db = 10.0 * L1[path, np.arange(n_fr)]
    if np.mean(db >= _ESTIMATE_MIN_DB) < 0.9:
        return None
    # the peak within +/-2 bins of the path, refined by a parabola through its log power
    frames = np.arange(n_fr)
    around = np.clip(cand[path][:, None] + np.arange(-2, 3)[None, :], 1, P.shape[0] - 2)
    kp = around[frames, np.argmax(P[around, frames[:, None]], axis=1)]
    la, lb, lc = (np.log(np.maximum(P[kp + d, frames], 1e-300)) for d in (-1, 0, 1))
    den = la - 2 * lb + lc
    shift = np.where(den < 0, 0.5 * (la - lc) / np.where(den < 0, den, -1.0), 0.0)
    ridge_hz = (kp + np.clip(shift, -0.5, 0.5)) * df
    # phase refinement
    ts = np.arange(x.size) / fs
    fr_s = np.interp(ts, t, ridge_hz)
    phase0 = np.concatenate([[0.0], np.cumsum(0.5 * (fr_s[1:] + fr_s[:-1]) / fs)])
    base = (x - x.mean()) * np.exp(-2j * np.pi * phase0)
    cutoff = 0.1 * float(ridge_hz.min())
    Zb = sfft.fft(base)
    fb = sfft.fftfreq(base.size, 1.0 / fs)
    Zb[np.abs(fb) > cutoff] = 0.0  # brick-wall low-pass (zero phase)
    z = sfft.ifft(Zb)
    resid = np.unwrap(np.angle(z)) / (2 * np.pi)
    rev = phase0 + resid
    try:
        return _check_angle(rev, fs, "estimate")
    except FrbdError:
        return None


# ---- choosing the source ------------------------------------------------------------------------
def shaft_angle(recording, mode: str = "auto") -> ShaftAngle | None:
    """The shaft angle of a recording, or None for a constant-speed analysis.

    Parameters
    ----------
    recording : Recording
    mode : str
        'auto': the tachometer when there is one, else the speed trace, else None (constant speed);
        'off': None; 'tacho' / 'trace': that channel (a FrbdError without it); 'estimate': the
        tachometer or trace when present, else :func:`estimate_shaft_angle` (None when it is not
        reliable).

    Raises
    ------
    FrbdError
        Unknown mode, a missing channel for 'tacho'/'trace', a bad tachometer or trace.
    """
    from frbd_data.errors import UnknownNameError

    m = str(mode).strip().lower()
    if m not in MODES:
        raise UnknownNameError("order-tracking mode", mode, list(MODES))
    what = recording.recording_id or recording.source_file or "recording"
    if m == "off":
        return None
    if m == "tacho" and recording.tachometer is None:
        raise FrbdError(f"{what}: order tracking 'tacho' asked for, but the recording has no tachometer")
    if m == "trace" and recording.speed_trace_rpm is None:
        raise FrbdError(f"{what}: order tracking 'trace' asked for, but the recording has no speed trace")
    try:
        if recording.tachometer is not None and m in ("auto", "tacho", "estimate"):
            return angle_from_tachometer(recording.tachometer, recording.fs_hz)
        if recording.speed_trace_rpm is not None and m in ("auto", "trace", "estimate"):
            return angle_from_speed_trace(recording.speed_trace_rpm, recording.fs_hz)
    except FrbdError as exc:
        raise FrbdError(f"{what}: {exc}") from None
    if m == "estimate":
        return estimate_shaft_angle(recording.signal, recording.fs_hz, recording.speed_rpm)
    return None


# ---- resampling ----------------------------------------------------------------------------------
def _lowpass_fft(x: np.ndarray, keep_bins: int, n_out: int) -> np.ndarray:
    """``x`` low-passed to its first ``keep_bins`` rfft bins and resampled (periodically) to ``n_out``."""
    X = sfft.rfft(x)
    Y = np.zeros(n_out // 2 + 1, dtype=np.complex128)
    k = min(keep_bins, X.size, Y.size)
    Y[:k] = X[:k]
    return sfft.irfft(Y, n_out) * (n_out / x.size)


def resample_to_angle(recording, angle: ShaftAngle | None = None, *, mode: str = "auto"):
    """The recording resampled to a constant angular rate at its mean speed.

    Sample ``j`` of the result is the signal at the time the shaft reaches ``j f_mean / fs``
    revolutions (``f_mean`` the mean shaft frequency), so the result looks like a recording at the
    constant speed ``mean_speed_rpm`` with the same rate and length; what the feature models need.
    The signal is first low-passed to ``fs / 2 * f_min / f_mean`` (anti-aliasing: the slowest part
    is stretched most) and interpolated with a cubic spline. A structural resonance moves with the
    resampling (it is fixed in Hz, not in orders): the rules use :func:`order_envelope_spectra`
    instead.

    Returns
    -------
    Recording
        ``speed_rpm`` the mean speed, no tachometer or speed trace,
        ``extra['order_tracking']`` = :meth:`ShaftAngle.to_dict`. A recording without speed
        information (``angle`` None and none found) is returned unchanged.
    """
    from dataclasses import replace

    from scipy.interpolate import CubicSpline

    if angle is None:
        angle = shaft_angle(recording, mode)
        if angle is None:
            return recording
    if angle.n_samples != recording.n_samples:
        raise FrbdError(f"the shaft angle has {angle.n_samples} samples, the signal {recording.n_samples}")
    n, fs = recording.n_samples, recording.fs_hz
    f_mean = angle.mean_speed_rpm / 60.0
    f_min = angle.speed_range_rpm()[0] / 60.0
    x = np.asarray(recording.signal, dtype=np.float64)
    frac = min(1.0, f_min / f_mean)
    if frac < 1.0:
        x = _lowpass_fft(x, int(math.floor(frac * (n // 2))) + 1, n)
    t_src = np.arange(n) / fs
    t_new = angle.time_at(np.arange(n) * f_mean / fs)
    y = CubicSpline(t_src, x)(np.clip(t_new, 0.0, t_src[-1]))
    extra = dict(recording.extra)
    extra["order_tracking"] = angle.to_dict()
    return replace(
        recording,
        signal=y,
        speed_rpm=angle.mean_speed_rpm,
        tachometer=None,
        speed_trace_rpm=None,
        extra=extra,
    )


def order_envelope_spectra(
    Xf_full: np.ndarray,
    n_full: int,
    fs_hz: float,
    angle: ShaftAngle,
    band_hz: tuple[float, float],
    n_window: int,
    n_lags: int,
    max_order: float,
) -> np.ndarray:
    """Squared envelope spectra in orders of one band, for windows of equal shaft angle.

    The band ``[f_lo, f_hi)`` of the whole-recording spectrum ``Xf_full`` (possibly pre-whitened)
    is moved to baseband and inverse-transformed: the complex envelope ``c(t)`` in the time
    domain, at a rate without aliasing of ``|c|^2``. The squared envelope is low-passed to the
    highest frequency any order up to ``max_order`` reaches at the fastest speed, oversampled
    (:data:`_ENVELOPE_OVERSAMPLING`) and evaluated by a cubic spline at the times of uniform shaft
    angle. The angle-domain signal is cut into windows of ``n_window / fs`` s *at the mean speed*
    (the same number of revolutions each) and transformed: bin ``l`` is order ``l / revolutions per
    window``, i.e. ``l fs / n_window`` Hz at the mean speed, the bins of a constant-speed SES of the
    same window.

    Parameters
    ----------
    Xf_full : ndarray of complex, shape (n_full // 2 + 1,)
        rfft of the whole recording.
    n_full : int
        Samples of the recording.
    angle : ShaftAngle
    band_hz : (f_lo, f_hi)
    n_window : int
        Window length in samples at the mean speed.
    n_lags : int
        SES bins returned.
    max_order : float
        Highest order the evidence looks at (sets the low-pass).

    Returns
    -------
    ndarray of complex128, shape (n_full // n_window, n_lags)
        SES coefficients normalised as :func:`classify.features.envelope.band_ses` (``abs()`` in
        signal unit^2).
    """
    from scipy.interpolate import CubicSpline

    fs = float(fs_hz)
    dF = fs / n_full
    k_lo = max(1, int(round(band_hz[0] / dF)))
    k_hi = min(Xf_full.size, int(round(band_hz[1] / dF)))
    b = k_hi - k_lo
    m1 = sfft.next_fast_len(2 * b + 2)
    z = np.zeros(m1, dtype=np.complex128)
    z[:b] = Xf_full[k_lo:k_hi]
    c = sfft.ifft(z)
    e = (c.real * c.real + c.imag * c.imag) * (2.0 * m1 / n_full) ** 2  # |analytic band signal|^2
    v_max = angle.speed_range_rpm()[1] / 60.0
    f_lp = max_order * v_max * 1.05  # 5 % margin over the fastest order's frequency
    keep = int(math.ceil(f_lp / dF)) + 1
    m2 = sfft.next_fast_len(max(2 * _ENVELOPE_OVERSAMPLING * keep, 64))
    e_lp = _lowpass_fft(e, keep, m2)
    t2 = np.arange(m2) * (n_full / fs) / m2
    spline = CubicSpline(np.append(t2, n_full / fs), np.append(e_lp, e_lp[0]), bc_type="periodic")
    # samples per window in the angle domain: the content reaches max_order * f_mean * (v_max / v_min)
    # in the mean-speed time scale; twice that (Nyquist), with margin
    v_min = angle.speed_range_rpm()[0] / 60.0
    f_mean = angle.mean_speed_rpm / 60.0
    w = n_full // n_window
    win_s = n_window / fs
    top_hz = f_lp * f_mean / v_min
    m_tau = sfft.next_fast_len(max(int(math.ceil(2.2 * top_hz * win_s)), 2 * n_lags + 2))
    tau = np.arange(w * m_tau) * (win_s / m_tau)
    t_of_tau = angle.time_at(tau * f_mean)
    e_tau = spline(np.clip(t_of_tau, 0.0, n_full / fs)).reshape(w, m_tau)
    return sfft.rfft(e_tau, axis=-1)[:, :n_lags] / m_tau
