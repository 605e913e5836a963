"""Numba kernel of the simulator's v2 options (``ModelOptions.v2()``): multirate stepping, shaft
unbalance and inner-ring runout, a traction-driven cage. The contact law, the
film tables, the defects and the linear degrees of freedom are those of :mod:`._kernels`
(``integrate``), which stays the default and is untouched; its slow twin for these options is
``tests/reference_model_v2.py``.

Multirate stepping. The record is a grid of coarse steps dt (the output rate times the
oversampling of the step rule without its defect-edge limit). A coarse step of kind k is
integrated as ``nsub_k[k]`` steps of dt / nsub_k[k], each a full kick-drift-kick with its own
exact linear transition (``phi_k[k]``) and impulse correction (``corr_k[k]``): kind 1 (the edge
rule's step) when a ball is on or within 2.5 coarse steps of a defect (outer, inner or ball:
``def_refcos``, the cosine of that window's half angle), kind 2 (half steps) for ``refine_hold``
coarse steps after that (the impact rings down) and while the contacts stiffen the ring modes
beyond ``stab_w2`` (``mode_w2`` + tangent contact stiffness / modal mass); kind 0 (one step)
elsewhere.
The sensor reads the mean acceleration over each coarse step, (v_end - v_start) / dt, so the
fine steps inside it average exactly as a uniform fine grid would. At a switch between the two step sizes the
linear DOFs are rescaled by the ratio of their impulse corrections (tan(x)/x, x = omega dt / 2),
which maps the quasi-static state of one step size onto that of the other with the contacts
seeing the same positions; without it every switch would kick the stiff DOFs at the defect rate.

Shaft excitation. A rotating force of amplitude ``unb_n`` (N, scaled by (omega(t)/omega)^2 on a
ramp, and brought in linearly over ``unb_ramp_s`` from t = 0 so that it starts no transient) at
the shaft angle plus ``unb_phase``, and an inner-raceway runout: the raceway centre sits
``runout_m`` from the shaft axis at the shaft angle plus ``runout_phase``, turning with it. The
shaft may be tied to its static position by the rest of the rotor (``k_support``, ``c_support``;
0: the free shaft mass of the default model).

Cage. ``cage_dyn`` 0: the kinematic cage (cage angle = cage0 + cage_ratio x shaft angle, as the
default model). 1: the cage and ball set is a body of inertia ``cage_inertia`` (kg m^2) on the
pitch radius ``pitch_m``, driven by the traction of the loaded balls, mu(s) x sum of the contact
loads, with the slide-to-roll ratio s = 1 - omega_cage / (cage_ratio omega) and the traction curve
mu(s) = trac_mu (1 - exp(-|s| / trac_sc)) sign(s), against the drag torque ``drag_nm``; the cage
speed is advanced implicitly (linearised traction), so it is stable at any step. The per-ball
random slip of the default model is kept on top (pocket play).

Balls with mass (``ball_dyn`` 1; ``m_ball`` kg, ``k_in``/``k_out`` the Hertz constants of the two
contacts, N/m^1.5). A ball in a refinement window is a body with a position and velocity along its
contact line (radial without axial load; at the contact angle alpha of the massless ball's
geometry, cos alpha = r / sqrt(r^2 + axial^2), under an axial load: the raceways' radial motion,
the drops and the centrifugal force projected on the line, the two deflections summing to the
massless ball's approach, the loads' radial components cos alpha x load on the rings)
between two Kelvin-Voigt Hertz contacts (``_ball_contacts``; their damping acts on it implicitly)
and the centrifugal force m_ball r_pitch omega_cage^2; it starts where the quasi-static split
leaves it (``_ball_start``). Elsewhere it follows its contacts: the series law of the default
model, the centrifugal force split between the contacts (``_quasi_static_split``), a ball clear of
the inner race riding on the outer one. ``ball_load_n`` is then the inner contact's load. The clear
balls' centrifugal forces on the outer ring enter as fc times sums of e^(i n psi) over the clear set,
taken ball by ball after every change of that set and every ``CLEAR_RESYNC`` evaluations and in
between turned with the cage (the balls' own slip moves them by far less in that time).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from frbd_data.physics._kernels import (
    BALL,
    INNER,
    OUTER,
    U1,
    U2,
    shaft_angle,
    shaft_speed,
    spall_drop,
    table_index,
)

# floating-point contraction (fused multiply-add) and reciprocal multiplication instead of division
# (not reassociation, not no-NaN): the v2 output changes at the 1e-12 level of rounding, 7-11 %
# less CPU time; the v1 kernel (_kernels.integrate) keeps strict IEEE arithmetic and its bits
_FASTMATH = {"arcp", "contract"}

#: balls with mass: the clear balls' centrifugal forces are summed ball by ball at most this many
#: force evaluations apart (and after every change of the set of clear balls), in between turned
#: with the cage (docs/physics.md)
CLEAR_RESYNC = 16


@njit(cache=True, error_model="numpy", fastmath=_FASTMATH)
def _hertz_parts(delta, k, eta_w, c_film):
    """Elastic load k delta^1.5 (N), damping coefficient eta_w 1.5 k delta^0.5 + c_film (N s/m) and
    tangent stiffness (N/m) of one ball-race contact (a Kelvin-Voigt Hertz element); 0 when open."""
    if delta <= 0.0:
        return 0.0, 0.0, 0.0
    sq = math.sqrt(delta)
    kt = 1.5 * k * sq
    return k * delta * sq, eta_w * kt + c_film, kt


@njit(cache=True, error_model="numpy", fastmath=_FASTMATH)
def _ball_contacts(zb, vh, hm, ui, uo, vi, vo, drop_i, drop_o, gap_i, k_i, k_o, eta_w, c_film, fc):
    """Inner and outer contact loads (N), tangent stiffnesses (N/m) and the end-of-step velocity
    (m/s) of a ball with mass whose centre sits zb (m, outward) from the pitch circle: outer
    deflection zb - uo - drop_o, inner ui - zb - drop_i + gap_i (ui, uo: radial displacement of the
    inner and outer raceway at the ball, vi, vo their velocities; gap_i: r0 - a0 + h). The
    contacts' damping acts on the ball implicitly: v = vh + hm (F(v) + fc), hm = half step / m_b,
    solved in closed form (linear in v), a contact that would pull is released and v solved again;
    the contacts over-damp the ball (zeta_b > 1), which an explicit step would make it diverge on."""
    e_o, c_o, kt_o = _hertz_parts(zb - uo - drop_o, k_o, eta_w, c_film)
    e_i, c_i, kt_i = _hertz_parts(ui - zb - drop_i + gap_i, k_i, eta_w, c_film)
    v = vh
    q_i = 0.0
    q_o = 0.0
    for _ in range(3):
        v = (vh + hm * (e_i + c_i * vi + c_o * vo - e_o + fc)) / (1.0 + hm * (c_i + c_o))
        q_i = e_i + c_i * (vi - v)
        q_o = e_o + c_o * (v - vo)
        again = False
        if q_i < 0.0 and (e_i != 0.0 or c_i != 0.0):
            e_i = 0.0
            c_i = 0.0
            again = True
        if q_o < 0.0 and (e_o != 0.0 or c_o != 0.0):
            e_o = 0.0
            c_o = 0.0
            again = True
        if not again:
            break
    return max(q_i, 0.0), max(q_o, 0.0), kt_i, kt_o, v


@njit(cache=True, error_model="numpy", fastmath=_FASTMATH)
def _quasi_static_split(f, fc, s_i):
    """Inner and outer contact loads (N) of a ball that follows its contacts (no inertia) carrying
    f (N, the series law) with the centrifugal force fc (N) at its centre: the tangent stiffnesses
    of two Hertz contacts at the same load are in the fixed ratio K_i^(2/3) : K_o^(2/3), so fc
    unloads the inner contact by s_i fc and loads the outer one by (1 - s_i) fc (first order in
    fc / f, 0.2-0.5 % at the paper's loads); a ball free of the inner race rides on the outer one."""
    if f <= 0.0:
        return 0.0, fc
    q_i = f - s_i * fc
    if q_i <= 0.0:
        return 0.0, fc
    return q_i, f + (1.0 - s_i) * fc


@njit(cache=True, error_model="numpy", fastmath=_FASTMATH)
def _defect_axis(typ, cos_d, sin_d, ct, st, cphi, sphi, phase0, phase1, wk):
    """(cos, sin) of a defect's direction (its angle's cos_d, sin_d): an outer-race defect's fixed
    angle, an inner-race defect's turned with the shaft (ct, st), a ball defect's turned with its
    ball's spin (cphi, sphi) plus its spin-slip phase, phase0 + (phase1 - phase0) wk (only its
    cosine is exact). Scalars only: an array argument costs reference counting at every call."""
    if typ == OUTER:
        return cos_d, sin_d
    if typ == INNER:
        return cos_d * ct - sin_d * st, sin_d * ct + cos_d * st
    cd = cos_d * cphi - sin_d * sphi
    sd = sin_d * cphi + cos_d * sphi
    dp = phase0 + (phase1 - phase0) * wk
    if dp != 0.0:
        cd = cd * math.cos(dp) - sd * math.sin(dp)
    return cd, sd


@njit(cache=True, error_model="numpy", fastmath=_FASTMATH, inline="always")
def _add_ball_forces(gen, f_o, f_i, cj, sj, cn, sn, i_outer, n_outer, i_inner, n_inner):
    """Add one ball's contact forces (N) to the generalised forces ``gen``: ``f_o`` pushes the
    housing (x, y) and the outer ring's modes outwards at the ball's angle (cos, sin) = (cj, sj),
    ``f_i`` pulls the inner ring's modes; ``cn``, ``sn`` hold cos(n psi), sin(n psi)."""
    gen[0] += f_o * cj
    gen[1] += f_o * sj
    io = np.uint64(i_outer)  # unsigned indices (U1, U2): no negative-index wraparound code
    for n in range(U2, np.uint64(n_outer) + U1):
        gen[io] += f_o * cn[n]
        gen[io + U1] += f_o * sn[n]
        io += U2
    ii = np.uint64(i_inner)
    for n in range(U2, np.uint64(n_inner) + U1):
        gen[ii] -= f_i * cn[n]
        gen[ii + U1] -= f_i * sn[n]
        ii += U2


@njit(cache=True, error_model="numpy", fastmath=_FASTMATH)
def _outer_raceway(c, s, qc, vp, i_outer, n_outer):
    """Radial displacement (m) and velocity (m/s) of the outer raceway at the angle (c, s) = (cos,
    sin): the housing's rigid motion plus the outer ring's modes."""
    uo = qc[0] * c + qc[1] * s
    vo = vp[0] * c + vp[1] * s
    cn, sn = c, s
    cm, sm = 1.0, 0.0  # orders n - 1 and n - 2 (Chebyshev: cos n x = 2 cos x cos (n-1) x - cos (n-2) x)
    c2 = c + c
    io = np.uint64(i_outer)
    for _n in range(U2, np.uint64(n_outer) + U1):
        cn, sn, cm, sm = c2 * cn - cm, c2 * sn - sm, cn, sn
        uo += qc[io] * cn + qc[io + U1] * sn
        vo += vp[io] * cn + vp[io + U1] * sn
        io += U2
    return uo, vo


@njit(cache=True, error_model="numpy", fastmath=_FASTMATH)
def _ball_start(q_el, fc, s_i, k_o, uo, drop_o, vo, vi):
    """Position (m) and velocity (m/s) of a ball at the state the quasi-static split leaves it in:
    on the outer race at the outer contact's deflection (Q_o / K_o)^(2/3), moving with the outer
    race plus the share s_i of the relative race velocity (the contacts' compliance ratio)."""
    if q_el - s_i * fc > 0.0:
        q_o = q_el + (1.0 - s_i) * fc
        v = (1.0 - s_i) * vo + s_i * vi
    else:
        q_o = fc
        v = vo
    d_o = (q_o / k_o) ** (2.0 / 3.0) if q_o > 0.0 else 0.0
    return uo + drop_o + d_o, v


def integrate_v2(*args, clear_resync=CLEAR_RESYNC):
    """Integrate n_steps coarse steps of dt_s (module docstring; the arguments of
    :func:`_integrate_v2`): the kernel compiled apart for balls with mass on and off (``ball_dyn``,
    the fourth argument from the end), so that neither carries the other's code; with balls with
    mass the clear balls' sums are taken ball by ball every ``clear_resync`` evaluations."""
    return _integrate_v2(*args, (1,) if args[-4] != 0 else (), int(clear_resync))


@njit(cache=True, error_model="numpy", fastmath=_FASTMATH)
def _integrate_v2(
    n_steps,
    dt_s,
    nsub_k,
    rec_every,
    m_shaft,
    fx_shaft,
    fy_shaft,
    x0,
    y0,
    phi_k,
    corr_k,
    lin_minv,
    q0,
    sens_w,
    omega_rad_s,
    ramp_s,
    cage_ratio,
    spin_ratio,
    cage0_rad,
    beta_cos,
    beta_sin,
    slip,
    slip_dt_s,
    k_total,
    r0_m,
    a0_m,
    axial_m,
    kappa_tab,
    film_tab,
    cehl_tab,
    eta_over_omega,
    eta_ball,
    n_outer,
    n_inner,
    i_outer,
    i_inner,
    def_type,
    def_cos,
    def_sin,
    def_half,
    def_depth,
    def_edge,
    def_ball,
    def_wincos,
    def_arc_radius,
    def_rx_outer,
    def_rx_inner,
    def_gate,
    def_phase,
    def_refcos,
    unb_n,
    unb_phase,
    unb_ramp_s,
    runout_m,
    runout_phase,
    k_support,
    c_support,
    cage_dyn,
    cage_inertia,
    trac_mu,
    trac_sc,
    drag_nm,
    pitch_m,
    cage_w0,
    mode_w2,
    stab_w2,
    refine_hold,
    ball_dyn,
    m_ball,
    k_in,
    k_out,
    bm_spec,
    clear_resync,
):
    """Integrate n_steps coarse steps of dt_s (module docstring). Returns the raw sensor
    acceleration (one value per coarse step), and every ``rec_every`` coarse steps the ball loads
    (N), the cage speed (rad/s) and the shaft displacement (m), and the number of refined steps."""
    n_lin = phi_k.shape[1]
    nb = beta_cos.shape[0]
    n_def = def_type.shape[0]
    q = q0.copy()
    qc = corr_k[0] * q0
    v = np.zeros(n_lin)
    gen = np.zeros(n_lin)
    v_start = np.zeros(n_lin)
    vp = np.zeros(n_lin)
    cos_b = np.zeros(nb)
    sin_b = np.zeros(nb)
    u_b = np.zeros(nb)
    ball_force = np.zeros(nb)
    a_axial = np.zeros(nb)  # (written only to keep the axial geometry behind a branch)
    # balls with mass: radial position (m, outward from the pitch circle), velocity and net force of
    # the dynamic balls; the quasi-static state of the others
    bm = len(bm_spec) > 0  # a compile-time constant: () without balls with mass, (1,) with them
    dyn = np.zeros(nb, np.bool_)
    in_win = np.zeros(nb, np.bool_)
    any_dyn = False  # a ball is a body
    zb = np.zeros(nb)
    vzb = np.zeros(nb)
    fb = np.zeros(nb)
    st_qel = np.zeros(nb)
    st_uo = np.zeros(nb)
    st_vo = np.zeros(nb)
    st_vi = np.zeros(nb)
    st_dropo = np.zeros(nb)
    st_ko = np.zeros(nb)
    st_fc = np.zeros(nb)
    inv_mb = 1.0 / m_ball if bm else 0.0
    s_i = k_in ** (2.0 / 3.0) / (k_in ** (2.0 / 3.0) + k_out ** (2.0 / 3.0)) if bm else 0.0
    fc = 0.0
    clear = np.zeros(nb, np.bool_)  # the ball was clear of the inner race at the last evaluation
    # the clear balls' sums of e^(i n psi) (orders 1..n_outer) over the set in_syn, the cage's (cos,
    # sin) they were summed at, evaluations to the next sum; the cage's (cos, sin) at the last evaluation
    syn_c = np.zeros(max(n_outer, 1) + 1)
    syn_s = np.zeros(max(n_outer, 1) + 1)
    in_syn = np.zeros(nb, np.bool_)
    syn_cc = 1.0
    syn_sc = 0.0
    syn_left = 0
    cc_last = 1.0
    sc_last = 0.0
    n_max = max(n_outer, n_inner, 1)
    dir_c = np.zeros(max(n_def, 1))
    dir_s = np.zeros(max(n_def, 1))
    iu_outer = np.uint64(i_outer)  # first mode DOF of each ring and the highest order, unsigned
    iu_inner = np.uint64(i_inner)
    nu_outer = np.uint64(n_outer)
    nu_inner = np.uint64(n_inner)
    cn = np.zeros(n_max + 1)
    sn = np.zeros(n_max + 1)
    # the wbound loops visit every linear DOF after the housing's two (the modes 2..n of each ring)
    modes_cover = n_lin == 2 + 2 * max(n_outer - 1, 0) + 2 * max(n_inner - 1, 0)
    n_rec = n_steps // rec_every
    acc = np.empty(n_steps)
    rec_force = np.empty((n_rec, nb))
    rec_cage = np.empty(n_rec)
    rec_shaft = np.empty((n_rec, 2))
    has_inner = False
    has_ball = False
    for d in range(n_def):
        if def_type[d] == INNER:
            has_inner = True
        elif def_type[d] == BALL:
            has_ball = True
    need_shaft = has_inner or unb_n != 0.0 or runout_m != 0.0
    film_max = 0.0
    for i in range(film_tab.shape[0]):
        film_max = max(film_max, film_tab[i])
    nk = slip.shape[0]
    n_tab = film_tab.shape[0]
    inv_slip_dt = 1.0 / slip_dt_s
    inv_dt = 1.0 / dt_s
    inv_ms = 1.0 / m_shaft
    cu, su = math.cos(unb_phase), math.sin(unb_phase)
    cr, sr = math.cos(runout_phase), math.sin(runout_phase)
    const_speed = ramp_s <= 0.0
    inv_w_kin = 1.0 / (cage_ratio * omega_rad_s) if cage_ratio * omega_rad_s > 0.0 else 0.0
    # rotations over a coarse (index 0) and a fine (index 1) step at constant speed
    rot = np.zeros((3, 6))
    for k in range(3):
        dtk = dt_s / nsub_k[k]
        rot[k, 0] = math.cos(omega_rad_s * cage_ratio * dtk)
        rot[k, 1] = math.sin(omega_rad_s * cage_ratio * dtk)
        rot[k, 2] = math.cos(omega_rad_s * dtk)
        rot[k, 3] = math.sin(omega_rad_s * dtk)
        rot[k, 4] = math.cos(omega_rad_s * spin_ratio * dtk)
        rot[k, 5] = math.sin(omega_rad_s * spin_ratio * dtk)
    psi_c = cage0_rad
    cc, sc, ct, st, cphi, sphi = math.cos(psi_c), math.sin(psi_c), 1.0, 0.0, 1.0, 0.0
    theta = 0.0
    w_c = cage_w0
    xs = x0
    ys = y0
    vxs = 0.0
    vys = 0.0
    vpx = 0.0
    vpy = 0.0
    fx = 0.0
    fy = 0.0
    ux = 0.0  # the force on the shaft (N) at the last evaluation
    uy = 0.0
    q_sum = 0.0
    ir = 0
    rec_left = rec_every  # coarse steps to the next record
    n_refined = 0
    any_window = False
    for d in range(n_def):
        if def_refcos[d] <= 1.0:
            any_window = True
    hold_left = 0
    # the contact stiffness above which a ring mode could pass stab_w2, less 1e-9 of it (below it
    # the exact test cannot trigger; -inf: always test)
    k_stiff_safe = np.inf
    for i in range(2, n_lin):
        if lin_minv[i] > 0.0:
            k_stiff_safe = min(k_stiff_safe, (stab_w2 - mode_w2[i]) / lin_minv[i])
        else:
            k_stiff_safe = -np.inf
    k_stiff_safe = k_stiff_safe - 1e-9 * abs(k_stiff_safe) if k_stiff_safe > 0.0 else -np.inf
    a_prev = 0.0  # the traction curve's last exponent and exp(-exponent), evaluations to the next exp
    e_prev = 1.0
    exp_left = 0
    t = 0.0
    dtk = dt_s
    h = 0.5 * dt_s
    kind = 0
    phi_cur = phi_k[0].copy()  # the current kind's transition and correction (work copies)
    corr_cur = corr_k[0].copy()
    rc0, rc1, rc2, rc3, rc4, rc5 = rot[0, 0], rot[0, 1], rot[0, 2], rot[0, 3], rot[0, 4], rot[0, 5]
    step = 0
    sub = 0
    nsub_cur = 1
    # the loop visits t = 0 (forces only), then every (sub)step; a coarse step ends when sub == nsub_cur
    while True:
        if step > 0 or sub > 0:
            t_new = t + dtk
            if sub == nsub_cur:
                t_new = (step + 1) * dt_s  # exact at coarse boundaries
            # ---- angles at t_new (rotation recurrences, exact trig every 256 coarse steps) ----
            exact = (not const_speed) or (step + 1) % 256 == 0
            if exact:
                theta = shaft_angle(t_new, omega_rad_s, ramp_s)
                if need_shaft:
                    ct = math.cos(theta)
                    st = math.sin(theta)
                if has_ball:
                    cphi = math.cos(spin_ratio * theta)
                    sphi = math.sin(spin_ratio * theta)
            else:
                if need_shaft:
                    tmp = ct * rc2 - st * rc3
                    st = st * rc2 + ct * rc3
                    ct = tmp
                if has_ball:
                    tmp = cphi * rc4 - sphi * rc5
                    sphi = sphi * rc4 + cphi * rc5
                    cphi = tmp
            if cage_dyn == 0:
                if exact:
                    psi_c = cage0_rad + cage_ratio * theta
                    cc = math.cos(psi_c)
                    sc = math.sin(psi_c)
                else:
                    tmp = cc * rc0 - sc * rc1
                    sc = sc * rc0 + cc * rc1
                    cc = tmp
            else:
                dpsi = w_c * dtk
                psi_c += dpsi
                if exact:
                    cc = math.cos(psi_c)
                    sc = math.sin(psi_c)
                else:
                    d2 = dpsi * dpsi
                    r0c = 1.0 - 0.5 * d2 + d2 * d2 / 24.0
                    r1c = dpsi * (1.0 - d2 / 6.0 + d2 * d2 / 120.0)
                    tmp = cc * r0c - sc * r1c
                    sc = sc * r0c + cc * r1c
                    cc = tmp
            t = t_new
        # ---- contact forces at t ------------------------------------------------------
        # bound on the ring-mode displacement; the generalised forces start from zero here (a
        # loop that only zeroed gen compiled to a call of memset every step)
        gen[0] = 0.0
        gen[1] = 0.0
        if not modes_cover:
            for i in range(n_lin):
                gen[i] = 0.0
        wbound = 0.0
        io = iu_outer
        if bm:
            # the generalised forces start from the clear balls' centrifugal forces on the outer
            # ring, fc sum_j e^(i n psi_j) over the clear set of the last evaluation (order 1 on the
            # housing): its sums taken ball by ball (at the last evaluation's angles) after a change
            # of that set and every CLEAR_RESYNC evaluations, in between turned with the cage,
            # e^(i n dpsi) (the balls' own slip moves them by far less than the cage turns in that
            # time); the set's changes at this evaluation are added after the ball loop
            w_cg = w_c if cage_dyn != 0 else cage_ratio * shaft_speed(t, omega_rad_s, ramp_s)
            fc = m_ball * pitch_m * w_cg * w_cg * (t / unb_ramp_s if t < unb_ramp_s else 1.0)
            if syn_left <= 0:
                syn_left = clear_resync
                for n in range(syn_c.shape[0]):
                    syn_c[n] = 0.0
                    syn_s[n] = 0.0
                for j in range(nb):
                    if in_syn[j]:
                        cj = cos_b[j]
                        sj = sin_b[j]
                        syn_c[1] += cj
                        syn_s[1] += sj
                        cpn = cj  # cos(n psi), sin(n psi) by Chebyshev's recurrence
                        spn = sj
                        cpm = 1.0
                        spm = 0.0
                        c2 = cj + cj
                        for n in range(U2, nu_outer + U1):
                            cpn, spn, cpm, spm = c2 * cpn - cpm, c2 * spn - spm, cpn, spn
                            syn_c[n] += cpn
                            syn_s[n] += spn
                syn_cc = cc_last
                syn_sc = sc_last
            syn_left -= 1
            cdp = cc * syn_cc + sc * syn_sc  # the cage's turn since the sums: cos, sin
            sdp = sc * syn_cc - cc * syn_sc
            gen[0] = fc * (syn_c[1] * cdp - syn_s[1] * sdp)
            gen[1] = fc * (syn_s[1] * cdp + syn_c[1] * sdp)
            cpn = cdp
            spn = sdp
            cpm = 1.0
            spm = 0.0
            c2 = cdp + cdp
            for n in range(U2, nu_outer + U1):
                wbound += abs(qc[io]) + abs(qc[io + U1])
                cpn, spn, cpm, spm = c2 * cpn - cpm, c2 * spn - spm, cpn, spn
                gen[io] = fc * (syn_c[n] * cpn - syn_s[n] * spn)
                gen[io + U1] = fc * (syn_s[n] * cpn + syn_c[n] * spn)
                io += U2
        else:
            for _n in range(U2, nu_outer + U1):
                wbound += abs(qc[io]) + abs(qc[io + U1])
                gen[io] = 0.0
                gen[io + U1] = 0.0
                io += U2
        ii = iu_inner
        for _n in range(U2, nu_inner + U1):
            wbound += abs(qc[ii]) + abs(qc[ii + U1])
            gen[ii] = 0.0
            gen[ii + U1] = 0.0
            ii += U2
        fk = t * inv_slip_dt
        k0 = int(fk)
        if k0 >= nk - 1:
            k0 = nk - 2
        wk = fk - k0
        ex = 0.0
        ey = 0.0
        evx = 0.0
        evy = 0.0
        if runout_m != 0.0:
            cre = ct * cr - st * sr
            sre = st * cr + ct * sr
            wsh = shaft_speed(t, omega_rad_s, ramp_s)
            ex = runout_m * cre
            ey = runout_m * sre
            evx = -runout_m * wsh * sre
            evy = runout_m * wsh * cre
        dxs = xs + ex - qc[0]
        dys = ys + ey - qc[1]
        dvx = vpx + evx - vp[0]
        dvy = vpy + evy - vp[1]
        fx = 0.0
        fy = 0.0
        q_sum = 0.0
        k_dyn = 0.0
        for j in range(nb):
            s0 = slip[k0, j]
            s1 = slip[k0 + 1, j]
            eps = s0 + (s1 - s0) * wk
            cb = cc * beta_cos[j] - sc * beta_sin[j]
            sb = sc * beta_cos[j] + cc * beta_sin[j]
            e2 = eps * eps
            ce = 1.0 - 0.5 * e2 + e2 * e2 / 24.0
            se = eps * (1.0 - e2 / 6.0 + e2 * e2 / 120.0)
            cja = cb * ce - sb * se
            sja = sb * ce + cb * se
            cos_b[j] = cja
            sin_b[j] = sja
            u_b[j] = dxs * cja + dys * sja
            ball_force[j] = 0.0
        # an inner-race defect's direction at t (turned with the shaft), once for all balls
        for d in range(n_def):
            if def_type[d] == INNER:
                dir_c[d] = def_cos[d] * ct - def_sin[d] * st
                dir_s[d] = def_sin[d] * ct + def_cos[d] * st
        for j in range(nb):
            cj = cos_b[j]
            sj = sin_b[j]
            u = u_b[j]
            rb = r0_m + u + wbound + film_max
            if rb <= 0.0 or rb * rb + axial_m * axial_m <= a0_m * a0_m:
                if not bm:
                    continue
                if not dyn[j]:
                    # clear of the inner race: the ball rides on the outer one with the centrifugal
                    # force alone (in the clear balls' sums that the generalised forces start from)
                    clear[j] = True
                    continue
            du = dvx * cj + dvy * sj
            uom = 0.0
            vom = 0.0
            # cos(n psi), sin(n psi) by recurrence (in registers, kept for the force loops below)
            # (Chebyshev's recurrence: cos n x = 2 cos x cos (n-1) x - cos (n-2) x, and sin alike:
            # one multiply-add per term on the dependency chain)
            ck = cj
            sk = sj
            cm = 1.0
            sm = 0.0
            c2 = cj + cj
            io = iu_outer
            for n in range(U2, nu_outer + U1):
                ck, sk, cm, sm = c2 * ck - cm, c2 * sk - sm, ck, sk
                cn[n] = ck
                sn[n] = sk
                wq = qc[io] * ck + qc[io + U1] * sk
                wv = vp[io] * ck + vp[io + U1] * sk
                io += U2
                u -= wq
                du -= wv
                uom += wq  # the outer ring's own displacement at the ball (balls with mass)
                vom += wv
            for n in range(nu_outer + U1, nu_inner + U1):
                ck, sk, cm, sm = c2 * ck - cm, c2 * sk - sm, ck, sk
                cn[n] = ck
                sn[n] = sk
            ii = iu_inner
            for n in range(U2, nu_inner + U1):
                u += qc[ii] * cn[n] + qc[ii + U1] * sn[n]
                du += vp[ii] * cn[n] + vp[ii + U1] * sn[n]
                ii += U2
            drop = 0.0
            drop_o = 0.0
            for d in range(n_def):
                typ = def_type[d]
                if typ == OUTER:
                    cd = def_cos[d]
                    sd = def_sin[d]
                    if cj * cd + sj * sd > def_wincos[d]:
                        x = def_arc_radius[d] * math.asin(max(-1.0, min(1.0, sj * cd - cj * sd)))
                        dd = spall_drop(x, def_half[d], def_depth[d], def_edge[d], def_rx_outer[d])
                        drop += dd
                        drop_o += dd
                elif typ == INNER:
                    cd = dir_c[d]
                    sd = dir_s[d]
                    if cj * cd + sj * sd > def_wincos[d]:
                        x = def_arc_radius[d] * math.asin(max(-1.0, min(1.0, sj * cd - cj * sd)))
                        drop += spall_drop(x, def_half[d], def_depth[d], def_edge[d], def_rx_inner[d])
                elif def_ball[d] == j:
                    g0 = def_gate[k0, d]
                    gate = g0 + (def_gate[k0 + 1, d] - g0) * wk
                    cd = def_cos[d] * cphi - def_sin[d] * sphi
                    sd = def_sin[d] * cphi + def_cos[d] * sphi
                    p0 = def_phase[k0, d]
                    dp = p0 + (def_phase[k0 + 1, d] - p0) * wk
                    if dp != 0.0:
                        cp = math.cos(dp)
                        sp = math.sin(dp)
                        tmp = cd * cp - sd * sp
                        sd = sd * cp + cd * sp
                        cd = tmp
                    if cd > def_wincos[d]:
                        x = def_arc_radius[d] * math.asin(max(-1.0, min(1.0, sd)))
                        dd = gate * spall_drop(x, def_half[d], def_depth[d], def_edge[d], def_rx_outer[d])
                        drop += dd
                        drop_o += dd
                    elif -cd > def_wincos[d]:
                        x = def_arc_radius[d] * math.asin(max(-1.0, min(1.0, -sd)))
                        drop += gate * spall_drop(x, def_half[d], def_depth[d], def_edge[d], def_rx_inner[d])
            it, wt = table_index(n_tab, -sj)
            iu = np.uint64(it)  # unsigned: no wraparound code
            iu1 = iu + U1
            r = r0_m + u - drop + film_tab[iu] + (film_tab[iu1] - film_tab[iu]) * wt
            if axial_m == 0.0:
                a = r
                ratio = 1.0
            else:
                a = math.sqrt(r * r + axial_m * axial_m)
                ratio = r / a
                a_axial[j] = a  # a store keeps this a branch: not computed and discarded when radial
            delta = a - a0_m
            if bm:
                clear[j] = False
                # ---- a ball with mass between its two contacts ----
                # along the contact line, at cos(alpha) = ratio to the radial direction (1 when
                # radial): the raceways' radial motion and the drops projected on it, the total
                # approach of the two contacts that of the massless ball (delta), the centrifugal
                # force's component; the contact loads' radial components ratio x load
                uo = (qc[0] * cj + qc[1] * sj + uom) * ratio
                vo = (vp[0] * cj + vp[1] * sj + vom) * ratio
                dul = du * ratio
                dro = drop_o * ratio
                fcl = fc * ratio
                kapf = kappa_tab[iu] + (kappa_tab[iu1] - kappa_tab[iu]) * wt
                c_ehl = cehl_tab[iu] + (cehl_tab[iu1] - cehl_tab[iu]) * wt  # two films in series
                if dyn[j]:
                    if axial_m == 0.0:
                        hf = film_tab[iu] + (film_tab[iu1] - film_tab[iu]) * wt
                        ui = u + uo
                        dri = drop - drop_o
                        gap = r0_m - a0_m + hf
                    else:
                        ui = delta + uo + dro  # the inner deflection delta - (zb - uo - dro)
                        dri = 0.0
                        gap = 0.0
                    q_i, q_o, kt_i, kt_o, _ = _ball_contacts(
                        zb[j], vzb[j], h * inv_mb, ui, uo, dul + vo, vo, dri, dro,
                        gap, k_in * kapf, k_out * kapf, eta_ball, 2.0 * c_ehl, fcl,
                    )  # fmt: skip
                    fb[j] = q_i - q_o + fcl
                    if kt_i + kt_o > 0.0:
                        k_dyn += kt_i * kt_o / (kt_i + kt_o)
                else:
                    f_el = 0.0
                    f = 0.0
                    if delta > 0.0:
                        sq = math.sqrt(delta)
                        kap = k_total * kapf
                        f_el = kap * delta * sq
                        f = f_el + (eta_over_omega * 1.5 * kap * sq + c_ehl) * dul
                        k_dyn += 1.5 * kap * sq
                    q_i, q_o = _quasi_static_split(f, fcl, s_i)
                    st_qel[j] = f_el
                    st_uo[j] = uo
                    st_vo[j] = vo
                    st_vi[j] = dul + vo
                    st_dropo[j] = dro
                    st_ko[j] = k_out * kapf
                    st_fc[j] = fcl
                ball_force[j] = q_i
                q_sum += q_i
                fx -= q_i * ratio * cj
                fy -= q_i * ratio * sj
                _add_ball_forces(
                    gen, q_o * ratio, q_i * ratio, cj, sj, cn, sn, i_outer, n_outer, i_inner, n_inner
                )
                continue
            if delta <= 0.0:
                continue
            sq = math.sqrt(delta)
            kap = k_total * (kappa_tab[iu] + (kappa_tab[iu1] - kappa_tab[iu]) * wt)
            damp = eta_over_omega * 1.5 * kap * sq + cehl_tab[iu] + (cehl_tab[iu1] - cehl_tab[iu]) * wt
            f = kap * delta * sq + damp * du * ratio
            if f <= 0.0:
                continue
            ball_force[j] = f
            q_sum += f
            k_dyn += 1.5 * kap * sq
            fr = f * ratio
            fx -= fr * cj
            fy -= fr * sj
            _add_ball_forces(gen, fr, fr, cj, sj, cn, sn, i_outer, n_outer, i_inner, n_inner)
        if bm:
            # a ball that joined (left) the clear set at this evaluation: its centrifugal force added
            # (taken off) at its angle now, and the sums taken again at the next evaluation
            for j in range(nb):
                if clear[j] != in_syn[j]:
                    in_syn[j] = clear[j]
                    syn_left = 0
                    fj = fc if clear[j] else -fc
                    cj = cos_b[j]
                    sj = sin_b[j]
                    gen[0] += fj * cj
                    gen[1] += fj * sj
                    cpn = cj
                    spn = sj
                    cpm = 1.0
                    spm = 0.0
                    c2 = cj + cj
                    io = iu_outer
                    for _n in range(U2, nu_outer + U1):
                        cpn, spn, cpm, spm = c2 * cpn - cpm, c2 * spn - spm, cpn, spn
                        gen[io] += fj * cpn
                        gen[io + U1] += fj * spn
                        io += U2
            cc_last = cc
            sc_last = sc
        # ---- the cage: traction of the loaded balls against the drag (implicit in omega) ----
        if cage_dyn != 0 and (step > 0 or sub > 0):
            w_kin = cage_ratio * shaft_speed(t, omega_rad_s, ramp_s)
            if w_kin > 0.0:
                inv_wk = inv_w_kin if const_speed else 1.0 / w_kin
                s_rr = 1.0 - w_c * inv_wk
                # the traction curve mu(s) = trac_mu (1 - exp(-|s| / s_c)) sign(s) and its slope
                # d mu / d s; exp(-|s| / s_c) from the last evaluation's value times exp(-da) to
                # fifth order when the exponent moved by |da| < 1e-3 (truncation below da^5 / 120 <
                # 1e-17, relatively), a call of exp every 64 evaluations and after a larger move
                a_tr = abs(s_rr) / trac_sc
                da = a_tr - a_prev
                if exp_left > 0 and abs(da) < 1e-3:
                    e_tr = e_prev * (1.0 - da * (1.0 - da * (0.5 - da * (1.0 / 6.0 - da * (1.0 / 24.0)))))
                    exp_left -= 1
                else:
                    e_tr = math.exp(-a_tr)
                    exp_left = 63
                a_prev = a_tr
                e_prev = e_tr
                mu = trac_mu * (1.0 - e_tr)
                if s_rr < 0.0:
                    mu = -mu
                dmu = trac_mu / trac_sc * e_tr
                torque = pitch_m * q_sum * mu - drag_nm
                dtdw = pitch_m * q_sum * dmu * inv_wk  # -d torque / d omega_cage
                w_c += dtk * torque / (cage_inertia + dtk * dtdw)
            else:
                w_c = 0.0
        # ---- the force on the shaft at t (also that of the next step's first half kick) ------
        ux = fx + fx_shaft
        uy = fy + fy_shaft
        if need_shaft:
            sc2 = shaft_speed(t, omega_rad_s, ramp_s) / omega_rad_s
            amp = unb_n * sc2 * sc2 * (t / unb_ramp_s if t < unb_ramp_s else 1.0)
            ux += amp * (ct * cu - st * su)
            uy += amp * (st * cu + ct * su)
        if k_support != 0.0:
            ux -= k_support * (xs - x0) + c_support * vpx
            uy -= k_support * (ys - y0) + c_support * vpy
        # ---- the half kick ending this (sub)step and, with the same forces, the next one's
        # first half kick and exact linear drift, fused in one pass over the linear DOFs; at the
        # end of a coarse step the next step's kind is chosen first (it needs only the state at
        # t) and its step size and transition used for the next kick and drift ----------------
        if (step > 0 or sub > 0) and sub < nsub_cur:
            # inside a coarse step: the same step size
            vxs += h * ux * inv_ms
            vxs += h * ux * inv_ms
            vys += h * uy * inv_ms
            vys += h * uy * inv_ms
            xs += dtk * vxs
            ys += dtk * vys
            vpx = vxs + h * ux * inv_ms
            vpy = vys + h * uy * inv_ms
            for i in range(n_lin):
                qi = q[i]
                kick = h * gen[i] * lin_minv[i]
                vi = (v[i] + kick) + kick
                qn = phi_cur[i, 0] * qi + phi_cur[i, 1] * vi
                vn = phi_cur[i, 2] * qi + phi_cur[i, 3] * vi
                q[i] = qn
                v[i] = vn
                qc[i] = corr_cur[i] * qn
                vp[i] = vn + kick
            if bm and any_dyn:
                for j in range(nb):
                    if dyn[j]:
                        kb = h * fb[j] * inv_mb
                        vb = (vzb[j] + kb) + kb
                        zb[j] += dtk * vb
                        vzb[j] = vb
            sub += 1
            continue
        first = step == 0 and sub == 0
        if not first:
            step += 1
            rec_left -= 1
            if rec_left == 0 and ir < n_rec:
                rec_left = rec_every
                mean_rate = 0.0  # the balls' mean slip rate at the last evaluation
                for j in range(nb):
                    mean_rate += slip[k0 + 1, j] - slip[k0, j]
                for j in range(nb):
                    rec_force[ir, j] = ball_force[j]
                w_rec = w_c if cage_dyn != 0 else cage_ratio * shaft_speed(t, omega_rad_s, ramp_s)
                rec_cage[ir] = w_rec + mean_rate * inv_slip_dt / nb
                rec_shaft[ir, 0] = xs
                rec_shaft[ir, 1] = ys
                ir += 1
            if step >= n_steps:
                a_sens = 0.0
                for i in range(n_lin):
                    a_sens += sens_w[i] * ((v[i] + h * gen[i] * lin_minv[i]) - v_start[i]) * inv_dt
                acc[step - 1] = a_sens
                break
        h_end = 0.0 if first else h  # the ending step's half step (none at t = 0)
        # ---- the next coarse step: refine it when a ball is on or near a defect ---------
        refine = False
        for d in range(n_def if any_window and not bm else 0):
            typ = def_type[d]
            cd, sd = _defect_axis(
                typ, def_cos[d], def_sin[d], ct, st, cphi, sphi, def_phase[k0, d], def_phase[k0 + 1, d], wk
            )
            if typ == OUTER or typ == INNER:
                near = -2.0  # the largest cosine of a ball's angle to the defect
                for j in range(nb):
                    near = max(near, cos_b[j] * cd + sin_b[j] * sd)
                if near > def_refcos[d]:
                    refine = True
            elif abs(cd) > def_refcos[d]:
                refine = True
            if refine:
                break
        if bm and any_window:
            # each ball is a body while it is in a refinement window, else it follows its contacts
            # (a refinement window holds a ball: the step is refined); in_win is all False between
            # coarse steps, and the balls are visited only when one is in a window or was a body
            any_in = any_dyn
            for d in range(n_def):
                typ = def_type[d]
                cd, sd = _defect_axis(
                    typ,
                    def_cos[d],
                    def_sin[d],
                    ct,
                    st,
                    cphi,
                    sphi,
                    def_phase[k0, d],
                    def_phase[k0 + 1, d],
                    wk,
                )
                if typ == OUTER or typ == INNER:
                    for j in range(nb):
                        if cos_b[j] * cd + sin_b[j] * sd > def_refcos[d]:
                            in_win[j] = True
                            any_in = True
                elif abs(cd) > def_refcos[d] and 0 <= def_ball[d] < nb:
                    in_win[def_ball[d]] = True
                    any_in = True
            any_dyn = False
            for j in range(nb if any_in else 0):
                inwin = in_win[j]
                in_win[j] = False
                if inwin and not dyn[j] and clear[j]:
                    # a window opens 2.5 coarse steps before a defect: no drop yet, no inner load
                    uo, vo = _outer_raceway(cos_b[j], sin_b[j], qc, vp, i_outer, n_outer)
                    it, wt = table_index(n_tab, -sin_b[j])
                    iu = np.uint64(it)  # unsigned: no wraparound code
                    iu1 = iu + U1
                    ko = k_out * (kappa_tab[iu] + (kappa_tab[iu1] - kappa_tab[iu]) * wt)
                    rc = 1.0  # cos(alpha) of its contact line (the rigid-body approach only)
                    if axial_m != 0.0:
                        rr = max(r0_m + u_b[j], 0.0)
                        rc = rr / math.sqrt(rr * rr + axial_m * axial_m)
                    zb[j], vzb[j] = _ball_start(0.0, fc * rc, s_i, ko, uo * rc, 0.0, vo * rc, vo * rc)
                    fb[j] = 0.0
                elif inwin and not dyn[j]:
                    zb[j], vzb[j] = _ball_start(
                        st_qel[j], st_fc[j], s_i, st_ko[j], st_uo[j], st_dropo[j], st_vo[j], st_vi[j]
                    )
                    fb[j] = 0.0
                dyn[j] = inwin
                if inwin:
                    refine = True
                    any_dyn = True
        kind_prev = kind
        kind = 0
        if refine:
            kind = 1  # a ball at a defect edge: the edge rule's step
            hold_left = refine_hold
        elif hold_left > 0:
            kind = 2  # the impact rings down: half the coarse step
            hold_left -= 1
        elif k_dyn > k_stiff_safe:
            # the contacts stiffen the ring modes: half steps while the stiffest one is too fast
            # (only checked above a bound a little below the smallest k_dyn that can trigger it)
            for i in range(2, n_lin):
                if mode_w2[i] + k_dyn * lin_minv[i] > stab_w2:
                    kind = 2
                    break
        nsub_cur = nsub_k[kind]
        if nsub_cur > 1:
            n_refined += 1
        switched = kind != kind_prev
        if switched:
            dtk = dt_s / nsub_cur
            h = 0.5 * dtk
            rc0, rc1, rc2 = rot[kind, 0], rot[kind, 1], rot[kind, 2]
            rc3, rc4, rc5 = rot[kind, 3], rot[kind, 4], rot[kind, 5]
        # the ending kick (not at t = 0), the sensor's mean acceleration over the coarse step, then
        # at a switch of step size the state mapped onto the new step's quasi-static bias x/tan(x)
        # (corrected in what the contacts see: they see the same positions, nothing rings), the
        # next step's first half kick and exact drift
        vxs += h_end * ux * inv_ms
        vys += h_end * uy * inv_ms
        vxs += h * ux * inv_ms
        vys += h * uy * inv_ms
        xs += dtk * vxs
        ys += dtk * vys
        vpx = vxs + h * ux * inv_ms
        vpy = vys + h * uy * inv_ms
        a_sens = 0.0
        if switched:
            for i in range(n_lin):
                q[i] *= corr_k[kind_prev, i] / corr_k[kind, i]
                corr_cur[i] = corr_k[kind, i]
                for c in range(4):
                    phi_cur[i, c] = phi_k[kind, i, c]
        for i in range(n_lin):
            ve = v[i] + h_end * gen[i] * lin_minv[i]
            a_sens += sens_w[i] * (ve - v_start[i]) * inv_dt
            v_start[i] = ve
            qi = q[i]
            kick = h * gen[i] * lin_minv[i]
            vi = ve + kick
            qn = phi_cur[i, 0] * qi + phi_cur[i, 1] * vi
            vn = phi_cur[i, 2] * qi + phi_cur[i, 3] * vi
            q[i] = qn
            v[i] = vn
            qc[i] = corr_cur[i] * qn
            vp[i] = vn + kick
        if not first:
            acc[step - 1] = a_sens
        if bm and any_dyn:
            # (a ball that became a body at this step has fb = 0: its kicks add nothing)
            for j in range(nb):
                if dyn[j]:
                    vb = vzb[j] + h_end * fb[j] * inv_mb
                    vb += h * fb[j] * inv_mb
                    zb[j] += dtk * vb
                    vzb[j] = vb
        sub = 1
    return acc, rec_force, rec_cage, rec_shaft, n_refined
