"""One contact between two touching bodies: the whole contact law in one function.

:func:`contact_response` takes what a contact is at this step — its overlap and normal, the
effective properties, the levers and half-step velocities of both bodies, and what its springs
remember from the last step — and returns its forces, its new springs, its energies and losses.
It calls the law modules in the lecture's order:

1. normal (:mod:`own_solver.normal`): the Hooke or Hertz spring, the dashpot from ζ
   (:mod:`own_solver.damping`), the onset weight of a crossing step, the clamp;
2. tangential (:mod:`own_solver.tangential`): Mindlin k_t, the stored spring carried into the
   new frame and to the new k_t by the history (displacement or force, rescaled or not),
   loaded by the contact point's displacement, the dashpot, the Coulomb cap μ f_n by the rule
   (own's, or the engine's it emulates, with that engine's lever arms);
3. rolling (:mod:`own_solver.rolling`): the EPSD spring k_r = k_t R*² on the relative rolling
   rotation, capped at μ_r R* f_n.

It is elementwise (:mod:`own_solver.elementwise`): the numpy path
(:mod:`own_solver.interactions`) calls it once with arrays, one entry per touching contact;
the compiled path (:mod:`own_solver._fast_kernel`) calls the same function with floats inside
its loop over the neighbour list. :func:`contact_loads` turns a response into the force on the
partner and the torques on both bodies.

Velocities are the half-step ones (:mod:`own_solver.integrator`): they load the springs (so the
accumulated displacement is the actual one) and drive the dashpots.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .elementwise import positive, select
from .geometry import add, contact_point_velocity, cross, dot, scale, subtract, tangential_part
from .normal import (
    dashpot_onset_weight,
    normal_contact_force,
    normal_dashpot_coefficient,
    normal_spring,
    onset_exponent,
)
from .rolling import rolling_moment_cap, rolling_stiffness
from .tangential import (
    carry_spring,
    coulomb_spring,
    mindlin_stiffness,
    spring_energy,
)


class LawConstants(NamedTuple):
    """The contact law's scenario-wide constants (own_solver.ContactLaw, ζ from e)."""

    hooke: bool
    normal_stiffness: float  # Hooke k_n (NaN for Hertz)
    tangential_stiffness: float  # given k_t, NaN: Mindlin (Hertz) or k_n (Hooke)
    zeta: float
    friction: float
    rolling_friction: float
    tension: bool
    tangential_damping: bool
    # the tangential rule (own_solver.tangential: history_powers, rule_codes)
    grow_power: float
    shrink_power: float
    cap_rule: int
    frame_rule: int
    lever_rule: int
    sampled: bool  # friction_limit "sampled": μ|F_n| and the crossing step's dashpots unweighted


class ContactResponse(NamedTuple):
    normal_force: object  # F_n integrated by velocity Verlet (onset-weighted dashpot, clamped)
    reported_normal_force: object  # F_n at this instant, dashpot at full weight (the tables)
    normal_dashpot: object  # the dashpot's share of normal_force, F_n − F_el
    normal_energy: object
    tangential_force: tuple  # on the partner, integrated
    reported_tangential_force: tuple
    sticking_dashpot: tuple  # the dashpot's share of a sticking contact's tangential force
    sliding_dashpot: tuple  # its share of a sliding one's (friction dissipates it)
    spring: tuple  # the tangential spring stored for the next step
    tangential_stiffness: object
    tangential_energy: object
    rolling_moment: tuple  # on body i
    rolling_energy: object
    # energy lost this step: the springs' rescaling on shrinking and their slip
    friction_rescale_loss: object
    friction_slip_loss: object
    rolling_rescale_loss: object
    rolling_slip_loss: object


def contact_response(law: LawConstants, dt, overlap, normal, radius, mass, modulus, shear,
                     lever_i, lever_p, velocity_i, spin_i, velocity_p, spin_p, previous_normal,
                     previous_spring, previous_stiffness, previous_moment,
                     report=True) -> ContactResponse:
    """The forces of one touching contact (or, elementwise, of many).

    ``radius``, ``mass``, ``modulus``, ``shear`` are R*, m*, E*, G*; ``lever_*`` the distances
    of the contact point from the centres (0 for a wall); ``previous_*`` what the springs stored
    (the normal, k_t, the tangential spring and the rolling moment: zero for a new contact,
    whose previous normal is its normal). ``report``: also the tangential force at this instant
    for the tables (one more Coulomb cap); without it that field is the integrated force.
    """
    relative = contact_point_velocity(velocity_i, spin_i, velocity_p, spin_p, lever_i, lever_p,
                                      normal)
    rate = -dot(relative, normal)
    # ---------------------------------------------------------------- normal
    onset = dashpot_onset_weight(overlap, rate, dt, onset_exponent(law.hooke))
    elastic, energy, stiffness = normal_spring(law.hooke, law.normal_stiffness, modulus, radius,
                                               overlap)
    c_n = normal_dashpot_coefficient(law.hooke, law.zeta, stiffness, mass)
    force = normal_contact_force(elastic, c_n * onset * rate, law.tension)
    reported = normal_contact_force(elastic, c_n * rate, law.tension)
    pressing = positive(force)
    # ---------------------------------------------------------------- tangential
    k_t = 0.0 * overlap
    if law.friction > 0.0 or law.rolling_friction > 0.0:
        if law.tangential_stiffness == law.tangential_stiffness:  # given (not NaN)
            k_t = k_t + law.tangential_stiffness
        elif law.hooke:
            k_t = k_t + law.normal_stiffness
        else:
            k_t = mindlin_stiffness(shear, radius, overlap)
    twist = 0.5 * dot(add(spin_i, spin_p), normal) * dt
    zero = (0.0 * overlap, 0.0 * overlap, 0.0 * overlap)
    tangential = reported_tangential = sticking = sliding = spring = zero
    t_energy = rescale_loss = slip_loss = 0.0 * overlap
    if law.friction > 0.0:
        carried, rescale_loss = carry_spring(previous_spring, previous_normal, normal, twist,
                                             previous_stiffness, k_t, law.frame_rule,
                                             law.grow_power, law.shrink_power)
        velocity = tangential_part(relative, normal)
        increment = scale(velocity, dt)
        dashpot = zero
        if law.tangential_damping:
            dashpot = scale(velocity, -normal_dashpot_coefficient(law.hooke, law.zeta, k_t, mass))
        # own_solver integrates the crossing step's dashpots with the onset weight; the engines
        # sample them as they are, and under LAMMPS's cap that sample is written into the
        # spring: the "sampled" limit takes the unweighted normal force and dashpot
        weight = onset
        limit = pressing
        limit_reported = positive(reported)
        if law.sampled:
            weight = 1.0
            limit = limit_reported = np.abs(reported)
        tangential, spring, share, slipping, slip_loss = coulomb_spring(
            carried, k_t, increment, scale(dashpot, weight), law.friction * limit,
            law.cap_rule)
        sticking = (select(slipping, 0.0, share[0]), select(slipping, 0.0, share[1]),
                    select(slipping, 0.0, share[2]))
        sliding = (select(slipping, share[0], 0.0), select(slipping, share[1], 0.0),
                   select(slipping, share[2], 0.0))
        reported_tangential = tangential
        if report:
            reported_tangential = coulomb_spring(carried, k_t, increment, dashpot,
                                                 law.friction * limit_reported, law.cap_rule)[0]
        t_energy = spring_energy(spring, k_t)
    # ---------------------------------------------------------------- rolling
    moment = zero
    r_energy = rolling_rescale = rolling_slip = 0.0 * overlap
    if law.rolling_friction > 0.0:
        k_r = rolling_stiffness(k_t, radius)
        carried, rolling_rescale = carry_spring(previous_moment, previous_normal, normal, twist,
                                                rolling_stiffness(previous_stiffness, radius),
                                                k_r)
        increment = scale(tangential_part(subtract(spin_i, spin_p), normal), dt)
        moment, _, _, _, rolling_slip = coulomb_spring(
            carried, k_r, increment, zero,
            rolling_moment_cap(law.rolling_friction, radius, pressing))
        r_energy = spring_energy(moment, k_r)
    return ContactResponse(force, reported, force - elastic, energy, tangential,
                           reported_tangential, sticking, sliding, spring, k_t, t_energy, moment,
                           r_energy, rescale_loss, slip_loss, rolling_rescale, rolling_slip)


def contact_loads(normal_force, tangential, moment, normal, lever_i, lever_p):
    """(force on the partner, torque on i, torque on the partner) of a contact force
    F_n n + f_t on the partner at the contact point and a moment M on i (−M on the partner):
    torque on i −(ℓ_i n) × f_t + M, on the partner −(ℓ_p n) × f_t − M; the reaction −F is on i.
    """
    force = (normal_force * normal[0] + tangential[0], normal_force * normal[1] + tangential[1],
             normal_force * normal[2] + tangential[2])
    arm_i = cross(scale(normal, lever_i), tangential)
    arm_p = cross(scale(normal, lever_p), tangential)
    on_i = (-arm_i[0] + moment[0], -arm_i[1] + moment[1], -arm_i[2] + moment[2])
    on_p = (-arm_p[0] - moment[0], -arm_p[1] - moment[1], -arm_p[2] - moment[2])
    return force, on_i, on_p
