"""The FRBD simulator against the paper's findings, the reference ODE and its own numerics.

All on the paper's SKF 6203-2RS at 1797 rpm and 50 N unless said (issue 2, "What must be shown").
"""

import math

import numpy as np
import pytest
from _ses import floor_near, peak_near, ses
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import frbd_data.physics.simulator as sim
from frbd_data import FrbdError, UnknownNameError, catalogue
from frbd_data.physics.defects import Spall
from frbd_data.physics.simulator import ModelOptions, Operating, Sensor, simulate

B = catalogue("6203-2RS")
F = B.frequencies(1797)
OUTER = Spall("outer", 0.3, 0.4, 0.15)
INNER = Spall("inner", 0.3, 0.4, 0.15)
BALL = Spall("ball", 0.3, 0.4, 0.15)
QUIET = Sensor(noise_std_m_s2=0.0)


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def peak(x):
    return float(np.max(np.abs(x)))


@pytest.fixture(scope="module")
def variants():
    """1 s of the outer-race defect in the four variants, same seed."""
    out = {}
    for races in ("rigid", "flexible"):
        for lub in ("dry", "grease"):
            out[races, lub] = simulate(B, Operating(), OUTER, ModelOptions(races, lub), 1.0, 12_000, seed=3)
    return out


# ---- 1. kinematics ------------------------------------------------------------------------
def test_cage_speed_within_one_percent_of_theory():
    r = simulate(B, Operating(slip=0.01), OUTER, ModelOptions(), 1.0, 12_000, seed=0, outputs=True)
    theory = 2 * math.pi * F.ftf_hz  # rad/s (the paper's "11.4" is this in Hz)
    cage = r.cage_speed_rad_s
    assert abs(cage.mean() / theory - 1) < 1e-3
    # paper Fig. 7: the simulated cage speed fluctuates around theory (11.25-11.62 Hz), error < 1 %
    assert np.std(cage / theory) < 0.01
    assert np.max(np.abs(cage / theory - 1)) < 0.03


def test_ramp_from_rest_reaches_speed():
    r = simulate(B, Operating(ramp_s=0.2), None, ModelOptions(settle_s=0.0), 0.4, 12_000, outputs=True)
    theory = 2 * math.pi * F.ftf_hz
    t = r.time_s
    assert r.cage_speed_rad_s[t < 0.01].mean() < 0.1 * theory
    assert abs(r.cage_speed_rad_s[t > 0.3].mean() / theory - 1) < 0.005


# ---- 2. envelope spectra --------------------------------------------------------------------
def test_outer_race_bpfo_peak_and_harmonics():
    r = simulate(B, Operating(), OUTER, ModelOptions("flexible", "grease"), 2.0, 12_000, seed=1)
    f, s = ses(r.acceleration, r.fs_hz)
    f1, a1 = peak_near(f, s, F.bpfo_hz)
    assert abs(f1 / 91.445 - 1) < 0.005
    for k in (2, 3, 4):
        fk, ak = peak_near(f, s, k * F.bpfo_hz, tol=0.01)
        assert ak > 10 * floor_near(f, s, k * F.bpfo_hz), f"harmonic {k} not visible"


def test_inner_race_bpfi_with_shaft_sidebands():
    r = simulate(B, Operating(), INNER, ModelOptions(), 2.0, 12_000, seed=1)
    f, s = ses(r.acceleration, r.fs_hz)
    fi, ai = peak_near(f, s, F.bpfi_hz, tol=0.01)
    assert abs(fi / F.bpfi_hz - 1) < 0.005
    assert ai > 10 * floor_near(f, s, F.bpfi_hz)
    for sb in (F.bpfi_hz - F.fr_hz, F.bpfi_hz + F.fr_hz):
        fs_, a_ = peak_near(f, s, sb, tol=0.01)
        assert abs(fs_ / sb - 1) < 0.005 and a_ > 5 * floor_near(f, s, sb)


def test_ball_defect_two_bsf():
    r = simulate(B, Operating(), BALL, ModelOptions(), 2.0, 12_000, seed=1)
    f, s = ses(r.acceleration, r.fs_hz)
    fb, ab = peak_near(f, s, F.two_bsf_hz, tol=0.01)
    assert abs(fb / F.two_bsf_hz - 1) < 0.005
    assert ab > 10 * floor_near(f, s, F.two_bsf_hz)


# ---- 3. the paper's orderings -----------------------------------------------------------------
def test_dry_above_lubricated_rigid_above_flexible(variants):
    mx = {k: peak(v.acceleration) for k, v in variants.items()}
    assert mx["rigid", "dry"] > mx["rigid", "grease"]
    assert mx["flexible", "dry"] > mx["flexible", "grease"]
    assert mx["rigid", "dry"] > mx["flexible", "dry"]
    assert mx["rigid", "grease"] > mx["flexible", "grease"]


def test_rms_and_max_rise_with_load_and_length():
    for loc in ("outer", "inner"):
        by_load = [
            simulate(
                B, Operating(load_n=f), Spall(loc, 0.3, 0.4, 0.15), None, 1.0, 12_000, seed=2
            ).acceleration
            for f in (50, 100, 150, 200)
        ]
        r_load = [rms(x) for x in by_load]
        m_load = [peak(x) for x in by_load]
        assert np.all(np.diff(r_load) > 0) and np.all(np.diff(m_load) > 0), (loc, r_load, m_load)
        # paper Fig. 12: about linear in the load
        fit = np.polyfit([50, 100, 150, 200], r_load, 1)
        resid = np.array(r_load) - np.polyval(fit, [50, 100, 150, 200])
        assert np.max(np.abs(resid)) < 0.1 * np.mean(r_load), loc
        # Table 1 cases 0.4 -> 0.8 mm. The middle case (0.6 mm) is not monotonic in this lumped model:
        # the ball's exit from and re-entry into the pit interfere through the housing resonance
        # (README, "Known differences from the paper"); the end points follow the paper.
        small = simulate(B, Operating(), Spall(loc, 0.3, 0.4, 0.15), None, 1.0, 12_000, seed=2).acceleration
        large = simulate(B, Operating(), Spall(loc, 0.5, 0.8, 0.25), None, 1.0, 12_000, seed=2).acceleration
        assert rms(large) > rms(small) and peak(large) > peak(small), loc


def test_outer_above_inner_and_healthy_lowest():
    o = simulate(B, Operating(), OUTER, None, 1.0, 12_000, seed=4).acceleration
    i = simulate(B, Operating(), INNER, None, 1.0, 12_000, seed=4).acceleration
    h = simulate(B, Operating(), None, None, 1.0, 12_000, seed=4).acceleration
    assert rms(o) > rms(i) > rms(h)
    assert peak(o) > peak(i) > peak(h)


# ---- 4. convergence --------------------------------------------------------------------------
@pytest.mark.parametrize("races", ["flexible", "rigid"])
def test_halving_the_step_changes_rms_and_bpfo_by_under_2_percent(races):
    base = simulate(B, Operating(), OUTER, ModelOptions(races), 2.0, 12_000, seed=5, sensor=QUIET)
    dt = base.metadata["dt_s"]
    half = simulate(
        B, Operating(), OUTER, ModelOptions(races, dt_s=dt / 2), 2.0, 12_000, seed=5, sensor=QUIET
    )
    assert half.metadata["dt_s"] == pytest.approx(dt / 2)
    assert abs(rms(half.acceleration) / rms(base.acceleration) - 1) < 0.02
    a0 = peak_near(*ses(base.acceleration, 12_000), F.bpfo_hz)[1]
    a1 = peak_near(*ses(half.acceleration, 12_000), F.bpfo_hz)[1]
    assert abs(a1 / a0 - 1) < 0.02


def test_kernel_matches_slow_reference_ode(monkeypatch):
    from reference_model import reference_integrate

    kw = dict(
        bearing=B, operating=Operating(), defects=Spall("outer", 0.3, 0.4, 0.15, angle_deg=15),
        duration_s=0.012, fs_hz=12_000, seed=0, outputs=True, sensor=QUIET,
    )  # fmt: skip
    for races, tol in (("rigid", 0.01), ("flexible", 0.05)):
        model = ModelOptions(races, settle_s=0.0, max_mode_order=2)
        fast = simulate(model=model, **kw)
        monkeypatch.setattr(sim, "_INTEGRATOR", reference_integrate)
        slow = simulate(model=model, **kw)
        monkeypatch.setattr(sim, "_INTEGRATOR", sim.integrate)
        for name in ("ball_load_n", "shaft_displacement_m", "acceleration"):
            x, y = getattr(fast, name), getattr(slow, name)
            assert np.max(np.abs(x - y)) < tol * np.max(np.abs(y)), (races, name)


def test_deterministic_and_seeded():
    a = simulate(B, Operating(), OUTER, None, 0.2, 12_000, seed=7).acceleration
    b = simulate(B, Operating(), OUTER, None, 0.2, 12_000, seed=7).acceleration
    c = simulate(B, Operating(), OUTER, None, 0.2, 12_000, seed=8).acceleration
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_output_rates_and_units():
    r12 = simulate(B, Operating(), OUTER, None, 0.5, 12_000, seed=1)
    r48 = simulate(B, Operating(), OUTER, None, 0.5, 48_000, seed=1)
    assert r12.acceleration.shape == (6000,) and r48.acceleration.shape == (24_000,)
    g = simulate(B, Operating(), OUTER, None, 0.5, 12_000, seed=1, sensor=Sensor(unit="g"))
    np.testing.assert_allclose(g.acceleration * 9.80665, r12.acceleration, rtol=1e-12, atol=1e-9)
    # the two rates see the same physics in the common band (RMS within 10 %)
    assert rms(r48.acceleration) == pytest.approx(rms(r12.acceleration), rel=0.1)


# ---- 5. random physical parameter sets --------------------------------------------------------
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    bearing=st.sampled_from(["6203-2RS", "6205-2RS", "MFPT-NICE"]),
    speed=st.floats(200, 6000),
    load=st.floats(0, 3000),
    axial=st.sampled_from([0.0, 50.0, 400.0]),
    loc=st.sampled_from([None, "outer", "inner", "ball"]),
    length=st.floats(0.05, 1.5),
    depth=st.floats(0.001, 0.5),
    races=st.sampled_from(["rigid", "flexible"]),
    lub=st.sampled_from(["dry", "grease"]),
    slip=st.floats(0, 0.03),
    angle=st.floats(0, 360),
)
def test_random_parameters_stay_finite_and_bounded(
    bearing, speed, load, axial, loc, length, depth, races, lub, slip, angle
):
    d = None if loc is None else Spall(loc, depth, length, min(0.15, 0.4 * length), angle)
    r = simulate(bearing, Operating(speed, load, axial, slip=slip), d, ModelOptions(races, lub), 0.05, 12_000,
                 seed=0, outputs=True)  # fmt: skip
    assert np.all(np.isfinite(r.acceleration))
    assert peak(r.acceleration) < 1e5  # m/s^2: about 10,000 g
    assert np.all(r.ball_load_n >= 0) and r.ball_load_n.max() < 100 * (load + axial + 100)


# ---- 6. bad input ----------------------------------------------------------------------------
@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: simulate(B, Operating(), Spall("outer", 0.3, 60.0, 0.15)), "longer than half the race"),
        (lambda: simulate(B, Operating(), Spall("inner", 0.3, 36.0, 0.15)), "longer than half the race"),
        (lambda: Operating(speed_rpm=-100), "speed_rpm"),
        (lambda: Operating(load_n=float("nan")), "load_n"),
        (lambda: simulate(B, duration_s=float("nan")), "duration_s"),
        (lambda: simulate(B, fs_hz=0), "fs_hz"),
        (lambda: simulate(B, seed=-1), "seed"),
        (lambda: ModelOptions(races="soft"), "races"),
        (lambda: simulate(B, Operating(load_n=0.0, gravity=False)), "no load"),
    ],
)
def test_bad_input_raises_clear_errors(call, match):
    with pytest.raises(FrbdError, match=match):
        call()


def test_unknown_bearing():
    with pytest.raises(UnknownNameError, match="Did you mean"):
        simulate("6230-2RS")


# ---- 6. ball spin-axis wander, sensor gain and shaped background --------------------------------
def test_ball_wander_gates_the_defect():
    kw = dict(duration_s=0.5, fs_hz=12_000, seed=3, sensor=QUIET)
    fixed = simulate(B, Operating(), BALL, ModelOptions(), **kw).acceleration
    zero = simulate(B, Operating(), BALL, ModelOptions(ball_wander=0.0), **kw).acceleration
    off = simulate(B, Operating(), BALL, ModelOptions(ball_wander=1.0), **kw).acceleration
    healthy = simulate(B, Operating(), None, ModelOptions(), **kw).acceleration
    half = simulate(B, Operating(), BALL, ModelOptions(ball_wander=0.6), **kw).acceleration
    assert np.array_equal(fixed, zero)  # the default is the paper's fixed spin axis, bit for bit
    assert np.array_equal(off, healthy)  # always off the track: no defect contact at all
    # wandering: fewer impacts (lower RMS) and a weaker 2xBSF line than the fixed axis
    assert rms(healthy) < rms(half) < rms(fixed)
    f2 = 2 * F.bsf_hz
    assert peak_near(*ses(half, 12_000), f2)[1] < 0.8 * peak_near(*ses(fixed, 12_000), f2)[1]
    # other defects ignore it
    o1 = simulate(B, Operating(), OUTER, ModelOptions(ball_wander=0.7), **kw).acceleration
    o0 = simulate(B, Operating(), OUTER, ModelOptions(), **kw).acceleration
    assert np.array_equal(o0, o1)
    with pytest.raises(FrbdError, match="ball_wander"):
        ModelOptions(ball_wander=1.5)


def test_ball_spin_slip_smears_the_2xbsf_family():
    kw = dict(duration_s=1.0, fs_hz=12_000, seed=1, sensor=QUIET)
    fixed = simulate(B, Operating(), BALL, ModelOptions(), **kw).acceleration
    zero = simulate(B, Operating(), BALL, ModelOptions(ball_spin_slip=0.0), **kw).acceleration
    slipping = simulate(B, Operating(), BALL, ModelOptions(ball_spin_slip=0.3), **kw).acceleration
    assert np.array_equal(fixed, zero)
    # the impacts keep their energy, their 2xBSF periodicity is gone
    assert rms(slipping) == pytest.approx(rms(fixed), rel=0.3)
    f2 = 2 * F.bsf_hz
    assert peak_near(*ses(slipping, 12_000), f2)[1] < 0.7 * peak_near(*ses(fixed, 12_000), f2)[1]
    o = simulate(B, Operating(), OUTER, ModelOptions(ball_spin_slip=0.3), **kw).acceleration
    assert np.array_equal(o, simulate(B, Operating(), OUTER, ModelOptions(), **kw).acceleration)


def test_kernel_matches_reference_with_wandering_ball(monkeypatch):
    from reference_model import reference_integrate

    kw = dict(
        bearing=B, operating=Operating(), defects=Spall("ball", 0.3, 0.4, 0.15, angle_deg=170),
        duration_s=0.02, fs_hz=12_000, seed=2, outputs=True, sensor=QUIET,
    )  # fmt: skip
    model = ModelOptions("rigid", settle_s=0.0, ball_wander=0.5, ball_spin_slip=0.3)
    fast = simulate(model=model, **kw)
    monkeypatch.setattr(sim, "_INTEGRATOR", reference_integrate)
    slow = simulate(model=model, **kw)
    monkeypatch.setattr(sim, "_INTEGRATOR", sim.integrate)
    x, y = fast.ball_load_n, slow.ball_load_n
    assert np.max(np.abs(x - y)) < 0.01 * np.max(np.abs(y))


def test_sensor_gain_and_shaped_noise():
    kw = dict(duration_s=0.5, fs_hz=12_000, seed=4)
    base = simulate(B, Operating(), OUTER, None, sensor=QUIET, **kw).acceleration
    quiet_half = Sensor(noise_std_m_s2=0.0, gain=0.5)
    half = simulate(B, Operating(), OUTER, None, sensor=quiet_half, **kw).acceleration
    np.testing.assert_allclose(half, 0.5 * base, rtol=1e-12, atol=1e-12)
    # noise of the asked RMS whose spectrum follows the shape: +20 dB at 3 kHz, -20 dB elsewhere
    shape = Sensor(
        noise_std_m_s2=1.0, noise_shape_hz=(0, 2500, 3000, 3500, 6000), noise_shape_db=(-20, -20, 0, -20, -20)
    )
    x = simulate(B, Operating(), None, None, sensor=shape, **kw).acceleration
    assert rms(x) == pytest.approx(1.0, rel=0.05)
    spec = np.abs(np.fft.rfft(x)) ** 2
    f = np.fft.rfftfreq(len(x), 1 / 12_000)
    band = (f > 2750) & (f < 3250)
    assert spec[band].sum() > 0.7 * spec.sum()
    bads = (
        dict(noise_shape_hz=(0, 100)),
        dict(noise_shape_hz=(100, 50), noise_shape_db=(0, 0)),
        dict(gain=-1),
    )
    for bad in bads:
        with pytest.raises(FrbdError):
            Sensor(**bad)


def test_division_by_constant_without_a_divide_is_the_division():
    """The v1 kernel's slip polynomial divides by 6, 24 and 120 with a reciprocal and two fused
    multiply-adds (issue 13, speed): the correctly rounded quotient over every binade where it is
    normal, at binade edges and on the kernel's own values; below that (|slip| < 1e-76) the
    polynomial's cos/sin factors are still the same bits."""
    from numba import njit

    from frbd_data.physics import _kernels as k

    @njit
    def mismatches(x, b, inv_b):
        n = 0
        for v in x:
            n += k.div_by(v, b, inv_b) != v / b
        return n

    @njit
    def poly(eps, fused):
        e2 = eps * eps
        if fused:
            ce = 1.0 - 0.5 * e2 + k.div_by(e2 * e2, 24.0, k.INV24)
            se = eps * (1.0 - k.div_by(e2, 6.0, k.INV6) + k.div_by(e2 * e2, 120.0, k.INV120))
        else:
            ce = 1.0 - 0.5 * e2 + e2 * e2 / 24.0
            se = eps * (1.0 - e2 / 6.0 + e2 * e2 / 120.0)
        return ce, se

    rng = np.random.default_rng(3)
    edges = np.array([1.0, 2.0 - 2.0**-52, 1.5, 4.0 / 3.0, 1.0 + 2.0**-52, 1.2, 1.875])
    x = np.concatenate([np.ldexp(rng.random(2000) + 1.0, e) for e in range(-1014, 1000, 3)])
    at_edges = np.outer(edges, 2.0 ** np.arange(-1000.0, 1000.0, 7.0)).ravel()
    x = np.concatenate([x, at_edges, np.nextafter(at_edges, 0.0), np.nextafter(at_edges, np.inf)])
    e2 = rng.normal(0.0, 0.008, 200_000) ** 2
    x = np.concatenate([x, e2, e2 * e2, [0.0]])
    for b, inv_b in ((6.0, k.INV6), (24.0, k.INV24), (120.0, k.INV120)):
        assert mismatches(x, b, inv_b) == 0
        assert mismatches(x * (1.0 + 2.0**-52), b, inv_b) == 0
    assert np.any(x * k.INV24 != x / 24.0)  # the plain reciprocal product would not do
    for eps in (*(s * 10.0**e for e in range(-320, -60, 3) for s in (1.0, -1.7)), 0.0, 3e-3, -0.02):
        assert poly(eps, True) == poly(eps, False)


def test_fused_transfer_and_decimation_is_the_separate_one():
    """simulate() runs the transfer path into the decimator's polyphase layout and computes only the
    kept outputs (issue 13, speed): the same bits as the transfer path, the decimation and the slice."""
    rng = np.random.default_rng(11)
    s2 = Sensor(resonances_hz=(2500.0, 4200.0), damping_ratios=(0.05, 0.08), weights=(0.7, 0.5))
    designs = [(), sim._transfer_sos(Sensor(), 96_000.0), sim._transfer_sos(s2, 96_000.0)]
    designs.append(sim._transfer_sos(s2, 48_000.0, compensate=True))
    for n in (50_000, 37, 4001):  # largest first: the reused work buffer holds stale values
        x = rng.normal(size=n) * 50.0
        x[:3] = (-0.0, 0.0, -0.0)
        for m in (1, 2, 6, 8, 21):
            for sections in designs:
                full = sim._decimate(sim._apply_transfer(x, sections), m)
                for j0, n_keep in ((0, len(full)), (3, 10), (len(full) // 3, len(full)), (len(full) + 5, 4)):
                    got = sim._transfer_decimate(x, sections, m, j0, n_keep)
                    want = full[j0 : j0 + n_keep]
                    assert got.shape == want.shape and np.array_equal(got, want)
                    assert np.array_equal(np.signbit(got), np.signbit(want))


def test_cached_designs_are_the_uncached_ones():
    """simulate() designs the decimation filter, the transfer path and the quasi-static solution once
    per set of parameters and decimates with its own FIR kernel (issue 13, speed); each must give
    exactly what scipy and the uncached code gave."""
    import scipy.signal

    rng = np.random.default_rng(5)
    for n in (37, 4001, 50_000):
        x = rng.normal(size=n) * 50.0
        for m in (2, 6, 7, 8, 21):  # the numba FIR sums in scipy's order: the same bits
            assert np.array_equal(sim._decimate(x, m), scipy.signal.resample_poly(x, 1, m))
    s = Sensor(resonances_hz=(2500.0, 4200.0), damping_ratios=(0.05, 0.08), weights=(0.7, 0.5))
    for compensate in (False, True):
        cached = sim._transfer_sos(s, 96_000.0, compensate)
        fresh = sim._transfer_sections.__wrapped__(
            s.resonances_hz, s.damping_ratios, s.weights, 96_000.0, compensate
        )
        assert len(cached) == len(fresh) == 2
        for (b, a), (fb, fa) in zip(cached, fresh, strict=True):
            assert np.array_equal(b, fb) and np.array_equal(a, fa)
        assert not cached[0][0].flags.writeable  # shared between calls: read-only
        for b, a in cached:  # the transfer path's filter kernel is scipy's lfilter, bit for bit
            assert np.array_equal(sim.lfilter_biquad(b, a, x), scipy.signal.lfilter(b, a, x))
    qs = sim._quasi_static(B, 60.0, 0.0)
    ref = sim.contact.quasi_static(B, 60.0, 0.0)
    assert np.array_equal(qs.ball_load_n, ref.ball_load_n)
    assert qs.radial_displacement_m == ref.radial_displacement_m
    assert not qs.ball_load_n.flags.writeable
