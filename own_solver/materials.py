"""Effective contact properties: the standard Hertz–Mindlin mixing rules
(docs/theory.md#effective-properties-of-a-contact).

Each body carries two *compliances*; a contact adds them. A rigid body (E = inf) has zero
compliance, so a sphere on a rigid wall gets E* = E/(1−ν²) and G* = G/(2−ν), and a wall of the
same (finite) material gets E* = E/(2(1−ν²)). Walls have R = inf and m = inf, so R* = R_sphere and
m* = m_sphere.
"""

from __future__ import annotations

import numpy as np

from .elementwise import select


def sphere_volume(radius):
    """V = 4/3 π R³."""
    return 4.0 / 3.0 * np.pi * radius**3


def sphere_mass(radius, density):
    """m = ρ 4/3 π R³."""
    return density * (4.0 / 3.0) * np.pi * radius**3


def sphere_inertia(mass, radius):
    """I = 2/5 m R² of a solid sphere about any axis through its centre."""
    return 0.4 * mass * radius**2


def shear_modulus(youngs_modulus, poisson_ratio):
    """G = E / (2 (1 + ν))."""
    return np.asarray(youngs_modulus, dtype=np.float64) / (2.0 * (1.0 + np.asarray(poisson_ratio)))


def lecture_normal_modulus(youngs_modulus, poisson_ratio):
    """The E* the course's printed Hertz stiffness K_n = 2G*√(2R*)/(3(1−2ν*))√δ implies for
    two bodies of one material (R*_lecture = 2R*): F = K_n δ = 4/3 · G/(1−2ν) · √R* δ^{3/2},
    i.e. E*_lecture = G/(1−2ν), (1−ν)/(1−2ν) times the Hertz E* = G/(1−ν). Not used by the
    solver's laws: it is the naive translation the pitfalls suite shows (docs/theory.md
    #lecture-stiffness-against-hertz-and-mindlin)."""
    poisson_ratio = np.asarray(poisson_ratio, dtype=np.float64)
    return shear_modulus(youngs_modulus, poisson_ratio) / (1.0 - 2.0 * poisson_ratio)


def normal_compliance(youngs_modulus, poisson_ratio):
    """(1 − ν²)/E, the body's share of 1/E* (0 for a rigid body)."""
    youngs_modulus = np.asarray(youngs_modulus, dtype=np.float64)
    poisson_ratio = np.asarray(poisson_ratio, dtype=np.float64)
    return (1.0 - poisson_ratio**2) / youngs_modulus


def shear_compliance(youngs_modulus, poisson_ratio):
    """(2 − ν)/G = 2 (2 − ν)(1 + ν)/E, the body's share of 1/G* (0 for a rigid body)."""
    youngs_modulus = np.asarray(youngs_modulus, dtype=np.float64)
    poisson_ratio = np.asarray(poisson_ratio, dtype=np.float64)
    return 2.0 * (2.0 - poisson_ratio) * (1.0 + poisson_ratio) / youngs_modulus


def effective_modulus(compliance_a, compliance_b):
    """E* = [(1−ν_a²)/E_a + (1−ν_b²)/E_b]⁻¹ (and G* likewise from the shear compliances)."""
    return 1.0 / (compliance_a + compliance_b)


def effective_radius(inverse_radius_a, inverse_radius_b):
    """R* = R_a R_b/(R_a + R_b) = 1/(1/R_a + 1/R_b); a wall has 1/R = 0, so R* = R_sphere."""
    return 1.0 / (inverse_radius_a + inverse_radius_b)


def effective_mass(inverse_mass_a, inverse_mass_b, true_inverse_mass_a, true_inverse_mass_b):
    """m* = 1/(1/m_a + 1/m_b), where walls and fixed spheres count as infinitely heavy (1/m = 0).

    A fixed sphere touching a wall or another fixed sphere has no moving partner; there the
    harmonic mean of the true masses is used so that the (unused) damping stays finite.
    """
    moving = inverse_mass_a + inverse_mass_b
    true = true_inverse_mass_a + true_inverse_mass_b
    return 1.0 / select(moving > 0.0, moving, true)


def contact_moduli(youngs_a, poisson_a, youngs_b, poisson_b):
    """(E*, G*) of a contact between bodies a and b from their (E, ν) — E = inf is rigid — by the
    compliance sums above: E* = [(1−ν_a²)/E_a + (1−ν_b²)/E_b]⁻¹, G* = [(2−ν_a)/G_a + (2−ν_b)/G_b]⁻¹.
    Python floats for scalar arguments, arrays otherwise."""
    modulus = effective_modulus(normal_compliance(youngs_a, poisson_a),
                                normal_compliance(youngs_b, poisson_b))
    shear = effective_modulus(shear_compliance(youngs_a, poisson_a),
                              shear_compliance(youngs_b, poisson_b))
    if np.ndim(modulus) == 0:
        return float(modulus), float(shear)
    return modulus, shear
