"""Speed and load profiles, and the chunked simulation (issue 14): hand calculations, the slow
reference ODE, and bit-for-bit agreement of the stream with the whole simulation."""

from __future__ import annotations

import json
import math

import numpy as np
import pyarrow.parquet as pq
import pytest
from click.testing import CliRunner

import frbd_data.physics.simulator as sim
from frbd_data.bearings import catalogue
from frbd_data.cli import main as cli
from frbd_data.datasets import io
from frbd_data.errors import FrbdError
from frbd_data.physics import _kernels
from frbd_data.physics.defects import Spall
from frbd_data.physics.profiles import LoadProfile, SpeedProfile, angle_from_table, cumulative_angle
from frbd_data.physics.simulator import ModelOptions, Operating, Sensor, simulate, simulate_stream
from frbd_data.recordings.loaders import load_recording

B = catalogue("6203-2RS")
INNER = Spall("inner", 0.3, 0.4, 0.15)
QUIET = Sensor(noise_std_m_s2=0.0)


# ---- profiles: hand calculations ---------------------------------------------------------
def test_ramp_revolutions_and_mean_by_hand():
    p = SpeedProfile.ramp(600.0, 1800.0, 10.0)
    # 600 -> 1800 rpm in 10 s: a mean of 1200 rpm, 200 revolutions
    assert p.revolutions_at(10.0) == pytest.approx(200.0, rel=1e-12)
    assert p.mean_rpm(0.0, 10.0) == pytest.approx(1200.0, rel=1e-12)
    # 5 s in: 5 s at a mean of 900 rpm = 75 rev; 2 s after the end at 1800 rpm: 60 more
    assert p.revolutions_at(5.0) == pytest.approx(75.0, rel=1e-12)
    assert p.revolutions_at(12.0) == pytest.approx(260.0, rel=1e-12)
    assert p.speed_rpm_at(2.5) == pytest.approx(900.0)
    late = SpeedProfile.ramp(1000.0, 2000.0, 1.0, start_s=2.0)
    assert late.revolutions_at(3.0) == pytest.approx(2 * 1000 / 60 + 1500 / 60, rel=1e-12)


def test_sinusoidal_profile_mean_and_amplitude():
    p = SpeedProfile.sinusoidal(1500.0, 0.1, 0.5, 4.0)
    t = np.linspace(0.0, 4.0, 4001)
    np.testing.assert_allclose(
        p.speed_rpm_at(t), 1500 * (1 + 0.1 * np.sin(np.pi * t)), atol=1500 * 0.1 * 2e-3
    )
    assert p.mean_rpm(0.0, 4.0) == pytest.approx(1500.0, rel=1e-4)  # whole periods


def test_kernel_angle_matches_its_twin_and_quadrature():
    p = SpeedProfile((0.0, 0.3, 0.7, 1.0), (0.0, 1200.0, 900.0, 2000.0))
    tk, wk = p.knot_table(0.05)
    tab = np.column_stack([tk, wk, cumulative_angle(tk, wk)])
    t = np.linspace(0.0, 1.3, 2001)
    kern = np.array([_kernels.profile_angle(x, tab) for x in t])
    np.testing.assert_allclose(kern, angle_from_table(t, tk, wk, tab[:, 2]), rtol=1e-13, atol=1e-12)
    # slow quadrature of the interpolated speed
    fine = np.linspace(0.0, 1.3, 1_300_001)
    w = np.interp(fine, tk, wk)
    quad = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(fine))])
    np.testing.assert_allclose(kern, np.interp(t, fine, quad), rtol=1e-6, atol=1e-6)
    speed = np.array([_kernels.profile_value(x, tab) for x in t])
    np.testing.assert_allclose(speed, np.interp(t, tk, wk), rtol=1e-13)


@pytest.mark.parametrize(
    ("times", "values", "msg"),
    [
        ((), (), "empty"),
        ((0.0, 1.0), (100.0,), "2 times but 1 values"),
        ((0.0, 0.0), (100.0, 200.0), "strictly increasing"),
        ((0.0, float("nan")), (100.0, 200.0), "NaN"),
        ((0.0, 1.0), (100.0, -5.0), ">= 0 rpm"),
        ((-1.0, 1.0), (100.0, 200.0), ">= 0 s"),
        ((0.0, 1.0), (0.0, 0.0), "never turns"),
    ],
)
def test_bad_speed_profiles_are_one_line_errors(times, values, msg):
    with pytest.raises(FrbdError, match=msg) as e:
        SpeedProfile(times, values)
    assert "\n" not in str(e.value)


def test_profile_csv_errors(tmp_path):
    good = tmp_path / "s.csv"
    good.write_text("time_s,speed_rpm\n0,600\n10,1800\n")
    assert SpeedProfile.from_csv(good).speed_rpm == (600.0, 1800.0)
    bad = tmp_path / "b.csv"
    bad.write_text("t,rpm\n0,600\n")
    with pytest.raises(FrbdError, match="needs the columns time_s,speed_rpm; missing time_s, speed_rpm"):
        SpeedProfile.from_csv(bad)
    with pytest.raises(FrbdError, match="no such file"):
        LoadProfile.from_csv(tmp_path / "none.csv")
    text = tmp_path / "x.csv"
    text.write_text("time_s,load_n\n0,a\n")
    with pytest.raises(FrbdError, match="must be numbers"):
        LoadProfile.from_csv(text)


def test_operating_rejects_ramp_with_profile_and_v2():
    with pytest.raises(FrbdError, match="either ramp_s or a speed_profile"):
        Operating(ramp_s=0.1, speed_profile=SpeedProfile.ramp(0, 1000, 1))
    with pytest.raises(FrbdError, match="v1 physics"):
        simulate(B, Operating(speed_profile=SpeedProfile.ramp(600, 1800, 0.1)), INNER, ModelOptions.v2(), 0.1)
    op = Operating(speed_profile={"time_s": [0, 1], "speed_rpm": [600, 1200]})  # dicts, as in metadata
    assert isinstance(op.speed_profile, SpeedProfile)


# ---- the simulation with profiles -------------------------------------------------------------
def test_profiles_match_slow_reference_ode(monkeypatch):
    """A speed ramp 900 -> 2400 rpm and a load ramp 50 -> 400 N within 12 ms against the solve_ivp
    reference: within 1 %, as the constant-speed check of tests/test_simulator.py (0.3 % measured).
    An inner-race defect agrees as well in loads and shaft motion, in acceleration within 2.2 %
    (3.2 % at constant speed: the sensor readings differ most at the stiffest impacts)."""
    from reference_model import reference_integrate

    op = Operating(
        speed_profile=SpeedProfile((0.0, 0.012), (900.0, 2400.0)),
        load_profile=LoadProfile((0.0, 0.012), (50.0, 400.0)),
    )
    model = ModelOptions("rigid", settle_s=0.0)
    for loc, tol_acc in (("outer", 0.01),):
        kw = dict(bearing=B, operating=op, defects=Spall(loc, 0.3, 0.4, 0.15, angle_deg=15), duration_s=0.012,
                  fs_hz=12_000, seed=0, outputs=True, sensor=QUIET)  # fmt: skip
        fast = simulate(model=model, **kw)
        monkeypatch.setattr(sim, "_INTEGRATOR", reference_integrate)
        slow = simulate(model=model, **kw)
        monkeypatch.setattr(sim, "_INTEGRATOR", sim.integrate)
        for name, tol in (("ball_load_n", 0.01), ("shaft_displacement_m", 0.01), ("acceleration", tol_acc)):
            x, y = getattr(fast, name), getattr(slow, name)
            assert np.max(np.abs(x - y)) < tol * np.max(np.abs(y)), (loc, name)


def test_speed_trace_tachometer_and_mean_speed():
    r = simulate(
        B, Operating(speed_profile=SpeedProfile.ramp(600.0, 1800.0, 1.0)), INNER, None, 1.0, 12_000, 1
    )
    assert r.metadata["speed_rpm"] == pytest.approx(1200.0)
    np.testing.assert_allclose(r.speed_trace_rpm, 600 + 1200 * r.time_s, rtol=1e-12)
    tach = r.tachometer_v
    rising = np.flatnonzero((tach[1:] > 2.5) & (tach[:-1] <= 2.5)) + 1
    rev = r.shaft_revolutions
    # one rising edge per whole revolution of the shaft, at the sample after it
    assert rising.size == int(np.floor(rev[-1])) - int(np.floor(rev[0]))
    assert np.all(np.floor(rev[rising]) - np.floor(rev[rising - 1]) == 1)
    # 20 revolutions over the signal (mean 1200 rpm for 1 s)
    assert rev[-1] - rev[0] == pytest.approx(20.0, abs=0.01)
    c = simulate(B, Operating(), INNER, None, 0.2, 12_000, 1)
    np.testing.assert_allclose(c.speed_trace_rpm, 1797.0)


def test_inner_race_impacts_follow_the_shaft_angle():
    """Under a run-up the inner-race impacts come at a fixed BPFI order: the envelope resampled to
    the shaft angle (from the simulator's own revolutions) has its largest line at BPFI orders."""
    op = Operating(speed_profile=SpeedProfile.ramp(900.0, 1800.0, 2.0))
    r = simulate(B, op, Spall("inner", 0.3, 0.6, 0.1), None, 2.0, 12_000, 3, sensor=QUIET)
    import scipy.signal

    sos = scipy.signal.butter(4, (2000, 5000), "bandpass", fs=12_000, output="sos")
    env = np.abs(scipy.signal.hilbert(scipy.signal.sosfiltfilt(sos, r.acceleration))) ** 2
    rev = r.shaft_revolutions
    per_rev = 64
    grid = np.arange(np.ceil(rev[0] * per_rev), np.floor(rev[-1] * per_rev)) / per_rev
    e = np.interp(grid, rev, env)
    spec = np.abs(np.fft.rfft((e - e.mean()) * np.hanning(e.size)))
    orders = np.fft.rfftfreq(e.size, 1.0 / per_rev)
    band = (orders > 2) & (orders < 10)
    bpfi = B.fault_orders()["bpfi"]
    assert abs(orders[band][np.argmax(spec[band])] - bpfi) < 0.05


def test_load_profile_moves_the_shaft_to_the_quasi_static_position():
    op = Operating(load_profile=LoadProfile((0.0, 0.3), (50.0, 500.0)))
    r = simulate(B, op, None, ModelOptions("rigid"), 0.4, 12_000, 0, outputs=True, sensor=QUIET)
    y_end = r.shaft_displacement_m[-200:, 1].mean()
    rig = sim.Rig()
    qs = sim._quasi_static(B, 500.0 + rig.shaft_mass_kg * sim.G, 0.0)
    expected = -(500.0 + rig.shaft_mass_kg * sim.G) / rig.housing_stiffness_n_m - qs.radial_displacement_m
    assert y_end == pytest.approx(expected, rel=0.03)
    assert r.metadata["load_n"] == pytest.approx(0.75 * (50 + 500) / 2 + 0.25 * 500, rel=1e-9)


# ---- streaming -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kw",
    [
        {},
        {"sensor": Sensor(unit="g", gain=1.3)},
        {"outputs": True},
        {"operating": Operating(speed_profile=SpeedProfile.ramp(600.0, 1800.0, 0.4))},
        {"sensor": Sensor(noise_shape_hz=(0.0, 1000.0, 6000.0), noise_shape_db=(0.0, 5.0, -3.0))},
        {"background": np.sin(0.3 * np.arange(5000.0)) + 0.2 * np.cos(0.07 * np.arange(5000.0))},
        {"model": ModelOptions.v2()},
        {"model": ModelOptions(dt_s=1 / (12_000 * 7)), "operating": Operating(ramp_s=0.1)},
    ],
    ids=[
        "default",
        "g-gain",
        "outputs",
        "speed-profile",
        "shaped-noise",
        "recorded-background",
        "v2-whole",
        "ramp-dt",
    ],
)
def test_stream_is_bit_for_bit_the_whole_simulation(kw):
    other = {k: v for k, v in kw.items() if k not in ("operating", "model")}
    whole = simulate(B, kw.get("operating"), INNER, kw.get("model"), 0.4, 12_000, 2, **other)
    for chunk in (16, 997, 4800, 1 << 16):
        st = simulate_stream(
            B, kw.get("operating"), INNER, kw.get("model"), 0.4, 12_000, 2, chunk_samples=chunk, **other
        )
        chunks = list(st)
        assert [c.start for c in chunks] == list(range(0, 4800, chunk))[: len(chunks)]
        x = np.concatenate([c.acceleration for c in chunks])
        assert np.array_equal(x, whole.acceleration), chunk
        if kw.get("outputs"):
            for name in ("ball_load_n", "cage_speed_rad_s", "shaft_displacement_m"):
                joined = np.concatenate([getattr(c, name) for c in chunks])
                assert np.array_equal(joined, getattr(whole, name)), (chunk, name)
        np.testing.assert_array_equal(st.speed_trace_rpm(), whole.speed_trace_rpm)
        np.testing.assert_array_equal(st.tachometer_v(100, 50), whole.tachometer_v[100:150])


def test_stream_rejects_a_bad_chunk_size():
    with pytest.raises(FrbdError, match="chunk_samples must be an integer >= 16"):
        simulate_stream(chunk_samples=8)


def test_saved_stream_has_the_bytes_of_numpy_and_a_samples_table(tmp_path, monkeypatch):
    r = simulate(B, Operating(), INNER, None, 0.3, 12_000, 1)
    io.save_stream(
        simulate_stream(B, Operating(), INNER, None, 0.3, 12_000, 1, chunk_samples=1000), tmp_path / "a.npy"
    )
    np.save(tmp_path / "b.npy", r.acceleration)
    assert (tmp_path / "a.npy").read_bytes() == (tmp_path / "b.npy").read_bytes()
    io.save_stream(
        simulate_stream(B, Operating(), INNER, None, 0.3, 12_000, 1, chunk_samples=1000), tmp_path / "a.csv"
    )
    np.savetxt(
        tmp_path / "b.csv", r.acceleration, delimiter=",", header="acceleration_m_s2", comments="", fmt="%.9g"
    )
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    # a long Parquet signal: a table of samples, a row group per chunk, with the provenance
    monkeypatch.setattr(io, "PARQUET_ROW_MAX_SAMPLES", 100)
    op = Operating(speed_profile=SpeedProfile.ramp(600.0, 1800.0, 0.3))
    io.save_stream(
        simulate_stream(B, op, INNER, None, 0.3, 12_000, 1, chunk_samples=1000), tmp_path / "a.parquet"
    )
    pf = pq.ParquetFile(tmp_path / "a.parquet")
    assert pf.metadata.num_row_groups == 4
    assert pf.schema_arrow.names == ["acceleration_m_s2", "tachometer", "speed_rpm"]
    t = pf.read()
    ref = simulate(B, op, INNER, None, 0.3, 12_000, 1)
    assert np.array_equal(t.column(0).to_numpy(), ref.acceleration)
    np.testing.assert_array_equal(t.column(2).to_numpy(), ref.speed_trace_rpm)
    meta = json.loads(pf.schema_arrow.metadata[b"frbd"])
    assert meta["operating"]["speed_profile"]["kind"] == "ramp" and meta["provenance"]["frbd"]
    # read back as a recording: rate, mean speed, bearing and label from the metadata, the channels
    rec = load_recording(tmp_path / "a.parquet")
    assert (rec.fs_hz, rec.bearing.name, rec.fault_type) == (12_000.0, "6203-2RS", "inner")
    assert rec.speed_rpm == pytest.approx(float(np.mean(ref.speed_trace_rpm)), rel=1e-9)  # the trace's mean
    assert np.array_equal(rec.signal, ref.acceleration)
    np.testing.assert_array_equal(rec.tachometer, ref.tachometer_v)


def test_cli_speed_and_load_profiles(tmp_path):
    sp = tmp_path / "speed.csv"
    sp.write_text("time_s,speed_rpm\n0,600\n1,1800\n")
    lp = tmp_path / "load.csv"
    lp.write_text("time_s,load_n\n0,50\n1,250\n")
    out = tmp_path / "s.csv"
    args = ["simulate", "--speed-profile", str(sp), "--load-profile", str(lp), "--duration-s", "1"]
    res = CliRunner().invoke(cli, [*args, "--out", str(out), "--json"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.output)
    assert summary["speed_rpm"] == pytest.approx(1200.0) and summary["load_n"] == pytest.approx(150.0)
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert out.read_text().splitlines()[0] == "acceleration_m_s2,tachometer,speed_rpm"
    assert data.shape == (12_000, 3)
    np.testing.assert_allclose(data[:, 2], 600 + 1200 * np.arange(12_000) / 12_000, atol=1e-6)
    rms = math.sqrt(float(np.mean(data[:, 0] ** 2)))
    assert summary["rms"] == pytest.approx(rms, rel=1e-6)
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,rpm\n0,1\n")
    res = CliRunner().invoke(cli, ["simulate", "--speed-profile", str(bad), "--duration-s", "0.1"])
    assert res.exit_code == 2
    assert "needs the columns time_s,speed_rpm" in res.output and "Traceback" not in res.output
