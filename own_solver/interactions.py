"""One force evaluation: every contact, liquid bridge and bond, summed onto the spheres.

A pure function of the state and the history (:func:`evaluate`), vectorised over contacts and
bonds; it returns the forces and torques, the new history, the values for the tables, and the
energy terms of the ledger. Per-contact history lives in flat arrays keyed by the pair key of
:mod:`own_solver.neighbours` and is matched to this step's contacts by binary search.

Velocities: the half-step velocity v(t − dt/2) that moved the positions over this step
(:mod:`own_solver.integrator`). Springs are loaded with it, so their accumulated displacement is
the actual one, and the dashpots are evaluated with it, as in LIGGGHTS, LAMMPS and YADE (the
stability limit of that choice is :func:`own_solver.integrator.stable_time_step`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from . import capillary as bridge_law
from .bonds import BondForces, BondState, bond_forces
from .damping import hertz_damping_coefficient, hooke_damping_coefficient
from .geometry import (
    cross,
    dot,
    norm,
    rotate_with_contact,
    sphere_pair_geometry,
    sphere_wall_geometry,
    tangential_part,
)
from .materials import effective_mass, effective_modulus, effective_radius
from .neighbours import NeighbourList, match_keys
from .normal import (
    dashpot_onset_weight,
    hertz_energy,
    hertz_force,
    hertz_tangent_stiffness,
    hooke_energy,
    hooke_force,
    normal_contact_force,
)
from .rolling import rolling_moment_cap, rolling_stiffness
from .system import System
from .tangential import coulomb_spring, mindlin_stiffness, rescale_on_shrinking, spring_energy


@dataclass(frozen=True)
class ContactHistory:
    """What each live interaction remembers, sorted by ``key``. An entry exists while the bodies
    touch or a liquid bridge joins them; springs are zero when they do not touch."""

    key: np.ndarray  # (M,) int64
    normal: np.ndarray  # (M, 3) contact normal at the last step
    tangential_force: np.ndarray  # (M, 3) spring force on the partner
    tangential_stiffness: np.ndarray  # (M,) k_t at the last step
    rolling_moment: np.ndarray  # (M, 3) rolling moment on sphere i
    touching: np.ndarray  # (M,) bool, the bodies overlap
    bridge: np.ndarray  # (M,) bool, a liquid bridge exists
    tangential_energy: np.ndarray  # (M,) stored in the tangential spring
    rolling_energy: np.ndarray  # (M,) stored in the rolling spring
    bridge_energy: np.ndarray  # (M,) stored in the bridge


def empty_history() -> ContactHistory:
    zero, zero3 = np.zeros(0), np.zeros((0, 3))
    return ContactHistory(
        key=np.zeros(0, dtype=np.int64),
        normal=zero3,
        tangential_force=zero3,
        tangential_stiffness=zero,
        rolling_moment=zero3,
        touching=np.zeros(0, dtype=bool),
        bridge=np.zeros(0, dtype=bool),
        tangential_energy=zero,
        rolling_energy=zero,
        bridge_energy=zero,
    )


@dataclass(frozen=True)
class Evaluation:
    force: np.ndarray  # (N, 3) contact + bond + capillary force (integrated, onset-weighted)
    torque: np.ndarray  # (N, 3)
    history: ContactHistory
    bond_state: BondState | None
    bond_forces: BondForces | None
    # contacts table (one row per live interaction)
    contact_i: np.ndarray
    contact_partner: np.ndarray  # body index: < N sphere, N + k wall k
    overlap: np.ndarray  # negative: gap of a bridge
    normal_force: np.ndarray  # contact + capillary, repulsive positive
    tangential_force: np.ndarray  # |f_t|
    capillary_force: np.ndarray  # the capillary part of normal_force (<= 0)
    # ledger terms
    elastic: dict  # J, stored now
    dashpots: dict  # name -> (force, torque) (N, 3) of the dashpots, for the dissipated power
    loss: dict  # J, lost in this step
    revealed: float  # J, elastic energy of contacts a breaking bond uncovered
    # the force at this instant as the tables report it: dashpots without the onset weight
    # (k δ + c δ̇, as LIGGGHTS, LAMMPS and YADE report it; see normal_forces)
    reported_force: np.ndarray | None = None  # (N, 3)


def sum_per_sphere(index, values, n):
    """Σ of per-contact (M, 3) values onto spheres (np.bincount: sorted segment sums, exact
    order, no np.add.at)."""
    out = np.empty((n, 3))
    for axis in range(3):
        out[:, axis] = np.bincount(index, weights=values[:, axis], minlength=n)
    return out


def _rows(array, index, found, fill=0.0):
    """History values for this step's contacts (``fill`` for new ones)."""
    if array.shape[0] == 0:
        return np.full((index.shape[0],) + array.shape[1:], fill)
    picked = array[index]
    mask = found if picked.ndim == 1 else found[:, None]
    return np.where(mask, picked, fill)


@dataclass(frozen=True)
class Contacts:
    """The contact part of one evaluation (before the bonds are added)."""

    force: np.ndarray
    torque: np.ndarray
    history: ContactHistory
    i: np.ndarray
    partner: np.ndarray
    overlap: np.ndarray
    normal_force: np.ndarray
    tangential_force: np.ndarray
    capillary_force: np.ndarray
    elastic: dict
    dashpots: dict
    loss: dict
    revealed: float = 0.0
    reported_force: np.ndarray | None = None  # (N, 3), see Evaluation


@dataclass(frozen=True)
class Pairs:
    """This step's interacting pairs (touching or bridged) and what every law needs of them."""

    i: np.ndarray  # sphere
    partner: np.ndarray  # body: sphere < N, wall N + k
    key: np.ndarray
    normal: np.ndarray  # from i to the partner
    gap: np.ndarray  # −overlap
    overlap: np.ndarray  # δ > 0 touching, else 0
    touching: np.ndarray
    bridged: np.ndarray
    index: np.ndarray  # row in the previous history ...
    found: np.ndarray  # ... if there is one
    radius: np.ndarray  # R*
    mass: np.ndarray  # m*
    modulus: np.ndarray  # E*
    shear: np.ndarray  # G*
    lever_i: np.ndarray  # contact point from the centres
    lever_p: np.ndarray
    relative: np.ndarray  # contact-point velocity of p relative to i (half step)
    approach_rate: np.ndarray  # δ̇ = −v_rel·n
    rolling_half: np.ndarray  # ω_i − ω_p (half step)
    twist: np.ndarray  # the pair's mean spin about n over the step, ½(ω_i + ω_p)·n dt


def _no_contacts(n: int, history: ContactHistory) -> Contacts:
    """No pair interacts (a shortcut: spheres in flight, or bonded chains, cost little)."""
    empty_i, empty = np.zeros(0, dtype=np.int64), np.zeros(0)
    return Contacts(
        force=np.zeros((n, 3)),
        torque=np.zeros((n, 3)),
        reported_force=np.zeros((n, 3)),
        history=empty_history(),
        i=empty_i,
        partner=empty_i,
        overlap=empty,
        normal_force=empty,
        tangential_force=empty,
        capillary_force=empty,
        elastic={"normal": 0.0, "tangential": 0.0, "rolling": 0.0, "capillary": 0.0},
        dashpots={name: (np.zeros((n, 3)), np.zeros((n, 3)))
                  for name in ("contact_damping", "friction")},
        # whatever the springs and bridges of the previous step stored is lost with them
        loss={
            "friction": float(history.tangential_energy.sum()),
            "rolling": float(history.rolling_energy.sum()),
            "capillary": float(history.bridge_energy.sum()),
        },
    )


def live_pairs(
    system: System,
    position,
    velocities,
    neighbours: NeighbourList,
    history: ContactHistory,
    bond_state: BondState | None,
    dt: float,
) -> Pairs | None:
    """The candidates that interact now: touching (δ > 0), or joined by a liquid bridge (formed
    at touch, alive until the gap reaches the rupture distance), and not held by an intact bond.
    None if there are none. ``velocities`` = (v, ω) at the half step."""
    n = system.n_spheres
    m = neighbours.pair_count
    pair_normal, _, pair_gap = sphere_pair_geometry(
        position, system.radius, neighbours.i[:m], neighbours.partner[:m]
    )
    wall = neighbours.partner[m:] - n
    wall_normal, _, wall_gap = sphere_wall_geometry(
        position, system.radius, neighbours.i[m:], system.wall_point[wall], system.wall_normal[wall]
    )
    gap_all = np.concatenate([pair_gap, wall_gap])
    previous, found_all = match_keys(history.key, neighbours.key)
    touching_all = gap_all < 0.0
    if system.capillary is not None:
        had_bridge = (
            found_all & history.bridge[previous]
            if history.key.size
            else np.zeros_like(touching_all)
        )
        bridged_all = (touching_all | had_bridge) & (gap_all < system.rupture_distance)
        live = touching_all | bridged_all
    else:
        bridged_all = np.zeros_like(touching_all)
        live = touching_all.copy()
    if system.bonds is not None:
        # an intact bond replaces the contact of its pair
        live[:m] &= ~np.isin(neighbours.key[:m], system.bond_keys[bond_state.intact])
    sel = np.flatnonzero(live)
    if sel.size == 0:
        return None

    i, p = neighbours.i[sel], neighbours.partner[sel]
    normal = np.concatenate([pair_normal, wall_normal])[sel]
    gap, touching = gap_all[sel], touching_all[sel]
    overlap = np.where(touching, -gap, 0.0)
    on_sphere = p < n
    # the contact point is the middle of the overlap: lever arms R_i − δ/2 and R_p − δ/2
    # (walls do not turn, so their lever is irrelevant: 0)
    lever_i = system.radius[i] - 0.5 * overlap
    lever_p = np.where(
        on_sphere, system.body_radius[np.where(on_sphere, p, 0)] - 0.5 * overlap, 0.0
    )
    zeros = np.zeros((system.n_walls, 3))
    v_half, w_half = (np.concatenate([v, zeros]) for v in velocities)

    def contact_point_velocity(v, w):
        """Velocity of p's surface relative to i's at the contact point."""
        return v[p] - v[i] - cross(lever_i[:, None] * w[i] + lever_p[:, None] * w[p], normal)

    relative = contact_point_velocity(v_half, w_half)
    return Pairs(
        i=i,
        partner=p,
        key=neighbours.key[sel],
        normal=normal,
        gap=gap,
        overlap=overlap,
        touching=touching,
        bridged=bridged_all[sel],
        index=previous[sel],
        found=found_all[sel],
        radius=effective_radius(system.body_inverse_radius[i], system.body_inverse_radius[p]),
        mass=effective_mass(
            system.body_inverse_mass[i],
            system.body_inverse_mass[p],
            system.body_true_inverse_mass[i],
            system.body_true_inverse_mass[p],
        ),
        modulus=effective_modulus(
            system.body_normal_compliance[i], system.body_normal_compliance[p]
        ),
        shear=effective_modulus(system.body_shear_compliance[i], system.body_shear_compliance[p]),
        lever_i=lever_i,
        lever_p=lever_p,
        relative=relative,
        approach_rate=-dot(relative, normal),
        rolling_half=w_half[i] - w_half[p],
        twist=0.5 * dot(w_half[i] + w_half[p], normal) * dt,
    )


class NormalForces(NamedTuple):
    force: np.ndarray  # F_n, repulsive positive, 0 when not touching (integrated: onset-weighted)
    elastic: np.ndarray  # its elastic part
    energy: np.ndarray
    onset: np.ndarray  # the dashpot weight, reused by the tangential dashpot
    reported: np.ndarray  # F_n = F_el + c_n δ̇ at this instant (weight 1), for the tables


def normal_forces(system: System, pairs: Pairs, dt: float) -> NormalForces:
    """Hooke or Hertz spring plus dashpot c_n δ̇, clamped at >= 0 unless the contact may pull.

    Two forces come out. ``force`` is what velocity Verlet integrates: its dashpot carries the
    onset weight of :func:`own_solver.normal.dashpot_onset_weight` on the step next to a surface
    crossing, so that the impulse of that step is exact. ``reported`` is the physical force at
    this instant, F_el + c_n δ̇ (weight 1), the value the tables show (LIGGGHTS, LAMMPS and YADE
    report that one; the weighted one is an impulse per dt, not a force at t)."""
    overlap, touching, rate = pairs.overlap, pairs.touching, pairs.approach_rate
    if system.normal_model == "hooke":
        elastic = hooke_force(system.normal_stiffness, overlap)
        energy = hooke_energy(system.normal_stiffness, overlap)
        # the dashpot jumps at touch: the step next to a crossing is weighted (see the function)
        onset = np.where(touching, dashpot_onset_weight(overlap, rate, dt, 0.0), 0.0)
        c_n = hooke_damping_coefficient(system.zeta, system.normal_stiffness, pairs.mass)
    else:
        elastic = hertz_force(pairs.modulus, pairs.radius, overlap)
        energy = hertz_energy(pairs.modulus, pairs.radius, overlap)
        # c_n ∝ δ^{1/4} rises steeply at touch: the step next to a crossing is weighted
        onset = np.where(touching, dashpot_onset_weight(overlap, rate, dt, 0.25), 0.0)
        stiffness = hertz_tangent_stiffness(pairs.modulus, pairs.radius, overlap)
        c_n = hertz_damping_coefficient(system.zeta, stiffness, pairs.mass)
    dashpot = c_n * onset * rate
    force = np.where(
        touching, normal_contact_force(elastic, dashpot, system.tension_at_separation), 0.0
    )
    reported = np.where(
        touching, normal_contact_force(elastic, c_n * rate, system.tension_at_separation), 0.0
    )
    return NormalForces(force, elastic, energy, onset, reported)


def tangential_stiffness(system: System, pairs: Pairs):
    """k_t: the given one, k_n for Hooke, or Mindlin 8G*√(R*δ) for Hertz (0 when not touching)."""
    if not np.isnan(system.tangential_stiffness):
        return np.where(pairs.touching, system.tangential_stiffness, 0.0)
    if system.normal_model == "hooke":
        return np.where(pairs.touching, system.normal_stiffness, 0.0)
    return mindlin_stiffness(pairs.shear, pairs.radius, pairs.overlap)


class SpringForces(NamedTuple):
    force: np.ndarray  # on the partner (tangential) or on i (rolling)
    spring: np.ndarray  # the spring's stored force or moment, for the history
    energy: np.ndarray
    sticking_dashpot: np.ndarray  # (M, 3) the dashpot's share of a sticking contact's force
    sliding_dashpot: np.ndarray  # (M, 3) its share of a sliding one's (friction dissipates it)
    loss: float  # slip, shrinking and deleted springs, this step
    reported: np.ndarray  # the force at this instant, dashpot without onset weight (tables)


def _carried(history_values, pairs: Pairs, history: ContactHistory):
    """A stored spring carried from the previous contact frame into the current one."""
    previous_normal = np.where(
        pairs.found[:, None], _rows(history.normal, pairs.index, pairs.found), pairs.normal
    )
    return rotate_with_contact(
        _rows(history_values, pairs.index, pairs.found), previous_normal, pairs.normal, pairs.twist
    )


def friction_forces(
    system: System,
    pairs: Pairs,
    history: ContactHistory,
    k_t,
    onset,
    pressing,
    reported_pressing,
    deleted,
    dt: float,
) -> SpringForces:
    """Incremental tangential spring + dashpot under the Coulomb cap μ f_n (tangential.py).

    ``reported`` is the same trial spring with the dashpot at weight 1 under the cap of the
    reported normal force (see :func:`normal_forces`); it does not load the spring."""
    previous_k_t = _rows(history.tangential_stiffness, pairs.index, pairs.found)
    carried, rescale_loss = rescale_on_shrinking(
        _carried(history.tangential_force, pairs, history), previous_k_t, k_t
    )
    tangential_velocity = tangential_part(pairs.relative, pairs.normal)
    if system.tangential_damping:
        law = (
            hooke_damping_coefficient
            if system.normal_model == "hooke"
            else hertz_damping_coefficient
        )
        unweighted = -law(system.zeta, k_t, pairs.mass)[:, None] * tangential_velocity
    else:
        unweighted = np.zeros_like(tangential_velocity)
    dashpot = onset[:, None] * unweighted
    increment = tangential_velocity * dt
    force, spring, dashpot, slipping, slip_loss = coulomb_spring(
        carried, k_t, increment, dashpot, system.friction * pressing
    )
    reported, _, _, _, _ = coulomb_spring(
        carried, k_t, increment, unweighted, system.friction * reported_pressing
    )
    keep = pairs.touching[:, None]
    force, spring = np.where(keep, force, 0.0), np.where(keep, spring, 0.0)
    reported = np.where(keep, reported, 0.0)
    # what the dashpot's share of a sliding contact's force dissipates is friction, not damping
    dashpot = np.where(keep, dashpot, 0.0)
    loss = np.where(pairs.touching, slip_loss + rescale_loss, 0.0).sum()
    return SpringForces(
        force,
        spring,
        np.where(pairs.touching, spring_energy(spring, k_t), 0.0),
        np.where(slipping[:, None], 0.0, dashpot),
        np.where(slipping[:, None], dashpot, 0.0),
        float(loss + history.tangential_energy[deleted].sum()),
        reported,
    )


def rolling_moments(
    system: System, pairs: Pairs, history: ContactHistory, k_t, pressing, deleted, dt: float
) -> SpringForces:
    """EPSD rolling spring k_r = k_t R*² under the cap μ_r R* f_n (rolling.py)."""
    k_r = rolling_stiffness(k_t, pairs.radius)
    previous_k_r = rolling_stiffness(
        _rows(history.tangential_stiffness, pairs.index, pairs.found), pairs.radius
    )
    carried, rescale_loss = rescale_on_shrinking(
        _carried(history.rolling_moment, pairs, history), previous_k_r, k_r
    )
    increment = tangential_part(pairs.rolling_half, pairs.normal) * dt
    moment, _, _, _, slip_loss = coulomb_spring(
        carried,
        k_r,
        increment,
        np.zeros_like(carried),
        rolling_moment_cap(system.rolling_friction, pairs.radius, pressing),
    )
    moment = np.where(pairs.touching[:, None], moment, 0.0)
    zero = np.zeros((pairs.i.size, 3))
    loss = np.where(pairs.touching, slip_loss + rescale_loss, 0.0).sum()
    return SpringForces(
        moment,
        moment,
        np.where(pairs.touching, spring_energy(moment, k_r), 0.0),
        zero,
        zero,
        float(loss + history.rolling_energy[deleted].sum()),
        moment,
    )


def bridge_forces(system: System, pairs: Pairs, history: ContactHistory):
    """Willett attraction of every bridged pair (capillary.py): (force, energy, loss)."""
    c = system.capillary
    arguments = (pairs.gap, pairs.radius, c.volume_m3, c.surface_tension_N_m, c.contact_angle_rad)
    force = np.where(pairs.bridged, bridge_law.willett_force(*arguments), 0.0)
    energy = np.where(pairs.bridged, bridge_law.bridge_energy(*arguments), 0.0)
    # a bridge that ruptured takes the energy it stored with it
    still_bridged = np.zeros(history.key.size, dtype=bool)
    still_bridged[pairs.index[pairs.found & pairs.bridged]] = True
    return force, energy, float(history.bridge_energy[~still_bridged].sum())


def contact_forces(
    system: System,
    position,
    velocities,
    neighbours: NeighbourList,
    history: ContactHistory,
    bond_state: BondState | None,
    dt: float,
) -> Contacts:
    """Every touching or bridged pair: normal, tangential, rolling and capillary forces."""
    n = system.n_spheres
    pairs = live_pairs(system, position, velocities, neighbours, history, bond_state, dt)
    if pairs is None:
        return _no_contacts(n, history)
    count = pairs.i.size
    normal = normal_forces(system, pairs, dt)
    pressing = np.maximum(normal.force, 0.0)

    none = SpringForces(
        np.zeros((count, 3)),
        np.zeros((count, 3)),
        np.zeros(count),
        np.zeros((count, 3)),
        np.zeros((count, 3)),
        0.0,
        np.zeros((count, 3)),
    )
    friction, rolling = none, none
    k_t = np.zeros(count)
    # springs of the previous step whose bodies no longer touch are deleted with their energy
    continued = np.zeros(history.key.size, dtype=bool)
    continued[pairs.index[pairs.found & pairs.touching]] = True
    if system.friction > 0.0 or system.rolling_friction > 0.0:
        k_t = tangential_stiffness(system, pairs)
    if system.friction > 0.0:
        friction = friction_forces(
            system,
            pairs,
            history,
            k_t,
            normal.onset,
            pressing,
            np.maximum(normal.reported, 0.0),
            ~continued,
            dt,
        )
    if system.rolling_friction > 0.0:
        rolling = rolling_moments(system, pairs, history, k_t, pressing, ~continued, dt)
    capillary, bridge_energy, capillary_loss = np.zeros(count), np.zeros(count), 0.0
    if system.capillary is not None:
        capillary, bridge_energy, capillary_loss = bridge_forces(system, pairs, history)

    # ------------------------------------------------ forces and torques on the spheres
    on_sphere = pairs.partner < n
    unit = pairs.normal
    force_on_p = (normal.force - capillary)[:, None] * unit + friction.force
    torque_on_i = -cross(pairs.lever_i[:, None] * unit, friction.force) + rolling.force
    torque_on_p = -cross(pairs.lever_p[:, None] * unit, friction.force) - rolling.force
    i, partner = pairs.i, pairs.partner[on_sphere]
    force = sum_per_sphere(partner, force_on_p[on_sphere], n) - sum_per_sphere(i, force_on_p, n)
    torque = sum_per_sphere(i, torque_on_i, n) + sum_per_sphere(partner, torque_on_p[on_sphere], n)
    reported_on_p = (normal.reported - capillary)[:, None] * unit + friction.reported
    reported_force = sum_per_sphere(partner, reported_on_p[on_sphere], n) - sum_per_sphere(
        i, reported_on_p, n
    )

    revealed = 0.0
    if system.bonds is not None:
        # a bond that breaks between overlapping spheres uncovers a contact that starts with that
        # overlap: its elastic energy appears at once (booked against the breakage)
        new = pairs.touching & ~(
            pairs.found & _rows(history.touching, pairs.index, pairs.found, False)
        )
        if np.any(new):
            uncovered = new & np.isin(pairs.key, system.bond_keys[~bond_state.intact])
            revealed = float(normal.energy[uncovered].sum())

    new_history = ContactHistory(
        key=pairs.key,
        normal=unit,
        tangential_force=friction.spring,
        tangential_stiffness=k_t,
        rolling_moment=rolling.spring,
        touching=pairs.touching,
        bridge=pairs.bridged,
        tangential_energy=friction.energy,
        rolling_energy=rolling.energy,
        bridge_energy=bridge_energy,
    )
    return Contacts(
        force=force,
        torque=torque,
        history=new_history,
        i=i,
        partner=pairs.partner,
        overlap=-pairs.gap,
        normal_force=normal.reported - capillary,
        tangential_force=norm(friction.reported),
        capillary_force=-capillary,
        elastic={
            "normal": float(normal.energy.sum()),
            "tangential": float(friction.energy.sum()),
            "rolling": float(rolling.energy.sum()),
            "capillary": float(bridge_energy.sum()),
        },
        dashpots={
            "contact_damping": _on_spheres(
                pairs, (normal.force - normal.elastic)[:, None] * unit, friction.sticking_dashpot,
                n),
            "friction": _on_spheres(pairs, 0.0, friction.sliding_dashpot, n),
        },
        loss={"friction": friction.loss, "rolling": rolling.loss, "capillary": capillary_loss},
        revealed=revealed,
        reported_force=reported_force,
    )


def _on_spheres(pairs: Pairs, normal_part, tangential_part, n: int):
    """(force, torque) on each sphere of per-contact forces on the partner acting at the contact
    point, a normal and a tangential part (the reaction −f on sphere i; the tangential part's
    torques −(ℓ n) × f_t on i and on a partner sphere; the normal part has none)."""
    on_sphere = pairs.partner < n
    partner = pairs.partner[on_sphere]
    lever_i = pairs.lever_i[:, None] * pairs.normal
    lever_p = pairs.lever_p[:, None] * pairs.normal
    on_partner = normal_part + tangential_part
    force = sum_per_sphere(partner, on_partner[on_sphere], n) - sum_per_sphere(
        pairs.i, on_partner, n)
    torque = sum_per_sphere(pairs.i, -cross(lever_i, tangential_part), n) + sum_per_sphere(
        partner, -cross(lever_p, tangential_part)[on_sphere], n)
    return force, torque


def dashpot_power(dashpots, velocity, spin) -> dict:
    """Power the dashpots dissipate, −Σ (F·v + T·ω) over the spheres, with the velocities at the
    instant the forces belong to (the full-step ones: then the ledger, integrated by the
    trapezoidal rule, balances to O(dt²) like velocity Verlet's kinetic energy)."""
    return {name: -float(np.einsum("ij,ij->", force, velocity) + np.einsum("ij,ij->", torque,
                                                                             spin))
            for name, (force, torque) in dashpots.items()}


def evaluate(
    system: System,
    position,
    velocity,
    spin,
    neighbours: NeighbourList,
    history: ContactHistory,
    bond_state: BondState | None,
    dt: float,
) -> Evaluation:
    """Contacts, bridges and bonds at one instant, summed onto the spheres (module docstring)."""
    n = system.n_spheres
    velocities = (velocity, spin)
    contacts = contact_forces(system, position, velocities, neighbours, history, bond_state, dt)
    force, torque, reported = contacts.force, contacts.torque, contacts.reported_force
    new_bond_state, bonds_now = bond_state, None
    bond_energy = breakage_loss = 0.0
    if system.bonds is not None:
        new_bond_state, bonds_now = bond_forces(
            system.bonds, bond_state, position, velocity, spin, dt
        )
        bi, bj = system.bonds.i, system.bonds.j
        on_j = sum_per_sphere(bj, bonds_now.force_on_j, n)
        on_i = sum_per_sphere(bi, bonds_now.force_on_j, n)
        force, reported = force + on_j - on_i, reported + on_j - on_i
        torque = (
            torque
            + sum_per_sphere(bi, bonds_now.torque_on_i, n)
            + sum_per_sphere(bj, bonds_now.torque_on_j, n)
        )
        bond_energy, breakage_loss = bonds_now.elastic_energy_J, bonds_now.breakage_loss_J
    return Evaluation(
        force=force,
        torque=torque,
        history=contacts.history,
        bond_state=new_bond_state,
        bond_forces=bonds_now,
        contact_i=contacts.i,
        contact_partner=contacts.partner,
        overlap=contacts.overlap,
        normal_force=contacts.normal_force,
        tangential_force=contacts.tangential_force,
        capillary_force=contacts.capillary_force,
        elastic={**contacts.elastic, "bond": bond_energy},
        dashpots=contacts.dashpots,
        loss={**contacts.loss, "bond_breakage": breakage_loss - contacts.revealed},
        revealed=contacts.revealed,
        reported_force=reported,
    )
