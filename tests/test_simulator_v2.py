"""Simulator v2 options (issue 13): multirate stepping, shaft unbalance and runout, the
traction-driven cage; hand calculations, the slow solve_ivp twin (tests/reference_model_v2.py),
the step-halving convergence over random cases, and the default model left untouched."""

import math

import numpy as np
import pytest
from _ses import floor_near, peak_near, ses

import frbd_data.physics.simulator as sim
from frbd_data import FrbdError, catalogue
from frbd_data.physics.defects import Spall
from frbd_data.physics.simulator import ModelOptions, Operating, Rig, Sensor, model_for, simulate

B = catalogue("6203-2RS")
B5 = catalogue("6205-2RS")
F = B.frequencies(1797)
OUTER = Spall("outer", 0.3, 0.4, 0.15)
QUIET = Sensor(noise_std_m_s2=0.0)


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


# ---- hand calculations ---------------------------------------------------------------------
def test_ball_mass_and_centrifugal_force_by_hand():
    # 6203: D 6.746 mm, steel 7850 kg/m^3: 0.006746^3 = 3.0700e-7 m^3, x pi/6 x 7850 = 1.2618 g
    # (model notes: about 1.26 g)
    assert sim.ball_mass_kg(B) == pytest.approx(1.2618e-3, rel=1e-3)
    # 6205 at 1797 rpm: m_b = 7850 pi 0.00794^3 / 6 = 2.0575 g; omega_c = 188.18 x 0.39830 = 74.95 rad/s;
    # F = m_b (d_m / 2) omega_c^2 = 2.0575e-3 x 0.01952 x 74.95^2 = 0.2256 N
    assert sim.ball_mass_kg(B5) == pytest.approx(2.0575e-3, rel=1e-3)
    assert sim.centrifugal_force_n(B5, 1797) == pytest.approx(0.2256, rel=2e-3)


def test_unbalance_force_of_balance_grade_by_hand():
    # ISO 21940-11: e omega = G; G 6.3 mm/s, 1 kg at 1797 rpm: 1 x 6.3e-3 x 188.18 = 1.1855 N
    assert sim.unbalance_force_n(6.3, 1.0, 1797) == pytest.approx(1.1855, rel=1e-4)
    # doubling the speed doubles the force (e omega fixed by the grade, F = m (e omega) omega)
    assert sim.unbalance_force_n(6.3, 1.0, 3594) == pytest.approx(2 * 1.1855, rel=1e-4)
    r = simulate(B, Operating(), None, ModelOptions.v2(), 0.05, 12_000, sensor=QUIET)
    info = r.metadata["physics_v2"]
    # default unbalanced mass: the rotor whose weight the bearing carries, (50 N + 9.81 N) / g
    assert info["unbalance_mass_kg"] == pytest.approx((50 + 9.80665) / 9.80665, rel=1e-6)
    assert info["unbalance_force_n"] == pytest.approx(info["unbalance_mass_kg"] * 1.1855, rel=1e-4)


def test_steady_cage_slip_formula_and_trends():
    # mu(s) sum(Q) r = M  ->  s = -s_c ln(1 - M / (mu_lim sum(Q) r)); by hand for M = cap / 2: s_c ln 2
    assert sim.steady_cage_slip(0.04, 0.02, 0.5 * 0.04 * 100 * 0.01, 100, 0.01) == pytest.approx(
        0.02 * math.log(2)
    )
    assert sim.steady_cage_slip(0.04, 0.02, 1.0, 1.0, 0.01) == 1.0  # traction cannot carry the drag: skid
    g = ModelOptions.v2(lubrication="grease")
    d = ModelOptions.v2(lubrication="dry")
    op = Operating()
    slips = {}
    for name, opts in (("grease", g), ("dry", d)):
        mu, sc = sim.traction_params(opts)
        drag = sim.cage_drag_torque_nm(B, op, opts, 60.0)
        slips[name] = sim.steady_cage_slip(mu, sc, drag, 100.0, 0.01425)
    # grease: viscous drag and a lower, softer traction curve -> more slip than dry; both small
    assert slips["grease"] > 5 * slips["dry"] > 0
    assert slips["grease"] < 0.01
    # Palmgren's viscous moment by hand: nu = 0.009 / 870 = 10.34 mm^2/s, nu n = 18590 >= 2000,
    # M0 = 1e-7 x 1.0 x 18590^(2/3) x 28.5^3 = 1e-7 x 702.0 x 23149 = 1.625 N mm
    m0 = sim.cage_drag_torque_nm(B, op, g, 0.0)
    assert m0 == pytest.approx(1.625e-3, rel=2e-3)


# ---- default model untouched ---------------------------------------------------------------
def test_default_model_runs_the_v1_kernel(monkeypatch):
    assert not ModelOptions().uses_v2
    assert ModelOptions.v2().uses_v2 and model_for("v2") == ModelOptions.v2()
    assert model_for("v1", "rigid", "dry") == ModelOptions("rigid", "dry")
    k = model_for("v2-kinematic-cage")
    assert k.cage == "kinematic" and k.multirate and k.unbalance_grade_mm_s == 6.3
    assert model_for("v2-ball-mass") == ModelOptions.v2(ball_mass=True)
    assert model_for("v2-ball-mass", "rigid", "dry", ball_mass=False) == ModelOptions.v2("rigid", "dry")

    def boom(*a, **k):
        raise AssertionError("the default model must not run the v2 kernel")

    monkeypatch.setattr(sim, "_INTEGRATOR_V2", boom)
    r = simulate(B, Operating(), OUTER, None, 0.05, 12_000)
    assert "physics_v2" not in r.metadata and r.metadata["oversampling"] == 8


def test_bad_v2_options_raise_clear_errors():
    with pytest.raises(FrbdError, match="cage must be"):
        ModelOptions(cage="floating")
    with pytest.raises(FrbdError, match="unbalance_grade_mm_s"):
        ModelOptions(unbalance_grade_mm_s=-1)
    with pytest.raises(FrbdError, match="physics must be"):
        model_for("v3")
    with pytest.raises(FrbdError, match="multirate"):
        ModelOptions(multirate="yes")


# ---- the slow reference ---------------------------------------------------------------------
@pytest.mark.parametrize(
    "races, model, rig, tol",
    [
        ("rigid", dict(multirate=True, unbalance_grade_mm_s=40.0, cage="traction"), Rig(), 0.01),
        ("flexible", dict(multirate=True, unbalance_grade_mm_s=40.0, cage="traction"), Rig(), 0.03),
        ("rigid", dict(multirate=True, runout_um=2.0), Rig(shaft_support_stiffness_n_m=2e7), 0.01),
    ],
)
def test_v2_kernel_matches_slow_reference_ode(monkeypatch, races, model, rig, tol):
    """The same equations: the kernel's difference from the solve_ivp twin is second order in the
    step (a quarter at half the step) and small at half the default step."""
    from reference_model_v2 import reference_integrate_v2

    # r 0.05 mm: the edge needs 3 fine steps per coarse one
    kw = dict(
        bearing=B, operating=Operating(slip=0.0), defects=Spall("outer", 0.3, 0.4, 0.05, angle_deg=15),
        duration_s=0.012, fs_hz=12_000, seed=0, outputs=True, sensor=QUIET, rig=rig,
    )  # fmt: skip
    errors = []
    for m in (8, 16):  # the step rule's own coarse step and half of it
        opts = ModelOptions(races, settle_s=0.0, max_mode_order=2, dt_s=1 / (m * 12_000), **model)
        fast = simulate(model=opts, **kw)
        assert fast.metadata["physics_v2"]["refined_step_fraction"] > 0  # the window was refined
        assert fast.metadata["physics_v2"]["fine_substeps"] >= 2
        monkeypatch.setattr(sim, "_INTEGRATOR_V2", reference_integrate_v2)
        slow = simulate(model=opts, **kw)
        monkeypatch.setattr(sim, "_INTEGRATOR_V2", sim.integrate_v2)
        err = {}
        for name in ("ball_load_n", "shaft_displacement_m", "acceleration", "cage_speed_rad_s"):
            x, y = getattr(fast, name), getattr(slow, name)
            err[name] = np.max(np.abs(x - y)) / np.max(np.abs(y))
        errors.append(err)
    for name in ("ball_load_n", "shaft_displacement_m", "acceleration"):
        assert errors[1][name] < tol, name
        assert errors[1][name] < 0.4 * errors[0][name] + 1e-4, name
    assert errors[1]["cage_speed_rad_s"] < 1e-4


# ---- multirate: convergence and the window --------------------------------------------------
def test_multirate_halving_the_step_changes_rms_and_line_by_under_2_percent():
    """Random cases (a few, small): bearing, speed, load, defect size and place, variant."""
    rng = np.random.default_rng(13)
    for _ in range(3):
        bearing = ("6203-2RS", "6205-2RS")[rng.integers(2)]
        loc = ("outer", "inner")[rng.integers(2)]
        length = float(rng.uniform(0.18, 0.6))  # longer spalls chatter (docs/physics.md)
        d = Spall(loc, 0.3, length, float(rng.uniform(0.05, min(0.25, length / 2))))
        op = Operating(speed_rpm=float(rng.uniform(1300, 2600)), load_n=float(rng.uniform(20, 200)))
        races, lub = ("rigid", "flexible")[rng.integers(2)], ("dry", "grease")[rng.integers(2)]
        c = sim.convergence_check(bearing, op, d, ModelOptions.v2(races, lub), 1.0, 12_000, seed=2)
        case = (bearing, loc, round(length, 3), round(op.speed_rpm), round(op.load_n), races, lub)
        assert c["rms_change"] < 0.02, case
        assert c["envelope_line_change"] < 0.02, case


def test_multirate_costs_fewer_steps_than_the_uniform_rule():
    d = Spall("outer", 0.28, 0.1778, 0.07)  # CWRU-like 0.007 in, r 0.07 mm: the uniform rule needs 21x
    v1 = simulate(B5, Operating(), d, ModelOptions(), 0.1, 12_000, sensor=QUIET)
    mr = simulate(B5, Operating(), d, ModelOptions(multirate=True), 0.1, 12_000, sensor=QUIET)
    info = mr.metadata["physics_v2"]
    steps_mr = mr.metadata["oversampling"] * (1 + info["refined_step_fraction"] * (info["fine_substeps"] - 1))
    assert v1.metadata["oversampling"] >= 20
    assert steps_mr < 0.5 * v1.metadata["oversampling"]
    # the same signal within a few per cent (the step-size error of either)
    assert rms(mr.acceleration) == pytest.approx(rms(v1.acceleration), rel=0.05)


# ---- unbalance: the fr line of the outer-race envelope ---------------------------------------
def test_unbalance_puts_the_shaft_line_into_the_outer_race_envelope():
    lines = {}
    for name, opts in (("v1", ModelOptions()), ("unbalance", ModelOptions(unbalance_grade_mm_s=6.3))):
        x = simulate(B, Operating(), OUTER, opts, 2.0, 12_000, seed=4, sensor=QUIET).acceleration
        f, s = ses(x, 12_000)
        _, a = peak_near(f, s, F.fr_hz, 0.01)
        lines[name] = a / floor_near(f, s, F.fr_hz, 8.0)
    assert lines["unbalance"] > 4.0  # > 6 dB above the local floor
    assert lines["unbalance"] > 3 * lines["v1"]


def test_runout_needs_the_shaft_support_and_then_modulates_at_fr():
    kw = dict(
        bearing=B, operating=Operating(), defects=OUTER, duration_s=1.0, fs_hz=12_000, seed=1, sensor=QUIET
    )
    stiff = Rig(shaft_support_stiffness_n_m=5e7)
    base = simulate(model=ModelOptions(multirate=True), rig=stiff, outputs=True, **kw)
    run = simulate(model=ModelOptions(multirate=True, runout_um=3.0), rig=stiff, outputs=True, **kw)
    # the held shaft: the ball loads now swing at the shaft rate
    load = run.ball_load_n.sum(axis=1) - base.ball_load_n.sum(axis=1)
    spec = np.abs(np.fft.rfft(load - load.mean()))
    fk = np.fft.rfftfreq(load.size, 1 / 12_000)
    k = np.argmax(spec[(fk > 5) & (fk < 500)]) + np.flatnonzero(fk > 5)[0]
    assert fk[k] == pytest.approx(F.fr_hz, abs=1.5)


# ---- cage traction ----------------------------------------------------------------------------
def test_traction_cage_runs_at_the_predicted_slip_grease_slower_than_dry():
    speeds = {}
    for lub in ("dry", "grease"):
        r = simulate(
            B, Operating(slip=0.0), OUTER, ModelOptions.v2("flexible", lub), 0.5, 12_000, outputs=True
        )
        w = float(np.mean(r.cage_speed_rad_s))
        kin = 2 * math.pi * F.ftf_hz
        s_pred = r.metadata["physics_v2"]["cage_steady_slip"]
        speeds[lub] = w
        assert 1 - w / kin == pytest.approx(s_pred, abs=0.3 * s_pred + 2e-5), lub
    assert speeds["grease"] < speeds["dry"] < 2 * math.pi * F.ftf_hz


# ---- balls with mass --------------------------------------------------------------------------
def test_ball_radial_frequency_and_centrifugal_split_by_hand():
    # 6203 at its largest static ball load at 50 N (43.21 N): K_i 2.3434e10, K_o 2.1909e10 N/m^1.5;
    # K^(2/3) = 8.1889e6 and 7.8299e6, Q^(1/3) = 3.5091: k_i + k_o = 1.5 x 16.0188e6 x 3.5091
    # = 8.432e7 N/m on m_b 1.2618 g: f = sqrt(8.432e7 / 1.2618e-3) / (2 pi) = 41.14 kHz
    assert sim.ball_radial_frequency_hz(B, 43.21) == pytest.approx(41_140, rel=2e-3)
    # the tangent stiffness grows as Q^(1/3), the frequency as Q^(1/6)
    assert sim.ball_radial_frequency_hz(B, 8 * 43.21) == pytest.approx(2**0.5 * 41_140, rel=2e-3)
    from frbd_data.physics._kernels_v2 import _quasi_static_split

    # s_i = K_i^(2/3) / (K_i^(2/3) + K_o^(2/3)) = 8.1889 / 16.0188 = 0.5112: a centrifugal force of
    # 1 N on a ball carrying 50 N takes 0.5112 N off the inner contact and adds 0.4888 N outside
    q_i, q_o = _quasi_static_split(50.0, 1.0, 0.5112)
    assert (q_i, q_o) == pytest.approx((49.4888, 50.4888))
    assert q_o - q_i == pytest.approx(1.0)
    # a ball off the inner race rides on the outer one with the centrifugal force alone
    assert _quasi_static_split(0.3, 1.0, 0.5112) == (0.0, 1.0)
    assert _quasi_static_split(-2.0, 1.0, 0.5112) == (0.0, 1.0)


def test_balls_with_mass_under_an_axial_preload_follow_their_contact_line():
    """Healthy 6203 at 1797 rpm, 50 N radial and 100 N axial: every ball is loaded, and away from a
    defect a ball with mass carries the massless ball's load less the centrifugal force's share
    on its contact line, s_i F_c cos(alpha) (s_i = 0.5112, hand calculation above; the axial
    offset of the rings is held at its quasi-static value, so nothing restores the load)."""
    quiet = Sensor(noise_std_m_s2=0.0)
    op = Operating(axial_load_n=100.0)
    runs = [simulate(B, op, None, ModelOptions.v2(ball_mass=bm), 0.1, 12_000, 1, outputs=True, sensor=quiet)
            for bm in (False, True)]  # fmt: skip
    massless, massive = (r.ball_load_n for r in runs)
    assert massless.min() > 40.0  # the preload loads every ball
    share = float(np.mean(massless - massive)) / (0.5112 * sim.centrifugal_force_n(B, 1797.0))
    assert 0.9 < share < 1.0  # cos(alpha): measured 0.974
    rms = [float(np.sqrt(np.mean(r.acceleration**2))) for r in runs]
    assert rms[1] == pytest.approx(rms[0], rel=0.05)


def test_bad_ball_mass_options_raise_clear_errors():
    with pytest.raises(FrbdError, match="ball_mass must be true or false"):
        ModelOptions(ball_mass="yes")
    assert ModelOptions(ball_mass=True).uses_v2
    with pytest.raises(FrbdError, match="ball_damping must be 'contact' or 'own_mode'"):
        ModelOptions(ball_damping="viscous")


def test_ball_damping_own_mode_damps_the_ball_by_the_loss_factor_by_hand():
    """ball_damping="own_mode": the structural loss factor eta over the ball's own radial mode,
    so dry (no film) the ball's damping ratio is eta / 2; the films' share is the same in both
    settings; "contact" (default) is eta over omega_ext, omega_b / omega_ext times more."""
    z = {}
    for lub in ("dry", "grease"):
        for mode in ("contact", "own_mode"):
            opts = ModelOptions.v2("flexible", lub, ball_mass=True, ball_damping=mode)
            res = simulate(B, Operating(), OUTER, opts, 0.02, 12_000, sensor=QUIET)
            z[lub, mode] = res.metadata["physics_v2"]["ball_damping_ratio"]
    eta = ModelOptions().structural_loss_factor
    assert z["dry", "own_mode"] == pytest.approx(eta / 2, rel=1e-12)
    assert z["grease", "own_mode"] - z["dry", "own_mode"] == pytest.approx(
        z["grease", "contact"] - z["dry", "contact"], rel=1e-9
    )
    assert z["dry", "contact"] > 20 * z["dry", "own_mode"]  # 1.14 against 0.025 (docs/physics.md)


def _every_ball_a_body(monkeypatch):
    """Run the kernel with every ball a body at all times (refinement windows everywhere), as the
    slow reference treats them."""
    import inspect

    from reference_model_v2 import reference_integrate_v2

    k = list(inspect.signature(reference_integrate_v2).parameters).index("def_refcos")

    def kernel(*a):
        a = list(a)
        a[k] = np.full_like(a[k], -2.0)
        return sim.integrate_v2(*a)

    monkeypatch.setattr(sim, "_INTEGRATOR_V2", kernel)


@pytest.mark.parametrize(
    "lubrication, axial_load_n, ball_damping",
    [
        ("dry", 0.0, "contact"),
        ("grease", 0.0, "contact"),
        ("grease", 60.0, "contact"),
        ("dry", 0.0, "own_mode"),
    ],
)
def test_ball_mass_kernel_matches_slow_reference_ode(monkeypatch, lubrication, axial_load_n, ball_damping):
    """Balls 20x heavier than steel (a 2 kHz-lower radial mode and a 1.9 N centrifugal force, so
    that the ball's inertia shows in the loads): with every ball a body the kernel integrates the
    twin's equations to second order in the step; with its default of balls following their
    contacts away from a defect it stays within a few per cent (the quasi-static approximation).
    Under an axial preload each ball moves along its contact line (the same equations in both).
    With ``ball_damping="own_mode"`` (dry: the ball's mode damped by the loss factor alone) too."""
    from dataclasses import replace

    from reference_model_v2 import reference_integrate_v2

    heavy = replace(B, density_kg_m3=20 * 7850.0)
    kw = dict(
        bearing=heavy, operating=Operating(slip=0.0, axial_load_n=axial_load_n),
        defects=Spall("outer", 0.3, 0.4, 0.05, angle_deg=15),
        duration_s=0.008, fs_hz=12_000, seed=0, outputs=True, sensor=QUIET,
    )  # fmt: skip
    model = dict(
        multirate=True, ball_mass=True, cage="traction", unbalance_grade_mm_s=40.0, ball_damping=ball_damping
    )

    def opts(m):
        dt = 1 / (m * 12_000)
        return ModelOptions("rigid", lubrication, settle_s=0.0, max_mode_order=2, dt_s=dt, **model)

    monkeypatch.setattr(sim, "_INTEGRATOR_V2", reference_integrate_v2)
    slow = simulate(model=opts(16), **kw)
    # 20x the mass: the mode sqrt(20) lower (at the largest static ball load of 50 N + the shaft's weight)
    assert slow.metadata["physics_v2"]["ball_radial_hz"] == pytest.approx(
        sim.ball_radial_frequency_hz(B, 50.0) / 20**0.5, rel=0.1
    )

    def err(a, name):
        return np.max(np.abs(getattr(a, name) - getattr(slow, name))) / np.max(np.abs(getattr(slow, name)))

    _every_ball_a_body(monkeypatch)
    # a lightly damped ball (own_mode, dry: zeta 0.025) needs finer steps than an over-damped one
    # for the same error (measured: loads 2.2 % at 16 steps, 0.46 % at 32, 0.11 % at 64)
    coarse, fine = (8, 16) if ball_damping == "contact" else (32, 64)
    e8 = simulate(model=opts(coarse), **kw)
    e16 = simulate(model=opts(fine), **kw)
    for name in ("ball_load_n", "acceleration"):
        assert err(e16, name) < (0.01 if name == "ball_load_n" or ball_damping == "contact" else 0.03), name
        assert err(e16, name) < 0.4 * err(e8, name) + 1e-3, name  # second order, to the twin's 0.1 %
    if ball_damping != "contact":
        return
    # steel balls: the kernel's default (balls away from a defect follow their contacts) against
    # every ball a body, as above
    kw["bearing"] = B
    slow = simulate(model=opts(16), **kw)
    monkeypatch.setattr(sim, "_INTEGRATOR_V2", sim.integrate_v2)
    hybrid = simulate(model=opts(16), **kw)
    assert 0 < hybrid.metadata["physics_v2"]["refined_step_fraction"] < 0.5
    assert err(hybrid, "ball_load_n") < 0.01  # measured 0.6 % (dry)
    assert err(hybrid, "acceleration") < 0.08  # 5.1 % of the peak (dry): inertia at the contact loop


def test_clear_balls_sums_turned_with_the_cage_match_sums_taken_at_every_evaluation(monkeypatch):
    """Balls with mass: the clear balls' centrifugal forces on the outer ring come from sums over
    the clear set taken every CLEAR_RESYNC evaluations and turned with the cage in between; against
    sums taken at every evaluation the outputs agree to 1e-4 (measured: docs/physics.md), with a
    defect outside the load zone, where the balls ride on the outer race."""
    from frbd_data.physics._kernels_v2 import CLEAR_RESYNC, integrate_v2

    assert CLEAR_RESYNC > 1
    kw = dict(
        bearing=B, operating=Operating(), defects=Spall("outer", 0.3, 0.4, 0.15, angle_deg=180),
        model=ModelOptions.v2(ball_mass=True), duration_s=0.1, fs_hz=12_000, seed=1, outputs=True,
        sensor=QUIET,
    )  # fmt: skip
    turned = simulate(**kw)
    monkeypatch.setattr(sim, "_INTEGRATOR_V2", lambda *a: integrate_v2(*a, clear_resync=1))
    every = simulate(**kw)
    for name in ("acceleration", "ball_load_n"):
        x, y = getattr(turned, name), getattr(every, name)
        assert np.max(np.abs(x - y)) < 1e-4 * np.max(np.abs(y)), name
    assert not np.array_equal(turned.acceleration, every.acceleration)  # the sums were turned


def test_ball_mass_halving_the_step_changes_rms_and_line_by_under_2_percent():
    rng = np.random.default_rng(131)
    for _ in range(2):
        bearing = ("6203-2RS", "6205-2RS")[rng.integers(2)]
        loc = ("outer", "inner")[rng.integers(2)]
        length = float(rng.uniform(0.18, 0.6))
        d = Spall(loc, 0.3, length, float(rng.uniform(0.05, min(0.25, length / 2))))
        op = Operating(speed_rpm=float(rng.uniform(1300, 2600)), load_n=float(rng.uniform(20, 200)))
        races, lub = ("rigid", "flexible")[rng.integers(2)], ("dry", "grease")[rng.integers(2)]
        opts = ModelOptions.v2(races, lub, ball_mass=True)
        c = sim.convergence_check(bearing, op, d, opts, 1.0, 12_000, seed=2)
        case = (bearing, loc, round(length, 3), round(op.speed_rpm), round(op.load_n), races, lub)
        assert c["rms_change"] < 0.02, case
        assert c["envelope_line_change"] < 0.02, case


def test_radial_ball_mass_changes_the_paper_case_by_a_few_per_cent():
    """docs/physics.md: the radial inertia of the balls is small against their loads, so the
    paper's case changes by a few per cent, and the L 0.6 mm dip of Fig. 13 stays."""
    x = {}
    for bm in (False, True):
        for length, (h, r) in ((0.4, (0.3, 0.15)), (0.6, (0.4, 0.2))):
            opts = ModelOptions.v2(ball_mass=bm)
            res = simulate(B, Operating(), Spall("outer", h, length, r), opts, 0.5, 12_000)
            x[bm, length] = rms(res.acceleration)
    assert x[True, 0.4] == pytest.approx(x[False, 0.4], rel=0.05)
    assert x[True, 0.6] == pytest.approx(x[False, 0.6], rel=0.05)
    assert x[True, 0.6] < x[True, 0.4]


def test_physics_presets_are_the_cli_choices():
    """Every preset name has a help line, builds a ModelOptions, and is what the CLIs offer."""
    from click.testing import CliRunner

    from frbd_data.cli import main
    from frbd_data.physics.presets import PHYSICS, PHYSICS_HELP

    assert set(PHYSICS) == set(PHYSICS_HELP) and PHYSICS[0] == "v1"
    for name in PHYSICS:
        assert model_for(name).uses_v2 == (name != "v1")
    with pytest.raises(FrbdError, match="physics must be one of v1, v2"):
        model_for("v3")
    for cmd in (["simulate", "--help"], ["benchmark", "--help"], ["reproduce", "paper", "--help"]):
        out = CliRunner().invoke(main, cmd).output
        assert "[" + "|".join(PHYSICS) + "]" in out


def test_kernel_bits_do_not_depend_on_which_kernel_a_cold_cache_compiles_first(tmp_path):
    """Two processes with empty numba caches, one compiling the v1 kernel first and the other the v2
    kernel first, give the same bits for both (the helpers the kernels share are inlined; before,
    the first kernel compiled them for both and the v1 output moved by 1e-13 of its scale)."""
    import os
    import subprocess
    import sys

    code = (
        "import sys, numpy as np\n"
        "from frbd_data.physics.defects import Spall\n"
        "from frbd_data.physics.simulator import Operating, model_for, simulate\n"
        "out = {}\n"
        "for p in sys.argv[2].split(','):\n"
        "    out[p] = simulate('6203-2RS', Operating(), Spall('inner', 0.3, 0.4, 0.15), model_for(p),\n"
        "                      0.05, 12000.0, 1).acceleration\n"
        "np.save(sys.argv[1], np.array([out['v1'], out['v2']]))\n"
    )
    procs = []
    for name, order in (("v1_first", "v1,v2"), ("v2_first", "v2,v1")):
        env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / f"numba_{name}")}
        procs.append(
            subprocess.Popen([sys.executable, "-c", code, str(tmp_path / f"{name}.npy"), order], env=env)
        )
    assert [p.wait(timeout=900) for p in procs] == [0, 0]
    a, b = np.load(tmp_path / "v1_first.npy"), np.load(tmp_path / "v2_first.npy")
    np.testing.assert_array_equal(a[0], b[0])  # v1
    np.testing.assert_array_equal(a[1], b[1])  # v2
