"""Order tracking: shaft angle from a tachometer / speed trace / the signal, resampling to angle, and
the rules diagnosing run-ups and fluctuating speeds (classify/features/order_tracking.py)."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
import scipy.fft as sfft
from click.testing import CliRunner

from classify.evaluation.evaluate import diagnose_recording
from classify.features.envelope import band_ses, window_spectra
from classify.features.order_tracking import (
    ShaftAngle,
    angle_from_speed_trace,
    angle_from_tachometer,
    estimate_shaft_angle,
    order_envelope_spectra,
    resample_to_angle,
    rising_edges,
    shaft_angle,
)
from classify.features.windowing import windows_of
from classify.models.rules import EnvelopeRuleClassifier
from frbd_data.bearings import load_bearing
from frbd_data.errors import FrbdError, UnknownNameError
from frbd_data.physics.profiles import SpeedProfile
from frbd_data.physics.synthetic import varying_speed_recording
from frbd_data.recordings import Recording, segment
from frbd_data.recordings.loaders import load_generic

FS = 12_000.0
BEARING = load_bearing("6205-2RS")
RAMP = SpeedProfile.ramp(600.0, 1800.0, 10.0)
FLUCT = SpeedProfile.sinusoidal(1200.0, 0.10, 1.0, 10.0)


def _t(n=120_000):
    return np.arange(n) / FS


def _rec(signal, **kw):
    return Recording(signal=signal, fs_hz=FS, speed_rpm=1200.0, bearing=BEARING, fault_type="unknown", **kw)


# ---- tachometer --------------------------------------------------------------------------------
def test_rising_edge_times_are_interpolated_between_samples_as_by_hand():
    # mid level 2.5 V: from 1 V (sample 2) to 5 V (sample 3) -> 2 + 1.5/4 samples; from 0 to 4 V
    # (samples 8, 9) -> 8 + 2.5/4; the dip to 2 V at sample 5 is above the quarter level 1.25 V: no edge
    x = np.array([0, 0, 1, 5, 5, 2, 5, 0, 0, 4, 5, 5, 0, 0], dtype=float)
    e = rising_edges(x, 1000.0)
    np.testing.assert_allclose(e, [(2 + 1.5 / 4) / 1000.0, (8 + 2.5 / 4) / 1000.0], rtol=0, atol=1e-15)


def test_angle_from_tachometer_is_exact_for_a_linear_run_up():
    rec = varying_speed_recording("normal", RAMP, seed=0)
    a = angle_from_tachometer(rec.tachometer, FS)
    truth = RAMP.revolutions_at(_t())
    assert a.source == "tachometer"
    assert np.abs(a.revolutions - truth).max() < 1e-6  # the spline is exact for a quadratic angle
    lo, hi = a.speed_range_rpm()
    assert abs(lo - 600.0) < 0.1 and abs(hi - 1800.0) < 0.1
    assert a.mean_speed_rpm == pytest.approx(1200.0, rel=1e-4)


def test_angle_from_speed_trace_matches_the_analytic_ramp():
    v = RAMP.speed_rpm_at(_t())
    a = angle_from_speed_trace(v, FS)
    # trapezoids integrate a linear speed exactly: theta = 10 t + t^2 revolutions
    t = _t()
    np.testing.assert_allclose(a.revolutions, 10.0 * t + t * t, rtol=0, atol=1e-9)
    assert a.time_at(np.array([10.0 * 2 + 4.0]))[0] == pytest.approx(2.0, abs=1e-9)


def test_time_at_inverts_the_angle():
    a = angle_from_speed_trace(FLUCT.speed_rpm_at(_t()), FS)
    t = np.array([0.0, 1.234, 5.5, 9.9])
    np.testing.assert_allclose(a.time_at(np.interp(t, _t(), a.revolutions)), t, atol=1e-9)


# ---- resampling ------------------------------------------------------------------------------------
def _line_share(x, k, half=2):
    """Share of the power of ``x`` (mean removed) within +/- half bins of bin k."""
    p = np.abs(np.fft.rfft(x - x.mean())) ** 2
    return p[k - half : k + half + 1].sum() / p.sum()


def test_resampling_a_pure_order_under_a_run_up_gives_one_line_at_that_order():
    order = 7.3
    t = _t()
    x = np.cos(2 * np.pi * order * RAMP.revolutions_at(t))
    rec = _rec(x, speed_trace_rpm=RAMP.speed_rpm_at(t))
    out = resample_to_angle(rec)
    assert out.tachometer is None and out.speed_trace_rpm is None
    assert out.speed_rpm == pytest.approx(1200.0, rel=1e-4)
    assert out.extra["order_tracking"]["source"] == "speed_trace"
    # 10 s at a mean 20 Hz: order 7.3 is 146 Hz, bin 1460 of the 0.1 Hz grid
    k = int(round(order * 20.0 * 10.0))
    assert _line_share(out.signal, k) > 0.95
    assert _line_share(x, k) < 0.01  # without order tracking the tone is smeared over 60-180 Hz


def test_order_envelope_spectrum_of_a_modulated_resonance_is_a_line_at_the_order():
    """(1 + cos(2 pi o theta)) * carrier at 3 kHz under the run-up. Its squared envelope is
    1.5 + 2 cos(2 pi o theta) + 0.5 cos(4 pi o theta): by hand, in the rfft / m normalisation the
    order-o line is 1 against 1.5 at 0 Hz, scalloped by the rectangular window: o = 3.585 is bin
    71.7 of 1 s windows at the mean 20 Hz, 0.3 bin from bin 72, so |E[72]| / |E[0]| =
    (1 / 1.5) sinc(0.3) = 0.572."""
    order = 3.585
    t = _t()
    theta = RAMP.revolutions_at(t)
    x = (1.0 + np.cos(2 * np.pi * order * theta)) * np.cos(2 * np.pi * 3000.0 * t)
    angle = angle_from_speed_trace(RAMP.speed_rpm_at(t), FS)
    n_win, n_lags = 12_000, 400
    Xf = sfft.rfft(x)
    E = order_envelope_spectra(Xf, x.size, FS, angle, (2000.0, 4000.0), n_win, n_lags, max_order=20.0)
    assert E.shape == (10, n_lags)
    ratio = np.abs(E[:, 72]) / np.abs(E[:, 0])
    np.testing.assert_allclose(ratio, np.sinc(0.3) / 1.5, rtol=0.01)
    P = np.abs(E[:, 1:]) ** 2
    share = P[:, 70:73].sum(axis=1) / P.sum(axis=1)  # bins 71-73 of E
    assert (share > 0.85).all()
    # the constant-speed SES of the same windows smears it: bins 71-73 hold a few % at most
    E0 = band_ses(window_spectra(x.reshape(10, n_win)), n_win, 2000, 4000, n_lags)
    P0 = np.abs(E0[:, 1:]) ** 2
    assert (P0[:, 70:73].sum(axis=1) / P0.sum(axis=1) < 0.25).all()


def test_the_cubic_interpolation_of_the_oversampled_envelope_is_accurate():
    """The comment of _ENVELOPE_OVERSAMPLING: a periodic cubic spline at 8 samples per period."""
    from scipy.interpolate import CubicSpline

    n = 800
    t = np.arange(n + 1) / n
    x = np.sin(2 * np.pi * 100 * t)
    x[-1] = x[0]
    s = CubicSpline(t, x, bc_type="periodic")
    tf = np.linspace(0, 1, 20_001)
    assert np.abs(s(tf) - np.sin(2 * np.pi * 100 * tf)).max() < 1.2e-3


# ---- the rules at varying speed ------------------------------------------------------------------
@pytest.mark.parametrize("profile", [RAMP, FLUCT], ids=["run-up", "fluctuation"])
@pytest.mark.parametrize("fault", ["outer", "inner", "rolling_element"])
def test_order_tracked_rules_diagnose_varying_speed_where_constant_speed_fails(profile, fault):
    rec = varying_speed_recording(fault, profile, seed=11, noise_to_impact_rms=2.0)
    ot = diagnose_recording(rec)
    assert ot.prediction == fault
    assert ot.diagnosis.rule == "periodic_family"  # a comb found, not impulsiveness by exclusion
    assert ot.speed["source"] == "tachometer" and ot.speed["order_tracked"]
    const = diagnose_recording(rec, order_tracking="off")
    assert const.speed["source"] == "constant"
    # constant speed: no comb of the fault's family (a ball fault may still be guessed by exclusion)
    assert const.diagnosis.rule != "periodic_family" or const.prediction != fault
    if fault != "rolling_element":
        assert const.prediction != fault


def test_order_tracked_rules_keep_a_healthy_run_up_normal():
    rec = varying_speed_recording("normal", RAMP, seed=5, noise_to_impact_rms=2.0)
    assert diagnose_recording(rec).prediction == "normal"


def test_speed_trace_and_tachometer_give_the_same_diagnosis():
    rec = varying_speed_recording("inner", FLUCT, seed=3, noise_to_impact_rms=2.0)
    a = diagnose_recording(replace(rec, speed_trace_rpm=None))
    b = diagnose_recording(replace(rec, tachometer=None))
    assert a.speed["source"] == "tachometer" and b.speed["source"] == "speed_trace"
    assert a.prediction == b.prediction == "inner"
    assert a.diagnosis.harmonics[0]["frequency_hz"] == pytest.approx(b.diagnosis.harmonics[0]["frequency_hz"])


def test_a_recording_without_speed_information_gives_the_same_bits_as_the_window_rules():
    rec = varying_speed_recording(
        "outer", SpeedProfile.ramp(1750.0, 1800.0, 10.0), seed=2, noise_to_impact_rms=1.5
    )
    plain = replace(rec, tachometer=None, speed_trace_rpm=None)
    X = windows_of(plain, 1.0)
    clf = EnvelopeRuleClassifier(fs_hz=FS, speed_rpm=plain.speed_rpm, bearing=plain.bearing).fit(X)
    direct = clf.diagnose(X).to_dict()
    for r, mode in ((plain, "auto"), (rec, "off")):
        rd = diagnose_recording(r, order_tracking=mode)
        assert json.dumps(rd.diagnosis.to_dict(), sort_keys=True) == json.dumps(direct, sort_keys=True)
        assert rd.analysis.speed is None and "speed" not in rd.diagnosis.to_dict()
    for j, ev in enumerate(clf.analysis_.evidence):
        assert np.array_equal(ev["bpfo"].db, rd.analysis.evidence[j]["bpfo"].db)


def test_estimate_from_the_signal_tracks_the_shaft_line_or_refuses():
    rec = varying_speed_recording("outer", RAMP, seed=7, noise_to_impact_rms=2.0)
    est = estimate_shaft_angle(rec.signal, FS, rec.speed_rpm)
    assert est is not None and est.source == "estimate"
    v = est.speed_rpm()[12_000:-12_000]
    truth = RAMP.speed_rpm_at(_t())[12_000:-12_000]
    assert np.median(np.abs(v / truth - 1)) < 0.02
    plain = replace(rec, tachometer=None, speed_trace_rpm=None)
    rd = diagnose_recording(plain, order_tracking="estimate")
    assert rd.speed["source"] == "estimate" and rd.prediction == "outer"
    # noise only: no shaft line -> no estimate, constant speed, said so
    noise = _rec(np.random.default_rng(0).standard_normal(120_000))
    assert estimate_shaft_angle(noise.signal, FS, 1200.0) is None
    rd = diagnose_recording(noise, order_tracking="estimate")
    assert rd.speed["source"] == "constant" and "not reliable" in rd.speed["note"]


# ---- the Recording fields ------------------------------------------------------------------------
def test_recording_speed_channels_are_cropped_resampled_and_segmented():
    rec = varying_speed_recording("outer", RAMP, seed=1, duration_s=4.0)
    assert rec.has_speed_information
    c = rec.crop(1000, 25_000)
    assert c.tachometer.size == c.speed_trace_rpm.size == c.n_samples == 24_000
    np.testing.assert_array_equal(c.speed_trace_rpm, rec.speed_trace_rpm[1000:25_000])
    r = rec.resample(6000.0)
    assert r.tachometer.size == r.speed_trace_rpm.size == r.n_samples
    t_new = np.arange(r.n_samples) / 6000.0
    np.testing.assert_allclose(
        r.speed_trace_rpm, RAMP.speed_rpm_at(np.minimum(t_new, (rec.n_samples - 1) / FS))
    )
    w = segment(rec, 12_000)
    assert w.X.shape == (4, 12_000)
    assert rec.without_samples().tachometer is None
    assert np.array_equal(rec.in_unit("m/s^2").tachometer, rec.tachometer)


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"tachometer": np.zeros(10)}, "must have the signal's shape"),
        ({"tachometer": np.full(100, np.nan)}, "NaN or infinite"),
        ({"tachometer": np.ones(100)}, "constant"),
        ({"speed_trace_rpm": np.full(100, -5.0)}, ">= 0 rpm"),
        ({"speed_trace_rpm": np.ones((100, 2))}, "must have the signal's shape"),
    ],
)
def test_bad_speed_channels_are_one_line_errors(kw, message):
    with pytest.raises(FrbdError, match=message) as e:
        _rec(np.random.default_rng(0).standard_normal(100), **kw)
    assert "\n" not in str(e.value)


def test_bad_tachometers_and_modes_are_one_line_errors():
    x = np.random.default_rng(0).standard_normal(12_000)
    few = np.zeros(12_000)
    few[100:200] = few[5000:5100] = 5.0  # two pulses
    with pytest.raises(FrbdError, match="2 rising edge") as e:
        shaft_angle(_rec(x, tachometer=few))
    assert "\n" not in str(e.value)
    gap = np.zeros(12_000)
    for s in (0, 1000, 2000, 3000, 6000, 7000, 8000):  # a missing pulse at 4000 and 5000
        gap[s + 10 : s + 300] = 5.0
    with pytest.raises(FrbdError, match="jumps .* missing or extra pulse"):
        angle_from_tachometer(gap, FS)
    with pytest.raises(FrbdError, match="no tachometer"):
        shaft_angle(_rec(x), "tacho")
    with pytest.raises(FrbdError, match="no speed trace"):
        shaft_angle(_rec(x), "trace")
    with pytest.raises(UnknownNameError, match="unknown order-tracking mode"):
        shaft_angle(_rec(x), "sometimes")
    with pytest.raises(FrbdError, match="at or below 0 rpm"):
        angle_from_speed_trace(np.r_[np.full(50, 600.0), np.zeros(50)], FS)
    assert shaft_angle(_rec(x)) is None and shaft_angle(_rec(x, tachometer=few), "off") is None
    assert isinstance(angle_from_speed_trace(np.full(100, 600.0), FS), ShaftAngle)


# ---- files and the CLI ----------------------------------------------------------------------------
def test_load_generic_reads_tachometer_and_speed_columns(tmp_path):
    rec = varying_speed_recording("inner", RAMP, seed=4, duration_s=3.0)
    p = tmp_path / "run.csv"
    pd.DataFrame({"accel": rec.signal, "Tacho": rec.tachometer}).to_csv(p, index=False)
    r = load_generic(p, fs_hz=FS, bearing="6205-2RS")
    assert r.channel == "accel" and r.tachometer is not None and r.speed_trace_rpm is None
    np.testing.assert_allclose(r.tachometer, rec.tachometer)
    assert r.speed_rpm == pytest.approx(60 * RAMP.revolutions_at(3.0) / 3.0, rel=0.02)
    assert r.extra["speed_source"] == "measured"
    q = tmp_path / "run.parquet"
    pd.DataFrame({"accel": rec.signal, "speed_rpm": rec.speed_trace_rpm}).to_parquet(q)
    r = load_generic(q, fs_hz=FS, bearing="6205-2RS")
    assert r.channel == "accel" and r.tachometer is None
    np.testing.assert_allclose(r.speed_trace_rpm, rec.speed_trace_rpm)
    assert r.speed_rpm == pytest.approx(float(np.mean(rec.speed_trace_rpm)))
    # a file without speed columns: the user's speed, nothing else
    p2 = tmp_path / "plain.csv"
    pd.DataFrame({"accel": rec.signal}).to_csv(p2, index=False)
    r = load_generic(p2, fs_hz=FS, bearing="6205-2RS", speed_rpm=1200.0)
    assert not r.has_speed_information and r.extra["speed_source"] == "user"


def test_cli_diagnose_reports_the_speed_source_and_can_turn_order_tracking_off(tmp_path):
    from frbd_data.cli import main

    rec = varying_speed_recording("outer", RAMP, seed=9, noise_to_impact_rms=2.0)
    p = tmp_path / "runup.csv"
    pd.DataFrame({"accel_g": rec.signal, "tachometer": rec.tachometer}).to_csv(p, index=False)
    args = [str(p), "--fs", "12000", "--bearing", "6205-2RS"]
    r = CliRunner().invoke(main, ["diagnose", *args, "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert d["prediction"] == "outer" and d["speed"]["source"] == "tachometer"
    assert d["speed"]["min_speed_rpm"] == pytest.approx(600, abs=1) and "order-tracked" in d["evidence"]
    r = CliRunner().invoke(main, ["diagnose", *args, "--order-tracking", "off"])
    assert r.exit_code == 0 and "speed: constant" in r.output
    assert "diagnosis: outer" not in r.output
    bad = tmp_path / "bad.csv"
    t2 = np.zeros(rec.n_samples)
    t2[100:200] = 5.0
    pd.DataFrame({"accel_g": rec.signal, "tachometer": t2}).to_csv(bad, index=False)
    r = CliRunner().invoke(
        main, ["diagnose", str(bad), "--fs", "12000", "--bearing", "6205-2RS", "--rpm", "1200"]
    )
    assert r.exit_code == 2 and "Traceback" not in r.output
    assert "rising edge" in r.output and len(r.output.strip().splitlines()) == 1
    assert "--order-tracking" in CliRunner().invoke(main, ["diagnose", "--help"]).output


class _RecordingModel:
    """A model that keeps the windows it is given (to see what the feature models receive)."""

    name = "spy"
    classes_ = np.array(["inner", "normal", "outer", "rolling_element"])

    def __init__(self):
        self.seen = []

    def predict_proba(self, w):
        self.seen.append(w)
        return np.tile([0.1, 0.2, 0.6, 0.1], (len(w), 1))


def test_feature_models_get_the_recording_resampled_to_the_shaft_angle():
    from classify.evaluation.evaluate import diagnose_recording_model
    from classify.features.windowing import recording_windows

    rec = varying_speed_recording("outer", RAMP, seed=1, duration_s=4.0)
    m = _RecordingModel()
    rd = diagnose_recording_model(rec, m)
    w = m.seen[-1]
    ref = recording_windows(resample_to_angle(rec), 1.0)
    np.testing.assert_array_equal(w.X, ref.X)
    assert w.meta["speed_rpm"].iloc[0] == pytest.approx(rec.speed_rpm, rel=1e-3)  # the mean speed
    assert rd.speed["source"] == "tachometer" and rd.to_dict()["speed"]["order_tracked"]
    plain = replace(rec, tachometer=None, speed_trace_rpm=None)
    assert resample_to_angle(plain) is plain
    rd = diagnose_recording_model(plain, m)
    np.testing.assert_array_equal(m.seen[-1].X, recording_windows(plain, 1.0).X)
    assert rd.speed["source"] == "constant"
    diagnose_recording_model(rec, m, order_tracking="off")
    np.testing.assert_array_equal(m.seen[-1].X, recording_windows(rec, 1.0).X)


def test_machine_diagnoser_order_tracks_a_sensor_with_a_tachometer():
    from classify.models.machine import MachineDiagnoser
    from frbd_data.recordings.machine import Machine

    rec = varying_speed_recording("inner", FLUCT, seed=6, noise_to_impact_rms=2.0)
    m = Machine((rec,), (True,), "m", "inner", fault_channel=rec.channel)
    md = MachineDiagnoser().diagnose(m)
    assert md.prediction == "inner"
    ev = MachineDiagnoser().sensor_evidence(m)[0].diagnosis
    assert ev.speed["source"] == "tachometer"
    assert MachineDiagnoser(order_tracking="off").diagnose(m).prediction != "inner"


def test_the_plotted_order_tracked_spectrum_has_its_peak_at_the_found_harmonic():
    from classify.plotting import diagnosis_ses

    rec = varying_speed_recording("outer", RAMP, seed=8, noise_to_impact_rms=2.0)
    rd = diagnose_recording(rec)
    f, amp, band, f_max = diagnosis_ses(rd)
    h1 = rd.diagnosis.harmonics[0]["frequency_hz"]  # BPFO at the mean speed, 3.585 x 20 Hz
    assert h1 == pytest.approx(3.585 * 20.0, rel=0.02)
    near = (f > h1 - 10) & (f < h1 + 10)
    assert f[near][np.argmax(amp[near])] == pytest.approx(h1, abs=1.0)
    assert amp[near].max() > 3 * np.median(amp[1:])


@pytest.mark.parametrize("ext", ["csv", "parquet"])
def test_load_generic_reads_the_speed_channels_frbd_simulate_writes(tmp_path, ext):
    from frbd_data.cli import main

    prof = tmp_path / "profile.csv"
    prof.write_text("time_s,speed_rpm\n0,900\n0.3,1200\n")
    out = tmp_path / f"sim.{ext}"
    args = ["simulate", "--bearing", "6205-2RS", "--defect", "outer", "--duration-s", "0.3"]
    r = CliRunner().invoke(main, [*args, "--speed-profile", str(prof), "--out", str(out)])
    assert r.exit_code == 0, r.output
    rec = load_generic(out, fs_hz=FS if ext == "csv" else None, bearing="6205-2RS")
    assert rec.tachometer is not None and rec.speed_trace_rpm is not None
    assert rec.speed_trace_rpm[0] == pytest.approx(900, abs=1) and rec.speed_trace_rpm[-1] == pytest.approx(
        1200, abs=2
    )
    a = shaft_angle(rec)
    assert a.source == "tachometer"
    b = angle_from_speed_trace(rec.speed_trace_rpm, rec.fs_hz)
    # the tachometer's angle and the integrated trace agree to a small part of a revolution
    d = (a.revolutions - a.revolutions.mean()) - (b.revolutions - b.revolutions.mean())
    assert np.abs(d).max() < 0.02


RUNUP_BUILDER = '''
"""A rig recorded during run-ups: acceleration, a tachometer and a speed channel per recording."""
import json
from pathlib import Path

import numpy as np

CHANNELS = {
    "tb": {"sensor_location": "test_bearing", "quantity": "acceleration", "unit": "g", "sensitivity": "none"},
    "tach": {"sensor_location": "motor_shaft", "quantity": "tachometer", "unit": "V", "sensitivity": "none"},
    "spd": {"sensor_location": "motor_shaft", "quantity": "speed", "unit": "rpm", "sensitivity": "none"},
}


def recordings(raw_dir):
    for f in sorted(Path(raw_dir).glob("*.npz")):
        z = np.load(f)
        yield {**json.loads(str(z["info"])), "signals": {c: z[c] for c in CHANNELS}}
'''


def test_a_bearing_datasets_build_with_tachometer_and_speed_signals_is_order_tracked(tmp_path):
    bd = pytest.importorskip("bearing_datasets")
    from test_built_datasets import _private_spec, offline

    from frbd_data.recordings.built import open_built

    raw = tmp_path / "raw"
    raw.mkdir()
    rec = varying_speed_recording("outer", RAMP, seed=12, noise_to_impact_rms=2.0)
    orders = BEARING.fault_orders()
    info = {
        "recording_id": "runup_outer",
        "native_label": "OR_RUNUP",
        "fault_type": "outer",
        "fault_location": "test_bearing",
        "fault_origin": "artificial",
        "fault_size_mm": 0.5,
        "speed_profile": "increasing",  # and no speed_rpm
        "bearing_id": "tb-1",
        "fs": FS,
        "bearing_model": "6205-2RS",
        **{k: float(orders[k]) for k in ("bpfo", "bpfi", "bsf", "ftf")},
    }
    signals = {"tb": rec.signal, "tach": rec.tachometer, "spd": rec.speed_trace_rpm}
    np.savez(raw / "runup_outer.npz", info=np.array(json.dumps(info)), **signals)
    spec = _private_spec(
        tmp_path / "spec", "runup_rig", {"path": str(raw), "include": "*.npz"}, RUNUP_BUILDER
    )
    with offline():
        bd.build(spec, root=tmp_path / "root")
    built = open_built("runup_rig", root=tmp_path / "root")
    r = built.recording("runup_outer/tb")
    assert r.tachometer is not None and r.speed_trace_rpm is not None
    np.testing.assert_allclose(r.speed_trace_rpm, rec.speed_trace_rpm)
    assert r.speed_rpm == pytest.approx(float(np.mean(rec.speed_trace_rpm)))  # no speed_rpm in the build
    assert r.extra["speed_source"] == "measured"
    rd = diagnose_recording(r)
    assert rd.prediction == "outer" and rd.speed["source"] == "tachometer"
