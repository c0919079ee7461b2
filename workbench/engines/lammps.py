"""LAMMPS adapter: the PyPI wheel ``lammps`` (GRANULAR + BPM packages) run as ``lmp``.

How the Scenario maps onto LAMMPS (units si; every number LAMMPS is given is in the
:class:`LammpsPlan`, and its ``native`` is what ``native_parameters`` reports):

* Spheres: ``atom_style sphere`` (``bpm/sphere`` when there are bonds), read from a data file with
  one atom type per sphere material; fixed spheres are left out of the integrator group, get
  zero velocities and ``fix freeze`` after ``fix store/force`` (so their contact force is still
  reported, and the pair style counts them infinitely heavy, as a wall).
* Contacts: ``pair_style granular`` with ``hertz/material E e nu`` or ``hooke k_n e``, ALWAYS
  ``damping coeff_restitution`` (the default ``viscoelastic`` does not read e). LAMMPS derives the
  dashpot from e by the standard ln-e law, so it is given ``e_engine =
  engine_restitution(damping_ratio(e, law))``: the same damping ratio zeta as every other engine
  (docs/engines.md#lammps-granular-model-and-damping). ``tension_at_separation=false`` ->
  ``limit_damping``.
* Moduli: LAMMPS computes a contact's E* and G* from ONE (E, nu) pair, as if both bodies were
  that material (pair_coeff I J and every wall fix alike). For a contact of materials 1, 2 the
  adapter gives the "same-material partner" (E_x, nu_x) that reproduces both the true E* and the
  true G* exactly (:func:`partner_material`, docs/engines.md#lammps-wall-materials).
* Tangential: Hertz -> ``mindlin NULL`` by ``tangential_history`` (native and displacement:
  ``mindlin``; force: ``mindlin/force``; the ``_rescaled`` ones ``mindlin_rescale``,
  ``mindlin_rescale/force``); Hooke -> ``linear_history k_n`` (k_t = k_n). LAMMPS's
  tangential damping is x_gamma_t times the normal damping coefficient; the workbench means the
  same zeta with k_t, so x_gamma_t = sqrt(k_t/S_n) = 2 sqrt(G*/E*) for Hertz and 1 for Hooke; 0
  when ``tangential_damping`` is false (docs/engines.md#lammps-tangential-and-rolling-models).
* Rolling resistance: ``rolling sds k_roll 0 mu_r``; k_roll is constant in LAMMPS, set to the
  Mindlin k_t at the overlap the case expects (``max_overlap_m``, else 1 % of the radius).
* Walls: axis-aligned planes -> ``fix wall/gran granular ... xplane|yplane|zplane``, any other
  plane -> ``fix wall/gran/region granular ... region`` with a ``region plane`` (side in = the
  side the normal points to). One fix per (wall, sphere material), each with its partner E_x, nu_x.
* Bonds: ``bond_style bpm/rotational smooth no`` from the data file, ``special_bonds lj 0 1 1
  coul 1 1 1`` (intact bonds exclude the pair contact; a broken bond's pair is left to pair
  granular), coefficient order k_r k_s k_t k_b f_rc f_sc tau_tc tau_bc with the parallel-bond
  beam mapping (docs/engines.md#lammps-bonds). LAMMPS breaks a bond when f_r/f_rc + |f_s|/f_sc +
  |tau_b|/tau_bc + |tau_t|/tau_tc >= 1 (additive, ``models["bond_failure"]``), so only
  single-mode loading (pure tension) is comparable with Potyondy-Cundall.
* Loads: ``fix addforce`` with an equal-style variable of ``time`` (the hinge sum of
  :func:`own_solver.loads.hinge_terms`); gravity: ``fix gravity``; Cundall local damping:
  ``fix damping/cundall alpha alpha``
  (docs/engines.md#lammps-fixed-spheres-gravity-loads-and-local-damping).
* Periodic cell: ``boundary p p p`` on the box [0, L); at the end of every step ``fix ave/time``
  stores ``compute pressure NULL virial`` (the pair part of the step's forces), an equal-style
  variable clips g (p − p*)/p*, and ``fix deform ... variable ... remap x`` makes each length
  L (1 + rate dt); ``fix print`` writes the cell table at the dump steps
  (docs/engines.md#lammps-periodic-box).
* Output: ``fix store/force`` is defined after the walls and before gravity, loads and damping,
  so it holds exactly the contact + bond force at the step's positions; dumped with
  ``%.17g`` every ``output_every`` steps from step 0, with velocities at the same step (velocity
  Verlet: no realignment needed). Wall contacts from the wall fixes' ``contacts`` arrays (the
  force on the atom in the step), sphere contacts from ``compute pair/local dist force p4 p1 p2
  p3`` (recomputed at the output step) + ``property/local``, each with the force vector on
  sphere i by body j (docs/engines.md#per-contact-forces), broken bonds from the BPM
  ``store/local`` fix (docs/engines.md#lammps-output-and-realignment).
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import math
import os
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pandas as pd

from own_solver.bonds import bond_stiffnesses, section_properties
from own_solver.loads import hinge_terms
from own_solver.materials import contact_moduli, effective_radius, sphere_mass
from own_solver.periodic import minimum_image
from own_solver.tangential import TangentialRule, mindlin_stiffness

from .. import damping
from ..equivalents import (
    DAMPING,
    E_STAR,
    G_STAR,
    M_STAR,
    R_STAR,
    STIFFNESS,
    ZETA,
    Contact,
    Equivalents,
    contact_values,
    evaluation_overlap,
    pair_effective_mass,
    restitution_rule,
)
from ..errors import InputError, ParseError, UnstableRun
from ..scenario import Material, Scenario
from ..trajectory import (
    CONTACT_COLUMNS,
    CONTACT_FORCE_COLUMNS,
    Trajectory,
    mechanical_energy,
)
from . import naive
from .base import (
    Engine,
    InputBundle,
    Launch,
    ModelChoice,
    Plan,
    Support,
    Unsupported,
    engine_tangential_history,
    periodic_native,
    scenario_file,
    tangential_native,
)
from .cell_table import (
    CELL_FILE,
    FIX_DEFORM_SERVO,
    lengths_at,
    read_cell_table,
    servo_numbers,
)
from .logs import stepping_time_from_log
from .process import STDERR_FILE, STDOUT_FILE, RunRecord, output_tail, probe
from .templates import template_environment

INPUT_FILE = "in.lammps"
DATA_FILE = "spheres.data"
LOG_FILE = "log.lammps"
PARTICLES_FILE = "particles.dump"
CONTACTS_FILE = "contacts.dump"
BROKEN_FILE = "broken.dump"

#: Strength given to LAMMPS for an infinite bond strength (the criterion's term is then 0 to
#: machine precision); with both strengths infinite the bonds are declared unbreakable instead.
UNBREAKABLE = 1.0e300
#: Up to this many spheres the neighbour list is built by direct search (no bins, so a run whose
#: box is large compared with the spheres costs no memory); above it, binned.
NSQ_MAX_SPHERES = 1000

#: Output that means a numerical blow-up rather than a broken input.
UNSTABLE_MARKERS = (r"Lost atoms", r"Non-numeric atom coords", r"Bond atoms? missing",
                    r"Out of range atoms", r"Too many neighbor bins", r"Non-numeric positions")

FEATURES = ("hertz", "hooke", "restitution", "tension_at_separation", "friction",
            "rolling_friction", "walls", "tilted_walls", "wall_materials", "gravity", "loads",
            "fixed_spheres", "local_damping", "bonds", "contacts_table", "bonds_table", "mpi",
            "periodic_cell")

#: The bond coefficients in ``bond_coeff`` order (the installed version's source ``coeff()``;
#: its doc page lists tau_bc before tau_tc).
BOND_COEFFICIENTS = ("k_r", "k_s", "k_t", "k_b", "f_rc", "f_sc", "tau_tc", "tau_bc")
BOND_CRITERION = "f_r/f_rc + |f_s|/f_sc + |tau_b|/tau_bc + |tau_t|/tau_tc >= 1"
#: How the periodic servo measures (deforms: cell_table.FIX_DEFORM_SERVO; docs/engines.md)
PERIODIC_PRESSURE = ("compute pressure NULL virial (the pair virial of the step's forces over "
                     "the box they were computed in; no kinetic part), stored by fix ave/time "
                     "1 1 1 at the end of every step")


def num(value: float) -> str:
    """A float exactly, in Python's shortest round-trip form (LAMMPS reads it as a double)."""
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"a finite number is needed in a LAMMPS input, got {value!r}")
    return repr(value)


# --- contact mechanics ------------------------------------------------------------------------

def partner_material(e1: float, nu1: float, e2: float, nu2: float) -> tuple[float, float]:
    """The (E_x, nu_x) of the 'same-material' contact LAMMPS computes that has the true E* and G*.

    LAMMPS takes E* and G* of one (E_x, nu_x) as if both bodies were that material
    (:func:`lammps_moduli`). With r = G*/E*, nu_x = (1 - 4r)/(1 - 2r) and E_x = 2 (1 - nu_x^2) E*
    (docs/engines.md#lammps-wall-materials). Exact special cases: identical materials give
    (E1, nu1); a rigid partner (e2 = inf) with any nu gives (2 E1, nu1).
    """
    if math.isinf(e2):
        return 2.0 * e1, nu1
    if e1 == e2 and nu1 == nu2:
        return e1, nu1
    e_star, g_star = contact_moduli(e1, nu1, e2, nu2)
    r = g_star / e_star
    nu_x = (1.0 - 4.0 * r) / (1.0 - 2.0 * r)
    return 2.0 * (1.0 - nu_x * nu_x) * e_star, nu_x


def lammps_moduli(e_x: float, nu_x: float) -> tuple[float, float]:
    """E* and G* as LAMMPS computes them from the one (E, nu) of a contact."""
    return contact_moduli(e_x, nu_x, e_x, nu_x)


def _expected_overlap(scenario: Scenario) -> float:
    if scenario.max_overlap_m:
        return float(scenario.max_overlap_m)
    return 0.01 * min(s.radius_m for s in scenario.spheres)


def _axis_of(normal) -> tuple[str, float] | None:
    """('x'|'y'|'z', +-1) when the unit normal is exactly a coordinate axis, else None."""
    nonzero = [k for k, c in enumerate(normal) if c != 0.0]
    if len(nonzero) == 1 and abs(normal[nonzero[0]]) == 1.0:
        k = nonzero[0]
        return "xyz"[k], math.copysign(1.0, normal[k])
    return None


def load_expression(first: float, hinges: tuple[tuple[float, float], ...]) -> str:
    """A load's hinge terms (:func:`own_solver.loads.hinge_terms`: F_0 + Σ Δs_k (t − t_k)[t > t_k])
    as a LAMMPS equal-style formula of ``time``: a sum of ramps."""
    ramps = [f"({num(change)})*(time-({num(t_k)}))*(time>({num(t_k)}))"
             for change, t_k in hinges]
    return "+".join([f"({num(first)})", *ramps])


# --- the plan: every number LAMMPS is given, in SI -------------------------------------------

Vector = tuple[float, float, float]


@dataclass(frozen=True)
class ContactModel:
    """The granular model of one contact class (pair_coeff I J or one wall fix)."""

    normal: str  # "hertz" (hertz/material E e nu) or "hooke" (hooke k_n e)
    restitution: float  # the e LAMMPS is given (damping coeff_restitution)
    limit_damping: bool
    friction: float
    youngs_modulus: float  # the same-material partner E_x, nu_x
    poisson_ratio: float
    e_eff: float  # E* and G* LAMMPS computes from them
    g_eff: float
    normal_stiffness: float | None  # Hooke k_n, k_t
    tangential_stiffness: float | None
    tangential: str  # the tangential model word: mindlin[_rescale][/force] or linear_history
    x_gamma_t: float
    rolling: tuple[float, float, float] | None  # rolling sds k_roll gamma_roll mu_roll


@dataclass(frozen=True)
class PairModel:
    i: int
    j: int
    model: ContactModel


@dataclass(frozen=True)
class WallModel:
    """One ``fix wall/gran`` (axis-aligned plane) or ``fix wall/gran/region`` of a wall and the
    atom type of one sphere material."""

    wall_id: int
    index: int  # 1-based, in the scenario's order
    type: int
    model: ContactModel
    point_m: Vector
    normal: Vector
    axis: str | None  # "x" | "y" | "z" when the normal is a coordinate axis, else None
    sign: float  # that axis' direction of the normal (+-1)

    @property
    def fix_id(self) -> str:
        return f"wall{self.index}_type{self.type}"

    @property
    def group(self) -> str:
        return f"type{self.type}"


@dataclass(frozen=True)
class SpherePlan:
    id: int
    type: int
    fixed: bool
    diameter_m: float
    density_kg_m3: float
    position_m: Vector
    velocity_m_s: Vector  # zero for a fixed sphere
    angular_velocity_rad_s: Vector


@dataclass(frozen=True)
class BondPlan:
    i: int
    j: int
    type: int  # one bond type per distinct set of coefficients
    length_m: float  # r0: the initial centre distance
    coefficients: tuple[float, ...]  # in BOND_COEFFICIENTS order


@dataclass(frozen=True)
class LoadPlan:
    """``fix addforce`` of F(t) along ``direction``: F(t) = first + Σ change (t − t_k)[t > t_k]."""

    sphere_id: int
    direction: Vector
    first: float
    hinges: tuple[tuple[float, float], ...]  # (change of slope, t_k)


@dataclass(frozen=True)
class PeriodicPlan:
    """The periodic box and its stress servo (docs/engines.md#periodic-cell-and-stress-servo):
    ``boundary p p p`` on the box [0, L), deformed every step by ``fix deform`` on x, y and z
    to L (1 + ε̇ dt), ε̇ = clip(g (p − p*)/p*, ±ε̇_max) from the pair part of the pressure of
    the step's forces."""

    lengths_m: Vector
    target_mean_stress_Pa: float
    gain_1_s: float
    max_strain_rate_1_s: float


@dataclass(frozen=True)
class LammpsPlan(Plan):
    type_materials: tuple[str, ...]  # atom type k + 1 is the k-th sphere material
    spheres: tuple[SpherePlan, ...]  # by id
    pairs: tuple[PairModel, ...]
    walls: tuple[WallModel, ...]
    bonds: tuple[BondPlan, ...]
    bond_break: bool
    box: tuple[float, float, float, float, float, float]  # xlo xhi ylo yhi zlo zhi
    skin_m: float
    neighbor_style: str  # "nsq" | "bin"
    comm_cutoff_m: float | None  # with bonds: ghosts reach across the longest bond, stretched
    gravity: tuple[float, Vector] | None  # (|g|, unit direction)
    loads: tuple[LoadPlan, ...]
    local_damping: float  # Cundall alpha, 0 = none
    dt_s: float
    n_steps: int
    output_every: int
    thermo_every: int
    periodic: PeriodicPlan | None = None

    @property
    def bonded(self) -> bool:
        return bool(self.bonds)

    @property
    def bond_types(self) -> dict[int, tuple[float, ...]]:
        """Bond type -> its ``bond_coeff`` coefficients."""
        return {b.type: b.coefficients for b in self.bonds}


#: the scenario's tangential_history -> LAMMPS's tangential model for Hertz
LAMMPS_TANGENTIAL = {"displacement": "mindlin", "force": "mindlin/force",
                     "displacement_rescaled": "mindlin_rescale",
                     "force_rescaled": "mindlin_rescale/force"}


def _types(scenario: Scenario) -> dict[str, int]:
    used = {s.material for s in scenario.spheres}
    names = [m.name for m in scenario.materials if m.name in used]
    return {name: k + 1 for k, name in enumerate(names)}


def _contact_model(scenario: Scenario, e_engine: float, tangential: str, sphere_mat: Material,
                   other: Material, r_star: float) -> ContactModel:
    """The granular model of one contact class; ``tangential``: the Mindlin variant of the
    scenario's history (a linear spring takes ``linear_history``)."""
    law = scenario.contact
    e_x, nu_x = partner_material(sphere_mat.youngs_modulus_Pa, sphere_mat.poisson_ratio,
                                 other.youngs_modulus_Pa, other.poisson_ratio)
    e_star, g_star = lammps_moduli(e_x, nu_x)
    if law.normal_model == "hertz":
        # x_gamma_t = sqrt(k_t/S_n) (docs/engines.md#lammps-tangential-and-rolling-models)
        x_gamma_t = 2.0 * math.sqrt(g_star / e_star)
        k_t_expected = mindlin_stiffness(g_star, r_star, _expected_overlap(scenario))
        k_n = k_t = None
    else:
        x_gamma_t = 1.0
        k_n = k_t = k_t_expected = float(law.normal_stiffness_N_m)
        # k_t is constant: the total and the incremental spring are the same
        tangential = "linear_history"
    rolling = ((float(k_t_expected), 0.0, law.rolling_friction)
               if law.rolling_friction > 0.0 else None)
    return ContactModel(
        normal=law.normal_model, restitution=e_engine,
        limit_damping=not law.tension_at_separation, friction=law.friction,
        youngs_modulus=e_x, poisson_ratio=nu_x, e_eff=e_star, g_eff=g_star,
        normal_stiffness=k_n, tangential_stiffness=k_t, tangential=tangential,
        x_gamma_t=x_gamma_t if law.tangential_damping else 0.0, rolling=rolling)


def _bond_coefficients(scenario: Scenario) -> list[tuple[float, tuple[float, ...]]]:
    """Per bond: (L_b, the coefficients in :data:`BOND_COEFFICIENTS` order) of the parallel-bond
    beam mapping (docs/engines.md#lammps-bonds)."""
    bm = scenario.bond_material

    def strength(x: float) -> float:
        return UNBREAKABLE if math.isinf(x) else float(x)

    out = []
    for b in scenario.bonds:
        si, sj = scenario.sphere(b.i), scenario.sphere(b.j)
        length = math.dist(si.position_m, sj.position_m)
        rb = bm.radius_ratio * min(si.radius_m, sj.radius_m)
        area, inertia, polar = section_properties(rb)
        stiffness = bond_stiffnesses(bm.youngs_modulus_Pa, bm.poisson_ratio, rb, length)
        sig, tau = bm.tensile_strength_Pa, bm.shear_strength_Pa
        strengths = (sig * area, tau * area, tau * polar / rb, sig * inertia / rb)
        out.append((length, tuple(float(k) for k in stiffness)
                    + tuple(strength(s) for s in strengths)))
    return out


def _box(scenario: Scenario) -> tuple[float, ...]:
    """A fixed box around everything the run can reach (atoms leaving it are 'lost')."""
    r_max = max(s.radius_m for s in scenario.spheres)
    m_min = min(s.mass_kg for s in scenario.spheres)
    t = scenario.n_steps * scenario.dt_s
    v_max = max(math.hypot(*s.velocity_m_s) for s in scenario.spheres)
    # |F| of a piecewise-linear load peaks at a breakpoint or at an end of [0, t]
    f_max = sum(max(abs(ld.magnitude_N(x)) for x in (0.0, t, *ld.times_s) if x <= t)
                for ld in scenario.loads)
    a_max = math.hypot(*scenario.gravity_m_s2) + f_max / m_min
    margin = max(10.0 * r_max, 2.0 * (v_max * t + 0.5 * a_max * t * t) + 4.0 * r_max)
    box: list[float] = []
    for k in range(3):
        coords = [s.position_m[k] for s in scenario.spheres]
        coords += [w.point_m[k] for w in scenario.walls]
        box += [min(coords) - margin, max(coords) + margin]
    return tuple(box)


def _vector(v) -> Vector:
    return (float(v[0]), float(v[1]), float(v[2]))


def _plan(scenario: Scenario) -> LammpsPlan:
    """Map the scenario onto LAMMPS numbers, or raise :class:`Unsupported`."""
    law = scenario.contact
    if scenario.capillary is not None:
        raise Unsupported("LAMMPS pair granular has no liquid-bridge (capillary) model")
    tangential = LAMMPS_TANGENTIAL[engine_tangential_history(scenario, LammpsEngine)]
    zeta = damping.damping_ratio(law.restitution, law.damping_law)
    e_engine = damping.engine_restitution(zeta)
    if e_engine is None:
        raise Unsupported(f"restitution {law.restitution!r} with damping_law {law.damping_law} "
                          f"needs damping ratio {zeta:.4g} >= 1 (overdamped); LAMMPS takes the "
                          "damping only as a coefficient of restitution (damping "
                          "coeff_restitution), which cannot express it. Use a larger "
                          "restitution (a clamped contact cannot rebound below e^-2 = 0.135 "
                          "unless overdamped)")
    types = _types(scenario)
    names = list(types)
    r_min = {name: min(s.radius_m for s in scenario.spheres if s.material == name)
             for name in names}

    def model(sphere_mat: str, other: str, r_star: float) -> ContactModel:
        return _contact_model(scenario, e_engine, tangential, scenario.material(sphere_mat),
                              scenario.material(other), r_star)

    pairs = tuple(PairModel(types[a], types[b], model(a, b, r_min[a] * r_min[b]
                                                       / (r_min[a] + r_min[b])))
                  for k, a in enumerate(names) for b in names[k:])
    walls = []
    for k, w in enumerate(scenario.walls):
        axis = _axis_of(w.normal)
        for name, t in types.items():
            walls.append(WallModel(
                wall_id=w.id, index=k + 1, type=t, model=model(name, w.material, r_min[name]),
                point_m=_vector(w.point_m), normal=_vector(w.normal),
                axis=axis[0] if axis else None, sign=axis[1] if axis else 0.0))

    ordered = sorted(scenario.spheres, key=lambda s: s.id)
    zero = (0.0, 0.0, 0.0)
    spheres = tuple(SpherePlan(
        id=s.id, type=types[s.material], fixed=s.fixed, diameter_m=2 * s.radius_m,
        density_kg_m3=float(s.density_kg_m3), position_m=_vector(s.position_m),
        velocity_m_s=zero if s.fixed else _vector(s.velocity_m_s),
        angular_velocity_rad_s=zero if s.fixed else _vector(s.angular_velocity_rad_s))
        for s in ordered)

    bonds: list[BondPlan] = []
    keys: dict[tuple[float, ...], int] = {}
    for b, (length, coeff) in zip(scenario.bonds, _bond_coefficients(scenario), strict=True):
        bonds.append(BondPlan(b.i, b.j, keys.setdefault(coeff, len(keys) + 1), length, coeff))
    bm = scenario.bond_material
    bond_break = bool(bonds) and not (math.isinf(bm.tensile_strength_Pa)
                                      and math.isinf(bm.shear_strength_Pa))

    r_max = max(s.radius_m for s in scenario.spheres)
    g = scenario.gravity_m_s2
    g_mag = math.sqrt(sum(c * c for c in g))
    gravity = (g_mag, tuple(c / g_mag for c in g)) if g_mag > 0.0 else None
    loads = tuple(LoadPlan(ld.sphere_id, _vector(ld.direction), *hinge_terms(ld.times_s,
                                                                            ld.forces_N))
                  for ld in scenario.loads)
    n_steps, output_every = int(scenario.n_steps), int(scenario.output_every)
    cell = scenario.periodic
    periodic = None if cell is None else PeriodicPlan(
        lengths_m=_vector(cell.lengths_m), target_mean_stress_Pa=cell.target_mean_stress_Pa,
        gain_1_s=cell.servo_gain_1_s, max_strain_rate_1_s=cell.max_strain_rate_1_s)
    box = _box(scenario) if periodic is None else (
        0.0, periodic.lengths_m[0], 0.0, periodic.lengths_m[1], 0.0, periodic.lengths_m[2])
    return LammpsPlan(
        scenario=scenario, native=MappingProxyType(_native(scenario, zeta, e_engine, types,
                                                           pairs, walls, bonds)),
        type_materials=tuple(names), spheres=spheres, pairs=pairs, walls=tuple(walls),
        bonds=tuple(bonds), bond_break=bond_break,
        box=box, skin_m=0.5 * r_max,
        neighbor_style="nsq" if len(ordered) <= NSQ_MAX_SPHERES else "bin",
        comm_cutoff_m=(2.0 * max(b.length_m for b in bonds) + 0.5 * r_max) if bonds else None,
        gravity=gravity, loads=loads, local_damping=float(scenario.local_damping),
        dt_s=float(scenario.dt_s), n_steps=n_steps, output_every=output_every,
        thermo_every=max(output_every, n_steps // 100, 1), periodic=periodic)


def _native(scenario: Scenario, zeta: float, e_engine: float, types: dict[str, int],
            pairs, walls, bonds) -> dict[str, float | str]:
    """The parameters LAMMPS is given, in its own terms (SI): what the plan renders."""
    law = scenario.contact
    out: dict[str, float | str] = {
        "dt": scenario.dt_s, "run_steps": float(scenario.n_steps),
        "damping": "coeff_restitution", "damping_ratio": zeta, "coeff_restitution": e_engine,
        "limit_damping": "no" if law.tension_at_separation else "yes",
        **tangential_native(scenario, LammpsEngine),
    }

    def put(prefix: str, m: ContactModel) -> None:
        if m.normal == "hertz":
            out[f"{prefix}_E"] = m.youngs_modulus
            out[f"{prefix}_nu"] = m.poisson_ratio
            out[f"{prefix}_E_eff"] = m.e_eff
            out[f"{prefix}_G_eff"] = m.g_eff
        else:
            out[f"{prefix}_k_n"] = m.normal_stiffness
            out[f"{prefix}_k_t"] = m.tangential_stiffness
        out[f"{prefix}_tangential"] = m.tangential
        out[f"{prefix}_x_gamma_t"] = m.x_gamma_t
        out[f"{prefix}_mu"] = m.friction
        if m.rolling:
            for key, value in zip(("k_roll", "gamma_roll", "mu_roll"), m.rolling, strict=True):
                out[f"{prefix}_{key}"] = value

    for name, t in types.items():
        out[f"type{t}_material"] = name
    for p in pairs:
        put(f"pair_{p.i}_{p.j}", p.model)
    for w in walls:
        put(w.fix_id, w.model)
    if bonds:
        for k, b in enumerate(bonds):
            for key, value in zip(BOND_COEFFICIENTS, b.coefficients, strict=True):
                out[f"bond{k + 1}_{key}"] = value
            out[f"bond{k + 1}_r0"] = b.length_m
        out["bond_smooth"] = "no"
        out["bond_criterion"] = BOND_CRITERION
    if scenario.local_damping > 0:
        out["damping_cundall_gamma_lin"] = scenario.local_damping
        out["damping_cundall_gamma_ang"] = scenario.local_damping
    if scenario.periodic is not None:
        out["periodic.boundary"] = "p p p"
        out.update(periodic_native(scenario.periodic))
        out.update({"periodic.servo.pressure": PERIODIC_PRESSURE,
                    "periodic.servo.deform": FIX_DEFORM_SERVO})
    return out


def _equivalents(p: LammpsPlan, contact: Contact) -> Equivalents:
    """What LAMMPS makes of the plan's granular models for one contact
    (docs/engines.md#lammps-wall-materials, #lammps-granular-model-and-damping): E* and G* of
    the one (E, ν) a model is given, as if both bodies were of it; R* and meff from the atoms
    (a wall is flat and immovable; a fixed sphere is under ``fix freeze``, which makes it
    infinitely heavy); ζ from the handed e by the standard ln-e law."""
    sphere = next(s for s in p.spheres if s.id == contact.sphere_id)
    r_i = sphere.diameter_m / 2.0
    m_i = float(sphere_mass(r_i, sphere.density_kg_m3))
    if contact.with_wall:
        wall = next(w for w in p.walls if w.wall_id == contact.wall_id and w.type == sphere.type)
        model, where = wall.model, f"the wall fix {wall.fix_id}"
        r_star, m_star = r_i, m_i
        r_rule = "a wall is flat: R* = R of the atom"
        m_rule = "a wall does not move: meff = m of the atom"
    else:
        partner = next(s for s in p.spheres if s.id == contact.partner_id)
        types = sorted((sphere.type, partner.type))
        model = next(m.model for m in p.pairs if [m.i, m.j] == types)
        where = f"pair_coeff {types[0]} {types[1]}"
        r_j = partner.diameter_m / 2.0
        m_j = float(sphere_mass(r_j, partner.density_kg_m3))
        r_star = float(effective_radius(1.0 / r_i, 1.0 / r_j))
        m_star = pair_effective_mass(m_i, sphere.fixed, m_j, partner.fixed)
        r_rule = "R* = R_i R_j/(R_i + R_j) of the two atoms"
        m_rule = ("meff = m_i m_j/(m_i + m_j) of the two atoms; a fixed one is under fix "
                  "freeze, so meff = the other's m" if sphere.fixed != partner.fixed
                  else "meff = m_i m_j/(m_i + m_j) of the two atoms")
    hertz = model.normal == "hertz"
    zeta = damping.zeta_standard(model.restitution)
    overlap = evaluation_overlap(p.scenario, contact)
    if hertz:
        values = contact_values(False, overlap, e_star=model.e_eff, g_star=model.g_eff,
                                r_star=r_star, m_star=m_star, zeta=zeta)
    else:
        values = contact_values(True, overlap, r_star=r_star, m_star=m_star, zeta=zeta,
                                stiffness=model.normal_stiffness)
    rules = {
        E_STAR: (f"{where} is handed one E = {model.youngs_modulus:.6g} Pa, ν = "
                 f"{model.poisson_ratio:g}, taken as a same-material partner: "
                 "E* = E/(2(1−ν²))"),
        G_STAR: "G* = E/(4(2−ν)(1+ν)) of that same E, ν",
        R_STAR: r_rule,
        M_STAR: m_rule,
        STIFFNESS: ("hertz/material: S_n = 3/2·k_nd = 2E*√(R*δ)" if hertz else
                    f"hooke is handed k_n = {model.normal_stiffness:.6g} N/m itself"),
        DAMPING: ("damping coeff_restitution: η_n = 2√(5/6)·ζ(e)·√(S_n meff)" if hertz else
                  "damping coeff_restitution: η_n = 2ζ(e)√(meff k_n)"),
        ZETA: restitution_rule("coeff_restitution", model.restitution, p.scenario),
    }
    return Equivalents(values, {"coeff_restitution": float(model.restitution)}, rules)


# --- render: the plan as text ----------------------------------------------------------------

def _model_text(m: ContactModel) -> dict:
    """The words and numbers of ``macros.j2``'s ``granular_model``."""
    def opt(x: float | None) -> str | None:
        return None if x is None else num(x)

    return {"normal": m.normal, "restitution": num(m.restitution),
            "limit_damping": m.limit_damping, "friction": num(m.friction),
            "youngs_modulus": num(m.youngs_modulus), "poisson_ratio": num(m.poisson_ratio),
            "normal_stiffness": opt(m.normal_stiffness),
            "tangential_stiffness": opt(m.tangential_stiffness), "tangential": m.tangential,
            "x_gamma_t": num(m.x_gamma_t),
            "rolling": (dict(zip(("k_roll", "gamma_roll", "mu_roll"), map(num, m.rolling),
                                 strict=True)) if m.rolling else None)}


def _wall_text(w: WallModel) -> dict:
    entry = {"fix_id": w.fix_id, "group": w.group, "model": _model_text(w.model)}
    if w.axis is not None:
        pos = num(w.point_m["xyz".index(w.axis)])
        entry.update(style="plane", axis=w.axis, lo=pos if w.sign > 0 else "NULL",
                     hi="NULL" if w.sign > 0 else pos)
    else:
        entry.update(style="region", region_id=f"{w.fix_id}_plane",
                     point=[num(c) for c in w.point_m], normal=[num(c) for c in w.normal])
    return entry


def _render(p: LammpsPlan, engine_name: str) -> InputBundle:
    """The input script and data file from the plan alone (pure)."""
    env = template_environment("lammps", trim_blocks=False)
    bonded = p.bonded
    atom_style = "bpm/sphere" if bonded else "sphere"
    spheres = []
    for s in p.spheres:
        x, v, w = s.position_m, s.velocity_m_s, s.angular_velocity_rad_s
        spheres.append({"id": s.id, "type": s.type, "diameter": num(s.diameter_m),
                        "density": num(s.density_kg_m3),
                        "x": num(x[0]), "y": num(x[1]), "z": num(x[2]),
                        "vx": num(v[0]), "vy": num(v[1]), "vz": num(v[2]),
                        "wx": num(w[0]), "wy": num(w[1]), "wz": num(w[2])})
    bond_types = [dict(type=t, **{k: num(c) for k, c in zip(BOND_COEFFICIENTS, coeff,
                                                             strict=True)})
                  for t, coeff in p.bond_types.items()]
    bonds = [{"type": b.type, "i": b.i, "j": b.j} for b in p.bonds]
    walls = [_wall_text(w) for w in p.walls]
    gravity = ({"magnitude": num(p.gravity[0]), "direction": [num(c) for c in p.gravity[1]]}
               if p.gravity else None)
    loads = [{"sphere_id": ld.sphere_id, "direction": [num(c) for c in ld.direction],
              "expression": load_expression(ld.first, ld.hinges)} for ld in p.loads]

    columns = ["id", "x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz",
               "f_contact_force[1]", "f_contact_force[2]", "f_contact_force[3]"]
    if bonded:
        columns.append("c_nbond")
    for w in walls:
        columns += [f"f_{w['fix_id']}[{k}]" for k in (1, 2, 3, 4)]
    mobile = [s.id for s in p.spheres if not s.fixed]
    fixed = [s.id for s in p.spheres if s.fixed]
    context = {
        "atom_style": atom_style, "bonded": bonded, "data_file": DATA_FILE,
        "mobile_ids": _id_list(mobile) if mobile else "0",
        "fixed_ids": _id_list(fixed) if fixed else "",
        "types": [{"type": k + 1} for k in range(len(p.type_materials))],
        "pair_coeffs": [{"i": q.i, "j": q.j, "model": _model_text(q.model)} for q in p.pairs],
        "skin": num(p.skin_m), "neighbor_style": p.neighbor_style,
        "bond_types": bond_types, "bond_break": "yes" if p.bond_break else "no", "walls": walls,
        "comm_cutoff": num(p.comm_cutoff_m) if p.comm_cutoff_m is not None else None,
        "gravity": gravity, "loads": loads,
        "local_damping": num(p.local_damping) if p.local_damping > 0 else None,
        "integrator": "nve/bpm/sphere" if bonded else "nve/sphere",
        "pair_contacts": len(p.spheres) > 1, "output_every": p.output_every,
        "contacts_file": CONTACTS_FILE, "broken_file": BROKEN_FILE,
        "particles_file": PARTICLES_FILE, "particle_columns": " ".join(columns),
        "dt": num(p.dt_s), "n_steps": p.n_steps, "thermo_every": p.thermo_every,
        "boundary": "f f f" if p.periodic is None else "p p p",
        "periodic": None if p.periodic is None else servo_numbers(
            p.periodic.lengths_m, p.periodic.target_mean_stress_Pa, p.periodic.gain_1_s,
            p.periodic.max_strain_rate_1_s, num),
        "cell_file": CELL_FILE,
    }
    data_context = {"spheres": spheres, "n_types": len(p.type_materials), "bonded": bonded,
                    "bonds": bonds, "bond_types": bond_types, "atom_style": atom_style,
                    "box": [num(b) for b in p.box]}
    files = {INPUT_FILE: env.get_template("in.lammps.j2").render(**context),
             DATA_FILE: env.get_template("spheres.data.j2").render(**data_context)}
    files.update(scenario_file(p.scenario))
    return InputBundle(engine=engine_name, files=files, entry=INPUT_FILE)


class LammpsEngine(Engine):
    name = "lammps"
    display_name = "LAMMPS"
    # GRANULAR gran_sub_mod_tangential.cpp, granular_model.cpp (docs/engines.md#tangential-rules)
    tangential_rule = TangentialRule(cap="total", frame="project_keep_length",
                                     levers="full_radius", limit="sampled",
                                     native_history="displacement")
    tangential_source = "tangential mindlin, mindlin/force, mindlin_rescale, mindlin_rescale/force"
    executable_names = ("lmp",)
    install_hint = ("install the PyPI wheels lammps==2025.7.22.4.0 and mpich==5.0.2 into the "
                    "Python environment that runs the workbench, or set [engines.lammps] "
                    "executable in the workbench config")
    default_timeout_s = 600.0
    max_steps = 2**31 - 1  # "run N": "Invalid run command N value" beyond a 32-bit integer
    #: measured here: start-up 0.25 s, 22 µs per step of a sphere pair, 1.5e6 particle-steps/s
    #: in a settled bed
    speed = (0.25, 2.2e-5, 1.5e6)
    style = ("tab:green", ":")
    models = {"bond_failure": ModelChoice(
        "additive", "BPM bond_style bpm/rotational breaks a bond when " + BOND_CRITERION
        + ": one additive criterion of the normal and shear forces and the bending and "
        "twisting moments, each over its strength (docs/engines.md#lammps-bonds)")}
    mpi = True
    periodic_cell = True

    def __init__(self, profile=None) -> None:
        super().__init__(profile)
        self._packages: tuple[str, ...] = ()

    # --- locating the wheel's binary and its MPI library ---------------------------------
    @staticmethod
    def wheel_package_dir() -> Path | None:
        """The installed ``lammps`` package folder (lmp and liblammps.so live there)."""
        spec = importlib.util.find_spec("lammps")
        if spec is None or not spec.submodule_search_locations:
            return None
        return Path(list(spec.submodule_search_locations)[0])

    @staticmethod
    def mpi_library_dir() -> Path:
        """The folder with ``libmpi.so.12`` from the mpich wheel (``<prefix>/lib``)."""
        try:
            for f in importlib.metadata.files("mpich") or ():
                if f.name.startswith("libmpi.so"):
                    return Path(f.locate()).resolve().parent
        except importlib.metadata.PackageNotFoundError:
            pass
        return Path(sys.prefix) / "lib"

    @staticmethod
    def mpi_launcher(n_ranks: int) -> list[str]:
        """A launcher prefix for ``n_ranks`` MPI ranks: the mpich wheel's mpiexec."""
        return [str(Path(sys.prefix) / "bin" / "mpiexec"), "-n", str(int(n_ranks))]

    def executable(self) -> str | None:
        if self.profile.executable:
            return self.profile.executable
        pkg = self.wheel_package_dir()
        if pkg is not None and (pkg / "lmp").is_file():
            return str(pkg / "lmp")
        return None

    def identity_files(self) -> list[Path]:
        """lmp and the liblammps.so beside it (the wheel's library holds the physics)."""
        files = super().identity_files()
        if files and (files[0].parent / "liblammps.so").exists():
            files.append(files[0].parent / "liblammps.so")
        return files

    def launch(self) -> Launch:
        """The profile's launcher, environment and threads, with the wheel's libraries (the
        mpich wheel's libmpi, liblammps) in front of LD_LIBRARY_PATH: never the user's job."""
        launch = super().launch()
        env = dict(launch.env)
        dirs = [str(self.mpi_library_dir())]
        pkg = self.wheel_package_dir()
        if pkg is not None:
            dirs.append(str(pkg))
        if env.get("LD_LIBRARY_PATH"):
            dirs.append(env["LD_LIBRARY_PATH"])
        env["LD_LIBRARY_PATH"] = os.pathsep.join(dirs)
        return Launch(launch.launcher, env, launch.threads)

    def _detect_version(self, exe: str) -> str:
        """The version from ``lmp -h``, and the build's packages (kept with the availability,
        so probed once)."""
        out = probe([exe, "-h"], env=dict(self.launch().env), timeout_s=self.probe_timeout_s)
        text = out.stdout
        m = re.search(r"Large-scale Atomic/Molecular Massively Parallel Simulator - (.+)", text)
        if out.returncode != 0 or not m:
            tail = (out.stderr or out.stdout).strip().splitlines()[-3:]
            raise ValueError(f"'{exe} -h' exited {out.returncode}: {' | '.join(tail)}")
        pk = re.search(r"Installed packages:\s*\n(.*?)\n\s*\n", text, re.S)
        self._packages = tuple(pk.group(1).split()) if pk else ()
        if "GRANULAR" not in self._packages:
            raise ValueError(f"{exe} was built without the GRANULAR package")
        return m.group(1).strip()

    def packages(self) -> tuple[str, ...]:
        """The installed build's packages (``lmp -h``, probed once with the availability);
        empty when LAMMPS is not available."""
        self.availability()
        return self._packages

    def capabilities(self) -> list[str]:
        caps = super().capabilities()
        if not self.available():
            return caps
        packages = self.packages()
        return ([p for p in ("GRANULAR", "BPM") if p in packages]
                + [f for f in FEATURES if f != "bonds" or "BPM" in packages] + caps)

    # --- plan and render (pure) ------------------------------------------------------------
    def naive_input(self, scenario: Scenario) -> naive.NaiveInput:
        """From the LAMMPS manual: the wall fix given the particle's E and ν, e handed to
        ``damping coeff_restitution`` as it is, and no ``limit_damping`` (its default)."""
        return naive.combine(scenario, naive.wall_of_sphere_material, naive.standard_damping,
                             lambda s: naive.default_tension(s, "limit_damping"))

    def plan(self, scenario: Scenario) -> LammpsPlan:
        return naive.translate(scenario, self.naive_input, _plan)

    def supports(self, scenario: Scenario) -> Support:
        """The plan's answer, then the build's: bonds need the BPM package."""
        support = super().supports(scenario)
        if support and scenario.bonds:
            packages = self.packages()
            if packages and "BPM" not in packages:
                return Support(False, "this LAMMPS build lacks the BPM package (bonds)")
        return support

    def contact_equivalents(self, plan: Plan, contact: Contact) -> Equivalents:
        assert isinstance(plan, LammpsPlan)
        return _equivalents(plan, contact)

    def render_plan(self, plan: Plan) -> InputBundle:
        assert isinstance(plan, LammpsPlan)
        return _render(plan, self.name)

    # --- run -------------------------------------------------------------------------------
    def command(self, bundle: InputBundle, workdir: Path) -> list[str]:
        exe = self.executable()
        if exe is None:
            raise InputError("lammps executable", None, self.install_hint)
        return [exe, "-in", bundle.entry, "-log", LOG_FILE, "-nocite", "-echo", "none"]

    def check_output(self, record: RunRecord) -> None:
        marker = self.find_marker(record.workdir, UNSTABLE_MARKERS,
                                  files=(STDOUT_FILE, STDERR_FILE, LOG_FILE))
        if marker:
            raise UnstableRun(f"LAMMPS reports a numerical blow-up: {marker!r}",
                              **self.evidence(record))
        super().check_output(record)

    def stepping_time(self, workdir: Path) -> tuple[float | None, str]:
        return stepping_time_from_log(Path(workdir) / LOG_FILE)

    # --- read ------------------------------------------------------------------------------
    def read(self, workdir: Path) -> Trajectory:
        workdir = Path(workdir)
        scenario = self.scenario_of(workdir)
        evidence = dict(engine=self.name, run_dir=workdir, stderr_tail=output_tail(workdir))
        path = workdir / PARTICLES_FILE
        if not path.exists() or path.stat().st_size == 0:
            raise ParseError(f"{PARTICLES_FILE} missing or empty", **evidence)
        try:
            frames = read_dump(path)
        except (ValueError, IndexError) as exc:
            raise ParseError(f"{PARTICLES_FILE} is unreadable: {exc}", **evidence) from exc
        if not frames:
            raise ParseError(f"{PARTICLES_FILE} holds no output step", **evidence)
        dt = scenario.dt_s
        table = []
        for step, header, data in frames:
            col = {name: data[:, k] for k, name in enumerate(header)}
            table.append((step, col))
        particles = pd.DataFrame({
            "t_s": np.concatenate([np.full(len(c["id"]), s * dt) for s, c in table]),
            "id": np.concatenate([c["id"] for _, c in table]).astype("int64"),
            **{out: np.concatenate([c[src] for _, c in table]) for out, src in (
                ("x_m", "x"), ("y_m", "y"), ("z_m", "z"), ("vx_m_s", "vx"), ("vy_m_s", "vy"),
                ("vz_m_s", "vz"), ("wx_rad_s", "omegax"), ("wy_rad_s", "omegay"),
                ("wz_rad_s", "omegaz"), ("fx_N", "f_contact_force[1]"),
                ("fy_N", "f_contact_force[2]"), ("fz_N", "f_contact_force[3]"))}})
        bonds = self._read_bonds(workdir, scenario, table, evidence)
        cell = self._read_cell(workdir, scenario, evidence)
        contacts = self._read_contacts(workdir, scenario, table, bonds, cell)
        energy = mechanical_energy(particles, scenario)
        return Trajectory(particles=particles, contacts=contacts, bonds=bonds, energy=energy,
                          **({} if cell is None else {"cell": cell}))

    def _read_cell(self, workdir, scenario, evidence) -> pd.DataFrame | None:
        """The cell table of a periodic run from ``fix print``'s file (step, the box lengths
        after the step's deformation, Pxx Pyy Pzz of the servo's pressure); None otherwise."""
        if scenario.periodic is None:
            return None
        return read_cell_table(workdir / CELL_FILE, scenario.dt_s, evidence)

    def _read_bonds(self, workdir, scenario, table, evidence) -> pd.DataFrame | None:
        if not scenario.bonds:
            return None
        broken_at: dict[tuple[int, int], int] = {}
        path = workdir / BROKEN_FILE
        if path.exists():
            for _, _, data in read_dump(path, local=True):
                for step, a, b in data:
                    key = (int(min(a, b)), int(max(a, b)))
                    broken_at[key] = min(broken_at.get(key, int(step)), int(step))
        rows = []
        for step, col in table:
            for b in scenario.bonds:
                key = (min(b.i, b.j), max(b.i, b.j))
                rows.append((step * scenario.dt_s, b.i, b.j,
                             not (key in broken_at and broken_at[key] <= step)))
            n_intact = sum(r[3] for r in rows[-len(scenario.bonds):])
            if "c_nbond" in col and int(round(col["c_nbond"].sum())) != 2 * n_intact:
                raise ParseError(f"broken-bond record disagrees with the bond count at step "
                                 f"{step}: {int(round(col['c_nbond'].sum())) // 2} bonds intact, "
                                 f"{n_intact} per {BROKEN_FILE}", **evidence)
        return pd.DataFrame(rows, columns=["t_s", "i", "j", "intact"])

    def _read_contacts(self, workdir, scenario, table, bonds, cell=None) -> pd.DataFrame:
        """The contacts table with the force vector on sphere i by body j
        (docs/engines.md#per-contact-forces). A wall contact is flagged in its fix's
        ``contacts`` array, whose columns 2-4 are the force the wall put on the atom in the
        step. A sphere pair (a, b) = (patom1, patom2) of ``compute pair/local`` carries
        ``force``, the normal force on a along n = (x_a - x_b)/dist (repulsive positive), and
        p1-p3, the tangential force vector on a, both recomputed at the output step; i is the
        smaller id, so the vector is negated when a > b (a pair can come either way under
        MPI). In a periodic box (``cell``: its table) x_a - x_b is the minimum image with the
        box's lengths of that step: pair/local lists a pair across a face once, with b's
        image, whose centre the dump does not hold."""
        rows = []
        radius = {s.id: s.radius_m for s in scenario.spheres}
        dt = scenario.dt_s
        walls = self.plan(scenario).walls
        positions = {}
        for step, col in table:
            ids = col["id"].astype(int)
            pos = np.column_stack([col["x"], col["y"], col["z"]])
            positions[step] = dict(zip(ids.tolist(), pos, strict=True))
            for w in walls:
                flag = col[f"f_{w.fix_id}[1]"]
                force = np.column_stack([col[f"f_{w.fix_id}[{k}]"] for k in (2, 3, 4)])
                n = np.asarray(w.normal)
                for k in np.nonzero(flag != 0.0)[0]:
                    fn = float(force[k] @ n)
                    ft = float(np.linalg.norm(force[k] - fn * n))
                    overlap = radius[ids[k]] - float((pos[k] - np.asarray(w.point_m)) @ n)
                    rows.append((step * dt, int(ids[k]), w.wall_id, overlap, fn, ft,
                                 *force[k].tolist()))
        path = workdir / CONTACTS_FILE
        if path.exists() and len(scenario.spheres) > 1:
            intact = set()
            if bonds is not None:
                for t, i, j, ok in bonds.itertuples(index=False):
                    if ok:
                        intact.add((round(t / dt), min(i, j), max(i, j)))
            for step, _, data in read_dump(path, local=True):
                if not len(data):
                    continue
                a, b = data[:, 0].astype(int), data[:, 1].astype(int)
                dist, force, ft = data[:, 2], data[:, 3], data[:, 4]
                i, j = np.minimum(a, b), np.maximum(a, b)
                overlap = (np.array([radius[k] for k in i.tolist()])
                           + np.array([radius[k] for k in j.tolist()]) - dist)
                keep = (overlap > 0.0) & np.array([(step, p, q) not in intact for p, q
                                                   in zip(i.tolist(), j.tolist(), strict=True)])
                at = positions[step]
                # a lost atom has no position in the frame: its pairs are left out (the
                # sanity stage reports the loss)
                present = np.array([p in at and q in at for p, q in zip(a.tolist(), b.tolist(),
                                                                         strict=True)], bool)
                keep = keep & present
                nowhere = np.zeros(3)
                branch = (np.array([at.get(k, nowhere) for k in a.tolist()]).reshape(-1, 3)
                          - np.array([at.get(k, nowhere) for k in b.tolist()]).reshape(-1, 3))
                if cell is not None:
                    # a pair across a face of the periodic box meets b's image
                    evidence = {"engine": self.name, "run_dir": workdir,
                                "stderr_tail": output_tail(workdir)}
                    branch = minimum_image(branch, lengths_at(cell, [step], dt, CONTACTS_FILE,
                                                              evidence)[0])[0]
                on_a = force[:, None] * branch / dist[:, None] + data[:, 5:8]
                on_i = np.where((a == i)[:, None], on_a, -on_a)[keep]
                rows.extend(zip(np.full(int(keep.sum()), step * dt), i[keep].tolist(),
                                j[keep].tolist(), overlap[keep], force[keep], ft[keep],
                                *on_i.T, strict=True))
        return pd.DataFrame(rows, columns=[*CONTACT_COLUMNS, *CONTACT_FORCE_COLUMNS]).astype(
            dict.fromkeys(CONTACT_FORCE_COLUMNS, float)).sort_values(["t_s", "i", "j"],
                                                                     kind="stable")


def _id_list(ids: list[int]) -> str:
    """Sphere ids as LAMMPS id ranges (``1:5 7``)."""
    parts, start = [], None
    for k, i in enumerate(ids):
        if start is None:
            start = i
        if k + 1 == len(ids) or ids[k + 1] != i + 1:
            parts.append(str(start) if start == i else f"{start}:{i}")
            start = None
    return " ".join(parts)


def read_dump(path: Path, local: bool = False) -> list[tuple[int, list[str], np.ndarray]]:
    """A LAMMPS text dump (custom or local) as (step, column names, rows) per output step."""
    lines = Path(path).read_text().split("\n")
    frames = []
    k = 0
    count_item = "ITEM: NUMBER OF ENTRIES" if local else "ITEM: NUMBER OF ATOMS"
    data_item = "ITEM: ENTRIES" if local else "ITEM: ATOMS"
    while k < len(lines):
        if lines[k].startswith("ITEM: TIMESTEP"):
            step = int(lines[k + 1])
            if lines[k + 2].strip() != count_item:
                raise ValueError(f"unexpected dump layout at line {k + 3}: {lines[k + 2]!r}")
            n = int(lines[k + 3])
            header_line = lines[k + 8]
            if not header_line.startswith(data_item):
                raise ValueError(f"unexpected dump layout at line {k + 9}: {header_line!r}")
            header = header_line.split()[2:]
            body = lines[k + 9: k + 9 + n]
            if len(body) < n:
                raise ValueError(f"step {step}: {len(body)} of {n} rows (truncated file)")
            data = (np.array([row.split() for row in body], dtype=float) if n
                    else np.zeros((0, len(header))))
            frames.append((step, header, data))
            k += 9 + n
        else:
            k += 1
    return frames


ENGINE_CLASS = LammpsEngine
