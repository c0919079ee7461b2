"""Critical time step of velocity Verlet and the Rayleigh time (DESIGN.md, "dt_s").

Velocity Verlet is stable for ω_max dt < 2, so dt_crit = 2/ω_max. ω_max² is bounded by the
Gershgorin circle theorem applied to M⁻¹K (lecture, "Stability of time integration"):

    ω_max² <= max_i (Σ_walls k_iw + 2 Σ_partners k_ij) / m_i

with k the largest stiffness of each contact or bond (normal or tangential; axial or shear). The
partners of sphere i are its bonded partners plus min(N−1, 12) potential contact partners (12:
the most equal spheres that can touch one), each counted with the stiffest partner the model
has (largest radius, stiffest sphere material), and every wall. For Hertz the stiffness is the
tangent S_n = 2E*√(R*δ) (and Mindlin k_t = 8G*√(R*δ)) at ``max_overlap_m`` (default 1 % of the
smallest radius). One sphere on a wall gives dt_crit = 2√(m/k), two spheres 2√(m*/k). The
rotational analogue uses the bonds' rotational stiffnesses over the moment of inertia:

    ω_rot² <= max_i 2 Σ_bonds max(k̄_n I, k̄_s J, k̄_s A (L_b/2)²) / I_i

where the last term is the rotational stiffness the shear spring gives through its lever arm
L_b/2 (for a chain it is as stiff as the axial mode, so it must not be left out).

Not in the bound, by design (DESIGN.md fixes "one sphere on a wall gives 2√(m/k)"): the contact
tangential spring acting through the lever arm, a mode with ω² = k_t (1/m + a²/I) = 3.5 k_t/m for
a sphere on a wall. It is reported in ``detail`` as ``omega_tangential_rotational_rad_s``; a
sticking contact run near dt_crit can chatter in that mode (friction caps it).

Density scaling multiplies the inertial mass and moment of inertia, so dt_crit grows as
√(density_scaling). The Rayleigh time π R √(ρ/G)/(0.1631 ν + 0.8766) (smallest over spheres,
with the inertial density) is reported beside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .bonds import bond_constants
from .materials import (
    effective_modulus,
    effective_radius,
    normal_compliance,
    shear_compliance,
    shear_modulus,
)
from .normal import hertz_tangent_stiffness
from .tangential import mindlin_stiffness

MAX_CONTACT_PARTNERS = 12


@dataclass(frozen=True)
class TimeStepEstimate:
    """dt_crit_s = 2/omega_max_rad_s; rayleigh_s; detail: the parts of the bound (floats)."""

    dt_crit_s: float
    rayleigh_s: float
    omega_max_rad_s: float
    detail: dict = field(default_factory=dict)


def rayleigh_time(radius, density, youngs_modulus, poisson_ratio):
    """Rayleigh-wave time π R √(ρ/G)/(0.1631 ν + 0.8766) (per sphere)."""
    return (
        math.pi
        * radius
        * np.sqrt(density / shear_modulus(youngs_modulus, poisson_ratio))
        / (0.1631 * poisson_ratio + 0.8766)
    )


def contact_stiffness(contact, modulus, shear, radius, overlap):
    """Largest stiffness (normal or tangential) of contacts with E*, G*, R* at ``overlap``;
    also the tangential one."""
    if contact.normal_model == "hooke":
        normal = np.full(np.shape(radius), contact.normal_stiffness_N_m)
    else:
        normal = hertz_tangent_stiffness(modulus, radius, overlap)
    if contact.tangential_stiffness_N_m is not None:
        tangential = np.full(np.shape(radius), contact.tangential_stiffness_N_m)
    elif contact.normal_model == "hooke":
        tangential = normal
    else:
        tangential = mindlin_stiffness(shear, radius, overlap)
    return np.maximum(normal, tangential), tangential


def critical_time_step(model, max_overlap_m: float | None = None) -> TimeStepEstimate:
    """dt_crit = 2/ω_max with ω_max from the Gershgorin bound above (module docstring)."""
    spheres = model.spheres
    n = spheres.count
    radius = spheres.radius_m
    scaling = model.density_scaling
    mass = scaling * spheres.density_kg_m3 * (4.0 / 3.0) * math.pi * radius**3
    inertia = 0.4 * mass * radius**2
    youngs = np.array([m.youngs_modulus_Pa for m in model.materials])
    poisson = np.array([m.poisson_ratio for m in model.materials])
    e_compliance = normal_compliance(youngs, poisson)
    g_compliance = shear_compliance(youngs, poisson)
    material = spheres.material
    overlap = 0.01 * float(radius.min()) if max_overlap_m is None else float(max_overlap_m)
    if not overlap > 0:
        raise ValueError(f"max_overlap_m = {max_overlap_m!r}: must be > 0")

    translational = np.zeros(n)  # Σ over partners and walls, already with the factor 2 for partners
    tangential_rotational = np.zeros(n)
    for wall in model.walls:
        modulus = effective_modulus(e_compliance[material], e_compliance[wall.material])
        shear = effective_modulus(g_compliance[material], g_compliance[wall.material])
        k, k_t = contact_stiffness(model.contact, modulus, shear, radius, overlap)
        translational += k
        tangential_rotational += k_t
    partners = min(n - 1, MAX_CONTACT_PARTNERS)
    if partners:
        used = np.unique(material)
        stiffest_e, stiffest_g = e_compliance[used].min(), g_compliance[used].min()
        modulus = effective_modulus(e_compliance[material], stiffest_e)
        shear = effective_modulus(g_compliance[material], stiffest_g)
        pair_radius = effective_radius(1.0 / radius, 1.0 / float(radius.max()))
        k, k_t = contact_stiffness(model.contact, modulus, shear, pair_radius, overlap)
        translational += 2.0 * partners * k
        tangential_rotational += 2.0 * partners * k_t
    rotational = np.zeros(n)
    if model.bonds is not None and model.bonds.count:
        bonds = bond_constants(model.bonds, spheres.position_m)
        k_bond = np.maximum(bonds.axial_stiffness_N_m, bonds.shear_stiffness_N_m)
        k_rot = np.maximum.reduce(
            [
                bonds.bending_stiffness_N_m,
                bonds.twisting_stiffness_N_m,
                bonds.shear_stiffness_N_m * (0.5 * bonds.length_m) ** 2,
            ]
        )
        for end in (bonds.i, bonds.j):
            translational += 2.0 * np.bincount(end, weights=k_bond, minlength=n)
            rotational += 2.0 * np.bincount(end, weights=k_rot, minlength=n)

    moving = ~spheres.fixed
    lever = radius - 0.5 * overlap
    omega_t2 = np.where(moving, translational / mass, 0.0)
    omega_r2 = np.where(moving, rotational / inertia, 0.0)
    omega_tr2 = np.where(moving, tangential_rotational * (1.0 / mass + lever**2 / inertia), 0.0)
    omega_max = math.sqrt(max(float(omega_t2.max()), float(omega_r2.max())))
    dt_crit = 2.0 / omega_max if omega_max > 0 else math.inf
    rayleigh = float(
        np.min(
            rayleigh_time(
                radius, scaling * spheres.density_kg_m3, youngs[material], poisson[material]
            )
        )
    )
    detail = {
        "omega_translational_rad_s": math.sqrt(float(omega_t2.max())),
        "omega_rotational_rad_s": math.sqrt(float(omega_r2.max())),
        "omega_tangential_rotational_rad_s": math.sqrt(float(omega_tr2.max())),
        "critical_sphere": float(np.argmax(np.maximum(omega_t2, omega_r2))),
        "max_overlap_m": overlap,
        "potential_contact_partners": float(partners),
    }
    return TimeStepEstimate(
        dt_crit_s=dt_crit, rayleigh_s=rayleigh, omega_max_rad_s=omega_max, detail=detail
    )
