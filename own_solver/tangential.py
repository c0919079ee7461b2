"""Tangential contact: Mindlin no-slip stiffness, an incremental spring with Coulomb cap
(elementwise, vectors as component triples: :mod:`own_solver.geometry`).

The spring stores the tangential force f_s (on the partner body p, in the current tangent
plane). Each step it is carried into the current contact frame
(:func:`own_solver.geometry.rotate_with_contact`), rescaled when the contact shrinks
(:func:`rescale_on_shrinking`), and loaded by the increment of tangential displacement
Δs = v_t dt: f_s ← f_s − k_t Δs (lecture: f_t = k_t ∫ δ̇_t dt). With the dashpot f_d = −c_t v_t
(c_t from the same ζ as the normal dashpot, with k_t) the total is capped: |f_t| <= μ f_n
(Coulomb). While slipping, spring and dashpot are scaled down together until their sum sits on
the cap: the spring is reset to its share of the cap, so slipping never loads it (a rule that put
the whole capped force into the spring would, at an impact where the dashpot dominates, hand the
spring energy it never received). The spring is created at first touch and deleted at
separation.

The force acts at the contact point, taken in the middle of the overlap: lever arms R_i − δ/2
and R_j − δ/2 for two spheres (they add up to the centre distance, so the pair's torques
conserve angular momentum exactly), R − δ/2 for a sphere on a wall (LAMMPS and YADE use the same
R − δ/2).

The same functions serve the rolling spring (moments instead of forces, no dashpot).
"""

from __future__ import annotations

import numpy as np

from .elementwise import safe_divisor, select
from .geometry import dot, rotate_with_contact, scale


def mindlin_stiffness(effective_shear_modulus, effective_radius, overlap):
    """Mindlin no-slip k_t = 8 G* √(R* δ) = 8 G* a, a the contact radius
    (docs/theory.md#effective-properties-of-a-contact)."""
    return 8.0 * effective_shear_modulus * np.sqrt(effective_radius * overlap)


def rescale_on_shrinking(previous_force, previous_stiffness, stiffness):
    """Carry a stored spring force to the new stiffness without creating energy.

    The stored elastic energy of an incremental spring is |f|²/(2k). When k grows (the contact
    area grows at fixed force, Mindlin–Deresiewicz loading) f is kept and |f|²/(2k) falls. When k
    shrinks, f is scaled by k/k_old (as for a spring of fixed elongation), so the energy falls
    as well; keeping f there would *release* energy the spring never stored (LAMMPS's
    ``mindlin_rescale`` variants rescale the history on unloading for the same reason).
    Returns (force, energy lost >= 0).
    """
    ratio = select(stiffness < previous_stiffness,
                   stiffness / select(previous_stiffness > 0, previous_stiffness, 1.0), 1.0)
    squared = dot(previous_force, previous_force)
    before = select(previous_stiffness > 0, 0.5 * squared / safe_divisor(previous_stiffness),
                    0.0)
    after = select(stiffness > 0, 0.5 * squared * ratio**2 / safe_divisor(stiffness), 0.0)
    return scale(previous_force, ratio), before - after


def carry_spring(stored, previous_normal, normal, twist_angle, previous_stiffness, stiffness):
    """A stored spring (force or moment) carried into this step's contact frame
    (geometry.rotate_with_contact) and to this step's stiffness (:func:`rescale_on_shrinking`):
    (vector, energy lost)."""
    return rescale_on_shrinking(rotate_with_contact(stored, previous_normal, normal,
                                                    twist_angle), previous_stiffness, stiffness)


def coulomb_spring(spring_force, stiffness, increment, damping_force, cap):
    """One step of an incremental spring–dashpot capped by Coulomb friction.

    trial f_s = f_s − k Δs; total f = f_s + f_d; if |f| > cap both parts are scaled by
    cap/|f| (slip). Returns (force, new spring force, dashpot share of the force, slipping,
    slip loss). The slip loss is the work done on the spring in this step,
    −½(f_s,old + f_s,new)·Δs (trapezoid, as velocity Verlet integrates it), minus the change of
    its stored energy |f_s|²/(2k): zero while sticking, μ f_n |Δs| in steady sliding without
    dashpot.
    """
    trial = (spring_force[0] - stiffness * increment[0], spring_force[1] - stiffness * increment[1],
             spring_force[2] - stiffness * increment[2])
    total = (trial[0] + damping_force[0], trial[1] + damping_force[1],
             trial[2] + damping_force[2])
    magnitude = np.sqrt(dot(total, total))
    slipping = magnitude > cap
    factor = select(slipping, cap / select(magnitude > 0, magnitude, 1.0), 1.0)
    new_spring = scale(trial, factor)
    work_on_spring = -0.5 * dot((spring_force[0] + new_spring[0], spring_force[1] + new_spring[1],
                                 spring_force[2] + new_spring[2]), increment)
    stored_change = select(stiffness > 0, (dot(new_spring, new_spring)
                                           - dot(spring_force, spring_force))
                           / (2.0 * safe_divisor(stiffness)), 0.0)
    slip_loss = select(slipping, work_on_spring - stored_change, 0.0)
    return scale(total, factor), new_spring, scale(damping_force, factor), slipping, slip_loss


def spring_energy(spring_force, stiffness):
    """Stored elastic energy |f_s|²/(2k) of an incremental spring (0 where k = 0)."""
    return select(stiffness > 0, 0.5 * dot(spring_force, spring_force) / safe_divisor(stiffness),
                  0.0)
