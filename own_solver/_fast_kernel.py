"""numba kernels of :mod:`own_solver.fast` (imported only when the fast path runs).

Each block mirrors a function of the reference — named in the comments — with the same order of
floating-point operations where that is cheap, so that the two paths agree to round-off.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_SQRT_5_6 = math.sqrt(5.0 / 6.0)


@njit(cache=True, inline="always")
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


@njit(cache=True, inline="always")
def _coulomb(f0, f1, f2, k, i0, i1, i2, d0, d1, d2, cap, out):
    """tangential.coulomb_spring for one contact. Writes into ``out`` (9,): total force (3),
    new spring (3), scaled dashpot (3); returns (slipping, slip loss)."""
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
    out[0] = s0 * scale
    out[1] = s1 * scale
    out[2] = s2 * scale
    out[3] = n0
    out[4] = n1
    out[5] = n2
    out[6] = d0 * scale
    out[7] = d1 * scale
    out[8] = d2 * scale
    return slipping, loss


@njit(cache=True, inline="always")
def _carry(v0, v1, v2, p0, p1, p2, n0, n1, n2, twist, k_old, k_new, out):
    """geometry.rotate_with_contact then tangential.rescale_on_shrinking for one contact;
    writes the carried vector into out[0:3], returns the rescale loss."""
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
    cos_t = math.cos(twist)
    sin_t = math.sin(twist)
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
    out[0] = w0 * ratio
    out[1] = w1 * ratio
    out[2] = w2 * ratio
    squared = w0 * w0 + w1 * w1 + w2 * w2
    before = 0.5 * squared / k_old if k_old > 0 else 0.0
    after = 0.5 * squared * ratio**2 / k_new if k_new > 0 else 0.0
    return before - after


@njit(cache=True)
def pair_loop(
    cand_i,
    cand_p,
    pair_count,
    position,
    v_half,
    w_half,
    v_pred,
    w_pred,
    radius,
    body_inverse_radius,
    body_inverse_mass,
    body_true_inverse_mass,
    body_normal_compliance,
    body_shear_compliance,
    wall_point,
    wall_normal,
    is_hooke,
    k_n,
    k_t_given,
    zeta,
    friction,
    rolling_friction,
    tension,
    tangential_damping,
    dt,
    h_normal,
    h_force,
    h_k_t,
    h_moment,
    h_touching,
    h_t_energy,
    h_r_energy,
    o_normal,
    o_force,
    o_k_t,
    o_moment,
    o_touching,
    o_t_energy,
    o_r_energy,
    gap_out,
    fn_reported,
    ft_reported,
    on_partner,
    on_i,
    torque_i_sum,
    torque_p_sum,
    rep_partner,
    rep_i,
    force,
    torque,
    reported,
    sums,
):
    """interactions.contact_forces over every candidate (no bonds, no bridges): writes the new
    history, the per-candidate table values, the per-sphere sums and the ledger sums
    (elastic normal/tangential/rolling, damping and friction power, friction and rolling loss)."""
    n = position.shape[0]
    on_partner[:] = 0.0
    on_i[:] = 0.0
    torque_i_sum[:] = 0.0
    torque_p_sum[:] = 0.0
    rep_partner[:] = 0.0
    rep_i[:] = 0.0
    e_normal = 0.0
    e_tangential = 0.0
    e_rolling = 0.0
    p_damping = 0.0
    p_friction = 0.0
    loss_friction = 0.0
    loss_rolling = 0.0
    exponent = 0.0 if is_hooke else 0.25
    has_spring = friction > 0.0 or rolling_friction > 0.0
    out_t = np.empty(9)
    out_r = np.empty(9)
    out_rep = np.empty(9)
    carried = np.empty(3)
    zero = 0.0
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
            distance = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
            gap = distance - radius[i] - radius[p]
        else:
            k = p - n
            gap = (
                (position[i, 0] - wall_point[k, 0]) * wall_normal[k, 0]
                + (position[i, 1] - wall_point[k, 1]) * wall_normal[k, 1]
                + (position[i, 2] - wall_point[k, 2]) * wall_normal[k, 2]
            ) - radius[i]
        gap_out[c] = gap
        if h_touching[c] and not gap < 0.0:
            # a spring of the previous step whose bodies no longer touch: deleted
            loss_friction += h_t_energy[c]
            loss_rolling += h_r_energy[c]
        if not gap < 0.0:
            o_touching[c] = False
            o_force[c, 0] = zero
            o_force[c, 1] = zero
            o_force[c, 2] = zero
            o_moment[c, 0] = zero
            o_moment[c, 1] = zero
            o_moment[c, 2] = zero
            o_k_t[c] = zero
            o_t_energy[c] = zero
            o_r_energy[c] = zero
            fn_reported[c] = zero
            ft_reported[c] = zero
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
        found = h_touching[c]
        # -------------------------------------------- effective properties (materials.py)
        r_star = 1.0 / (body_inverse_radius[i] + body_inverse_radius[p])
        moving = body_inverse_mass[i] + body_inverse_mass[p]
        true = body_true_inverse_mass[i] + body_true_inverse_mass[p]
        m_star = 1.0 / (moving if moving > 0.0 else true)
        e_star = 1.0 / (body_normal_compliance[i] + body_normal_compliance[p])
        g_star = 1.0 / (body_shear_compliance[i] + body_shear_compliance[p])
        lever_i = radius[i] - 0.5 * overlap
        # -------------------------------------------- contact-point velocities (live_pairs)
        if sphere:
            lever_p = radius[p] - 0.5 * overlap
            vp0, vp1, vp2 = v_pred[p, 0], v_pred[p, 1], v_pred[p, 2]
            wp0, wp1, wp2 = w_pred[p, 0], w_pred[p, 1], w_pred[p, 2]
            vh0, vh1, vh2 = v_half[p, 0], v_half[p, 1], v_half[p, 2]
            wh0, wh1, wh2 = w_half[p, 0], w_half[p, 1], w_half[p, 2]
        else:
            lever_p = 0.0
            vp0 = vp1 = vp2 = wp0 = wp1 = wp2 = 0.0
            vh0 = vh1 = vh2 = wh0 = wh1 = wh2 = 0.0
        # relative_pred = v[p] − v[i] − (lever_i ω_i + lever_p ω_p) × n
        u0 = lever_i * w_pred[i, 0] + lever_p * wp0
        u1 = lever_i * w_pred[i, 1] + lever_p * wp1
        u2 = lever_i * w_pred[i, 2] + lever_p * wp2
        rp0 = vp0 - v_pred[i, 0] - (u1 * n2 - u2 * n1)
        rp1 = vp1 - v_pred[i, 1] - (u2 * n0 - u0 * n2)
        rp2 = vp2 - v_pred[i, 2] - (u0 * n1 - u1 * n0)
        u0 = lever_i * w_half[i, 0] + lever_p * wh0
        u1 = lever_i * w_half[i, 1] + lever_p * wh1
        u2 = lever_i * w_half[i, 2] + lever_p * wh2
        rh0 = vh0 - v_half[i, 0] - (u1 * n2 - u2 * n1)
        rh1 = vh1 - v_half[i, 1] - (u2 * n0 - u0 * n2)
        rh2 = vh2 - v_half[i, 2] - (u0 * n1 - u1 * n0)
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
        p_damping += (fn - elastic) * rate
        pressing = max(fn, 0.0)
        pressing_rep = max(fn_rep, 0.0)
        fn_reported[c] = fn_rep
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
            p0, p1, p2 = h_normal[c, 0], h_normal[c, 1], h_normal[c, 2]
            k_t_old = h_k_t[c]
        else:
            p0, p1, p2 = n0, n1, n2
            k_t_old = 0.0
        twist = (
            0.5
            * ((w_half[i, 0] + wh0) * n0 + (w_half[i, 1] + wh1) * n1 + (w_half[i, 2] + wh2) * n2)
            * dt
        )
        ft0 = ft1 = ft2 = 0.0
        fr0 = fr1 = fr2 = 0.0
        t_energy = 0.0
        if friction > 0.0:
            if found:
                loss_friction += _carry(
                    h_force[c, 0],
                    h_force[c, 1],
                    h_force[c, 2],
                    p0,
                    p1,
                    p2,
                    n0,
                    n1,
                    n2,
                    twist,
                    k_t_old,
                    k_t,
                    carried,
                )
            else:
                carried[0] = carried[1] = carried[2] = 0.0
            # tangential parts of the predicted and half-step relative velocities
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
            slipping, slip = _coulomb(
                carried[0],
                carried[1],
                carried[2],
                k_t,
                i0,
                i1,
                i2,
                onset * uw0,
                onset * uw1,
                onset * uw2,
                friction * pressing,
                out_t,
            )
            _coulomb(
                carried[0],
                carried[1],
                carried[2],
                k_t,
                i0,
                i1,
                i2,
                uw0,
                uw1,
                uw2,
                friction * pressing_rep,
                out_rep,
            )
            ft0, ft1, ft2 = out_t[0], out_t[1], out_t[2]
            fr0, fr1, fr2 = out_rep[0], out_rep[1], out_rep[2]
            o_force[c, 0], o_force[c, 1], o_force[c, 2] = out_t[3], out_t[4], out_t[5]
            power = -(out_t[6] * tp0 + out_t[7] * tp1 + out_t[8] * tp2)
            if slipping:
                p_friction += power
            else:
                p_damping += power
            loss_friction += slip
            if k_t > 0:
                t_energy = (
                    0.5 * (out_t[3] * out_t[3] + out_t[4] * out_t[4] + out_t[5] * out_t[5]) / k_t
                )
        else:
            o_force[c, 0] = o_force[c, 1] = o_force[c, 2] = 0.0
        e_tangential += t_energy
        ft_reported[c] = math.sqrt(fr0 * fr0 + fr1 * fr1 + fr2 * fr2)
        # -------------------------------------------- rolling (rolling_moments)
        m0 = m1 = m2 = 0.0
        r_energy = 0.0
        if rolling_friction > 0.0:
            k_r = k_t * r_star**2
            if found:
                loss_rolling += _carry(
                    h_moment[c, 0],
                    h_moment[c, 1],
                    h_moment[c, 2],
                    p0,
                    p1,
                    p2,
                    n0,
                    n1,
                    n2,
                    twist,
                    k_t_old * r_star**2,
                    k_r,
                    carried,
                )
            else:
                carried[0] = carried[1] = carried[2] = 0.0
            q0, q1, q2 = w_half[i, 0] - wh0, w_half[i, 1] - wh1, w_half[i, 2] - wh2
            dq = q0 * n0 + q1 * n1 + q2 * n2
            i0, i1, i2 = (q0 - dq * n0) * dt, (q1 - dq * n1) * dt, (q2 - dq * n2) * dt
            _, slip = _coulomb(
                carried[0],
                carried[1],
                carried[2],
                k_r,
                i0,
                i1,
                i2,
                0.0,
                0.0,
                0.0,
                rolling_friction * r_star * pressing,
                out_r,
            )
            m0, m1, m2 = out_r[0], out_r[1], out_r[2]
            loss_rolling += slip
            if k_r > 0:
                r_energy = 0.5 * (m0 * m0 + m1 * m1 + m2 * m2) / k_r
        e_rolling += r_energy
        o_moment[c, 0], o_moment[c, 1], o_moment[c, 2] = m0, m1, m2
        # -------------------------------------------- history
        o_touching[c] = True
        o_normal[c, 0], o_normal[c, 1], o_normal[c, 2] = n0, n1, n2
        o_k_t[c] = k_t
        o_t_energy[c] = t_energy
        o_r_energy[c] = r_energy
        # -------------------------------------------- sums onto the spheres
        f0 = fn * n0 + ft0
        f1 = fn * n1 + ft1
        f2 = fn * n2 + ft2
        g0 = fn_rep * n0 + fr0
        g1 = fn_rep * n1 + fr1
        g2 = fn_rep * n2 + fr2
        # torque on i: −(lever_i n) × f_t + M_r
        a0, a1, a2 = lever_i * n0, lever_i * n1, lever_i * n2
        on_i[i, 0] += f0
        on_i[i, 1] += f1
        on_i[i, 2] += f2
        rep_i[i, 0] += g0
        rep_i[i, 1] += g1
        rep_i[i, 2] += g2
        torque_i_sum[i, 0] += -(a1 * ft2 - a2 * ft1) + m0
        torque_i_sum[i, 1] += -(a2 * ft0 - a0 * ft2) + m1
        torque_i_sum[i, 2] += -(a0 * ft1 - a1 * ft0) + m2
        if sphere:
            b0, b1, b2 = lever_p * n0, lever_p * n1, lever_p * n2
            on_partner[p, 0] += f0
            on_partner[p, 1] += f1
            on_partner[p, 2] += f2
            rep_partner[p, 0] += g0
            rep_partner[p, 1] += g1
            rep_partner[p, 2] += g2
            torque_p_sum[p, 0] += -(b1 * ft2 - b2 * ft1) - m0
            torque_p_sum[p, 1] += -(b2 * ft0 - b0 * ft2) - m1
            torque_p_sum[p, 2] += -(b0 * ft1 - b1 * ft0) - m2
    for s in range(n):
        for a in range(3):
            force[s, a] = on_partner[s, a] - on_i[s, a]
            reported[s, a] = rep_partner[s, a] - rep_i[s, a]
            torque[s, a] = torque_i_sum[s, a] + torque_p_sum[s, a]
    sums[0] = e_normal
    sums[1] = e_tangential
    sums[2] = e_rolling
    sums[3] = p_damping
    sums[4] = p_friction
    sums[5] = loss_friction
    sums[6] = loss_rolling


@njit(cache=True)
def kick_drift(position, velocity, spin, acc, ang, dt, reference, v_half, w_half, v_pred, w_pred):
    """integrator.half_kick, drift and predicted_velocity in one pass, in place; returns the
    largest squared displacement since ``reference`` (neighbours.needs_rebuild)."""
    h = 0.5 * dt
    largest = 0.0
    for s in range(position.shape[0]):
        moved = 0.0
        for a in range(3):
            vh = velocity[s, a] + h * acc[s, a]
            wh = spin[s, a] + h * ang[s, a]
            v_half[s, a] = vh
            w_half[s, a] = wh
            v_pred[s, a] = vh + h * acc[s, a]
            w_pred[s, a] = wh + h * ang[s, a]
            x = position[s, a] + dt * vh
            position[s, a] = x
            d = x - reference[s, a]
            moved += d * d
        largest = max(largest, moved)
    return largest


@njit(cache=True)
def accelerate_kick(
    force, torque, mass, inertia, fixed, v_half, w_half, dt, acc, ang, velocity, spin
):
    """integrator.acceleration and the closing half_kick in one pass, in place."""
    h = 0.5 * dt
    for s in range(force.shape[0]):
        for a in range(3):
            if fixed[s]:
                acc[s, a] = 0.0
                ang[s, a] = 0.0
            else:
                acc[s, a] = force[s, a] / mass[s]
                ang[s, a] = torque[s, a] / inertia[s]
            velocity[s, a] = v_half[s, a] + h * acc[s, a]
            spin[s, a] = w_half[s, a] + h * ang[s, a]
