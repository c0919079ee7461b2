"""LIGGGHTS-PUBLIC 3.8 adapter (Debian package ``liggghts``, command ``liggghts``).

How a :class:`~workbench.scenario.Scenario` is expressed (docs/engines.md#liggghts): ``plan``
puts every number LIGGGHTS is given into a :class:`LiggghtsPlan`, ``render_plan`` writes it.

* ``units si`` + ``hard_particles yes`` (LIGGGHTS refuses E > 1e9 Pa without it), ``atom_style
  granular``, ``atom_modify map array``, ``communicate single vel yes``, ``newton off``,
  ``neigh_modify delay 0``, ``boundary m m m`` (``p p p`` for a periodic cell, below;
  shrink-wrapped: no sphere is ever outside the box, so a blow-up shows as energy growth or
  non-finite numbers, never as silently lost atoms; lost atoms are an error anyway,
  ``thermo_modify lost error``). Spheres come from a data file (ids,
  types, diameters, densities, positions, velocities and angular velocities), so the input scales
  to thousands of spheres (docs/engines.md#liggghts-input-conventions).
* Materials per atom type with ``fix property/global``. Hertz: one type per sphere material plus
  one type per wall material; LIGGGHTS mixes (E, ν) of the two types by the compliance sums of
  ``own_solver.materials.contact_moduli`` (docs/theory.md#how-the-engines-mix-the-moduli), so a
  finite wall material is given as it is. A rigid wall (E = inf) is a wall type with E_w =
  ``RIGID_WALL_FACTOR`` x the largest sphere E: the wall's compliance is then below half an ulp
  of the sphere's, and Y*, G* round to exactly the rigid-wall values in double precision
  (docs/engines.md#liggghts-wall-materials).
* Hertz damping: LIGGGHTS derives its damping from ``coefficientRestitution`` by the standard
  law, so the engine is given e_engine = ``engine_restitution(damping_ratio(e, law))`` (for
  ``standard`` exactly e). LIGGGHTS refuses e_engine <= 0.05; e = 1 gives no damping
  (docs/engines.md#liggghts-hertz-model).
* Hooke with a given k_n: ``model hooke/stiffness`` with ``kn``, ``kt`` = k_n and ``gamman`` =
  ``gammat`` = 2 zeta sqrt(k_n / m*) per type pair (LIGGGHTS multiplies gamma by the contact's
  m*). m* must then be a property of the type pair: spheres get one type per (material, mass,
  fixed) class; a wall contact has m* = m_i, a contact with a fixed sphere m* = m of the moving
  one (docs/engines.md#liggghts-hooke-model).
* ``tension_at_separation=false`` -> ``limitForce on`` on the pair style and on every wall;
  ``tangential_damping`` -> ``tangential_damping on|off``; rolling resistance ->
  ``rolling_friction epsd2`` on both (docs/engines.md#liggghts-tangential-and-rolling-models).
* Walls: ``fix wall/gran ... primitive type T xplane|yplane|zplane c``, one per wall. A primitive
  plane acts on both of its sides, so every sphere must start on the side its normal points to.
  Walls that are not axis-aligned are unsupported (no mesh walls here).
* Fixed spheres: ``fix freeze`` (force and torque zeroed every step, never integrated, velocity
  set to zero); LIGGGHTS' pair style then treats them as infinitely heavy (meff = mass of the
  moving partner), like a wall.
* Gravity: ``fix gravity``; loads: ``fix addforce`` with equal-style variables, the
  piecewise-linear magnitude written as the hinge sum of ``own_solver.loads.hinge_terms`` in
  t = step*dt, which is :meth:`Load.magnitude_N` exactly
  (docs/engines.md#liggghts-fixed-spheres-gravity-and-loads).
* Output: ``dump custom`` every ``output_every`` steps with 17 significant digits, sorted by id,
  plus a ``write_dump`` of the last step when it is not a multiple of ``output_every``. A dump is
  written at the end of a step, after the forces of the new positions and the second velocity
  half-step, so x, v, omega and f of a row are all at t = step*dt. The force is ``fix
  store/force`` placed after the walls and before gravity, loads and freeze: the contact force
  (pair + walls) only, also for fixed spheres (docs/engines.md#liggghts-output-and-realignment).
* Contacts: sphere pairs from ``compute pair/gran/local id force delta`` dumped local at the same
  steps (the force on the first atom, recomputed at the output step, and the overlap); walls
  from ``store_force yes`` on every wall fix, the force the wall exerted on each atom in the
  step, in the particle dump. The table holds the force vector on sphere i by body j
  (docs/engines.md#per-contact-forces).
* Periodic cell (docs/engines.md#liggghts-periodic-box): ``boundary p p p`` on the box [0, L);
  at the end of every step ``fix ave/time`` stores ``compute pressure <temp> virial`` (the pair
  virial of the step's forces), an equal-style variable clips g (p − p*)/p* (by comparisons:
  LIGGGHTS' variables have no ternary), and ``fix deform ... variable ... remap x`` makes each
  length L (1 + rate dt); ``fix print`` writes the cell table at the dump steps, ``run 0`` and
  ``print`` its row at step 0. The centres' branch across a face is their minimum image.

Unsupported (``plan`` raises :class:`~workbench.engines.base.Unsupported` with the reason): bonds,
local damping, capillary bridges, non-axis-aligned walls, spheres behind a wall, materials
outside LIGGGHTS' sanity limits (E >= 5e6 Pa, nu in [0, 0.5]), a restitution whose engine value
is <= 0.05 or overdamped (Hertz), more than ``MAX_TYPES`` atom types.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import math
import os
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import jinja2
import numpy as np
import pandas as pd

from own_solver.damping import zeta_from_restitution
from own_solver.loads import hinge_terms
from own_solver.materials import contact_moduli, effective_radius, sphere_mass
from own_solver.normal import hertz_force
from own_solver.periodic import minimum_image
from own_solver.tangential import TangentialRule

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
    restitution_rule,
)
from ..errors import EngineRunError, ParseError, UnstableRun
from ..scenario import PeriodicCell, Scenario
from ..trajectory import CONTACT_FORCE_COLUMNS, Trajectory, mechanical_energy
from . import naive
from .base import (
    Engine,
    InputBundle,
    Plan,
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
from .process import RunRecord, output_tail, probe
from .templates import template_environment

ENTRY_FILE = "in.liggghts"
DATA_FILE = "spheres.data"
DUMP_FILE = "particles.dump"
FINAL_DUMP_FILE = "final.dump"
CONTACTS_FILE = "contacts.dump"
FINAL_CONTACTS_FILE = "final_contacts.dump"
LOG_FILE = "log.liggghts"
#: A row of the cell table as LIGGGHTS prints it (``read_cell_table``'s columns): immediate
#: variables, which LIGGGHTS writes with 20 significant digits (exact doubles).
CELL_ROW = ("$(step) $(lx) $(ly) $(lz) $(f_servo_pressure[2]) $(f_servo_pressure[3]) "
            "$(f_servo_pressure[4])")

#: E_w / max(E_sphere) for a rigid wall: (1 - nu_w^2)/E_w is then < 2e-18 of (1 - nu^2)/E, far
#: below half an ulp (1.1e-16), so LIGGGHTS' mixed Y* and G* are exactly the rigid-wall values.
RIGID_WALL_FACTOR = 1e18
#: LIGGGHTS' own sanity limits in SI (src/global_properties.cpp).
MIN_YOUNGS_MODULUS_PA = 5e6
MIN_RESTITUTION = 0.05
#: peratomtypepair tables grow as n^2; Hooke needs one type per (material, mass, fixed) class.
MAX_TYPES = 64

VERSION_RE = re.compile(r"LIGGGHTS \(Version (LIGGGHTS-\S+ [0-9][0-9.]*)")
#: Error lines that mean a numerical blow-up rather than bad input.
UNSTABLE_RE = re.compile(r"Lost atoms|unstable|Non-numeric|Out of range atoms|"
                         r"Too many neighbor bins|Domain too large", re.IGNORECASE)
AXES = ("x", "y", "z")
DUMP_COLUMNS = ("id", "x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz",
                "f_contact_force[1]", "f_contact_force[2]", "f_contact_force[3]")
#: How the periodic servo measures (deforms: cell_table.FIX_DEFORM_SERVO) (native parameters,
#: docs/engines.md#liggghts-periodic-box).
PERIODIC_PRESSURE = ("compute pressure <temp> virial (the pair virial pair gran tallies for the "
                     "step's forces over the box they were computed in; no kinetic part), "
                     "stored by fix ave/time 1 1 1 at the end of every step")
#: ``compute pair_contacts all pair/gran/local id force delta`` as dumped: the two atom ids (a, b)
#: (column 3, the periodic flag, is left out), the contact force on atom a, the overlap.
CONTACT_DUMP_COLUMNS = ("c_pair_contacts[1]", "c_pair_contacts[2]", "c_pair_contacts[4]",
                        "c_pair_contacts[5]", "c_pair_contacts[6]", "c_pair_contacts[7]")
PARTICLE_FROM_DUMP = {"x": "x_m", "y": "y_m", "z": "z_m", "vx": "vx_m_s", "vy": "vy_m_s",
                      "vz": "vz_m_s", "omegax": "wx_rad_s", "omegay": "wy_rad_s",
                      "omegaz": "wz_rad_s", "f_contact_force[1]": "fx_N",
                      "f_contact_force[2]": "fy_N", "f_contact_force[3]": "fz_N"}

Vector = tuple[float, float, float]
Matrix = tuple[tuple[float, ...], ...]


# --- formatting: typed numbers only ----------------------------------------------------------
def num(value: object) -> str:
    """A finite float in Python's shortest exact form (repr), or an int; never a string."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise TypeError(f"template value must be a number, got {value!r}")
    if isinstance(value, int | np.integer):
        return str(int(value))
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"template value must be finite, got {value!r}")
    return repr(value)


def on_off(flag: bool) -> str:
    return "on" if flag else "off"


# --- the plan: every number LIGGGHTS is given, in SI -----------------------------------------
@dataclass(frozen=True)
class AtomType:
    index: int
    label: str
    youngs_Pa: float
    poisson: float
    role: str  # "sphere" | "wall"
    mass_kg: float | None = None  # Hooke classes only
    fixed: bool = False


@dataclass(frozen=True)
class Atom:
    """One sphere as a LIGGGHTS atom (a row of the data file)."""

    atom_id: int
    type: int
    diameter_m: float
    density_kg_m3: float
    position_m: Vector
    velocity_m_s: Vector  # zero for a fixed sphere
    omega_rad_s: Vector


@dataclass(frozen=True)
class WallPlan:
    id: int
    type: int
    plane: str  # xplane | yplane | zplane
    coord: float
    side: str  # +x, -z, ...


@dataclass(frozen=True)
class LoadPlan:
    """A load as ``fix addforce``: direction x (F_0 + Σ Δs_k [t > t_k] (t − t_k))."""

    sphere_id: int
    atom_id: int
    direction: Vector
    first_N: float
    hinges: tuple[tuple[float, float], ...]  # (Δs_k in N/s, t_k in s), own_solver.loads


@dataclass(frozen=True)
class LiggghtsPlan(Plan):
    model: str  # "hertz" | "hooke/stiffness"
    types: tuple[AtomType, ...]
    sphere_types: tuple[int, ...]  # per scenario sphere, in order
    atoms: tuple[Atom, ...]
    walls: tuple[WallPlan, ...]
    zeta: float
    friction: float
    rolling_friction: float  # rolling_friction epsd2 when > 0
    tangential_damping: bool
    limit_force: bool
    e_engine: float | None  # Hertz only: coefficientRestitution
    kn: float | None  # Hooke only (kt = kn)
    gamman: Matrix | None  # Hooke only, per type pair (1/s)
    gammat: Matrix | None  # Hooke only: gamman, or zero without tangential damping
    gravity: tuple[float, Vector] | None  # (|g|, unit direction)
    loads: tuple[LoadPlan, ...]
    box_m: tuple[tuple[float, float], ...]  # (lo, hi) per axis
    skin_m: float
    dt_s: float
    n_steps: int
    output_every: int
    thermo_every: int
    #: the periodic cell and its servo (``boundary p p p`` on the box [0, L)), None otherwise
    periodic: PeriodicCell | None = None

    @property
    def hertz(self) -> bool:
        return self.model == "hertz"

    @property
    def boundary(self) -> str:
        return "m m m" if self.periodic is None else "p p p"

    @property
    def final_dump(self) -> bool:
        """The last step is not a multiple of output_every: it is dumped separately."""
        return self.n_steps % self.output_every != 0

    @property
    def fixed_atoms(self) -> tuple[int, ...]:
        return tuple(a.atom_id for a, s in zip(self.atoms, self.scenario.spheres, strict=True)
                     if s.fixed)

    @property
    def mobile_atoms(self) -> tuple[int, ...]:
        return tuple(a.atom_id for a, s in zip(self.atoms, self.scenario.spheres, strict=True)
                     if not s.fixed)


def _refuse_models(scenario: Scenario) -> None:
    if scenario.bonds or scenario.bond_material is not None:
        raise Unsupported("LIGGGHTS-PUBLIC 3.8 has no breakable bond model (only bond_style "
                          "harmonic, central and unbreakable)")
    if scenario.capillary is not None:
        raise Unsupported("LIGGGHTS' capillary model (cohesion easo/capillary/viscous) is the "
                          "Soulie et al. law, not the Willett law of the scenario")
    if scenario.local_damping > 0.0:
        raise Unsupported("LIGGGHTS-PUBLIC 3.8 has no Cundall local (non-viscous) damping; "
                          "fix viscous is a velocity-proportional drag, a different model")
    engine_tangential_history(scenario, LiggghtsEngine)


def _wall_plane(wall) -> tuple[str, int, float]:
    """The axis, sign and coordinate of an axis-aligned wall, else Unsupported."""
    n = wall.normal
    for k, axis in enumerate(AXES):
        others = [abs(n[j]) for j in range(3) if j != k]
        if abs(abs(n[k]) - 1.0) <= 1e-12 and max(others) <= 1e-12:
            return f"{axis}plane", (1 if n[k] > 0 else -1), float(wall.point_m[k])
    raise Unsupported(f"wall {wall.id} has normal {n}, which is not axis-aligned; LIGGGHTS "
                      "primitive walls are xplane/yplane/zplane only (mesh walls are not "
                      "implemented in this adapter)")


def _sphere_types(scenario: Scenario, hertz: bool) -> tuple[list[AtomType], list[int]]:
    """Hertz: one type per sphere material; Hooke: one per (material, mass, fixed) class."""
    types: list[AtomType] = []
    keys: dict[tuple, int] = {}
    sphere_types = []
    for s in scenario.spheres:
        mat = scenario.material(s.material)
        key = (s.material,) if hertz else (s.material, s.mass_kg, s.fixed)
        if key not in keys:
            keys[key] = len(types) + 1
            label = (f"sphere material {s.material}" if hertz else
                     f"sphere material {s.material}, mass {s.mass_kg!r} kg"
                     + (", fixed" if s.fixed else ""))
            types.append(AtomType(len(types) + 1, label, float(mat.youngs_modulus_Pa),
                                  float(mat.poisson_ratio), "sphere",
                                  None if hertz else s.mass_kg, s.fixed))
        sphere_types.append(keys[key])
    return types, sphere_types


def _walls(scenario: Scenario, types: list[AtomType]) -> list[WallPlan]:
    """One primitive wall per wall and one wall type per wall material (appended to types)."""
    e_max = max(t.youngs_Pa for t in types)
    wall_keys: dict[str, int] = {}
    walls = []
    for w in scenario.walls:
        plane, sign, coord = _wall_plane(w)
        k = AXES.index(plane[0])
        for s in scenario.spheres:
            if (s.position_m[k] - coord) * sign <= 0.0:
                raise Unsupported(f"sphere {s.id} starts on the back side of wall {w.id}; a "
                                  "LIGGGHTS primitive wall acts on both sides, so it would push "
                                  "the sphere the other way")
        if w.material not in wall_keys:
            mat = scenario.material(w.material)
            if mat.rigid:
                nu = mat.poisson_ratio if 0.0 <= mat.poisson_ratio <= 0.5 else 0.0
                types.append(AtomType(len(types) + 1, f"rigid wall material {w.material} "
                                      f"(E_w = {RIGID_WALL_FACTOR:g} x max sphere E)",
                                      RIGID_WALL_FACTOR * e_max, float(nu), "wall"))
            else:
                types.append(AtomType(len(types) + 1, f"wall material {w.material}",
                                      float(mat.youngs_modulus_Pa), float(mat.poisson_ratio),
                                      "wall"))
            wall_keys[w.material] = len(types)
        walls.append(WallPlan(w.id, wall_keys[w.material], plane, coord,
                              "+" + plane[0] if sign > 0 else "-" + plane[0]))
    return walls


def _hertz_restitution(scenario: Scenario, types: list[AtomType], zeta: float) -> float:
    """coefficientRestitution for LIGGGHTS' standard-law damping, within its sanity limits."""
    law = scenario.contact
    for t in types:
        if t.youngs_Pa < MIN_YOUNGS_MODULUS_PA:
            raise Unsupported(f"{t.label}: E = {t.youngs_Pa:g} Pa is below LIGGGHTS' "
                              f"limit youngsModulus >= {MIN_YOUNGS_MODULUS_PA:g} Pa (SI)")
        if not 0.0 <= t.poisson <= 0.5:
            raise Unsupported(f"{t.label}: nu = {t.poisson:g} is outside LIGGGHTS' limit "
                              "0 <= poissonsRatio <= 0.5")
    if law.damping_law == "standard":
        e_engine = float(law.restitution)
    else:
        e_engine = damping.engine_restitution(zeta)
    if e_engine is None:
        raise Unsupported(f"restitution {law.restitution!r} with damping_law="
                          f"{law.damping_law} needs an overdamped contact (zeta = "
                          f"{zeta:.6g} >= 1), which no coefficientRestitution expresses")
    if not MIN_RESTITUTION < e_engine <= 1.0:
        clamped_min = damping.clamped_restitution(
            damping.zeta_standard(math.nextafter(MIN_RESTITUTION, 1.0)))
        raise Unsupported(
            f"restitution {law.restitution!r} ({law.damping_law}) needs "
            f"coefficientRestitution = {e_engine:.6g}, but LIGGGHTS requires "
            f"{MIN_RESTITUTION} < coefficientRestitution <= 1 (with a clamped force it "
            f"cannot express a restitution below {clamped_min:.4f})")
    return e_engine


def _effective_mass(m_i: float, fixed_i: bool, m_j: float | None, fixed_j: bool) -> float:
    """LIGGGHTS' meff: m_i for a wall (m_j None), the moving partner's mass for a frozen one."""
    if m_j is None:
        return m_i
    if fixed_i and not fixed_j:
        return m_j
    if fixed_j and not fixed_i:
        return m_i
    return m_i * m_j / (m_i + m_j)


def _hooke_gamman(types: list[AtomType], kn: float, zeta: float) -> Matrix:
    """gamman = 2 zeta sqrt(k_n / m*) per type pair (0 for wall-wall, never in contact)."""
    masses = [(t.mass_kg, t.fixed) if t.role == "sphere" else (None, False) for t in types]
    rows = []
    for mi, fi in masses:
        row = []
        for mj, fj in masses:
            if mi is None and mj is None:
                row.append(0.0)
                continue
            meff = _effective_mass(mj, fj, None, False) if mi is None else \
                _effective_mass(mi, fi, mj, fj)
            row.append(2.0 * zeta * math.sqrt(kn / meff))
        rows.append(tuple(row))
    return tuple(rows)


def _atoms(scenario: Scenario, sphere_types: list[int]) -> tuple[Atom, ...]:
    zero = (0.0, 0.0, 0.0)
    return tuple(Atom(k + 1, sphere_types[k], 2.0 * s.radius_m, float(s.density_kg_m3),
                      tuple(float(c) for c in s.position_m),
                      zero if s.fixed else tuple(float(c) for c in s.velocity_m_s),
                      zero if s.fixed else tuple(float(c) for c in s.angular_velocity_rad_s))
                 for k, s in enumerate(scenario.spheres))


def _loads(scenario: Scenario) -> tuple[LoadPlan, ...]:
    atom_of = {s.id: k + 1 for k, s in enumerate(scenario.spheres)}
    out = []
    for ld in scenario.loads:
        first, hinges = hinge_terms(ld.times_s, ld.forces_N)
        out.append(LoadPlan(int(ld.sphere_id), atom_of[ld.sphere_id],
                            tuple(float(c) for c in ld.direction), float(first),
                            tuple((float(change), float(t_k)) for change, t_k in hinges)))
    return tuple(out)


def _gravity(scenario: Scenario) -> tuple[float, Vector] | None:
    g = np.asarray(scenario.gravity_m_s2, dtype=float)
    g_mag = float(np.linalg.norm(g))
    if g_mag == 0.0:
        return None
    return g_mag, tuple(float(c) / g_mag for c in g)


def _box(scenario: Scenario) -> tuple[tuple[float, float], ...]:
    """The spheres' bounding box grown by a largest diameter (boundary m m m shrink-wraps);
    a periodic cell's box is the cell, [0, L) on each axis."""
    if scenario.periodic is not None:
        return tuple((0.0, float(length)) for length in scenario.periodic.lengths_m)
    pos = np.array([s.position_m for s in scenario.spheres], dtype=float)
    margin = 2.0 * max(s.radius_m for s in scenario.spheres)
    return tuple((float(pos[:, k].min() - margin), float(pos[:, k].max() + margin))
                 for k in range(3))


def _native(p: LiggghtsPlan) -> dict[str, float | str]:
    """What LIGGGHTS is given or computes from it, for the first sphere against a sphere like
    itself and against the first wall (``native_parameters``)."""
    scenario = p.scenario
    out: dict[str, float | str] = {
        "normal_model": p.model,
        "tangential_model": "history",
        **tangential_native(scenario, LiggghtsEngine),
        "rolling_model": "epsd2" if p.rolling_friction > 0 else "off",
        "limitForce": on_off(p.limit_force),
        "tangential_damping": on_off(p.tangential_damping),
        "coefficientFriction": p.friction,
        "coefficientRollingFriction": p.rolling_friction,
        "damping_ratio_zeta": float(p.zeta),
        "dt": p.dt_s,
        "n_steps": float(p.n_steps),
        "n_atom_types": float(len(p.types)),
    }
    for t in p.types:
        out[f"youngsModulus_type{t.index}"] = t.youngs_Pa
        out[f"poissonsRatio_type{t.index}"] = t.poisson
    first_sphere = p.types[p.sphere_types[0] - 1]
    out["youngsModulus_sphere"] = first_sphere.youngs_Pa
    out["poissonsRatio_sphere"] = first_sphere.poisson
    wall_type = p.types[p.walls[0].type - 1] if p.walls else None
    if wall_type is not None:
        out["youngsModulus_wall"] = wall_type.youngs_Pa
        out["poissonsRatio_wall"] = wall_type.poisson
        if scenario.material(scenario.walls[0].material).rigid:
            out["rigid_wall_factor"] = RIGID_WALL_FACTOR
    s0 = scenario.spheres[0]
    if p.hertz:
        e = p.e_engine
        out["coefficientRestitution"] = e
        out["betaeff"] = -float(zeta_from_restitution(e)) if e < 1.0 else 0.0
        pairs = [("sphere_sphere", first_sphere, s0.radius_m / 2.0)]
        if wall_type is not None:
            pairs.append(("sphere_wall", wall_type, s0.radius_m))
        for label, other, r_eff in pairs:
            yeff, geff = contact_moduli(first_sphere.youngs_Pa, first_sphere.poisson,
                                        other.youngs_Pa, other.poisson)
            out[f"Yeff_{label}"] = yeff
            out[f"Geff_{label}"] = geff
            out[f"reff_{label}"] = r_eff
            out[f"kn_coefficient_{label}"] = hertz_force(yeff, r_eff, 1.0)
    else:
        out["kn"] = p.kn
        out["kt"] = p.kn
        i = p.sphere_types[0] - 1
        out["gamman_sphere_sphere"] = p.gamman[i][i]
        out["gammat_sphere_sphere"] = p.gammat[i][i]
        if wall_type is not None:
            w = wall_type.index - 1
            out["gamman_sphere_wall"] = p.gamman[i][w]
            out["gammat_sphere_wall"] = p.gammat[i][w]
            out["cn_sphere_wall"] = p.gamman[i][w] * s0.mass_kg
    if p.periodic is not None:
        out["periodic.boundary"] = p.boundary
        out.update(periodic_native(p.periodic))
        out.update({"periodic.servo.pressure": PERIODIC_PRESSURE,
                    "periodic.servo.deform": FIX_DEFORM_SERVO})
    return out


def _equivalents(p: LiggghtsPlan, contact: Contact) -> Equivalents:
    """What LIGGGHTS makes of the plan's atom types and coefficients for one contact
    (docs/engines.md#liggghts-wall-materials, #liggghts-hertz-model, #liggghts-hooke-model):
    Y*, G* mixed from the two types by the standard sums, R* and meff from the atoms (a wall or
    a frozen atom counts as infinitely heavy), damping from coefficientRestitution by the
    standard ln-e law (Hertz) or gamman times meff (hooke/stiffness)."""
    ids = [s.id for s in p.scenario.spheres]
    atom = p.atoms[ids.index(contact.sphere_id)]
    own_type = p.types[atom.type - 1]
    r_i = atom.diameter_m / 2.0
    m_i = float(sphere_mass(r_i, atom.density_kg_m3))
    frozen = set(p.fixed_atoms)
    if contact.with_wall:
        wall = next(w for w in p.walls if w.id == contact.wall_id)
        other = p.types[wall.type - 1]
        r_star, m_star = r_i, m_i
        r_rule = "a wall contact takes R* = r_i, the atom's radius"
        m_rule = "a wall contact takes meff = m_i, the atom's mass"
    else:
        partner = p.atoms[ids.index(contact.partner_id)]
        other = p.types[partner.type - 1]
        r_j = partner.diameter_m / 2.0
        m_j = float(sphere_mass(r_j, partner.density_kg_m3))
        r_star = float(effective_radius(1.0 / r_i, 1.0 / r_j))
        m_star = _effective_mass(m_i, atom.atom_id in frozen, m_j, partner.atom_id in frozen)
        r_rule = "R* = r_i r_j/(r_i + r_j) of the two atoms"
        m_rule = ("meff = m_i m_j/(m_i + m_j); a frozen atom (fix freeze) counts as infinitely "
                  "heavy, so meff is the moving partner's mass")
    overlap = evaluation_overlap(p.scenario, contact)
    rules = {R_STAR: r_rule, M_STAR: m_rule}
    if p.hertz:
        y_star, g_star = contact_moduli(own_type.youngs_Pa, own_type.poisson, other.youngs_Pa,
                                        other.poisson)
        values = contact_values(False, overlap, e_star=y_star, g_star=g_star, r_star=r_star,
                                m_star=m_star, zeta=damping.zeta_standard(p.e_engine))
        rules.update({
            E_STAR: (f"mixes type {own_type.index} ({own_type.label}: youngsModulus = "
                     f"{own_type.youngs_Pa:.6g} Pa, poissonsRatio = {own_type.poisson:g}) with "
                     f"type {other.index} ({other.label}: {other.youngs_Pa:.6g} Pa, "
                     f"{other.poisson:g}) by the standard compliance sums"),
            G_STAR: "the standard sums of the two types' shear compliances",
            STIFFNESS: "model hertz: S_n = 2Y*√(R*δ) of its Y* and R*",
            DAMPING: "γ_n = 2√(5/6)·β·√(S_n meff), β from coefficientRestitution",
            ZETA: restitution_rule("coefficientRestitution", p.e_engine,
                                                p.scenario),
        })
        return Equivalents(values, {"coefficientRestitution": float(p.e_engine)}, rules)
    gamman = p.gamman[atom.type - 1][other.index - 1]
    values = contact_values(True, overlap, r_star=r_star, m_star=m_star, stiffness=p.kn,
                            damping_N_s_m=gamman * m_star)
    rules.update({
        STIFFNESS: f"model hooke/stiffness is handed kn = {p.kn:.6g} N/m itself",
        DAMPING: (f"gamman = {gamman:.6g} 1/s of the type pair, which LIGGGHTS multiplies by "
                  "the contact's meff"),
        ZETA: "is handed no restitution (hooke/stiffness): ζ = c_n/(2√(meff k_n)) of its "
              "gamman times meff",
    })
    return Equivalents(values, {"gamman": float(gamman)}, rules)


# --- templates -------------------------------------------------------------------------------
def _environment() -> jinja2.Environment:
    return template_environment("liggghts")


def _matrix(n: int, value: float) -> list[list[str]]:
    return [[num(value)] * n for _ in range(n)]


def _rows(matrix: Matrix) -> list[list[str]]:
    return [[num(v) for v in row] for row in matrix]


def _load_expression(load: LoadPlan) -> str:
    """The load magnitude as a LIGGGHTS equal-style formula of v_t: F_0 + Σ Δs_k [t > t_k]
    (t − t_k)."""
    ramps = [f"({num(change)})*(v_t>({num(t_k)}))*(v_t-({num(t_k)}))"
             for change, t_k in load.hinges]
    return "+".join([f"({num(load.first_N)})", *ramps])


def wall_fix_id(index: int) -> str:
    """The id of the ``fix wall/gran`` of the plan's wall number ``index`` (from 0)."""
    return f"wall{index + 1}"


def wall_force_columns(index: int) -> tuple[str, str, str]:
    """The dump columns of that wall fix's ``store_force yes`` property (the force the wall
    exerts on each atom this step, zero when it does not touch): ``fix property/atom``
    force_<fix id>."""
    return tuple(f"f_force_{wall_fix_id(index)}[{k}]" for k in (1, 2, 3))


def particle_dump_columns(p: LiggghtsPlan) -> tuple[str, ...]:
    """The particle dump's columns: DUMP_COLUMNS, then each wall's force on the atom."""
    return DUMP_COLUMNS + tuple(c for k in range(len(p.walls)) for c in wall_force_columns(k))


def _context(p: LiggghtsPlan) -> dict[str, object]:
    """The template values: the plan's numbers formatted (``num``), words from closed sets."""
    n_types = len(p.types)
    dump_columns = particle_dump_columns(p)
    materials: dict[str, object] = {
        "friction": _matrix(n_types, p.friction),
        "rolling": _matrix(n_types, p.rolling_friction),
    }
    if p.hertz:
        materials["youngs"] = [num(t.youngs_Pa) for t in p.types]
        materials["poisson"] = [num(t.poisson) for t in p.types]
        materials["restitution"] = _matrix(n_types, p.e_engine)
    else:
        materials["kn"] = _matrix(n_types, p.kn)
        materials["kt"] = _matrix(n_types, p.kn)
        materials["gamman"] = _rows(p.gamman)
        materials["gammat"] = _rows(p.gammat)
    contact = {
        "law": "hertz" if p.hertz else "hooke",
        "model": p.model,
        "rolling": p.rolling_friction > 0.0,
        "tangential_damping": on_off(p.tangential_damping),
        "limit_force": p.limit_force,
    }
    gravity = None
    if p.gravity is not None:
        magnitude, direction = p.gravity
        gravity = {"magnitude": num(magnitude), "direction": [num(c) for c in direction]}
    loads = [{"sphere_id": ld.sphere_id, "atom_id": ld.atom_id,
              "direction": [num(c) for c in ld.direction], "expression": _load_expression(ld)}
             for ld in p.loads]
    spheres = [{"atom_id": a.atom_id, "type": a.type, "diameter": num(a.diameter_m),
                "density": num(a.density_kg_m3), "position": [num(c) for c in a.position_m],
                "velocity": [num(c) for c in a.velocity_m_s],
                "omega": [num(c) for c in a.omega_rad_s]} for a in p.atoms]
    return {
        "scenario_hash": hashlib.sha256(p.scenario.canonical_json().encode()).hexdigest()[:16],
        "data_file": DATA_FILE,
        "skin": num(p.skin_m),
        "dt": num(p.dt_s),
        "types": [{"index": t.index, "label": t.label} for t in p.types],
        "n_types": n_types,
        "materials": materials,
        "contact": contact,
        "walls": [{"id": w.id, "fix_id": wall_fix_id(k), "type": w.type, "plane": w.plane,
                   "coord": num(w.coord), "side": w.side} for k, w in enumerate(p.walls)],
        "gravity": gravity,
        "loads": loads,
        "fixed_ids": list(p.fixed_atoms),
        "mobile_ids": list(p.mobile_atoms),
        "thermo_every": p.thermo_every,
        "output_every": p.output_every,
        "dump_file": DUMP_FILE,
        "dump_columns": " ".join(dump_columns),
        # 17 significant digits: every double read back exactly
        "dump_format": " ".join(["%d"] + ["%.17g"] * (len(dump_columns) - 1)),
        "n_steps": p.n_steps,
        "final_dump": FINAL_DUMP_FILE if p.final_dump else "",
        "pair_contacts": len(p.atoms) > 1,
        "contacts_file": CONTACTS_FILE,
        "final_contacts": FINAL_CONTACTS_FILE if p.final_dump else "",
        "contact_columns": " ".join(CONTACT_DUMP_COLUMNS),
        "contact_format": " ".join(["%.17g"] * len(CONTACT_DUMP_COLUMNS)),
        "spheres": spheres,
        "box": [[num(lo), num(hi)] for lo, hi in p.box_m],
        "boundary": p.boundary,
        "periodic": None if p.periodic is None else servo_numbers(
            p.periodic.lengths_m, p.periodic.target_mean_stress_Pa, p.periodic.servo_gain_1_s,
            p.periodic.max_strain_rate_1_s, num),
        "cell_file": CELL_FILE,
        "cell_row": CELL_ROW,
    }


@functools.lru_cache(maxsize=8)
def _liggghts_libraries(exe: str) -> tuple[Path, ...]:
    """The libliggghts shared libraries ``exe`` loads, from ``ldd`` (none if it cannot tell)."""
    try:
        out = probe(["ldd", exe], timeout_s=30)
    except (OSError, subprocess.SubprocessError):
        return ()
    found = re.findall(r"libliggghts\S*\s+=>\s+(\S+)", out.stdout)
    return tuple(Path(p) for p in found if Path(p).exists())


class LiggghtsEngine(Engine):
    name = "liggghts"
    display_name = "LIGGGHTS"
    # src/tangential_model_history.h, surface_model_default.h (docs/engines.md#tangential-rules)
    tangential_rule = TangentialRule(cap="spring", frame="project", levers="middle",
                                     limit="sampled", histories=("displacement",),
                                     native_history="displacement")
    tangential_source = ("tangential_model history accumulates the displacement and applies "
                         "the current k_t to all of it; LIGGGHTS 3.8 has no force-based or "
                         "rescaled variant")
    executable_names = ("liggghts",)
    install_hint = "install it with: apt-get install --no-install-recommends liggghts"
    # LIGGGHTS prints "ERROR: ..." and "ERROR on proc N: ..." (sometimes garbled, with a
    # trailing junk line); a missing input file only gives Open MPI's MPI_ABORT banner.
    error_markers = (r"ORTE_ERROR_LOG", r"MPI_ABORT was invoked", r"ERROR",
                     r"^Traceback \(most recent call last\)")
    default_timeout_s = 1800.0
    max_steps = 2**31 - 1  # "run N" takes a 32-bit integer
    #: measured here: start-up 0.5 s, 19 µs per step of a sphere pair, 3e6 particle-steps/s
    #: in a settled bed
    speed = (0.5, 1.9e-5, 3e6)
    style = ("tab:blue", "--")
    mpi = True
    periodic_cell = True
    # no ``models``: LIGGGHTS-PUBLIC runs no breakable bonds (plan refuses them)

    # --- detection ---------------------------------------------------------------------------
    def _detect_version(self, exe: str) -> str:
        # in a scratch directory: LIGGGHTS writes log.liggghts into its working directory
        with tempfile.TemporaryDirectory(prefix="workbench-probe-") as scratch:
            out = probe([exe, "-h", "-log", "none"], cwd=scratch, env=dict(self.launch().env),
                        timeout_s=self.probe_timeout_s)
        text = out.stdout + out.stderr
        m = VERSION_RE.search(text)
        if not m:
            raise ValueError(f"no 'LIGGGHTS (Version ...)' line in the output of {exe} -h")
        return m.group(1)

    def identity_files(self) -> list[Path]:
        """The executable and the libliggghts it loads (Debian's liggghts is a small launcher
        around libliggghts.so, where the physics is)."""
        files = super().identity_files()
        if files:
            files += _liggghts_libraries(str(files[0]))
        return files

    def capabilities(self) -> list[str]:
        return super().capabilities() + [
            "hertz", "hooke", "tangential-history", "tangential-damping-switch",
            "rolling-epsd2", "limit-force", "walls-primitive", "wall-material", "gravity",
            "loads", "fixed-spheres", "contacts-table", "periodic-cell", "no-bonds",
            "no-local-damping", "no-capillary", "no-mesh-walls"]

    # --- plan and render (pure) ----------------------------------------------------------------
    def naive_input(self, scenario: Scenario) -> naive.NaiveInput:
        """From the LIGGGHTS manual: one material for every atom type (the wall too),
        ``coefficientRestitution`` = e, and ``limitForce`` off (its default)."""
        return naive.combine(scenario, naive.wall_of_sphere_material, naive.standard_damping,
                             lambda s: naive.default_tension(s, "limitForce on"))

    def plan(self, scenario: Scenario) -> LiggghtsPlan:
        """Map the scenario onto atom types and LIGGGHTS parameters, or raise Unsupported."""
        return naive.translate(scenario, self.naive_input, self._plan)

    def _plan(self, scenario: Scenario) -> LiggghtsPlan:
        _refuse_models(scenario)
        law = scenario.contact
        hertz = law.normal_model == "hertz"
        zeta = float(damping.damping_ratio(law.restitution, law.damping_law))
        types, sphere_types = _sphere_types(scenario, hertz)
        walls = _walls(scenario, types)
        if len(types) > MAX_TYPES:
            raise Unsupported(f"the scenario needs {len(types)} LIGGGHTS atom types (Hooke "
                              "damping is per type pair, so one type per sphere mass class); "
                              f"at most {MAX_TYPES} are supported")
        e_engine = kn = gamman = gammat = None
        if hertz:
            e_engine = _hertz_restitution(scenario, types, zeta)
        else:
            kn = float(law.normal_stiffness_N_m)
            gamman = _hooke_gamman(types, kn, zeta)
            gammat = gamman if law.tangential_damping else tuple(
                (0.0,) * len(types) for _ in types)
        n_steps = scenario.n_steps
        p = LiggghtsPlan(
            scenario=scenario, native={}, model="hertz" if hertz else "hooke/stiffness",
            types=tuple(types), sphere_types=tuple(sphere_types),
            atoms=_atoms(scenario, sphere_types), walls=tuple(walls), zeta=zeta,
            friction=float(law.friction), rolling_friction=float(law.rolling_friction),
            tangential_damping=bool(law.tangential_damping),
            limit_force=not law.tension_at_separation, e_engine=e_engine, kn=kn,
            gamman=gamman, gammat=gammat, gravity=_gravity(scenario), loads=_loads(scenario),
            box_m=_box(scenario), skin_m=0.5 * min(s.radius_m for s in scenario.spheres),
            dt_s=float(scenario.dt_s), n_steps=n_steps,
            output_every=int(scenario.output_every), thermo_every=max(1, n_steps // 20),
            periodic=scenario.periodic)
        return dataclasses.replace(p, native=_native(p))

    def contact_equivalents(self, plan: LiggghtsPlan, contact: Contact) -> Equivalents:
        return _equivalents(plan, contact)

    def render_plan(self, plan: LiggghtsPlan) -> InputBundle:
        context = _context(plan)
        env = _environment()
        files = {
            ENTRY_FILE: env.get_template("in.liggghts.j2").render(context),
            DATA_FILE: env.get_template("spheres.data.j2").render(context),
        }
        files.update(scenario_file(plan.scenario))
        return InputBundle(engine=self.name, files=files, entry=ENTRY_FILE)

    # --- run -----------------------------------------------------------------------------------
    @staticmethod
    def mpi_launcher(n_ranks: int) -> list[str]:
        """A launcher prefix for ``n_ranks`` MPI ranks: Open MPI's own ``mpirun`` (LIGGGHTS is
        linked against Open MPI; another ``mpirun`` on PATH, e.g. mpich's in a venv, would
        start independent single-rank copies). As root Open MPI refuses to start unless told
        it may (``--allow-run-as-root``, the same as OMPI_ALLOW_RUN_AS_ROOT(_CONFIRM)=1);
        more ranks than cores need ``--oversubscribe``
        (docs/engines.md#liggghts-version-and-installation)."""
        exe = next((found for name in ("mpirun.openmpi", "orterun", "mpirun")
                    if (found := shutil.which(name))), "mpirun")
        argv = [exe]
        if hasattr(os, "geteuid") and os.geteuid() == 0:
            argv.append("--allow-run-as-root")
        if int(n_ranks) > (os.cpu_count() or 1):
            argv.append("--oversubscribe")
        return argv + ["-np", str(int(n_ranks))]

    def command(self, bundle: InputBundle, workdir: Path) -> list[str]:
        exe = self.executable() or self.executable_names[0]
        workdir = Path(workdir).resolve()
        return [exe, "-in", str(workdir / bundle.entry), "-log", str(workdir / LOG_FILE),
                "-echo", "none", "-nocite"]

    def check_output(self, record: RunRecord) -> None:
        marker = self.find_marker(record.workdir, self.error_markers)
        evidence = self.evidence(record)
        if marker and UNSTABLE_RE.search(marker):
            raise UnstableRun(f"LIGGGHTS stopped on a numerical blow-up: {marker!r}",
                              **evidence)
        if not marker and record.returncode != 0:
            # Open MPI's abort banner is not always flushed before the process dies.
            marker = "MPI_ABORT (no message)"
        if marker and ("MPI_ABORT" in marker or "ORTE_ERROR_LOG" in marker):
            raise EngineRunError(f"engine exited with status {record.returncode} and printed "
                                 "only an MPI_ABORT banner (LIGGGHTS does this when the input "
                                 "file cannot be opened)", **evidence)
        if marker:
            raise EngineRunError(f"LIGGGHTS reported an error (exit status "
                                 f"{record.returncode}): {marker!r}", **evidence)
        super().check_output(record)
        if not (record.workdir / DUMP_FILE).exists():
            raise ParseError(f"LIGGGHTS wrote no {DUMP_FILE}", **evidence)

    # --- read ----------------------------------------------------------------------------------
    def read(self, workdir: Path) -> Trajectory:
        """The dump files as the standard tables (the runner's sanity stage follows)."""
        workdir = Path(workdir)
        scenario = self.scenario_of(workdir)
        plan = self.plan(scenario)
        evidence = dict(engine=self.name, run_dir=workdir, stderr_tail=output_tail(workdir))
        frames = []
        for name in (DUMP_FILE, FINAL_DUMP_FILE):
            path = workdir / name
            if path.exists():
                frames.append(parse_dump(path, evidence, particle_dump_columns(plan)))
            elif name == DUMP_FILE:
                raise ParseError(f"{name} missing from the run directory", **evidence)
        table = pd.concat(frames, ignore_index=True).drop_duplicates(["step", "id"],
                                                                       keep="last")
        n_steps = scenario.n_steps
        last = int(table["step"].max()) if len(table) else -1
        if last != n_steps:
            raise UnstableRun(f"the output ends at step {last}, not at the last step "
                              f"{n_steps} (the run stopped early)", **evidence)
        ids = np.array([s.id for s in scenario.spheres])
        atom = table["id"].to_numpy()
        if atom.min() < 1 or atom.max() > len(ids):
            raise ParseError(f"unknown atom ids in the dump (1..{len(ids)} expected)",
                             **evidence)
        particles = pd.DataFrame({"t_s": table["step"].to_numpy() * scenario.dt_s,
                                  "id": ids[atom - 1]})
        for col, out in PARTICLE_FROM_DUMP.items():
            particles[out] = table[col].to_numpy(dtype=float)
        cell = None if plan.periodic is None else read_cell_table(workdir / CELL_FILE,
                                                                  scenario.dt_s, evidence)
        contacts = pd.concat([wall_contacts(table, plan),
                              pair_contacts(workdir, table, plan, evidence, cell)],
                             ignore_index=True)
        contacts = contacts.sort_values(["t_s", "i", "j"], kind="stable").reset_index(drop=True)
        particles = particles.sort_values(["t_s", "id"], kind="stable").reset_index(drop=True)
        return Trajectory(particles=particles, contacts=contacts,
                          energy=mechanical_energy(particles, scenario),
                          **({} if cell is None else {"cell": cell}))

    def stepping_time(self, workdir: Path) -> tuple[float | None, str]:
        """LIGGGHTS' own timer of the stepping (Loop time minus output time in its log)."""
        return stepping_time_from_log(Path(workdir) / LOG_FILE)


# --- parsing ---------------------------------------------------------------------------------
def _contacts_table(t_s, i, j, overlap, force_on_i, normal) -> pd.DataFrame:
    """Contact rows from the force on sphere i and the unit normal n pointing from j to i:
    fn_N = f.n (repulsive positive), ft_N = |f - (f.n) n|."""
    fn = np.einsum("ij,ij->i", force_on_i, normal)
    ft = np.linalg.norm(force_on_i - fn[:, None] * normal, axis=1)
    return pd.DataFrame({"t_s": t_s, "i": i, "j": j, "overlap_m": overlap, "fn_N": fn,
                         "ft_N": ft, **{c: force_on_i[:, k] for k, c
                                        in enumerate(CONTACT_FORCE_COLUMNS)}})


def _no_contacts() -> pd.DataFrame:
    none = np.empty(0, dtype=np.int64)
    return _contacts_table(np.empty(0), none, none, np.empty(0), np.empty((0, 3)),
                           np.empty((0, 3)))


def wall_contacts(table: pd.DataFrame, plan: LiggghtsPlan) -> pd.DataFrame:
    """The sphere-wall contacts of the particle dump ``table`` (its ``step`` and dump columns).
    A sphere touches a wall when it overlaps the wall's plane, r - (x - p).n > 0 (LIGGGHTS'
    own test, from the same doubles), or when the wall's ``store_force`` property is not zero;
    the force is that property: what the wall exerted on the atom in the step, the force
    ``fix store/force`` summed. A plane is touched at one point, so each row is one contact."""
    scenario = plan.scenario
    radius = np.array([s.radius_m for s in scenario.spheres])[table["id"].to_numpy() - 1]
    sphere_ids = np.array([s.id for s in scenario.spheres])[table["id"].to_numpy() - 1]
    pos = table[["x", "y", "z"]].to_numpy(dtype=float)
    t_s = table["step"].to_numpy() * scenario.dt_s
    parts = []
    for k, wall in enumerate(scenario.walls):
        n = np.asarray(wall.normal, dtype=float)
        overlap = radius - (pos - np.asarray(wall.point_m, dtype=float)) @ n
        force = table[list(wall_force_columns(k))].to_numpy(dtype=float)
        touching = (overlap > 0.0) | (force != 0.0).any(axis=1)
        parts.append(_contacts_table(t_s[touching], sphere_ids[touching], wall.id,
                                     overlap[touching], force[touching],
                                     np.broadcast_to(n, (int(touching.sum()), 3))))
    return pd.concat(parts, ignore_index=True) if parts else _no_contacts()


def pair_contacts(workdir: Path, table: pd.DataFrame, plan: LiggghtsPlan,
                  evidence: dict, cell: pd.DataFrame | None = None) -> pd.DataFrame:
    """The sphere-sphere contacts of ``compute pair/gran/local`` (CONTACT_DUMP_COLUMNS), each
    pair once per output step: the force on the first atom a, recomputed by the pair style at
    the output step (docs/engines.md#per-contact-forces), and LIGGGHTS' overlap.
    i is the smaller sphere id (the force is negated when that is b); n = (x_i - x_j)/|x_i -
    x_j| from the particle dump of the same step. In a periodic box (``cell``: its table)
    x_i - x_j is the minimum image with the box's lengths of that step: pair/gran/local lists
    a pair across a face once, with j's image, whose centre the dump does not hold."""
    if len(plan.atoms) < 2:
        return _no_contacts()
    if not (workdir / CONTACTS_FILE).exists():
        raise ParseError(f"{CONTACTS_FILE} missing from the run directory", **evidence)
    frames = [parse_dump(workdir / name, evidence, CONTACT_DUMP_COLUMNS, local=True)
              for name in (CONTACTS_FILE, FINAL_CONTACTS_FILE) if (workdir / name).exists()]
    a_col, b_col, fx, fy, fz, delta = CONTACT_DUMP_COLUMNS
    local = pd.concat(frames, ignore_index=True)
    local = local.assign(a=local[a_col].to_numpy().astype(np.int64),
                         b=local[b_col].to_numpy().astype(np.int64)
                         ).drop_duplicates(["step", "a", "b"], keep="last")
    a, b, step = local["a"].to_numpy(), local["b"].to_numpy(), local["step"].to_numpy()
    # positions of every (output step, atom) of the particle dump, to look the pairs up in
    steps = np.unique(table["step"].to_numpy())
    grid = np.full((len(steps), len(plan.atoms), 3), np.nan)
    grid[np.searchsorted(steps, table["step"].to_numpy()), table["id"].to_numpy() - 1] = \
        table[["x", "y", "z"]].to_numpy(dtype=float)
    k = np.minimum(np.searchsorted(steps, step), len(steps) - 1)
    known = (steps[k] == step) & (a >= 1) & (a <= len(plan.atoms)) & (b >= 1) & \
        (b <= len(plan.atoms))
    if not known.all():
        raise ParseError(f"{CONTACTS_FILE} names an atom or output step the particle dump "
                         f"lacks (step {step[~known][0]})", **evidence)
    ids = np.array([s.id for s in plan.scenario.spheres])
    sign = np.where(ids[a - 1] < ids[b - 1], 1.0, -1.0)[:, None]
    branch = grid[k, a - 1] - grid[k, b - 1]
    if cell is not None:
        branch = minimum_image(branch, lengths_at(cell, steps, plan.scenario.dt_s,
                                                  "the dumps", evidence)[k])[0]
    branch = sign * branch
    normal = branch / np.linalg.norm(branch, axis=1)[:, None]
    on_a = local[[fx, fy, fz]].to_numpy(dtype=float)
    return _contacts_table(step * plan.scenario.dt_s, np.minimum(ids[a - 1], ids[b - 1]),
                           np.maximum(ids[a - 1], ids[b - 1]),
                           local[delta].to_numpy(dtype=float), sign * on_a, normal)


def parse_dump(path: Path, evidence: dict, required: tuple[str, ...] = DUMP_COLUMNS,
               local: bool = False) -> pd.DataFrame:
    """A LAMMPS-style text dump (``ITEM:`` sections) as one table with a ``step`` column: a
    ``dump custom`` (``ITEM: ATOMS``) or, with ``local``, a ``dump local`` (``ITEM:
    ENTRIES``), which must hold the ``required`` columns."""
    item = "ITEM: ENTRIES" if local else "ITEM: ATOMS"
    lines = path.read_text(errors="replace").splitlines()
    steps, rows = [], []
    columns: list[str] | None = None
    i, n_lines = 0, len(lines)
    while i < n_lines:
        if not lines[i].startswith("ITEM: TIMESTEP"):
            if lines[i].strip():
                raise ParseError(f"{path.name}: unexpected line {i + 1}: {lines[i][:80]!r}",
                                 **evidence)
            i += 1
            continue
        try:
            step = int(lines[i + 1])
            n_atoms = int(lines[i + 3])
            header = lines[i + 8]
        except (IndexError, ValueError) as exc:
            raise ParseError(f"{path.name}: truncated or malformed frame at line {i + 1}",
                             **evidence) from exc
        if not header.startswith(item):
            raise ParseError(f"{path.name}: no {item} header at line {i + 9}", **evidence)
        cols = header.split()[2:]
        if columns is None:
            columns = cols
            missing = [c for c in required if c not in columns]
            if missing:
                raise ParseError(f"{path.name}: columns {missing} missing", **evidence)
        elif cols != columns:
            raise ParseError(f"{path.name}: the columns change at line {i + 9}", **evidence)
        block = lines[i + 9: i + 9 + n_atoms]
        if len(block) != n_atoms:
            raise ParseError(f"{path.name}: the frame of step {step} is truncated", **evidence)
        steps.append(np.full(n_atoms, step, dtype=np.int64))
        rows.append(" ".join(block))
        i += 9 + n_atoms
    if columns is None:
        raise ParseError(f"{path.name} holds no frame", **evidence)
    flat = np.array(" ".join(rows).split(), dtype=float) if rows else np.empty(0)
    n_cols = len(columns)
    if flat.size % n_cols:
        raise ParseError(f"{path.name}: rows with the wrong number of values", **evidence)
    data = flat.reshape(-1, n_cols)
    table = pd.DataFrame(data, columns=columns)
    if "id" in table:
        table["id"] = table["id"].astype(np.int64)
    table.insert(0, "step", np.concatenate(steps))
    return table


ENGINE_CLASS = LiggghtsEngine

__all__ = ["ENGINE_CLASS", "LiggghtsEngine", "LiggghtsPlan", "Unsupported", "num", "parse_dump"]
