"""numba kernels of :mod:`own_solver.fast` (imported only when the fast path runs).

The physics is not written here. Each law of own_solver is an elementwise function
(:mod:`own_solver.elementwise`) that this module registers with numba (:func:`_compile_laws`),
so that the loops below compile *the same functions* the numpy path calls with arrays:
:func:`own_solver.contact.contact_response` for a contact, ``materials`` for the effective
properties, ``geometry`` for the normal and gap, ``integrator`` for the kicks, the drift and
global damping, ``loads.piecewise_linear`` for the applied forces. What is here is the loop
structure: the per-candidate history, the accumulation per sphere, the step loop and its ledger,
the cell-grid neighbour list.

* :func:`contact_forces` — interactions.contact_forces over the candidate list, in place;
* :func:`advance` — the run loop's steps (solver.run) for a range of steps, without returning to
  Python;
* :func:`build_candidates` — neighbours.build_neighbour_list with a cell grid (the same list);
* :func:`carry_rows` — the history carried to a rebuilt list by merging the sorted keys.

The compiled forms of the three branching primitives (``select``, ``positive``, ``sign``) are
branches, and ``geometry.cos_sin`` of a small angle is a Taylor polynomial (agrees with libm to
rounding). All are compiled with ``error_model="numpy"`` (a division by zero gives inf/nan as in
numpy, and no zero-divisor checks are compiled in) and without fastmath (the order of
operations matters).

numba's cache is keyed by this file, numba's version, the CPU and the function's bytecode, not by
the law modules it compiles in; :func:`_invalidate_stale_cache` therefore keys it by the digest
of every own_solver source as well (own_solver._kernel_cache says where the cache lives).
"""

from __future__ import annotations

import math
import os
import types
from pathlib import Path

import numba
import numpy as np
from numba import njit, prange
from numba.extending import overload, register_jitable

if not {"NUMBA_THREADING_LAYER", "NUMBA_THREADING_LAYER_PRIORITY"} & set(os.environ):
    # the parallel loops' thread pool: GNU OpenMP before TBB. numba's own order takes TBB when
    # the system has it (YADE's Debian packages install libtbb), and TBB takes ~240 µs to start
    # a parallel region on this kind of machine, against ~2 µs for OpenMP (libgomp1, which the
    # set-up installs): a step on two threads starts three, and the settled 8000 bed steps in
    # 1.6 ms on OpenMP's pool, 2.1 ms on TBB's (docs/engines.md#settled-bed-bench-all-four-engines)
    numba.config.THREADING_LAYER_PRIORITY = ["omp", "tbb", "workqueue"]

from . import (
    bonds,
    contact,
    damping,
    elementwise,
    geometry,
    integrator,
    loads,
    materials,
    normal,
    rolling,
    tangential,
)


def _invalidate_stale_cache() -> bool:
    """Key numba's cache of this module by the digest of every own_solver source (and numpy's
    version), so machine code compiled from other law modules is never loaded, and delete the
    entries of other digests (own_solver._kernel_cache). Returns whether the kernels may be
    cached; False (compiled in memory) when no cache directory is writable or numba's cache
    machinery is not the one _kernel_cache knows."""
    try:
        from ._kernel_cache import install
    except (ImportError, AttributeError):
        return False
    return install(Path(__file__))


_CACHE = _invalidate_stale_cache()


# --------------------------------------------------------------------------------------------
# the laws, compiled


@overload(elementwise.select)
def _select(condition, if_true, if_false):
    def impl(condition, if_true, if_false):
        return if_true if condition else if_false

    return impl


@overload(elementwise.positive)
def _positive(value):
    def impl(value):
        return max(value, 0.0)

    return impl


@overload(elementwise.sign)
def _sign(value):
    def impl(value):
        if value > 0.0:
            return 1.0
        if value < 0.0:
            return -1.0
        return value * 0.0 if value != value else 0.0

    return impl


@overload(elementwise.power)
def _power(base, exponent):
    def impl(base, exponent):
        if exponent == 1.0:
            return base
        if exponent == 0.0:
            return 1.0
        return base**exponent

    return impl


@overload(normal.dashpot_onset_weight)
def _dashpot_onset_weight(overlap, approach_rate, dt, exponent=0.0):
    # the weight differs from 1 only on the step next to a surface crossing: its two powers
    # are taken there alone (numpy takes them everywhere and selects)
    def impl(overlap, approach_rate, dt, exponent=0.0):
        window = abs(approach_rate) * dt
        if window != 0.0:
            steps = overlap / window
            if steps < 1.0:
                return normal.crossing_weight(steps, exponent)
        return 1.0

    return impl


@overload(geometry.cos_sin)
def _cos_sin(angle):
    def impl(angle):
        # a contact turns by a small angle per step (|ω dt| ~ 1e-3): the Taylor polynomials (to
        # t⁸ and t⁹; truncation < 1e-17 relative for |t| < 0.01) agree with libm's to rounding
        # and cost a fraction of the two calls; larger angles go to libm
        if abs(angle) < 0.01:
            t2 = angle * angle
            cos_t = 1.0 - t2 * (0.5 - t2 * (1.0 / 24.0 - t2 * (1.0 / 720.0 - t2 * (1.0 / 40320.0))))
            sin_t = angle * (1.0 - t2 * (1.0 / 6.0 - t2 * (1.0 / 120.0 - t2 * (1.0 / 5040.0))))
            return cos_t, sin_t
        return math.cos(angle), math.sin(angle)

    return impl


#: the elementwise law functions the loops call (directly or through each other)
COMPILED_LAWS = (
    elementwise.safe_divisor,
    geometry.dot, geometry.cross, geometry.add, geometry.subtract, geometry.scale,
    geometry.norm, geometry.divide, geometry.tangential_part, geometry.contact_point_velocity,
    geometry.rotate_with_contact, geometry.project_keeping_length, geometry.rotate_small_angle,
    geometry.sphere_pair, geometry.sphere_wall,
    materials.effective_radius, materials.effective_mass, materials.effective_modulus,
    damping.hooke_damping_coefficient, damping.hertz_damping_coefficient,
    normal.hooke_force, normal.hooke_energy, normal.hertz_force, normal.hertz_energy,
    normal.hertz_tangent_stiffness, normal.normal_spring, normal.normal_dashpot_coefficient,
    normal.onset_exponent, normal.crossing_weight, normal.normal_contact_force,
    tangential.mindlin_stiffness, tangential.rescale_spring, tangential.carry_frame,
    tangential.carry_spring, tangential.contact_levers,
    tangential.coulomb_spring, tangential.spring_energy,
    rolling.rolling_stiffness, rolling.rolling_moment_cap,
    contact.contact_response, contact.contact_loads,
    bonds.bond_stresses, bonds.bond_response,
    integrator.half_kick, integrator.drift, integrator.local_damping, integrator.viscous_damping,
    loads.piecewise_linear,
)


def _compile_laws():
    # forceinline: LLVM's always-inline, so that the loops hold the whole law. Left to its
    # cost model, LLVM kept contact_response, carry_frame, coulomb_spring and
    # rotate_with_contact as calls (too large to inline by default): each call passed its
    # vectors as scalars, returned its tuple through memory, and nothing could be scheduled
    # across it. Inlined, the contact loop takes 0.72 of the time on a settled bed
    # (docs/engines.md#settled-bed-bench-all-four-engines), with the same arithmetic (no
    # fast-math), so the same numbers to the last bit. (numba's own inline="always" inlines its
    # IR instead and compiles for minutes.)
    for law in COMPILED_LAWS:
        register_jitable(forceinline=True)(law)


_compile_laws()

contact_response = contact.contact_response
contact_loads = contact.contact_loads
contact_levers = tangential.contact_levers
sphere_pair, sphere_wall, dot = geometry.sphere_pair, geometry.sphere_wall, geometry.dot
effective_radius, effective_mass = materials.effective_radius, materials.effective_mass
effective_modulus = materials.effective_modulus
half_kick, drift_by = integrator.half_kick, integrator.drift
local_damping, viscous_damping = integrator.local_damping, integrator.viscous_damping
piecewise_linear = loads.piecewise_linear
bond_response, BondConstants = bonds.bond_response, bonds.BondConstants

#: columns of the per-candidate history array (row c = candidate c of the neighbour list);
#: rows of candidates that are not touching are all zero
H_NORMAL, H_FORCE, H_K_T, H_MOMENT, H_T_ENERGY, H_R_ENERGY, H_COLUMNS = 0, 3, 6, 7, 10, 11, 12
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
    L_BREAKAGE,
    L_E_BOND,
    L_SIZE,
) = range(18)
#: columns of the two per-sphere arrays of a run (fast.sphere_rows, one row per sphere):
#: Motion.rows, whose column views are the Motion arrays and which holds the radii, and the
#: loads' rows (loads_on[5]), whose views are the contact force, torque and the dashpots'
#: shares. The compiled loops index these (numba compiles a view's strided indexing into
#: slower code); the views are for Python and the bonds
M_POSITION, M_VELOCITY, M_SPIN, M_ACC, M_ANG, M_RADIUS, M_COLUMNS = 0, 3, 6, 9, 12, 15, 16
F_FORCE, F_TORQUE, F_DASHPOT, F_COLUMNS = 0, 3, 6, 18
#: entries of ``out`` (kick): global damping power, external power, largest squared
#: displacement since the list was built, the finiteness check, the dashpots' powers
O_GLOBAL, O_EXTERNAL, O_MOVED, O_CHECK, O_DAMPING, O_FRICTION, O_SIZE = range(7)
#: entries of ``sums`` (contact_forces, bond_forces): elastic energies, losses, the elastic energy
#: of contacts a broken bond uncovered this step, the bonds' energy and what breaking lost
(S_NORMAL, S_TANGENTIAL, S_ROLLING, S_FRICTION_LOSS, S_ROLLING_LOSS, S_REVEALED, S_BOND_ENERGY,
 S_BREAKAGE, S_SIZE) = range(9)
#: columns of the bond table (bond_forces at a report step): interactions.BondForces' fields
B_NORMAL, B_SHEAR, B_TWIST, B_BENDING, B_SIGMA, B_TAU, B_COLUMNS = range(7)
#: what advance returns with the step it stopped at
DONE, REBUILD, NON_FINITE = 0, 1, 2

_JIT = dict(cache=_CACHE, error_model="numpy")
_INLINE = dict(cache=_CACHE, error_model="numpy", inline="always")
#: compiled (or its code loaded, as part of threaded_advance's cached code) only when a run asks
#: for threads: a process that has loaded or run numba's parallel code must not fork, and the
#: workbench's runner forks. Not cached on its own: only threaded_advance calls it
_PARALLEL = dict(cache=False, error_model="numpy", parallel=True)


@njit(**_INLINE)
def _row(array, s):
    return array[s, 0], array[s, 1], array[s, 2]


@njit(**_INLINE)
def _at(array, s, column):
    return array[s, column], array[s, column + 1], array[s, column + 2]


@njit(**_INLINE)
def _half_step(motion, s, derived, dt):
    """(v, ω) of sphere s at the half step: given (``derived`` False: the velocity arrays hold
    them) or formed from the last step's velocity and acceleration (integrator.half_kick)."""
    rows = motion.rows
    v, w = _at(rows, s, M_VELOCITY), _at(rows, s, M_SPIN)
    if derived:
        a, b = _at(rows, s, M_ACC), _at(rows, s, M_ANG)
        return ((half_kick(v[0], a[0], dt), half_kick(v[1], a[1], dt), half_kick(v[2], a[2], dt)),
                (half_kick(w[0], b[0], dt), half_kick(w[1], b[1], dt), half_kick(w[2], b[2], dt)))
    return v, w


@njit(**_INLINE)
def _subtract_row(array, s, vector):
    array[s, 0] -= vector[0]
    array[s, 1] -= vector[1]
    array[s, 2] -= vector[2]


@njit(**_INLINE)
def _add_to_row(array, s, column, vector):
    array[s, column] += vector[0]
    array[s, column + 1] += vector[1]
    array[s, column + 2] += vector[2]


@njit(**_INLINE)
def _subtract_from_row(array, s, column, vector):
    array[s, column] -= vector[0]
    array[s, column + 1] -= vector[1]
    array[s, column + 2] -= vector[2]


#: what a candidate is at this step (:func:`_contact_loop`): apart or held by an intact bond, a
#: touching contact, a spring of the last step whose bodies separated (deleted, its energy lost)
APART, TOUCHING, SEPARATED = 0, 1, 2
#: a candidate's energies, in this order: normal, tangential and rolling elastic energy, the
#: friction losses (rescaling, slip), the rolling losses (rescaling, slip), and 1.0 if a broken
#: bond uncovered the contact (else 0.0); a separated spring's lost energies are in the
#: rescaling entries
E_NORMAL, E_TANGENTIAL, E_ROLLING, E_FRICTION, E_SLIP, E_ROLLING_LOSS, E_ROLLING_SLIP = range(7)
E_UNCOVERED, E_SIZE = 7, 8
#: the two passes of a partition (:func:`contact_forces_parallel`): its cross pairs' laws into
#: the buffer; its spheres' loads
CROSS_PASS, LOADS_PASS = 1, 2
_NONE = (0.0, 0.0, 0.0)
_NO_LOADS = (_NONE, _NONE, _NONE, _NONE, _NONE, _NONE, _NONE, _NONE, _NONE, _NONE)
_NO_ENERGIES = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
_NO_SUMS = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@njit(**_JIT)
def _contact_loop(t, stage, candidates, bodies, law, motion, derived, dt, history, touching,
                  intact, loads_on, report, tables, work):
    """One pass (``stage``: CROSS_PASS or LOADS_PASS) of partition t of the spheres
    (``work``: fast.partitions; :func:`contact_forces_parallel` says what the passes do).

    Each candidate evaluated here: the law (contact.contact_response) of a touching contact,
    its history row and table values written in place (row c only), giving its ``kind``
    (APART, TOUCHING, SEPARATED), its ``loads`` — ten vectors: the force on the partner, the
    torques on i and on the partner (contact.contact_loads), the same three of the normal +
    sticking dashpots' share, of the sliding dashpot's share, and the reported force on the
    partner (zero unless ``report``) — and its ``energies`` (E_* entries). Every candidate's law
    runs in this one loop, so that all do the same arithmetic, and the arrays are taken once
    per pass (a call per candidate would count references to each of them)."""
    parts, pair_start, wall_start, cross, cross_start, buffer, blocks = work[:7]
    # the spheres' rows (fast.sphere_rows): what a contact reads of a sphere, what it adds
    rows, sphere_loads, reported = motion.rows, loads_on[5], loads_on[3]
    gap_out, fn_out, ft_out, fx_out, fy_out, fz_out = tables
    cand_i, cand_partner, bond_of, constants = (candidates.i, candidates.partner,
                                                candidates.bond, candidates.constants)
    n = rows.shape[0]
    end_sphere = parts[t + 1]
    loads_pass = stage == LOADS_PASS
    q = cross_start[t]
    if loads_pass:
        # what the cross pairs of the earlier partitions put on this partition's spheres:
        # each sphere's first additions in the serial order (their sphere i comes first)
        for k in range(cross_start[t]):
            p = cand_partner[cross[k]]
            if parts[t] <= p < end_sphere and buffer[k, W_KIND] == TOUCHING:
                loads = _stored(buffer, k)[1]
                _load_partner(sphere_loads, p, loads)
                if report:
                    _add_to_row(reported, p, 0, loads[9])
        pair_count = pair_start[t + 1] - pair_start[t]
        count = pair_count + wall_start[t + 1] - wall_start[t]
    else:
        # a cross pair's law writes its buffer row and its history row only, so any partition
        # may run it: the cross pairs of all partitions are shared out evenly (the partition
        # whose spheres hold them would otherwise run them all while the others wait)
        shares = parts.shape[0] - 1
        q = cross_start[shares] * t // shares
        pair_count = count = cross_start[shares] * (t + 1) // shares - q
    first_cross = q
    block = -1
    running = _NO_SUMS  # the block's energy sums so far (T_* entries)
    for item in range(count):
        # c unsigned: numba compiles no wrap-around of negative indices for it (a third of
        # the loop's time on a bed without contacts)
        if not loads_pass:
            q = first_cross + item
            c = np.uint64(cross[q])
        elif item < pair_count:
            c = np.uint64(pair_start[t] + item)
        else:
            c = np.uint64(wall_start[t] + item - pair_count)
        i = cand_i[c]
        p = cand_partner[c]
        iu, pu = np.uint64(i), np.uint64(p)  # for indexing (no wrap-around, as c)
        sphere = not loads_pass or item < pair_count
        if loads_pass and (i // BLOCK != block or item == pair_count):
            # a block's energies: its sphere pairs, then its sphere–wall pairs (BLOCK)
            if block >= 0:
                _add_block(blocks, block, running)
            block = i // BLOCK
            running = _NO_SUMS
        if loads_pass and sphere and p >= end_sphere:
            # a cross pair: its law ran in the cross pass
            kind, loads, energies = _stored(buffer, q)
            q += 1
            if kind != APART:
                running = _added(running, energies)
            if kind == TOUCHING:
                _load_sphere_i(sphere_loads, iu, loads)
                if report:
                    _subtract_row(reported, iu, loads[9])
            continue
        if bond_of[c] >= 0 and intact[bond_of[c]]:
            # an intact bond replaces the contact of its pair (interactions.live_pairs)
            if not loads_pass:
                _store(buffer, q, APART, _NO_LOADS, _NO_ENERGIES)
        else:
            bond = bond_of[c]
            normal = _NONE
            # ---------------------------------------- geometry.sphere_pair / sphere_wall
            if sphere:
                x_i, x_p = _at(rows, iu, M_POSITION), _at(rows, pu, M_POSITION)
                separation = (x_p[0] - x_i[0], x_p[1] - x_i[1], x_p[2] - x_i[2])
                radius_i, radius_p = rows[iu, M_RADIUS], rows[pu, M_RADIUS]
                reach = radius_i + radius_p
                if dot(separation, separation) > reach * reach * (1.0 + 1e-9):
                    gap = 1.0  # clearly apart (the exact gap would be > 0 too): no contact
                else:
                    normal, _, gap = sphere_pair(separation, radius_i, radius_p)
            else:
                w = p - n
                radius_i = rows[iu, M_RADIUS]
                normal, _, gap = sphere_wall(_at(rows, iu, M_POSITION), radius_i,
                                             _row(bodies.wall_point, w),
                                             _row(bodies.wall_normal, w))
            found = touching[c]
            if not gap < 0.0:
                if found:
                    # a spring of the previous step whose bodies no longer touch: deleted
                    lost = (0.0, 0.0, 0.0, history[c, H_T_ENERGY], 0.0, history[c, H_R_ENERGY],
                            0.0, 0.0)
                    touching[c] = False
                    for col in range(H_COLUMNS):
                        history[c, col] = 0.0
                    if loads_pass:
                        running = _added(running, lost)
                    else:
                        _store(buffer, q, SEPARATED, _NO_LOADS, lost)
                elif not loads_pass:
                    _store(buffer, q, APART, _NO_LOADS, _NO_ENERGIES)
            else:
                overlap = -gap
                # ------------------------------------ materials: R*, m*, E*, G*
                r_star, m_star = constants[c, 0], constants[c, 1]
                e_star, g_star = constants[c, 2], constants[c, 3]
                velocity_i, spin_i = _half_step(motion, iu, derived, dt)
                if sphere:
                    velocity_p, spin_p = _half_step(motion, pu, derived, dt)
                else:
                    radius_p = 0.0
                    velocity_p = spin_p = _NONE
                lever_i, lever_p, arm_i, arm_p = contact_levers(law.lever_rule, radius_i,
                                                                radius_p, overlap)
                if found:
                    previous_normal = _row(history, c)
                    previous_spring = (history[c, H_FORCE], history[c, H_FORCE + 1],
                                       history[c, H_FORCE + 2])
                    previous_stiffness = history[c, H_K_T]
                    previous_moment = (history[c, H_MOMENT], history[c, H_MOMENT + 1],
                                       history[c, H_MOMENT + 2])
                else:
                    previous_normal, previous_spring, previous_stiffness = normal, _NONE, 0.0
                    previous_moment = _NONE
                # ------------------------------------ the law (contact.contact_response)
                r = contact_response(law, dt, overlap, normal, r_star, m_star, e_star, g_star,
                                     lever_i, lever_p, velocity_i, spin_i, velocity_p, spin_p,
                                     previous_normal, previous_spring, previous_stiffness,
                                     previous_moment, report)
                # a bond broke between overlapping spheres: the contact it uncovers starts with
                # that overlap, its elastic energy booked against the breakage (interactions)
                uncovered = 1.0 if bond >= 0 and not found else 0.0
                energies = (r.normal_energy, r.tangential_energy, r.rolling_energy,
                            r.friction_rescale_loss, r.friction_slip_loss,
                            r.rolling_rescale_loss, r.rolling_slip_loss, uncovered)
                # ------------------------------------ history (in place)
                touching[c] = True
                for a in range(3):
                    history[c, H_NORMAL + a] = normal[a]
                    history[c, H_FORCE + a] = r.spring[a]
                    history[c, H_MOMENT + a] = r.rolling_moment[a]
                history[c, H_K_T] = r.tangential_stiffness
                history[c, H_T_ENERGY] = r.tangential_energy
                history[c, H_R_ENERGY] = r.rolling_energy
                # ------------------------------------ loads (contact_loads)
                on_p, on_i, torque_p = contact_loads(r.normal_force, r.tangential_force,
                                                     r.rolling_moment, normal, arm_i, arm_p)
                # the dashpots' share: normal + sticking tangential dashpot, and a sliding
                # contact's tangential dashpot (interactions: "contact_damping", "friction")
                d_p, d_i, d_torque_p = contact_loads(r.normal_dashpot, r.sticking_dashpot,
                                                     _NONE, normal, arm_i, arm_p)
                s_p, s_i, s_torque_p = contact_loads(0.0, r.sliding_dashpot, _NONE, normal,
                                                     arm_i, arm_p)
                shown = _NONE
                if report:
                    gap_out[c] = gap
                    fn_out[c] = r.reported_normal_force
                    ft_out[c] = geometry.norm(r.reported_tangential_force)
                    shown = contact_loads(r.reported_normal_force, r.reported_tangential_force,
                                          _NONE, normal, arm_i, arm_p)[0]
                    # the force on i by the partner: the reaction of the one on the partner
                    fx_out[c], fy_out[c], fz_out[c] = -shown[0], -shown[1], -shown[2]
                loads = (on_p, on_i, torque_p, d_p, d_i, d_torque_p, s_p, s_i, s_torque_p,
                         shown)
                if not loads_pass:
                    _store(buffer, q, TOUCHING, loads, energies)
                    continue
                running = _added(running, energies)
                _load_sphere_i(sphere_loads, iu, loads)
                if report:
                    _subtract_row(reported, iu, shown)
                if sphere:
                    _load_partner(sphere_loads, pu, loads)
                    if report:
                        _add_to_row(reported, pu, 0, shown)
    if loads_pass and block >= 0:
        _add_block(blocks, block, running)


@njit(**_INLINE)
def _added(running, energies):
    """A block's energy sums (T_* entries) with a candidate's energies (E_* entries) added."""
    revealed = running[T_REVEALED]
    if energies[E_UNCOVERED] != 0.0:
        revealed += energies[E_NORMAL]
    return (running[T_NORMAL] + energies[E_NORMAL],
            running[T_TANGENTIAL] + energies[E_TANGENTIAL],
            running[T_ROLLING] + energies[E_ROLLING],
            running[T_LOSS_FRICTION] + energies[E_FRICTION] + energies[E_SLIP],
            running[T_LOSS_ROLLING] + energies[E_ROLLING_LOSS] + energies[E_ROLLING_SLIP],
            revealed)


@njit(**_INLINE)
def _load_sphere_i(rows, i, loads):
    """A touching candidate's loads added to its sphere i's row (F_* columns): the reaction of
    the force on the partner, the torque on i, the dashpots' shares of the two."""
    on_p, on_i, _, d_p, d_i, _, s_p, s_i, _, _ = loads
    _subtract_from_row(rows, i, F_FORCE, on_p)
    _add_to_row(rows, i, F_TORQUE, on_i)
    _subtract_from_row(rows, i, F_DASHPOT, d_p)
    _add_to_row(rows, i, F_DASHPOT + 3, d_i)
    _subtract_from_row(rows, i, F_DASHPOT + 6, s_p)
    _add_to_row(rows, i, F_DASHPOT + 9, s_i)


@njit(**_INLINE)
def _load_partner(rows, p, loads):
    """A touching sphere pair's loads added to its partner sphere p's row."""
    _, _, torque_p, d_p, _, d_torque_p, s_p, _, s_torque_p, _ = loads
    _add_to_row(rows, p, F_FORCE, loads[0])
    _add_to_row(rows, p, F_TORQUE, torque_p)
    _add_to_row(rows, p, F_DASHPOT, d_p)
    _add_to_row(rows, p, F_DASHPOT + 3, d_torque_p)
    _add_to_row(rows, p, F_DASHPOT + 6, s_p)
    _add_to_row(rows, p, F_DASHPOT + 9, s_torque_p)


@njit(**_JIT)
def pair_constants(cand_i, cand_partner, bodies):
    """(C, 4): R*, m*, E*, G* of each candidate's pair (materials: the mixing rules), computed
    once per neighbour list rather than at every step."""
    out = np.empty((cand_i.shape[0], 4))
    inverse_radius, inverse_mass = bodies.inverse_radius, bodies.inverse_mass
    for c in range(cand_i.shape[0]):
        i, p = cand_i[c], cand_partner[c]
        out[c, 0] = effective_radius(inverse_radius[i], inverse_radius[p])
        out[c, 1] = effective_mass(inverse_mass[i], inverse_mass[p], bodies.true_inverse_mass[i],
                                   bodies.true_inverse_mass[p])
        out[c, 2] = effective_modulus(bodies.normal_compliance[i], bodies.normal_compliance[p])
        out[c, 3] = effective_modulus(bodies.shear_compliance[i], bodies.shear_compliance[p])
    return out


#: spheres per block of the energy sums: each block's candidates are summed in candidate
#: order (its sphere pairs, then its sphere–wall pairs), and the blocks' sums in block order
#: (:func:`_summed_blocks`), whatever the partition; a partition is whole blocks
BLOCK = 64
#: entries of a block's sums (sums' S_NORMAL..S_REVEALED, in that order)
T_NORMAL, T_TANGENTIAL, T_ROLLING, T_LOSS_FRICTION, T_LOSS_ROLLING, T_REVEALED, T_SIZE = range(7)
#: columns of a buffered candidate (a cross pair of contact_forces_parallel's first pass): its
#: ten load vectors, its E_SIZE energies, its kind
W_ENERGIES = 30
W_KIND = W_ENERGIES + E_SIZE
W_COLUMNS = W_KIND + 1


@njit(**_INLINE)
def _store(buffer, q, kind, loads, energies):
    for v in range(10):
        for a in range(3):
            buffer[q, 3 * v + a] = loads[v][a]
    for e in range(E_SIZE):
        buffer[q, W_ENERGIES + e] = energies[e]
    buffer[q, W_KIND] = kind


@njit(**_INLINE)
def _vector(buffer, q, v):
    return buffer[q, 3 * v], buffer[q, 3 * v + 1], buffer[q, 3 * v + 2]


@njit(**_INLINE)
def _stored(buffer, q):
    loads = (_vector(buffer, q, 0), _vector(buffer, q, 1), _vector(buffer, q, 2),
             _vector(buffer, q, 3), _vector(buffer, q, 4), _vector(buffer, q, 5),
             _vector(buffer, q, 6), _vector(buffer, q, 7), _vector(buffer, q, 8),
             _vector(buffer, q, 9))
    e = W_ENERGIES
    energies = (buffer[q, e], buffer[q, e + 1], buffer[q, e + 2], buffer[q, e + 3],
                buffer[q, e + 4], buffer[q, e + 5], buffer[q, e + 6], buffer[q, e + 7])
    return int(buffer[q, W_KIND]), loads, energies


@njit(**_INLINE)
def _add_block(blocks, block, running):
    for e in range(T_SIZE):
        blocks[block, e] += running[e]


@njit(**_JIT)
def _summed_blocks(blocks, sums):
    """The blocks' energy sums added in block order into ``sums`` (S_NORMAL..S_REVEALED)."""
    totals = np.zeros(T_SIZE)
    for b in range(blocks.shape[0]):
        for e in range(T_SIZE):
            totals[e] += blocks[b, e]
    sums[S_NORMAL] = totals[T_NORMAL]
    sums[S_TANGENTIAL] = totals[T_TANGENTIAL]
    sums[S_ROLLING] = totals[T_ROLLING]
    sums[S_FRICTION_LOSS] = totals[T_LOSS_FRICTION]
    sums[S_ROLLING_LOSS] = totals[T_LOSS_ROLLING]
    sums[S_REVEALED] = totals[T_REVEALED]


@njit(**_JIT)
def single_partition(cand_i, pair_count, n):
    """The ``work`` of one partition holding every sphere (no cross pairs): what the serial
    :func:`contact_forces` runs."""
    count = cand_i.shape[0]
    return (np.array([0, n]), np.array([0, pair_count]), np.array([pair_count, count]),
            np.zeros(0, np.int64), np.zeros(2, np.int64), np.zeros((0, W_COLUMNS)),
            np.zeros(((n + BLOCK - 1) // BLOCK, T_SIZE)), np.zeros((0, K_SIZE)))


@njit(**_JIT)
def contact_forces(candidates, bodies, law, motion, derived, dt, history, touching, intact,
                   loads_on, report, tables):
    """interactions.contact_forces over every candidate (no liquid bridges; a pair held by an
    intact bond has no contact), in place, serially: one partition of
    :func:`contact_forces_parallel`, with the same numbers.

    ``candidates`` (i, partner, pair_count, bond, constants), ``bodies`` (radius and the
    per-body mixing arrays, walls), ``law`` (contact.LawConstants), ``motion`` (position,
    velocity, spin, acc, ang: the half-step velocities are formed from them unless ``derived``
    is False, when the velocity arrays hold them), ``intact`` (the bonds' flags: a candidate
    whose pair has an intact bond, ``candidates.bond`` >= 0, has no contact), ``loads_on``
    (force, torque, dashpot (N, 12), reported, sums, and the rows of which the first three are
    column views) — see own_solver.fast (sphere_rows) for these groups; the loop reads the
    spheres from ``motion.rows`` and adds to the loads' rows.

    Adds the contact forces and torques to ``force`` and ``torque`` (the caller zeroes them),
    and the dashpots' share of them to ``dashpot``: damping force, damping torque,
    sliding-dashpot force, sliding-dashpot torque (zeroed by the kick that turns them into the
    dissipated power); updates ``history``/``touching`` in place (a row is read before it is
    written; rows of pairs that do not touch are zero and are not written; a spring whose bodies
    separated is deleted, its energy lost); ``sums`` (S_*): the elastic energies and the losses.
    With ``report``: for touching candidates, the gap and the table's fn and |ft| into
    ``tables`` and the reported force added to ``reported`` (zeroed by the caller)."""
    work = single_partition(candidates.i, candidates.pair_count, motion.position.shape[0])
    _contact_loop(0, LOADS_PASS, candidates, bodies, law, motion, derived, dt, history, touching,
                  intact, loads_on, report, tables, work)
    _summed_blocks(work[6], loads_on[4])


def set_threads(count: int) -> None:
    """Run the parallel loops of this thread's calls on ``count`` threads."""
    if numba.get_num_threads() != count:
        numba.set_num_threads(count)


@njit(**_PARALLEL)
def contact_forces_parallel(candidates, bodies, law, motion, derived, dt, history, touching,
                            intact, loads_on, report, tables, work):
    """:func:`contact_forces` on the threads numba runs, one partition of the spheres each,
    with the same result to the last bit for any partition and number of threads.

    ``work`` (fast.Driver._work): the partitions' first spheres ``parts`` (whole BLOCKs, about
    the same number of candidates each), where their sphere pairs and sphere–wall pairs start
    in the list, the *cross* pairs (a sphere pair whose partner lies beyond the partition of
    its sphere i, sorted) and where each partition's start, their buffer, the blocks' sums.
    A thread adds loads to its own spheres only: first pass, the cross pairs' laws into the
    buffer (an even share of them each); second pass, each partition's loads
    (:func:`_contact_loop`), every sphere's in the order of the serial loop; then the blocks'
    energy sums in order."""
    parts, blocks = work[0], work[6]
    blocks[:] = 0.0
    count = parts.shape[0] - 1
    for t in prange(count):
        _contact_loop(t, CROSS_PASS, candidates, bodies, law, motion, derived, dt, history,
                      touching, intact, loads_on, report, tables, work)
    for t in prange(count):
        _contact_loop(t, LOADS_PASS, candidates, bodies, law, motion, derived, dt, history,
                      touching, intact, loads_on, report, tables, work)
    _summed_blocks(blocks, loads_on[4])


@njit(**_JIT)
def bond_forces(constants, state, motion, derived, dt, loads_on, report, table):
    """bonds.bond_forces in place: every intact bond advanced by one step
    (bonds.bond_response), its loads added to ``force``/``torque`` (and to ``reported`` at a
    report step), its state (``state`` = intact, axis, shear force, twisting and bending moment)
    updated; a bond that breaks keeps its axis, loses its loads and books its energy. ``sums``
    (S_BOND_ENERGY, S_BREAKAGE); with ``report`` the table values (B_* columns, zero for
    broken bonds) into ``table``."""
    intact, axis, shear, twisting, bending = state
    force, torque, reported, sums = loads_on[0], loads_on[1], loads_on[3], loads_on[4]
    position = motion.position
    stored = lost = 0.0
    for b in range(constants.i.shape[0]):
        if not intact[b]:
            if report:
                for col in range(B_COLUMNS):
                    table[b, col] = 0.0
            continue
        i, j = constants.i[b], constants.j[b]
        bond = BondConstants(i, j, constants.length_m[b], constants.radius_m[b],
                             constants.area_m2[b], constants.inertia_m4[b],
                             constants.polar_m4[b], constants.axial_stiffness_N_m[b],
                             constants.shear_stiffness_N_m[b],
                             constants.twisting_stiffness_N_m[b],
                             constants.bending_stiffness_N_m[b],
                             constants.tensile_strength_Pa[b], constants.shear_strength_Pa[b])
        separation = (position[j, 0] - position[i, 0], position[j, 1] - position[i, 1],
                      position[j, 2] - position[i, 2])
        velocity_i, spin_i = _half_step(motion, i, derived, dt)
        velocity_j, spin_j = _half_step(motion, j, derived, dt)
        r = bond_response(bond, separation, velocity_i, spin_i, velocity_j, spin_j,
                          _row(axis, b), _row(shear, b), twisting[b], _row(bending, b), dt)
        if r.breaks:
            intact[b] = False
            lost += r.elastic_energy
            for a in range(3):
                shear[b, a] = 0.0
                bending[b, a] = 0.0
            twisting[b] = 0.0
        else:
            stored += r.elastic_energy
            for a in range(3):
                axis[b, a] = r.normal[a]
                shear[b, a] = r.shear_force[a]
                bending[b, a] = r.bending_moment[a]
            twisting[b] = r.twisting_moment
            _add_to_row(force, j, 0, r.force_on_j)
            _subtract_row(force, i, r.force_on_j)
            _add_to_row(torque, i, 0, r.torque_on_i)
            _add_to_row(torque, j, 0, r.torque_on_j)
            if report:
                _add_to_row(reported, j, 0, r.force_on_j)
                _subtract_row(reported, i, r.force_on_j)
        if report:
            table[b, B_NORMAL] = r.normal_force
            table[b, B_SHEAR] = r.shear_magnitude
            table[b, B_TWIST] = r.twisting_moment
            table[b, B_BENDING] = r.bending_magnitude
            table[b, B_SIGMA] = r.sigma
            table[b, B_TAU] = r.tau
    sums[S_BOND_ENERGY] = stored
    sums[S_BREAKAGE] = lost


# --------------------------------------------------------------------------------------------
# the step loop


@njit(**_JIT)
def applied_forces(t, applied_loads):
    """loads.load_forces at time t into the rows of ``applied`` that carry a load (the others
    stay zero): loads.piecewise_linear for each load, summed per sphere in load order."""
    sphere, direction, times, forces, count, applied = applied_loads
    for l in range(sphere.shape[0]):
        for a in range(3):
            applied[sphere[l], a] = 0.0
    for l in range(sphere.shape[0]):
        value = piecewise_linear(times[l], forces[l], count[l], t)
        for a in range(3):
            applied[sphere[l], a] += value * direction[l, a]


@njit(**_INLINE)
def _drifted(rows, s, a, velocity, acc, reference, dt):
    """integrator.half_kick then drift of sphere s's position along axis a, in place; returns
    the squared displacement along a since ``reference``."""
    x = drift_by(rows[s, M_POSITION + a], half_kick(velocity, acc, dt), dt)
    rows[s, M_POSITION + a] = x
    d = x - reference[s, a]
    return d * d


@njit(**_INLINE)
def _dashpot_powers(loads, s, a, v, w):
    """The powers along axis a of sphere s's dashpot shares at its new velocities (F·v + T·ω:
    the contact dashpots', the sliding dashpots'), the shares zeroed for the next evaluation."""
    damping = loads[s, F_DASHPOT + a] * v + loads[s, F_DASHPOT + 3 + a] * w
    sliding = loads[s, F_DASHPOT + 6 + a] * v + loads[s, F_DASHPOT + 9 + a] * w
    loads[s, F_DASHPOT + a] = 0.0
    loads[s, F_DASHPOT + 3 + a] = 0.0
    loads[s, F_DASHPOT + 6 + a] = 0.0
    loads[s, F_DASHPOT + 9 + a] = 0.0
    return damping, sliding


@njit(**_INLINE)
def _kicked(rows, loads, s, a, v, w, an, bn):
    """The closing half kick's velocities and the new accelerations along axis a into sphere
    s's row, its contact accumulators zeroed for the next evaluation."""
    rows[s, M_VELOCITY + a] = v
    rows[s, M_SPIN + a] = w
    rows[s, M_ACC + a] = an
    rows[s, M_ANG + a] = bn
    loads[s, F_FORCE + a] = 0.0
    loads[s, F_TORQUE + a] = 0.0


@njit(**_JIT)
def drift(rows, reference, dt):
    """integrator.half_kick then drift, positions only, in place; returns the largest squared
    displacement since ``reference`` (neighbours.needs_rebuild). ``rows``: Motion.rows."""
    largest = 0.0
    for s in range(rows.shape[0]):
        moved = 0.0
        for a in range(3):
            moved += _drifted(rows, s, a, rows[s, M_VELOCITY + a], rows[s, M_ACC + a], reference,
                              dt)
        largest = max(largest, moved)
    return largest


@njit(**_JIT)
def kick(dt, fuse_drift, motion, loads_on, inertia, gravity, applied, has_loads, global_damping,
         reference, out):
    """solver.run after the force evaluation, one pass over the spheres, in place: the half-step
    velocities (from velocity and acc of the last step), the unbalanced force with
    gravity, loads and global damping, the new accelerations and the closing half kick
    (integrator.half_kick, local_damping, viscous_damping); the contact ``force``/``torque``
    accumulators are zeroed for the next evaluation. With ``fuse_drift`` the next step's half
    kick and drift follow (positions only).

    The accelerations are the unbalanced force times the inverse (inertial) mass and moment
    of inertia — integrator.acceleration divides; a product is several times cheaper than a
    division and differs from it by at most one rounding (1 ulp of a).

    ``out`` (O_*): the global damping power Σ F_d·v + Σ T_d·ω, the external power
    Σ F_applied·v, the largest squared displacement since ``reference`` after the drift,
    Σ (x + v + ω) for the finiteness test, and the power the contact dashpots and the sliding
    dashpots dissipate, −Σ (F·v + T·ω) of ``dashpot`` with the new velocities (whose
    accumulators are zeroed: interactions.dashpot_power)."""
    rows, loads = motion.rows, loads_on[5]  # fast.sphere_rows: one row per sphere
    local, viscous = global_damping
    p_dash = p_slide = p_force = p_torque = p_external = 0.0
    largest = check = 0.0
    for s in range(rows.shape[0]):
        m = inertia.inertial_mass[s]
        moment = inertia.inertial_inertia[s]
        inv_m = inertia.inverse_mass[s]
        inv_i = inertia.inverse_inertia[s]
        still = inertia.fixed[s]
        moved = 0.0
        for a in range(3):
            # velocity-dependent forces take the half-step velocity (integrator.py)
            vh = half_kick(rows[s, M_VELOCITY + a], rows[s, M_ACC + a], dt)
            wh = half_kick(rows[s, M_SPIN + a], rows[s, M_ANG + a], dt)
            f = loads[s, F_FORCE + a] + inertia.mass[s] * gravity[a]
            if has_loads:
                f = f + applied[s, a]
            t = loads[s, F_TORQUE + a]
            damp_f = 0.0
            damp_t = 0.0
            if local > 0.0:
                damp_f += local_damping(f, vh, local)
                damp_t += local_damping(t, wh, local)
            if viscous > 0.0:
                damp_f += viscous_damping(vh, m, viscous)
                damp_t += viscous_damping(wh, moment, viscous)
            if still:
                an = 0.0
                bn = 0.0
            else:
                an = (f + damp_f) * inv_m
                bn = (t + damp_t) * inv_i
            v = half_kick(vh, an, dt)
            w = half_kick(wh, bn, dt)
            p_force += damp_f * v
            p_torque += damp_t * w
            damping, sliding = _dashpot_powers(loads, s, a, v, w)
            p_dash += damping
            p_slide += sliding
            if has_loads:
                p_external += applied[s, a] * v
            check += rows[s, M_POSITION + a] + v + w
            _kicked(rows, loads, s, a, v, w, an, bn)
            if fuse_drift:
                moved += _drifted(rows, s, a, v, an, reference, dt)
        largest = max(largest, moved)
    out[O_GLOBAL] = p_force + p_torque
    out[O_EXTERNAL] = p_external
    out[O_MOVED] = largest
    out[O_CHECK] = check
    out[O_DAMPING] = -p_dash
    out[O_FRICTION] = -p_slide


#: entries of a block's row in the kick's sums (:func:`kick_plain`): the dashpots' powers, the
#: largest squared displacement, 1.0 if a position or velocity is not finite
K_DAMPING, K_FRICTION, K_MOVED, K_BAD, K_SIZE = range(5)


@njit(**_JIT)
def _kick_blocks(first, last, dt, fuse_drift, motion, loads_on, inertia, gravity, reference,
                 blocks):
    """:func:`kick_plain` for the spheres first..last−1 (whole BLOCKs but the last), each
    block's sums into its row of ``blocks`` (K_* entries)."""
    rows, loads = motion.rows, loads_on[5]  # fast.sphere_rows: one row per sphere
    g0, g1, g2 = gravity[0], gravity[1], gravity[2]
    for block in range(first // BLOCK, (last + BLOCK - 1) // BLOCK):
        largest = 0.0
        bad = False
        p_dash = 0.0
        p_slide = 0.0
        # an unsigned index: numba then compiles no wrap-around of negative indices, which
        # costs 40 % of this loop (a loop from 0 needs none: LLVM proves its index >= 0)
        for s in range(np.uint64(block * BLOCK), np.uint64(min(last, (block + 1) * BLOCK))):
            inv_m = inertia.inverse_mass[s]
            inv_i = inertia.inverse_inertia[s]
            m = inertia.mass[s]
            moved = 0.0
            for a in range(3):
                g = g0 if a == 0 else (g1 if a == 1 else g2)
                vh = half_kick(rows[s, M_VELOCITY + a], rows[s, M_ACC + a], dt)
                wh = half_kick(rows[s, M_SPIN + a], rows[s, M_ANG + a], dt)
                an = (loads[s, F_FORCE + a] + m * g) * inv_m
                bn = loads[s, F_TORQUE + a] * inv_i
                v = half_kick(vh, an, dt)
                w = half_kick(wh, bn, dt)
                damping, sliding = _dashpot_powers(loads, s, a, v, w)
                p_dash += damping
                p_slide += sliding
                y = rows[s, M_POSITION + a] + v + w
                bad |= y - y != 0.0  # inf or nan
                _kicked(rows, loads, s, a, v, w, an, bn)
                if fuse_drift:
                    moved += _drifted(rows, s, a, v, an, reference, dt)
            largest = largest if largest >= moved else moved
        blocks[block, K_DAMPING] = p_dash
        blocks[block, K_FRICTION] = p_slide
        blocks[block, K_MOVED] = largest
        blocks[block, K_BAD] = 1.0 if bad else 0.0


@njit(**_JIT)
def _kick_totals(blocks, out):
    p_dash = p_slide = largest = 0.0
    bad = False
    for block in range(blocks.shape[0]):
        p_dash += blocks[block, K_DAMPING]
        p_slide += blocks[block, K_FRICTION]
        largest = max(largest, blocks[block, K_MOVED])
        bad |= blocks[block, K_BAD] != 0.0
    out[O_GLOBAL] = 0.0
    out[O_EXTERNAL] = 0.0
    out[O_MOVED] = largest
    out[O_CHECK] = math.inf if bad else 0.0
    out[O_DAMPING] = -p_dash
    out[O_FRICTION] = -p_slide


@njit(**_JIT)
def kick_plain(dt, fuse_drift, motion, loads_on, inertia, gravity, reference, out):
    """:func:`kick` without loads and global damping (then the same arithmetic), written
    without branches in the loop — fixed spheres have zero inverse mass and inertia, so their
    accelerations are 0 — which makes it about twice as fast; ``out`` as :func:`kick` (the
    damping and external powers are 0; out[O_CHECK] is inf if a position or velocity is not
    finite, else 0). The dashpots' powers are summed by BLOCK, then the blocks in order, as
    :func:`kick_plain_parallel` sums them."""
    n = motion.position.shape[0]
    blocks = np.empty(((n + BLOCK - 1) // BLOCK, K_SIZE))
    _kick_blocks(0, n, dt, fuse_drift, motion, loads_on, inertia, gravity, reference, blocks)
    _kick_totals(blocks, out)


@njit(**_PARALLEL)
def kick_plain_parallel(dt, fuse_drift, motion, loads_on, inertia, gravity, reference, out,
                        work):
    """:func:`kick_plain` on the threads, each the spheres of its partition of
    :func:`contact_forces_parallel` (whose contact forces it has just summed, so that they
    and the positions it moves stay in its core's cache): the same numbers."""
    parts, blocks = work[0], work[7]
    for t in prange(parts.shape[0] - 1):
        _kick_blocks(parts[t], parts[t + 1], dt, fuse_drift, motion, loads_on, inertia, gravity,
                     reference, blocks)
    _kick_totals(blocks, out)


@njit(**_JIT)
def _kick_unthreaded(dt, fuse_drift, motion, loads_on, inertia, gravity, reference, out, work):
    kick_plain(dt, fuse_drift, motion, loads_on, inertia, gravity, reference, out)


@njit(**_JIT)
def advance(first_step, last_step, report_step, drifted, dt, rebuild_squared, candidates,
            reference, bodies, law, motion, inertia, gravity, applied_loads, global_damping,
            history, touching, bond_constants, bond_state, bond_table, loads_on, tables, out,
            ledger, work):
    """Steps first_step..last_step of solver.run's loop (t = step dt) in place, from the state
    after step first_step − 1 (positions already drifted if ``drifted``). Returns (step, code):
    ``DONE`` after last_step; ``REBUILD`` when the positions of ``step`` (drifted) have moved
    more than the skin criterion allows — the caller rebuilds the list and calls again with
    drifted=True; ``NON_FINITE`` when step produced a non-finite position or velocity.

    The ledger (``ledger``, L_* entries) integrates the powers with the trapezoidal rule and adds
    the losses as solver.run does. ``report_step``: the step whose contacts are reported.
    ``work``: the partitions of :func:`contact_forces_parallel` (fast.partitions), which
    the serial loops of this kernel ignore (:func:`threaded_advance` compiles the parallel
    ones in; the same numbers)."""
    applied = applied_loads[5]
    reported, sums = loads_on[3], loads_on[4]
    has_loads = applied_loads[0].shape[0] > 0
    has_bonds = bond_constants.i.shape[0] > 0
    plain = not has_loads and not global_damping[0] > 0.0 and not global_damping[1] > 0.0
    step = first_step
    check_list = not drifted
    moved = 0.0
    if not drifted and step <= last_step:
        moved = drift(motion.rows, reference, dt)
    while step <= last_step:
        if check_list and moved > rebuild_squared:
            return step, REBUILD
        check_list = True
        t = step * dt
        if has_loads:
            applied_forces(t, applied_loads)
        report = step == report_step
        if report:
            reported[:] = 0.0
        THREADED_CONTACTS(candidates, bodies, law, motion, True, dt, history, touching,
                          bond_state[0], loads_on, report, tables, work)
        if has_bonds:
            bond_forces(bond_constants, bond_state, motion, True, dt, loads_on, report,
                        bond_table)
        if plain:
            THREADED_KICK(dt, step < last_step, motion, loads_on, inertia, gravity, reference,
                          out, work)
        else:
            kick(dt, step < last_step, motion, loads_on, inertia, gravity, applied, has_loads,
                 global_damping, reference, out)
        if not math.isfinite(out[O_CHECK]):
            return step, NON_FINITE
        moved = out[O_MOVED]
        # the ledger (solver.run: powers, trapezoid, losses)
        p_damping, p_friction = out[O_DAMPING], out[O_FRICTION]
        p_global, p_external = -out[O_GLOBAL], out[O_EXTERNAL]
        ledger[L_CONTACT_DAMPING] += 0.5 * (ledger[L_P_DAMPING] + p_damping) * dt
        ledger[L_FRICTION] += 0.5 * (ledger[L_P_FRICTION] + p_friction) * dt
        ledger[L_GLOBAL] += 0.5 * (ledger[L_P_GLOBAL] + p_global) * dt
        ledger[L_EXTERNAL_WORK] += 0.5 * (ledger[L_P_EXTERNAL] + p_external) * dt
        ledger[L_SUPPLIED] += 0.5 * (abs(ledger[L_P_EXTERNAL]) + abs(p_external)) * dt
        ledger[L_P_DAMPING] = p_damping
        ledger[L_P_FRICTION] = p_friction
        ledger[L_P_GLOBAL] = p_global
        ledger[L_P_EXTERNAL] = p_external
        ledger[L_FRICTION] += sums[S_FRICTION_LOSS] + ledger[L_PENDING_T]
        ledger[L_ROLLING] += sums[S_ROLLING_LOSS] + ledger[L_PENDING_R]
        ledger[L_PENDING_T] = 0.0
        ledger[L_PENDING_R] = 0.0
        ledger[L_E_NORMAL] = sums[S_NORMAL]
        ledger[L_E_TANGENTIAL] = sums[S_TANGENTIAL]
        ledger[L_E_ROLLING] = sums[S_ROLLING]
        if has_bonds:
            ledger[L_BREAKAGE] += sums[S_BREAKAGE] - sums[S_REVEALED]
            ledger[L_SUPPLIED] += sums[S_REVEALED]
            ledger[L_E_BOND] = sums[S_BOND_ENERGY]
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


@njit(**_JIT)
def _contacts_unthreaded(candidates, bodies, law, motion, derived, dt, history, touching,
                         intact, loads_on, report, tables, work):
    contact_forces(candidates, bodies, law, motion, derived, dt, history, touching, intact,
                   loads_on, report, tables)


#: what :func:`advance` calls for the contact forces and the plain kick: the serial loops in
#: the cached advance (so that no parallel code is compiled or loaded unless a run asks for
#: threads), contact_forces_parallel and kick_plain_parallel in :func:`threaded_advance`'s
THREADED_CONTACTS = _contacts_unthreaded
THREADED_KICK = _kick_unthreaded
_THREADED_ADVANCE = []


def threaded_advance():
    """:func:`advance` compiled with contact_forces_parallel for its contact forces: the same
    source, another global. Cached like the serial kernels, under a name of its own: numba files
    a function by its qualified name and first line, which the twin would otherwise share with
    :func:`advance` (whose cached code, with the serial loop, it would then load). It is loaded
    or compiled only here, when a run asks for threads (never in a process that forks)."""
    if not _THREADED_ADVANCE:
        source = advance.py_func
        scope = dict(source.__globals__, THREADED_CONTACTS=contact_forces_parallel,
                     THREADED_KICK=kick_plain_parallel)
        twin = types.FunctionType(source.__code__, scope, "advance_threaded",
                                  source.__defaults__, source.__closure__)
        twin.__qualname__ = "advance_threaded"
        _THREADED_ADVANCE.append(njit(cache=_CACHE, error_model="numpy")(twin))
    return _THREADED_ADVANCE[0]
