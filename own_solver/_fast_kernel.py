"""numba kernels of :mod:`own_solver.fast` (imported only when the fast path runs).

Each block mirrors a function of the reference — named in the comments — with the same order of
floating-point operations where that is cheap, so that the two paths agree to round-off.

* :func:`contact_forces` — interactions.contact_forces over the candidate list, in place;
* :func:`advance` — the run loop's steps (solver.run: velocity Verlet, gravity, loads, global
  damping, the ledger's power integrals) for a range of steps, without returning to Python;
* :func:`build_candidates` — neighbours.build_neighbour_list with a cell grid (the same list);
* :func:`carry_rows` — the history carried to a rebuilt list by merging the sorted keys.

All are compiled with ``error_model="numpy"`` (a division by zero gives inf/nan as in numpy, and
no zero-divisor checks are compiled in) and without fastmath (the order of operations matters).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_SQRT_5_6 = math.sqrt(5.0 / 6.0)

#: columns of the per-candidate history array (row c = candidate c of the neighbour list);
#: rows of candidates that are not touching are all zero
H_NORMAL, H_FORCE, H_K_T, H_MOMENT, H_T_ENERGY, H_R_ENERGY, H_COLUMNS = 0, 3, 6, 7, 10, 11, 12
#: entries of the law array
LAW_HOOKE, LAW_K_N, LAW_K_T, LAW_ZETA, LAW_FRICTION, LAW_ROLLING, LAW_TENSION, LAW_T_DAMPING = (
    range(8)
)
#: entries of the ledger array (advance): powers of the last step, what they integrate to, the
#: energy stored in the contacts at the last step, and energy of springs deleted at a rebuild
#: (added to the next step's losses)
(
    L_P_DAMPING,
    L_P_FRICTION,
    L_P_GLOBAL,
    L_P_EXTERNAL,
    L_CONTACT_DAMPING,
    L_FRICTION,
    L_ROLLING,
    L_GLOBAL,
    L_EXTERNAL_WORK,
    L_SUPPLIED,
    L_E_NORMAL,
    L_E_TANGENTIAL,
    L_E_ROLLING,
    L_PENDING_T,
    L_PENDING_R,
    L_SIZE,
) = range(16)
#: what advance returns with the step it stopped at
DONE, REBUILD, NON_FINITE = 0, 1, 2

_JIT = dict(cache=True, error_model="numpy")
_INLINE = dict(cache=True, error_model="numpy", inline="always")


@njit(**_INLINE)
def _onset_weight(overlap, approach_rate, dt, exponent):
    """normal.dashpot_onset_weight for one contact."""
    denominator = abs(approach_rate) * dt
    if denominator == 0.0:
        return 1.0  # r = inf
    r = overlap / denominator
    if r >= 1.0:
        return 1.0
    if exponent == 0.0:
        return (r + 0.5) ** 1.0 / (1.0 * r**0.0)
    return (r + 0.5) ** (1.0 + exponent) / ((1.0 + exponent) * r**exponent)


@njit(**_INLINE)
def _coulomb(f0, f1, f2, k, i0, i1, i2, d0, d1, d2, cap):
    """tangential.coulomb_spring for one contact: (slipping, slip loss, total force (3), new
    spring (3), scaled dashpot (3))."""
    t0 = f0 - k * i0
    t1 = f1 - k * i1
    t2 = f2 - k * i2
    s0 = t0 + d0
    s1 = t1 + d1
    s2 = t2 + d2
    magnitude = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
    slipping = magnitude > cap
    scale = 1.0
    if slipping:
        scale = cap / (magnitude if magnitude > 0 else 1.0)
    n0 = t0 * scale
    n1 = t1 * scale
    n2 = t2 * scale
    loss = 0.0
    if slipping:
        work = -0.5 * ((f0 + n0) * i0 + (f1 + n1) * i1 + (f2 + n2) * i2)
        stored = 0.0
        if k > 0:
            stored = ((n0 * n0 + n1 * n1 + n2 * n2) - (f0 * f0 + f1 * f1 + f2 * f2)) / (2.0 * k)
        loss = work - stored
    return (
        slipping,
        loss,
        s0 * scale,
        s1 * scale,
        s2 * scale,
        n0,
        n1,
        n2,
        d0 * scale,
        d1 * scale,
        d2 * scale,
    )


@njit(**_INLINE)
def _cos_sin(t):
    """(cos t, sin t). A contact turns by a small angle per step (|ω dt| ~ 1e-3): there the
    Taylor polynomials (to t⁸ and t⁹; truncation < 1e-17 relative for |t| < 0.01) agree with
    libm's to rounding and cost a fraction of the two calls; larger angles go to libm."""
    if abs(t) < 0.01:
        t2 = t * t
        cos_t = 1.0 - t2 * (0.5 - t2 * (1.0 / 24.0 - t2 * (1.0 / 720.0 - t2 * (1.0 / 40320.0))))
        sin_t = t * (1.0 - t2 * (1.0 / 6.0 - t2 * (1.0 / 120.0 - t2 * (1.0 / 5040.0))))
        return cos_t, sin_t
    return math.cos(t), math.sin(t)


@njit(**_INLINE)
def _carry(v0, v1, v2, p0, p1, p2, n0, n1, n2, twist, k_old, k_new):
    """geometry.rotate_with_contact then tangential.rescale_on_shrinking for one contact:
    (carried vector (3), rescale loss)."""
    # rotate_with_contact: smallest rotation n_old → n, twist about n, project
    a0 = p1 * n2 - p2 * n1
    a1 = p2 * n0 - p0 * n2
    a2 = p0 * n1 - p1 * n0
    cosine = p0 * n0 + p1 * n1 + p2 * n2
    c0 = a1 * v2 - a2 * v1
    c1 = a2 * v0 - a0 * v2
    c2 = a0 * v1 - a1 * v0
    av = (a0 * v0 + a1 * v1 + a2 * v2) / (1.0 + cosine)
    r0 = v0 * cosine + c0 + a0 * av
    r1 = v1 * cosine + c1 + a1 * av
    r2 = v2 * cosine + c2 + a2 * av
    cos_t, sin_t = _cos_sin(twist)
    x0 = n1 * r2 - n2 * r1
    x1 = n2 * r0 - n0 * r2
    x2 = n0 * r1 - n1 * r0
    nr = (n0 * r0 + n1 * r1 + n2 * r2) * (1.0 - cos_t)
    w0 = r0 * cos_t + x0 * sin_t + n0 * nr
    w1 = r1 * cos_t + x1 * sin_t + n1 * nr
    w2 = r2 * cos_t + x2 * sin_t + n2 * nr
    wn = w0 * n0 + w1 * n1 + w2 * n2
    w0 = w0 - wn * n0
    w1 = w1 - wn * n1
    w2 = w2 - wn * n2
    # rescale_on_shrinking
    ratio = 1.0
    if k_new < k_old:
        ratio = k_new / (k_old if k_old > 0 else 1.0)
    squared = w0 * w0 + w1 * w1 + w2 * w2
    before = 0.5 * squared / k_old if k_old > 0 else 0.0
    after = 0.5 * squared * ratio**2 / k_new if k_new > 0 else 0.0
    return w0 * ratio, w1 * ratio, w2 * ratio, before - after


@njit(**_INLINE)
def _velocities(a, b, s, derived, h):
    """(half-step velocity (3), the velocity the dashpots take (3)) of sphere s — both the
    half-step velocity (integrator.py) — given (a = half step), or derived from the velocity a
    and acceleration b of the last step as the run loop does (integrator.half_kick)."""
    if derived:
        h0 = a[s, 0] + h * b[s, 0]
        h1 = a[s, 1] + h * b[s, 1]
        h2 = a[s, 2] + h * b[s, 2]
        return h0, h1, h2, h0, h1, h2
    return a[s, 0], a[s, 1], a[s, 2], a[s, 0], a[s, 1], a[s, 2]


@njit(**_JIT)
def contact_forces(
    cand_i,
    cand_p,
    pair_count,
    position,
    va,
    vb,
    wa,
    wb,
    derived,
    h,
    dt,
    radius,
    body_inverse_radius,
    body_inverse_mass,
    body_true_inverse_mass,
    body_normal_compliance,
    body_shear_compliance,
    wall_point,
    wall_normal,
    law,
    history,
    touching,
    force,
    torque,
    dashpot,
    report,
    gap_out,
    fn_out,
    ft_out,
    reported,
    sums,
):
    """interactions.contact_forces over every candidate (no bonds, no bridges), in place.

    Velocities: ``derived`` False — (va, vb, wa, wb) = (v half, unused, ω half, unused);
    True — (velocity, acceleration, spin, angular acceleration) of the last step, from which the
    half-step velocities are formed (:func:`_velocities`).

    Adds the contact forces and torques to ``force`` and ``torque`` (the caller zeroes them),
    and the dashpots' share of them to ``dashpot`` (N, 12): damping force, damping torque,
    sliding-dashpot force, sliding-dashpot torque (interactions._on_spheres; zeroed by the kick
    that turns them into the dissipated power);
    updates ``history``/``touching`` in place (a row is read before it is written; rows of pairs
    that do not touch are zero and are not written; a spring whose bodies separated is deleted,
    its energy lost); ``sums`` = (elastic normal, tangential, rolling, damping power, friction
    power, friction loss, rolling loss). With ``report``: for touching candidates, the gap and the
    table's fn and |ft| (with the undamped-onset dashpot) into gap_out/fn_out/ft_out, and the
    reported force added to ``reported`` (zeroed by the caller); without, those are skipped."""
    n = position.shape[0]
    is_hooke = law[LAW_HOOKE] != 0.0
    k_n = law[LAW_K_N]
    k_t_given = law[LAW_K_T]
    zeta = law[LAW_ZETA]
    friction = law[LAW_FRICTION]
    rolling_friction = law[LAW_ROLLING]
    tension = law[LAW_TENSION] != 0.0
    tangential_damping = law[LAW_T_DAMPING] != 0.0
    e_normal = 0.0
    e_tangential = 0.0
    e_rolling = 0.0
    loss_friction = 0.0
    loss_rolling = 0.0
    exponent = 0.0 if is_hooke else 0.25
    has_spring = friction > 0.0 or rolling_friction > 0.0
    for c in range(cand_i.shape[0]):
        i = cand_i[c]
        p = cand_p[c]
        sphere = c < pair_count
        k = 0
        s0 = s1 = s2 = distance = 1.0
        # -------------------------------------------- geometry (sphere_pair / sphere_wall)
        if sphere:
            s0 = position[p, 0] - position[i, 0]
            s1 = position[p, 1] - position[i, 1]
            s2 = position[p, 2] - position[i, 2]
            squared = s0 * s0 + s1 * s1 + s2 * s2
            reach = radius[i] + radius[p]
            if squared > reach * reach * (1.0 + 1e-9):
                # clearly apart (the exact gap below would be > 0 too): no contact
                gap = 1.0
            else:
                distance = math.sqrt(squared)
                gap = distance - radius[i] - radius[p]
        else:
            k = p - n
            gap = (
                (position[i, 0] - wall_point[k, 0]) * wall_normal[k, 0]
                + (position[i, 1] - wall_point[k, 1]) * wall_normal[k, 1]
                + (position[i, 2] - wall_point[k, 2]) * wall_normal[k, 2]
            ) - radius[i]
        found = touching[c]
        if not gap < 0.0:
            if found:
                # a spring of the previous step whose bodies no longer touch: deleted
                loss_friction += history[c, H_T_ENERGY]
                loss_rolling += history[c, H_R_ENERGY]
                touching[c] = False
                for col in range(H_COLUMNS):
                    history[c, col] = 0.0
            continue
        if sphere:
            n0 = s0 / distance
            n1 = s1 / distance
            n2 = s2 / distance
        else:
            n0 = -wall_normal[k, 0]
            n1 = -wall_normal[k, 1]
            n2 = -wall_normal[k, 2]
        overlap = -gap
        # -------------------------------------------- effective properties (materials.py)
        r_star = 1.0 / (body_inverse_radius[i] + body_inverse_radius[p])
        moving = body_inverse_mass[i] + body_inverse_mass[p]
        true = body_true_inverse_mass[i] + body_true_inverse_mass[p]
        m_star = 1.0 / (moving if moving > 0.0 else true)
        e_star = 1.0 / (body_normal_compliance[i] + body_normal_compliance[p])
        g_star = 1.0 / (body_shear_compliance[i] + body_shear_compliance[p])
        lever_i = radius[i] - 0.5 * overlap
        # -------------------------------------------- contact-point velocities (live_pairs)
        vhi0, vhi1, vhi2, vpi0, vpi1, vpi2 = _velocities(va, vb, i, derived, h)
        whi0, whi1, whi2, wpi0, wpi1, wpi2 = _velocities(wa, wb, i, derived, h)
        if sphere:
            lever_p = radius[p] - 0.5 * overlap
            vh0, vh1, vh2, vp0, vp1, vp2 = _velocities(va, vb, p, derived, h)
            wh0, wh1, wh2, wp0, wp1, wp2 = _velocities(wa, wb, p, derived, h)
        else:
            lever_p = 0.0
            vp0 = vp1 = vp2 = wp0 = wp1 = wp2 = 0.0
            vh0 = vh1 = vh2 = wh0 = wh1 = wh2 = 0.0
        # relative_pred = v[p] − v[i] − (lever_i ω_i + lever_p ω_p) × n
        u0 = lever_i * wpi0 + lever_p * wp0
        u1 = lever_i * wpi1 + lever_p * wp1
        u2 = lever_i * wpi2 + lever_p * wp2
        rp0 = vp0 - vpi0 - (u1 * n2 - u2 * n1)
        rp1 = vp1 - vpi1 - (u2 * n0 - u0 * n2)
        rp2 = vp2 - vpi2 - (u0 * n1 - u1 * n0)
        u0 = lever_i * whi0 + lever_p * wh0
        u1 = lever_i * whi1 + lever_p * wh1
        u2 = lever_i * whi2 + lever_p * wh2
        rh0 = vh0 - vhi0 - (u1 * n2 - u2 * n1)
        rh1 = vh1 - vhi1 - (u2 * n0 - u0 * n2)
        rh2 = vh2 - vhi2 - (u0 * n1 - u1 * n0)
        rate = -(rp0 * n0 + rp1 * n1 + rp2 * n2)
        # -------------------------------------------- normal (normal_forces)
        onset = _onset_weight(overlap, rate, dt, exponent)
        if is_hooke:
            elastic = k_n * overlap
            e_normal += 0.5 * k_n * overlap**2
            c_n = 2.0 * zeta * math.sqrt(m_star * k_n)
        else:
            sqrt_r = math.sqrt(r_star)
            elastic = (4.0 / 3.0) * e_star * sqrt_r * overlap * math.sqrt(overlap)
            e_normal += (8.0 / 15.0) * e_star * sqrt_r * overlap**2 * math.sqrt(overlap)
            stiffness = 2.0 * e_star * math.sqrt(r_star * overlap)
            c_n = 2.0 * _SQRT_5_6 * zeta * math.sqrt(m_star * stiffness)
        fn = elastic + c_n * onset * rate
        fn_rep = elastic + c_n * rate
        if not tension:
            fn = max(fn, 0.0)
            fn_rep = max(fn_rep, 0.0)
        dn = fn - elastic  # the dashpot's share of the normal force
        pressing = max(fn, 0.0)
        pressing_rep = max(fn_rep, 0.0)
        # -------------------------------------------- tangential (friction_forces)
        k_t = 0.0
        if has_spring:
            if not math.isnan(k_t_given):
                k_t = k_t_given
            elif is_hooke:
                k_t = k_n
            else:
                k_t = 8.0 * g_star * math.sqrt(r_star * overlap)
        if found:
            p0, p1, p2 = history[c, 0], history[c, 1], history[c, 2]
            k_t_old = history[c, H_K_T]
        else:
            p0, p1, p2 = n0, n1, n2
            k_t_old = 0.0
        twist = 0.5 * ((whi0 + wh0) * n0 + (whi1 + wh1) * n1 + (whi2 + wh2) * n2) * dt
        ft0 = ft1 = ft2 = 0.0
        dd0 = dd1 = dd2 = 0.0
        slipping = False
        fr0 = fr1 = fr2 = 0.0
        sp0 = sp1 = sp2 = 0.0
        t_energy = 0.0
        if friction > 0.0:
            c0 = c1 = c2 = 0.0
            if found:
                c0, c1, c2, lost = _carry(
                    history[c, H_FORCE],
                    history[c, H_FORCE + 1],
                    history[c, H_FORCE + 2],
                    p0,
                    p1,
                    p2,
                    n0,
                    n1,
                    n2,
                    twist,
                    k_t_old,
                    k_t,
                )
                loss_friction += lost
            # tangential parts of the relative velocity (the same half-step one twice)
            dp = rp0 * n0 + rp1 * n1 + rp2 * n2
            tp0, tp1, tp2 = rp0 - dp * n0, rp1 - dp * n1, rp2 - dp * n2
            dh = rh0 * n0 + rh1 * n1 + rh2 * n2
            i0, i1, i2 = (rh0 - dh * n0) * dt, (rh1 - dh * n1) * dt, (rh2 - dh * n2) * dt
            if tangential_damping:
                if is_hooke:
                    c_t = 2.0 * zeta * math.sqrt(m_star * k_t)
                else:
                    c_t = 2.0 * _SQRT_5_6 * zeta * math.sqrt(m_star * k_t)
                uw0, uw1, uw2 = -c_t * tp0, -c_t * tp1, -c_t * tp2
            else:
                uw0 = uw1 = uw2 = 0.0
            (slipping, slip, ft0, ft1, ft2, sp0, sp1, sp2, dd0, dd1, dd2) = _coulomb(
                c0,
                c1,
                c2,
                k_t,
                i0,
                i1,
                i2,
                onset * uw0,
                onset * uw1,
                onset * uw2,
                friction * pressing,
            )
            if report:
                (_, _, fr0, fr1, fr2, _, _, _, _, _, _) = _coulomb(
                    c0, c1, c2, k_t, i0, i1, i2, uw0, uw1, uw2, friction * pressing_rep
                )
            loss_friction += slip
            if k_t > 0:
                t_energy = 0.5 * (sp0 * sp0 + sp1 * sp1 + sp2 * sp2) / k_t
        e_tangential += t_energy
        # -------------------------------------------- rolling (rolling_moments)
        m0 = m1 = m2 = 0.0
        r_energy = 0.0
        if rolling_friction > 0.0:
            k_r = k_t * r_star**2
            c0 = c1 = c2 = 0.0
            if found:
                c0, c1, c2, lost = _carry(
                    history[c, H_MOMENT],
                    history[c, H_MOMENT + 1],
                    history[c, H_MOMENT + 2],
                    p0,
                    p1,
                    p2,
                    n0,
                    n1,
                    n2,
                    twist,
                    k_t_old * r_star**2,
                    k_r,
                )
                loss_rolling += lost
            q0, q1, q2 = whi0 - wh0, whi1 - wh1, whi2 - wh2
            dq = q0 * n0 + q1 * n1 + q2 * n2
            i0, i1, i2 = (q0 - dq * n0) * dt, (q1 - dq * n1) * dt, (q2 - dq * n2) * dt
            (_, slip, m0, m1, m2, _, _, _, _, _, _) = _coulomb(
                c0, c1, c2, k_r, i0, i1, i2, 0.0, 0.0, 0.0, rolling_friction * r_star * pressing
            )
            loss_rolling += slip
            if k_r > 0:
                r_energy = 0.5 * (m0 * m0 + m1 * m1 + m2 * m2) / k_r
        e_rolling += r_energy
        # -------------------------------------------- history (in place)
        touching[c] = True
        history[c, 0] = n0
        history[c, 1] = n1
        history[c, 2] = n2
        history[c, H_FORCE] = sp0
        history[c, H_FORCE + 1] = sp1
        history[c, H_FORCE + 2] = sp2
        history[c, H_K_T] = k_t
        history[c, H_MOMENT] = m0
        history[c, H_MOMENT + 1] = m1
        history[c, H_MOMENT + 2] = m2
        history[c, H_T_ENERGY] = t_energy
        history[c, H_R_ENERGY] = r_energy
        # -------------------------------------------- sums onto the spheres
        f0 = fn * n0 + ft0
        f1 = fn * n1 + ft1
        f2 = fn * n2 + ft2
        # torque on i: −(lever_i n) × f_t + M_r
        a0, a1, a2 = lever_i * n0, lever_i * n1, lever_i * n2
        force[i, 0] -= f0
        force[i, 1] -= f1
        force[i, 2] -= f2
        torque[i, 0] += -(a1 * ft2 - a2 * ft1) + m0
        torque[i, 1] += -(a2 * ft0 - a0 * ft2) + m1
        torque[i, 2] += -(a0 * ft1 - a1 * ft0) + m2
        if sphere:
            b0, b1, b2 = lever_p * n0, lever_p * n1, lever_p * n2
            force[p, 0] += f0
            force[p, 1] += f1
            force[p, 2] += f2
            torque[p, 0] += -(b1 * ft2 - b2 * ft1) - m0
            torque[p, 1] += -(b2 * ft0 - b0 * ft2) - m1
            torque[p, 2] += -(b0 * ft1 - b1 * ft0) - m2
        # the dashpots' share (interactions._on_spheres): normal + sticking tangential dashpot
        # in columns 0-5, a sliding contact's tangential dashpot in 6-11
        col = 6 if slipping else 0
        g0 = dn * n0 + (0.0 if slipping else dd0)
        g1 = dn * n1 + (0.0 if slipping else dd1)
        g2 = dn * n2 + (0.0 if slipping else dd2)
        dashpot[i, 0] -= g0
        dashpot[i, 1] -= g1
        dashpot[i, 2] -= g2
        dashpot[i, col + 3] += -(a1 * dd2 - a2 * dd1)
        dashpot[i, col + 4] += -(a2 * dd0 - a0 * dd2)
        dashpot[i, col + 5] += -(a0 * dd1 - a1 * dd0)
        if slipping:
            dashpot[i, 6] -= dd0
            dashpot[i, 7] -= dd1
            dashpot[i, 8] -= dd2
        if sphere:
            dashpot[p, 0] += g0
            dashpot[p, 1] += g1
            dashpot[p, 2] += g2
            dashpot[p, col + 3] += -(b1 * dd2 - b2 * dd1)
            dashpot[p, col + 4] += -(b2 * dd0 - b0 * dd2)
            dashpot[p, col + 5] += -(b0 * dd1 - b1 * dd0)
            if slipping:
                dashpot[p, 6] += dd0
                dashpot[p, 7] += dd1
                dashpot[p, 8] += dd2
        if report:
            gap_out[c] = gap
            fn_out[c] = fn_rep
            ft_out[c] = math.sqrt(fr0 * fr0 + fr1 * fr1 + fr2 * fr2)
            g0 = fn_rep * n0 + fr0
            g1 = fn_rep * n1 + fr1
            g2 = fn_rep * n2 + fr2
            reported[i, 0] -= g0
            reported[i, 1] -= g1
            reported[i, 2] -= g2
            if sphere:
                reported[p, 0] += g0
                reported[p, 1] += g1
                reported[p, 2] += g2
    sums[0] = e_normal
    sums[1] = e_tangential
    sums[2] = e_rolling
    sums[3] = 0.0  # the dashpot powers come from ``dashpot`` and the full-step velocities
    sums[4] = 0.0
    sums[5] = loss_friction
    sums[6] = loss_rolling


# --------------------------------------------------------------------------------------------
# the step loop


@njit(**_INLINE)
def _sign(x):
    """np.sign for a float (0 at 0, nan stays nan)."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return x * 0.0 if x != x else 0.0


@njit(**_JIT)
def applied_forces(t, load_sphere, load_direction, load_times, load_forces, load_count, applied):
    """loads.load_forces at time t into the rows of ``applied`` that carry a load (the others
    stay zero): loads.load_magnitudes for each load, summed per sphere in load order."""
    for l in range(load_sphere.shape[0]):
        for a in range(3):
            applied[load_sphere[l], a] = 0.0
    for l in range(load_sphere.shape[0]):
        count = load_count[l]
        passed = 0
        for j in range(load_times.shape[1]):
            if load_times[l, j] <= t:
                passed += 1
        upper = min(max(passed, 1), max(count - 1, 1))
        upper = min(upper, count - 1)
        lower = max(upper - 1, 0)
        t0, t1 = load_times[l, lower], load_times[l, upper]
        f0, f1 = load_forces[l, lower], load_forces[l, upper]
        slope = (f1 - f0) / (t1 - t0) if upper > lower else 0.0
        value = f0 + slope * (t - t0)
        if passed == 0:
            value = load_forces[l, 0]
        for a in range(3):
            applied[load_sphere[l], a] += value * load_direction[l, a]


@njit(**_JIT)
def drift(position, velocity, acc, reference, dt):
    """integrator.half_kick then drift, positions only, in place; returns the largest squared
    displacement since ``reference`` (neighbours.needs_rebuild)."""
    h = 0.5 * dt
    largest = 0.0
    for s in range(position.shape[0]):
        moved = 0.0
        for a in range(3):
            x = position[s, a] + dt * (velocity[s, a] + h * acc[s, a])
            position[s, a] = x
            d = x - reference[s, a]
            moved += d * d
        largest = max(largest, moved)
    return largest


@njit(**_JIT)
def kick(
    h,
    dt,
    fuse_drift,
    position,
    velocity,
    spin,
    acc,
    ang,
    force,
    torque,
    dashpot,
    mass,
    gravity,
    applied,
    has_loads,
    inertial_mass,
    inertial_inertia,
    inverse_mass,
    inverse_inertia,
    fixed,
    local,
    viscous,
    reference,
    out,
):
    """solver.run after the force evaluation, one pass over the spheres, in place: the half-step
    velocities (from velocity and acc of the last step), the unbalanced force with
    gravity, loads and global damping (``total``), the new accelerations and the closing half
    kick; the contact ``force``/``torque`` accumulators are zeroed for the next evaluation. With
    ``fuse_drift`` the next step's half kick and drift follow (positions only).

    The accelerations are the unbalanced force times the inverse (inertial) mass and moment
    of inertia — integrator.acceleration divides; a product is several times cheaper than a
    division and differs from it by at most one rounding (1 ulp of a).

    ``out`` = (damping power Σ F_d·v + Σ T_d·ω, external power Σ F_applied·v, largest squared
    displacement since ``reference`` after the drift, Σ (x + v + ω) for the finiteness test,
    the power the contact dashpots and the sliding dashpots dissipate, −Σ (F·v + T·ω) of
    ``dashpot`` with the new velocities, whose accumulators are zeroed:
    interactions.dashpot_power)."""
    p_dash = 0.0
    p_slide = 0.0
    p_force = 0.0
    p_torque = 0.0
    p_external = 0.0
    largest = 0.0
    check = 0.0
    for s in range(position.shape[0]):
        m = inertial_mass[s]
        inertia = inertial_inertia[s]
        inv_m = inverse_mass[s]
        inv_i = inverse_inertia[s]
        still = fixed[s]
        moved = 0.0
        for a in range(3):
            vh = velocity[s, a] + h * acc[s, a]
            wh = spin[s, a] + h * ang[s, a]
            vp = vh  # velocity-dependent forces take the half-step velocity (integrator.py)
            wp = wh
            f = force[s, a] + mass[s] * gravity[a]  # + gravity_force = mass[:, None] * g
            if has_loads:
                f = f + applied[s, a]
            t = torque[s, a]
            damp_f = 0.0
            damp_t = 0.0
            if local > 0.0:
                damp_f += -local * abs(f) * _sign(vp)
                damp_t += -local * abs(t) * _sign(wp)
            if viscous > 0.0:
                damp_f += -viscous * m * vp
                damp_t += -viscous * inertia * wp
            if still:
                an = 0.0
                bn = 0.0
            else:
                an = (f + damp_f) * inv_m
                bn = (t + damp_t) * inv_i
            v = vh + h * an
            w = wh + h * bn
            p_force += damp_f * v
            p_torque += damp_t * w
            p_dash += dashpot[s, a] * v + dashpot[s, 3 + a] * w
            p_slide += dashpot[s, 6 + a] * v + dashpot[s, 9 + a] * w
            dashpot[s, a] = 0.0
            dashpot[s, 3 + a] = 0.0
            dashpot[s, 6 + a] = 0.0
            dashpot[s, 9 + a] = 0.0
            if has_loads:
                p_external += applied[s, a] * v
            x = position[s, a]
            check += x + v + w
            velocity[s, a] = v
            spin[s, a] = w
            acc[s, a] = an
            ang[s, a] = bn
            force[s, a] = 0.0
            torque[s, a] = 0.0
            if fuse_drift:
                x = x + dt * (v + h * an)
                position[s, a] = x
                d = x - reference[s, a]
                moved += d * d
        largest = max(largest, moved)
    out[0] = p_force + p_torque
    out[1] = p_external
    out[2] = largest
    out[3] = check
    out[4] = -p_dash
    out[5] = -p_slide


@njit(**_JIT)
def kick_plain(
    h,
    dt,
    fuse_drift,
    position,
    velocity,
    spin,
    acc,
    ang,
    force,
    torque,
    dashpot,
    mass,
    gravity,
    inverse_mass,
    inverse_inertia,
    reference,
    out,
):
    """:func:`kick` without loads and global damping (then the same arithmetic), written
    without branches in the loop — fixed spheres have zero inverse mass and inertia, so their
    accelerations are 0 — which makes it about twice as fast; ``out`` as :func:`kick` (the
    damping and external powers are 0; out[3] is inf if a position or velocity is not
    finite, else 0; out[4], out[5] the dashpot powers)."""
    g0, g1, g2 = gravity[0], gravity[1], gravity[2]
    largest = 0.0
    bad = False
    p_dash = 0.0
    p_slide = 0.0
    for s in range(position.shape[0]):
        inv_m = inverse_mass[s]
        inv_i = inverse_inertia[s]
        m = mass[s]
        moved = 0.0
        for a in range(3):
            g = g0 if a == 0 else (g1 if a == 1 else g2)
            vh = velocity[s, a] + h * acc[s, a]
            wh = spin[s, a] + h * ang[s, a]
            an = (force[s, a] + m * g) * inv_m
            bn = torque[s, a] * inv_i
            v = vh + h * an
            w = wh + h * bn
            p_dash += dashpot[s, a] * v + dashpot[s, 3 + a] * w
            p_slide += dashpot[s, 6 + a] * v + dashpot[s, 9 + a] * w
            dashpot[s, a] = 0.0
            dashpot[s, 3 + a] = 0.0
            dashpot[s, 6 + a] = 0.0
            dashpot[s, 9 + a] = 0.0
            x = position[s, a]
            y = x + v + w
            bad |= y - y != 0.0  # inf or nan
            velocity[s, a] = v
            spin[s, a] = w
            acc[s, a] = an
            ang[s, a] = bn
            force[s, a] = 0.0
            torque[s, a] = 0.0
            if fuse_drift:
                x = x + dt * (v + h * an)
                position[s, a] = x
                d = x - reference[s, a]
                moved += d * d
        largest = largest if largest >= moved else moved
    out[0] = 0.0
    out[1] = 0.0
    out[2] = largest
    out[3] = math.inf if bad else 0.0
    out[4] = -p_dash
    out[5] = -p_slide


@njit(**_JIT)
def advance(
    first_step,
    last_step,
    report_step,
    drifted,
    dt,
    rebuild_squared,
    cand_i,
    cand_p,
    pair_count,
    reference,
    position,
    velocity,
    spin,
    acc,
    ang,
    radius,
    body_inverse_radius,
    body_inverse_mass,
    body_true_inverse_mass,
    body_normal_compliance,
    body_shear_compliance,
    wall_point,
    wall_normal,
    law,
    inertial_mass,
    inertial_inertia,
    inverse_mass,
    inverse_inertia,
    fixed,
    mass,
    gravity,
    load_sphere,
    load_direction,
    load_times,
    load_forces,
    load_count,
    applied,
    local,
    viscous,
    history,
    touching,
    force,
    torque,
    dashpot,
    gap_out,
    fn_out,
    ft_out,
    reported,
    sums,
    out,
    ledger,
):
    """Steps first_step..last_step of solver.run's loop (t = step dt) in place, from the state
    after step first_step − 1 (positions already drifted if ``drifted``). Returns (step, code):
    ``DONE`` after last_step; ``REBUILD`` when the positions of ``step`` (drifted) have moved
    more than the skin criterion allows — the caller rebuilds the list and calls again with
    drifted=True; ``NON_FINITE`` when step produced a non-finite position or velocity.

    The ledger (``ledger``, L_* entries) integrates the powers with the trapezoidal rule and adds
    the losses as solver.run does. ``report_step``: the step whose contacts are reported."""
    h = 0.5 * dt
    has_loads = load_sphere.shape[0] > 0
    plain = not has_loads and not local > 0.0 and not viscous > 0.0
    step = first_step
    check_list = not drifted
    moved = 0.0
    if not drifted and step <= last_step:
        moved = drift(position, velocity, acc, reference, dt)
    while step <= last_step:
        if check_list and moved > rebuild_squared:
            return step, REBUILD
        check_list = True
        t = step * dt
        if has_loads:
            applied_forces(
                t, load_sphere, load_direction, load_times, load_forces, load_count, applied
            )
        report = step == report_step
        if report:
            reported[:] = 0.0
        contact_forces(
            cand_i, cand_p, pair_count, position, velocity, acc, spin, ang, True, h, dt,
            radius, body_inverse_radius, body_inverse_mass, body_true_inverse_mass,
            body_normal_compliance, body_shear_compliance, wall_point, wall_normal, law,
            history, touching, force, torque, dashpot, report, gap_out, fn_out, ft_out, reported,
            sums,
        )  # fmt: skip
        if plain:
            kick_plain(
                h, dt, step < last_step, position, velocity, spin, acc, ang, force, torque,
                dashpot, mass, gravity, inverse_mass, inverse_inertia, reference, out,
            )  # fmt: skip
        else:
            kick(
                h, dt, step < last_step, position, velocity, spin, acc, ang, force, torque,
                dashpot, mass, gravity, applied, has_loads, inertial_mass, inertial_inertia,
                inverse_mass, inverse_inertia, fixed, local, viscous, reference, out,
            )  # fmt: skip
        if not math.isfinite(out[3]):
            return step, NON_FINITE
        moved = out[2]
        # the ledger (solver.run: powers, trapezoid, losses)
        p_damping, p_friction, p_global, p_external = out[4], out[5], -out[0], out[1]
        ledger[L_CONTACT_DAMPING] += 0.5 * (ledger[L_P_DAMPING] + p_damping) * dt
        ledger[L_FRICTION] += 0.5 * (ledger[L_P_FRICTION] + p_friction) * dt
        ledger[L_GLOBAL] += 0.5 * (ledger[L_P_GLOBAL] + p_global) * dt
        ledger[L_EXTERNAL_WORK] += 0.5 * (ledger[L_P_EXTERNAL] + p_external) * dt
        ledger[L_SUPPLIED] += 0.5 * (abs(ledger[L_P_EXTERNAL]) + abs(p_external)) * dt
        ledger[L_P_DAMPING] = p_damping
        ledger[L_P_FRICTION] = p_friction
        ledger[L_P_GLOBAL] = p_global
        ledger[L_P_EXTERNAL] = p_external
        ledger[L_FRICTION] += sums[5] + ledger[L_PENDING_T]
        ledger[L_ROLLING] += sums[6] + ledger[L_PENDING_R]
        ledger[L_PENDING_T] = 0.0
        ledger[L_PENDING_R] = 0.0
        ledger[L_E_NORMAL] = sums[0]
        ledger[L_E_TANGENTIAL] = sums[1]
        ledger[L_E_ROLLING] = sums[2]
        step += 1
    return last_step, DONE


# --------------------------------------------------------------------------------------------
# the neighbour list


@njit(**_JIT)
def _grow(array, size):
    bigger = np.empty(max(2 * array.shape[0], size), dtype=array.dtype)
    bigger[: array.shape[0]] = array
    return bigger


@njit(**_JIT)
def build_candidates(position, radius, wall_point, wall_normal, margin):
    """neighbours.build_neighbour_list's candidates — sphere pairs (i < j) with gap < margin,
    then sphere–wall pairs with gap < margin, sorted by key — found with a cell grid (cells at
    least 2 max R + margin wide, the k-d tree's query radius) instead of scipy's k-d tree.
    Returns (i, partner, key, pair_count).

    Each cell is paired with itself and its 13 "forward" neighbours (every pair of cells once),
    the spheres gathered in cell order; the pairs found are then bucketed by their smaller index
    (a counting sort) and each bucket sorted, which gives the key order."""
    n = position.shape[0]
    n_walls = wall_point.shape[0]
    pair_lo = np.empty(0, dtype=np.int64)
    pair_hi = np.empty(0, dtype=np.int64)
    found = 0
    if n > 1:
        cutoff = 2.0 * radius.max() + margin
        lo = np.empty(3)
        extent = np.empty(3)
        for a in range(3):
            lo[a] = position[:, a].min()
            extent[a] = position[:, a].max() - lo[a]
            if not extent[a] < 1e300:  # a blown-up state: one layer of cells on this axis
                extent[a] = 0.0
        cell = cutoff
        while True:  # coarser cells if the grid would have many more cells than spheres
            cells = 1.0
            for a in range(3):
                cells *= math.floor(extent[a] / cell) + 1.0
            if cells <= 2 * n + 64:
                break
            cell *= max(1.25, (cells / (2 * n + 64)) ** (1.0 / 3.0))
        dims = np.empty(3, dtype=np.int64)
        total = 1
        for a in range(3):
            dims[a] = int(math.floor(extent[a] / cell)) + 1
            total *= dims[a]
        cell_of = np.empty(n, dtype=np.int64)
        start = np.zeros(total + 1, dtype=np.int64)
        for s in range(n):
            linear = 0
            for a in range(3):
                q = (position[s, a] - lo[a]) / cell
                q = 0 if not q > 0.0 else min(int(min(q, 1e15)), dims[a] - 1)
                linear = linear * dims[a] + q
            cell_of[s] = linear
            start[linear + 1] += 1
        for c in range(total):
            start[c + 1] += start[c]
        fill = start[:-1].copy()
        member = np.empty(n, dtype=np.int64)
        for s in range(n):
            member[fill[cell_of[s]]] = s
            fill[cell_of[s]] += 1
        gathered = np.empty((n, 4))  # x, y, z, R in cell order
        for slot in range(n):
            s = member[slot]
            gathered[slot, 0] = position[s, 0]
            gathered[slot, 1] = position[s, 1]
            gathered[slot, 2] = position[s, 2]
            gathered[slot, 3] = radius[s]
        capacity = 8 * n + 16
        pair_lo = np.empty(capacity, dtype=np.int64)
        pair_hi = np.empty(capacity, dtype=np.int64)
        ny, nz = dims[1], dims[2]
        for c in range(total):
            first, last = start[c], start[c + 1]
            if first == last:
                continue
            cx = c // (ny * nz)
            cy = (c // nz) % ny
            cz = c % nz
            for offset in range(14):
                if offset == 0:
                    dx = dy = dz = 0
                else:  # the 13 neighbours after this cell in (dx, dy, dz) order
                    code = offset + 13
                    dx = code // 9 - 1
                    dy = (code // 3) % 3 - 1
                    dz = code % 3 - 1
                ox, oy, oz = cx + dx, cy + dy, cz + dz
                if ox >= dims[0] or oy < 0 or oy >= ny or oz < 0 or oz >= nz:
                    continue
                other = (ox * ny + oy) * nz + oz
                other_last = start[other + 1]
                for a in range(first, last):
                    b0 = a + 1 if offset == 0 else start[other]
                    xa, ya, za = gathered[a, 0], gathered[a, 1], gathered[a, 2]
                    for b in range(b0, other_last):
                        d0 = gathered[b, 0] - xa
                        d1 = gathered[b, 1] - ya
                        d2 = gathered[b, 2] - za
                        squared = d0 * d0 + d1 * d1 + d2 * d2
                        if squared >= cutoff * cutoff * (1.0 + 1e-9):
                            continue
                        i, j = member[a], member[b]
                        if j < i:
                            i, j = j, i
                        # the reference's gap: |x_j − x_i| − R_i − R_j with i < j
                        e0 = position[j, 0] - position[i, 0]
                        e1 = position[j, 1] - position[i, 1]
                        e2 = position[j, 2] - position[i, 2]
                        gap = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2) - radius[i] - radius[j]
                        if gap < margin:
                            if found == pair_lo.shape[0]:
                                pair_lo = _grow(pair_lo, found + 1)
                                pair_hi = _grow(pair_hi, found + 1)
                            pair_lo[found] = i
                            pair_hi[found] = j
                            found += 1
    # sphere pairs in key order: bucket by i (counting sort), sort the partners of each i
    wall_count = 0
    per_i = np.zeros(n + 1, dtype=np.int64)
    for q in range(found):
        per_i[pair_lo[q] + 1] += 1
    for i in range(n):
        per_i[i + 1] += per_i[i]
    heights = np.empty((n, n_walls))
    offsets = np.empty(n_walls)
    for k in range(n_walls):
        offsets[k] = (
            wall_point[k, 0] * wall_normal[k, 0]
            + wall_point[k, 1] * wall_normal[k, 1]
            + wall_point[k, 2] * wall_normal[k, 2]
        )
    for i in range(n):
        for k in range(n_walls):
            height = (
                position[i, 0] * wall_normal[k, 0]
                + position[i, 1] * wall_normal[k, 1]
                + position[i, 2] * wall_normal[k, 2]
            ) - offsets[k]
            heights[i, k] = height
            if height - radius[i] < margin:
                wall_count += 1
    count = found + wall_count
    cand_i = np.empty(count, dtype=np.int64)
    cand_p = np.empty(count, dtype=np.int64)
    key = np.empty(count, dtype=np.int64)
    cursor = per_i[:-1].copy()
    for q in range(found):
        slot = cursor[pair_lo[q]]
        cand_i[slot] = pair_lo[q]
        cand_p[slot] = pair_hi[q]
        cursor[pair_lo[q]] += 1
    for i in range(n):
        for a in range(per_i[i] + 1, per_i[i + 1]):  # insertion sort: few partners each
            value = cand_p[a]
            b = a - 1
            while b >= per_i[i] and cand_p[b] > value:
                cand_p[b + 1] = cand_p[b]
                b -= 1
            cand_p[b + 1] = value
    slot = found
    for i in range(n):
        for k in range(n_walls):
            if heights[i, k] - radius[i] < margin:
                cand_i[slot] = i
                cand_p[slot] = n + k
                slot += 1
    for c in range(count):
        if c < found:
            key[c] = cand_i[c] * n + cand_p[c]
        else:
            key[c] = n * n + cand_i[c] * n_walls + (cand_p[c] - n)
    return cand_i, cand_p, key, found


@njit(**_JIT)
def carry_rows(old_key, old_history, old_touching, key, history, touching):
    """fast.carry_history: the rows of touching contacts copied to the rebuilt list (``history``
    and ``touching`` zero on entry) by merging the two sorted key arrays; returns the
    tangential and rolling energy of touching contacts the new list does not hold."""
    lost_t = 0.0
    lost_r = 0.0
    j = 0
    size = key.shape[0]
    for o in range(old_key.shape[0]):
        if not old_touching[o]:
            continue
        wanted = old_key[o]
        while j < size and key[j] < wanted:
            j += 1
        if j < size and key[j] == wanted:
            touching[j] = True
            for col in range(H_COLUMNS):
                history[j, col] = old_history[o, col]
        else:
            lost_t += old_history[o, H_T_ENERGY]
            lost_r += old_history[o, H_R_ENERGY]
    return lost_t, lost_r
