"""``frbd reproduce paper``: the paper's results regenerated from the model, each set beside the
paper's number or claim.

Wang et al., *Machines* 2025, 13, 499 (model notes: ``../shared/docs/model-notes.md``). One
function per paper item (:func:`table3`, :func:`cage_speed`, :func:`four_variants`,
:func:`speeds`, :func:`angles`, :func:`radial_load`, :func:`defect_size`, :func:`table4`,
:func:`diagnosis_comparison`) simulates what it needs with :func:`frbd_data.physics.simulator.simulate`
at the paper's defaults (SKF 6203-2RS, 1797 rpm, 50 N, FRBD model with grease, outer- or
inner-race spall H 0.3, L 0.4, r 0.15 mm at the load-zone centre) and returns an :class:`Item`:
its tables, its claims (:class:`Claim`: the paper's statement, frbd's number, whether it holds,
why) and a figure writer. :func:`reproduce_paper` runs them all and writes PNG figures, CSV
tables, ``report.md`` and ``claims.json``.

Nothing is tuned per figure: every simulation uses the simulator's defaults except the paper's
own parameters (speed, load, defect, variant), the same seeds and the same analysis. Envelope
spectra are those of the rule-based diagnoser (:func:`classify.evaluation.diagnose_recording`,
:func:`classify.plotting.diagnosis_ses`: the band the diagnoser selects, pre-whitened squared
envelope spectrum); a line's frequency is the largest bin within +-3 % of the expected frequency,
refined by a parabola through the log amplitudes of the bin and its neighbours.

``quick=True`` runs the same code on 1 s signals with one seed (the full run: 4 s, three seeds
for the RMS/MAX statistics). The CWRU parts (real statistics of Fig. 13, Table 4, the real panel
of Fig. 11, the BPFO harmonics of the outer-race records beside Fig. 6, RMS/MAX against the motor
load beside Fig. 12) are skipped with a note when the CWRU folder is absent; the diagnosis comparison of
Sec. 3.3 reads the ``results.json`` of an existing ``frbd benchmark`` report folder.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from frbd_data.errors import FrbdError

__all__ = [
    "PAPER",
    "Claim",
    "Item",
    "Settings",
    "angles",
    "cage_speed",
    "default_cwru_root",
    "defect_size",
    "diagnosis_comparison",
    "four_variants",
    "radial_load",
    "reproduce_paper",
    "settings_for",
    "speeds",
    "table3",
    "table4",
]

BEARING = "6203-2RS"
#: The paper's numbers used by the claims (Wang et al. 2025).
PAPER = {
    "table3_hz": {"fr": 29.950, "fo": 91.445, "fc": 11.430},
    "cage_hz_range": (11.25, 11.62),
    "bpfo_peaks_hz": {
        "rigid_dry": 94.68,
        "rigid_grease": 93.13,
        "flexible_dry": 92.13,
        "flexible_grease": 91.58,
    },
    "table4_outer": {
        "fr": (27.94, 30.0),
        "fo": (91.58, 91.8),
        "2fo": (181.6, 183.4),
        "3fo": (274.7, 275.2),
        "4fo": (364.8, 366.8),
    },
    "table4_inner": {"fr": (28.99, 30.0), "fi": (152.6, 147.6), "2fi": (296.0, 299.2), "3fi": (447.1, 448.8)},
}
SPEEDS_RPM = (1397.0, 1797.0, 2197.0, 2597.0)
LOADS_N = (50.0, 100.0, 150.0, 200.0)
#: Table 1 defect cases (H, L, r in mm) of the size trend.
SIZES = ((0.3, 0.4, 0.15), (0.4, 0.6, 0.2), (0.5, 0.8, 0.25))
ANGLES_DEG = (0.0, 45.0, 90.0, 135.0, 180.0)
VARIANTS = (("rigid", "dry"), ("rigid", "grease"), ("flexible", "dry"), ("flexible", "grease"))
VARIANT_NAMES = {
    "rigid_dry": "RBD without lubrication",
    "rigid_grease": "RBD with lubrication",
    "flexible_dry": "FRBD without lubrication",
    "flexible_grease": "FRBD with lubrication",
}
#: Search half-width of an envelope line around its expected frequency (fraction).
LINE_TOL = 0.03
#: CWRU fan-end 0.007 in records of Table 4 (6203-2RS, 0 hp, 1797 rpm).
CWRU_TABLE4 = {"outer": 294, "inner": 278}
#: CWRU fan-end outer-race 0.007 in records at 6, 3 and 12 o'clock (0, 90, 180 deg), Fig. 11.
CWRU_ANGLES = {0.0: 294, 90.0: 298, 180.0: 302}
BENCHMARK_HINT = "not run: pass --benchmark DIR (frbd benchmark configs/benchmark_cwru.yaml --report DIR)"
CWRU_MISSING = "skipped: CWRU folder not found (pass --cwru ROOT)"


# ---- data model ------------------------------------------------------------------------
@dataclass(frozen=True)
class Settings:
    """Run settings: signal length ``duration_s`` (also the analysis window), output rate
    ``fs_hz``, the ``seeds`` averaged for the RMS/MAX statistics and the simulator's ``physics``
    preset (``v1`` the default model, ``v2`` every option of simulator v2 on:
    :func:`frbd_data.physics.simulator.model_for`)."""

    quick: bool
    duration_s: float
    fs_hz: float
    seeds: tuple[int, ...]
    physics: str = "v1"

    @property
    def seed(self) -> int:
        return self.seeds[0]


def settings_for(quick: bool, physics: str = "v1") -> Settings:
    """The full run (4 s signals, seeds 0-2) or the quick one (1 s, seed 0), with the simulator's
    ``physics`` preset."""
    from frbd_data.physics.simulator import PHYSICS

    if physics not in PHYSICS:
        raise FrbdError(f"physics must be one of {', '.join(PHYSICS)}, got {physics!r}")
    if quick:
        return Settings(True, 1.0, 12_000.0, (0,), physics)
    return Settings(False, 4.0, 12_000.0, (0, 1, 2), physics)


@dataclass
class Claim:
    """One of the paper's results beside frbd's: ``holds`` says whether frbd reproduces it and
    ``why`` explains a failure (or how it was judged). ``contradicted_by`` is set on a claim that does
    not hold when the paper's own numbers or the real (CWRU) records contradict the claim itself:
    it starts with "the paper's own numbers: " or "the real records: " and gives the measured
    numbers; empty otherwise."""

    claim: str
    paper: str
    frbd: str
    holds: bool
    why: str = ""
    item: str = ""
    contradicted_by: str = ""

    def to_dict(self) -> dict:
        return {
            "claim": self.claim,
            "paper": self.paper,
            "frbd": self.frbd,
            "holds": bool(self.holds),
            "item": self.item,
            "why": self.why,
            "contradicted_by": "" if self.holds else self.contradicted_by,
        }


@dataclass
class Item:
    """One paper item: tables (CSV name -> DataFrame), claims, notes, and ``figures`` (PNG name ->
    writer taking the output path)."""

    key: str
    title: str
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    claims: list[Claim] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    figures: dict[str, Callable[[Path], None]] = field(default_factory=dict)

    def claim(
        self, claim: str, paper: str, frbd: str, holds: bool, why: str = "", contradicted_by: str = ""
    ) -> Claim:
        c = Claim(claim, paper, frbd, bool(holds), why, self.key, contradicted_by)
        self.claims.append(c)
        return c


# ---- shared helpers ----------------------------------------------------------------------
def _sim(
    s: Settings,
    *,
    location: str | None = "outer",
    size=SIZES[0],
    angle_deg: float = 0.0,
    speed_rpm: float = 1797.0,
    load_n: float = 50.0,
    races: str = "flexible",
    lubrication: str = "grease",
    seed: int | None = None,
    outputs: bool = False,
):
    """One simulation at the paper's defaults, changing only the given parameters."""
    from frbd_data.physics.defects import Spall
    from frbd_data.physics.simulator import Operating, model_for, simulate

    d = None if location is None else Spall(location, *size, angle_deg=angle_deg)
    return simulate(
        BEARING,
        Operating(speed_rpm=speed_rpm, load_n=load_n),
        d,
        model_for(s.physics, races, lubrication),
        s.duration_s,
        s.fs_hz,
        s.seed if seed is None else seed,
        outputs=outputs,
    )


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def _max(x: np.ndarray) -> float:
    return float(np.max(np.abs(x)))


def _stats(s: Settings, **kw) -> dict:
    """Mean RMS and MAX (m/s^2) over the seeds, with their standard deviations."""
    r, m = [], []
    for seed in s.seeds:
        x = _sim(s, seed=seed, **kw).acceleration
        r.append(_rms(x))
        m.append(_max(x))
    return {
        "rms_m_s2": float(np.mean(r)),
        "rms_std_m_s2": float(np.std(r)),
        "max_m_s2": float(np.mean(m)),
        "max_std_m_s2": float(np.std(m)),
    }


@dataclass
class Ses:
    """The diagnoser's view of one recording: its window-averaged SES in the selected band."""

    freqs_hz: np.ndarray
    amplitude: np.ndarray
    band_hz: tuple[float, float]
    f_max_hz: float
    prediction: str
    fault_frequencies_hz: dict
    recording: object
    raw_amplitude: np.ndarray

    def line(self, f0_hz: float, tol: float = LINE_TOL) -> dict:
        """The largest line within ``f0_hz`` (1 +- tol): parabolic frequency (Hz), amplitude and
        dB above the median of the SES over +-1 shaft order around it."""
        f, a = self.freqs_hz, self.amplitude
        m = (f >= f0_hz * (1 - tol)) & (f <= f0_hz * (1 + tol))
        idx = np.flatnonzero(m)
        if idx.size == 0:
            nan = float("nan")
            return {"frequency_hz": nan, "amplitude": nan, "db": nan, "raw_amplitude": nan}
        k = int(idx[np.argmax(a[idx])])
        freq = float(f[k])
        if 0 < k < f.size - 1 and np.all(a[k - 1 : k + 2] > 0):
            y0, y1, y2 = np.log(a[k - 1 : k + 2])
            den = y0 - 2 * y1 + y2
            if den < 0:
                freq += float(0.5 * (y0 - y2) / den) * float(f[1] - f[0])
        fr = self.fault_frequencies_hz["fr"]
        near = (np.abs(f - f[k]) <= fr) & (np.abs(f - f[k]) > 2.5 * (f[1] - f[0])) & (f > 0)
        floor = float(np.median(a[near])) if near.any() else float("nan")
        db = 20 * math.log10(a[k] / floor) if floor > 0 else float("nan")
        return {
            "frequency_hz": freq,
            "amplitude": float(a[k]),
            "db": float(db),
            "raw_amplitude": float(self.raw_amplitude[k]),
        }


def _ses(recording, window_s: float) -> Ses:
    """Diagnose a recording (rule-based, windows of ``window_s``) and return its SES."""
    from classify.evaluation.evaluate import diagnose_recording, windows_of
    from classify.plotting import averaged_ses, diagnosis_ses

    w = min(window_s, recording.duration_s())
    rd = diagnose_recording(recording, window_s=w)
    f, amp, band, f_max = diagnosis_ses(rd)
    # the squared envelope of the whole band without pre-whitening: one band for every signal, so
    # line amplitudes are comparable between operating points
    whole = (0.0, recording.fs_hz / 2)
    _, raw = averaged_ses(windows_of(recording, w), recording.fs_hz, whole, f_max, prewhiten=False)
    ff = dict(rd.diagnosis.fault_frequencies_hz)
    return Ses(f, amp, band, f_max, rd.prediction, ff, recording, raw)


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path, dpi: int = 100) -> None:
    fig.savefig(path, dpi=dpi)
    _plt().close(fig)


def _ses_axes(ax, ses: Ses, marks: dict[str, float], n: int = 5, title: str = "") -> None:
    f, a = ses.freqs_hz, ses.amplitude
    ax.plot(f[1:], a[1:], color="0.2", lw=0.7)
    colours = ("tab:red", "tab:blue", "tab:green", "tab:purple")
    for (name, f0), c in zip(marks.items(), colours, strict=False):
        for h in range(1, n + 1):
            ax.axvline(h * f0, color=c, ls=":", lw=0.8, alpha=0.8, label=name if h == 1 else None)
    ax.set_xlim(0, min(ses.f_max_hz, (n + 0.5) * max(marks.values())))
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("SES amplitude")
    ax.set_title(title, fontsize=8)
    ax.legend(loc="upper right", fontsize=6)


def _time_axes(ax, x: np.ndarray, fs_hz: float, title: str, span_s: float = 0.2, unit: str = "m/s$^2$"):
    n = min(x.size, int(span_s * fs_hz))
    ax.plot(np.arange(n) / fs_hz, x[:n], lw=0.5, color="tab:gray")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"acceleration ({unit})")
    ax.set_title(title, fontsize=8)


def _fmt(v: float, nd: int = 3) -> str:
    return "n/a" if v is None or not np.isfinite(v) else f"{v:.{nd}g}"


def _increasing(v) -> bool:
    return bool(np.all(np.diff(np.asarray(v, dtype=float)) > 0))


# ---- Table 3 -------------------------------------------------------------------------------
def table3(s: Settings) -> Item:
    """Table 3: the characteristic frequencies of the 6203-2RS at 1797 rpm against the paper."""
    from frbd_data.bearings import catalogue

    f = catalogue(BEARING).frequencies(1797.0)
    ours = {"fr": f.fr_hz, "fo": f.bpfo_hz, "fc": f.ftf_hz}
    names = {"fr": "shaft frequency fr", "fo": "BPFO fo", "fc": "cage frequency fc (FTF)"}
    rows = [
        {
            "frequency": names[k],
            "paper_hz": PAPER["table3_hz"][k],
            "frbd_hz": ours[k],
            "error_pct": 100 * (ours[k] / PAPER["table3_hz"][k] - 1),
        }
        for k in ("fr", "fo", "fc")
    ]
    rows += [
        {"frequency": "BPFI fi", "paper_hz": float("nan"), "frbd_hz": f.bpfi_hz, "error_pct": float("nan")},
        {"frequency": "BSF", "paper_hz": float("nan"), "frbd_hz": f.bsf_hz, "error_pct": float("nan")},
    ]
    df = pd.DataFrame(rows)
    it = Item(
        "table3", "Table 3: characteristic frequencies (6203-2RS, 1797 rpm)", {"table3_frequencies": df}
    )
    worst = float(np.nanmax(np.abs(df["error_pct"])))
    it.claim(
        "Table 3: fr, fo and fc at 1797 rpm",
        "fr 29.950, fo 91.445, fc 11.430 Hz",
        f"fr {f.fr_hz:.3f}, fo {f.bpfo_hz:.3f}, fc {f.ftf_hz:.3f} Hz (largest difference {worst:.4f} %)",
        worst < 0.01,
        "judged to the paper's printed digits (difference below 0.01 %); fo from the Table 2 geometry is "
        "91.443 Hz, the paper rounds to 91.445",
    )
    return it


# ---- Fig. 7: cage speed ---------------------------------------------------------------------
def cage_speed(s: Settings) -> Item:
    """Fig. 7: the simulated cage speed of the FRBD model with grease against theory."""
    r = _sim(s, outputs=True)
    cage_hz = np.asarray(r.cage_speed_rad_s) / (2 * math.pi)
    theory = r.metadata["ftf_hz"]
    mean_err = 100 * (cage_hz.mean() / theory - 1)
    std_pct = 100 * np.std(cage_hz / theory)
    lo, hi = float(np.percentile(cage_hz, 0.5)), float(np.percentile(cage_hz, 99.5))
    df = pd.DataFrame(
        [
            {
                "theory_hz": theory,
                "mean_hz": float(cage_hz.mean()),
                "p0.5_hz": lo,
                "p99.5_hz": hi,
                "mean_error_pct": mean_err,
                "std_pct": std_pct,
            }
        ]
    )
    it = Item("fig7", "Fig. 7: cage speed against theory", {"fig7_cage_speed": df})
    plo, phi = PAPER["cage_hz_range"]
    it.claim(
        "Fig. 7: the simulated cage speed fluctuates about theory with error below 1 %",
        f"theory 11.4, simulation {plo}-{phi} (printed as rad/s, the cage frequency in Hz), error < 1 %",
        f"theory {theory:.3f} Hz, mean {cage_hz.mean():.3f} Hz ({mean_err:+.3f} %), 99 % of samples "
        f"in {lo:.2f}-{hi:.2f} Hz, std {std_pct:.2f} %",
        abs(mean_err) < 1 and std_pct < 1,
        "1 % random ball slip (the simulator's default); the paper's '11.4 rad/s' is the cage frequency in "
        "Hz (71.8 rad/s)",
    )
    t = r.time_s

    def fig(path: Path) -> None:
        plt = _plt()
        fig, ax = plt.subplots(figsize=(8, 3.2), constrained_layout=True)
        ax.plot(t, cage_hz, lw=0.6, label="simulated (FRBD with grease)")
        ax.axhline(theory, color="tab:red", ls="--", label=f"theory {theory:.3f} Hz")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("cage speed (Hz)")
        ax.set_title("Fig. 7: cage speed, 6203-2RS at 1797 rpm, 50 N", fontsize=9)
        ax.legend(fontsize=8)
        _save(fig, path)

    it.figures["fig7_cage_speed.png"] = fig
    return it


# ---- Fig. 5 and 6: four variants --------------------------------------------------------------
def _decays(amps) -> bool:
    """Steady decay: each harmonic's line below the one before (the test of the Fig. 6 claim)."""
    return bool(np.all(np.diff(np.asarray(amps, dtype=float)) < 0))


def _cwru_harmonics(root: Path, window_s: float) -> pd.DataFrame:
    """The 1x-5x BPFO lines of every CWRU 12 kHz outer-race record in ``root`` (both ends, every
    position and motor load), each on the sensor of its faulty bearing, measured as in the Fig. 6
    claim (the squared envelope of the whole band, windows of ``window_s``): one row per file."""
    from frbd_data.recordings.loaders import cwru_table, load_cwru

    t = cwru_table()
    sel = t[(t.fs_hz == 12000) & (t.fault_type == "outer") & t.fault_end.isin(["DE", "FE"])]
    rows = []
    for num, row in sel.iterrows():
        p = _cwru_file(root, int(num))
        if p is None:
            continue
        e = _ses(load_cwru(p, row.fault_end), window_s)
        bpfo = e.fault_frequencies_hz["bpfo"]
        amps = [e.line(h * bpfo)["raw_amplitude"] for h in range(1, 6)]
        rows.append(
            {
                "file": f"{num}.mat",
                "label": row.label,
                "fault_end": row.fault_end,
                "load_hp": row.load_hp,
                **{f"h{h}_amplitude_m2_s4": amps[h - 1] for h in range(1, 6)},
                "largest_harmonic": int(np.argmax(amps)) + 1,
                "decays": _decays(amps),
            }
        )
    return pd.DataFrame(rows)


def _harmonics_contradicted(real: pd.DataFrame) -> str:
    """The real records contradict the steady decay when fewer than half of them decay steadily."""
    n, k = len(real), int(real["decays"].sum())
    if n == 0 or 2 * k >= n:
        return ""
    ends = ", ".join(
        f"{'drive' if end == 'DE' else 'fan'} end {int(g['decays'].sum())}/{len(g)}"
        for end, g in real.groupby("fault_end")
    )
    first = int((real["largest_harmonic"] == 1).sum())
    return (
        f"the real records: by the same test only {k} of the {n} CWRU 12 kHz outer-race records decay "
        f"steadily from 1x to 5x ({ends}; 1x is the largest line in {first}/{n}); the paper quotes no "
        "harmonic amplitudes"
    )


def four_variants(s: Settings, cwru_root: Path | None = None) -> Item:
    """Fig. 5 and 6: time histories and envelope spectra of the four model variants for the
    outer-race defect at 1797 rpm, with the BPFO peak frequency of each; beside the decay of their
    harmonics, the same measure on the CWRU outer-race records."""
    rows, results, sess = [], {}, {}
    for races, lub in VARIANTS:
        v = f"{races}_{lub}"
        r = _sim(s, races=races, lubrication=lub)
        e = _ses(r.to_recording(recording_id=f"paper/fig5/{v}"), s.duration_s)
        bpfo = e.fault_frequencies_hz["bpfo"]
        lines = [e.line(h * bpfo) for h in range(1, 6)]
        stats = _stats(s, races=races, lubrication=lub)
        rows.append(
            {
                "variant": v,
                "name": VARIANT_NAMES[v],
                **stats,
                "bpfo_peak_hz": lines[0]["frequency_hz"],
                "paper_bpfo_peak_hz": PAPER["bpfo_peaks_hz"][v],
                "theory_bpfo_hz": bpfo,
                **{f"h{h}_db": lines[h - 1]["db"] for h in range(1, 6)},
                **{f"h{h}_amplitude_m2_s4": lines[h - 1]["raw_amplitude"] for h in range(1, 6)},
                "band_lo_hz": e.band_hz[0],
                "band_hi_hz": e.band_hz[1],
                "diagnosis": e.prediction,
            }
        )
        results[v], sess[v] = r, e
    df = pd.DataFrame(rows)
    it = Item("fig5_6", "Fig. 5 and 6: the four model variants, outer-race defect", {"fig5_6_variants": df})
    d = df.set_index("variant")
    mx = d["max_m_s2"]
    order = (
        mx["rigid_dry"] > mx["rigid_grease"]
        and mx["flexible_dry"] > mx["flexible_grease"]
        and mx["rigid_dry"] > mx["flexible_dry"]
        and mx["rigid_grease"] > mx["flexible_grease"]
    )
    it.claim(
        "Fig. 5: impulses weaker with lubrication than without, and with flexible races than rigid",
        "MAX: dry > lubricated, rigid > flexible",
        "MAX " + ", ".join(f"{k} {mx[k]:.0f}" for k in mx.index) + " m/s^2",
        order,
        "" if order else "the ordering of the MAX values differs from the paper",
    )
    peaks = d["bpfo_peak_hz"]
    spread = float(peaks.max() - peaks.min())
    df_hz = 1.0 / s.duration_s
    paper_peaks = PAPER["bpfo_peaks_hz"]
    shift = bool(
        peaks["rigid_dry"] > peaks["rigid_grease"] > peaks["flexible_dry"] > peaks["flexible_grease"]
    )
    it.claim(
        "Fig. 6: the BPFO peak moves towards theory from RBD dry to FRBD with lubrication",
        ", ".join(f"{k} {paper_peaks[k]:.2f}" for k in paper_peaks) + " Hz (theory 91.445)",
        ", ".join(f"{k} {peaks[k]:.2f}" for k in peaks.index) + f" Hz (spread {spread:.2f} Hz, "
        f"resolution {df_hz:.2g} Hz)",
        shift and spread > df_hz,
        _bpfo_shift_why(s, peaks, results),
        "the paper's own numbers: " + _bpfo_shift_paper(),
    )
    fg = peaks["flexible_grease"]
    err = 100 * abs(fg / 91.445 - 1)
    fg_slip = results["flexible_grease"].metadata.get("physics_v2", {}).get("cage_steady_slip", 0.0)
    it.claim(
        "Fig. 6: the FRBD model with lubrication peaks within 0.1 % of the theoretical BPFO",
        "91.58 Hz against 91.445 Hz (the paper says within 0.1 %; 91.58 is 0.15 % off)",
        f"{fg:.2f} Hz, {err:.2f} % from 91.445 Hz",
        err < 0.1,
        ""
        if err < 0.1
        else "the peak lies further than 0.1 % from theory"
        + (
            f" (the traction-driven cage of physics {s.physics} slips {100 * fg_slip:.2f} % with grease)"
            if fg_slip > 0
            else ""
        )
        + "; the paper's own 91.58 Hz is 0.15 % from 91.445 Hz, outside the 0.1 % it states",
        f"the paper's own numbers: its peak 91.58 Hz is {100 * (91.58 / 91.445 - 1):.2f} % from its "
        "theoretical 91.445 Hz, outside the 0.1 % it states",
    )
    dbs = d.loc["flexible_grease", [f"h{h}_db" for h in range(1, 6)]].to_numpy(dtype=float)
    visible = int(np.sum(dbs >= 12.0))
    it.claim(
        "Fig. 6: the envelope spectrum shows BPFO and its harmonics up to 5x",
        "1x-5x fo visible, decaying",
        f"FRBD with grease: 1x-5x BPFO at {', '.join(_fmt(x, 2) for x in dbs)} dB above the local floor "
        f"({visible}/5 at >= 12 dB)",
        visible >= 4,
        "a line counts at 12 dB above the median SES over +-1 shaft order (the diagnoser's threshold)",
    )

    amps = d.loc["flexible_grease", [f"h{h}_amplitude_m2_s4" for h in range(1, 6)]].to_numpy(dtype=float)
    decays = _decays(amps)
    real = _cwru_harmonics(cwru_root, s.duration_s) if cwru_root is not None else pd.DataFrame()
    if real.empty:
        it.notes.append(f"The BPFO harmonics of the CWRU outer-race records {CWRU_MISSING}.")
    else:
        it.tables["fig6_cwru_harmonics"] = real
    it.claim(
        "Fig. 6: the BPFO harmonics decay from 1x to 5x",
        "the characteristic frequency attenuates gradually from one to five times",
        "FRBD with grease, squared envelope of the whole band: 1x-5x at "
        + ", ".join(f"{a:.3g}" for a in amps)
        + " (m/s^2)^2",
        decays,
        ""
        if decays
        else f"the lines do not fall monotonically (the largest is {int(np.argmax(amps)) + 1}x, 5x is "
        f"{amps[-1] / amps.max():.0%} of it): the short impulses (pit transit about 0.3 ms) give an envelope "
        "comb that falls off slowly",
        "" if real.empty else _harmonics_contradicted(real),
    )

    def fig5(path: Path) -> None:
        plt = _plt()
        fig, axes = plt.subplots(4, 1, figsize=(9, 8.5), constrained_layout=True, sharex=True)
        for ax, (races, lub) in zip(axes, VARIANTS, strict=True):
            v = f"{races}_{lub}"
            _time_axes(ax, results[v].acceleration, s.fs_hz, f"{VARIANT_NAMES[v]}: MAX {mx[v]:.0f} m/s$^2$")
        fig.suptitle("Fig. 5: outer-race defect H 0.3, L 0.4, r 0.15 mm, 1797 rpm, 50 N", fontsize=9)
        _save(fig, path)

    def fig6(path: Path) -> None:
        plt = _plt()
        fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), constrained_layout=True)
        for ax, (races, lub) in zip(axes.ravel(), VARIANTS, strict=True):
            v = f"{races}_{lub}"
            e = sess[v]
            _ses_axes(
                ax,
                e,
                {"BPFO": e.fault_frequencies_hz["bpfo"]},
                title=f"{VARIANT_NAMES[v]}: BPFO peak {peaks[v]:.2f} Hz (paper {paper_peaks[v]:.2f})",
            )
        fig.suptitle("Fig. 6: envelope spectra of the four variants (theory BPFO 91.443 Hz)", fontsize=9)
        _save(fig, path)

    it.figures["fig5_time_histories.png"] = fig5
    it.figures["fig6_envelope_spectra.png"] = fig6
    return it


def _bpfo_shift_paper() -> str:
    """The paper's own numbers against its Fig. 6 peaks: a peak above the kinematic BPFO needs a cage
    faster than rolling, and the cage speed that each peak implies against the paper's Fig. 7 range."""
    z = 8  # the 6203-2RS's balls
    lo, hi = PAPER["cage_hz_range"]
    need = {k: v / z for k, v in PAPER["bpfo_peaks_hz"].items()}
    outside = [f"{k} {v:.3f} Hz" for k, v in need.items() if not lo <= v <= hi]
    paper_part = (
        f"the paper's four peaks all lie above the kinematic BPFO {91.443:.2f} Hz (by "
        f"{100 * (min(PAPER['bpfo_peaks_hz'].values()) / 91.443 - 1):.2f}-"
        f"{100 * (max(PAPER['bpfo_peaks_hz'].values()) / 91.443 - 1):.2f} %), so the cage would run faster "
        "than pure rolling, which slip cannot give with a turning inner ring; peak / Z gives cages at "
        + ", ".join(outside)
        + f", outside the paper's own Fig. 7 range {lo}-{hi} Hz"
    )
    return paper_part


def _bpfo_shift_why(s: Settings, peaks, results: dict) -> str:
    """Why the four variants' BPFO peaks do not shift as in the paper's Fig. 6, from the paper's own
    numbers (:func:`_bpfo_shift_paper`) and the model's cage."""
    paper_part = _bpfo_shift_paper()
    slip = {k: r.metadata.get("physics_v2", {}).get("cage_steady_slip", 0.0) for k, r in results.items()}
    if any(v > 0 for v in slip.values()):
        model_part = (
            f"the traction-driven cage (physics {s.physics}) predicts the slip "
            + ", ".join(f"{k} {100 * v:.3f} %" for k, v in slip.items())
            + " (BPFO "
            + ", ".join(f"{k} {91.443 * (1 - v):.2f}" for k, v in slip.items())
            + " Hz): dry above grease as in the paper, race flexibility without effect, all below theory "
            f"and within {100 * max(slip.values()) * 91.443 / 100:.2f} Hz of each other"
        )
    else:
        model_part = (
            "the cage runs at the kinematic speed in every variant (slip is random with zero mean), so the "
            "four variants peak at the same BPFO within the frequency resolution; they differ in amplitude, "
            "not in frequency (physics v2 adds a traction-driven cage: docs/physics.md)"
        )
    return model_part + "; " + paper_part


# ---- Fig. 9 and 10: speed ------------------------------------------------------------------------
def speeds(s: Settings) -> Item:
    """Fig. 9 and 10: inner- and outer-race defects at 1397, 1797, 2197 and 2597 rpm."""
    rows, keep = [], {}
    for loc in ("inner", "outer"):
        for rpm in SPEEDS_RPM:
            r = _sim(s, location=loc, speed_rpm=rpm)
            e = _ses(r.to_recording(recording_id=f"paper/fig9_10/{loc}/{rpm:g}"), s.duration_s)
            ff = e.fault_frequencies_hz
            f0 = ff["bpfi"] if loc == "inner" else ff["bpfo"]
            main = e.line(f0)
            row = {
                "location": loc,
                "speed_rpm": rpm,
                **_stats(s, location=loc, speed_rpm=rpm),
                "theory_hz": f0,
                "peak_hz": main["frequency_hz"],
                "peak_amplitude_m2_s4": main["raw_amplitude"],
                "peak_db": main["db"],
                "fr_db": e.line(ff["fr"])["db"],
                "diagnosis": e.prediction,
            }
            if loc == "inner":
                row["sideband_minus_db"] = e.line(f0 - ff["fr"], 0.01)["db"]
                row["sideband_plus_db"] = e.line(f0 + ff["fr"], 0.01)["db"]
            else:
                row["h2_db"] = e.line(2 * f0)["db"]
                row["h3_db"] = e.line(3 * f0)["db"]
            rows.append(row)
            keep[loc, rpm] = (r, e)
    df = pd.DataFrame(rows)
    it = Item(
        "fig9_10", "Fig. 9 and 10: inner- and outer-race defects at four speeds", {"fig9_10_speeds": df}
    )
    inner, outer = df[df.location == "inner"], df[df.location == "outer"]
    track = float(np.max(np.abs(df["peak_hz"] / df["theory_hz"] - 1))) * 100
    it.claim(
        "Fig. 9/10: the fault line (fi, fo) follows the shaft speed at each of the four speeds",
        "fi and fo visible at 1397-2597 rpm",
        f"largest deviation from theory {track:.2f} %; fault line at "
        f"{_fmt(df['peak_db'].min(), 3)}-{_fmt(df['peak_db'].max(), 3)} dB above the floor",
        track < 1.0 and bool((df["peak_db"] >= 12).all()),
        "judged as: within 1 % of theory and >= 12 dB above the local floor at every speed",
    )
    amp = inner["peak_amplitude_m2_s4"].to_numpy()
    it.claim(
        "Fig. 9: the amplitude of fi grows with the speed (inner race)",
        "fi amplitude increases from 1397 to 2597 rpm",
        "fi line of the squared envelope of the whole band (not pre-whitened) "
        + ", ".join(f"{a:.3g}" for a in amp)
        + " at "
        + ", ".join(f"{v:g}" for v in SPEEDS_RPM)
        + " rpm, (m/s^2)^2",
        _increasing(amp),
        "" if _increasing(amp) else "the fi line of the squared envelope is not monotonic in speed",
    )
    sb = inner[["sideband_minus_db", "sideband_plus_db"]].to_numpy(dtype=float)
    it.claim(
        "Fig. 9: fr and the sidebands fi +- fr are visible (inner race)",
        "fr, fi and fi +- k fr visible",
        f"fi +- fr at {np.nanmin(sb):.0f}-{np.nanmax(sb):.0f} dB, fr at "
        f"{_fmt(inner['fr_db'].min(), 2)}-{_fmt(inner['fr_db'].max(), 2)} dB above the floor",
        bool(np.nanmin(sb) >= 6.0),
        "sidebands judged visible at >= 6 dB above the local floor",
    )
    mx = outer["max_m_s2"].to_numpy()
    rms = outer["rms_m_s2"].to_numpy()
    ok = _increasing(mx) and _increasing(rms)
    it.claim(
        "Fig. 10: with the speed the impulses come closer and grow (outer race)",
        "pulse interval shorter, amplitude larger with speed",
        "outer race MAX "
        + ", ".join(f"{v:.0f}" for v in mx)
        + ", RMS "
        + ", ".join(f"{v:.1f}" for v in rms)
        + " m/s^2 at 1397-2597 rpm; interval 1/BPFO "
        + ", ".join(f"{1e3 / v:.1f}" for v in outer["theory_hz"])
        + " ms",
        ok,
        ""
        if ok
        else "RMS or MAX is not monotonic in speed: the trend rises, with a ripple of about +-8 % and a "
        "period of about 200 rpm where the BPFO harmonics sweep through a lightly damped mode of the shaft "
        "on its contacts, which the four speeds sample (docs/physics.md, Known differences); neither the "
        "paper (it quotes no RMS or MAX of Fig. 10) nor the CWRU records (all at 1730-1797 rpm) can "
        "contradict the claim",
    )

    def fig(loc: str, num: int) -> Callable[[Path], None]:
        def write(path: Path) -> None:
            plt = _plt()
            fig, axes = plt.subplots(4, 2, figsize=(11, 9.5), constrained_layout=True)
            for i, rpm in enumerate(SPEEDS_RPM):
                r, e = keep[loc, rpm]
                _time_axes(axes[i, 0], r.acceleration, s.fs_hz, f"{loc} race, {rpm:g} rpm", span_s=0.2)
                ff = e.fault_frequencies_hz
                marks = {"BPFI": ff["bpfi"]} if loc == "inner" else {"BPFO": ff["bpfo"]}
                marks["fr"] = ff["fr"]
                _ses_axes(axes[i, 1], e, marks, n=3, title=f"envelope spectrum, {rpm:g} rpm")
            fig.suptitle(f"Fig. {num}: {loc}-race defect H 0.3, L 0.4, r 0.15 mm, 50 N", fontsize=9)
            _save(fig, path)

        return write

    it.figures["fig9_inner_speeds.png"] = fig("inner", 9)
    it.figures["fig10_outer_speeds.png"] = fig("outer", 10)
    return it


# ---- Fig. 11: defect position ------------------------------------------------------------------
def _cwru_file(root: Path | None, number: int) -> Path | None:
    if root is None:
        return None
    hits = sorted(root.rglob(f"{number}.mat"))
    return hits[0] if hits else None


#: CWRU outer-race positions as angles from the load-zone centre: the only radial load is the
#: rotor's weight, at 6 o'clock (the 12 kHz table's "centered"; Smith & Randall 2015), 3 o'clock
#: orthogonal, 12 o'clock opposite
OR_POSITION_DEG = {"6:00": 0.0, "3:00": 90.0, "12:00": 180.0}


def _falls_away_from_load_zone(values) -> bool:
    """The Fig. 11 test on RMS (or MAX) values ordered by angle from the load-zone centre:
    largest at the centre and non-increasing (within 5 %) away from it."""
    v = np.asarray(values, dtype=float)
    return bool(np.all(np.diff(v) <= 0.05 * v[:-1]) and v[0] == v.max())


def _cwru_position_groups(root: Path) -> pd.DataFrame:
    """Every CWRU 12 kHz outer-race (end, size, motor load) recorded at all three positions, on
    the sensor of the faulty bearing: the RMS at 0, 90 and 180 deg from the load-zone centre and
    whether it passes the simulation's Fig. 11 test (:func:`_falls_away_from_load_zone`)."""
    from classify.features.windowing import as_si
    from frbd_data.recordings.loaders import cwru_table, load_cwru

    t = cwru_table()
    sel = t[(t.fs_hz == 12000) & (t.fault_type == "outer") & t.or_position.isin(list(OR_POSITION_DEG))]
    rms: dict[tuple, dict[float, float]] = {}
    for num, row in sel.iterrows():
        p = _cwru_file(root, int(num))
        if p is None:
            continue
        x = np.asarray(as_si(load_cwru(p, row.fault_end)).signal)
        key = (row.fault_end, float(row.fault_size_in), int(row.load_hp))
        rms.setdefault(key, {})[OR_POSITION_DEG[row.or_position]] = _rms(x)
    rows = []
    for (end, size, load), by_angle in sorted(rms.items()):
        if len(by_angle) < len(OR_POSITION_DEG):
            continue
        v = [by_angle[a] for a in sorted(by_angle)]
        rows.append(
            {
                "fault_end": end,
                "fault_size_in": size,
                "load_hp": load,
                **{f"rms_{a:g}deg_m_s2": x for a, x in zip(sorted(by_angle), v, strict=True)},
                "falls_away": _falls_away_from_load_zone(v),
            }
        )
    return pd.DataFrame(rows)


def angles(s: Settings, cwru_root: Path | None = None) -> Item:
    """Fig. 11: the outer-race defect at several angles from the load-zone centre (0 = centre)."""
    from classify.features.windowing import as_si
    from frbd_data.recordings.loaders import load_cwru

    rows, keep = [], {}
    for a in ANGLES_DEG:
        rows.append({"angle_deg": a, "source": "frbd", **_stats(s, angle_deg=a)})
        keep[a] = _sim(s, angle_deg=a).acceleration
    real = {}
    for a, num in CWRU_ANGLES.items():
        p = _cwru_file(cwru_root, num)
        if p is not None:
            rec = as_si(load_cwru(p, "FE"))
            x = np.asarray(rec.signal)
            real[a] = (x, rec.fs_hz, num)
            rows.append(
                {"angle_deg": a, "source": f"cwru {num}.mat FE", "rms_m_s2": _rms(x), "max_m_s2": _max(x)}
            )
    df = pd.DataFrame(rows)
    it = Item("fig11", "Fig. 11: outer-race defect position relative to the load zone", {"fig11_angles": df})
    sim = df[df.source == "frbd"]
    # non-increasing within 5 % (once the defect leaves the load zone the level is the sensor noise)
    ok = bool(
        _falls_away_from_load_zone(sim["rms_m_s2"])
        and np.all(np.diff(sim["max_m_s2"]) <= 0.05 * sim["max_m_s2"].to_numpy()[:-1])
    )
    groups = _cwru_position_groups(cwru_root) if cwru_root is not None else pd.DataFrame()
    contradicted = ""
    if not groups.empty:
        it.tables["fig11_cwru_positions"] = groups
        n_ok, n = int(groups["falls_away"].sum()), len(groups)
        if 2 * n_ok < n:
            contradicted = (
                f"the real records: of the {n} CWRU 12 kHz outer-race groups (end, size, motor load) "
                "recorded at 6, 3 and 12 o'clock (0, 90 and 180 deg from the load-zone centre), "
                f"{n_ok} pass the same test on RMS (largest at the centre, non-increasing within 5 % "
                "away from it); each position is another seeded bearing"
            )
    it.claim(
        "Fig. 11: the vibration amplitude decreases as the defect moves away from the load zone",
        "largest amplitude with the defect in the load zone, decreasing away from it",
        "RMS "
        + ", ".join(f"{v:.1f}" for v in sim["rms_m_s2"])
        + ", MAX "
        + ", ".join(f"{v:.0f}" for v in sim["max_m_s2"])
        + " m/s^2 at "
        + ", ".join(f"{a:g}" for a in ANGLES_DEG)
        + " deg from the load-zone centre",
        ok,
        "judged as: largest at the load-zone centre and non-increasing (within 5 %) away from it; beyond "
        "about 90 deg the balls carry no load (50 N plus the shaft weight against the clearance) and the "
        "defect is silent"
        if ok
        else "RMS or MAX rises again away from the load zone",
        contradicted_by=contradicted,
    )
    if real:
        rr = df[df.source != "frbd"].sort_values("angle_deg")
        it.notes.append(
            "CWRU fan-end OR007 at 6, 3 and 12 o'clock (0, 90, 180 deg): RMS "
            + ", ".join(f"{v:.2f}" for v in rr["rms_m_s2"])
            + " m/s^2 (the rig's load is gravity only)."
        )
    else:
        it.notes.append(f"CWRU panel {CWRU_MISSING}.")

    def fig(path: Path) -> None:
        plt = _plt()
        n = len(ANGLES_DEG)
        fig, axes = plt.subplots(
            n, 2 if real else 1, figsize=(11 if real else 8, 1.9 * n), constrained_layout=True, squeeze=False
        )
        for i, a in enumerate(ANGLES_DEG):
            _time_axes(
                axes[i, 0],
                keep[a],
                s.fs_hz,
                f"frbd, defect at {a:g} deg from the load-zone centre",
                span_s=0.1,
            )
            if real:
                if a in real:
                    x, fs, num = real[a]
                    _time_axes(axes[i, 1], x, fs, f"CWRU {num}.mat (FE, OR007), {a:g} deg", span_s=0.1)
                else:
                    axes[i, 1].axis("off")
        fig.suptitle("Fig. 11: outer-race defect position, 1797 rpm, 50 N", fontsize=9)
        _save(fig, path)

    it.figures["fig11_angles.png"] = fig
    return it


# ---- Fig. 12: radial load -----------------------------------------------------------------------
def _linear(x, y) -> tuple[float, float, float]:
    """Slope, intercept and R^2 of the least-squares straight line through (x, y)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    slope, icpt = np.polyfit(x, y, 1)
    pred = slope * x + icpt
    return float(slope), float(icpt), float(1 - np.sum((y - pred) ** 2) / np.sum((y - y.mean()) ** 2))


def _cwru_load_stats(root: Path) -> pd.DataFrame:
    """RMS and MAX (m/s^2) of every CWRU 12 kHz inner- and outer-race record in ``root`` on the sensor
    of its faulty bearing, with the record's motor load and speed: one row per file."""
    from classify.features.windowing import as_si
    from frbd_data.recordings.loaders import cwru_table, load_cwru

    t = cwru_table()
    sel = t[(t.fs_hz == 12000) & t.fault_type.isin(["inner", "outer"]) & t.fault_end.isin(["DE", "FE"])]
    rows = []
    for num, row in sel.iterrows():
        p = _cwru_file(root, int(num))
        if p is None:
            continue
        x = np.asarray(as_si(load_cwru(p, row.fault_end)).signal)
        rows.append(
            {
                "file": f"{num}.mat",
                "bearing_id": row.bearing_id,
                "load_hp": row.load_hp,
                "speed_rpm": row.rpm,
                "rms_m_s2": _rms(x),
                "max_m_s2": _max(x),
            }
        )
    return pd.DataFrame(rows)


def _cwru_load_fits(real: pd.DataFrame) -> pd.DataFrame:
    """Per faulty bearing recorded at all four motor loads: the Fig. 12 test (RMS and MAX increase
    with the load and a straight line fits each with R^2 >= 0.95) against the motor load."""
    rows = []
    for bid, g in real.groupby("bearing_id"):
        g = g.sort_values("load_hp")
        if g["load_hp"].nunique() < 4:
            continue
        r2 = {st: _linear(g["load_hp"], g[st])[2] for st in ("rms_m_s2", "max_m_s2")}
        inc = all(_increasing(g[st]) for st in ("rms_m_s2", "max_m_s2"))
        rows.append(
            {
                "bearing_id": bid,
                "rms_r2": r2["rms_m_s2"],
                "max_r2": r2["max_m_s2"],
                "increasing": inc,
                "linear": inc and min(r2.values()) >= 0.95,
            }
        )
    return pd.DataFrame(rows)


def radial_load(s: Settings, cwru_root: Path | None = None) -> Item:
    """Fig. 12: RMS and MAX against radial load (50-200 N), inner against outer race, with linear fits;
    beside them the CWRU records against their motor load (not a radial load: see the claim)."""
    rows = []
    for loc in ("inner", "outer"):
        for f in LOADS_N:
            rows.append({"location": loc, "load_n": f, **_stats(s, location=loc, load_n=f)})
    for f in LOADS_N:
        rows.append({"location": "healthy", "load_n": f, **_stats(s, location=None, load_n=f)})
    df = pd.DataFrame(rows)
    fits = []
    for loc in ("inner", "outer"):
        sub = df[df.location == loc]
        for stat in ("rms_m_s2", "max_m_s2"):
            slope, icpt, r2 = _linear(sub["load_n"], sub[stat])
            fits.append(
                {"location": loc, "statistic": stat, "slope_per_n": slope, "intercept": icpt, "r2": r2}
            )
    fit = pd.DataFrame(fits)
    it = Item(
        "fig12", "Fig. 12: RMS and MAX against radial load", {"fig12_load": df, "fig12_linear_fit": fit}
    )
    inc = all(
        _increasing(df[df.location == loc][st])
        for loc in ("inner", "outer")
        for st in ("rms_m_s2", "max_m_s2")
    )
    r2min = float(fit["r2"].min())
    steps = []
    for loc in ("inner", "outer"):
        y = df[df.location == loc]["rms_m_s2"].to_numpy()
        steps.append((y[3] - y[2]) / (y[1] - y[0]))
    concave = float(np.mean(steps))
    real = _cwru_load_stats(cwru_root) if cwru_root is not None else pd.DataFrame()
    real_fit = _cwru_load_fits(real) if not real.empty else pd.DataFrame()
    if real_fit.empty:
        real_part = ""
        it.notes.append(f"The CWRU records against their motor load {CWRU_MISSING}.")
    else:
        it.tables["fig12_load_cwru_files"] = real
        it.tables["fig12_load_cwru_fit"] = real_fit
        real_part = (
            "; the CWRU records cannot contradict it: their load is the dynamometer's torque on the motor "
            f"(0-3 hp, the speed falling from {real['speed_rpm'].max():.0f} to {real['speed_rpm'].min():.0f} "
            "rpm), which leaves the radial force on the bearing (rotor weight, coupling) about the same; "
            f"against that motor load RMS and MAX rise in {int(real_fit['increasing'].sum())} and linearly "
            f"in {int(real_fit['linear'].sum())} of the {len(real_fit)} faulty bearings recorded at all four "
            "loads"
        )
    it.claim(
        "Fig. 12: RMS and MAX grow with the radial load, linearly",
        "RMS and MAX increase linearly from 50 to 200 N",
        "linear fits R^2 "
        + ", ".join(f"{r.location} {r.statistic[:3].upper()} {r.r2:.3f}" for r in fit.itertuples())
        + ("; monotonic" if inc else "; not monotonic"),
        inc and r2min >= 0.95,
        "judged as: monotonic and a linear fit with R^2 >= 0.95 for each"
        + (
            ""
            if inc and r2min >= 0.95
            else f"; the rise is concave (the step 150->200 N is {concave:.0%} "
            "of the step 50->100 N in RMS on average), monotonic but not linear; probably the "
            "Hertz law (Q ~ delta^1.5 stiffens with load) and the load zone widening over more balls; "
            "the paper quotes no RMS or MAX of Fig. 12" + real_part
        ),
    )
    piv = df.pivot(index="load_n", columns="location")
    above = (piv["rms_m_s2"]["outer"] > piv["rms_m_s2"]["inner"]) & (
        piv["max_m_s2"]["outer"] > piv["max_m_s2"]["inner"]
    )
    it.claim(
        "Fig. 12: at the same load the outer-race defect gives higher RMS and MAX than the inner-race one",
        "outer above inner in most cases; almost equal at small loads",
        f"outer above inner (both RMS and MAX) at {int(above.sum())}/{len(above)} loads; at 50 N RMS outer "
        f"{piv['rms_m_s2']['outer'].iloc[0]:.1f}, inner {piv['rms_m_s2']['inner'].iloc[0]:.1f} m/s^2",
        int(above.sum()) >= len(above) - 1,
        "judged as: outer above inner at all loads but at most one",
    )
    low = bool(
        (
            (piv["rms_m_s2"]["healthy"] < piv["rms_m_s2"][["inner", "outer"]].min(axis=1))
            & (piv["max_m_s2"]["healthy"] < piv["max_m_s2"][["inner", "outer"]].min(axis=1))
        ).all()
    )
    it.claim(
        "Fig. 12: RMS and MAX are smallest for the healthy bearing",
        "normal state lowest",
        f"healthy RMS {piv['rms_m_s2']['healthy'].min():.2f}-{piv['rms_m_s2']['healthy'].max():.2f} m/s^2",
        low,
        "",
    )

    def fig(path: Path) -> None:
        plt = _plt()
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), constrained_layout=True)
        for ax, stat, name in zip(axes, ("rms_m_s2", "max_m_s2"), ("RMS", "MAX"), strict=True):
            for loc, c in (("outer", "tab:red"), ("inner", "tab:blue"), ("healthy", "0.4")):
                sub = df[df.location == loc]
                ax.errorbar(
                    sub["load_n"],
                    sub[stat],
                    yerr=sub[stat.replace("_m_s2", "_std_m_s2")],
                    marker="o",
                    ls="none",
                    color=c,
                    label=loc,
                    capsize=3,
                )
                if loc != "healthy":
                    fr = fit[(fit.location == loc) & (fit.statistic == stat)].iloc[0]
                    xs = np.linspace(LOADS_N[0], LOADS_N[-1], 10)
                    ax.plot(
                        xs,
                        fr.slope_per_n * xs + fr.intercept,
                        color=c,
                        lw=1,
                        label=f"{loc} fit, R$^2$ {fr.r2:.3f}",
                    )
            ax.set_xlabel("radial load (N)")
            ax.set_ylabel(f"{name} (m/s$^2$)")
            ax.set_title(f"Fig. 12: {name} against radial load (FRBD with grease, 1797 rpm)", fontsize=9)
            ax.legend(fontsize=7)
        _save(fig, path)

    it.figures["fig12_load.png"] = fig
    return it


# ---- Fig. 13: defect size ------------------------------------------------------------------------
def _cwru_size_stats(root: Path) -> pd.DataFrame:
    """RMS and MAX (m/s^2) of the CWRU drive-end 12 kHz inner- and outer-race (6 o'clock) records,
    0.007-0.021 in, all motor loads: one row per file."""
    from classify.features.windowing import as_si
    from frbd_data.recordings.loaders import cwru_table, load_cwru

    t = cwru_table()
    sel = t[
        (t.fault_end == "DE")
        & (t.fs_hz == 12000)
        & t.fault_type.isin(["inner", "outer"])
        & t.or_position.isin(["", "6:00"])
        & t.fault_size_in.isin([0.007, 0.014, 0.021])
    ]
    rows = []
    for num, row in sel.iterrows():
        p = _cwru_file(root, int(num))
        if p is None:
            continue
        x = np.asarray(as_si(load_cwru(p, "DE")).signal)
        rows.append(
            {
                "file": f"{num}.mat",
                "location": row.fault_type,
                "fault_size_in": row.fault_size_in,
                "fault_size_mm": row.fault_size_mm,
                "load_hp": row.load_hp,
                "rms_m_s2": _rms(x),
                "max_m_s2": _max(x),
            }
        )
    return pd.DataFrame(rows)


def _real_size_why(increasing: dict, n_inner_below: int, n_sizes: int) -> str:
    parts = []
    bad = [k for k, v in increasing.items() if not v]
    if bad:
        parts.append(
            "the CWRU RMS/MAX do not rise monotonically with the fault size for "
            + " and ".join(bad)
            + " (each size is a different bearing with its own EDM pit, and the 0.021 in faults are "
            "not simply larger versions of the 0.007 in ones)"
        )
    if n_inner_below < n_sizes - 1:
        parts.append(f"inner is below outer at only {n_inner_below}/{n_sizes} sizes")
    return "; ".join(parts)


def defect_size(s: Settings, cwru_root: Path | None = None) -> Item:
    """Fig. 13: RMS and MAX against defect length (0.4, 0.6, 0.8 mm), inner against outer race; beside
    them the same statistics of the CWRU records by fault size."""
    rows = []
    for loc in ("inner", "outer"):
        for h, length, r in SIZES:
            rows.append(
                {
                    "location": loc,
                    "depth_mm": h,
                    "length_mm": length,
                    "edge_radius_mm": r,
                    **_stats(s, location=loc, size=(h, length, r)),
                }
            )
    rows.append(
        {
            "location": "healthy",
            "depth_mm": 0.0,
            "length_mm": 0.0,
            "edge_radius_mm": 0.0,
            **_stats(s, location=None),
        }
    )
    df = pd.DataFrame(rows)
    it = Item("fig13", "Fig. 13: RMS and MAX against defect size", {"fig13_size_sim": df})
    inc = {
        loc: _increasing(df[df.location == loc]["rms_m_s2"])
        and _increasing(df[df.location == loc]["max_m_s2"])
        for loc in ("inner", "outer")
    }
    ends = True
    for loc in ("inner", "outer"):
        sub = df[df.location == loc]
        ends &= bool(
            sub["rms_m_s2"].iloc[-1] > sub["rms_m_s2"].iloc[0]
            and sub["max_m_s2"].iloc[-1] > sub["max_m_s2"].iloc[0]
        )
    desc = (
        "; ".join(
            f"{loc} RMS "
            + ", ".join(f"{v:.1f}" for v in df[df.location == loc]["rms_m_s2"])
            + " MAX "
            + ", ".join(f"{v:.0f}" for v in df[df.location == loc]["max_m_s2"])
            for loc in ("inner", "outer")
        )
        + " m/s^2 at L 0.4, 0.6, 0.8 mm"
    )
    sim_claim = it.claim(
        "Fig. 13: RMS and MAX increase with the defect length (simulation)",
        "RMS and MAX increase continuously from L 0.4 to 0.6 to 0.8 mm",
        desc,
        all(inc.values()),
        ""
        if all(inc.values())
        else (
            "not monotonic: "
            + ("L 0.8 mm is above 0.4 mm, but " if ends else "")
            + "at L 0.6 mm (H 0.4, r 0.2) the levels dip; the ball's exit from and re-entry into the pit "
            "are two events ~L/v apart that interfere through the housing resonance (~3 kHz) in this lumped "
            "model (docs/physics.md, Known differences); balls with radial mass do not remove it: "
            "following the arc edge takes m v^2 / (R_b + r) = 0.38 N, under 1 % of the largest ball load, "
            "and the simulator's balls with mass (ball_mass, measured in docs/physics.md) leave the dip; "
            "the CWRU records do not grow steadily with the fault size either (the Fig. 13c,d claim)"
        ),
    )
    piv = df[df.location != "healthy"].pivot(index="length_mm", columns="location")
    above = (piv["rms_m_s2"]["outer"] > piv["rms_m_s2"]["inner"]) & (
        piv["max_m_s2"]["outer"] > piv["max_m_s2"]["inner"]
    )
    it.claim(
        "Fig. 13: outer-race defects give higher RMS and MAX than inner-race ones of one size (simulation)",
        "outer slightly above inner",
        f"outer above inner (RMS and MAX) at {int(above.sum())}/{len(above)} lengths",
        int(above.sum()) >= len(above) - 1,
        "judged as: at all lengths but at most one",
    )
    real = None
    if cwru_root is not None:
        real = _cwru_size_stats(cwru_root)
        if real.empty:
            real = None
    if real is None:
        it.notes.append(f"Real statistics by fault size {CWRU_MISSING}.")
        it.claim(
            "Fig. 13c,d: the real (CWRU) RMS and MAX increase with the fault size, inner below outer",
            "experiment: both increase with the fault length; inner slightly below outer",
            CWRU_MISSING,
            False,
            "the CWRU recordings are needed",
        )
    else:
        agg = real.groupby(["location", "fault_size_in"], as_index=False).agg(
            fault_size_mm=("fault_size_mm", "first"),
            n_files=("file", "size"),
            rms_m_s2=("rms_m_s2", "mean"),
            rms_std_m_s2=("rms_m_s2", "std"),
            max_m_s2=("max_m_s2", "mean"),
            max_std_m_s2=("max_m_s2", "std"),
        )
        it.tables["fig13_size_cwru_files"] = real
        it.tables["fig13_size_cwru"] = agg
        rinc = {
            loc: _increasing(agg[agg.location == loc]["rms_m_s2"])
            and _increasing(agg[agg.location == loc]["max_m_s2"])
            for loc in ("inner", "outer")
        }
        rp = agg.pivot(index="fault_size_in", columns="location")
        below = int((rp["rms_m_s2"]["inner"] < rp["rms_m_s2"]["outer"]).sum())
        txt = (
            "; ".join(
                f"{loc} RMS "
                + ", ".join(f"{v:.2f}" for v in agg[agg.location == loc]["rms_m_s2"])
                + " MAX "
                + ", ".join(f"{v:.1f}" for v in agg[agg.location == loc]["max_m_s2"])
                for loc in ("inner", "outer")
            )
            + f" m/s^2 at 0.007, 0.014, 0.021 in (DE, 12 kHz, 0-3 hp, "
            f"{len(real)} files); inner RMS below outer at "
        )
        txt += f"{below}/{len(rp)} sizes"
        ok = all(rinc.values()) and below >= len(rp) - 1
        it.claim(
            "Fig. 13c,d: the real (CWRU) RMS and MAX increase with the fault size, inner below outer",
            "experiment: both increase with the fault length; inner slightly below outer",
            txt,
            ok,
            "" if ok else _real_size_why(rinc, below, len(rp)),
            "" if ok else "the real records: " + txt,
        )
        # the simulated trend is contradicted by the records where every location that is not
        # monotone in the simulation is not monotone in the CWRU records either
        failing = [loc for loc, v in inc.items() if not v]
        if failing and not any(rinc[loc] for loc in failing):
            sim_claim.contradicted_by = (
                "the real records: the CWRU RMS and MAX do not increase with the fault size either ("
                + "; ".join(
                    f"{loc} RMS "
                    + ", ".join(f"{v:.2f}" for v in agg[agg.location == loc]["rms_m_s2"])
                    + " MAX "
                    + ", ".join(f"{v:.1f}" for v in agg[agg.location == loc]["max_m_s2"])
                    for loc in failing
                )
                + f" m/s^2 at 0.007, 0.014, 0.021 in, drive end, mean of 0-3 hp, {len(real)} files; the Fig. "
                "13c,d claim); the paper quotes no RMS or MAX of Fig. 13"
            )
        it.notes.append(
            "Real statistics: CWRU drive-end (6205-2RS) 12 kHz records, inner race and outer race at "
            "6 o'clock, the four motor loads of each size (the fan-end has only 0.007 in files)."
        )

    def fig(path: Path) -> None:
        plt = _plt()
        ncol = 2
        nrow = 2 if real is not None else 1
        fig, axes = plt.subplots(nrow, ncol, figsize=(10, 3.6 * nrow), constrained_layout=True, squeeze=False)
        for j, (stat, name) in enumerate((("rms_m_s2", "RMS"), ("max_m_s2", "MAX"))):
            ax = axes[0, j]
            for loc, c, dx in (("outer", "tab:red", 0.008), ("inner", "tab:blue", -0.008)):
                sub = df[df.location == loc]
                ax.errorbar(
                    sub["length_mm"] + dx,
                    sub[stat],
                    yerr=sub[stat.replace("_m_s2", "_std_m_s2")],
                    marker="o",
                    color=c,
                    label=loc,
                    capsize=3,
                )
            h = df[df.location == "healthy"][stat].iloc[0]
            ax.axhline(h, color="0.4", ls="--", label="healthy")
            ax.set_xlabel("defect length L (mm)")
            ax.set_ylabel(f"{name} (m/s$^2$)")
            ax.set_title(f"Fig. 13: {name}, simulation (FRBD with grease, 1797 rpm, 50 N)", fontsize=9)
            ax.legend(fontsize=7)
            if real is not None:
                ax = axes[1, j]
                for loc, c in (("outer", "tab:red"), ("inner", "tab:blue")):
                    sub = agg[agg.location == loc]
                    ax.errorbar(
                        sub["fault_size_mm"],
                        sub[stat],
                        yerr=sub[stat.replace("_m_s2", "_std_m_s2")],
                        marker="s",
                        color=c,
                        label=f"{loc} (CWRU DE)",
                        capsize=3,
                    )
                ax.set_xlabel("fault diameter (mm)")
                ax.set_ylabel(f"{name} (m/s$^2$)")
                ax.set_title(f"Fig. 13: {name}, CWRU drive end by fault size (mean of 0-3 hp)", fontsize=9)
                ax.legend(fontsize=7)
        _save(fig, path)

    it.figures["fig13_size.png"] = fig
    return it


# ---- Table 4 -------------------------------------------------------------------------------------
def table4(s: Settings, cwru_root: Path | None = None) -> Item:
    """Table 4: envelope peaks fr, fo..4fo and fi..3fi of the simulation against the CWRU fan-end
    0.007 in records (outer 294.mat, inner 278.mat), with the error per peak."""
    from frbd_data.recordings.loaders import load_cwru

    it = Item("table4", "Table 4: envelope peaks, simulation against the CWRU experiment")
    files = {loc: _cwru_file(cwru_root, n) for loc, n in CWRU_TABLE4.items()}
    if any(p is None for p in files.values()):
        it.notes.append(f"Table 4 {CWRU_MISSING}.")
        for claim in (
            "Table 4: every envelope peak of the simulation within 7 % of the experiment",
            "Table 4: the simulated fo within 0.3 % of the experiment",
        ):
            it.claim(
                claim, "within 7 % (fo 0.24 %)", CWRU_MISSING, False, "the CWRU fan-end records are needed"
            )
        return it
    rows, keep = [], {}
    for loc, key, peaks in (
        ("outer", "bpfo", PAPER["table4_outer"]),
        ("inner", "bpfi", PAPER["table4_inner"]),
    ):
        rec = load_cwru(files[loc], "FE")
        sim = _sim(s, location=loc, speed_rpm=rec.speed_rpm)
        es = _ses(sim.to_recording(recording_id=f"paper/table4/{loc}"), s.duration_s)
        ex = _ses(rec, s.duration_s)
        keep[loc] = (es, ex, rec)
        sym = "fo" if loc == "outer" else "fi"
        for name, (p_sim, p_exp) in peaks.items():
            k = 1 if name in ("fr", sym) else int(name[0])
            base = "fr" if name == "fr" else key
            ls = es.line(k * es.fault_frequencies_hz[base])
            le = ex.line(k * ex.fault_frequencies_hz[base])
            rows.append(
                {
                    "location": loc,
                    "peak": name,
                    "frbd_sim_hz": ls["frequency_hz"],
                    "cwru_hz": le["frequency_hz"],
                    "error_pct": 100 * abs(ls["frequency_hz"] / le["frequency_hz"] - 1),
                    "frbd_sim_db": ls["db"],
                    "cwru_db": le["db"],
                    "paper_sim_hz": p_sim,
                    "paper_exp_hz": p_exp,
                    "paper_error_pct": 100 * abs(p_sim / p_exp - 1),
                    "cwru_file": files[loc].name,
                    "speed_rpm": rec.speed_rpm,
                }
            )
    df = pd.DataFrame(rows)
    it.tables["table4_peaks"] = df
    worst = df.loc[df["error_pct"].idxmax()]
    missing = [f"{r.location} {r.peak}" for r in df.itertuples() if not r.frbd_sim_db >= 6]
    it.claim(
        "Table 4: every envelope peak of the simulation within 7 % of the experiment",
        "all within 7 % (largest: outer fr 6.87 %)",
        f"largest {worst['error_pct']:.2f} % ({worst['location']} {worst['peak']}); "
        + ", ".join(f"{r.location[0]}:{r.peak} {r.error_pct:.2f} %" for r in df.itertuples())
        + (f"; not a clear line in the simulation: {', '.join(missing)}" if missing else ""),
        bool(df["error_pct"].max() < 7.0) and not missing,
        "simulated at the CWRU record's measured speed; a peak is the largest SES line within +-3 % of "
        "k x the fault frequency in each signal's diagnoser-selected band, and counts only at >= 6 dB above "
        "the local floor"
        + (
            f"; no clear line in the simulation at {', '.join(missing)}: the model's outer-race response has "
            "no shaft-rate modulation (no unbalance or run-out; the outer-race defect does not turn), so "
            "fr is absent from its envelope while the rig's shows it"
            + ("; --physics v2 adds the shaft unbalance that gives it" if s.physics == "v1" else "")
            if missing
            else ""
        ),
    )
    fo = df[(df.location == "outer") & (df.peak == "fo")].iloc[0]
    kin_fo = _kinematic_bpfo(fo["speed_rpm"])
    it.claim(
        "Table 4: the simulated fo within 0.3 % of the experiment",
        "91.58 Hz against 91.8 Hz (0.24 %)",
        f"{fo['frbd_sim_hz']:.2f} Hz against {fo['cwru_hz']:.2f} Hz ({fo['error_pct']:.2f} %)",
        bool(fo["error_pct"] < 0.3),
        ""
        if fo["error_pct"] < 0.3
        else (
            f"the CWRU line lies {100 * (fo['cwru_hz'] / kin_fo - 1):+.2f} % from the kinematic BPFO at the "
            f"record's own speed ({kin_fo:.2f} Hz), the simulation "
            f"{100 * (fo['frbd_sim_hz'] / kin_fo - 1):+.2f} %: a cage that slips (physics v2's traction "
            "cage) can only lower the simulated line"
        ),
    )
    weak = [
        f"{r.location} {r.peak} ({who} {db:.1f} dB)"
        for r in df.itertuples()
        for who, db in (("frbd", r.frbd_sim_db), ("CWRU", r.cwru_db))
        if db < 6
    ]
    if weak:
        it.notes.append(
            "lines less than 6 dB above the local floor (their frequency is the largest bin of the search "
            "range rather than a clear line): " + ", ".join(weak)
        )

    def fig(path: Path) -> None:
        plt = _plt()
        fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), constrained_layout=True)
        for i, loc in enumerate(("outer", "inner")):
            es, ex, rec = keep[loc]
            for j, (e, what) in enumerate(
                ((es, "frbd simulation"), (ex, f"CWRU {Path(rec.source_file).name} FE"))
            ):
                ff = e.fault_frequencies_hz
                marks = {"BPFO": ff["bpfo"]} if loc == "outer" else {"BPFI": ff["bpfi"]}
                marks["fr"] = ff["fr"]
                _ses_axes(
                    axes[i, j],
                    e,
                    marks,
                    n=4,
                    title=f"{loc} race, {what}, band {e.band_hz[0]:.0f}-{e.band_hz[1]:.0f} Hz",
                )
        fig.suptitle(
            "Table 4: envelope spectra, simulation against the CWRU fan-end 0.007 in records", fontsize=9
        )
        _save(fig, path)

    it.figures["table4_envelope_spectra.png"] = fig
    return it


# ---- Sec. 3.3: diagnosis comparison ---------------------------------------------------------------
def _kinematic_bpfo(speed_rpm: float) -> float:
    from frbd_data.bearings import catalogue

    return catalogue(BEARING).frequencies(float(speed_rpm)).bpfo_hz


def _is_neural(name: str) -> bool:
    return str(name).startswith("cnn")


def diagnosis_comparison(benchmark_dir: Path | None = None) -> Item:
    """Sec. 3.3: rule-based and model-based diagnosis against the neural networks, with and without
    lubrication in the training simulations, read from a ``frbd benchmark`` report's ``results.json``.

    Scenario ``sim_to_real`` (classifiers trained on the FRBD-with-grease corpus of the benchmark
    config, ``configs/cwru_rig.yaml`` calibrated to the rig in ``configs/benchmark_cwru.yaml``, tested
    on the CWRU drive-end records) gives rule-based (``rules``) and model-based (the feature models
    trained on simulations: tree, logistic, forest, svm) against the neural networks (``cnn_*``);
    ``ablation_flexible_grease`` against ``ablation_flexible_dry`` (and the rigid pair) gives the
    effect of lubrication in the training simulations.
    """
    it = Item("sec3_3", "Sec. 3.3: rule-based and model-based diagnosis against neural networks")
    c_rules = "Sec. 3.3: the rule-based diagnosis is at least as accurate as the neural networks (CWRU)"
    c_model = (
        "Sec. 3.3: with lubrication in the training simulations, model-based diagnosis is at least as "
        "accurate as the neural networks (CWRU)"
    )
    c_lub = (
        "Sec. 3.3: lubrication in the training simulations (flexible races, the FRBD model) helps the "
        "model-based diagnosis"
    )
    p_nn = "with lubrication the fault recognition accuracy is no less than that of neural network methods"
    p_lub = "the advantage holds especially for the case with lubrication"
    if benchmark_dir is None:
        it.notes.append("The diagnosis comparison is " + BENCHMARK_HINT + ".")
        for c, p in ((c_rules, p_nn), (c_model, p_nn), (c_lub, p_lub)):
            it.claim(c, p, BENCHMARK_HINT, False, "the benchmark was not run")
        return it
    path = Path(benchmark_dir) / "results.json"
    res = json.loads(path.read_text())
    df = pd.DataFrame(res.get("results", []) if isinstance(res, dict) else [])
    if df.empty or not {"scenario", "classifier", "accuracy"} <= set(df.columns):
        raise FrbdError(f"{path}: no 'results' rows with scenario, classifier and accuracy")
    cols = [c for c in ("scenario", "classifier", "accuracy", "macro_f1", "n_test") if c in df.columns]
    keep = df["scenario"].eq("sim_to_real") | df["scenario"].astype(str).str.startswith("ablation_")
    targets = res.get("targets", {}) if isinstance(res, dict) else {}
    primary = [k for k, t in targets.items() if isinstance(t, dict) and t.get("primary")]
    if "target" in df.columns and primary:  # several targets: the claims are about the primary one
        keep &= df["target"].eq(primary[0]) | df["target"].isna()
    it.tables["sec3_3_benchmark"] = df.loc[keep, cols].reset_index(drop=True)
    piv = df[keep].pivot_table(index="scenario", columns="classifier", values="accuracy", aggfunc="first")
    it.tables["sec3_3_accuracy"] = piv.reset_index()
    # the seed spread of each mean (0 where results.json has none: one seed, or the rules)
    std = (
        df[keep].pivot_table(index="scenario", columns="classifier", values="accuracy_std", aggfunc="first")
        if "accuracy_std" in df.columns
        else pd.DataFrame()
    )

    def best(scen: str, kind: str) -> tuple[float, str, float]:
        """Best mean accuracy of 'rules', 'model' (trained non-neural) or 'neural' classifiers, its
        name and its seed std."""
        if scen not in piv.index:
            return float("nan"), "", 0.0
        row = piv.loc[scen].dropna()
        pick = {
            "rules": [c == "rules" for c in row.index],
            "model": [c != "rules" and not _is_neural(c) for c in row.index],
            "neural": [_is_neural(c) for c in row.index],
        }[kind]
        row = row[pick]
        if row.empty:
            return float("nan"), "", 0.0
        name = str(row.idxmax())
        sd = std.at[scen, name] if scen in std.index and name in std.columns else 0.0
        return float(row.max()), name, float(sd) if np.isfinite(sd) else 0.0

    def pm(a: float, sd: float) -> str:
        return _fmt(a) + (f" ± {_fmt(sd)}" if sd else "")

    # A difference counts only where it exceeds the two seed spreads summed (the benchmark's rule,
    # docs/benchmark.md "Seeds"; with one seed, any difference)
    nn, nnn, nsd = best("sim_to_real", "neural")
    for c, kind in ((c_rules, "rules"), (c_model, "model")):
        a, n, sd = best("sim_to_real", kind)
        ok = bool(np.isfinite(a) and np.isfinite(nn) and not nn - a > sd + nsd)
        why = ""
        if not ok:
            why = (
                "scenario sim_to_real or its classifiers are missing from results.json"
                if not (np.isfinite(a) and np.isfinite(nn))
                else "the neural network scores higher on the CWRU records in this benchmark, by more than "
                "the seed spread"
            )
        elif nn > a:
            why = "the neural network's mean is higher, within the seed spread"
        it.claim(
            c,
            p_nn,
            f"sim_to_real: {'rule-based' if kind == 'rules' else 'best model-based'} {n or 'none'} "
            f"{pm(a, sd)}, best neural {nnn or 'none'} {pm(nn, nsd)}",
            ok,
            why,
        )
    pairs = []
    for races in ("flexible", "rigid"):
        g, gn, gs = best(f"ablation_{races}_grease", "model")
        d, dn, ds = best(f"ablation_{races}_dry", "model")
        pairs.append((races, g, gn, gs, d, dn, ds))
    _, g, _, gs, d, _, ds = pairs[0]
    ok2 = bool(np.isfinite(g) and np.isfinite(d) and g - d > gs + ds)
    rg, rd = pairs[1][1], pairs[1][4]
    rigid_note = ""
    if np.isfinite(rg) and np.isfinite(rd) and rd > rg:
        rigid_note = "; with rigid races the dry simulations score higher, so the effect is not general"
    it.claim(
        c_lub,
        p_lub,
        "; ".join(
            f"{r}: grease {pm(gg, ggs)} ({gn}), dry {pm(dd, dds)} ({dn})"
            for r, gg, gn, ggs, dd, dn, dds in pairs
        )
        + " (best model-based accuracy by training variant)",
        ok2,
        (
            rigid_note.lstrip("; ")
            if ok2
            else (
                "the ablation scenarios are missing from results.json"
                if not (np.isfinite(g) and np.isfinite(d))
                else "training on the dry flexible-race simulations scores higher"
                if d >= g
                else "grease scores higher, but not by more than the seed spread"
            )
        ),
    )

    def fig(path: Path) -> None:
        plt = _plt()
        fig, ax = plt.subplots(figsize=(10, 3.8), constrained_layout=True)
        scen = list(piv.index)
        clfs = list(piv.columns)
        w = 0.8 / max(1, len(clfs))
        for k, c in enumerate(clfs):
            ax.bar(np.arange(len(scen)) + k * w, piv[c].to_numpy(dtype=float), w, label=c)
        ax.set_xticks(np.arange(len(scen)) + 0.4 - w / 2, scen, rotation=15, fontsize=8)
        ax.set_ylabel("accuracy per recording (CWRU)")
        ax.set_ylim(0, 1)
        ax.set_title("Sec. 3.3: accuracy on the CWRU drive-end records (frbd benchmark)", fontsize=9)
        ax.legend(fontsize=7, ncol=4)
        _save(fig, path)

    it.figures["sec3_3_benchmark.png"] = fig
    return it


# ---- the whole run -----------------------------------------------------------------------------
def default_cwru_root() -> Path | None:
    """``../shared/data/cwru`` relative to the working directory, when it exists."""
    p = Path("..") / "shared" / "data" / "cwru"
    return p if p.is_dir() else None


def _check_out_dir(out_dir: Path, overwrite: bool) -> None:
    if out_dir.exists() and not out_dir.is_dir():
        raise FrbdError(f"output '{out_dir}' exists and is not a folder")
    if out_dir.is_dir() and any(out_dir.iterdir()) and not overwrite:
        raise FrbdError(f"output folder '{out_dir}' is not empty; not overwritten (pass --overwrite)")


def _report(
    items: list[Item],
    s: Settings,
    elapsed_s: float,
    cwru_root: Path | None,
    benchmark_dir: Path | None,
    figures: dict[str, list[str]],
) -> str:
    claims = [c for it in items for c in it.claims]
    n_ok = sum(c.holds for c in claims)
    n_con = sum(bool(not c.holds and c.contradicted_by) for c in claims)
    lines = [
        "# frbd reproduction of Wang et al. (Machines 2025, 13, 499)",
        "",
        f"Mode: {'quick' if s.quick else 'full'} ({s.duration_s:g} s signals at {s.fs_hz:g} Hz, seeds "
        f"{', '.join(map(str, s.seeds))}), simulator physics {s.physics}; {elapsed_s:.0f} s on this machine. "
        "SKF 6203-2RS, FRBD model with "
        "grease, 1797 rpm, 50 N, spall H 0.3, L 0.4, r 0.15 mm at the load-zone centre unless stated; "
        "simulator defaults otherwise, nothing tuned per figure.",
        f"CWRU data: {cwru_root if cwru_root else 'not found (real-data parts skipped)'}. "
        f"Benchmark: {benchmark_dir if benchmark_dir else 'not given'}.",
        "",
        f"**{n_ok} of {len(claims)} claims hold**; of the {len(claims) - n_ok} that do not, {n_con} are "
        'contradicted by the paper\'s own numbers or the real records ("Contradicted by" below).',
        "",
        "| claim | paper | frbd | holds |",
        "|---|---|---|---|",
    ]
    for c in claims:
        lines.append(f"| {c.claim} | {c.paper} | {c.frbd} | {'yes' if c.holds else '**no**'} |")
    for it in items:
        lines += ["", f"## {it.title}", ""]
        for c in it.claims:
            verdict = "holds" if c.holds else "does not hold"
            lines.append(
                f"* **{c.claim}** — {verdict}. Paper: {c.paper}. frbd: {c.frbd}."
                + (f" {'Why' if not c.holds else 'How judged'}: {c.why}." if c.why else "")
                + (f" Contradicted by {c.contradicted_by}." if not c.holds and c.contradicted_by else "")
            )
        for n in it.notes:
            lines.append(f"* Note: {n}")
        for name in it.tables:
            lines.append(f"* Table: [`{name}.csv`]({name}.csv)")
        for png in figures.get(it.key, []):
            lines += ["", f"![{png}]({png})"]
    return "\n".join(lines) + "\n"


def reproduce_paper(
    out_dir,
    quick: bool = False,
    cwru_root=None,
    progress: bool = True,
    *,
    benchmark_dir=None,
    overwrite: bool = False,
    physics: str = "v1",
) -> dict:
    """Regenerate the paper's results and write them to ``out_dir``.

    Parameters
    ----------
    out_dir : str or Path
        Output folder (created; an existing non-empty folder is refused unless ``overwrite``).
    quick : bool
        1 s signals and one seed instead of 4 s and three seeds.
    cwru_root : str or Path, optional
        The CWRU folder; default ``../shared/data/cwru`` when it exists, else the real-data parts
        are skipped with a note.
    progress : bool
        Print one line per item on stderr.
    benchmark_dir : str or Path, optional
        A ``frbd benchmark`` report folder holding ``results.json`` (Sec. 3.3).
    overwrite : bool
        Write into a non-empty ``out_dir``.
    physics : str
        The simulator's physics preset: ``v1`` (the default model), ``v2`` (multirate stepping,
        shaft unbalance G 6.3, traction-driven cage; :meth:`frbd_data.physics.simulator.ModelOptions.v2`),
        ``v2-kinematic-cage`` (v2 with the kinematic cage) or ``v2-ball-mass`` (v2 with balls with
        mass).

    Returns
    -------
    dict
        ``out_dir``, ``elapsed_s``, ``quick``, ``claims`` (the list written to ``claims.json``),
        ``files`` (every file written), ``n_holds`` and ``n_contradicted`` (claims that do not hold
        and are contradicted by the paper's own numbers or the real records).

    Raises
    ------
    FrbdError
        Non-empty ``out_dir`` without ``overwrite``, a missing ``cwru_root``, a ``benchmark_dir``
        without ``results.json``.
    """
    s = settings_for(quick, physics)
    out = Path(out_dir)
    _check_out_dir(out, overwrite)
    if cwru_root is not None:
        root = Path(cwru_root)
        if not root.is_dir():
            raise FrbdError(f"CWRU folder '{root}' does not exist or is not a folder")
    else:
        root = default_cwru_root()
    bdir = None
    if benchmark_dir is not None:
        bdir = Path(benchmark_dir)
        if not (bdir / "results.json").is_file():
            raise FrbdError(
                f"benchmark folder '{bdir}' has no results.json (run frbd benchmark ... --report DIR)"
            )
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    steps: list[tuple[str, Callable[[], Item]]] = [
        ("Table 3", lambda: table3(s)),
        ("Fig. 7 cage speed", lambda: cage_speed(s)),
        ("Fig. 5/6 four variants", lambda: four_variants(s, root)),
        ("Fig. 9/10 speeds", lambda: speeds(s)),
        ("Fig. 11 defect position", lambda: angles(s, root)),
        ("Fig. 12 radial load", lambda: radial_load(s, root)),
        ("Fig. 13 defect size", lambda: defect_size(s, root)),
        ("Table 4 CWRU peaks", lambda: table4(s, root)),
        ("Sec. 3.3 diagnosis comparison", lambda: diagnosis_comparison(bdir)),
    ]
    items: list[Item] = []
    files: list[str] = []
    figures: dict[str, list[str]] = {}
    for label, fn in steps:
        t = time.perf_counter()
        it = fn()
        items.append(it)
        for name, df in it.tables.items():
            p = out / f"{name}.csv"
            df.to_csv(p, index=False, float_format="%.6g")
            files.append(str(p))
        for png, writer in it.figures.items():
            writer(out / png)
            files.append(str(out / png))
            figures.setdefault(it.key, []).append(png)
        if progress:
            ok = sum(c.holds for c in it.claims)
            print(
                f"frbd reproduce: {label}: {ok}/{len(it.claims)} claims hold "
                f"({time.perf_counter() - t:.1f} s)",
                file=sys.stderr,
                flush=True,
            )
    elapsed = time.perf_counter() - t0
    claims = [c.to_dict() for it in items for c in it.claims]
    (out / "claims.json").write_text(json.dumps(claims, indent=2) + "\n")
    (out / "report.md").write_text(_report(items, s, elapsed, root, bdir, figures))
    files += [str(out / "claims.json"), str(out / "report.md")]
    return {
        "out_dir": str(out),
        "elapsed_s": elapsed,
        "quick": quick,
        "physics": s.physics,
        "claims": claims,
        "files": files,
        "n_holds": sum(c["holds"] for c in claims),
        "n_contradicted": sum(bool(not c["holds"] and c["contradicted_by"]) for c in claims),
    }
