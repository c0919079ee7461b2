"""Parallel bonds (Potyondy & Cundall 2004; lecture "Cohesion"; physics.md §5.1–5.2).

A bond between spheres i and j is a short elastic beam of radius R̄ and length L_b (the initial
centre distance) with section A = πR̄², I = πR̄⁴/4, J = πR̄⁴/2 and stiffnesses per unit area
k̄_n = E_b/L_b, k̄_s = G_b/L_b (G_b = E_b/(2(1+ν_b))). It carries

* normal force   F_n = k̄_n A (d − L_b)        (total; tension positive)
* shear force    ΔF_s = −k̄_s A Δu_s           (on j; incremental)
* twisting       ΔM_t = −k̄_s J Δθ_n
* bending        ΔM_b = −k̄_n I Δθ_s

with the relative motion taken at the bond midpoint: Δu_s is the tangent part of
(v_j − v_i − (d/2)(ω_i + ω_j) × n) dt, i.e. s = u_j − u_i − (L_b/2)(θ_i + θ_j) × n, and
Δθ = (ω_j − ω_i) dt split into its normal (twist) and tangent (bending) parts. The increments
are taken in the pair's mid-step frame (second order in dt for a turning bond) and carried into
the current frame with the stored values. This is the model
whose cantilever has the exact discrete deflection of physics.md §5.2. The stored shear force and
bending moment are carried into the current frame each step (minimal rotation of the bond axis
plus the pair's mean spin about it, :func:`own_solver.geometry.rotate_with_contact`), which keeps
the bond correct for moderate rotations.

Failure (brittle, checked every step): σ = F_n/A + |M_b| R̄/I >= σ_c or τ = |F_s|/A + |M_t| R̄/J
>= τ_c. A broken bond transmits nothing from that step on, its stored energy is booked as lost,
and the pair becomes an ordinary frictional contact (an intact bond excludes the contact).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import cross, dot, norm, rotate_with_contact, tangential_part
from .materials import shear_modulus


@dataclass(frozen=True)
class BondConstants:
    """Per-bond constants, from :class:`own_solver.Bonds` and the initial positions."""

    i: np.ndarray
    j: np.ndarray
    length_m: np.ndarray
    radius_m: np.ndarray
    area_m2: np.ndarray
    inertia_m4: np.ndarray
    polar_m4: np.ndarray
    axial_stiffness_N_m: np.ndarray  # k̄_n A = E A/L
    shear_stiffness_N_m: np.ndarray  # k̄_s A = G A/L
    twisting_stiffness_N_m: np.ndarray  # k̄_s J = G J/L (N m/rad)
    bending_stiffness_N_m: np.ndarray  # k̄_n I = E I/L (N m/rad)
    tensile_strength_Pa: np.ndarray
    shear_strength_Pa: np.ndarray


@dataclass(frozen=True)
class BondState:
    """What a bond remembers between steps (moments and shear force act on sphere j)."""

    intact: np.ndarray  # (B,) bool
    normal: np.ndarray  # (B, 3) bond axis at the last step, from i to j
    shear_force: np.ndarray  # (B, 3) N
    twisting_moment: np.ndarray  # (B,)   N m, about the axis
    bending_moment: np.ndarray  # (B, 3) N m, in the tangent plane


@dataclass(frozen=True)
class BondForces:
    """One evaluation of every bond: what they do to the spheres, and the table values."""

    force_on_j: np.ndarray  # (B, 3), −force_on_j acts on i (zero for broken bonds)
    torque_on_i: np.ndarray  # (B, 3)
    torque_on_j: np.ndarray  # (B, 3)
    normal_force_N: np.ndarray  # (B,) tension positive
    shear_force_N: np.ndarray  # (B,) |F_s|
    twisting_moment_N_m: np.ndarray
    bending_moment_N_m: np.ndarray  # |M_b|
    sigma_Pa: np.ndarray
    tau_Pa: np.ndarray
    elastic_energy_J: float
    breakage_loss_J: float


def section_properties(bond_radius):
    """A = π R̄², I = π R̄⁴/4, J = π R̄⁴/2."""
    area = np.pi * bond_radius**2
    inertia = np.pi * bond_radius**4 / 4.0
    return area, inertia, 2.0 * inertia


def bond_constants(bonds, position) -> BondConstants:
    """Section, stiffnesses and strengths; L_b = initial centre distance."""
    length = norm(position[bonds.j] - position[bonds.i])
    area, inertia, polar = section_properties(bonds.radius_m)
    shear = shear_modulus(bonds.youngs_modulus_Pa, bonds.poisson_ratio)
    return BondConstants(
        i=bonds.i,
        j=bonds.j,
        length_m=length,
        radius_m=bonds.radius_m,
        area_m2=area,
        inertia_m4=inertia,
        polar_m4=polar,
        axial_stiffness_N_m=bonds.youngs_modulus_Pa * area / length,
        shear_stiffness_N_m=shear * area / length,
        twisting_stiffness_N_m=shear * polar / length,
        bending_stiffness_N_m=bonds.youngs_modulus_Pa * inertia / length,
        tensile_strength_Pa=bonds.tensile_strength_Pa,
        shear_strength_Pa=bonds.shear_strength_Pa,
    )


def initial_bond_state(constants: BondConstants, position) -> BondState:
    """Unloaded, intact bonds."""
    count = constants.i.shape[0]
    separation = position[constants.j] - position[constants.i]
    return BondState(
        intact=np.ones(count, dtype=bool),
        normal=separation / norm(separation)[:, None],
        shear_force=np.zeros((count, 3)),
        twisting_moment=np.zeros(count),
        bending_moment=np.zeros((count, 3)),
    )


def bond_stresses(
    normal_force, shear_force, twisting_moment, bending_moment, constants: BondConstants, live
):
    """Peripheral stresses σ = F_n/A + |M_b| R̄/I (tension positive), τ = |F_s|/A + |M_t| R̄/J."""
    radius = constants.radius_m[live]
    sigma = (
        normal_force / constants.area_m2[live]
        + bending_moment * radius / constants.inertia_m4[live]
    )
    tau = (
        shear_force / constants.area_m2[live]
        + np.abs(twisting_moment) * radius / constants.polar_m4[live]
    )
    return sigma, tau


def bond_forces(constants: BondConstants, state: BondState, position, velocity, spin, dt):
    """Advance every intact bond by one step and evaluate it; returns (BondState, BondForces).

    ``velocity`` and ``spin`` are the half-step values that moved the spheres over this step, so
    the accumulated shear displacement equals the actual relative displacement.
    """
    count = constants.i.shape[0]
    live = np.flatnonzero(state.intact)
    i, j = constants.i[live], constants.j[live]
    separation = position[j] - position[i]
    distance = norm(separation)
    normal = separation / distance[:, None]

    # the increments belong to the middle of the step, where the half-step velocities are
    # exact: the pair's mid-step axis (the drift is linear, x(t − dt/2) = x − v dt/2); using the
    # end-of-step axis instead would make the work of a turning bond first-order wrong in dt
    separation_mid = separation - 0.5 * dt * (velocity[j] - velocity[i])
    distance_mid = norm(separation_mid)
    normal_mid = separation_mid / distance_mid[:, None]
    twist = 0.5 * dot(spin[i] + spin[j], normal_mid) * dt
    shear = rotate_with_contact(state.shear_force[live], state.normal[live], normal, twist)
    bending = rotate_with_contact(state.bending_moment[live], state.normal[live], normal, twist)

    relative_velocity = (
        velocity[j]
        - velocity[i]
        - cross(0.5 * distance_mid[:, None] * (spin[i] + spin[j]), normal_mid)
    )
    rotation_increment = (spin[j] - spin[i]) * dt
    twist_increment = dot(rotation_increment, normal_mid)
    # carried from the mid-step frame into the current one, like the stored values
    shear_increment = rotate_with_contact(
        tangential_part(relative_velocity, normal_mid) * dt, normal_mid, normal, 0.5 * twist
    )
    bending_increment = rotate_with_contact(
        rotation_increment - twist_increment[:, None] * normal_mid, normal_mid, normal, 0.5 * twist
    )
    half = 0.5 * distance

    shear = shear - constants.shear_stiffness_N_m[live, None] * shear_increment
    twisting = (
        state.twisting_moment[live] - constants.twisting_stiffness_N_m[live] * twist_increment
    )
    bending = bending - constants.bending_stiffness_N_m[live, None] * bending_increment
    normal_force = constants.axial_stiffness_N_m[live] * (distance - constants.length_m[live])

    shear_magnitude, bending_magnitude = norm(shear), norm(bending)
    sigma, tau = bond_stresses(
        normal_force, shear_magnitude, twisting, bending_magnitude, constants, live
    )
    breaks = (sigma >= constants.tensile_strength_Pa[live]) | (
        tau >= constants.shear_strength_Pa[live]
    )
    energy = 0.5 * (
        normal_force**2 / constants.axial_stiffness_N_m[live]
        + shear_magnitude**2 / constants.shear_stiffness_N_m[live]
        + twisting**2 / constants.twisting_stiffness_N_m[live]
        + bending_magnitude**2 / constants.bending_stiffness_N_m[live]
    )

    keep = (~breaks).astype(np.float64)
    shear, bending, twisting = shear * keep[:, None], bending * keep[:, None], twisting * keep
    normal_force = normal_force * keep
    force_on_j = -normal_force[:, None] * normal + shear
    moment_on_j = twisting[:, None] * normal + bending
    shear_torque = -cross(half[:, None] * normal, shear)

    def full(values, shape=()):
        out = np.zeros((count,) + shape)
        out[live] = values
        return out

    intact = state.intact.copy()
    intact[live] = ~breaks
    new_state = BondState(
        intact=intact,
        normal=np.where(intact[:, None], full(normal, (3,)), state.normal),
        shear_force=full(shear, (3,)),
        twisting_moment=full(twisting),
        bending_moment=full(bending, (3,)),
    )
    forces = BondForces(
        force_on_j=full(force_on_j, (3,)),
        torque_on_i=full(shear_torque - moment_on_j, (3,)),
        torque_on_j=full(shear_torque + moment_on_j, (3,)),
        normal_force_N=full(normal_force),
        shear_force_N=full(shear_magnitude * keep),
        twisting_moment_N_m=full(twisting),
        bending_moment_N_m=full(bending_magnitude * keep),
        sigma_Pa=full(sigma * keep),
        tau_Pa=full(tau * keep),
        elastic_energy_J=float((energy * keep).sum()),
        breakage_loss_J=float(energy[breaks].sum()),
    )
    return new_state, forces
