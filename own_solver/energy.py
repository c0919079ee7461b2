"""The energy ledger: what the system has, what it lost and what it was given.

    kinetic + rotational + potential + elastic + dissipated = E(0) + external work + balance error

* kinetic ½ Σ m v², rotational ½ Σ I ω² (inertial, i.e. density-scaled, masses: those are the
  masses the integrator moves); gravitational potential −Σ m g·x (true masses, the origin is the
  zero); elastic: normal, tangential, rolling, bond and liquid-bridge energy stored now.
* dissipated, accumulated: contact dashpots (normal, and tangential while sticking; power
  integrated by the trapezoidal rule, as velocity Verlet integrates work), friction (a sliding
  contact's dashpot share of the capped force, plus the work done on the tangential spring minus
  what it stores, :func:`own_solver.tangential.coulomb_spring`, plus what a shrinking or deleted
  spring loses), rolling slip (the same for the rolling spring),
  global damping, the energy stored in bonds when they break (less the elastic energy of a
  contact the broken bond uncovers between overlapping spheres) and in bridges when they rupture.
* external work of the applied loads, ∫ F·v dt (trapezoidal rule).

The balance error then measures the integration error alone (O(dt²)), plus one-step O(dt)
errors where a force jumps: a bridge forming or rupturing, a bond breaking.
"""

from __future__ import annotations

import numpy as np

ELASTIC_TERMS = ("normal", "tangential", "rolling", "bond", "capillary")
DISSIPATED_TERMS = (
    "contact_damping",
    "friction",
    "rolling",
    "global_damping",
    "bond_breakage",
    "capillary",
)


def kinetic_energy(mass, velocity) -> float:
    """½ Σ m |v|²."""
    return 0.5 * float((mass * np.einsum("ij,ij->i", velocity, velocity)).sum())


def rotational_energy(inertia, spin) -> float:
    """½ Σ I |ω|² (spheres: isotropic inertia)."""
    return 0.5 * float((inertia * np.einsum("ij,ij->i", spin, spin)).sum())


def potential_energy(mass, gravity, position) -> float:
    """−Σ m g·x, zero at the origin."""
    return -float((mass * (position @ gravity)).sum())


def trapezoid(previous_power: float, power: float, dt: float) -> float:
    """∫ P dt over one step, ½ (P(t) + P(t + dt)) dt."""
    return 0.5 * (previous_power + power) * dt
