"""Pendular liquid bridge: Willett et al. (2000) force, Lian et al. (1993) rupture distance.

Force (attractive, along the line of centres) at surface gap S >= 0:

    F(S) = 4π γ R* cos θ / (1 + 2.1 S⁺ + 10 S⁺²),   S⁺ = (S/2) √(2R*/V)

with R* the effective radius (R/2 for equal spheres, R for a sphere on a plane). This is a
generalisation of Willett's closed form F = 2π γ R cos θ/(1 + 2.1 S⁺ + 10 S⁺²),
S⁺ = (S/2)√(R/V), for two equal spheres of radius R (docs/theory.md#liquid-bridges), which it
equals there. At
contact it gives the small-volume limits 2π γ R cos θ (equal spheres) and 4π γ R cos θ
(sphere–plate). While the bodies overlap the force stays at its S = 0 value.

Life cycle: a bridge forms when the bodies first touch and ruptures once S >= S_c, with
S_c = (1 + θ/2) V^{1/3} (Lian et al. 1993); beyond rupture the force is zero, and it stays zero
until the bodies touch again.
"""

from __future__ import annotations

import math

import numpy as np

_DISCRIMINANT = 4.0 * 10.0 - 2.1**2  # of 10x² + 2.1x + 1 (> 0: no real root)


def rupture_distance(volume, contact_angle):
    """S_c = (1 + θ/2) V^{1/3} (Lian et al. 1993)."""
    return (1.0 + 0.5 * contact_angle) * volume ** (1.0 / 3.0)


def contact_force(surface_tension, contact_angle, effective_radius):
    """F(0) = 4π γ R* cos θ, the force at (and while) touching."""
    return 4.0 * math.pi * surface_tension * math.cos(contact_angle) * effective_radius


def _gap_scale(effective_radius, volume):
    """S⁺/S = ½ √(2R*/V)."""
    return 0.5 * np.sqrt(2.0 * effective_radius / volume)


def willett_force(gap, effective_radius, volume, surface_tension, contact_angle):
    """Attractive bridge force F(S) (N, >= 0) for gap S (overlap: S < 0 gives F(0))."""
    s_plus = _gap_scale(effective_radius, volume) * np.maximum(gap, 0.0)
    return contact_force(surface_tension, contact_angle, effective_radius) / (
        1.0 + 2.1 * s_plus + 10.0 * s_plus**2
    )


def bridge_energy(gap, effective_radius, volume, surface_tension, contact_angle):
    """Energy stored in a bridge: U(S) = ∫₀^S F ds for S >= 0, and −F(0) δ while overlapping.

    Reference state: the bridge at contact (it forms there, so forming it costs nothing here);
    the energy U(S) still stored when it ruptures is lost (booked as dissipated). With
    x = S⁺ and Δ = 40 − 2.1²: ∫₀^X dx/(1 + 2.1x + 10x²) = (2/√Δ)[atan((20X + 2.1)/√Δ) −
    atan(2.1/√Δ)].
    """
    scale = _gap_scale(effective_radius, volume)
    force0 = contact_force(surface_tension, contact_angle, effective_radius)
    x = scale * np.maximum(gap, 0.0)
    root = math.sqrt(_DISCRIMINANT)
    stretched = (
        force0 / scale * (2.0 / root) * (np.arctan((20.0 * x + 2.1) / root) - math.atan(2.1 / root))
    )
    return np.where(gap >= 0.0, stretched, force0 * gap)
