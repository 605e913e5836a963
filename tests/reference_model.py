"""A slow, obviously-correct reference of the FRBD kernel: the same equations of motion written
as a plain first-order ODE and integrated by scipy's solve_ivp at tight tolerance.

It takes exactly the arguments of ``frbd_data.physics._kernels.integrate`` (so ``simulate`` can call it
in place of the kernel) and returns the same outputs. Angles use exact trigonometry, the defect
profile comes from ``frbd_data.physics.defects.spall_drop_m`` and the tables from ``numpy.interp``;
there is no splitting, no impulse correction and no velocity prediction.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from frbd_data.physics._kernels import BALL, INNER, OUTER
from frbd_data.physics.defects import spall_drop_m


def reference_integrate(
    n_steps, dt_s, rec_every,
    m_shaft, fx_shaft, fy_shaft, x0, y0,
    lin_phi, lin_minv, lin_corr, q0, sens_w,
    omega_rad_s, ramp_s, cage_ratio, spin_ratio, cage0_rad,
    beta_cos, beta_sin, slip, slip_dt_s,
    k_total, r0_m, a0_m, axial_m, kappa_tab, film_tab, cehl_tab, eta_over_omega,
    n_outer, n_inner, i_outer, i_inner,
    def_type, def_cos, def_sin, def_half, def_depth, def_edge, def_ball, def_wincos,
    def_arc_radius, def_rx_outer, def_rx_inner, def_gate, def_phase, speed_tab=None, load_tab=None,
    acc_out=None,
):  # fmt: skip
    n_lin = lin_minv.shape[0]
    nb = beta_cos.shape[0]
    # recover omega, zeta of each linear DOF from its exact transition matrix over dt
    lin_k = np.zeros(n_lin)
    lin_c = np.zeros(n_lin)
    for i in range(n_lin):
        phi = lin_phi[i].reshape(2, 2)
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
        if speed_tab is not None and speed_tab.shape[0] > 0:
            # the angle of the piecewise-linear speed profile, by quadrature of np.interp's speed
            tt = np.linspace(0.0, t, 257)
            w = np.interp(tt, speed_tab[:, 0], speed_tab[:, 1])
            return float(np.sum(0.5 * (w[1:] + w[:-1]) * np.diff(tt)))
        if ramp_s <= 0 or t >= ramp_s:
            return omega_rad_s * (t - 0.5 * ramp_s) if ramp_s > 0 else omega_rad_s * t
        return 0.5 * omega_rad_s * t * t / ramp_s

    def wrap(a):
        return (a + math.pi) % (2 * math.pi) - math.pi

    def forces(t, y):
        xs, ys, vxs, vys = y[0], y[1], y[2], y[3]
        q = y[4 : 4 + n_lin]
        v = y[4 + n_lin :]
        theta = theta_of(t)
        gen = np.zeros(n_lin)
        fx = fy = 0.0
        loads = np.zeros(nb)
        for j in range(nb):
            eps = np.interp(t, knot_t, slip[:, j])
            psi = cage0_rad + cage_ratio * theta + beta[j] + eps
            c, s = math.cos(psi), math.sin(psi)
            u = (xs - q[0]) * c + (ys - q[1]) * s
            du = (vxs - v[0]) * c + (vys - v[1]) * s
            for n in range(2, n_outer + 1):
                io = i_outer + 2 * (n - 2)
                u -= q[io] * math.cos(n * psi) + q[io + 1] * math.sin(n * psi)
                du -= v[io] * math.cos(n * psi) + v[io + 1] * math.sin(n * psi)
            for n in range(2, n_inner + 1):
                ii = i_inner + 2 * (n - 2)
                u += q[ii] * math.cos(n * psi) + q[ii + 1] * math.sin(n * psi)
                du += v[ii] * math.cos(n * psi) + v[ii + 1] * math.sin(n * psi)
            drop = 0.0
            for d in range(def_type.shape[0]):
                if def_type[d] == OUTER:
                    x = def_arc_radius[d] * wrap(psi - d_ang[d])
                    drop += spall_drop_m(x, 2 * def_half[d], def_depth[d], def_edge[d], def_rx_outer[d])
                elif def_type[d] == INNER:
                    x = def_arc_radius[d] * wrap(psi - d_ang[d] - theta)
                    drop += spall_drop_m(x, 2 * def_half[d], def_depth[d], def_edge[d], def_rx_inner[d])
                elif def_type[d] == BALL and def_ball[d] == j:
                    phi = d_ang[d] + spin_ratio * theta + np.interp(t, knot_t, def_phase[:, d])
                    gate = np.interp(t, knot_t, def_gate[:, d])
                    drop += gate * spall_drop_m(
                        def_arc_radius[d] * wrap(phi),
                        2 * def_half[d],
                        def_depth[d],
                        def_edge[d],
                        def_rx_outer[d],
                    )
                    drop += gate * spall_drop_m(
                        def_arc_radius[d] * wrap(phi - math.pi),
                        2 * def_half[d], def_depth[d], def_edge[d], def_rx_inner[d],
                    )  # fmt: skip
            xl = -s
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
        return fx, fy, acc_lin, loads

    def fy_ext(t):
        if load_tab is not None and load_tab.shape[0] > 0:
            return float(np.interp(t, load_tab[:, 0], load_tab[:, 1]))
        return fy_shaft

    def rhs(t, y):
        fx, fy, acc_lin, _ = forces(t, y)
        return np.concatenate(
            [y[2:4], [(fx + fx_shaft) / m_shaft, (fy + fy_ext(t)) / m_shaft], y[4 + n_lin :], acc_lin]
        )

    y0v = np.concatenate([[x0, y0, 0.0, 0.0], q0, np.zeros(n_lin)])
    t_end = n_steps * dt_s
    t_eval = np.arange(0, n_steps + 1) * dt_s
    sol = solve_ivp(rhs, (0.0, t_end), y0v, method="DOP853", t_eval=t_eval, rtol=1e-9, atol=1e-14,
                    max_step=0.5 * dt_s * rec_every)  # fmt: skip
    n_rec = n_steps // rec_every
    rec_force = np.zeros((n_rec, nb))
    rec_cage = np.full(n_rec, cage_ratio * omega_rad_s)
    rec_shaft = np.zeros((n_rec, 2))
    # the sensor reads the mean acceleration over each step, (v(t_k) - v(t_k-1)) / dt, as the kernel
    vel = sol.y[4 + n_lin :, :]
    acc = (sens_w @ np.diff(vel, axis=1)) / dt_s
    for k in range(1, n_steps + 1):
        if k % rec_every == 0 and k // rec_every <= n_rec:
            _, _, _, loads = forces(t_eval[k], sol.y[:, k])
            rec_force[k // rec_every - 1] = loads
            rec_shaft[k // rec_every - 1] = sol.y[0:2, k]
    return acc, rec_force, rec_cage, rec_shaft
