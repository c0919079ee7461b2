"""Tangential contact: Mindlin no-slip stiffness, a spring with Coulomb cap, and the rules by
which each engine keeps that spring (elementwise, vectors as component triples:
:mod:`own_solver.geometry`).

The spring is stored as the tangential force f_s on the partner body p, in the current tangent
plane. Each step it is carried into the current contact frame (:func:`carry_frame`), to the
current stiffness (:func:`rescale_spring`), and loaded by the increment of tangential
displacement Δs = v_t dt: f_s ← f_s − k_t Δs (lecture: f_t = k_t ∫ δ̇_t dt). With the dashpot
f_d = −c_t v_t (c_t from the same ζ as the normal dashpot, with k_t) the force is capped by
Coulomb, |f_t| <= μ f_n (:func:`coulomb_spring`). The spring is created at first touch and
deleted at separation.

How the spring remembers (``TANGENTIAL_HISTORIES``, docs/theory.md#tangential-history-rules):
``displacement`` keeps the accumulated displacement ξ and applies the current stiffness to all
of it, f_s = −k_t ξ (LIGGGHTS ``tangential_model history``, LAMMPS ``mindlin``), so the force
follows k_t up and down; ``force`` keeps the force and only its increments see k_t (YADE,
LAMMPS ``mindlin/force``); ``_rescaled`` adds LAMMPS's scaling of the stored history with the
contact radius on unloading (a/a_old, k_t ∝ a). In the stored-force form all four are one
factor r^p on the ratio r = k_t/k_t,old (:func:`history_powers`).

How the Coulomb cap, the frame carry and the lever arms are done (``CAP_RULES``,
``FRAME_RULES``, ``LEVER_RULES``: a :class:`TangentialRule`), after each engine's source
(docs/engines.md#tangential-rules; the adapters declare their engine's rule):

* own_solver's own (:data:`DEFAULT_RULE`): cap ``together``, spring and dashpot scaled down by
  the same factor (the spring keeps its share of the cap, so slipping never loads it); frame
  ``rotate``, with the contact (:func:`own_solver.geometry.rotate_with_contact`, twist
  included); levers ``middle``; limit ``weighted``.
* LIGGGHTS and YADE: cap ``spring``, only the spring meets the cap, μ|F_n| with F_n the total
  normal force; while it slips the spring is set on the cap and no dashpot acts; while it
  sticks the dashpot is added on top, not capped again. LIGGGHTS's frame is ``project`` (its
  length shrinks), YADE's ``small_angle`` (ScGeom's turn, not re-projected).
* LAMMPS: cap ``total``, spring plus dashpot meet the cap, μ|F_n|; when capped, the total is
  scaled to the cap and the spring is reset to the cap minus the dashpot; frame
  ``project_keep_length``.

own_solver's force acts at the contact point, taken in the middle of the overlap: lever arms
R_i − δ/2 and R_j − δ/2 for two spheres (they add up to the centre distance, so the pair's
torques conserve angular momentum exactly), R − δ/2 for a sphere on a wall (LIGGGHTS's too);
LAMMPS and YADE use other levers for the contact point's velocity than for the torque
(:func:`contact_levers`).

The same functions serve the rolling spring (moments instead of forces, no dashpot, own's
rule).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .elementwise import power, safe_divisor, select
from .geometry import (
    dot,
    project_keeping_length,
    rotate_small_angle,
    rotate_with_contact,
    scale,
    tangential_part,
)

TANGENTIAL_HISTORIES = ("displacement", "force", "displacement_rescaled", "force_rescaled")
DEFAULT_TANGENTIAL_HISTORY = "displacement"
#: what meets the Coulomb cap: spring and dashpot scaled together (own_solver), the spring alone
#: with the dashpot only while sticking (LIGGGHTS, YADE), the total with the spring reset to the
#: cap minus the dashpot (LAMMPS); the index is the code in LawConstants.cap_rule
CAP_RULES = ("together", "spring", "total")
CAP_TOGETHER, CAP_SPRING, CAP_TOTAL = range(3)
#: how the spring is carried into the new tangent plane (LawConstants.frame_rule)
FRAME_RULES = ("rotate", "project", "project_keep_length", "small_angle")
FRAME_ROTATE, FRAME_PROJECT, FRAME_PROJECT_KEEP_LENGTH, FRAME_SMALL_ANGLE = range(4)
#: the lever arms of the contact point (:func:`contact_levers`; LawConstants.lever_rule)
LEVER_RULES = ("middle", "full_radius", "full_radius_plane")
LEVERS_MIDDLE, LEVERS_FULL_RADIUS, LEVERS_FULL_RADIUS_PLANE = range(3)
#: the friction limit and the crossing step's dashpots: ``weighted`` μ max(F_n, 0) with the
#: onset-weighted dashpots own_solver integrates (own_solver.normal.dashpot_onset_weight),
#: ``sampled`` μ|F_n| with the dashpots sampled as they are (the engines)
FRICTION_LIMITS = ("weighted", "sampled")


@dataclass(frozen=True)
class TangentialRule:
    """The mechanics of one code's tangential spring (module docstring): its cap, frame update,
    levers and friction limit (names from the tuples above), the histories it offers and the one
    it uses when none is asked for."""

    cap: str = "together"
    frame: str = "rotate"
    levers: str = "middle"
    limit: str = "weighted"
    histories: tuple[str, ...] = TANGENTIAL_HISTORIES
    native_history: str = DEFAULT_TANGENTIAL_HISTORY


#: own_solver's own rule
DEFAULT_RULE = TangentialRule()

#: the native parameters in which every engine adapter reports the tangential rule a run used,
#: in this module's names (docs/contracts.md#tangential-history-and-rule): the history it ran,
#: and the rule's cap, frame update, levers and friction limit. Two runs with the same five run
#: the same tangential mechanics (comparisons.pairwise compares their rule-dependent observables)
RULE_PARAMETERS = ("tangential_history", "tangential_cap", "tangential_frame",
                   "tangential_levers", "friction_limit")


def rule_parameters(rule: TangentialRule, history: str) -> dict[str, str]:
    """The :data:`RULE_PARAMETERS` of a run under ``rule`` with ``history`` (resolved)."""
    return dict(zip(RULE_PARAMETERS, (history, rule.cap, rule.frame, rule.levers, rule.limit),
                    strict=True))


def history_powers(history):
    """(p_grow, p_shrink): the stored force is scaled by r^p_grow when the stiffness grows by
    r = k_t/k_t,old > 1, by r^p_shrink when it shrinks. ``displacement``: f = k_t ξ, (1, 1);
    ``force``: (0, 0); ``force_rescaled``: (0, 1); ``displacement_rescaled``: ξ also scaled by
    a/a_old = r on unloading, (1, 2)."""
    return {"displacement": (1.0, 1.0), "force": (0.0, 0.0),
            "displacement_rescaled": (1.0, 2.0), "force_rescaled": (0.0, 1.0)}[history]


def contact_levers(lever_rule, radius_i, radius_p, overlap):
    """(ℓ_i, ℓ_p for the contact point's velocity, ℓ_i, ℓ_p for the torques) of a contact of
    overlap δ; ``radius_p`` is 0 for a wall (whose levers are 0).

    ``middle`` (own_solver, LIGGGHTS): the middle of the overlap for both, R − δ/2;
    ``full_radius`` (LAMMPS): the spheres' surfaces turn with the full radii R_i, R_p and the
    torque acts at R − δ/2 (a wall: R); ``full_radius_plane`` (YADE's ScGeom with its
    ratcheting correction): they turn with R_i, R_p too and the torque acts at the contact
    point, R − δ/2 for a pair and R − δ (the plane) for a wall.
    """
    wall = radius_p == 0.0
    middle_i = radius_i - 0.5 * overlap
    middle_p = select(wall, 0.0, radius_p - 0.5 * overlap)
    if lever_rule == LEVERS_FULL_RADIUS:
        return radius_i, radius_p, select(wall, radius_i, middle_i), middle_p
    if lever_rule == LEVERS_FULL_RADIUS_PLANE:
        return radius_i, radius_p, select(wall, radius_i - overlap, middle_i), middle_p
    return middle_i, middle_p, middle_i, middle_p


def mindlin_stiffness(effective_shear_modulus, effective_radius, overlap):
    """Mindlin no-slip k_t = 8 G* √(R* δ) = 8 G* a, a the contact radius
    (docs/theory.md#effective-properties-of-a-contact)."""
    return 8.0 * effective_shear_modulus * np.sqrt(effective_radius * overlap)


def rescale_spring(previous_force, previous_stiffness, stiffness, grow_power, shrink_power):
    """Carry a stored spring force to the new stiffness: f ← f r^p, r = k/k_old, p = p_grow
    when k grows and p_shrink when it shrinks (:func:`history_powers`).

    The stored elastic energy is |f|²/(2k). An incremental spring (p_grow = 0) keeps f when k
    grows (the contact area grows at fixed force, Mindlin–Deresiewicz loading), so its energy
    falls; a displacement spring (p_grow = 1) raises f with k and so its energy, by work nobody
    did (the loss returned is then negative). On shrinking, p_shrink = 1 scales f as a spring of
    fixed elongation, so the energy falls as well; keeping f there (p_shrink = 0, YADE) would
    release energy the spring never stored. Returns (force, energy lost).
    """
    has_old = previous_stiffness > 0
    ratio = stiffness / select(has_old, previous_stiffness, 1.0)
    exponent = select(ratio > 1.0, grow_power, shrink_power)
    factor = select(has_old, power(ratio, exponent), 1.0)
    squared = dot(previous_force, previous_force)
    before = select(has_old, 0.5 * squared / safe_divisor(previous_stiffness), 0.0)
    after = select(stiffness > 0, 0.5 * squared * factor**2 / safe_divisor(stiffness), 0.0)
    return scale(previous_force, factor), before - after


def carry_frame(stored, previous_normal, normal, twist_angle, frame_rule):
    """A stored tangent-plane vector carried into this step's plane by the rule's frame update
    (``FRAME_*``): rotated with the contact (own), projected (LIGGGHTS), projected and given
    back its length (LAMMPS), or turned by ScGeom's small-angle rotation (YADE)."""
    if frame_rule == FRAME_PROJECT:
        return tangential_part(stored, normal)
    if frame_rule == FRAME_PROJECT_KEEP_LENGTH:
        return project_keeping_length(stored, normal)
    if frame_rule == FRAME_SMALL_ANGLE:
        return rotate_small_angle(stored, previous_normal, normal, twist_angle)
    return rotate_with_contact(stored, previous_normal, normal, twist_angle)


def carry_spring(stored, previous_normal, normal, twist_angle, previous_stiffness, stiffness,
                 frame_rule=FRAME_ROTATE, grow_power=0.0, shrink_power=1.0):
    """A stored spring (force or moment) carried into this step's contact frame
    (:func:`carry_frame`) and to this step's stiffness (:func:`rescale_spring`):
    (vector, energy lost). The defaults are the incremental spring rotated with the contact
    and rescaled on shrinking (the rolling spring's rule)."""
    return rescale_spring(carry_frame(stored, previous_normal, normal, twist_angle, frame_rule),
                          previous_stiffness, stiffness, grow_power, shrink_power)


def coulomb_spring(spring_force, stiffness, increment, damping_force, cap, cap_rule=CAP_TOGETHER):
    """One step of an incremental spring–dashpot capped by Coulomb friction.

    trial f_s = f_s − k Δs, total f = f_s + f_d, then by ``cap_rule``:

    * ``CAP_TOGETHER`` (own): if |f| > cap both parts are scaled by cap/|f|;
    * ``CAP_SPRING`` (LIGGGHTS, YADE): if |f_s| > cap the spring is scaled to the cap and the
      force is the spring alone; otherwise f = f_s + f_d, which may exceed the cap;
    * ``CAP_TOTAL`` (LAMMPS): if |f| > cap, f is scaled to the cap and the spring becomes
      f − f_d.

    Returns (force, new spring force, dashpot share of the force, slipping, slip loss). The slip
    loss is the work done on the spring in this step, −½(f_s,old + f_s,new)·Δs (trapezoid, as
    velocity Verlet integrates it), minus the change of its stored energy |f_s|²/(2k): zero
    while sticking, μ f_n |Δs| in steady sliding without dashpot.
    """
    trial = (spring_force[0] - stiffness * increment[0], spring_force[1] - stiffness * increment[1],
             spring_force[2] - stiffness * increment[2])
    total = (trial[0] + damping_force[0], trial[1] + damping_force[1],
             trial[2] + damping_force[2])
    if cap_rule == CAP_SPRING:
        magnitude = np.sqrt(dot(trial, trial))
    else:
        magnitude = np.sqrt(dot(total, total))
    slipping = magnitude > cap
    factor = select(slipping, cap / select(magnitude > 0, magnitude, 1.0), 1.0)
    if cap_rule == CAP_SPRING:
        new_spring = scale(trial, factor)
        share = scale(damping_force, select(slipping, 0.0, 1.0))
        force = (new_spring[0] + share[0], new_spring[1] + share[1], new_spring[2] + share[2])
    elif cap_rule == CAP_TOTAL:
        force = scale(total, factor)
        share = damping_force
        new_spring = (force[0] - share[0], force[1] - share[1], force[2] - share[2])
    else:
        new_spring = scale(trial, factor)
        share = scale(damping_force, factor)
        force = scale(total, factor)
    work_on_spring = -0.5 * dot((spring_force[0] + new_spring[0], spring_force[1] + new_spring[1],
                                 spring_force[2] + new_spring[2]), increment)
    stored_change = select(stiffness > 0, (dot(new_spring, new_spring)
                                           - dot(spring_force, spring_force))
                           / (2.0 * safe_divisor(stiffness)), 0.0)
    slip_loss = select(slipping, work_on_spring - stored_change, 0.0)
    return force, new_spring, share, slipping, slip_loss


def spring_energy(spring_force, stiffness):
    """Stored elastic energy |f_s|²/(2k) of an incremental spring (0 where k = 0)."""
    return select(stiffness > 0, 0.5 * dot(spring_force, spring_force) / safe_divisor(stiffness),
                  0.0)
