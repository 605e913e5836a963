"""The rule-based bearing diagnoser: envelope evidence + kinematics, no training.

:class:`EnvelopeRuleClassifier` is a scikit-learn classifier whose ``X`` is a batch of raw
vibration windows (n_windows, n_samples) of one operating point; ``fs_hz``, ``speed_rpm`` and
``bearing`` are constructor parameters. ``fit`` only validates (nothing is learned);
``predict`` labels each window normal / inner / outer / rolling_element, and
:meth:`EnvelopeRuleClassifier.diagnose` aggregates the windows of one recording and says why.

The rules, the same for every bearing, speed and sampling rate
--------------------------------------------------------------
1. **Spectra.** Each window is transformed once and cepstrum pre-whitened (``X / |X|``).
2. **Bands.** The 1/3-binary tree of the fast kurtogram over ``[0, f_max_hz]`` (default: the
   Nyquist frequency), down to bands no narrower than the highest envelope frequency the
   evidence looks at (``k`` harmonics of the fastest family with slip, plus sidebands,
   :func:`classify.features.envelope.default_max_lag_hz`): a narrower band cannot carry those
   modulation frequencies.
3. **Family evidence** in the squared envelope spectrum of every band
   (:func:`classify.features.envelope.family_evidence`): harmonics 1..k (k = 5) of BPFO, BPFI, 2xBSF
   searched with one common slip of at most +/-2 % (Randall & Antoni), each compared with the
   median of the SES over +/- one shaft order. A harmonic counts when it stands
   ``threshold_db`` = 12 dB above that floor: for a noise-only SES the power in a bin over its
   median is exponential with ``P(r > t) = 2^-t``, so the largest of the 3 bins searched
   exceeds 12 dB (t = 15.85) with probability 5e-5. A family is **found** in a window when at
   least ``min_harmonics`` = 3 of its 5 harmonics count at one consistent fundamental
   (nominal false-alarm probability below 1e-9 per band and family). Harmonics within two
   frequency bins of a shaft harmonic are masked (cannot be told from it); a family with fewer
   than 3 observable harmonics cannot be found.
4. **Window decision.** The family found with the most significant harmonics (then the largest
   summed dB, sidebands included) gives the label: BPFO -> outer, BPFI -> inner, 2xBSF ->
   rolling_element. Without a family, a window whose pre-whitened signal is **impulsive** --
   spectral kurtosis of at least ``sk_threshold`` = 1 in some band of the tree below
   ``fs / 2.56`` (the usable range of the anti-aliasing chain), i.e. band kurtosis at least 1.5
   times the Gaussian value -- is labelled rolling_element **by exclusion** (localized damage
   without a periodic race signature: on most rigs ball faults; reported with
   ``rule='impulsive_without_family'`` so that nobody mistakes it for a found 2xBSF comb).
   Otherwise: normal.
5. **Recording decision** (``aggregate='evidence'``). The window SES of each band are also
   averaged over the recording's W windows (Welch-like) and searched again, with the threshold
   that gives the mean of W noise spectra the same per-bin false-alarm probability as 12 dB
   gives one spectrum (a Gamma quantile: 12 dB for W = 1, 6.3 dB for 5, 4.7 dB for 10;
   :func:`averaged_threshold_db`). A family is **confirmed** when it wins in at least ``k_min``
   windows -- the smallest count that ``p_window`` = 5 % false windows would reach by chance
   with probability below 1 % (binomial, capped at all windows; 4 of 10) -- or when its comb is
   found in the averaged SES *and* in at least one window on its own. Among confirmed families
   the one with most significant harmonics in the averaged SES wins (then summed dB, then window
   wins). Else the recording is rolling_element by exclusion when the median over its windows
   of the largest spectral kurtosis reaches ``sk_threshold``, else normal.
   ``aggregate='majority'`` takes the most common window label instead (a tie goes to the fault).

Sensitivity on the CWRU 12 kHz records, each on its own sensor: the per-recording results move by
at most one record on the drive end (60 fault records; 46/60 and 36/40 inner+outer 0.007-0.021 in
at the defaults) and on the fan end (25; 19/25) when ``sk_threshold`` moves over 0.8-1.5 or
``threshold_db`` over 12-14 dB (``tests/test_machine.py::test_rules_constants_sit_on_a_plateau``);
11 dB and 10 dB admit cross-family confusions (35/40 and 34/40). The constants were set from the
statistics above, not fitted to a file; the normal record is 0.25 median / 0.77 largest window SK.
Which bearing of a machine a comb belongs to: :mod:`classify.models.machine`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from numbers import Integral, Real

import numpy as np
import scipy.fft as sfft
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted, validate_data

from classify.features.envelope import (
    FAMILIES,
    USABLE_BANDWIDTH_FRACTION,
    Band,
    FamilyEvidence,
    band_ses,
    band_tree,
    check_batch,
    default_max_lag_hz,
    drs_gain,
    drs_random_spectra,
    family_evidence_groups,
    prewhiten_spectra,
    spectral_kurtosis,
    window_spectra,
)
from frbd_data.bearings import Bearing, FaultFrequencies, KinematicBearing, is_bearing, load_bearing
from frbd_data.errors import FrbdError

__all__ = [
    "CLASSES",
    "DECISION_FAMILIES",
    "Diagnosis",
    "EnvelopeRuleClassifier",
    "RecordingAnalysis",
    "min_confirming_windows",
]

#: Labels the diagnoser returns (bearing-datasets ``fault_type`` vocabulary), sorted.
CLASSES: tuple[str, ...] = ("inner", "normal", "outer", "rolling_element")
#: Families that decide a label, and the label.
DECISION_FAMILIES: dict[str, str] = {"bpfo": "outer", "bpfi": "inner", "two_bsf": "rolling_element"}
#: Families reported for information only.
REPORTED_FAMILIES: tuple[str, ...] = ("bsf", "ftf")
_RULE_FAMILY = "periodic_family"
_RULE_IMPULSIVE = "impulsive_without_family"
_RULE_NONE = "no_evidence"


def averaged_threshold_db(threshold_db: float, n_windows: int) -> float:
    """The dB threshold for the mean of ``n_windows`` spectra with the false-alarm rate of one.

    For one noise-only SES, bin power over its median is exponential, and the largest of the
    3 bins searched exceeds ``t`` (linear) with probability ``p = 3 * 2^-t``. The mean of ``W``
    independent spectra is Gamma(W)-distributed; the threshold with the same ``p`` is the Gamma
    quantile over the Gamma median: 12 dB for one window, 4.7 dB for ten.
    """
    from scipy.special import gammainccinv

    t1 = 10.0 ** (float(threshold_db) / 10.0)
    p_bin = min(2.0 ** (-t1), 0.5)  # exceedance probability of one bin at the single-window threshold
    w = max(int(n_windows), 1)
    t = gammainccinv(w, p_bin) / gammainccinv(w, 0.5)
    return float(10.0 * np.log10(t))


def min_confirming_windows(n_windows: int, p_window: float = 0.05, alpha: float = 0.01) -> int:
    """Smallest window count ``k`` with ``P(Binomial(n, p_window) >= k) < alpha``, capped at ``n``."""
    from scipy.stats import binom

    n = int(n_windows)
    for k in range(1, n + 1):
        if binom.sf(k - 1, n, p_window) < alpha:
            return k
    return n


@dataclass(frozen=True)
class RecordingAnalysis:
    """Everything the rules computed for a batch of windows (n = n_windows, b = n_bands)."""

    fs_hz: float
    n_samples: int
    freqs: FaultFrequencies
    bands: tuple[Band, ...]
    evidence: tuple[dict[str, FamilyEvidence], ...]  # one dict per band
    averaged_evidence: tuple[dict[str, FamilyEvidence], ...]  # per band, of the window-averaged SES
    averaged_threshold_db: float
    sk_bands: tuple[Band, ...]
    sk: np.ndarray  # (n, b_sk)
    labels: np.ndarray  # (n,) window labels
    rules: np.ndarray  # (n,) rule that fired per window
    best_band: dict[str, np.ndarray]  # family -> (n,) band index of its strongest evidence
    n_significant: dict[str, np.ndarray]  # family -> (n,)
    score: dict[str, np.ndarray]  # family -> (n,)
    min_harmonics: int
    sk_threshold: float
    params: dict = field(default_factory=dict)
    #: order tracking: :meth:`classify.features.order_tracking.ShaftAngle.to_dict` (None: constant speed)
    speed: dict | None = None

    @property
    def n_windows(self) -> int:
        return int(self.labels.shape[0])

    def window_evidence(self, family: str, window: int) -> FamilyEvidence:
        return self.evidence[int(self.best_band[family][window])][family]

    def max_sk(self) -> np.ndarray:
        """(n,) largest spectral kurtosis of each window over the SK band tree."""
        return self.sk.max(axis=1)


@dataclass(frozen=True)
class Diagnosis:
    """The verdict on one recording (or batch of windows) and why."""

    prediction: str
    rule: str
    family: str | None
    n_windows: int
    window_labels: tuple[str, ...]
    votes: dict[str, int]
    min_windows: int
    band: dict | None
    harmonics: list[dict]
    sidebands: list[dict]
    spectral_kurtosis: dict
    families: dict[str, dict]
    fault_frequencies_hz: dict[str, float]
    reason: str
    #: order tracking (source, mean/min/max speed); None for the constant-speed analysis
    speed: dict | None = None

    def to_dict(self) -> dict:
        extra = {} if self.speed is None else {"speed": dict(self.speed)}
        return {
            "prediction": self.prediction,
            "rule": self.rule,
            "family": self.family,
            "reason": self.reason,
            "n_windows": self.n_windows,
            "votes": dict(self.votes),
            "min_windows": self.min_windows,
            "band": self.band,
            "harmonics": self.harmonics,
            "sidebands": self.sidebands,
            "spectral_kurtosis": self.spectral_kurtosis,
            "families": self.families,
            "fault_frequencies_hz": self.fault_frequencies_hz,
            "window_labels": list(self.window_labels),
            **extra,
        }

    def evidence_summary(self) -> str:
        """One short line: family, band and the significant harmonics (or the SK); with order
        tracking, the speed source and range."""
        line = self._evidence_line()
        if self.speed is None:
            return line
        s = self.speed
        return (
            f"{line} [order-tracked from the {s['source'].replace('_', ' ')}, "
            f"{s['min_speed_rpm']:.0f}-{s['max_speed_rpm']:.0f} rpm, orders at the mean "
            f"{s['mean_speed_rpm']:.0f} rpm]"
        )

    def _evidence_line(self) -> str:
        if self.family is not None:
            hs = ", ".join(
                f"{h['order']}x {h['frequency_hz']:.1f} Hz {h['db']:+.0f} dB"
                for h in self.harmonics
                if h["significant"]
            )
            return (
                f"{self.family.upper()} in {self.votes.get(self.prediction, 0)}/{self.n_windows} windows, "
                f"band {self.band['f_lo_hz']:.0f}-{self.band['f_hi_hz']:.0f} Hz: {hs}"
            )
        sk = self.spectral_kurtosis
        return (
            f"no periodic family; SK median {sk['median']:.2f} (threshold {sk['threshold']:g}) in "
            f"{sk['impulsive_windows']}/{self.n_windows} windows impulsive"
        )


#: Rows (windows and their means, over bands) of one evidence call in :meth:`EnvelopeRuleClassifier.analyse`.
_EVIDENCE_ROWS = 4096


class EnvelopeRuleClassifier(ClassifierMixin, BaseEstimator):
    """Rule-based diagnoser from envelope evidence; needs no training.

    Parameters
    ----------
    fs_hz : float
        Sampling rate of the windows in Hz.
    speed_rpm : float
        Shaft speed in rpm.
    bearing : str or Bearing
        Catalogue name ('6205-2RS'), YAML file, a :class:`~frbd_data.bearings.Bearing` or a
        :class:`~frbd_data.bearings.KinematicBearing` (fault orders only).
    prewhiten : bool
        Cepstrum pre-whitening before the envelope (default True).
    drs : bool
        Remove the discrete components by discrete/random separation first
        (:func:`classify.features.envelope.drs_gain`; default False). Smith & Randall's third
        benchmark method is ``drs=True, prewhiten=False``.
    n_harmonics : int
        Harmonics 1..k of each family searched (default 5).
    min_harmonics : int
        Significant harmonics needed to find a family in a window (default 3).
    slip : float
        Relative search range of a family's fundamental (default 0.02).
    threshold_db : float
        dB above the local median floor for a harmonic to count (default 12).
    sk_threshold : float
        Spectral kurtosis at or above which a window without a family is impulsive (default 1).
    f_max_hz : float, optional
        Top of the band tree for the family evidence; default the Nyquist frequency.
    min_bandwidth_hz : float, optional
        Narrowest band; default :func:`classify.features.envelope.default_max_lag_hz`.
    aggregate : {'evidence', 'majority'}
        How :meth:`diagnose` combines window labels (default 'evidence').

    Attributes
    ----------
    classes_ : ndarray of str
        ``['inner', 'normal', 'outer', 'rolling_element']``.
    n_features_in_ : int
        Samples per window seen in ``fit``.
    bearing_ : Bearing
    analysis_ : RecordingAnalysis
        Set by :meth:`predict` / :meth:`analyse`: the evidence of the last batch.

    Examples
    --------
    >>> import numpy as np
    >>> clf = EnvelopeRuleClassifier(fs_hz=12_000, speed_rpm=1797, bearing="6205-2RS")
    >>> X = np.random.default_rng(0).standard_normal((3, 12_000))
    >>> clf.fit(X).predict(X).tolist()
    ['normal', 'normal', 'normal']
    """

    _parameter_constraints: dict = {
        "fs_hz": [Interval(Real, 0, None, closed="neither")],
        "speed_rpm": [Interval(Real, 0, None, closed="neither")],
        "bearing": [str, Bearing, KinematicBearing],
        "prewhiten": ["boolean"],
        "drs": ["boolean"],
        "n_harmonics": [Interval(Integral, 1, 20, closed="both")],
        "min_harmonics": [Interval(Integral, 1, 20, closed="both")],
        "slip": [Interval(Real, 0, 0.2, closed="both")],
        "threshold_db": [Interval(Real, 0, None, closed="neither")],
        "sk_threshold": [Interval(Real, 0, None, closed="neither")],
        "f_max_hz": [Interval(Real, 0, None, closed="neither"), None],
        "min_bandwidth_hz": [Interval(Real, 0, None, closed="neither"), None],
        "aggregate": [StrOptions({"evidence", "majority"})],
    }

    def __init__(
        self,
        fs_hz: float = 12_000.0,
        speed_rpm: float = 1797.0,
        bearing: str | Bearing | KinematicBearing = "6205-2RS",
        *,
        prewhiten: bool = True,
        drs: bool = False,
        n_harmonics: int = 5,
        min_harmonics: int = 3,
        slip: float = 0.02,
        threshold_db: float = 12.0,
        sk_threshold: float = 1.0,
        f_max_hz: float | None = None,
        min_bandwidth_hz: float | None = None,
        aggregate: str = "evidence",
    ):
        self.fs_hz = fs_hz
        self.speed_rpm = speed_rpm
        self.bearing = bearing
        self.prewhiten = prewhiten
        self.drs = drs
        self.n_harmonics = n_harmonics
        self.min_harmonics = min_harmonics
        self.slip = slip
        self.threshold_db = threshold_db
        self.sk_threshold = sk_threshold
        self.f_max_hz = f_max_hz
        self.min_bandwidth_hz = min_bandwidth_hz
        self.aggregate = aggregate

    # ---- scikit-learn API ------------------------------------------------------------------
    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = True
        tags.classifier_tags.poor_score = True
        tags.input_tags.allow_nan = False
        return tags

    def fit(self, X, y=None):
        """Validate the parameters and the windows; nothing is learned.

        Parameters
        ----------
        X : array-like of shape (n_windows, n_samples)
            Raw vibration windows.
        y : ignored
            Accepted for Pipeline / cross-validation compatibility.

        Returns
        -------
        self
        """
        self._validate_params()
        if self.min_harmonics > self.n_harmonics:
            raise FrbdError(
                f"min_harmonics={self.min_harmonics} must not exceed n_harmonics={self.n_harmonics}"
            )
        validate_data(self, X, reset=True, dtype=np.float64, ensure_min_samples=1)
        self.bearing_ = self.bearing if is_bearing(self.bearing) else load_bearing(self.bearing)
        self.freqs_ = self.bearing_.frequencies(self.speed_rpm)
        self.classes_ = np.array(CLASSES)
        if y is not None:
            # nothing is learned from y; it is only checked to be class labels (Pipeline, CV)
            from sklearn.utils.multiclass import check_classification_targets

            _, y = validate_data(self, X, y, reset=False, dtype=np.float64, ensure_min_samples=1)
            check_classification_targets(y)
        return self

    def predict(self, X) -> np.ndarray:
        """Label of each window.

        Parameters
        ----------
        X : array-like of shape (n_windows, n_samples)

        Returns
        -------
        ndarray of str, shape (n_windows,)
        """
        return self.analyse(X).labels.copy()

    def decision_function(self, X) -> np.ndarray:
        """Evidence per class: summed dB of significant harmonics (normal: 0, rolling_element also
        the SK excess when no family is found); shape (n_windows, 4) in the order of ``classes_``."""
        a = self.analyse(X)
        out = np.zeros((a.n_windows, len(CLASSES)))
        for fam, label in DECISION_FAMILIES.items():
            j = CLASSES.index(label)
            found = a.n_significant[fam] >= a.min_harmonics
            out[:, j] = np.maximum(out[:, j], np.where(found, a.score[fam], 0.0))
        imp = a.rules == _RULE_IMPULSIVE
        out[:, CLASSES.index("rolling_element")] += np.where(imp, a.max_sk() - a.sk_threshold, 0.0)
        return out

    # ---- the analysis ---------------------------------------------------------------------
    def _check_X(self, X) -> np.ndarray:
        check_is_fitted(self)
        a = validate_data(self, X, reset=False, dtype=np.float64)
        return np.ascontiguousarray(a)

    def analyse(self, X, *, averaged: bool = True) -> RecordingAnalysis:
        """Compute the evidence of every window; sets and returns ``analysis_``.

        ``averaged=False`` skips the evidence of the window-averaged spectra (needed only by
        :meth:`diagnose`).

        Raises
        ------
        FrbdError
            If the windows are too short to resolve the fault frequencies, or constant.
        """
        a = self._check_X(X)
        n = a.shape[1]
        fs = float(self.fs_hz)
        freqs = self.freqs_
        if np.any(np.ptp(a, axis=1) == 0):
            bad = int(np.argmax(np.ptp(a, axis=1) == 0))
            raise FrbdError(f"window {bad} is constant: there is no vibration to diagnose")
        n_lags, min_bw, f_top = self._lags_and_bands(n, freqs, self.speed_rpm)
        Xf = window_spectra(a)
        if self.drs:
            Xf = drs_random_spectra(Xf, n, fs, *drs_gain(a, fs))
        if self.prewhiten:
            Xf = prewhiten_spectra(Xf)
        bands = band_tree(n, fs, f_max_hz=f_top, min_bandwidth_hz=min_bw)
        if not bands:
            raise FrbdError(f"no band of at least {min_bw:.0f} Hz fits below {f_top:.0f} Hz")

        def ses_power(band: Band) -> np.ndarray:
            return np.abs(band_ses(Xf, n, band.k_lo, band.k_hi, n_lags)) ** 2

        sk_bands = band_tree(n, fs, f_max_hz=fs * USABLE_BANDWIDTH_FRACTION, min_bandwidth_hz=min_bw)
        sk = spectral_kurtosis(Xf, sk_bands) if sk_bands else np.zeros((a.shape[0], 1))
        analysis = self._evidence(ses_power, bands, a.shape[0], n, sk_bands, sk, averaged)
        self.analysis_ = analysis
        return analysis

    def _lags_and_bands(
        self, n: int, freqs: FaultFrequencies, speed_rpm: float, fast=None, fast_rpm: float | None = None
    ):
        """SES bins needed, narrowest band and top of the band tree, with the checks of ``analyse``.

        ``fast``: the fault frequencies at the highest speed of an order-tracked recording (the
        band must hold the envelope's modulation at that speed); default ``freqs``.
        """
        fs = float(self.fs_hz)
        df = fs / n
        k = int(self.n_harmonics)
        fast = freqs if fast is None else fast
        max_lag = default_max_lag_hz(freqs, k, self.slip)
        n_lags = int(math.ceil((max_lag + freqs.fr_hz) / df)) + 4
        if freqs.ftf_hz < 4 * df:
            raise FrbdError(
                f"windows of {n} samples at {fs:g} Hz ({n / fs:.3g} s, resolution {df:.3g} Hz) cannot "
                f"resolve the cage frequency FTF {freqs.ftf_hz:.3g} Hz of {self.bearing_.name} at "
                f"{speed_rpm:g} rpm: windows must last at least {4.0 / freqs.ftf_hz:.3g} s"
            )
        fast_lag = default_max_lag_hz(fast, k, self.slip)
        if fast_lag + fast.fr_hz >= 0.45 * fs:
            raise FrbdError(
                f"a sampling rate of {fs:g} Hz is too low for {k} harmonics of BPFI "
                f"({fast.bpfi_hz:.4g} Hz) of {self.bearing_.name} at {fast_rpm or speed_rpm:g} rpm: at least "
                f"{(fast_lag + fast.fr_hz) / 0.45:.4g} Hz is needed"
            )
        min_bw = fast_lag if self.min_bandwidth_hz is None else float(self.min_bandwidth_hz)
        f_top = fs / 2.0 if self.f_max_hz is None else min(float(self.f_max_hz), fs / 2.0)
        return n_lags, min_bw, f_top

    def _evidence(self, ses_power, bands, nw: int, n: int, sk_bands, sk, averaged: bool, speed=None):
        """Family evidence of every band (``ses_power(band)``: (nw, n_lags) SES power), window labels."""
        fs = float(self.fs_hz)
        df = fs / n
        freqs = self.freqs_
        k = int(self.n_harmonics)
        fams = (*DECISION_FAMILIES, *REPORTED_FAMILIES)
        evidence = []
        avg_evidence = []
        # recording level: the window-averaged SES of each band, threshold for the mean of W spectra
        w_db = averaged_threshold_db(self.threshold_db, nw)
        nsig = {f: np.zeros((nw, len(bands)), dtype=int) for f in fams}
        score = {f: np.zeros((nw, len(bands))) for f in fams}
        # the bands' windows (and their mean), each with its threshold, stacked into few calls of at
        # most _EVIDENCE_ROWS rows (memory): the evidence is computed row by row, so the same
        # numbers as one call per band
        per = 2 if averaged else 1
        rows_per_band = nw + 1 if averaged else nw
        step = max(1, _EVIDENCE_ROWS // rows_per_band)
        for j0 in range(0, len(bands), step):
            stacked, band_groups = [], []
            for j, band in enumerate(bands[j0 : j0 + step]):
                P = ses_power(band)
                stacked += [P, P.mean(axis=0)[None, :]] if averaged else [P]
                r0 = j * rows_per_band
                band_groups.append((slice(r0, r0 + nw), self.threshold_db))
                if averaged:
                    band_groups.append((slice(r0 + nw, r0 + nw + 1), w_db))
            chunk = family_evidence_groups(
                np.vstack(stacked), df, freqs, groups=tuple(band_groups), families=fams,
                n_harmonics=k, slip=self.slip,
            )  # fmt: skip
            evidence += chunk[::per]
            if averaged:
                avg_evidence += chunk[1::per]
        for j, ev in enumerate(evidence):
            for f in fams:
                observable = ev[f].n_observable >= self.min_harmonics
                nsig[f][:, j] = ev[f].n_significant if observable else 0
                score[f][:, j] = ev[f].score if observable else 0.0
        best_band, best_n, best_s = {}, {}, {}
        for f in fams:
            rank = nsig[f] * 1e6 + score[f]
            jb = np.argmax(rank, axis=1)
            best_band[f] = jb
            best_n[f] = nsig[f][np.arange(nw), jb]
            best_s[f] = score[f][np.arange(nw), jb]
        labels = np.empty(nw, dtype=object)
        rules = np.empty(nw, dtype=object)
        for w in range(nw):
            found = [
                (best_n[f][w], best_s[f][w], f)
                for f in DECISION_FAMILIES
                if best_n[f][w] >= self.min_harmonics
            ]
            if found:
                _, _, fam = max(found)
                labels[w], rules[w] = DECISION_FAMILIES[fam], _RULE_FAMILY
            elif sk[w].max() >= self.sk_threshold:
                labels[w], rules[w] = "rolling_element", _RULE_IMPULSIVE
            else:
                labels[w], rules[w] = "normal", _RULE_NONE
        analysis = RecordingAnalysis(
            fs_hz=fs,
            n_samples=n,
            freqs=freqs,
            bands=bands,
            evidence=tuple(evidence),
            averaged_evidence=tuple(avg_evidence),
            averaged_threshold_db=w_db,
            sk_bands=sk_bands,
            sk=sk,
            labels=labels.astype(str),
            rules=rules.astype(str),
            best_band=best_band,
            n_significant=best_n,
            score=best_s,
            min_harmonics=int(self.min_harmonics),
            sk_threshold=float(self.sk_threshold),
            params=self.get_params(deep=False),
            speed=speed,
        )
        return analysis

    def analyse_order_tracked(self, signal, angle, window_samples: int) -> RecordingAnalysis:
        """The evidence of a whole recording at varying speed, in orders; sets ``analysis_``.

        The classifier must be fitted with ``speed_rpm`` the mean speed of ``angle``
        (:meth:`classify.features.order_tracking.ShaftAngle.mean_speed_rpm`). The recording's
        spectrum (pre-whitened, or DRS-filtered, as set) is cut into the bands of the tree of a
        ``window_samples`` window -- narrowest band: the envelope bandwidth the evidence needs at
        the *highest* speed -- and each band's squared envelope is resampled to uniform shaft angle
        and cut into windows of equal revolutions
        (:func:`classify.features.order_tracking.order_envelope_spectra`); the family evidence,
        window labels and aggregation are those of :meth:`analyse`, at the mean speed. The
        spectral kurtosis is that of the time-domain windows (the resonance does not move).

        Parameters
        ----------
        signal : array-like of shape (n_samples,)
            The whole recording.
        angle : ShaftAngle
            Its shaft angle.
        window_samples : int
            Window length in samples (at the mean speed: ``window_samples / fs * mean speed``
            revolutions per window).
        """
        from classify.features.order_tracking import order_envelope_spectra

        check_is_fitted(self)
        x = check_batch(signal, "signal")[0]
        n_full, n = x.size, int(window_samples)
        fs = float(self.fs_hz)
        if angle.n_samples != n_full:
            raise FrbdError(f"the shaft angle has {angle.n_samples} samples, the signal {n_full}")
        if not math.isclose(angle.mean_speed_rpm, float(self.speed_rpm), rel_tol=1e-9):
            raise FrbdError(
                f"fit the rules at the mean speed {angle.mean_speed_rpm:g} rpm of the shaft angle, "
                f"not {self.speed_rpm:g} rpm"
            )
        nw = n_full // n
        if nw < 1 or n < 16:
            raise FrbdError(f"{n_full} samples are shorter than one window of {n} samples")
        if np.ptp(x) == 0:
            raise FrbdError("the signal is constant: there is no vibration to diagnose")
        freqs = self.freqs_
        v_max = angle.speed_range_rpm()[1]
        fast = self.bearing_.frequencies(max(v_max, float(self.speed_rpm)))
        n_lags, min_bw, f_top = self._lags_and_bands(n, freqs, self.speed_rpm, fast, v_max)
        a = x[: nw * n].reshape(nw, n)  # time-domain windows (spectral kurtosis, DRS gain)
        Xfull = sfft.rfft(x)
        Xfull[0] = 0.0
        Xf = window_spectra(a)
        if self.drs:
            g = drs_gain(a, fs)
            Xfull = drs_random_spectra(Xfull[None, :], n_full, fs, *g)[0]
            Xf = drs_random_spectra(Xf, n, fs, *g)
        if self.prewhiten:
            Xfull = prewhiten_spectra(Xfull[None, :])[0]
            Xf = prewhiten_spectra(Xf)
        bands = band_tree(n, fs, f_max_hz=f_top, min_bandwidth_hz=min_bw)
        if not bands:
            raise FrbdError(f"no band of at least {min_bw:.0f} Hz fits below {f_top:.0f} Hz")
        max_order = n_lags * (fs / n) / freqs.fr_hz

        def ses_power(band: Band) -> np.ndarray:
            E = order_envelope_spectra(
                Xfull, n_full, fs, angle, (band.f_lo_hz, band.f_hi_hz), n, n_lags, max_order
            )
            P = E.real * E.real + E.imag * E.imag
            # each window scaled to a unit median: at varying speed the windows' levels differ (the
            # vibration grows with speed), and the averaged-spectrum threshold assumes W equally
            # weighted spectra; a window's own evidence (dB over its local floor) does not change
            med = np.median(P[:, 1:], axis=1, keepdims=True)
            return P / np.where(med > 0, med, 1.0)

        sk_bands = band_tree(n, fs, f_max_hz=fs * USABLE_BANDWIDTH_FRACTION, min_bandwidth_hz=min_bw)
        sk = spectral_kurtosis(Xf, sk_bands) if sk_bands else np.zeros((nw, 1))
        analysis = self._evidence(ses_power, bands, nw, n, sk_bands, sk, True, speed=angle.to_dict())
        self.analysis_ = analysis
        return analysis

    # ---- recording-level -----------------------------------------------------------------
    def diagnose(self, X) -> Diagnosis:
        """Aggregate the windows of ONE recording into a diagnosis with its evidence.

        Parameters
        ----------
        X : array-like of shape (n_windows, n_samples)
            The windows of one recording (one speed).

        Returns
        -------
        Diagnosis
        """
        return aggregate(self.analyse(X), self.aggregate)

    def explain(self, X=None) -> dict:
        """Why: the diagnosis of ``X`` (or of the last analysed batch) as a JSON-ready dict.

        Keys: prediction, rule, family, reason, band (f_lo_hz, f_hi_hz, level), harmonics
        (order, frequency_hz, amplitude, floor, db, significant, masked), sidebands, spectral
        kurtosis, votes, per-family summaries and the kinematic fault frequencies.
        """
        if X is None:
            check_is_fitted(self, "analysis_")
            return aggregate(self.analysis_, self.aggregate).to_dict()
        return self.diagnose(X).to_dict()


# ---- aggregation -------------------------------------------------------------------------
def _family_detail(ev: FamilyEvidence, row: int, band: Band) -> tuple[dict, list[dict], list[dict]]:
    harmonics = []
    for i in range(ev.db.shape[1]):
        harmonics.append(
            {
                "order": i + 1,
                "expected_hz": float((i + 1) * ev.nominal_hz),
                "frequency_hz": float(ev.harmonic_hz[row, i]),
                "amplitude": float(ev.amplitude[row, i]),
                "floor": float(ev.floor[row, i]),
                "db": float(ev.db[row, i]),
                "significant": bool(ev.significant[row, i]),
                "masked": bool(ev.masked[i]),
            }
        )
    sidebands = []
    if ev.sideband_db is not None:
        for i in range(ev.db.shape[1]):
            for s_i, sign in enumerate((-1, 1)):
                sidebands.append(
                    {
                        "order": i + 1,
                        "side": "-" if sign < 0 else "+",
                        "frequency_hz": float(ev.harmonic_hz[row, i] + sign * ev.sideband_hz),
                        "db": float(ev.sideband_db[row, i, s_i]),
                        "significant": bool(
                            ev.sideband_db[row, i, s_i] >= ev.threshold_db and ev.significant[row, i]
                        ),
                    }
                )
    bd = {
        **band.to_dict(),
        "fundamental_hz": float(ev.fundamental_hz[row]),
        "spacing_hz": ev.sideband_hz,
        "threshold_db": ev.threshold_db,
    }
    return bd, harmonics, sidebands


def _best_averaged(analysis: RecordingAnalysis, family: str) -> tuple[int, int, float]:
    """(n_significant, band index, score) of a family in the window-averaged spectra."""
    best = (0, 0, 0.0)
    for j, ev in enumerate(analysis.averaged_evidence):
        e = ev[family]
        if e.n_observable < analysis.min_harmonics:
            continue
        cand = (int(e.n_significant[0]), j, float(e.score[0]))
        if (cand[0], cand[2]) > (best[0], best[2]):
            best = cand
    return best


def aggregate(analysis: RecordingAnalysis, method: str = "evidence") -> Diagnosis:
    """Combine the windows of one recording (see the module docstring, rule 5)."""
    n = analysis.n_windows
    labels = analysis.labels
    votes = {c: int((labels == c).sum()) for c in CLASSES}
    msk = analysis.max_sk()
    impulsive = msk >= analysis.sk_threshold
    averaged = {f: _best_averaged(analysis, f) for f in (*DECISION_FAMILIES, *REPORTED_FAMILIES)}
    family = None
    if method == "majority":
        prediction = max(CLASSES, key=lambda c: (votes[c], c != "normal"))
        fam_for = {v: k for k, v in DECISION_FAMILIES.items()}
        if prediction in ("outer", "inner") or (
            prediction == "rolling_element"
            and ((labels == "rolling_element") & (analysis.rules == _RULE_FAMILY)).sum() * 2
            >= votes["rolling_element"]
        ):
            family = fam_for[prediction]
    else:
        k_min = min_confirming_windows(n)
        wins = {
            f: int(
                (
                    (labels == lab)
                    & (analysis.rules == _RULE_FAMILY)
                    & (analysis.n_significant[f] >= analysis.min_harmonics)
                ).sum()
            )
            for f, lab in DECISION_FAMILIES.items()
        }
        seen = {
            f: int((analysis.n_significant[f] >= analysis.min_harmonics).sum()) for f in DECISION_FAMILIES
        }
        confirmed = [
            f
            for f in DECISION_FAMILIES
            if wins[f] >= k_min or (averaged[f][0] >= analysis.min_harmonics and seen[f] >= 1)
        ]
        if confirmed:
            family = max(confirmed, key=lambda f: (averaged[f][0], averaged[f][2], wins[f]))
            prediction = DECISION_FAMILIES[family]
        elif np.median(msk) >= analysis.sk_threshold:
            prediction = "rolling_element"
        else:
            prediction = "normal"
    if family is not None:
        rule = _RULE_FAMILY
        _, j, _ = averaged[family]
        ev = analysis.averaged_evidence[j][family]
        band, harmonics, sidebands = _family_detail(ev, 0, analysis.bands[j])
        sig = [h for h in harmonics if h["significant"]]
        reason = (
            f"{family.upper()} comb in the SES averaged over {n} window(s): {len(sig)} of "
            f"{len(harmonics)} harmonics >= {ev.threshold_db:.1f} dB above the local floor in band "
            f"{band['f_lo_hz']:.0f}-{band['f_hi_hz']:.0f} Hz; window votes {votes[prediction]}/{n} "
            f"-> {prediction}"
        )
    else:
        band, harmonics, sidebands = None, [], []
        if prediction == "rolling_element":
            rule = _RULE_IMPULSIVE
            reason = (
                f"no BPFO/BPFI/2xBSF comb, but the pre-whitened signal is impulsive (median spectral "
                f"kurtosis {np.median(msk):.2f} >= {analysis.sk_threshold:g}; {int(impulsive.sum())} of {n} "
                "windows): localized damage without a race signature -> rolling_element by exclusion"
            )
        else:
            rule = _RULE_NONE
            reason = (
                f"no fault family and not impulsive (median spectral kurtosis {np.median(msk):.2f} < "
                f"{analysis.sk_threshold:g}) -> normal"
            )
        if prediction == "rolling_element" and analysis.sk_bands:
            j = int(np.argmax(np.median(analysis.sk, axis=0)))
            band = {
                **analysis.sk_bands[j].to_dict(),
                "fundamental_hz": None,
                "spacing_hz": None,
                "threshold_db": None,
            }
    j_sk = np.argmax(analysis.sk, axis=1)
    sk_info = {
        "threshold": analysis.sk_threshold,
        "median": float(np.median(msk)),
        "max": float(msk.max()),
        "impulsive_windows": int(impulsive.sum()),
        "band_of_max": analysis.sk_bands[int(j_sk[int(np.argmax(msk))])].to_dict()
        if analysis.sk_bands
        else None,
    }
    families = {}
    for f in (*DECISION_FAMILIES, *REPORTED_FAMILIES):
        nsig = analysis.n_significant[f]
        ev0 = analysis.evidence[0][f]
        n_avg, j_avg, s_avg = averaged[f]
        families[f] = {
            "fault_type": FAMILIES[f][2],
            "nominal_hz": ev0.nominal_hz,
            "observable_harmonics": ev0.n_observable,
            "windows_found": int((nsig >= analysis.min_harmonics).sum()),
            "averaged_significant_harmonics": n_avg,
            "averaged_band_hz": [analysis.bands[j_avg].f_lo_hz, analysis.bands[j_avg].f_hi_hz],
            "averaged_summed_db": s_avg,
        }
    fr = analysis.freqs
    return Diagnosis(
        prediction=prediction,
        rule=rule,
        family=family,
        n_windows=n,
        window_labels=tuple(labels.tolist()),
        votes=votes,
        min_windows=min_confirming_windows(n),
        band=band,
        harmonics=harmonics,
        sidebands=sidebands,
        spectral_kurtosis=sk_info,
        families=families,
        fault_frequencies_hz={
            "fr": fr.fr_hz,
            "ftf": fr.ftf_hz,
            "bpfo": fr.bpfo_hz,
            "bpfi": fr.bpfi_hz,
            "bsf": fr.bsf_hz,
            "two_bsf": fr.two_bsf_hz,
        },
        reason=reason,
        speed=analysis.speed,
    )
