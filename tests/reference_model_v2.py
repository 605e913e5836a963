"""A slow, obviously-correct reference of the v2 kernel (``frbd_data.physics._kernels_v2``): the
equations of motion of ``tests/reference_model.py`` plus the shaft unbalance, the inner-ring
runout, the shaft support, the traction-driven cage and balls with mass (every ball a body at all
times, where the kernel lets the balls away from a defect follow their contacts), as a plain
first-order ODE integrated by scipy's solve_ivp at tight tolerance, with no multirate stepping
(the step arguments only say where to sample).

It takes exactly the arguments of ``integrate_v2`` (so ``simulate`` can call it in place of the
kernel) and returns the same outputs. Angles use exact trigonometry, the defect
profile comes from ``frbd_data.physics.defects.spall_drop_m`` and the tables from ``numpy.interp``;
there is no splitting, no impulse correction and no velocity prediction.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from frbd_data.physics._kernels import BALL, INNER, OUTER
from frbd_data.physics.defects import spall_drop_m


def reference_integrate_v2(
    n_steps, dt_s, nsub_k, rec_every,
    m_shaft, fx_shaft, fy_shaft, x0, y0,
    phi_k, corr_k, lin_minv, q0, sens_w,
    omega_rad_s, ramp_s, cage_ratio, spin_ratio, cage0_rad,
    beta_cos, beta_sin, slip, slip_dt_s,
    k_total, r0_m, a0_m, axial_m, kappa_tab, film_tab, cehl_tab, eta_over_omega, eta_ball,
    n_outer, n_inner, i_outer, i_inner,
    def_type, def_cos, def_sin, def_half, def_depth, def_edge, def_ball, def_wincos,
    def_arc_radius, def_rx_outer, def_rx_inner, def_gate, def_phase, def_refcos,
    unb_n, unb_phase, unb_ramp_s, runout_m, runout_phase, k_support, c_support,
    cage_dyn, cage_inertia, trac_mu, trac_sc, drag_nm, pitch_m, cage_w0,
    mode_w2, stab_w2, refine_hold, ball_dyn, m_ball, k_in, k_out,
):  # fmt: skip
    n_lin = lin_minv.shape[0]
    nb = beta_cos.shape[0]
    # recover omega, zeta of each linear DOF from its exact transition matrix over dt
    lin_k = np.zeros(n_lin)
    lin_c = np.zeros(n_lin)
    for i in range(n_lin):
        phi = phi_k[0, i].reshape(2, 2)
        ev = np.linalg.eigvals(phi).astype(complex)
        lam = np.log(ev[0]) / dt_s
        w = abs(lam)
        z = -lam.real / w
        m = 1.0 / lin_minv[i]
        lin_k[i] = m * w * w
        lin_c[i] = 2.0 * z * m * w
    tab_x = np.linspace(-1.0, 1.0, film_tab.shape[0])
    beta = np.arctan2(beta_sin, beta_cos)
    knot_t = np.arange(slip.shape[0]) * slip_dt_s
    d_ang = np.arctan2(def_sin, def_cos)

    def theta_of(t):
        if ramp_s <= 0 or t >= ramp_s:
            return omega_rad_s * (t - 0.5 * ramp_s) if ramp_s > 0 else omega_rad_s * t
        return 0.5 * omega_rad_s * t * t / ramp_s

    def speed_of(t):
        return omega_rad_s if ramp_s <= 0 or t >= ramp_s else omega_rad_s * t / ramp_s

    def wrap(a):
        return (a + math.pi) % (2 * math.pi) - math.pi

    nbs = nb if ball_dyn else 0  # ball states: radial position, velocity (m, m/s, outward)
    s_i = k_in ** (2 / 3) / (k_in ** (2 / 3) + k_out ** (2 / 3))

    def kv(delta, rate, k, c_film):
        """a Kelvin-Voigt Hertz contact of a ball body, structural damping (eta_ball, the ball's loss
        factor over a frequency) at its tangent stiffness plus the film's"""
        if delta <= 0:
            return 0.0
        return max(0.0, k * delta**1.5 + (eta_ball * 1.5 * k * math.sqrt(delta) + c_film) * rate)

    def forces(t, y, start=False):
        xs, ys, vxs, vys = y[0], y[1], y[2], y[3]
        q = y[4 : 4 + n_lin]
        v = y[4 + n_lin : 4 + 2 * n_lin]
        zb = y[4 + 2 * n_lin : 4 + 2 * n_lin + nbs]
        vb = y[4 + 2 * n_lin + nbs : 4 + 2 * n_lin + 2 * nbs]
        acc_b = np.zeros(nbs)
        z_start = np.zeros(nbs)
        psi_cage = y[-2]
        w_c = y[-1]
        ramp_in = min(1.0, t / unb_ramp_s) if unb_ramp_s > 0 else 1.0
        w_cg = w_c if cage_dyn else cage_ratio * speed_of(t)
        fc = m_ball * pitch_m * w_cg**2 * ramp_in if ball_dyn else 0.0
        theta = theta_of(t)
        wsh = speed_of(t)
        # runout: the raceway centre e from the shaft axis at the shaft angle + phase
        xs_r = xs + runout_m * math.cos(theta + runout_phase)
        ys_r = ys + runout_m * math.sin(theta + runout_phase)
        vxs_r = vxs - runout_m * wsh * math.sin(theta + runout_phase)
        vys_r = vys + runout_m * wsh * math.cos(theta + runout_phase)
        gen = np.zeros(n_lin)
        fx = fy = 0.0
        loads = np.zeros(nb)
        for j in range(nb):
            eps = np.interp(t, knot_t, slip[:, j])
            psi = (psi_cage if cage_dyn else cage0_rad + cage_ratio * theta) + beta[j] + eps
            c, s = math.cos(psi), math.sin(psi)
            # radial displacement and velocity of the outer and the inner raceway at the ball
            uo = q[0] * c + q[1] * s
            vo = v[0] * c + v[1] * s
            ui = xs_r * c + ys_r * s
            vi = vxs_r * c + vys_r * s
            for n in range(2, n_outer + 1):
                io = i_outer + 2 * (n - 2)
                uo += q[io] * math.cos(n * psi) + q[io + 1] * math.sin(n * psi)
                vo += v[io] * math.cos(n * psi) + v[io + 1] * math.sin(n * psi)
            for n in range(2, n_inner + 1):
                ii = i_inner + 2 * (n - 2)
                ui += q[ii] * math.cos(n * psi) + q[ii + 1] * math.sin(n * psi)
                vi += v[ii] * math.cos(n * psi) + v[ii + 1] * math.sin(n * psi)
            u = ui - uo
            du = vi - vo
            drop = 0.0
            drop_o = 0.0
            for d in range(def_type.shape[0]):
                if def_type[d] == OUTER:
                    x = def_arc_radius[d] * wrap(psi - d_ang[d])
                    dd = spall_drop_m(x, 2 * def_half[d], def_depth[d], def_edge[d], def_rx_outer[d])
                    drop += dd
                    drop_o += dd
                elif def_type[d] == INNER:
                    x = def_arc_radius[d] * wrap(psi - d_ang[d] - theta)
                    drop += spall_drop_m(x, 2 * def_half[d], def_depth[d], def_edge[d], def_rx_inner[d])
                elif def_type[d] == BALL and def_ball[d] == j:
                    phi = d_ang[d] + spin_ratio * theta + np.interp(t, knot_t, def_phase[:, d])
                    gate = np.interp(t, knot_t, def_gate[:, d])
                    dd = gate * spall_drop_m(
                        def_arc_radius[d] * wrap(phi),
                        2 * def_half[d],
                        def_depth[d],
                        def_edge[d],
                        def_rx_outer[d],
                    )
                    drop += dd
                    drop_o += dd
                    drop += gate * spall_drop_m(
                        def_arc_radius[d] * wrap(phi - math.pi),
                        2 * def_half[d], def_depth[d], def_edge[d], def_rx_inner[d],
                    )  # fmt: skip
            xl = -s
            if ball_dyn:
                # the ball a body between two contacts, along the contact line at cos(alpha) = r / a
                # (the massless ball's geometry: radial distance r and axial offset of the groove
                # centres, a = hypot(r, axial)): outer deflection zb - cos(alpha) (uo + drop_o), inner
                # (a - a0) - the outer one; each film damper twice the series value
                kap = np.interp(xl, tab_x, kappa_tab)
                c_film = 2.0 * np.interp(xl, tab_x, cehl_tab)
                r = r0_m + u - drop + np.interp(xl, tab_x, film_tab)
                a = math.hypot(r, axial_m)
                ca = r / a
                d_tot = a - a0_m
                if start:  # where the quasi-static split of the kernel leaves the ball at t = 0
                    q_el = k_total * kap * d_tot**1.5 if d_tot > 0 else 0.0
                    q_o = q_el + (1 - s_i) * fc * ca if q_el - s_i * fc * ca > 0 else fc * ca
                    z_start[j] = ca * (uo + drop_o) + (q_o / (k_out * kap)) ** (2 / 3)
                    continue
                d_o = zb[j] - ca * (uo + drop_o)
                q_o = kv(d_o, vb[j] - ca * vo, k_out * kap, c_film)
                q_i = kv(d_tot - d_o, ca * vi - vb[j], k_in * kap, c_film)
                acc_b[j] = (q_i - q_o + fc * ca) / m_ball
                loads[j] = q_i
                fx -= q_i * ca * c
                fy -= q_i * ca * s
                gen[0] += q_o * ca * c
                gen[1] += q_o * ca * s
                for n in range(2, n_outer + 1):
                    io = i_outer + 2 * (n - 2)
                    gen[io] += q_o * ca * math.cos(n * psi)
                    gen[io + 1] += q_o * ca * math.sin(n * psi)
                for n in range(2, n_inner + 1):
                    ii = i_inner + 2 * (n - 2)
                    gen[ii] -= q_i * ca * math.cos(n * psi)
                    gen[ii + 1] -= q_i * ca * math.sin(n * psi)
                continue
            r = r0_m + u - drop + np.interp(xl, tab_x, film_tab)
            a = math.hypot(r, axial_m)
            ratio = r / a
            delta = a - a0_m
            if delta <= 0:
                continue
            kap = k_total * np.interp(xl, tab_x, kappa_tab)
            damp = eta_over_omega * 1.5 * kap * math.sqrt(delta) + np.interp(xl, tab_x, cehl_tab)
            f = kap * delta**1.5 + damp * du * ratio
            if f <= 0:
                continue
            loads[j] = f
            fr = f * ratio
            fx -= fr * c
            fy -= fr * s
            gen[0] += fr * c
            gen[1] += fr * s
            for n in range(2, n_outer + 1):
                io = i_outer + 2 * (n - 2)
                gen[io] += fr * math.cos(n * psi)
                gen[io + 1] += fr * math.sin(n * psi)
            for n in range(2, n_inner + 1):
                ii = i_inner + 2 * (n - 2)
                gen[ii] -= fr * math.cos(n * psi)
                gen[ii + 1] -= fr * math.sin(n * psi)
        acc_lin = (gen - lin_k * q - lin_c * v) * lin_minv
        amp = unb_n * (wsh / omega_rad_s) ** 2 * (min(1.0, t / unb_ramp_s) if unb_ramp_s > 0 else 1.0)
        fx += amp * math.cos(theta + unb_phase) - k_support * (xs - x0) - c_support * vxs
        fy += amp * math.sin(theta + unb_phase) - k_support * (ys - y0) - c_support * vys
        # the cage: J dw/dt = r_p mu(s) sum(Q) - M, s = 1 - w / w_kin, mu = mu_lim (1 - e^(-|s|/s_c)) sgn s
        if start:
            return z_start
        dw = 0.0
        if cage_dyn:
            w_kin = cage_ratio * wsh
            srr = 1.0 - w_c / w_kin
            mu = math.copysign(trac_mu * (1.0 - math.exp(-abs(srr) / trac_sc)), srr)
            dw = (pitch_m * mu * loads.sum() - drag_nm) / cage_inertia
        return fx, fy, acc_lin, loads, dw, acc_b

    def rhs(t, y):
        fx, fy, acc_lin, _, dw, acc_b = forces(t, y)
        return np.concatenate(
            [y[2:4], [(fx + fx_shaft) / m_shaft, (fy + fy_shaft) / m_shaft], y[4 + n_lin : 4 + 2 * n_lin],
             acc_lin, y[4 + 2 * n_lin + nbs : 4 + 2 * n_lin + 2 * nbs], acc_b,
             [y[-1] if cage_dyn else 0.0, dw]]
        )  # fmt: skip

    y0v = np.concatenate([[x0, y0, 0.0, 0.0], q0, np.zeros(n_lin), np.zeros(2 * nbs), [cage0_rad, cage_w0]])
    if nbs:
        y0v[4 + 2 * n_lin : 4 + 2 * n_lin + nbs] = forces(0.0, y0v, start=True)
    t_end = n_steps * dt_s
    t_eval = np.arange(0, n_steps + 1) * dt_s
    sol = solve_ivp(rhs, (0.0, t_end), y0v, method="DOP853", t_eval=t_eval, rtol=1e-9, atol=1e-14,
                    max_step=0.5 * dt_s * rec_every)  # fmt: skip
    n_rec = n_steps // rec_every
    rec_force = np.zeros((n_rec, nb))
    rec_cage = np.zeros(n_rec)
    rec_shaft = np.zeros((n_rec, 2))
    # the sensor reads the mean acceleration over each step, (v(t_k) - v(t_k-1)) / dt, as the kernel
    vel = sol.y[4 + n_lin : 4 + 2 * n_lin, :]
    acc = (sens_w @ np.diff(vel, axis=1)) / dt_s
    for k in range(1, n_steps + 1):
        if k % rec_every == 0 and k // rec_every <= n_rec:
            _, _, _, loads, _, _ = forces(t_eval[k], sol.y[:, k])
            rec_force[k // rec_every - 1] = loads
            rec_shaft[k // rec_every - 1] = sol.y[0:2, k]
            rec_cage[k // rec_every - 1] = sol.y[-1, k] if cage_dyn else cage_ratio * speed_of(t_eval[k])
    return acc, rec_force, rec_cage, rec_shaft, 0
