"""Numba kernels of the FRBD simulator. Conventions: float64 arrays, SI units, 0-based indices,
no Python objects. Each kernel has a readable twin (``contact.py``, ``defects.py``, or the slow
reference in ``tests/reference_model.py``) that the tests compare it with.

Geometry: x to the right (3 o'clock), y up (12 o'clock); angles psi counter-clockwise from +x.
The load zone centre is at psi = -pi/2 (6 o'clock). Radial displacements are positive outward.

Integration: Strang splitting ("kick-drift-kick"). Half a step of the nonlinear contact forces
(kick), then the exact flow of every linear degree of freedom (free shaft mass; housing and
ring modes as damped oscillators, advanced by their 2x2 state-transition matrices, so the stiff
ring modes are stable at any step), then the contact forces at the new state and another half
kick. Second order in dt; one contact-force evaluation per step.
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit
from numba.core import cgutils, types
from numba.extending import intrinsic

OUTER, INNER, BALL = 0, 1, 2
# unsigned indices for the ring-mode loops: numba adds negative-index wraparound code to every
# access with a signed index the compiler cannot prove non-negative (i_outer + 2 (n - 2))
U1 = np.uint64(1)
U2 = np.uint64(2)


@intrinsic
def fma(typingctx, a, b, c):
    """a * b + c rounded once (LLVM's llvm.fma.f64: the FMA instruction, or libm's fma without one)."""
    if not all(isinstance(x, types.Float) for x in (a, b, c)):
        return None
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        vals = [context.cast(builder, v, t, types.float64) for v, t in zip(args, signature.args, strict=True)]
        fnty = ir.FunctionType(ir.DoubleType(), [ir.DoubleType()] * 3)
        return builder.call(cgutils.get_or_insert_function(builder.module, fnty, "llvm.fma.f64"), vals)

    return sig, codegen


# reciprocals of the slip polynomial's divisors, rounded to nearest: 1/3 and 1/15 (times powers of two)
# within 2^-54 and 2^-56 of the exact value, relatively, which makes x * INV a faithful quotient
INV6 = 1.0 / 6.0
INV24 = 1.0 / 24.0
INV120 = 1.0 / 120.0


@njit(cache=True, error_model="numpy", inline="always")
def div_by(x, b, inv_b):
    """x / b, the correctly rounded quotient bit for bit, without a division (b = 6, 24 or 120 and
    inv_b its rounded reciprocal; a division costs a vectorised loop 8 cycles per 4 lanes, this
    three multiply-adds). q = x inv_b is within one ulp of x / b (inv_b's relative error is below
    2^-54), the remainder x - q b is then exact with a fused multiply-add, and q + r inv_b rounded
    once is x / b correctly rounded (Markstein's theorem; tests/test_simulator.py checks it
    against the division over every binade). It needs x / b normal (x > 2^-1015): below that the
    quotient may be off by an ulp of a subnormal, which in the slip polynomial is absorbed where
    it is added to 1 (docstring of :func:`integrate`)."""
    q = x * inv_b
    r = fma(-q, b, x)
    return fma(r, inv_b, q)


# The helpers the v2 kernel shares with this one (spall_drop, table_index, shaft_angle, shaft_speed)
# are inlined at numba IR level, so that each kernel compiles them with its own flags. Linked as
# compiled functions they were compiled once per cache, by whichever kernel a process compiled first:
# the v1 kernel's output then differed by 1e-13 of its scale (and the v2 kernel's, far more where a
# chattering ball amplifies it) between a cache warmed by v1 and one warmed by v2 (measured on
# 2026-12-17; tests/test_simulator_v2.py compiles both orders in fresh caches).
@njit(cache=True, error_model="numpy", inline="always")
def spall_drop(x_m, half_length_m, depth_m, edge_radius_m, radius_m):
    """Extra clearance of an arc-edged pit at arc length x from its centre (twin: defects.spall_drop_m)."""
    ax = abs(x_m)
    if ax >= half_length_m:
        return 0.0
    rr = radius_m + edge_radius_m
    d = half_length_m - ax
    if d >= rr:
        return depth_m  # a pit longer than the ball: it can reach the bottom
    v = rr - math.sqrt(rr * rr - d * d)
    return v if v < depth_m else depth_m


@njit(cache=True, error_model="numpy", inline="always")
def table_index(n, x):
    """Index and weight of x in [-1, 1] on a uniform table of n points."""
    f = (x + 1.0) * 0.5 * (n - 1)
    if f <= 0.0:
        return 0, 0.0
    if f >= n - 1:
        return n - 2, 1.0
    i = int(f)
    return i, f - i


@njit(cache=True, error_model="numpy", inline="always")
def shaft_angle(t, omega_rad_s, ramp_s):
    """Shaft angle for a linear speed ramp from rest over ramp_s (0: constant speed)."""
    if ramp_s <= 0.0:
        return omega_rad_s * t
    if t < ramp_s:
        return 0.5 * omega_rad_s * t * t / ramp_s
    return omega_rad_s * (t - 0.5 * ramp_s)


@njit(cache=True, error_model="numpy", inline="always")
def shaft_speed(t, omega_rad_s, ramp_s):
    if ramp_s <= 0.0 or t >= ramp_s:
        return omega_rad_s
    return omega_rad_s * t / ramp_s


@njit(cache=True, error_model="numpy")
def table_segment(tab, t):
    """Index k of the knot row with tab[k, 0] <= t < tab[k + 1, 0] (bisection; 0 before the first
    knot, the last row after the last knot)."""
    n = tab.shape[0]
    if t < tab[0, 0]:
        return 0
    lo = 0
    hi = n - 1
    if t >= tab[hi, 0]:
        return hi
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if tab[mid, 0] <= t:
            lo = mid
        else:
            hi = mid
    return lo


@njit(cache=True, error_model="numpy")
def profile_angle(t, tab):
    """Shaft angle (rad) at t of a piecewise-linear speed profile, rows (time s, omega rad/s, angle
    rad at the knot): exact for the linear speed between knots, constant speed after the last
    (:func:`frbd_data.physics.profiles.angle_from_table` is its vectorised twin)."""
    k = table_segment(tab, t)
    dtk = t - tab[k, 0]
    slope = 0.0
    if k + 1 < tab.shape[0] and dtk >= 0.0:
        slope = (tab[k + 1, 1] - tab[k, 1]) / (tab[k + 1, 0] - tab[k, 0])
    return tab[k, 2] + tab[k, 1] * dtk + 0.5 * slope * dtk * dtk


@njit(cache=True, error_model="numpy")
def profile_value(t, tab):
    """Value at t of a piecewise-linear table, rows (time s, value, ...), constant outside it."""
    k = table_segment(tab, t)
    if k + 1 < tab.shape[0] and t >= tab[k, 0]:
        w = (t - tab[k, 0]) / (tab[k + 1, 0] - tab[k, 0])
        return tab[k, 1] + (tab[k + 1, 1] - tab[k, 1]) * w
    return tab[k, 1]


@njit(cache=True, error_model="numpy")
def shaft_angle_at(t, omega_rad_s, ramp_s, speed_tab):
    """Shaft angle: the speed profile when ``speed_tab`` has rows, else :func:`shaft_angle`."""
    if speed_tab.shape[0] > 0:
        return profile_angle(t, speed_tab)
    return shaft_angle(t, omega_rad_s, ramp_s)


@njit(cache=True, error_model="numpy")
def shaft_speed_at(t, omega_rad_s, ramp_s, speed_tab):
    """Shaft speed (rad/s): the speed profile when ``speed_tab`` has rows, else :func:`shaft_speed`."""
    if speed_tab.shape[0] > 0:
        return profile_value(t, speed_tab)
    return shaft_speed(t, omega_rad_s, ramp_s)


@njit(cache=True, error_model="numpy")
def integrate_span(
    step0,
    step1,
    state,
    lin_state,
    acc,
    acc_start,
    rec_force,
    rec_cage,
    rec_shaft,
    rec_start,
    n_rec,
    n_steps,
    dt_s,
    rec_every,
    m_shaft,
    fx_shaft,
    fy_shaft,
    x0,
    y0,
    lin_phi,
    lin_minv,
    lin_corr,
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
    speed_tab,
    load_tab,
):
    """Steps ``step0`` to ``step1 - 1`` of :func:`integrate`'s loop (its step ``s`` writes the sensor
    acceleration acc[s - 1 - acc_start] and its record ``k`` (of ``n_rec`` in all) rec_*[k -
    rec_start]), from and into the carried state: ``lin_state`` (5, n_lin) the linear DOFs' q, qc,
    v, v_prev, vp and ``state`` (14,) the shaft's predicted velocity, the cage, shaft and spin
    rotations (cos, sin), the shaft position and velocity, the records written and the steps to
    the next. Consecutive spans reproduce one call over their union bit for bit (the loop and its
    arithmetic are the same; :func:`init_state` gives the state at step 0)."""
    n_lin = lin_phi.shape[0]
    nb = beta_cos.shape[0]
    n_def = def_type.shape[0]
    q = lin_state[0].copy()
    qc = lin_state[1].copy()
    v = lin_state[2].copy()
    gen = np.zeros(n_lin)
    v_prev = lin_state[3].copy()
    vp = lin_state[4].copy()
    vpx = state[0]
    vpy = state[1]
    cos_b = np.zeros(nb)
    sin_b = np.zeros(nb)
    u_b = np.zeros(nb)
    ball_force = np.zeros(nb)
    n_max = max(n_outer, n_inner, 1)
    iu_outer = np.uint64(i_outer)  # first mode DOF of each ring and the highest order, unsigned
    iu_inner = np.uint64(i_inner)
    nu_outer = np.uint64(n_outer)
    nu_inner = np.uint64(n_inner)
    cn = np.zeros(n_max + 1)
    sn = np.zeros(n_max + 1)
    has_inner = False
    has_ball = False
    for d in range(n_def):
        if def_type[d] == INNER:
            has_inner = True
        elif def_type[d] == BALL:
            has_ball = True
    film_max = 0.0
    for i in range(film_tab.shape[0]):
        film_max = max(film_max, film_tab[i])
    nk = slip.shape[0]
    n_tab = film_tab.shape[0]
    inv_slip_dt = 1.0 / slip_dt_s
    inv_dt = 1.0 / dt_s
    # constant speed: angles advance by fixed rotations (exact trig re-synchronised every 1024 steps)
    const_speed = ramp_s <= 0.0 and speed_tab.shape[0] == 0
    has_load_tab = load_tab.shape[0] > 0
    rot_c = math.cos(omega_rad_s * cage_ratio * dt_s)
    rot_s = math.sin(omega_rad_s * cage_ratio * dt_s)
    rot_ct = math.cos(omega_rad_s * dt_s)
    rot_st = math.sin(omega_rad_s * dt_s)
    rot_cp = math.cos(omega_rad_s * spin_ratio * dt_s)
    rot_sp = math.sin(omega_rad_s * spin_ratio * dt_s)
    cc = state[2]
    sc = state[3]
    ct = state[4]
    st = state[5]
    cphi = state[6]
    sphi = state[7]
    xs = state[8]
    ys = state[9]
    vxs = state[10]
    vys = state[11]
    fx = 0.0
    fy = 0.0
    inv_ms = 1.0 / m_shaft
    h = 0.5 * dt_s
    ir = int(state[12])  # records written so far
    rec_left = int(state[13])  # steps to the next record (a counter, not step % rec_every)
    for step in range(step0, step1):
        t = step * dt_s
        if has_load_tab:
            fy_shaft = profile_value(t, load_tab)  # the load profile's vertical force at t
        # ---- contact forces at t --------------------------------------------------------
        if not const_speed or step % 1024 == 0:
            theta = shaft_angle_at(t, omega_rad_s, ramp_s, speed_tab)
            psi_c = cage0_rad + cage_ratio * theta
            cc = math.cos(psi_c)
            sc = math.sin(psi_c)
            if has_inner:
                ct = math.cos(theta)
                st = math.sin(theta)
            if has_ball:
                cphi = math.cos(spin_ratio * theta)
                sphi = math.sin(spin_ratio * theta)
        else:
            tmp = cc * rot_c - sc * rot_s
            sc = sc * rot_c + cc * rot_s
            cc = tmp
            if has_inner:
                tmp = ct * rot_ct - st * rot_st
                st = st * rot_ct + ct * rot_st
                ct = tmp
            if has_ball:
                tmp = cphi * rot_cp - sphi * rot_sp
                sphi = sphi * rot_cp + cphi * rot_sp
                cphi = tmp
        # bound on the ring-mode displacement, to skip balls that cannot touch; the modes'
        # generalised forces start from zero here (a loop that only zeroed gen compiled to a call
        # of memset every step, 8 % of the kernel's time; gen[0] and gen[1] are set at the end)
        wbound = 0.0
        io = iu_outer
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
        dxs = xs - qc[0]
        dys = ys - qc[1]
        dvx = vpx - vp[0]
        dvy = vpy - vp[1]
        fx = 0.0
        fy = 0.0
        gh0 = 0.0  # the housing's generalised forces, gen[0] and gen[1], in registers
        gh1 = 0.0
        # ball angles and rigid-body approach: a branch-free loop the compiler vectorises
        for j in range(nb):
            s0 = slip[k0, j]
            s1 = slip[k0 + 1, j]
            eps = s0 + (s1 - s0) * wk
            cb = cc * beta_cos[j] - sc * beta_sin[j]
            sb = sc * beta_cos[j] + cc * beta_sin[j]
            e2 = eps * eps
            # e2 * e2 / 24, e2 / 6, e2 * e2 / 120 (the same bits, see div_by)
            ce = 1.0 - 0.5 * e2 + div_by(e2 * e2, 24.0, INV24)
            se = eps * (1.0 - div_by(e2, 6.0, INV6) + div_by(e2 * e2, 120.0, INV120))
            cja = cb * ce - sb * se
            sja = sb * ce + cb * se
            cos_b[j] = cja
            sin_b[j] = sja
            u_b[j] = dxs * cja + dys * sja
            ball_force[j] = 0.0
        for j in range(nb):
            cj = cos_b[j]
            sj = sin_b[j]
            u = u_b[j]
            rb = r0_m + u + wbound + film_max
            if rb <= 0.0 or rb * rb + axial_m * axial_m <= a0_m * a0_m:
                continue  # out of contact whatever the ring modes and defects do
            du = dvx * cj + dvy * sj
            # cos(n psi), sin(n psi) by recurrence (in registers, kept for the force loops below)
            ck = cj
            sk = sj
            io = iu_outer
            for n in range(U2, nu_outer + U1):
                ck, sk = ck * cj - sk * sj, sk * cj + ck * sj
                cn[n] = ck
                sn[n] = sk
                u -= qc[io] * ck + qc[io + U1] * sk
                du -= vp[io] * ck + vp[io + U1] * sk
                io += U2
            for n in range(nu_outer + U1, nu_inner + U1):
                ck, sk = ck * cj - sk * sj, sk * cj + ck * sj
                cn[n] = ck
                sn[n] = sk
            ii = iu_inner
            for n in range(U2, nu_inner + U1):
                u += qc[ii] * cn[n] + qc[ii + U1] * sn[n]
                du += vp[ii] * cn[n] + vp[ii + U1] * sn[n]
                ii += U2
            drop = 0.0
            for d in range(n_def):
                typ = def_type[d]
                if typ == OUTER:
                    cd = def_cos[d]
                    sd = def_sin[d]
                    if cj * cd + sj * sd > def_wincos[d]:
                        x = def_arc_radius[d] * math.asin(max(-1.0, min(1.0, sj * cd - cj * sd)))
                        drop += spall_drop(x, def_half[d], def_depth[d], def_edge[d], def_rx_outer[d])
                elif typ == INNER:
                    cd = def_cos[d] * ct - def_sin[d] * st
                    sd = def_sin[d] * ct + def_cos[d] * st
                    if cj * cd + sj * sd > def_wincos[d]:
                        x = def_arc_radius[d] * math.asin(max(-1.0, min(1.0, sj * cd - cj * sd)))
                        drop += spall_drop(x, def_half[d], def_depth[d], def_edge[d], def_rx_inner[d])
                elif def_ball[d] == j:
                    # defect spin angle on the ball: 0 faces the outer race, pi the inner race;
                    # the gate (1: on the contact track) follows the spin-axis wander
                    g0 = def_gate[k0, d]
                    gate = g0 + (def_gate[k0 + 1, d] - g0) * wk
                    cd = def_cos[d] * cphi - def_sin[d] * sphi
                    sd = def_sin[d] * cphi + def_cos[d] * sphi
                    p0 = def_phase[k0, d]
                    dp = p0 + (def_phase[k0 + 1, d] - p0) * wk  # spin slip: phase lag of the ball
                    if dp != 0.0:
                        cp = math.cos(dp)
                        sp = math.sin(dp)
                        tmp = cd * cp - sd * sp
                        sd = sd * cp + cd * sp
                        cd = tmp
                    if cd > def_wincos[d]:
                        x = def_arc_radius[d] * math.asin(max(-1.0, min(1.0, sd)))
                        drop += gate * spall_drop(x, def_half[d], def_depth[d], def_edge[d], def_rx_outer[d])
                    elif -cd > def_wincos[d]:
                        x = def_arc_radius[d] * math.asin(max(-1.0, min(1.0, -sd)))
                        drop += gate * spall_drop(x, def_half[d], def_depth[d], def_edge[d], def_rx_inner[d])
            # film tables at x = cos(angle from the load-zone centre) = -sin(psi)
            it, wt = table_index(n_tab, -sj)
            iu = np.uint64(it)  # unsigned: no wraparound code
            iu1 = iu + U1
            r = r0_m + u - drop + film_tab[iu] + (film_tab[iu1] - film_tab[iu]) * wt  # film closes the gap
            if axial_m == 0.0:
                # radial: a = r and the ratio r / a is 1, and x * 1.0 is x exactly, so the two
                # multiplications by it are left out (they were on the critical path)
                delta = r - a0_m
                if delta <= 0.0:
                    continue
                sq = math.sqrt(delta)
                kap = k_total * (kappa_tab[iu] + (kappa_tab[iu1] - kappa_tab[iu]) * wt)
                damp = eta_over_omega * 1.5 * kap * sq + cehl_tab[iu] + (cehl_tab[iu1] - cehl_tab[iu]) * wt
                f = kap * delta * sq + damp * du
                if f <= 0.0:
                    continue
                fr = f
            else:
                a = math.sqrt(r * r + axial_m * axial_m)
                ratio = r / a
                delta = a - a0_m
                if delta <= 0.0:
                    continue
                sq = math.sqrt(delta)
                kap = k_total * (kappa_tab[iu] + (kappa_tab[iu1] - kappa_tab[iu]) * wt)
                damp = eta_over_omega * 1.5 * kap * sq + cehl_tab[iu] + (cehl_tab[iu1] - cehl_tab[iu]) * wt
                f = kap * delta * sq + damp * du * ratio
                if f <= 0.0:
                    continue
                fr = f * ratio
            ball_force[j] = f
            fx -= fr * cj
            fy -= fr * sj
            gh0 += fr * cj
            gh1 += fr * sj
            io = iu_outer
            for n in range(U2, nu_outer + U1):
                gen[io] += fr * cn[n]
                gen[io + U1] += fr * sn[n]
                io += U2
            ii = iu_inner
            for n in range(U2, nu_inner + U1):
                gen[ii] -= fr * cn[n]
                gen[ii + U1] -= fr * sn[n]
                ii += U2
        gen[0] = gh0
        gen[1] = gh1
        # ---- end of contact forces ------------------------------------------------------
        # the half kick that ends this step and, with the same kick (the forces do not change in
        # between), the next step's first half kick and exact linear drift, in one pass over the
        # linear DOFs; qc: corrected positions seen by the contacts; vp: velocity at the end of
        # the next step, predicted with the last force (for damping). Step 0 only drifts.
        if step == 0:
            for i in range(n_lin):
                v_prev[i] = v[i]
                qi = q[i]
                kick = h * gen[i] * lin_minv[i]
                vi = v[i] + kick
                qn = lin_phi[i, 0] * qi + lin_phi[i, 1] * vi
                vn = lin_phi[i, 2] * qi + lin_phi[i, 3] * vi
                q[i] = qn
                v[i] = vn
                qc[i] = lin_corr[i] * qn
                vp[i] = vn + kick
        else:
            vxs += h * (fx + fx_shaft) * inv_ms
            vys += h * (fy + fy_shaft) * inv_ms
            a_sens = 0.0
            for i in range(n_lin):
                kick = h * gen[i] * lin_minv[i]
                ve = v[i] + kick
                a_sens += sens_w[i] * (ve - v_prev[i]) * inv_dt
                v_prev[i] = ve
                qi = q[i]
                vi = ve + kick
                qn = lin_phi[i, 0] * qi + lin_phi[i, 1] * vi
                vn = lin_phi[i, 2] * qi + lin_phi[i, 3] * vi
                q[i] = qn
                v[i] = vn
                qc[i] = lin_corr[i] * qn
                vp[i] = vn + kick
            acc[step - 1 - acc_start] = a_sens
            rec_left -= 1
        if rec_left == 0 and ir < n_rec:  # (after the end of step `step`, before the next drift)
            rec_left = rec_every
            # cage speed: the kinematic speed plus the mean slip rate of the balls (only recorded)
            mean_rate = 0.0
            for j in range(nb):
                mean_rate += slip[k0 + 1, j] - slip[k0, j]
            for j in range(nb):
                rec_force[ir - rec_start, j] = ball_force[j]
            rec_cage[ir - rec_start] = (
                cage_ratio * shaft_speed_at(t, omega_rad_s, ramp_s, speed_tab) + mean_rate * inv_slip_dt / nb
            )
            rec_shaft[ir - rec_start, 0] = xs
            rec_shaft[ir - rec_start, 1] = ys
            ir += 1
        # the shaft's half kick and drift into the next step
        vxs += h * (fx + fx_shaft) * inv_ms
        vys += h * (fy + fy_shaft) * inv_ms
        xs += dt_s * vxs
        ys += dt_s * vys
        vpx = vxs + h * (fx + fx_shaft) * inv_ms
        vpy = vys + h * (fy + fy_shaft) * inv_ms
    lin_state[0, :] = q
    lin_state[1, :] = qc
    lin_state[2, :] = v
    lin_state[3, :] = v_prev
    lin_state[4, :] = vp
    state[0] = vpx
    state[1] = vpy
    state[2] = cc
    state[3] = sc
    state[4] = ct
    state[5] = st
    state[6] = cphi
    state[7] = sphi
    state[8] = xs
    state[9] = ys
    state[10] = vxs
    state[11] = vys
    state[12] = ir
    state[13] = rec_left


@njit(cache=True, error_model="numpy")
def init_state(x0, y0, q0, lin_corr, rec_every):
    """The state of :func:`integrate_span` at step 0: shaft at (x0, y0) at rest, linear DOFs at q0
    at rest, angles 0, no record written, ``rec_every`` steps to the first."""
    n_lin = q0.shape[0]
    lin_state = np.zeros((5, n_lin))
    lin_state[0, :] = q0
    lin_state[1, :] = lin_corr * q0
    state = np.zeros(14)
    state[2] = 1.0
    state[4] = 1.0
    state[6] = 1.0
    state[8] = x0
    state[9] = y0
    state[13] = rec_every
    return state, lin_state


def integrate(
    n_steps,
    dt_s,
    rec_every,
    m_shaft,
    fx_shaft,
    fy_shaft,
    x0,
    y0,
    lin_phi,
    lin_minv,
    lin_corr,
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
    speed_tab,
    load_tab,
    acc_out=None,
):
    """Integrate the bearing for n_steps of dt_s (kick-drift-kick, see the module docstring): one
    span of :func:`integrate_span`, called from Python so that its kernel is compiled once (a
    compiled caller would compile it a second time, inlined: twice the cold-cache compilation).

    Contact force of ball j at angle psi_j (radial unit vector e_j):
    u_j = (r_shaft - r_housing) . e_j + w_inner(psi_j) - w_outer(psi_j) - drop_j + h_film(psi_j),
    A_j = sqrt((R0 + u_j)^2 + X_a^2), delta_j = A_j - A0, and for delta_j > 0
    Q_j = kappa K delta^1.5 + (eta/omega_ext 1.5 kappa K delta^0.5 + C*) d(delta)/dt, Q_j >= 0.
    Damping forces use the velocities predicted at the end of the step (half kick with the
    previous force), which keeps them second order.
    Impulse-method correction: with forces applied as kicks, a stiff linear DOF sampled at the
    kicks sits at x/tan(x) of its quasi-static displacement (x = omega dt / 2); the contact
    therefore sees every linear DOF scaled by ``lin_corr`` = tan(x)/x, which makes the
    quasi-static response exact (velocities are used as they are). The sensor reads the mean
    acceleration over each step, (v_{n+1} - v_n)/dt, whose time average is zero as it must be.
    The force evaluation is written once, inline (a call per step would cost more than the
    physics in reference counting of the array arguments).

    The slip polynomial (cos and sin of the slip angle eps to fourth and fifth order) divides by
    6, 24 and 120 through :func:`div_by`: the same bits as the division wherever the quotient is
    normal (eps^4 > 2^-1015); below that (|eps| < 1e-76) 1 - e2/2 and 1 - e2/6 round to 1, to which
    a quotient below 2^-1000 cannot add anything, so both factors are the same bits too.

    Returns the raw sensor acceleration (m/s^2, every step; in the first n_steps values of
    ``acc_out`` when it is given and long enough, a reused buffer: a fresh array costs a page fault
    per 4 kB), and every ``rec_every`` steps the ball loads (N), the cage speed (rad/s) and the
    shaft displacement (m).
    """
    nb = beta_cos.shape[0]
    n_rec = n_steps // rec_every
    if acc_out is not None and acc_out.shape[0] >= n_steps:
        acc = acc_out[:n_steps]
    else:
        acc = np.empty(n_steps)
    rec_force = np.empty((n_rec, nb))
    rec_cage = np.empty(n_rec)
    rec_shaft = np.empty((n_rec, 2))
    state, lin_state = init_state(x0, y0, q0, lin_corr, rec_every)
    integrate_span(
        0,
        n_steps + 1,
        state,
        lin_state,
        acc,
        0,
        rec_force,
        rec_cage,
        rec_shaft,
        0,
        n_rec,
        n_steps,
        dt_s,
        rec_every,
        m_shaft,
        fx_shaft,
        fy_shaft,
        x0,
        y0,
        lin_phi,
        lin_minv,
        lin_corr,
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
        speed_tab,
        load_tab,
    )
    return acc, rec_force, rec_cage, rec_shaft


@njit(cache=True, error_model="numpy")
def polyphase_split(x, down):
    """The ``down`` polyphase components of x, row r = x[r], x[r + down], ... (zero-padded to equal
    length), flattened row after row: x[down q + r] at index r * nq + q, nq = ceil(len(x) / down)."""
    n = x.shape[0]
    nq = (n + down - 1) // down
    out = np.zeros(down * nq)
    for q in range(nq):
        for r in range(down):
            k = down * q + r
            if k < n:
                out[r * nq + q] = x[k]
    return out


@njit(cache=True, error_model="numpy")
def decimate_fir(xp, nq, h, c0, n_in, n_out, down):
    """FIR filter and keep every ``down``-th sample: out[j] = sum over t = len(h) - 1, ..., 0 (in this
    order, from 0.0) of h[t] x[down j + c0 - t], the terms with an index outside x left out; ``xp``
    is :func:`polyphase_split` (x, down) and ``nq`` its row length. That is the order in which
    ``scipy.signal.resample_poly(x, 1, down)`` (its upfirdn) sums each output, so the result is the
    same bit for bit (tests/test_simulator.py); the outputs are computed a tap at a time over blocks
    of 1024, which the compiler vectorises (unsigned indices: no negative-index wraparound)."""
    return decimate_fir_span(xp, nq, h, c0, n_in, 0, n_out, down)


@njit(cache=True, error_model="numpy")
def _tap_span(c0, t, down, nq, n_in, b0, b1):
    """Outputs j in [j_lo, j_hi) of block [b0, b1) whose tap t reads inside x, and k with
    x[down j + c0 - t] = xp[k + j] (polyphase layout of :func:`polyphase_split`)."""
    c = c0 - t
    r = c % down
    o = (c - r) // down
    n_r = (n_in - r + down - 1) // down
    return max(b0, -o), min(b1, n_r - o), r * nq + o


@njit(cache=True, error_model="numpy")
def _add_tap(out, xp, ht, j_lo, j_hi, k, j_first):
    """out[j - j_first] += ht xp[k + j] for j in [j_lo, j_hi) (unsigned: no wraparound code)."""
    if j_hi <= j_lo:
        return
    ju = np.uint64(j_lo - j_first)
    ku = np.uint64(k + j_lo)
    for i in range(np.uint64(j_hi - j_lo)):
        out[ju + i] = out[ju + i] + ht * xp[ku + i]


@njit(cache=True, error_model="numpy")
def decimate_fir_span(xp, nq, h, c0, n_in, j_first, n_keep, down):
    """Outputs j_first, ..., j_first + n_keep - 1 of :func:`decimate_fir` (each output is its own sum
    from 0.0 in a fixed order, so a span of them has the same bits as the same span of all). Two
    taps per pass over a block where both read inside x, out + h[t] x + h[t - 1] x in that order
    (half the loads and stores of out); a tap alone where only it does."""
    out = np.zeros(n_keep)
    n_taps = h.shape[0]
    for b0 in range(j_first, j_first + n_keep, 1024):
        b1 = min(j_first + n_keep, b0 + 1024)
        tt = 0
        while tt + 1 < n_taps:
            t1 = n_taps - 1 - tt
            lo1, hi1, k1 = _tap_span(c0, t1, down, nq, n_in, b0, b1)
            lo2, hi2, k2 = _tap_span(c0, t1 - 1, down, nq, n_in, b0, b1)
            h1 = h[t1]
            h2 = h[t1 - 1]
            lo = max(lo1, lo2)
            hi = min(hi1, hi2)
            if hi <= lo:
                lo = hi = b1
            # outside the common span each output gets its one tap (disjoint outputs, any order)
            _add_tap(out, xp, h1, lo1, min(lo, hi1), k1, j_first)
            _add_tap(out, xp, h1, max(hi, lo1), hi1, k1, j_first)
            _add_tap(out, xp, h2, lo2, min(lo, hi2), k2, j_first)
            _add_tap(out, xp, h2, max(hi, lo2), hi2, k2, j_first)
            if hi > lo:
                ju = np.uint64(lo - j_first)
                ku1 = np.uint64(k1 + lo)
                ku2 = np.uint64(k2 + lo)
                for i in range(np.uint64(hi - lo)):
                    out[ju + i] = (out[ju + i] + h1 * xp[ku1 + i]) + h2 * xp[ku2 + i]
            tt += 2
        if tt < n_taps:
            t1 = n_taps - 1 - tt
            lo1, hi1, k1 = _tap_span(c0, t1, down, nq, n_in, b0, b1)
            _add_tap(out, xp, h[t1], lo1, hi1, k1, j_first)
    return out


@njit(cache=True, error_model="numpy")
def transfer_polyphase(x, sec_b, sec_a, down, out):
    """:func:`polyphase_split` of the transfer path's output, the sum over the second-order sections
    (rows of ``sec_b``, ``sec_a``) of :func:`lfilter_biquad` (b, a, x), summed per sample from 0.0
    in the sections' order (no sections: x itself), written straight into the polyphase layout: the
    same bits as the separate filter, sum and split, without the full-rate intermediate arrays.
    ``out``: at least down * ceil(len(x) / down) values, overwritten (a reused buffer: a fresh one
    costs a page fault per 4 kB); returns its first down * ceil(len(x) / down)."""
    n = x.shape[0]
    nq = (n + down - 1) // down
    out = out[: down * nq]
    for r in range(n - down * (nq - 1), down):
        out[r * nq + nq - 1] = 0.0  # the zero padding of the last column
    n_sec = sec_b.shape[0]
    if n_sec == 0:
        k = 0
        for q in range(nq):
            idx = q
            for _r in range(down):
                if k < n:
                    out[idx] = x[k]
                k += 1
                idx += nq
        return out
    for s in range(n_sec):
        a0 = sec_a[s, 0]
        b0 = sec_b[s, 0] / a0
        b1 = sec_b[s, 1] / a0
        b2 = sec_b[s, 2] / a0
        a1 = sec_a[s, 1] / a0
        a2 = sec_a[s, 2] / a0
        z0 = 0.0
        z1 = 0.0
        k = 0
        for q in range(nq):
            idx = q
            for _r in range(down):
                if k < n:
                    xn = x[k]
                    yn = z0 + b0 * xn
                    z0 = z1 + xn * b1 - yn * a1
                    z1 = xn * b2 - yn * a2
                    if s == 0:
                        out[idx] = yn + 0.0  # as a sum started at 0.0: -0.0 becomes +0.0
                    else:
                        out[idx] += yn
                k += 1
                idx += nq
    return out


@njit(cache=True, error_model="numpy")
def lfilter_biquad(b, a, x):
    """``scipy.signal.lfilter(b, a, x)`` of a second-order section (3 coefficients each, zero initial
    state), bit for bit: scipy's direct form II transposed with the same normalisation by a[0] and
    the same order of operations (tests/test_simulator.py), in registers instead of a state array."""
    a0 = a[0]
    b0 = b[0] / a0
    b1 = b[1] / a0
    b2 = b[2] / a0
    a1 = a[1] / a0
    a2 = a[2] / a0
    y = np.empty(x.shape[0])
    z0 = 0.0
    z1 = 0.0
    for k in range(x.shape[0]):
        xn = x[k]
        yn = z0 + b0 * xn
        z0 = z1 + xn * b1 - yn * a1
        z1 = xn * b2 - yn * a2
        y[k] = yn
    return y


@njit(cache=True, error_model="numpy")
def transfer_span(x, sec_b, sec_a, z):
    """The transfer path's output over a span of its input, from and into the sections' state ``z``
    (n_sec, 2; zeros at the start of a signal): the sum over the sections of their direct form II
    transposed responses, summed per sample from 0.0 in the sections' order, with the arithmetic of
    :func:`transfer_polyphase` (consecutive spans give its values bit for bit)."""
    n = x.shape[0]
    n_sec = sec_b.shape[0]
    out = np.empty(n)
    if n_sec == 0:
        out[:] = x
        return out
    for s in range(n_sec):
        a0 = sec_a[s, 0]
        b0 = sec_b[s, 0] / a0
        b1 = sec_b[s, 1] / a0
        b2 = sec_b[s, 2] / a0
        a1 = sec_a[s, 1] / a0
        a2 = sec_a[s, 2] / a0
        z0 = z[s, 0]
        z1 = z[s, 1]
        for k in range(n):
            xn = x[k]
            yn = z0 + b0 * xn
            z0 = z1 + xn * b1 - yn * a1
            z1 = xn * b2 - yn * a2
            if s == 0:
                out[k] = yn + 0.0  # as a sum started at 0.0: -0.0 becomes +0.0
            else:
                out[k] += yn
        z[s, 0] = z0
        z[s, 1] = z1
    return out
