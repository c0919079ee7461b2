"""Critical time step of a scenario (DESIGN.md): dt_crit = 2 / omega_max for velocity Verlet.

omega_max^2 is bounded (Gershgorin) by max_i (sum_walls k + 2 sum_partners k) / m_i, k being
each contact's or bond's largest stiffness (normal, tangential, axial, shear; Hertz: the tangent
stiffness S_n = 2 E* sqrt(R* delta) at the largest overlap the case expects; the tangential
stiffness counts as 3.5 k_t, see TANGENTIAL_ROTATIONAL), and by the rotational analogue for
bonds (bending and twisting stiffness over the moment of inertia).
One sphere on a wall gives 2 sqrt(m/k); two spheres 2 sqrt(m*/k). The Rayleigh time
pi R sqrt(rho/G) / (0.1631 nu + 0.8766) is reported beside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import InputError
from .scenario import Scenario

MAX_CONTACT_PARTNERS = 12
#: A tangential spring k_t couples translation and rotation: the contact-point displacement is
#: u_i - u_j + R_i theta_i + R_j theta_j, so its mode has omega^2 = k_t (1/m_i + 1/m_j +
#: R_i^2/I_i + R_j^2/I_j) = 3.5 k_t / m* for solid spheres (I = 2/5 m R^2). The tangential
#: stiffness therefore enters the bound as 3.5 k_t (only when friction > 0: at mu = 0 the
#: tangential force is capped at zero and has no stiffness).
TANGENTIAL_ROTATIONAL = 3.5


@dataclass(frozen=True)
class TimeStepEstimate:
    dt_crit_s: float
    rayleigh_s: float
    omega_max_rad_s: float
    limited_by: str


def effective_modulus(e1: float, nu1: float, e2: float, nu2: float) -> float:
    """E* = [(1 - nu1^2)/E1 + (1 - nu2^2)/E2]^-1; an infinite E contributes nothing."""
    inv = (1 - nu1**2) / e1 + (0.0 if math.isinf(e2) else (1 - nu2**2) / e2)
    return 1.0 / inv


def effective_shear_modulus(e1: float, nu1: float, e2: float, nu2: float) -> float:
    """G* = [(2 - nu1)/G1 + (2 - nu2)/G2]^-1 with G = E / (2 (1 + nu))."""
    g1 = e1 / (2 * (1 + nu1))
    inv = (2 - nu1) / g1
    if not math.isinf(e2):
        inv += (2 - nu2) / (e2 / (2 * (1 + nu2)))
    return 1.0 / inv


def _contact_stiffness(scenario: Scenario, sphere, other_material, other_radius, overlap):
    law = scenario.contact
    if law.normal_model == "hooke":
        k_n = float(law.normal_stiffness_N_m)
        return max(k_n, TANGENTIAL_ROTATIONAL * k_n if law.friction > 0.0 else 0.0)
    m1 = scenario.material(sphere.material)
    e_star = effective_modulus(m1.youngs_modulus_Pa, m1.poisson_ratio,
                               other_material.youngs_modulus_Pa, other_material.poisson_ratio)
    g_star = effective_shear_modulus(m1.youngs_modulus_Pa, m1.poisson_ratio,
                                     other_material.youngs_modulus_Pa,
                                     other_material.poisson_ratio)
    r_star = sphere.radius_m if math.isinf(other_radius) else (
        sphere.radius_m * other_radius / (sphere.radius_m + other_radius))
    a = math.sqrt(r_star * overlap)
    return max(2.0 * e_star * a, TANGENTIAL_ROTATIONAL * 8.0 * g_star * a
               if law.friction > 0.0 else 0.0)


def critical_time_step(scenario: Scenario) -> TimeStepEstimate:
    spheres = scenario.spheres
    r_min = min(s.radius_m for s in spheres)
    overlap = scenario.max_overlap_m or 0.01 * r_min
    bonded: dict[int, list[int]] = {s.id: [] for s in spheres}
    for b in scenario.bonds:
        bonded[b.i].append(b.j)
        bonded[b.j].append(b.i)
    omega2_max, limited_by = 0.0, ""
    classes = {(o.material, o.radius_m) for o in spheres}
    for s in spheres:
        if s.fixed:
            continue
        row = 0.0
        for w in scenario.walls:
            row += _contact_stiffness(scenario, s, scenario.material(w.material), math.inf,
                                      overlap)
        # The stiffest possible partners, by class of (material, radius): linear in N.
        n_partners = min(len(spheres) - 1, MAX_CONTACT_PARTNERS)
        if n_partners:
            k_best = max(_contact_stiffness(scenario, s, scenario.material(m), r, overlap)
                         for m, r in classes)
            row += 2.0 * n_partners * k_best
        rot = 0.0
        if scenario.bonds:
            bm = scenario.bond_material
            for j in bonded[s.id]:
                o = scenario.sphere(j)
                length = math.dist(s.position_m, o.position_m)
                rb = bm.radius_ratio * min(s.radius_m, o.radius_m)
                area, inertia = math.pi * rb**2, math.pi * rb**4 / 4
                k_axial = bm.youngs_modulus_Pa * area / length
                k_shear = bm.shear_modulus_Pa * area / length
                # shear at the bond midpoint couples to rotation like a tangential contact
                lever = 1.0 + (length / 2) ** 2 * s.mass_kg / s.inertia_kg_m2
                row += 2.0 * max(k_axial, lever * k_shear)
                k_bend = bm.youngs_modulus_Pa * inertia / length
                k_twist = bm.shear_modulus_Pa * 2 * inertia / length
                rot += 2.0 * max(k_bend, k_twist)
        for omega2, what in ((row / s.mass_kg, f"translation of sphere {s.id}"),
                             (rot / s.inertia_kg_m2, f"rotation of sphere {s.id}")):
            if omega2 > omega2_max:
                omega2_max, limited_by = omega2, what
    rayleigh = min(
        math.pi * s.radius_m * math.sqrt(s.density_kg_m3 / scenario.material(s.material)
                                         .shear_modulus_Pa)
        / (0.1631 * scenario.material(s.material).poisson_ratio + 0.8766)
        for s in spheres)
    if omega2_max == 0.0:
        return TimeStepEstimate(math.inf, rayleigh, 0.0, "no stiffness")
    omega = math.sqrt(omega2_max)
    return TimeStepEstimate(2.0 / omega, rayleigh, omega, limited_by)


def check_time_step(scenario: Scenario) -> TimeStepEstimate:
    """Refuse a time step above the critical one unless the scenario says ``force_dt``."""
    est = critical_time_step(scenario)
    if scenario.dt_s > est.dt_crit_s and not scenario.force_dt:
        raise InputError("dt_s", scenario.dt_s,
                         f"at most the critical time step dt_crit = {est.dt_crit_s:.6g} s "
                         f"(limited by {est.limited_by})",
                         "set force_dt=true to run above it anyway")
    return est
