"""Homogenised measures of a packing from any engine's tables: Love–Weber stress, fabric,
coordination numbers, coarse-grained profiles along z and the gravity virial balance.

Everything is computed from one frame of the trajectory tables (docs/contracts.md): the
``particles`` rows of one ``t_s`` (positions; ``fx_N, fy_N, fz_N`` the total contact force on the
sphere, walls included, gravity excluded) and the ``contacts`` rows of the same ``t_s`` (``i``,
``j``, ``overlap_m``, ``fn_N``; a wall has a negative ``j``). When the contacts table carries the
optional columns ``fx_N, fy_N, fz_N`` (the total contact force, normal and tangential, exerted on
sphere ``i`` by body ``j``, global frame) they are used; without them only the normal part is
known: ``fn_N`` along the centre-line normal n̂ = (x_i − x_j)/|x_i − x_j| (a wall: along the
wall's normal). Every result says which in ``tangential_included``. Formulas and sources:
docs/theory.md#homogenisation-stress-and-fabric-of-a-packing.

Conventions (one for everything below):

* **compression is positive**, as in soil mechanics: a packing squeezed along z has σ_zz > 0;
* the **branch vector** of a contact points from the other body to sphere ``i`` and the force
  is the one on sphere ``i`` (the body at the head of the branch): sphere–sphere
  l = x_i − x_j; sphere–wall l = x_i − x_c, from the contact point x_c (the foot of the
  perpendicular from the centre onto the wall's plane) to the centre;
* walls are given as a mapping wall id → (a point of the plane, its normal into the domain,
  towards the spheres), as the Scenario's ``Wall`` has them; the normal is normalised here;
* per-sphere values (radius, density) are a scalar, a mapping sphere id → value, or a sequence
  in the order of the rows of ``particles_at_t``.

The table-facing edge is :func:`frame` and :func:`contact_set` (pandas in, arrays out) and the
two functions that read ``particles_at_t`` (:func:`virial_balance`, :func:`profiles`);
everything else works on the arrays of a :class:`ContactSet`. Pure functions: no files, no
engines, nothing of ``workbench``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from own_solver.materials import sphere_mass, sphere_volume
from own_solver.periodic import minimum_image

POSITION = ("x_m", "y_m", "z_m")
#: The optional contacts columns: the total contact force on sphere ``i`` by body ``j``.
CONTACT_FORCE = ("fx_N", "fy_N", "fz_N")
PARTICLE_FORCE = ("fx_N", "fy_N", "fz_N")
#: Fewer contacts than this (walls included) make a sphere a rattler (Thornton 2000).
MIN_CONTACTS = 2
#: Below this |l_z|/w a branch is a point for the kernel (the line integral's closed form
#: loses digits to cancellation; the midpoint rule's error there is below 1e-9 relative).
_POINT_BRANCH = 1e-4

Walls = Mapping[int, tuple[Sequence[float], Sequence[float]]]


# --- the table-facing edge ------------------------------------------------------------------
def frame(table: pd.DataFrame, t_s: float | None = None) -> pd.DataFrame:
    """The rows of ``table`` at time ``t_s`` exactly (the last time in the table when None);
    an empty table stays empty."""
    if table.empty:
        return table
    t = float(table["t_s"].max()) if t_s is None else float(t_s)
    return table[table["t_s"] == t].reset_index(drop=True)


@dataclass(frozen=True)
class ContactSet:
    """One frame's contacts as arrays, each row one contact (a sphere pair once).

    ``force_N`` is the force on sphere ``i`` by body ``j``; ``branch_m`` points from ``tail_m``
    (the centre of sphere ``j``, or the contact point on wall ``j``) to the centre of ``i``.
    ``tangential_included`` is False when the force is only the normal part (the contacts
    table had no ``fx_N, fy_N, fz_N``)."""

    i: np.ndarray
    j: np.ndarray
    overlap_m: np.ndarray
    fn_N: np.ndarray
    force_N: np.ndarray
    branch_m: np.ndarray
    tail_m: np.ndarray
    tangential_included: bool

    @property
    def is_wall(self) -> np.ndarray:
        return self.j < 0

    @property
    def head_m(self) -> np.ndarray:
        """The centre of sphere ``i``."""
        return self.tail_m + self.branch_m

    def __len__(self) -> int:
        return len(self.i)

    def subset(self, mask) -> ContactSet:
        mask = np.asarray(mask, dtype=bool)
        return ContactSet(self.i[mask], self.j[mask], self.overlap_m[mask], self.fn_N[mask],
                          self.force_N[mask], self.branch_m[mask], self.tail_m[mask],
                          self.tangential_included)


def _one_time(table: pd.DataFrame, name: str) -> float | None:
    times = np.unique(table["t_s"].to_numpy(dtype=float)) if len(table) else np.array([])
    if len(times) > 1:
        raise ValueError(f"{name} holds {len(times)} times ({times[0]!r} … {times[-1]!r}); "
                         f"pass one frame (homogenisation.frame(table, t_s))")
    return float(times[0]) if len(times) else None


def _unit_walls(walls: Walls | None) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    out = {}
    for wall_id, (point, normal) in (walls or {}).items():
        n = np.asarray(normal, dtype=float)
        length = float(np.linalg.norm(n))
        if n.shape != (3,) or not length > 0.0 or not math.isfinite(length):
            raise ValueError(f"walls[{wall_id}] normal = {normal!r}: must be a finite, "
                             f"non-zero 3-vector")
        p = np.asarray(point, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ValueError(f"walls[{wall_id}] point = {point!r}: must be a finite 3-vector")
        out[int(wall_id)] = (p, n / length)
    return out


def _positions(particles_at_t: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    ids = particles_at_t["id"].to_numpy(dtype=np.int64)
    if len(np.unique(ids)) != len(ids):
        raise ValueError("particles_at_t has more than one row for a sphere id; pass one frame")
    return ids, particles_at_t[list(POSITION)].to_numpy(dtype=float)


def contact_set(particles_at_t: pd.DataFrame, contacts_at_t: pd.DataFrame,
                walls: Walls | None = None,
                cell_m: Sequence[float] | None = None) -> ContactSet:
    """The contacts of one frame as a :class:`ContactSet`, with force vectors and branches.

    ``cell_m``: the lengths (L_x, L_y, L_z) of the periodic cell the frame is in (its cell
    table's row at that time): a sphere pair's branch is then the minimum image,
    x_i − x_j − L ⊙ round((x_i − x_j)/L), the other sphere's centre ``tail_m`` its image next
    to x_i, whether or not the engine wrapped its centres into the cell.

    Force on sphere i by body j: the contacts table's ``fx_N, fy_N, fz_N`` when it has all three
    (``tangential_included`` True), else ``fn_N`` n̂ with n̂ = (x_i − x_j)/|x_i − x_j| for a
    sphere pair and n̂ the wall's normal for a wall (``tangential_included`` False). Branch:
    x_i − x_j, or x_i − x_c with x_c = x_i − ((x_i − p)·n) n the contact point on wall (p, n).

    Refuses (ValueError, naming what is wrong): tables of more than one time or of two
    different times, a contact naming a sphere not in ``particles_at_t`` or a wall not in
    ``walls``, ``i`` not a sphere id (≥ 1), a pair listed twice, only some of the force columns,
    non-finite forces."""
    t_particles = _one_time(particles_at_t, "particles_at_t")
    t_contacts = _one_time(contacts_at_t, "contacts_at_t")
    if t_contacts is not None and t_particles is not None and t_contacts != t_particles:
        raise ValueError(f"contacts_at_t is at t_s = {t_contacts!r} but particles_at_t at "
                         f"t_s = {t_particles!r}: pass the same frame of both")
    ids, pos = _positions(particles_at_t)
    row_of = {int(k): n for n, k in enumerate(ids)}
    geometry = _unit_walls(walls)
    i = contacts_at_t["i"].to_numpy(dtype=np.int64)
    j = contacts_at_t["j"].to_numpy(dtype=np.int64)
    overlap = contacts_at_t["overlap_m"].to_numpy(dtype=float)
    fn = contacts_at_t["fn_N"].to_numpy(dtype=float)

    bad_i = sorted({int(k) for k in i if k < 1 or int(k) not in row_of})
    if bad_i:
        raise ValueError(f"contacts i = {bad_i[:5]}: must be sphere ids of particles_at_t")
    bad_j = sorted({int(k) for k in j if k >= 0 and int(k) not in row_of})
    bad_j += sorted({int(k) for k in i[i == j]})
    if bad_j:
        raise ValueError(f"contacts j = {bad_j[:5]}: must be another sphere of particles_at_t "
                         f"(or a wall, j < 0)")
    missing_walls = sorted({int(k) for k in j if k < 0 and int(k) not in geometry})
    if missing_walls:
        raise ValueError(f"contacts with walls {missing_walls} but no geometry for them in "
                         f"walls (wall id -> (point_m, normal into the domain); given: "
                         f"{sorted(geometry)})")
    pair = np.stack([np.minimum(i, j), np.maximum(i, j)], axis=1) if len(i) else \
        np.empty((0, 2), dtype=np.int64)
    if len(np.unique(pair, axis=0)) != len(pair):
        raise ValueError("contacts_at_t lists a contact (i, j) more than once: each sphere "
                         "pair and sphere-wall contact must appear once per frame")

    x_i = pos[[row_of[int(k)] for k in i]] if len(i) else np.empty((0, 3))
    wall = j < 0
    tail = np.empty_like(x_i)
    normal = np.empty_like(x_i)
    sphere_j = ~wall
    tail[sphere_j] = pos[[row_of[int(k)] for k in j[sphere_j]]] if sphere_j.any() else \
        np.empty((0, 3))
    for w in np.unique(j[wall]):
        p, n = geometry[int(w)]
        rows = j == w
        distance = (x_i[rows] - p) @ n
        tail[rows] = x_i[rows] - distance[:, None] * n
        normal[rows] = n
    branch = x_i - tail
    if cell_m is not None and sphere_j.any():
        lengths = np.asarray(cell_m, dtype=float)
        if lengths.shape != (3,) or not np.all(np.isfinite(lengths) & (lengths > 0.0)):
            raise ValueError(f"cell_m = {cell_m!r}: must be three finite lengths > 0")
        branch[sphere_j] = minimum_image(branch[sphere_j], lengths)[0]
        tail[sphere_j] = x_i[sphere_j] - branch[sphere_j]
    if sphere_j.any():
        length = np.linalg.norm(branch[sphere_j], axis=1)
        if not np.all(length > 0.0):
            raise ValueError("contacts_at_t has a sphere pair with coincident centres: its "
                             "normal is undefined")
        normal[sphere_j] = branch[sphere_j] / length[:, None]

    present = [c for c in CONTACT_FORCE if c in contacts_at_t.columns]
    if present and len(present) < len(CONTACT_FORCE):
        raise ValueError(f"contacts_at_t has {present} but not "
                         f"{[c for c in CONTACT_FORCE if c not in present]}: give all three "
                         f"force components or none")
    tangential = len(present) == len(CONTACT_FORCE)
    if tangential:
        force = contacts_at_t[list(CONTACT_FORCE)].to_numpy(dtype=float)
        if not np.all(np.isfinite(force)):
            raise ValueError("contacts_at_t fx_N, fy_N, fz_N: must be finite in every row")
    else:
        if not np.all(np.isfinite(fn)):
            raise ValueError("contacts_at_t fn_N: must be finite in every row (the force is "
                             "built from it: the table has no fx_N, fy_N, fz_N)")
        force = fn[:, None] * normal
    return ContactSet(i, j, overlap, fn, force, branch, tail, tangential)


def _per_sphere(values, ids: np.ndarray, name: str) -> np.ndarray:
    """A positive finite value per row of the frame: from a scalar, a mapping id -> value or a
    sequence in row order."""
    if isinstance(values, Mapping):
        missing = [int(k) for k in ids if int(k) not in values]
        if missing:
            raise ValueError(f"{name} has no value for sphere ids {missing[:5]}")
        out = np.array([values[int(k)] for k in ids], dtype=float)
    else:
        out = np.broadcast_to(np.asarray(values, dtype=float), ids.shape).copy() \
            if np.ndim(values) == 0 else np.asarray(values, dtype=float)
        if out.shape != ids.shape:
            raise ValueError(f"{name} has {out.size} values for {len(ids)} spheres: give one "
                             f"per row of particles_at_t, a mapping id -> value, or a scalar")
    if not np.all(np.isfinite(out) & (out > 0.0)):
        raise ValueError(f"{name}: must be finite and > 0 for every sphere")
    return out


# --- Love–Weber stress -----------------------------------------------------------------------
def stress_invariants(sigma) -> tuple[float, float]:
    """(p, q) of a stress tensor: mean stress p = tr σ / 3 and deviatoric (von Mises) stress
    q = sqrt(3/2 s:s) with s = σ − p I. Both are invariant under rotations."""
    sigma = np.asarray(sigma, dtype=float)
    p = float(np.trace(sigma)) / 3.0
    s = sigma - p * np.eye(3)
    return p, float(np.sqrt(1.5 * np.sum(s * s)))


def dyadic_sum(force_N, branch_m) -> np.ndarray:
    """Σ_c f_c ⊗ l_c (component [a, b] = Σ f_a l_b) of force and branch rows, unsymmetrised."""
    f = np.asarray(force_N, dtype=float).reshape(-1, 3)
    b = np.asarray(branch_m, dtype=float).reshape(-1, 3)
    return f.T @ b


def _symmetric(t: np.ndarray) -> np.ndarray:
    return 0.5 * (t + t.T)


@dataclass(frozen=True)
class Stress:
    """The Love–Weber stress of a frame (compression positive), split into its sphere–sphere
    and sphere–wall parts (``tensor_Pa`` = ``pp_Pa`` + ``wall_Pa``, all symmetrised).
    ``antisymmetric_Pa`` is the largest entry of the antisymmetric part of the unsymmetrised
    sum: zero when every sphere is in moment equilibrium and every contact is in the table."""

    tensor_Pa: np.ndarray
    pp_Pa: np.ndarray
    wall_Pa: np.ndarray
    mean_Pa: float
    deviatoric_Pa: float
    antisymmetric_Pa: float
    volume_m3: float
    n_contacts: int
    tangential_included: bool


def love_weber(contacts: ContactSet, volume_m3: float) -> Stress:
    """Love–Weber stress σ = (1/V) Σ_c f_c ⊗ l_c, symmetrised (Love 1927; Weber 1966;
    Christoffersen, Mehrabadi & Nemat-Nasser 1981).

    f_c is the force on the sphere at the head of the branch l_c (:class:`ContactSet`: sphere i,
    l = x_i − x_j, or x_i − x_c for a wall), which makes compression positive: two spheres
    pushed apart along z by F at centre distance L give σ_zz = F L / V > 0. The sum runs over
    every contact row (a row with overlap ≤ 0 that still carries a force, e.g. a liquid bridge,
    counts); V is the volume the packing is averaged over (> 0), e.g. the box the walls enclose.
    Kinetic (Reynolds) stress is not included: this is the static stress of a packing."""
    if not (math.isfinite(volume_m3) and volume_m3 > 0.0):
        raise ValueError(f"volume_m3 = {volume_m3!r}: must be finite and > 0")
    wall = contacts.is_wall
    pp = dyadic_sum(contacts.force_N[~wall], contacts.branch_m[~wall]) / volume_m3
    walls = dyadic_sum(contacts.force_N[wall], contacts.branch_m[wall]) / volume_m3
    raw = pp + walls
    tensor = _symmetric(raw)
    p, q = stress_invariants(tensor)
    return Stress(tensor_Pa=tensor, pp_Pa=_symmetric(pp), wall_Pa=_symmetric(walls),
                  mean_Pa=p, deviatoric_Pa=q,
                  antisymmetric_Pa=float(np.max(np.abs(0.5 * (raw - raw.T)))),
                  volume_m3=float(volume_m3), n_contacts=len(contacts),
                  tangential_included=contacts.tangential_included)


# --- fabric ----------------------------------------------------------------------------------
def active(contacts: ContactSet, require_force: bool = False) -> np.ndarray:
    """The contacts that count as touching: overlap > 0, and fn > 0 too when
    ``require_force``."""
    mask = contacts.overlap_m > 0.0
    return mask & (contacts.fn_N > 0.0) if require_force else mask


def fabric_tensor(normals) -> np.ndarray:
    """φ = (1/N_c) Σ_c n_c ⊗ n_c of unit contact normals (Oda 1982; Satake 1982); tr φ = 1, the
    sign of a normal does not matter. NaN without contacts."""
    n = np.asarray(normals, dtype=float).reshape(-1, 3)
    if len(n) == 0:
        return np.full((3, 3), math.nan)
    n = n / np.linalg.norm(n, axis=1)[:, None]
    return n.T @ n / len(n)


def fabric_anisotropy(phi) -> float:
    """A = sqrt(3/2 φ':φ') with φ' = φ − I/3 (tr φ = 1): 0 for an isotropic distribution of
    normals (and a simple-cubic lattice), 1 — its largest value — for normals all along one
    line, 1/2 for normals isotropic in a plane. The coefficient of the second-order
    distribution E(n) = (1 + a_ij n_i n_j)/(4π) is a_ij = (15/2) φ'_ij (Kanatani 1984;
    Ouadfel & Rothenburg 2001), so their scalar sqrt(3/2 a:a) is (15/2) A."""
    phi = np.asarray(phi, dtype=float)
    d = phi - np.trace(phi) / 3.0 * np.eye(3)
    return float(np.sqrt(1.5 * np.sum(d * d)))


@dataclass(frozen=True)
class Fabric:
    tensor: np.ndarray
    anisotropy: float
    n_contacts: int


def fabric(contacts: ContactSet, require_force: bool = False) -> Fabric:
    """Fabric tensor and anisotropy (:func:`fabric_tensor`, :func:`fabric_anisotropy`) of the
    touching sphere–sphere contacts (:func:`active`; walls are excluded: they are the
    boundary, not the packing's structure), normals along the branch x_i − x_j."""
    keep = active(contacts, require_force) & ~contacts.is_wall
    phi = fabric_tensor(contacts.branch_m[keep])
    return Fabric(tensor=phi, anisotropy=fabric_anisotropy(phi) if keep.any() else math.nan,
                  n_contacts=int(keep.sum()))


# --- coordination ----------------------------------------------------------------------------
def _endpoints(ids: np.ndarray, i, j) -> tuple[np.ndarray, np.ndarray]:
    """Row indices into ``ids`` of the contacts' two ends (−1 for a wall)."""
    i, j = np.asarray(i, dtype=np.int64), np.asarray(j, dtype=np.int64)
    order = np.argsort(ids)
    ordered = ids[order]

    def rows(k: np.ndarray) -> np.ndarray:
        at = np.clip(np.searchsorted(ordered, k), 0, max(len(ids) - 1, 0))
        found = ordered[at] == k if len(ids) else np.zeros(len(k), dtype=bool)
        unknown = ~found & ~(k < 0)
        if unknown.any():
            raise ValueError(f"contacts name spheres {sorted(set(k[unknown].tolist()))[:5]} "
                             f"that are not in sphere_ids")
        return np.where(found, order[at] if len(ids) else 0, -1)

    if np.any(i < 0):
        raise ValueError("contacts i: must be sphere ids (walls are j < 0)")
    return rows(i), rows(j)


def _counts(n: int, i_row: np.ndarray, j_row: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Contacts per sphere (both ends of a pair, the sphere end of a wall contact)."""
    sphere_j = mask & (j_row >= 0)
    return (np.bincount(i_row[mask], minlength=n)
            + np.bincount(j_row[sphere_j], minlength=n))


def rattlers(sphere_ids, i, j, min_contacts: int = MIN_CONTACTS) -> np.ndarray:
    """The sphere ids removed, iteratively, for having fewer than ``min_contacts`` contacts
    (walls count: a wall holds a sphere as a sphere does): removing a sphere removes its
    contacts, which may leave a neighbour below the threshold, until none is. Sorted."""
    ids = np.asarray(sphere_ids, dtype=np.int64)
    i_row, j_row = _endpoints(ids, i, j)
    alive = np.ones(len(ids), dtype=bool)
    live_contact = np.ones(len(i_row), dtype=bool)
    while True:
        low = alive & (_counts(len(ids), i_row, j_row, live_contact) < min_contacts)
        if not low.any():
            return np.sort(ids[~alive])
        alive &= ~low
        live_contact &= alive[i_row] & ((j_row < 0) | alive[np.maximum(j_row, 0)])


@dataclass(frozen=True)
class Coordination:
    """Coordination numbers of a frame (sphere–sphere contacts only in the numerators).

    ``plain`` = 2 C / N; ``mechanical`` = 2 C' / N' after removing the rattlers iteratively
    (:func:`rattlers`); ``single_pass`` = Thornton's formula, the mean number of sphere–sphere
    contacts of the spheres with at least ``min_contacts`` contacts, counted once before any
    removal ((2C − N₁)/(N − N₀ − N₁) without walls and ``min_contacts`` 2). NaN where no
    sphere is left."""

    plain: float
    mechanical: float
    single_pass: float
    n_spheres: int
    n_contacts: int
    rattlers: tuple[int, ...]
    min_contacts: int


def coordination(sphere_ids, contacts: ContactSet, min_contacts: int = MIN_CONTACTS,
                 require_force: bool = False) -> Coordination:
    """Plain and mechanical coordination numbers (Thornton 2000) of the touching contacts
    (:func:`active`: overlap > 0, and fn > 0 with ``require_force``).

    A rattler has fewer than ``min_contacts`` contacts, walls included; the default 2 is
    Thornton's criterion (a sphere with no or one contact carries no load through the packing);
    4 = d + 1 is the frictionless-jamming criterion."""
    if isinstance(min_contacts, bool) or not isinstance(min_contacts, int | np.integer) \
            or min_contacts < 1:
        raise ValueError(f"min_contacts = {min_contacts!r}: must be an integer ≥ 1")
    ids = np.asarray(sphere_ids, dtype=np.int64)
    if len(np.unique(ids)) != len(ids):
        raise ValueError("sphere_ids: must not repeat an id")
    touching = contacts.subset(active(contacts, require_force))
    i_row, j_row = _endpoints(ids, touching.i, touching.j)
    pp = j_row >= 0
    n = len(ids)
    plain = 2.0 * int(pp.sum()) / n if n else math.nan

    out = rattlers(ids, touching.i, touching.j, min_contacts)
    alive = ~np.isin(ids, out)
    both_alive = pp & alive[i_row] & alive[np.maximum(j_row, 0)]
    mechanical = 2.0 * int(both_alive.sum()) / int(alive.sum()) if alive.any() else math.nan

    loaded = _counts(n, i_row, j_row, np.ones(len(i_row), dtype=bool)) >= min_contacts
    per_sphere_pp = _counts(n, i_row, j_row, pp)
    single = float(per_sphere_pp[loaded].mean()) if loaded.any() else math.nan
    return Coordination(plain=plain, mechanical=mechanical, single_pass=single,
                        n_spheres=n, n_contacts=int(pp.sum()),
                        rattlers=tuple(int(k) for k in out), min_contacts=int(min_contacts))


# --- coarse-grained profiles along z ---------------------------------------------------------
def gaussian_kernel(z_m, centres_m, width_m: float) -> np.ndarray:
    """ψ(z − z_k) = exp(−(z − z_k)²/(2w²)) / (√(2π) w), rows z, columns the centres: the
    3D Gaussian coarse-graining function integrated over a horizontal plane."""
    u = (np.asarray(z_m, dtype=float)[:, None] - np.asarray(centres_m, dtype=float)[None, :])
    return np.exp(-0.5 * (u / width_m) ** 2) / (math.sqrt(2.0 * math.pi) * width_m)


def gaussian_line_kernel(z_m, tail_m, length_m, width_m: float) -> np.ndarray:
    """∫₀¹ ψ(z − a − s b) ds for segments from a = ``tail_m`` to a + b (b = ``length_m``),
    in closed form (Φ the standard normal distribution function):

        (Φ((z − a)/w) − Φ((z − a − b)/w)) / b,

    and ψ(z − a − b/2) where |b| < 1e-4 w (a point; the difference would cancel)."""
    z = np.asarray(z_m, dtype=float)[:, None]
    a = np.asarray(tail_m, dtype=float)[None, :]
    b = np.asarray(length_m, dtype=float)[None, :]
    x1, x2 = (z - a) / width_m, (z - a - b) / width_m
    # Take the tail of Φ on the side both arguments lie, where it is accurate.
    upper = (x1 + x2) > 0.0
    from scipy.special import ndtr  # here: the column names above are imported by every reader

    diff = np.where(upper, ndtr(-x2) - ndtr(-x1), ndtr(x1) - ndtr(x2))
    point = np.abs(b) < _POINT_BRANCH * width_m
    safe_b = np.where(point, 1.0, b)
    midpoint = np.exp(-0.5 * ((z - a - 0.5 * b) / width_m) ** 2) / (
        math.sqrt(2.0 * math.pi) * width_m)
    return np.where(point, midpoint, diff / safe_b)


@dataclass(frozen=True)
class Profiles:
    """Coarse-grained fields on the grid ``z_m``, averaged over the horizontal area
    ``area_m2``: solid (packing) fraction and the contact stress tensor (compression positive,
    symmetrised), with the kernel width they were made with."""

    z_m: np.ndarray
    packing_fraction: np.ndarray
    stress_Pa: np.ndarray
    width_m: float
    area_m2: float
    tangential_included: bool

    @property
    def sigma_zz_Pa(self) -> np.ndarray:
        return self.stress_Pa[:, 2, 2]


def profiles(particles_at_t: pd.DataFrame, contacts: ContactSet, radius_m, z_m,
             area_m2: float, width_m: float | None = None) -> Profiles:
    """Packing fraction φ(z) and contact stress σ(z) coarse-grained with a Gaussian of standard
    deviation w (default: the mean sphere radius) (Goldhirsch 2010; Weinhart et al. 2012):

        φ(z) = (1/A) Σ_i V_i ψ(z − z_i),
        σ(z) = (1/A) Σ_c f_c ⊗ l_c ∫₀¹ ψ(z − t_z − s l_z) ds,

    V_i = 4/3 π R_i³, t the tail of the branch (the other sphere's centre, or the contact point
    on a wall, so that wall forces reach the wall: Weinhart et al. 2012's boundary term). Each
    sphere's volume sits at its centre (point coarse graining), so φ(z) leaks a width w past a
    floor. The kernel integrates to one along z, hence A ∫σ dz = Σ f ⊗ l = V σ_Love–Weber
    exactly when the grid covers the packing, and A ∫φ dz = Σ V_i."""
    if not (math.isfinite(area_m2) and area_m2 > 0.0):
        raise ValueError(f"area_m2 = {area_m2!r}: must be finite and > 0")
    ids, pos = _positions(particles_at_t)
    radius = _per_sphere(radius_m, ids, "radius_m")
    w = float(np.mean(radius)) if width_m is None else float(width_m)
    if not (math.isfinite(w) and w > 0.0):
        raise ValueError(f"width_m = {width_m!r}: must be finite and > 0 (or None: mean radius)")
    z = np.asarray(z_m, dtype=float)
    if z.ndim != 1 or not np.all(np.isfinite(z)):
        raise ValueError("z_m: must be a one-dimensional array of finite heights")
    phi = gaussian_kernel(z, pos[:, 2], w) @ sphere_volume(radius) / area_m2
    weights = contacts.force_N[:, :, None] * contacts.branch_m[:, None, :]  # f_a l_b per contact
    kernel = gaussian_line_kernel(z, contacts.tail_m[:, 2], contacts.branch_m[:, 2], w)
    raw = np.einsum("zc,cab->zab", kernel, weights) / area_m2
    return Profiles(z_m=z, packing_fraction=phi, stress_Pa=0.5 * (raw + raw.transpose(0, 2, 1)),
                    width_m=w, area_m2=float(area_m2),
                    tangential_included=contacts.tangential_included)


# --- virial balance under gravity ------------------------------------------------------------
@dataclass(frozen=True)
class VirialBalance:
    """The gravity virial of a frame. ``ratio`` = ``contact_J`` / ``weight_J``, 1 at rest.

    ``contact_J`` = Σ_i h_i F_i·ĥ from the particles table; ``weight_J`` = Σ_i m_i |g| h_i;
    from the contacts (NaN without them): ``pp_J`` = Σ_pp (h_i − h_j) f_ij·ĥ, which is
    +V ĥ·σ^pp·ĥ of the Love–Weber sphere–sphere stress (compression positive), and ``wall_J``
    = Σ_wall h_i f·ĥ; ``pp_J + wall_J`` equals ``contact_J`` when the contacts table holds every
    force the particles table sums (and its tangential parts, see ``tangential_included``)."""

    ratio: float
    contact_J: float
    weight_J: float
    pp_J: float
    wall_J: float
    tangential_included: bool | None


def virial_balance(particles_at_t: pd.DataFrame, gravity_m_s2, floor_z_m: float, radius_m,
                   density_kg_m3, contacts: ContactSet | None = None) -> VirialBalance:
    """Σ_i h_i F_i·ĥ against Σ_i m_i |g| h_i, with ĥ = −g/|g| (up), h_i = x_i·ĥ − ``floor_z_m``
    (the height above the floor; z − z_floor when g points along −z), F_i the particles
    table's contact force and m_i = ρ_i 4/3 π R_i³.

    At rest every sphere is in equilibrium, F_i = −m_i g, so the two sums are equal term by
    term and the ratio is 1; weighting by height makes it sensitive to where along the column
    a force is wrong or missing, which a total-force balance is not. Exclude fixed spheres
    from ``particles_at_t``: they are not in equilibrium under their contacts alone."""
    g = np.asarray(gravity_m_s2, dtype=float)
    g_norm = float(np.linalg.norm(g)) if g.shape == (3,) else math.nan
    if not (math.isfinite(g_norm) and g_norm > 0.0):
        raise ValueError(f"gravity_m_s2 = {gravity_m_s2!r}: must be a finite, non-zero 3-vector")
    if not math.isfinite(floor_z_m):
        raise ValueError(f"floor_z_m = {floor_z_m!r}: must be finite")
    _one_time(particles_at_t, "particles_at_t")
    up = -g / g_norm
    ids, pos = _positions(particles_at_t)
    mass = sphere_mass(_per_sphere(radius_m, ids, "radius_m"),
                       _per_sphere(density_kg_m3, ids, "density_kg_m3"))
    height = pos @ up - floor_z_m
    force_up = particles_at_t[list(PARTICLE_FORCE)].to_numpy(dtype=float) @ up
    contact = float(height @ force_up)
    weight = float(height @ (mass * g_norm))
    pp = wall = math.nan
    tangential = None
    if contacts is not None:
        w = contacts.is_wall
        f_up = contacts.force_N @ up
        pp = float((contacts.branch_m[~w] @ up) @ f_up[~w])
        wall = float((contacts.head_m[w] @ up - floor_z_m) @ f_up[w])
        tangential = contacts.tangential_included
    return VirialBalance(ratio=contact / weight if weight != 0.0 else math.nan,
                         contact_J=contact, weight_J=weight, pp_J=pp, wall_J=wall,
                         tangential_included=tangential)
