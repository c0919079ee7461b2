"""Normal contact: elastic laws, their energies and the dashpot (arrays over contacts).

overlap δ > 0 when touching; approach_rate δ̇ = −(v_rel · n) > 0 while the bodies approach.
"""

from __future__ import annotations

import numpy as np


def hooke_force(normal_stiffness, overlap):
    """Linear spring F = k_n δ (lecture, "Linear (Hookean) contact")."""
    return normal_stiffness * overlap


def hooke_energy(normal_stiffness, overlap):
    """Elastic energy ½ k_n δ²."""
    return 0.5 * normal_stiffness * overlap**2


def hertz_force(effective_modulus, effective_radius, overlap):
    """Hertz F = 4/3 E* √R* δ^{3/2} (physics.md §0; the lecture's (1−2ν*) is a typo, §1.3)."""
    return (4.0 / 3.0) * effective_modulus * np.sqrt(effective_radius) * overlap * np.sqrt(overlap)


def hertz_energy(effective_modulus, effective_radius, overlap):
    """Elastic energy ∫F dδ = 8/15 E* √R* δ^{5/2}."""
    return (
        (8.0 / 15.0) * effective_modulus * np.sqrt(effective_radius) * overlap**2 * np.sqrt(overlap)
    )


def hertz_tangent_stiffness(effective_modulus, effective_radius, overlap):
    """S_n = dF/dδ = 2 E* √(R* δ) (= 1.5 × the secant stiffness F/δ)."""
    return 2.0 * effective_modulus * np.sqrt(effective_radius * overlap)


def dashpot_onset_weight(overlap, approach_rate, dt, exponent=0.0):
    """Weight on the dashpot of the step next to a surface crossing, so that velocity Verlet
    integrates the dashpot impulse of that step exactly.

    Velocity Verlet applies the force of step t over the impulse window [t − dt/2, t + dt/2]. A
    dashpot c(δ) δ̇ with c ∝ δ^p (p = 0 Hooke: it jumps from 0 to c v₀ at touch; p = ¼ Hertz:
    it rises steeply as δ^{1/4}) is badly sampled there: left alone, the impulse of the first
    step is off by O(c v₀ dt), which shifts the state the contact evolves from, and e of a
    clamped contact comes out 1–2 % off at 100 steps per contact, converging only linearly.

    The dashpot impulse is the change of D(δ) = ∫₀^δ c(s) ds. With the crossing r = δ/|δ̇| steps
    away (linear extrapolation: behind a new contact, ahead of an ending one), a step with r < 1
    is the only touching step whose window reaches the crossing, and the impulse it must deliver
    is D(δ + |δ̇| dt/2) − D(0) (from the crossing to the far end of its window, including the
    part of the neighbouring window that no touching step covers). For c ∝ δ^p that is the
    weight w = (r + ½)^{1+p} / ((1 + p) r^p) on c(δ) δ̇ dt; inside the contact (r >= 1) w = 1.
    The errors in e are then O(dt²).
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        steps_to_surface = overlap / (np.abs(approach_rate) * dt)
        weight = (steps_to_surface + 0.5) ** (1.0 + exponent) / (
            (1.0 + exponent) * steps_to_surface**exponent
        )
    return np.where(steps_to_surface < 1.0, weight, 1.0)


def normal_contact_force(elastic_force, damping_force, tension_at_separation: bool):
    """F_n = F_el + F_d (repulsive positive); clamped at F_n >= 0 unless the contact may pull."""
    total = elastic_force + damping_force
    return total if tension_at_separation else np.maximum(total, 0.0)
