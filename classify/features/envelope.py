"""Envelope analysis batched over windows: pre-whitening, fast kurtogram, squared envelope spectrum
and fault-family evidence.

Every function takes a batch ``X`` of shape ``(n_windows, n_samples)`` (one window per row, the
same sampling rate ``fs_hz`` for all) and works on the one-sided spectrum of the batch,
computed once with a batched real FFT (:func:`window_spectra`). Frequencies are in Hz, the
squared envelope in the signal's unit squared (g^2 for CWRU), the evidence in dB.

Method
------
Band selection, envelope and spectrum all happen in the frequency domain:

* **Pre-whitening** (cepstrum pre-whitening, Sawalhi & Randall; Smith & Randall 2015): the
  spectrum is divided by its own magnitude, ``X / |X|``. This is the same as setting the real
  cepstrum to zero; it removes the discrete (shaft, electrical) components and equalises the
  structural resonances so that impulsive content dominates.
* **Bands** follow the 1/3-binary tree of Antoni's fast kurtogram (Antoni 2007, MSSP 21:108):
  levels 0, 1, 1.6, 2, 2.6, ... with 1, 2, 3, 4, 6, 8, ... bands of equal width over
  ``[0, f_max_hz]``. The filters are ideal (brick-wall) bins of the window spectrum rather than
  Antoni's quasi-analytic FIR filterbank, which gives the same band tree with exact band edges.
* The **complex envelope** of a band is the inverse FFT of its bins shifted to baseband, at a
  decimated length ``M`` (:func:`band_ses`): ``|c|^2`` at ``M`` points equals the squared
  magnitude of ``scipy.signal.hilbert`` of the band-passed window sampled every ``n/M`` samples,
  and its DFT equals the full-length squared envelope spectrum for all lags below ``M - B``
  (``B`` = bins in the band), so nothing is lost up to ``f_max``; see
  :func:`reference_squared_envelope_spectrum` for the slow per-window twin the tests compare with.
* **Spectral kurtosis** of a band is ``<|c|^4> / <|c|^2>^2 - 2`` of its complex envelope (0 for
  stationary Gaussian noise, -1 for a pure tone, large for repetitive transients). The first
  and last :data:`SK_EDGE_FRACTION` of envelope samples are left out: a window that does not
  wrap smoothly makes a transient at its ends through the circular (FFT) filtering, which
  pre-whitening turns into an impulse and would be mistaken for impulsiveness.
* **Fault-family evidence** (:func:`family_evidence`): for each family (BPFO; BPFI with +/-fr
  sidebands; 2xBSF and BSF with +/-FTF sidebands; FTF) the fundamental is searched within
  ``+/- slip`` of its kinematic value, jointly for harmonics 1..k (one slip for all harmonics of
  a window: the harmonic count must be consistent). Each harmonic's peak (the largest bin within
  +/-1 bin of ``h f``) is compared with a robust local floor, the median of the SES power over
  +/- one shaft order around it, and reported in dB above that floor. Harmonics that coincide with
  a shaft harmonic ``n fr`` within two frequency bins cannot be told from it and are masked.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
import scipy.fft as sfft

from frbd_data.bearings import FaultFrequencies
from frbd_data.errors import FrbdError, positive_number

__all__ = [
    "Band",
    "FAMILIES",
    "FamilyEvidence",
    "Kurtogram",
    "SES",
    "SK_EDGE_FRACTION",
    "USABLE_BANDWIDTH_FRACTION",
    "band_ses",
    "band_tree",
    "check_batch",
    "default_max_lag_hz",
    "family_evidence",
    "family_evidence_groups",
    "drs_gain",
    "drs_random_spectra",
    "fast_kurtogram",
    "improved_envelope_spectrum",
    "local_floor",
    "prewhiten_spectra",
    "reference_squared_envelope_spectrum",
    "spectral_kurtosis",
    "squared_envelope_spectrum",
    "window_spectra",
]

#: Fraction of the sampling rate that is trustworthy: the usual "fs = 2.56 f_max" rule of
#: vibration analysers, which keeps the analysis below the anti-aliasing filter's roll-off.
USABLE_BANDWIDTH_FRACTION = 1.0 / 2.56

#: Fraction of the complex-envelope samples left out at each end of a window by the spectral
#: kurtosis (wrap-around transients of the circular band-pass filtering).
SK_EDGE_FRACTION = 0.05

#: Fault families: (fundamental attribute of FaultFrequencies, sideband spacing attribute or None,
#: fault_type the family points to).
FAMILIES: dict[str, tuple[str, str | None, str]] = {
    "bpfo": ("bpfo_hz", None, "outer"),
    "bpfi": ("bpfi_hz", "fr_hz", "inner"),
    "two_bsf": ("two_bsf_hz", "ftf_hz", "rolling_element"),
    "bsf": ("bsf_hz", "ftf_hz", "rolling_element"),
    "ftf": ("ftf_hz", None, "cage"),
}


# ---- input checks ------------------------------------------------------------------------
def check_batch(X, what: str = "X", *, min_samples: int = 16) -> np.ndarray:
    """``X`` as a C-contiguous float64 array of shape (n_windows, n_samples), or a FrbdError.

    A 1-D array is one window. Rejects empty, NaN/inf and non-numeric input.
    """
    if isinstance(X, (str, bytes)):
        raise FrbdError(f"{what} must be an array of samples, got a string")
    if np.iscomplexobj(X):
        raise FrbdError(f"{what} must be real samples, got complex values")
    try:
        a = np.asarray(X, dtype=np.float64)
    except (TypeError, ValueError):
        raise FrbdError(f"{what} must be an array of numbers, got {type(X).__name__}") from None
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2:
        raise FrbdError(f"{what} must have shape (n_windows, n_samples), got shape {a.shape}")
    if a.shape[0] == 0 or a.shape[1] == 0:
        raise FrbdError(f"{what} is empty (shape {a.shape})")
    if a.shape[1] < min_samples:
        raise FrbdError(f"{what}: windows of {a.shape[1]} samples are too short (at least {min_samples})")
    if not np.isfinite(a).all():
        bad = int((~np.isfinite(a)).sum())
        raise FrbdError(f"{what}: {bad} samples are NaN or infinite")
    return np.ascontiguousarray(a)


# ---- spectra -----------------------------------------------------------------------------
def window_spectra(X, *, workers: int = 1) -> np.ndarray:
    """One-sided spectra of a batch of windows, mean removed.

    Parameters
    ----------
    X : array-like of shape (n_windows, n_samples)
    workers : int
        Threads for scipy.fft (1: one core).

    Returns
    -------
    ndarray of complex128, shape (n_windows, n_samples // 2 + 1)
        ``rfft`` of each window; the DC bin is set to 0.
    """
    a = check_batch(X)
    Xf = sfft.rfft(a, axis=-1, workers=workers)
    Xf[:, 0] = 0.0
    return Xf


def prewhiten_spectra(Xf: np.ndarray) -> np.ndarray:
    """Cepstrum pre-whitening in the frequency domain: ``X / |X|`` (unit magnitude, same phase).

    Bins of zero magnitude stay zero.

    Parameters
    ----------
    Xf : ndarray of complex, shape (n_windows, n_bins)

    Returns
    -------
    ndarray of complex128, same shape
    """
    mag = np.abs(Xf)
    out = np.zeros_like(Xf)
    np.divide(Xf, mag, out=out, where=mag > 0)
    return out


# ---- band tree ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Band:
    """One band of the 1/3-binary tree: bins ``[k_lo, k_hi)`` of an ``n_samples`` window."""

    level: float
    index: int
    k_lo: int
    k_hi: int
    df_hz: float

    @property
    def f_lo_hz(self) -> float:
        return self.k_lo * self.df_hz

    @property
    def f_hi_hz(self) -> float:
        return self.k_hi * self.df_hz

    @property
    def bandwidth_hz(self) -> float:
        return (self.k_hi - self.k_lo) * self.df_hz

    @property
    def centre_hz(self) -> float:
        return 0.5 * (self.f_lo_hz + self.f_hi_hz)

    def label(self) -> str:
        return f"{self.f_lo_hz:.0f}-{self.f_hi_hz:.0f} Hz (level {self.level:g})"

    def to_dict(self) -> dict:
        return {
            "level": self.level,
            "f_lo_hz": self.f_lo_hz,
            "f_hi_hz": self.f_hi_hz,
            "bandwidth_hz": self.bandwidth_hz,
        }


def band_tree(
    n_samples: int,
    fs_hz: float,
    *,
    f_max_hz: float | None = None,
    min_bandwidth_hz: float = 0.0,
    max_level: float | None = None,
) -> tuple[Band, ...]:
    """Bands of the fast kurtogram's 1/3-binary tree over ``[0, f_max_hz]``.

    Levels 0, 1, 1.6, 2, 2.6, 3, ... hold 1, 2, 3, 4, 6, 8, ... bands of equal width (level
    ``k + 0.6`` is Antoni's ``k + log2(3) - 1``). The tree stops before the first level whose bands
    would be narrower than ``min_bandwidth_hz`` or that exceeds ``max_level``.

    Parameters
    ----------
    n_samples : int
        Window length (samples).
    fs_hz : float
        Sampling rate in Hz.
    f_max_hz : float, optional
        Top of the analysed range; default ``fs_hz / 2.56`` (:data:`USABLE_BANDWIDTH_FRACTION`).
    min_bandwidth_hz : float
        Narrowest band allowed (Hz).
    max_level : float, optional
        Deepest level allowed.

    Returns
    -------
    tuple of Band
        Level 0 first; bands of a level from low to high frequency. The DC bin is never included.
    """
    n = int(n_samples)
    fs = positive_number("fs_hz", fs_hz, "Hz")
    df = fs / n
    f_max = fs * USABLE_BANDWIDTH_FRACTION if f_max_hz is None else float(f_max_hz)
    if not (0 < f_max <= fs / 2):
        raise FrbdError(f"f_max_hz must be in (0, {fs / 2:g}] Hz (the Nyquist frequency), got {f_max_hz}")
    k_max = int(math.floor(f_max / df))
    levels: list[tuple[float, int]] = [(0.0, 1)]
    k = 1
    while True:
        levels.append((float(k), 2**k))
        levels.append((round(k + math.log2(3) - 1, 1), 3 * 2 ** (k - 1)))
        if 2**k > k_max:
            break
        k += 1
    bands: list[Band] = []
    for level, nb in levels:
        if max_level is not None and level > max_level + 1e-9:
            break
        if k_max / nb < max(2.0, min_bandwidth_hz / df):
            break
        edges = np.round(np.linspace(0, k_max, nb + 1)).astype(int)
        edges[0] = 1
        for j in range(nb):
            bands.append(Band(level, j, int(edges[j]), int(edges[j + 1]), df))
    return tuple(bands)


# ---- complex envelope, SES, SK ----------------------------------------------------------
def band_ses(
    Xf: np.ndarray, n_samples: int, k_lo: int, k_hi: int, n_lags: int, *, workers: int = 1
) -> np.ndarray:
    """Squared envelope spectrum of one band, from the window spectra, at lags ``0 .. n_lags-1``.

    The band's bins are moved to baseband and inverse-transformed at a decimated length
    ``M = next_fast_len(max(B + n_lags, 2 n_lags))`` (``B = k_hi - k_lo``); the squared magnitude
    ``|c|^2`` of that complex envelope is transformed back. With ``M >= B + n_lags`` there is no
    aliasing, and the result equals the DFT of ``|hilbert(x_band)|^2`` (full length ``n``)
    divided by ``n``, for every lag below ``n_lags``.

    Parameters
    ----------
    Xf : ndarray of complex, shape (n_windows, n_samples // 2 + 1)
        Window spectra (:func:`window_spectra`, possibly pre-whitened).
    n_samples : int
        Window length of the spectra.
    k_lo, k_hi : int
        Band bins ``[k_lo, k_hi)``, ``1 <= k_lo < k_hi <= n_samples // 2``.
    n_lags : int
        Number of SES bins to return (resolution ``fs / n_samples``).

    Returns
    -------
    ndarray of complex128, shape (n_windows, n_lags)
        SES coefficients; ``abs()`` is the SES amplitude in signal-unit^2, bin 0 the mean squared
        envelope.
    """
    b = k_hi - k_lo
    m = sfft.next_fast_len(max(b + n_lags, 2 * n_lags))
    z = np.zeros((Xf.shape[0], m), dtype=np.complex128)
    z[:, :b] = Xf[:, k_lo:k_hi]
    c = sfft.ifft(z, axis=-1, workers=workers)
    e = c.real * c.real + c.imag * c.imag
    e *= (2.0 * m / n_samples) ** 2
    return sfft.rfft(e, axis=-1, workers=workers)[:, :n_lags] / m


def _band_sk(Xf: np.ndarray, band: Band, edge_fraction: float, workers: int) -> np.ndarray:
    c = sfft.ifft(Xf[:, band.k_lo : band.k_hi], axis=-1, workers=workers)
    p = c.real * c.real + c.imag * c.imag
    g = int(math.ceil(edge_fraction * p.shape[1]))
    if 2 * g < p.shape[1] - 4:
        p = p[:, g : p.shape[1] - g]
    m2 = p.mean(axis=1)
    m4 = (p * p).mean(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        sk = m4 / (m2 * m2) - 2.0
    return np.where(m2 > 0, sk, 0.0)


def spectral_kurtosis(
    Xf: np.ndarray, bands: tuple[Band, ...], *, edge_fraction: float = SK_EDGE_FRACTION, workers: int = 1
) -> np.ndarray:
    """Spectral kurtosis of every band of a tree, for every window.

    Parameters
    ----------
    Xf : ndarray of complex, shape (n_windows, n_bins)
        Window spectra.
    bands : tuple of Band
    edge_fraction : float
        Fraction of the envelope samples left out at each end.

    Returns
    -------
    ndarray of float64, shape (n_windows, n_bands)
        ``<|c|^4> / <|c|^2>^2 - 2`` of each band's complex envelope (0 for Gaussian noise).
    """
    out = np.empty((Xf.shape[0], len(bands)))
    for j, band in enumerate(bands):
        out[:, j] = _band_sk(Xf, band, edge_fraction, workers)
    return out


@dataclass(frozen=True)
class Kurtogram:
    """Spectral kurtosis over the band tree, per window."""

    bands: tuple[Band, ...]
    sk: np.ndarray  # (n_windows, n_bands)

    def best(self) -> list[Band]:
        """The band of largest spectral kurtosis of each window."""
        return [self.bands[j] for j in np.argmax(self.sk, axis=1)]

    def levels(self) -> np.ndarray:
        return np.array(sorted({b.level for b in self.bands}))

    def as_grid(self, window: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """(levels, grid) with ``grid[i, :]`` the SK of level ``i`` resampled to the finest level."""
        levels = self.levels()
        finest = max(sum(1 for b in self.bands if b.level == lv) for lv in levels)
        grid = np.zeros((len(levels), finest))
        for j, b in enumerate(self.bands):
            i = int(np.searchsorted(levels, b.level))
            nb = sum(1 for q in self.bands if q.level == b.level)
            lo, hi = b.index * finest // nb, (b.index + 1) * finest // nb
            grid[i, lo:hi] = self.sk[window, j]
        return levels, grid


def fast_kurtogram(
    X,
    fs_hz: float,
    *,
    prewhiten: bool = True,
    f_max_hz: float | None = None,
    min_bandwidth_hz: float = 0.0,
    max_level: float | None = 4.0,
    workers: int = 1,
) -> Kurtogram:
    """Fast kurtogram (Antoni 2007) of every window, with ideal filters.

    Parameters
    ----------
    X : array-like of shape (n_windows, n_samples)
        Windows in any unit.
    fs_hz : float
        Sampling rate in Hz.
    prewhiten : bool
        Cepstrum pre-whitening first (default True).
    f_max_hz, min_bandwidth_hz, max_level
        The band tree, see :func:`band_tree`.

    Returns
    -------
    Kurtogram
    """
    a = check_batch(X)
    Xf = window_spectra(a, workers=workers)
    if prewhiten:
        Xf = prewhiten_spectra(Xf)
    bands = band_tree(
        a.shape[1], fs_hz, f_max_hz=f_max_hz, min_bandwidth_hz=min_bandwidth_hz, max_level=max_level
    )
    return Kurtogram(bands, spectral_kurtosis(Xf, bands, workers=workers))


@dataclass(frozen=True)
class SES:
    """Squared envelope spectra of a batch of windows in one band."""

    freqs_hz: np.ndarray  # (n_lags,)
    amplitude: np.ndarray  # (n_windows, n_lags), signal unit^2 (pre-whitened: unit-less)
    band: Band

    @property
    def power(self) -> np.ndarray:
        return self.amplitude**2


def default_max_lag_hz(freqs: FaultFrequencies, n_harmonics: int = 5, slip: float = 0.02) -> float:
    """Highest SES frequency the family evidence needs: ``k`` BPFI (with slip) + two shaft orders."""
    top = max(freqs.bpfi_hz, freqs.bpfo_hz, freqs.two_bsf_hz)
    return n_harmonics * top * (1 + slip) + 3 * freqs.fr_hz


def squared_envelope_spectrum(
    X,
    fs_hz: float,
    band: tuple[float, float] | None = None,
    *,
    prewhiten: bool = False,
    f_max_hz: float | None = None,
    workers: int = 1,
) -> SES:
    """Squared envelope spectrum of each window in one band (batched).

    Parameters
    ----------
    X : array-like of shape (n_windows, n_samples)
    fs_hz : float
        Sampling rate in Hz.
    band : (f_lo_hz, f_hi_hz), optional
        Band to demodulate; default the whole spectrum (1 bin to Nyquist).
    prewhiten : bool
        Cepstrum pre-whitening before the envelope.
    f_max_hz : float, optional
        Highest SES frequency returned; default the band width (all lags with content).

    Returns
    -------
    SES
        ``freqs_hz`` of shape (n_lags,) with spacing ``fs / n_samples``; ``amplitude`` of shape
        (n_windows, n_lags).
    """
    a = check_batch(X)
    fs = positive_number("fs_hz", fs_hz, "Hz")
    n = a.shape[1]
    df = fs / n
    nyq = n // 2
    if band is None:
        k_lo, k_hi = 1, nyq
    else:
        lo, hi = float(band[0]), float(band[1])
        if not (0 <= lo < hi <= fs / 2):
            raise FrbdError(f"band must satisfy 0 <= f_lo < f_hi <= {fs / 2:g} Hz, got ({lo:g}, {hi:g}) Hz")
        k_lo, k_hi = max(1, int(round(lo / df))), min(nyq, int(round(hi / df)))
        if k_hi - k_lo < 2:
            raise FrbdError(f"band ({lo:g}, {hi:g}) Hz holds fewer than 2 frequency bins of {df:g} Hz")
    if f_max_hz is None:
        n_lags = k_hi - k_lo
    else:
        n_lags = int(math.floor(positive_number("f_max_hz", f_max_hz, "Hz") / df)) + 1
    Xf = window_spectra(a, workers=workers)
    if prewhiten:
        Xf = prewhiten_spectra(Xf)
    E = band_ses(Xf, n, k_lo, k_hi, n_lags, workers=workers)
    return SES(np.arange(n_lags) * df, np.abs(E), Band(-1.0, 0, k_lo, k_hi, df))


def reference_squared_envelope_spectrum(
    x, fs_hz: float, band: tuple[float, float], n_lags: int, *, prewhiten: bool = False
) -> np.ndarray:
    """Slow, obviously correct twin of :func:`band_ses` for ONE window (tests and benchmark).

    Brick-wall band-pass with numpy's FFT, ``scipy.signal.hilbert``, squared magnitude, numpy FFT.

    Returns
    -------
    ndarray of float64, shape (n_lags,)
        SES amplitude (same normalisation as :func:`band_ses`).
    """
    from scipy.signal import hilbert

    x = np.asarray(x, dtype=np.float64)
    n = x.size
    df = fs_hz / n
    X = np.fft.rfft(x - x.mean())
    if prewhiten:
        mag = np.abs(X)
        X = np.where(mag > 0, X / np.where(mag > 0, mag, 1.0), 0.0)
    k_lo, k_hi = int(round(band[0] / df)), int(round(band[1] / df))
    k_lo = max(k_lo, 1)
    Y = np.zeros_like(X)
    Y[k_lo:k_hi] = X[k_lo:k_hi]
    xb = np.fft.irfft(Y, n)
    env2 = np.abs(hilbert(xb)) ** 2
    return np.abs(np.fft.fft(env2)[:n_lags]) / n


# ---- family evidence ---------------------------------------------------------------------
def local_floor(power: np.ndarray, centre_bins: np.ndarray, half_width_bins: int) -> np.ndarray:
    """Robust noise floor: median of ``power`` over ``[c - w, c + w]`` around each centre bin.

    Bin 0 (the mean of the squared envelope) is never used; windows are clipped at the edges.

    Parameters
    ----------
    power : ndarray of shape (n_windows, n_lags)
    centre_bins : ndarray of int, shape (n_points,)
    half_width_bins : int

    Returns
    -------
    ndarray of shape (n_windows, n_points)
    """
    n_lags = power.shape[1]
    w = int(max(half_width_bins, 2))
    width = 2 * w + 1
    if n_lags - 1 < width:
        raise FrbdError(f"the envelope spectrum holds {n_lags} bins, fewer than the {width}-bin floor window")
    starts = np.clip(np.asarray(centre_bins) - w, 1, n_lags - width)
    idx = starts[:, None] + np.arange(width)[None, :]
    return np.median(power[:, idx], axis=2)


@dataclass(frozen=True)
class FamilyEvidence:
    """Evidence of one fault family in the SES of each window (shapes use n = n_windows, k = harmonics)."""

    family: str
    fault_type: str
    nominal_hz: float
    fundamental_hz: np.ndarray  # (n,) fundamental found within the slip range
    harmonic_hz: np.ndarray  # (n, k) frequency of each harmonic's peak
    amplitude: np.ndarray  # (n, k) SES amplitude at the peak
    floor: np.ndarray  # (n, k) SES amplitude of the local floor
    db: np.ndarray  # (n, k) peak power above the floor, dB
    masked: np.ndarray  # (k,) True where the harmonic coincides with a shaft harmonic
    sideband_hz: float | None = None
    sideband_db: np.ndarray | None = None  # (n, k, 2): lower, upper sideband dB above the floor
    threshold_db: float = 12.0
    significant: np.ndarray = field(default=None)  # (n, k) bool

    @property
    def n_significant(self) -> np.ndarray:
        """(n,) number of unmasked harmonics above the threshold."""
        return self.significant.sum(axis=1)

    @property
    def n_sidebands(self) -> np.ndarray:
        """(n,) number of significant sidebands around significant harmonics."""
        if self.sideband_db is None:
            return np.zeros(self.db.shape[0], dtype=int)
        ok = (self.sideband_db >= self.threshold_db) & self.significant[:, :, None]
        return ok.sum(axis=(1, 2))

    @property
    def score(self) -> np.ndarray:
        """(n,) sum of the dB of significant harmonics and their significant sidebands."""
        s = np.where(self.significant, self.db, 0.0).sum(axis=1)
        if self.sideband_db is not None:
            ok = (self.sideband_db >= self.threshold_db) & self.significant[:, :, None]
            s = s + np.where(ok, self.sideband_db, 0.0).sum(axis=(1, 2))
        return s

    @property
    def n_observable(self) -> int:
        return int((~self.masked).sum())


@functools.lru_cache(maxsize=256)
def _fundamental_grid(f0: float, df_hz: float, k: int, slip: float) -> tuple[np.ndarray, np.ndarray]:
    """The candidate fundamentals of a family search and the SES bins of their ``k`` harmonics.

    Fundamentals every ``df/k`` over ``f0 (1 +/- slip)``: harmonic k moves by one bin per step, and
    every peak is searched over +/-1 bin, so no fundamental in the slip range is missed; grid
    points that give the same bins for all harmonics are one candidate (their mean fundamental is
    reported). The same for every band and window of an analysis, so computed once (read-only).
    """
    hs = np.arange(1, k + 1, dtype=np.float64)
    step = df_hz / k
    grid_all = np.arange(f0 * (1 - slip), f0 * (1 + slip) + 0.5 * step, step)
    kk_all = np.rint(np.outer(grid_all, hs) / df_hz).astype(np.int64)
    kk, inverse = np.unique(kk_all, axis=0, return_inverse=True)  # (g, k)
    inverse = inverse.ravel()
    grid = np.bincount(inverse, weights=grid_all) / np.bincount(inverse)
    kk.flags.writeable = False
    grid.flags.writeable = False
    return kk, grid


def _shaft_mask(nominal_hz: float, fr_hz: float, harmonics: np.ndarray, df_hz: float) -> np.ndarray:
    f = harmonics * nominal_hz
    n = np.rint(f / fr_hz)
    return (n >= 1) & (np.abs(f - n * fr_hz) < 2.0 * df_hz)


def family_evidence(
    power: np.ndarray,
    df_hz: float,
    freqs: FaultFrequencies,
    *,
    families: tuple[str, ...] = ("bpfo", "bpfi", "two_bsf", "bsf", "ftf"),
    n_harmonics: int = 5,
    slip: float = 0.02,
    threshold_db: float = 12.0,
    floor_half_width_hz: float | None = None,
) -> dict[str, FamilyEvidence]:
    """Harmonic evidence of each fault family in a batch of squared envelope spectra.

    Parameters
    ----------
    power : ndarray of shape (n_windows, n_lags)
        SES power (amplitude squared), bin spacing ``df_hz``, bin 0 at 0 Hz.
    df_hz : float
        SES bin spacing in Hz.
    freqs : FaultFrequencies
        Kinematic frequencies of the bearing at the window's speed.
    families : tuple of str
        Keys of :data:`FAMILIES`.
    n_harmonics : int
        Harmonics 1..k searched.
    slip : float
        Relative search range of the fundamental (0.02 = +/-2 %), the same for all its harmonics.
    threshold_db : float
        A harmonic (or sideband) is significant at or above this many dB over the floor.
    floor_half_width_hz : float, optional
        Half width of the median floor; default one shaft order ``fr``.

    Returns
    -------
    dict of str to FamilyEvidence
    """
    return family_evidence_groups(
        power,
        df_hz,
        freqs,
        groups=((slice(None), threshold_db),),
        families=families,
        n_harmonics=n_harmonics,
        slip=slip,
        floor_half_width_hz=floor_half_width_hz,
    )[0]


def family_evidence_groups(
    power: np.ndarray,
    df_hz: float,
    freqs: FaultFrequencies,
    *,
    groups: tuple[tuple[slice, float], ...],
    families: tuple[str, ...] = ("bpfo", "bpfi", "two_bsf", "bsf", "ftf"),
    n_harmonics: int = 5,
    slip: float = 0.02,
    floor_half_width_hz: float | None = None,
) -> list[dict[str, FamilyEvidence]]:
    """:func:`family_evidence` of several groups of rows of one power array at once, each group with
    its own threshold (e.g. the windows at 12 dB and their average at the averaged-spectrum
    threshold): the same numbers as one call per group, in one pass.

    Parameters
    ----------
    groups : tuple of (slice, threshold_db)
        Rows of ``power`` and the threshold they are judged with.

    Returns
    -------
    list of dict of str to FamilyEvidence
        One dict per group, in order.
    """
    P_all = np.asarray(power, dtype=np.float64)
    idx = [np.arange(P_all.shape[0])[sl] for sl, _ in groups]
    P = P_all[np.concatenate(idx)] if len(idx) > 1 else P_all[idx[0]]
    thr = np.concatenate([np.full(len(r), float(t)) for r, (_, t) in zip(idx, groups, strict=True)])
    bounds = np.cumsum([0, *(len(r) for r in idx)])
    nw, n_lags = P.shape
    k = int(n_harmonics)
    hs = np.arange(1, k + 1, dtype=np.float64)
    fr = freqs.fr_hz
    half = int(round((fr if floor_half_width_hz is None else floor_half_width_hz) / df_hz))
    # max over +/-1 bin, computed once
    P3 = P.copy()
    P3[:, 1:] = np.maximum(P3[:, 1:], P[:, :-1])
    P3[:, :-1] = np.maximum(P3[:, :-1], P[:, 1:])
    P3[:, 0] = 0.0
    logP3 = np.log10(np.maximum(P3, 1e-300))
    t_log = (thr / 10.0)[:, None, None]
    out: list[dict[str, FamilyEvidence]] = [{} for _ in groups]
    rows = np.arange(nw)
    for name in families:
        attr, sb_attr, fault_type = FAMILIES[name]
        f0 = getattr(freqs, attr)
        top = k * f0 * (1 + slip)
        if top / df_hz + 3 + half >= n_lags:
            raise FrbdError(
                f"the envelope spectrum reaches {(n_lags - 1) * df_hz:g} Hz, too low for {k} harmonics of "
                f"{name} ({f0:g} Hz) with {slip:.0%} slip"
            )
        kk, grid = _fundamental_grid(float(f0), float(df_hz), k, float(slip))
        masked = _shaft_mask(f0, fr, hs, df_hz)
        floor = local_floor(P, np.rint(hs * f0 / df_hz).astype(np.int64), half)  # (n, k)
        floor = np.maximum(floor, np.finfo(float).tiny)
        L = logP3[:, kk] - np.log10(floor)[:, None, :]  # (n, g, k): log10 of peak over floor
        L[:, :, masked] = 0.0
        sig = L >= t_log
        if masked.any():
            sig[:, :, masked] = False
        # rank: number of significant harmonics, then the summed dB of the significant ones
        rank = sig.sum(axis=2) * 1e6 + np.where(sig, L, 0.0).sum(axis=2) + 1e-3 * L.sum(axis=2)
        gi = np.argmax(rank, axis=1)  # (n,)
        fund = grid[gi]
        kb = kk[gi]  # (n, k) nominal bin of each harmonic at the chosen fundamental
        # refine to the peak bin within +/-1
        cand = kb[:, :, None] + np.array([-1, 0, 1])[None, None, :]
        cand = np.clip(cand, 1, n_lags - 1)
        vals = P[rows[:, None, None], cand]
        pk = cand[rows[:, None], np.arange(k)[None, :], np.argmax(vals, axis=2)]  # (n, k)
        pk_pow = P[rows[:, None], pk]
        db = 10.0 * np.log10(np.maximum(pk_pow, 1e-300) / floor)
        significant = (db >= thr[:, None]) & ~masked[None, :]
        sb_db = None
        sb_hz = None
        if sb_attr is not None:
            sb_hz = getattr(freqs, sb_attr)
            tol = max(1, int(math.ceil(slip * sb_hz / df_hz)))
            sb = np.empty((nw, k, 2))
            for s_i, sign in enumerate((-1.0, 1.0)):
                centre = np.rint((pk * df_hz + sign * sb_hz) / df_hz).astype(np.int64)
                cand = centre[:, :, None] + np.arange(-tol, tol + 1)[None, None, :]
                cand = np.clip(cand, 1, n_lags - 1)
                v = P[rows[:, None, None], cand].max(axis=2)
                sb[:, :, s_i] = 10.0 * np.log10(np.maximum(v, 1e-300) / floor)
            sb_db = sb
        for g, (_, t) in enumerate(groups):
            r = slice(bounds[g], bounds[g + 1])
            out[g][name] = FamilyEvidence(
                family=name,
                fault_type=fault_type,
                nominal_hz=f0,
                fundamental_hz=fund[r],
                harmonic_hz=pk[r] * df_hz,
                amplitude=np.sqrt(pk_pow[r]),
                floor=np.sqrt(floor[r]),
                db=db[r],
                masked=masked,
                sideband_hz=sb_hz,
                sideband_db=None if sb_db is None else sb_db[r],
                threshold_db=float(t),
                significant=significant[r],
            )
    return out


# ---- discrete/random separation ------------------------------------------------------------
def drs_gain(
    X, fs_hz: float, *, segment_s: float = 0.2, delay_s: float = 0.25
) -> tuple[np.ndarray, np.ndarray]:
    """Discrete/random separation (Antoni & Randall 2004): the share of each frequency's power that
    is deterministic (discrete lines of the shaft, gears, electrical supply).

    The cross-spectrum of the signal with itself delayed by ``delay_s`` keeps what stays coherent
    over that delay (periodic components) and averages away what does not (noise, and the bearing's
    impacts, whose random slip decorrelates them at the resonance frequencies). Welch averages over
    Hann-windowed segments of ``segment_s`` from every window of ``X``:
    ``g(f) = |S_{x,x_delay}(f)| / sqrt(S_xx(f) S_{x_delay,x_delay}(f))`` in [0, 1].

    The delay is at least the segment length, so that a segment and its delayed twin share no
    sample (overlapping windows would correlate the noise by the window's autocorrelation at that
    lag). Defaults: 0.2 s segments (5 Hz resolution, which separates shaft harmonics at the usual
    10-60 Hz shaft rates) and a 0.25 s delay, longer than any structural ring-down.

    Parameters
    ----------
    X : array-like of shape (n_windows, n_samples)
    fs_hz : float
    segment_s, delay_s : float
        Segment length and delay in s (``delay_s >= segment_s``); ``segment_s + delay_s`` must fit in
        a window.

    Returns
    -------
    (freqs_hz, gain) : ndarrays of shape (n_bins,)
        The deterministic share ``g`` at the segment's frequency grid ``fs / round(segment_s fs)``.
    """
    a = check_batch(X)
    fs = positive_number("fs_hz", fs_hz, "Hz")
    L = int(round(positive_number("segment_s", segment_s, "s") * fs))
    d = int(round(positive_number("delay_s", delay_s, "s") * fs))
    n = a.shape[1]
    if d < L:
        raise FrbdError(f"DRS delay {delay_s:g} s must be at least the segment length {segment_s:g} s")
    if L + d > n or L < 16:
        raise FrbdError(
            f"DRS needs windows of at least segment + delay = {(L + d) / fs:.3g} s; these last {n / fs:.3g} s"
        )
    step = max(L // 2, 1)
    starts = np.arange(0, n - L - d + 1, step)
    w = np.hanning(L)
    idx = starts[:, None] + np.arange(L)[None, :]
    x0 = a[:, idx] * w  # (n_windows, n_segments, L)
    x1 = a[:, idx + d] * w
    F0 = sfft.rfft(x0 - x0.mean(axis=-1, keepdims=True), axis=-1)
    F1 = sfft.rfft(x1 - x1.mean(axis=-1, keepdims=True), axis=-1)
    s01 = np.abs((np.conj(F0) * F1).sum(axis=(0, 1)))
    s00 = (np.abs(F0) ** 2).sum(axis=(0, 1))
    s11 = (np.abs(F1) ** 2).sum(axis=(0, 1))
    den = np.sqrt(s00 * s11)
    g = np.zeros_like(s01)
    np.divide(s01, den, out=g, where=den > 0)
    return np.arange(g.size) * fs / L, np.clip(g, 0.0, 1.0)


def drs_random_spectra(
    Xf: np.ndarray, n_samples: int, fs_hz: float, freqs_hz: np.ndarray, gain: np.ndarray
) -> np.ndarray:
    """Window spectra with the deterministic share removed: ``X(f) (1 - g(f))``, ``g`` of
    :func:`drs_gain` interpolated to the windows' frequency grid."""
    f = np.arange(Xf.shape[1]) * fs_hz / n_samples
    g = np.interp(f, freqs_hz, gain)
    return Xf * (1.0 - g)[None, :]


# ---- cyclic spectral coherence, improved envelope spectrum -------------------------------------
def improved_envelope_spectrum(
    x,
    fs_hz: float,
    *,
    band_hz: tuple[float, float] | None = None,
    nperseg: int | None = None,
    max_cyclic_hz: float = 1000.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Improved envelope spectrum (IES): the spectral coherence integrated over a band of spectral
    frequencies (Antoni 2007 "Cyclic spectral analysis of rolling-element bearing signals";
    Borghesani et al.; Mauricio et al. 2020).

    The spectral coherence is estimated with the cyclic modulation spectrum: a short-time Fourier
    transform (Hann window of ``nperseg`` samples, hop ``R``) gives ``|X(t, f)|^2``; its Fourier
    transform over the frames, normalised by its mean, is ``gamma(alpha, f)`` in [0, 1] (0 for
    stationary noise, large where the power at ``f`` is modulated at the cyclic frequency
    ``alpha``). The IES is the mean of ``|gamma|`` over the bins of ``band_hz``: unlike the envelope
    of one band, every frequency counts with the same weight, whatever its power.

    Parameters
    ----------
    x : array-like of shape (n_samples,)
    fs_hz : float
    band_hz : (f_lo, f_hi), optional
        Spectral band integrated; default 0.02 fs to ``fs / 2.56``.
    nperseg : int, optional
        STFT window (samples); default the power of 2 nearest ``fs / 94`` (about 94 Hz resolution,
        128 at 12 kHz: wide enough for a resonance, short against the time between impacts).
    max_cyclic_hz : float
        Highest cyclic frequency wanted; sets the hop ``R = floor(fs / (2 max_cyclic_hz))``.

    Returns
    -------
    (alpha_hz, ies) : ndarrays of shape (n_alpha,)
        Cyclic frequencies (resolution ``fs / (R n_frames)``, about 1 / duration) and the IES
        (dimensionless); ``ies[0]`` is 1 by construction.
    """
    import scipy.signal as ss

    a = check_batch(x, "x")[0]
    fs = positive_number("fs_hz", fs_hz, "Hz")
    n = int(nperseg) if nperseg is not None else int(2 ** round(math.log2(fs / 94.0)))
    hop = max(1, int(math.floor(fs / (2.0 * positive_number("max_cyclic_hz", max_cyclic_hz, "Hz")))))
    if n < 8 or n > a.size // 4:
        raise FrbdError(f"nperseg {n} must be in [8, {a.size // 4}] for {a.size} samples")
    lo, hi = (0.02 * fs, fs * USABLE_BANDWIDTH_FRACTION) if band_hz is None else map(float, band_hz)
    if not (0 <= lo < hi <= fs / 2):
        raise FrbdError(f"band_hz must satisfy 0 <= f_lo < f_hi <= {fs / 2:g} Hz, got ({lo:g}, {hi:g})")
    f, _, Z = ss.stft(
        a - a.mean(), fs, window="hann", nperseg=n, noverlap=n - hop, boundary=None, padded=False
    )
    sel = (f >= lo) & (f <= hi)
    if not sel.any():
        raise FrbdError(f"band ({lo:g}, {hi:g}) Hz holds no STFT bin of {fs / n:g} Hz")
    P = np.abs(Z[sel]) ** 2  # (n_f, n_frames)
    S = sfft.rfft(P, axis=1)
    mean = np.abs(S[:, :1])
    coh = np.zeros_like(np.abs(S))
    np.divide(np.abs(S), mean, out=coh, where=mean > 0)
    alpha = np.arange(S.shape[1]) * (fs / hop) / P.shape[1]
    return alpha, coh.mean(axis=0)
