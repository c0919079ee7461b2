"""Parallel bonds (Potyondy & Cundall 2004; lecture "Cohesion";
docs/theory.md#potyondy-and-cundall-parallel-bond).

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
whose cantilever has the exact discrete deflection of docs/theory.md#bonded-chain-as-a-cantilever.
The stored shear force and
bending moment are carried into the current frame each step (minimal rotation of the bond axis
plus the pair's mean spin about it, :func:`own_solver.geometry.rotate_with_contact`), which keeps
the bond correct for moderate rotations.

Failure (brittle, checked every step): σ = F_n/A + |M_b| R̄/I >= σ_c or τ = |F_s|/A + |M_t| R̄/J
>= τ_c. A broken bond transmits nothing from that step on, its stored energy is booked as lost,
and the pair becomes an ordinary frictional contact (an intact bond excludes the contact).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .elementwise import select
from .geometry import (
    add,
    columns,
    cross,
    dot,
    norm,
    rotate_with_contact,
    rows,
    scale,
    sphere_pair,
    subtract,
    tangential_part,
)
from .materials import shear_modulus


class BondConstants(NamedTuple):
    """Per-bond constants, from :class:`own_solver.Bonds` and the initial positions (arrays
    over the bonds; the compiled path takes one bond's floats)."""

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
    """A = π R̄², I = π R̄⁴/4, J = π R̄⁴/2 of a bond of radius R̄ (a circular beam section)."""
    area = np.pi * bond_radius**2
    inertia = np.pi * bond_radius**4 / 4.0
    return area, inertia, 2.0 * inertia


def bond_stiffnesses(youngs_modulus, poisson_ratio, bond_radius, length):
    """(axial E A/L, shear G A/L, twisting G J/L, bending E I/L) of a bond of radius R̄ and
    length L (N/m, N/m, N m/rad, N m/rad), G = E/(2(1+ν))."""
    area, inertia, polar = section_properties(bond_radius)
    shear = shear_modulus(youngs_modulus, poisson_ratio)
    return (youngs_modulus * area / length, shear * area / length, shear * polar / length,
            youngs_modulus * inertia / length)


def bond_constants(bonds, position) -> BondConstants:
    """Section, stiffnesses and strengths; L_b = initial centre distance."""
    length = norm(columns(position[bonds.j] - position[bonds.i]))
    area, inertia, polar = section_properties(bonds.radius_m)
    axial, shear, twisting, bending = bond_stiffnesses(bonds.youngs_modulus_Pa,
                                                       bonds.poisson_ratio, bonds.radius_m,
                                                       length)
    return BondConstants(
        i=bonds.i,
        j=bonds.j,
        length_m=length,
        radius_m=bonds.radius_m,
        area_m2=area,
        inertia_m4=inertia,
        polar_m4=polar,
        axial_stiffness_N_m=axial,
        shear_stiffness_N_m=shear,
        twisting_stiffness_N_m=twisting,
        bending_stiffness_N_m=bending,
        tensile_strength_Pa=bonds.tensile_strength_Pa,
        shear_strength_Pa=bonds.shear_strength_Pa,
    )


def initial_bond_state(constants: BondConstants, position) -> BondState:
    """Unloaded, intact bonds."""
    count = constants.i.shape[0]
    separation = position[constants.j] - position[constants.i]
    return BondState(
        intact=np.ones(count, dtype=bool),
        normal=separation / norm(columns(separation))[:, None],
        shear_force=np.zeros((count, 3)),
        twisting_moment=np.zeros(count),
        bending_moment=np.zeros((count, 3)),
    )


def bond_stresses(normal_force, shear_force, twisting_moment, bending_moment, bond):
    """Peripheral stresses σ = F_n/A + |M_b| R̄/I (tension positive), τ = |F_s|/A + |M_t| R̄/J
    (``shear_force`` |F_s| and ``bending_moment`` |M_b| magnitudes)."""
    sigma = normal_force / bond.area_m2 + bending_moment * bond.radius_m / bond.inertia_m4
    tau = (shear_force / bond.area_m2
           + np.abs(twisting_moment) * bond.radius_m / bond.polar_m4)
    return sigma, tau


class BondResponse(NamedTuple):
    breaks: object  # the bond fails at this step (then every load below is zero)
    normal: tuple  # the bond axis now, from i to j
    shear_force: tuple  # on j, stored
    twisting_moment: object  # on j, stored
    bending_moment: tuple  # on j, stored
    normal_force: object  # tension positive
    shear_magnitude: object
    bending_magnitude: object
    sigma: object  # before the failure test: the stresses that broke it
    tau: object
    elastic_energy: object  # stored before the failure test (lost if it breaks)
    force_on_j: tuple  # −force_on_j acts on i
    torque_on_i: tuple
    torque_on_j: tuple


def bond_response(bond, separation, velocity_i, spin_i, velocity_j, spin_j, previous_normal,
                  previous_shear, previous_twisting, previous_bending, dt) -> BondResponse:
    """One step of one intact bond (elementwise: floats, or arrays over the bonds), the model of
    the module docstring. ``separation`` x_j − x_i now; velocities and spins the half-step ones
    that moved the spheres over this step, so the accumulated shear displacement equals the
    actual relative displacement; ``previous_*`` the stored axis and loads."""
    normal, distance, _ = sphere_pair(separation, 0.0, 0.0)
    # the increments belong to the middle of the step, where the half-step velocities are
    # exact: the pair's mid-step axis (the drift is linear, x(t − dt/2) = x − v dt/2); using the
    # end-of-step axis instead would make the work of a turning bond first-order wrong in dt
    approach = subtract(velocity_j, velocity_i)
    normal_mid, distance_mid, _ = sphere_pair(subtract(separation, scale(approach, 0.5 * dt)),
                                              0.0, 0.0)
    mean_spin = add(spin_i, spin_j)
    twist = 0.5 * dot(mean_spin, normal_mid) * dt
    shear = rotate_with_contact(previous_shear, previous_normal, normal, twist)
    bending = rotate_with_contact(previous_bending, previous_normal, normal, twist)

    relative_velocity = subtract(approach, cross(scale(mean_spin, 0.5 * distance_mid),
                                                 normal_mid))
    rotation_increment = scale(subtract(spin_j, spin_i), dt)
    twist_increment = dot(rotation_increment, normal_mid)
    # carried from the mid-step frame into the current one, like the stored values
    shear_increment = rotate_with_contact(
        scale(tangential_part(relative_velocity, normal_mid), dt), normal_mid, normal,
        0.5 * twist)
    bending_increment = rotate_with_contact(
        tangential_part(rotation_increment, normal_mid), normal_mid, normal, 0.5 * twist)

    shear = subtract(shear, scale(shear_increment, bond.shear_stiffness_N_m))
    twisting = previous_twisting - bond.twisting_stiffness_N_m * twist_increment
    bending = subtract(bending, scale(bending_increment, bond.bending_stiffness_N_m))
    normal_force = bond.axial_stiffness_N_m * (distance - bond.length_m)

    shear_magnitude, bending_magnitude = norm(shear), norm(bending)
    sigma, tau = bond_stresses(normal_force, shear_magnitude, twisting, bending_magnitude, bond)
    breaks = (sigma >= bond.tensile_strength_Pa) | (tau >= bond.shear_strength_Pa)
    energy = 0.5 * (
        normal_force**2 / bond.axial_stiffness_N_m
        + shear_magnitude**2 / bond.shear_stiffness_N_m
        + twisting**2 / bond.twisting_stiffness_N_m
        + bending_magnitude**2 / bond.bending_stiffness_N_m
    )
    keep = select(breaks, 0.0, 1.0)
    shear, bending, twisting = scale(shear, keep), scale(bending, keep), twisting * keep
    normal_force = normal_force * keep
    force_on_j = add(scale(normal, -normal_force), shear)
    moment_on_j = add(scale(normal, twisting), bending)
    shear_torque = scale(cross(scale(normal, 0.5 * distance), shear), -1.0)
    return BondResponse(breaks, normal, shear, twisting, bending, normal_force,
                        shear_magnitude * keep, bending_magnitude * keep, sigma * keep,
                        tau * keep, energy, force_on_j, subtract(shear_torque, moment_on_j),
                        add(shear_torque, moment_on_j))


def bond_forces(constants: BondConstants, state: BondState, position, velocity, spin, dt):
    """Advance every intact bond by one step and evaluate it (:func:`bond_response` on the
    columns of the intact bonds); returns (BondState, BondForces)."""
    count = constants.i.shape[0]
    live = np.flatnonzero(state.intact)
    i, j = constants.i[live], constants.j[live]
    bond = BondConstants(*(field[live] for field in constants))
    r = bond_response(bond, columns(position[j] - position[i]), columns(velocity[i]),
                      columns(spin[i]), columns(velocity[j]), columns(spin[j]),
                      columns(state.normal[live]), columns(state.shear_force[live]),
                      state.twisting_moment[live], columns(state.bending_moment[live]), dt)

    def full(values):
        values = rows(values) if isinstance(values, tuple) else values
        out = np.zeros((count,) + values.shape[1:])
        out[live] = values
        return out

    intact = state.intact.copy()
    intact[live] = ~r.breaks
    new_state = BondState(
        intact=intact,
        normal=np.where(intact[:, None], full(r.normal), state.normal),
        shear_force=full(r.shear_force),
        twisting_moment=full(r.twisting_moment),
        bending_moment=full(r.bending_moment),
    )
    forces = BondForces(
        force_on_j=full(r.force_on_j),
        torque_on_i=full(r.torque_on_i),
        torque_on_j=full(r.torque_on_j),
        normal_force_N=full(r.normal_force),
        shear_force_N=full(r.shear_magnitude),
        twisting_moment_N_m=full(r.twisting_moment),
        bending_moment_N_m=full(r.bending_magnitude),
        sigma_Pa=full(r.sigma),
        tau_Pa=full(r.tau),
        elastic_energy_J=float(np.sum(np.where(r.breaks, 0.0, r.elastic_energy))),
        breakage_loss_J=float(np.sum(np.where(r.breaks, r.elastic_energy, 0.0))),
    )
    return new_state, forces
