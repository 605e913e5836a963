"""Figures of the envelope evidence: the squared envelope spectrum (SES) of a diagnosis, and of
simulated signals in the band the rule-based diagnoser selects, with the fault-frequency harmonics
marked, so a simulation looks exactly as ``frbd diagnose`` would see it.

:func:`plot_simulation` is registered as the ``simulation`` entry point of the ``frbd.plots``
group: ``frbd simulate --plot`` (in frbd_data, which cannot import classify) draws with it.
matplotlib is imported only inside the functions.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from classify.features.envelope import band_ses, prewhiten_spectra, window_spectra
from frbd_data.errors import check_output_path

__all__ = ["averaged_ses", "diagnosis_ses", "plot_envelope_panels", "plot_ses", "plot_simulation"]

_COLOURS = {"bpfo": "tab:red", "bpfi": "tab:blue", "two_bsf": "tab:green", "ftf": "tab:purple"}
_NAMES = {"bpfo": "BPFO", "bpfi": "BPFI", "two_bsf": "2xBSF", "ftf": "FTF"}


def averaged_ses(
    X: np.ndarray, fs_hz: float, band: tuple[float, float], f_max_hz: float, *, prewhiten: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Window-averaged squared envelope spectrum amplitude in a band.

    Parameters
    ----------
    X : ndarray of shape (n_windows, n_samples)
    fs_hz : float
    band : (f_lo_hz, f_hi_hz)
    f_max_hz : float
        Highest SES frequency returned.

    Returns
    -------
    freqs_hz : ndarray of shape (n_lags,)
    amplitude : ndarray of shape (n_lags,)
        Square root of the mean SES power over the windows.
    """
    n = X.shape[1]
    df = fs_hz / n
    Xf = window_spectra(X)
    if prewhiten:
        Xf = prewhiten_spectra(Xf)
    k_lo = max(1, int(round(band[0] / df)))
    k_hi = min(n // 2, int(round(band[1] / df)))
    n_lags = int(f_max_hz / df) + 1
    P = np.abs(band_ses(Xf, n, k_lo, k_hi, n_lags)) ** 2
    return np.arange(n_lags) * df, np.sqrt(P.mean(axis=0))


def diagnosis_ses(result, n_harmonics: int = 5):
    """The window-averaged SES of a diagnosed recording in the band its diagnosis used.

    Returns ``(freqs_hz, amplitude, (f_lo_hz, f_hi_hz), f_max_hz)``, up to ``n_harmonics + 0.5``
    times the highest of BPFO, BPFI and 2xBSF.
    """
    from classify.evaluation.evaluate import windows_of

    d, a = result.diagnosis, result.analysis
    if d.band is not None:
        band = (d.band["f_lo_hz"], d.band["f_hi_hz"])
    else:
        band = (a.bands[0].f_lo_hz, a.bands[0].f_hi_hz)
    ff = d.fault_frequencies_hz
    f_max = (n_harmonics + 0.5) * max(ff["bpfi"], ff["bpfo"], ff["two_bsf"])
    X = windows_of(result.recording, result.window_s)
    prewhiten = bool(a.params.get("prewhiten", True))
    if getattr(a, "speed", None) is not None:  # order-tracked: the SES in orders at the mean speed
        return (*_order_tracked_ses(result.recording, a, X.shape[1], band, f_max, prewhiten), band, f_max)
    f, amp = averaged_ses(X, a.fs_hz, band, f_max, prewhiten=prewhiten)
    return f, amp, band, f_max


def _order_tracked_ses(recording, analysis, n: int, band, f_max: float, prewhiten: bool):
    """:func:`averaged_ses` of an order-tracked analysis (the same shaft angle source)."""
    import scipy.fft as sfft

    from classify.features.order_tracking import order_envelope_spectra, shaft_angle

    mode = {"tachometer": "tacho", "speed_trace": "trace"}.get(analysis.speed["source"], "estimate")
    angle = shaft_angle(recording, mode)
    x = np.asarray(recording.signal, dtype=np.float64)
    Xf = sfft.rfft(x)
    Xf[0] = 0.0
    if prewhiten:
        Xf = prewhiten_spectra(Xf[None, :])[0]
    df = recording.fs_hz / n
    n_lags = int(f_max / df) + 1
    E = order_envelope_spectra(
        Xf, x.size, recording.fs_hz, angle, band, n, n_lags, f_max / analysis.freqs.fr_hz
    )
    return np.arange(n_lags) * df, np.sqrt((np.abs(E) ** 2).mean(axis=0))


def plot_ses(result, path, *, n_harmonics: int | None = None, overwrite: bool = False) -> Path:
    """Save a PNG of the window-averaged SES with the fault-frequency harmonics marked.

    Parameters
    ----------
    result : classify.evaluation.RecordingDiagnosis
        The diagnosis of one recording (its band, the fault frequencies and the windows).
    path : str or Path
        Output PNG file.
    n_harmonics : int, optional
        Harmonics marked per family (default: the classifier's).
    overwrite : bool
        Replace an existing file (default False: refuse).

    Returns
    -------
    Path
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = check_output_path(path, overwrite, "plot")
    d = result.diagnosis
    k = int(n_harmonics or result.analysis.params.get("n_harmonics", 5))
    f, amp, band, f_max = diagnosis_ses(result, k)
    ff = d.fault_frequencies_hz
    fig, ax = plt.subplots(figsize=(10, 4.5), constrained_layout=True)
    ax.plot(f[1:], amp[1:], color="0.25", lw=0.8, label="SES (mean of windows)")
    top = amp[1:].max() if amp.size > 1 else 1.0
    for fam, colour in _COLOURS.items():
        f0 = ff[fam]
        for h in range(1, k + 1):
            ax.axvline(h * f0, color=colour, ls=":", lw=0.9, alpha=0.8, label=_NAMES[fam] if h == 1 else None)
    for h in d.harmonics:
        if h["significant"]:
            ax.plot(h["frequency_hz"], top * 1.02, marker="v", color=_COLOURS.get(d.family, "k"), ms=7)
            ax.annotate(
                f"{h['order']}x\n{h['db']:.0f} dB",
                (h["frequency_hz"], top * 1.05),
                ha="center",
                fontsize=7,
                color=_COLOURS.get(d.family, "k"),
            )
    rec = result.recording
    ax.set_xlim(0, f_max)
    ax.set_ylim(0, top * 1.2)
    sp = getattr(d, "speed", None)
    if sp is None:
        ax.set_xlabel("frequency (Hz)")
        speed = f"{rec.speed_rpm:g} rpm"
    else:
        ax.set_xlabel(f"order x the mean shaft frequency {sp['mean_speed_rpm'] / 60:.2f} Hz (Hz)")
        speed = (
            f"order-tracked ({sp['source'].replace('_', ' ')}) {sp['min_speed_rpm']:.0f}-"
            f"{sp['max_speed_rpm']:.0f} rpm"
        )
    ax.set_ylabel("squared envelope amplitude (pre-whitened)")
    ax.set_title(
        f"{rec.recording_id or rec.source_file}: {d.prediction} ({d.rule}); "
        f"band {band[0]:.0f}-{band[1]:.0f} Hz, {speed}, {rec.bearing.name}",
        fontsize=9,
    )
    ax.legend(loc="upper right", fontsize=8)
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p


# ---- simulated signals ------------------------------------------------------------------
def _ses_panel(ax, rd, n_harmonics: int = 5, title: str | None = None):
    """Draw the window-averaged SES of a RecordingDiagnosis on ``ax``."""
    d = rd.diagnosis
    f, amp, band, f_max = diagnosis_ses(rd, n_harmonics)
    ff = d.fault_frequencies_hz
    ax.plot(f[1:], amp[1:], color="0.2", lw=0.8)
    for key in ("bpfo", "bpfi", "two_bsf"):
        for h in range(1, n_harmonics + 1):
            ax.axvline(
                h * ff[key],
                color=_COLOURS[key],
                ls=":",
                lw=0.9,
                alpha=0.8,
                label=_NAMES[key] if h == 1 else None,
            )
    ax.set_xlim(0, f_max)
    ax.set_ylim(0, 1.15 * (amp[1:].max() if amp.size > 1 else 1.0))
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("SES amplitude")
    ax.set_title(title or f"diagnosis: {d.prediction}; band {band[0]:.0f}-{band[1]:.0f} Hz", fontsize=9)
    ax.legend(loc="upper right", fontsize=7)


def plot_simulation(result, path, *, overwrite: bool = False, window_s: float | None = None) -> Path:
    """PNG of a :class:`~frbd_data.physics.simulator.SimulationResult`: time history and SES."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = check_output_path(path, overwrite, "plot", (".png",))
    rec = result.to_recording()
    w = window_s or min(1.0, rec.duration_s())
    from classify.evaluation.evaluate import diagnose_recording

    rd = diagnose_recording(rec, window_s=w)
    md = result.metadata
    fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(10, 6.5), constrained_layout=True)
    t = result.time_s
    keep = t < min(t[-1], 0.2)
    ax0.plot(t[keep], result.acceleration[keep], lw=0.6, color="tab:gray")
    ax0.set_xlabel("time (s)")
    ax0.set_ylabel(f"acceleration ({result.unit})")
    ax0.set_title(
        f"{md['bearing_model']} {md['variant']}, {md['fault_type']}, {md['speed_rpm']:g} rpm, "
        f"{md['load_n']:g} N, fs {result.fs_hz:g} Hz, seed {md['seed']}",
        fontsize=9,
    )
    _ses_panel(ax1, rd)
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p


def plot_envelope_panels(diagnoses, titles, path, *, overwrite: bool = False) -> Path:
    """One PNG with the SES of several recordings stacked (e.g. healthy and faulty)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = check_output_path(path, overwrite, "plot", (".png",))
    fig, axes = plt.subplots(
        len(diagnoses), 1, figsize=(10, 3.2 * len(diagnoses)), constrained_layout=True, squeeze=False
    )
    for ax, rd, title in zip(axes[:, 0], diagnoses, titles, strict=True):
        _ses_panel(ax, rd, title=title)
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p
