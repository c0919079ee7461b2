"""The ``yade`` engine: YADE 2023.02a (Debian package ``yade``), driven as ``yade -jN -n -x
run.py``. The bundle is three files besides the scenario: a copy of the driver
(:mod:`workbench.engines.yade_driver`, the program that runs in YADE's Python), the plan's
numbers as JSON (``yade_input.json``, SI) and a few-line entry script rendered from
``templates/yade/run.py.j2`` that hands the one to the other. They run on Debian's own Python
3, not on the workbench's interpreter, and write CSV tables that :meth:`YadeEngine.read` parses.

How the scenario maps onto YADE (measured on the installed 2023.02a, see the tests and
docs/engines.md#yade):

* **Hertz–Mindlin** (docs/engines.md#yade-hertz-mindlin-model): ``FrictMat`` +
  ``Ip2_FrictMat_FrictMat_MindlinPhys`` + ``Law2_ScGeom_MindlinPhys_Mindlin``. The installed
  version mixes E* and G* by the standard rules (checked for dissimilar spheres and walls), so
  nothing is overridden. Walls use ``Ig2_Wall_Sphere_ScGeom(hertzian=True)`` (wall radius
  1e8 R: R* = R (1 - 1e-8)); the default wall radius R gives R* = R/2 (t_c +14.9 %). Damping
  ``betan = sqrt(5/6) zeta`` (docs/engines.md#yade-hertz-mindlin-damping), ``betas = betan``
  with tangential damping, else 0. YADE clamps the normal force at zero.
* **rigid wall** (E = inf, docs/engines.md#yade-wall-materials): a wall material with
  E_w = 1e16 max(E_spheres), nu_w = 0: its share of 1/E* is 1e-16 of the sphere's, below double
  precision, and E_w E stays far below overflow.
* **Hooke** (docs/engines.md#yade-linear-model): ``ViscElMat`` with per-material kn, ks, cn,
  cs, which YADE combines in series (measured: k = k1 k2 / (k1 + k2)). All materials get
  2 k_n, so every pair has k_n; the sphere damping is sqrt(2) times the sphere-wall target
  c_w = 2 zeta sqrt(m k_n) and the wall's (2 + sqrt 2) c_w, so sphere pairs get
  2 zeta sqrt(m k_n / 2) and sphere-wall contacts c_w. That needs equal masses of the moving
  spheres (a per-material constant cannot carry m*).
* **bonds** (docs/engines.md#yade-bonds): ``CohFrictMat`` +
  ``Ip2_CohFrictMat_CohFrictMat_CohFrictPhys`` + ``Law2_ScGeom6D_CohFrictPhys_CohesionMoment``
  with the moment law; the parallel-bond beam (bond radius Rb = lambda R, length L_b) maps to
  young = pi lambda^2 E_b R / L_b (k_n = young R = E_b A / L_b), poisson = G_b / E_b
  (k_s = G_b A / L_b), alphaKr = lambda^2 E_b / (4 G_b) (k_r = E_b I / L_b), alphaKtw =
  lambda^2 / 2 (k_tw = G_b J / L_b), normalCohesion = pi lambda^2 sigma_c (tension break at
  sigma_c A), shearCohesion = pi lambda^2 tau_c. YADE breaks a bond on the normal force or the
  shear force only, never by the bending or twisting moment. Unbonded sphere contacts in a
  bonded scenario are CohFrict's linear frictional contact (k_n of the bond, no viscous
  damping), not Hertz.
* **sampling** (docs/engines.md#yade-output-and-realignment): realigned to the same t for x, v
  and f (the driver explains how).
* **periodic cell** (docs/engines.md#periodic-cell-and-stress-servo): ``O.periodic``,
  ``O.cell.setBox``, ``homoDeform`` 2; the servo sets ``O.cell.velGrad`` every step from
  −tr(``utils.getStress()``)/3 with own_solver's servo law (its source is copied into the
  bundle); the particle rows hold fluctuation velocities and ``cell.csv`` the cell table.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.resources
import inspect
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import jinja2
import pandas as pd

from own_solver.bonds import bond_stiffnesses, section_properties
from own_solver.materials import contact_moduli, effective_radius, sphere_mass
from own_solver.normal import hertz_force
from own_solver.periodic import servo_strain_rate
from own_solver.tangential import TangentialRule, mindlin_stiffness

from ..damping import damping_ratio, thornton_gamma
from ..equivalents import (
    DAMPING,
    E_STAR,
    G_STAR,
    M_STAR,
    NOT_STATED,
    R_STAR,
    STIFFNESS,
    ZETA,
    Contact,
    Equivalents,
    contact_values,
    evaluation_overlap,
    pair_effective_mass,
)
from ..errors import ParseError
from ..scenario import Scenario
from ..trajectory import Trajectory, mechanical_energy
from . import naive
from . import yade_driver as driver
from .base import (
    Engine,
    InputBundle,
    ModelChoice,
    Plan,
    Unsupported,
    engine_tangential_history,
    periodic_native,
    scenario_file,
    tangential_native,
)
from .process import RunRecord, probe
from .templates import template_environment

SCRIPT = "run.py"
DRIVER_FILE = "yade_driver.py"
DATA_FILE = driver.DATA_FILE
STATUS_FILE = driver.STATUS_FILE
READBACK_FILE = driver.READBACK_FILE
TIMING_FILE = driver.TIMING_FILE
#: Cell.homoDeform given to a periodic cell: 2, 2023.02a's default, set so that no other
#: default can change it: the spheres' velocities carry the affine field velGrad x, so they
#: follow the cell (the driver's fluctuation velocity is exact for it, measured).
HOMO_DEFORM = 2
#: A rigid wall's Young's modulus as a multiple of the stiffest sphere material.
RIGID_WALL_FACTOR = 1e16
#: Poisson's ratio given to a rigid wall (its share of E* and G* is negligible anyway).
RIGID_WALL_POISSON = 0.0
#: A hertzian wall's radius (``Ig2_Wall_Sphere_ScGeom(hertzian=True)``) over the sphere's.
WALL_RADIUS_FACTOR = 1e8
#: Density of a wall material (unused: a wall does not move).
WALL_DENSITY = 1000.0
#: Relative tolerance for "equal" masses, radii and bond lengths.
EQUAL_RTOL = 1e-9
SQRT_5_6 = math.sqrt(5.0 / 6.0)
#: Tensile or shear strength given for an infinite bond strength (never reached).
UNBREAKABLE = 1e300

Vector = tuple[float, float, float]


# --- the plan ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class MaterialPlan:
    """``O.materials.append(<kind>(**args))``; its key is its index in ``YadePlan.materials``."""

    kind: str  # FrictMat | ViscElMat | CohFrictMat
    args: tuple[tuple[str, float | bool], ...]  # keyword arguments, in order


@dataclass(frozen=True)
class SpherePlan:
    id: int
    center_m: Vector
    radius_m: float
    material: int
    velocity_m_s: Vector  # not given to YADE for a fixed sphere
    angular_velocity_rad_s: Vector
    fixed: bool


@dataclass(frozen=True)
class WallPlan:
    """``utils.wall(position, axis, sense)``: the plane at ``position_m`` along ``axis``, acting
    on the side ``sense`` points to."""

    id: int
    position_m: float
    axis: int
    sense: int
    material: int


@dataclass(frozen=True)
class LoadPlan:
    """F(t) along ``direction``: own_solver.loads.piecewise_linear of the breakpoints (the
    driver evaluates that very function: the bundle carries own_solver/loads.py)."""

    sphere_id: int
    direction: Vector
    times_s: tuple[float, ...]
    forces_N: tuple[float, ...]


@dataclass(frozen=True)
class PeriodicPlan:
    """``O.periodic = True``, ``O.cell.setBox(*lengths_m)``, ``O.cell.homoDeform``; the servo's
    target, gain and largest rate (docs/contracts.md#periodic-cell)."""

    lengths_m: Vector
    homoDeform: int
    target_mean_stress_Pa: float
    servo_gain_1_s: float
    max_strain_rate_1_s: float


@dataclass(frozen=True)
class YadePlan(Plan):
    law: str  # hertz | hooke | cohfrict
    dt_s: float
    n_steps: int
    output_every: int
    gravity_m_s2: Vector
    local_damping: float  # NewtonIntegrator damping (Cundall)
    betan: float  # Ip2_FrictMat_FrictMat_MindlinPhys (Hertz only)
    betas: float
    materials: tuple[MaterialPlan, ...]
    spheres: tuple[SpherePlan, ...]
    walls: tuple[WallPlan, ...]
    bonds: tuple[tuple[int, int], ...]  # scenario sphere ids
    loads: tuple[LoadPlan, ...]
    #: The naive translation's departures (``naive_plan``); the data file carries them only
    #: when set, so a faithful input is unchanged.
    wall_hertzian: bool = True  # Ig2_Wall_Sphere_ScGeom(hertzian=...)
    en: float | None = None  # Ip2_FrictMat_FrictMat_MindlinPhys(en=...) instead of betan
    #: The periodic cell and its servo; the data file carries it only when set.
    periodic: PeriodicPlan | None = None


def _axis_of(normal) -> tuple[int, int] | None:
    """(axis, sense) of an axis-aligned unit normal, else None."""
    for axis in range(3):
        others = [abs(normal[k]) for k in range(3) if k != axis]
        if abs(abs(normal[axis]) - 1.0) <= 1e-12 and max(others) <= 1e-12:
            return axis, (1 if normal[axis] > 0 else -1)
    return None


def _rel_equal(values) -> bool:
    values = list(values)
    if not values:
        return True
    ref = values[0]
    return all(abs(v - ref) <= EQUAL_RTOL * abs(ref) for v in values)


def _vec(v) -> Vector:
    return (float(v[0]), float(v[1]), float(v[2]))


def _bond_length(scenario: Scenario, bond) -> float:
    return math.dist(scenario.sphere(bond.i).position_m, scenario.sphere(bond.j).position_m)


def _check(scenario: Scenario) -> None:
    """Raise :class:`Unsupported` for what YADE cannot run faithfully."""
    law = scenario.contact
    if scenario.capillary is not None:
        raise Unsupported("liquid bridges are not mapped to YADE's capillary law here")
    engine_tangential_history(scenario, YadeEngine)
    if law.tension_at_separation:
        raise Unsupported("YADE always clamps the normal contact force at zero (no attraction "
                          "at the end of contact); set tension_at_separation=false")
    if law.rolling_friction > 0.0:
        raise Unsupported("YADE's rolling resistance (Mindlin includeMoment: constant krot, cap "
                          "eta*Rmean with Rmean ~ 5e7 R for hertzian walls; ViscElMat mR) is not "
                          "the EPSD model k_r = k_t R*^2 with cap mu_r R* f_n; set "
                          "rolling_friction=0")
    for w in scenario.walls:
        if _axis_of(w.normal) is None:
            raise Unsupported(f"wall {w.id} is not axis-aligned: YADE's Wall is an axis-aligned "
                              "plane, and Facet meshes double-count contacts on shared edges "
                              "(docs/engines.md#yade-walls-and-facets)")
    if scenario.bonds:
        _check_bonds(scenario)
    elif law.normal_model == "hooke":
        zeta = damping_ratio(law.restitution, law.damping_law)
        moving = [s.mass_kg for s in scenario.spheres if not s.fixed]
        if zeta > 0.0 and not _rel_equal(moving):
            raise Unsupported("YADE's linear law (ViscElMat) combines per-material damping "
                              "constants in series, so c_n = 2 zeta sqrt(m* k_n) is exact only "
                              "when all moving spheres have the same mass")


def _check_bonds(scenario: Scenario) -> None:
    if scenario.walls:
        raise Unsupported("bonded scenarios with walls: the CohFrictMat young is the bond's "
                          "contact modulus, which the sphere-wall Hertz law would mix as the "
                          "sphere's Young's modulus")
    if not _rel_equal(s.radius_m for s in scenario.spheres):
        raise Unsupported("YADE CohFrictMat bonds map one beam to one material, which needs all "
                          "spheres of a bonded scenario to have the same radius")
    if not _rel_equal(_bond_length(scenario, b) for b in scenario.bonds):
        raise Unsupported("YADE CohFrictPhys stiffness does not depend on the bond length, so "
                          "the beam mapping needs all bonds of the same length")


def _law(scenario: Scenario) -> str:
    return "cohfrict" if scenario.bonds else scenario.contact.normal_model


def _zeta(scenario: Scenario) -> float:
    law = scenario.contact
    return damping_ratio(law.restitution, law.damping_law)


def _friction_angle(scenario: Scenario) -> float:
    return math.atan(scenario.contact.friction)


def _sphere_material_keys(scenario: Scenario) -> list[tuple[str, float]]:
    keys: list[tuple[str, float]] = []
    for s in scenario.spheres:
        key = (s.material, s.density_kg_m3)
        if key not in keys:
            keys.append(key)
    return keys


def _wall_material(scenario: Scenario, name: str) -> tuple[float, float]:
    """(young, poisson) YADE is given for a wall material."""
    mat = scenario.material(name)
    if mat.rigid:
        return (RIGID_WALL_FACTOR * max(scenario.material(s.material).youngs_modulus_Pa
                                        for s in scenario.spheres), RIGID_WALL_POISSON)
    return mat.youngs_modulus_Pa, mat.poisson_ratio


def _hooke_constants(scenario: Scenario) -> dict[str, float]:
    """Per-material kn, ks, cn, cs of the ViscElMat mapping (series combination)."""
    law = scenario.contact
    k_n = float(law.normal_stiffness_N_m)
    k_t = k_n
    zeta = _zeta(scenario)
    zeta_t = zeta if law.tangential_damping else 0.0
    moving = [s.mass_kg for s in scenario.spheres if not s.fixed] or \
        [s.mass_kg for s in scenario.spheres]
    mass = moving[0]
    c_wall_n = 2.0 * zeta * math.sqrt(mass * k_n)       # sphere-wall target
    c_wall_t = 2.0 * zeta_t * math.sqrt(mass * k_t)
    return {
        "kn_material": 2.0 * k_n, "ks_material": 2.0 * k_t,
        "cn_sphere": math.sqrt(2.0) * c_wall_n, "cs_sphere": math.sqrt(2.0) * c_wall_t,
        "cn_wall": (2.0 + math.sqrt(2.0)) * c_wall_n,
        "cs_wall": (2.0 + math.sqrt(2.0)) * c_wall_t,
        "kn_contact": k_n, "ks_contact": k_t,
        "cn_sphere_sphere": 2.0 * zeta * math.sqrt(0.5 * mass * k_n),
        "cn_sphere_wall": c_wall_n,
        "cs_sphere_sphere": 2.0 * zeta_t * math.sqrt(0.5 * mass * k_t),
        "cs_sphere_wall": c_wall_t, "mass_kg": mass,
    }


def _bond_constants(scenario: Scenario) -> dict[str, float]:
    """The CohFrictMat parameters of the beam mapping and what they give."""
    bm = scenario.bond_material
    radius = scenario.spheres[0].radius_m
    length = _bond_length(scenario, scenario.bonds[0])
    lam = bm.radius_ratio
    rb = lam * radius
    area = section_properties(rb)[0]
    beam_kn, beam_ks, beam_ktw, beam_kr = bond_stiffnesses(
        bm.youngs_modulus_Pa, bm.poisson_ratio, rb, length)
    young_y = math.pi * lam**2 * bm.youngs_modulus_Pa * radius / length
    poisson_y = bm.shear_modulus_Pa / bm.youngs_modulus_Pa
    alpha_kr = lam**2 * bm.youngs_modulus_Pa / (4.0 * bm.shear_modulus_Pa)
    alpha_ktw = lam**2 / 2.0
    sigma = bm.tensile_strength_Pa
    tau = bm.shear_strength_Pa
    normal_coh = UNBREAKABLE if math.isinf(sigma) else math.pi * lam**2 * sigma
    shear_coh = UNBREAKABLE if math.isinf(tau) else math.pi * lam**2 * tau
    k_n = young_y * radius
    k_s = poisson_y * k_n
    return {
        "young": young_y, "poisson": poisson_y, "alphaKr": alpha_kr, "alphaKtw": alpha_ktw,
        "normalCohesion": normal_coh, "shearCohesion": shear_coh,
        "kn": k_n, "ks": k_s, "kr": alpha_kr * k_s * radius**2,
        "ktw": alpha_ktw * k_s * radius**2,
        "normalAdhesion": normal_coh * radius**2, "shearAdhesion": shear_coh * radius**2,
        "bond_length_m": length, "bond_radius_m": rb, "bond_area_m2": float(area),
        "beam_kn": float(beam_kn), "beam_ks": float(beam_ks),
        "beam_kr": float(beam_kr), "beam_ktw": float(beam_ktw),
    }


def _viscel(hk: dict[str, float], which: str, density: float, phi: float) -> MaterialPlan:
    """A ViscElMat with the material kn, ks and the ``which`` (sphere | wall) dashpots."""
    return MaterialPlan("ViscElMat", (
        ("kn", hk["kn_material"]), ("ks", hk["ks_material"]), ("cn", hk[f"cn_{which}"]),
        ("cs", hk[f"cs_{which}"]), ("density", density), ("frictionAngle", phi)))


def _materials(scenario: Scenario, law: str) -> tuple[list[MaterialPlan], dict, dict]:
    """YADE materials: (the list, sphere (material, density) -> key, wall material -> key)."""
    phi = _friction_angle(scenario)
    out: list[MaterialPlan] = []
    sphere_index: dict = {}
    wall_index: dict = {}
    hk = _hooke_constants(scenario) if law == "hooke" else {}
    bc = _bond_constants(scenario) if law == "cohfrict" else {}
    for name, density in _sphere_material_keys(scenario):
        sphere_index[(name, density)] = len(out)
        mat = scenario.material(name)
        if law == "hertz":
            out.append(MaterialPlan("FrictMat", (
                ("young", mat.youngs_modulus_Pa), ("poisson", mat.poisson_ratio),
                ("density", density), ("frictionAngle", phi))))
        elif law == "hooke":
            out.append(_viscel(hk, "sphere", density, phi))
        else:
            out.append(MaterialPlan("CohFrictMat", (
                ("young", bc["young"]), ("poisson", bc["poisson"]), ("density", density),
                ("frictionAngle", phi), ("isCohesive", True), ("fragile", True),
                ("momentRotationLaw", True), ("alphaKr", bc["alphaKr"]),
                ("alphaKtw", bc["alphaKtw"]), ("normalCohesion", bc["normalCohesion"]),
                ("shearCohesion", bc["shearCohesion"]), ("etaRoll", -1.0),
                ("etaTwist", -1.0))))
    for name in dict.fromkeys(w.material for w in scenario.walls):
        wall_index[name] = len(out)
        if law == "hooke":
            out.append(_viscel(hk, "wall", WALL_DENSITY, phi))
        else:
            young, poisson = _wall_material(scenario, name)
            out.append(MaterialPlan("FrictMat", (
                ("young", young), ("poisson", poisson), ("density", WALL_DENSITY),
                ("frictionAngle", phi))))
    return out, sphere_index, wall_index


def _spheres(scenario: Scenario, law: str, materials: list[MaterialPlan],
             sphere_index: dict) -> list[SpherePlan]:
    """The spheres; with Hooke a fixed sphere acts like a wall for its moving partner
    (m* = m), so the fixed spheres get a material with the wall's dashpots (appended to
    ``materials``, with the first fixed sphere's density)."""
    out = []
    fixed_hooke_key = None
    for s in scenario.spheres:
        key = sphere_index[(s.material, s.density_kg_m3)]
        if law == "hooke" and s.fixed:
            if fixed_hooke_key is None:
                fixed_hooke_key = len(materials)
                materials.append(_viscel(_hooke_constants(scenario), "wall", s.density_kg_m3,
                                         _friction_angle(scenario)))
            key = fixed_hooke_key
        out.append(SpherePlan(int(s.id), _vec(s.position_m), float(s.radius_m), key,
                              _vec(s.velocity_m_s), _vec(s.angular_velocity_rad_s),
                              bool(s.fixed)))
    return out


def _native(scenario: Scenario, law: str) -> dict[str, float | str]:
    """What ``native_parameters`` reports: what YADE is given or computes, in its terms."""
    zeta = _zeta(scenario)
    out: dict[str, float | str] = {
        "dt": scenario.dt_s,
        "NewtonIntegrator.damping": scenario.local_damping,
        "NewtonIntegrator.dampGravity": "true",
        "contact_law": driver.CONTACT_LAW[law],
        "zeta": zeta,
        "frictionAngle": _friction_angle(scenario),
        "normal_force_clamped": "true",
        **tangential_native(scenario, YadeEngine),
    }
    keys = _sphere_material_keys(scenario)
    names = [name for name, _ in keys]
    for name, density in keys:
        mat = scenario.material(name)
        tag = name if names.count(name) == 1 else f"{name}_{density!r}"
        out[f"density_{tag}"] = density
        if law == "hertz":
            out[f"young_{name}"] = mat.youngs_modulus_Pa
            out[f"poisson_{name}"] = mat.poisson_ratio
    if law == "hertz":
        out["betan"] = SQRT_5_6 * zeta
        out["betas"] = out["betan"] if scenario.contact.tangential_damping else 0.0
        for w in scenario.walls:
            young, poisson = _wall_material(scenario, w.material)
            out[f"young_wall_{w.material}"] = young
            out[f"poisson_wall_{w.material}"] = poisson
        out["wall_refR_factor"] = WALL_RADIUS_FACTOR
        out.update(_first_contact_stiffness(scenario))
    elif law == "hooke":
        out.update({f"viscel_{k}": v for k, v in _hooke_constants(scenario).items()})
    else:
        out.update({f"cohfrict_{k}": v for k, v in _bond_constants(scenario).items()})
        out["cohesionDisablesFriction"] = "true"
        out["bond_break"] = ("tension |f_n| > normalAdhesion or shear |f_s| > shearAdhesion; "
                             "not by bending or twisting moment")
        out["unbonded_contact"] = ("linear CohFrict k_n = cohfrict_kn, k_s = cohfrict_ks, "
                                   "friction, no viscous damping (not Hertz)")
    if scenario.periodic is not None:
        out.update(_periodic_native(scenario))
    return out


def _periodic_native(scenario: Scenario) -> dict[str, float | str]:
    """The periodic cell and its servo in YADE's terms (docs/engines.md#yade-periodic-cell)."""
    out: dict[str, float | str] = {"periodic.O.periodic": "true",
                                   "periodic.O.cell.setBox": "the lengths periodic.lengths_m"}
    out.update(periodic_native(scenario.periodic))
    out.update({
        "periodic.O.cell.homoDeform": HOMO_DEFORM,
        "periodic.O.cell.velGrad": "Matrix3.Identity * rate, set every step by the PyRunner "
                                   "before NewtonIntegrator (deferred to that step's "
                                   "integrator: the rate of p(n) moves step n to n + 1)",
        "periodic.servo.stress": "p = -tr(utils.getStress())/3 (contact forces, branches "
                                 "shifted by cellDist, over the cell's volume)",
        "periodic.servo.law": "rate = clip(g (p - p*)/p*, -max, max): "
                              "own_solver.periodic.servo_strain_rate (the bundle's copy)",
        "periodic.velocities": "fluctuations: state.vel - rate (state.pos - dt state.vel)",
    })
    return out


def _periodic_plan(scenario: Scenario) -> PeriodicPlan | None:
    cell = scenario.periodic
    if cell is None:
        return None
    return PeriodicPlan(_vec(cell.lengths_m), HOMO_DEFORM, float(cell.target_mean_stress_Pa),
                        float(cell.servo_gain_1_s), float(cell.max_strain_rate_1_s))


def _first_contact_stiffness(scenario: Scenario,
                             wall_radius_factor: float = WALL_RADIUS_FACTOR) -> dict[str, float]:
    """kno, kso for the first sphere-wall contact and the first sphere pair, computed as YADE
    does (standard E*, G*; R* = D_a D_b / (D_a + D_b), the wall's D = 1e8 R, or R for the
    default Wall)."""
    out: dict[str, float] = {}
    s = scenario.spheres[0]
    m1 = scenario.material(s.material)

    def stiffnesses(label, e2, n2, r_star):
        e_star, g_star = contact_moduli(m1.youngs_modulus_Pa, m1.poisson_ratio, e2, n2)
        out[f"kno_{label}"] = float(hertz_force(e_star, r_star, 1.0))
        out[f"kso_{label}"] = float(mindlin_stiffness(g_star, r_star, 1.0))

    if scenario.walls:
        young, poisson = _wall_material(scenario, scenario.walls[0].material)
        rw = wall_radius_factor * s.radius_m
        stiffnesses("sphere_wall", young, poisson, rw * s.radius_m / (rw + s.radius_m))
    if len(scenario.spheres) > 1:
        o = scenario.spheres[1]
        m2 = scenario.material(o.material)
        stiffnesses("sphere_sphere", m2.youngs_modulus_Pa, m2.poisson_ratio,
                    s.radius_m * o.radius_m / (s.radius_m + o.radius_m))
    return out


def _load(load) -> LoadPlan:
    return LoadPlan(int(load.sphere_id), _vec(load.direction),
                    tuple(float(t) for t in load.times_s), tuple(float(f) for f in load.forces_N))


def plan(scenario: Scenario) -> YadePlan:
    """The translation of ``scenario`` for YADE (pure); raises :class:`Unsupported`."""
    _check(scenario)
    law = _law(scenario)
    materials, sphere_index, wall_index = _materials(scenario, law)
    spheres = _spheres(scenario, law, materials, sphere_index)
    walls = []
    for w in scenario.walls:
        axis, sense = _axis_of(w.normal)
        walls.append(WallPlan(int(w.id), float(w.point_m[axis]), axis, sense,
                              wall_index[w.material]))
    betan = SQRT_5_6 * _zeta(scenario)
    result = YadePlan(
        scenario=scenario, native=_native(scenario, law), law=law, dt_s=float(scenario.dt_s),
        n_steps=int(scenario.n_steps), output_every=int(scenario.output_every),
        gravity_m_s2=_vec(scenario.gravity_m_s2), local_damping=float(scenario.local_damping),
        betan=betan, betas=betan if scenario.contact.tangential_damping else 0.0,
        materials=tuple(materials), spheres=tuple(spheres), walls=tuple(walls),
        bonds=tuple((int(b.i), int(b.j)) for b in scenario.bonds),
        loads=tuple(_load(ld) for ld in scenario.loads), periodic=_periodic_plan(scenario))
    try:
        json.dumps(plan_data(result), allow_nan=False)
    except ValueError as exc:
        raise Unsupported(f"YADE cannot be given a non-finite number ({exc})") from exc
    return result


def _equivalents(p: YadePlan, contact: Contact) -> Equivalents:
    """What YADE makes of the plan's materials and Ig2/Ip2 settings for one contact
    (docs/engines.md#yade-hertz-mindlin-model, #yade-hertz-mindlin-damping,
    #yade-walls-and-facets, #yade-linear-model): E*, G* by the standard rules; R* from the
    reference radii (a hertzian Wall's is 1e8 R, the default Wall's R); m̄ of the moving bodies;
    ζ = β_n/√(5/6) of the betan handed over (or of the Thornton fit of ``en``). ViscElMat
    combines the per-material kn, cn in series. Bonded (CohFrict) scenarios state none."""
    if p.law == "cohfrict":
        return NOT_STATED
    sphere = next(s for s in p.spheres if s.id == contact.sphere_id)
    mine = dict(p.materials[sphere.material].args)
    r = sphere.radius_m
    m = float(sphere_mass(r, mine["density"]))
    if contact.with_wall:
        wall = next(w for w in p.walls if w.id == contact.wall_id)
        other = dict(p.materials[wall.material].args)
        if p.wall_hertzian:
            r_star = float(effective_radius(1.0 / (WALL_RADIUS_FACTOR * r), 1.0 / r))
            r_rule = (f"Ig2_Wall_Sphere_ScGeom(hertzian=True) gives the wall a radius of "
                      f"{WALL_RADIUS_FACTOR:g} R: R* = R/(1 + 1/{WALL_RADIUS_FACTOR:g}), "
                      f"a relative {1.0 / WALL_RADIUS_FACTOR:g} below R, far below any "
                      "tolerance")
        else:
            r_star = float(effective_radius(1.0 / r, 1.0 / r))
            r_rule = ("the default Ig2_Wall_Sphere_ScGeom takes the sphere's radius for the "
                      "wall's: R* = R/2")
        m_star = m
        m_rule = "m̄ is the moving body's mass against a Wall"
        label = "the wall's"
    else:
        partner = next(s for s in p.spheres if s.id == contact.partner_id)
        other = dict(p.materials[partner.material].args)
        m_p = float(sphere_mass(partner.radius_m, other["density"]))
        r_star = float(effective_radius(1.0 / r, 1.0 / partner.radius_m))
        m_star = pair_effective_mass(m, sphere.fixed, m_p, partner.fixed)
        r_rule = "R* = D_a D_b/(D_a + D_b) of the two spheres' radii"
        m_rule = ("m̄ = m_a m_b/(m_a + m_b); a sphere that is not dynamic (fixed) counts as "
                  "infinitely heavy")
        label = f"sphere {partner.id}'s"
    overlap = evaluation_overlap(p.scenario, contact)
    rules = {R_STAR: r_rule, M_STAR: m_rule}
    if p.law == "hooke":
        # ViscElMat: per-material constants in series, k = k1 k2/(k1 + k2), likewise c
        k_n = mine["kn"] * other["kn"] / (mine["kn"] + other["kn"])
        c_n = (mine["cn"] * other["cn"] / (mine["cn"] + other["cn"])
               if mine["cn"] + other["cn"] > 0.0 else 0.0)
        values = contact_values(True, overlap, r_star=r_star, m_star=m_star, stiffness=k_n,
                                damping_N_s_m=c_n)
        rules.update({
            STIFFNESS: (f"ViscElMat kn = {mine['kn']:.6g} N/m (sphere) and {other['kn']:.6g} "
                        f"N/m ({label}) in series"),
            DAMPING: (f"ViscElMat cn = {mine['cn']:.6g} N s/m (sphere) and {other['cn']:.6g} "
                      f"N s/m ({label}) in series"),
            ZETA: "is handed no restitution (ViscElMat kn, cn): ζ = c_n/(2√(m̄ k_n)) of the "
                  "dashpots in series",
        })
        return Equivalents(values, {"kn": float(mine["kn"]), "cn": float(mine["cn"])}, rules)
    e_star, g_star = contact_moduli(mine["young"], mine["poisson"], other["young"],
                                    other["poisson"])
    if p.en is None:
        beta = p.betan
        handed = {"betan": float(p.betan)}
        zeta_rule = (f"is handed betan = {p.betan:.6g}; c_n = 2β_n√(m̄ S_n) is the √(5/6) form "
                     f"with ζ = β_n/√(5/6) = {beta / SQRT_5_6:.6g}")
    else:
        beta = thornton_gamma(p.en)
        handed = {"en": float(p.en)}
        zeta_rule = (f"is handed en = {p.en:g}: its Thornton fit sets β_n = {beta:.6g}, so ζ = "
                     f"β_n/√(5/6) = {beta / SQRT_5_6:.6g}")
    values = contact_values(False, overlap, e_star=e_star, g_star=g_star, r_star=r_star,
                            m_star=m_star, zeta=beta / SQRT_5_6)
    rules.update({
        E_STAR: (f"Ip2_FrictMat_FrictMat_MindlinPhys mixes the sphere's FrictMat (young = "
                 f"{mine['young']:.6g} Pa, poisson = {mine['poisson']:g}) with {label} "
                 f"({other['young']:.6g} Pa, {other['poisson']:g}) by the standard rules"),
        G_STAR: "the standard G* of the same two materials (2023.02a)",
        STIFFNESS: "S_n = 3/2·k_no·√δ = 2E*√(R*δ)",
        DAMPING: "c_n = 2β_n√(m̄ S_n)",
        ZETA: zeta_rule,
    })
    return Equivalents(values, handed, rules)


# --- render -----------------------------------------------------------------------------------

def naive_plan(p: YadePlan) -> YadePlan:
    """``translation=naive`` from the YADE manual (docs/engines.md#yade-pitfalls): the default
    ``Ig2_Wall_Sphere_ScGeom`` (the wall's reference radius is the sphere's, R* = R/2: t_c
    +14.9 %) and ``en = e`` (YADE's Thornton fit of the clamped inverse) instead of betan.
    Hooke (ViscElMat) and bonded laws keep their faithful input."""
    if p.law != "hertz":
        return dataclasses.replace(p, native={**p.native, naive.NAIVE_KEY: "the manual's "
                                              "defaults mean this scenario"})
    e = float(p.scenario.contact.restitution)
    native = {k: v for k, v in p.native.items() if k not in ("betan", "betas")}
    native.update(_first_contact_stiffness(p.scenario, 1.0), en=e, wall_refR_factor=1.0)
    notes = []
    if p.walls:
        notes.append("the default Wall geometry (hertzian=False): the wall's radius is the "
                     "sphere's, so R* = R/2")
    notes.append(f"en = {e:g} (YADE's Thornton fit) instead of betan from the damping ratio"
                 + ("" if p.scenario.contact.tangential_damping or e >= 1.0 else
                    "; es defaults to en, so the tangential dashpot is on too"))
    native[naive.NAIVE_KEY] = "; ".join(notes)
    return dataclasses.replace(p, native=native, wall_hertzian=False, en=e)


def plan_data(p: YadePlan) -> dict:
    """The driver's data file (SI): the plan without the scenario and the native report (and
    without the naive fields of a faithful plan, or the periodic cell of a plan without)."""
    skip = {"scenario", "native"} | ({"wall_hertzian", "en"} if p.en is None and p.wall_hertzian
                                     else set()) | ({"periodic"} if p.periodic is None else set())
    fields = [f.name for f in dataclasses.fields(YadePlan) if f.name not in skip]
    data: dict = {"format": driver.FORMAT}
    for name in fields:
        value = getattr(p, name)
        if isinstance(value, tuple) and value and dataclasses.is_dataclass(value[0]):
            value = [dataclasses.asdict(item) for item in value]
        elif dataclasses.is_dataclass(value):
            value = dataclasses.asdict(value)
        data[name] = value
    return data


def data_text(data: dict) -> str:
    """JSON with one line per top-level entry and per item of a list of records (spheres,
    materials, ...): exact floats (repr), readable and diffable."""
    def dump(v):
        return json.dumps(v, allow_nan=False)

    lines = []
    for key, value in data.items():
        if isinstance(value, (list, tuple)) and value and isinstance(value[0], (dict, list,
                                                                                   tuple)):
            items = ",\n".join(f"  {dump(item)}" for item in value)
            lines.append(f" {dump(key)}: [\n{items}\n ]")
        else:
            lines.append(f" {dump(key)}: {dump(value)}")
    return "{\n" + ",\n".join(lines) + "\n}\n"


@functools.cache
def driver_source() -> str:
    """The driver's source as the installed package holds it (a wheel ships it)."""
    return importlib.resources.files(__package__).joinpath(DRIVER_FILE).read_text(
        encoding="utf-8")


@functools.cache
def loads_source() -> str:
    """own_solver/loads.py, the one definition of a load's magnitude: the driver imports its
    ``piecewise_linear`` from this copy (it needs only numpy, which YADE's Python has)."""
    return importlib.resources.files("own_solver").joinpath("loads.py").read_text(
        encoding="utf-8")


@functools.cache
def servo_source() -> str:
    """own_solver.periodic.servo_strain_rate, the one definition of the servo law, as a module
    of its own: the driver imports it from this copy (it uses builtins only; a test runs the
    copy against the original)."""
    return ("# own_solver.periodic.servo_strain_rate, copied by the workbench's YADE adapter\n"
            + inspect.getsource(servo_strain_rate))


def _environment() -> jinja2.Environment:
    return template_environment("yade")


def render(p: YadePlan, engine_name: str = "yade") -> InputBundle:
    entry = _environment().get_template("run.py.j2").render(
        entry=SCRIPT, driver=DRIVER_FILE, driver_module=Path(DRIVER_FILE).stem, data=DATA_FILE)
    files = {SCRIPT: entry, DRIVER_FILE: driver_source(), driver.LOADS_FILE: loads_source(),
             DATA_FILE: data_text(plan_data(p))}
    if p.periodic is not None:
        files[driver.SERVO_FILE] = servo_source()
    files.update(scenario_file(p.scenario))
    return InputBundle(engine=engine_name, files=files, entry=SCRIPT)


# --- the engine -------------------------------------------------------------------------------

class YadeEngine(Engine):
    name = "yade"
    display_name = "YADE"
    # pkg/dem/HertzMindlin.cpp, ScGeom.cpp (docs/engines.md#tangential-rules)
    tangential_rule = TangentialRule(cap="spring", frame="small_angle",
                                     levers="full_radius_plane", limit="sampled",
                                     histories=("force",), native_history="force")
    tangential_source = ("Law2_ScGeom_MindlinPhys_Mindlin adds k_s times the increment to the "
                         "stored shear force and never rescales it")
    executable_names = ("yade",)
    install_hint = "install the Debian package: apt-get install --no-install-recommends yade"
    #: measured here: start-up 2.5 s, 160 µs per step of a sphere pair (the per-step Python
    #: sampling), 4e5 particle-steps/s in a settled bed
    speed = (2.5, 1.6e-4, 4e5)
    style = ("tab:orange", "-.")
    periodic_cell = True
    models = {"bond_failure": ModelChoice(
        "force_only", "CohFrictPhys bonds (fragile) break on the normal and the shear force "
        "only: tension -F_n > normalAdhesion or shear |F_s| > shearAdhesion; the bending and "
        "twisting moments are capped plastically (etaRoll, etaTwist) but never break a bond "
        "(docs/engines.md#yade-bonds)")}
    error_markers = Engine.error_markers + (
        r"^terminate called after throwing",
        r"Undefined or ambiguous IPhys dispatch",
    )

    # --- detection -----------------------------------------------------------------------
    def _detect_version(self, exe: str) -> str:
        out = probe([exe, "--version"], env=dict(self.launch().env),
                    timeout_s=self.probe_timeout_s)
        m = re.search(r"Yade version:\s*(\S+)", out.stdout + out.stderr)
        if not m:
            raise ValueError(f"no 'Yade version:' line in the output of {exe} --version")
        return m.group(1)

    def identity_files(self) -> list[Path]:
        """The ``yade`` script and the DEM libraries it loads (``lib/<arch>/yade-<flavour>/``:
        libpkg_dem, libpkg_common), found beside the resolved script."""
        files = super().identity_files()
        if files:
            script = files[0].resolve()
            prefix = script.parent.parent
            for folder in sorted(prefix.glob(f"lib/*/{script.name}")) + [
                    prefix / "lib" / script.name]:
                files += [folder / name for name in ("libpkg_dem.so", "libpkg_common.so")
                          if (folder / name).exists()]
        return files

    def capabilities(self) -> list[str]:
        return super().capabilities() + [
            "hertz-mindlin", "walls-hertzian", "walls-axis-aligned-only", "hooke-viscel",
            "bonds-cohfrict", "clamped-only", "local-damping", "loads", "fixed-spheres",
            "contacts-table", "energy", "periodic-cell"]

    # --- plan and render (pure) ------------------------------------------------------------
    def plan(self, scenario: Scenario) -> YadePlan:
        result = plan(scenario)
        return naive_plan(result) if scenario.translation == "naive" else result

    def contact_equivalents(self, plan: Plan, contact: Contact) -> Equivalents:
        assert isinstance(plan, YadePlan)
        return _equivalents(plan, contact)

    def render_plan(self, plan: Plan) -> InputBundle:
        assert isinstance(plan, YadePlan)
        return render(plan, self.name)

    # --- run -------------------------------------------------------------------------------
    def command(self, bundle: InputBundle, workdir: Path) -> list[str]:
        exe = self.executable() or "yade"
        return [exe, f"-j{int(self.profile.threads)}", "-n", "-x", bundle.entry]

    def check_output(self, record: RunRecord) -> None:
        super().check_output(record)
        status = record.workdir / STATUS_FILE
        if not status.exists():
            raise ParseError(f"{STATUS_FILE} missing: the YADE script did not finish",
                             **self.evidence(record))

    def stepping_time(self, workdir: Path) -> tuple[float | None, str]:
        """The driver's perf_counter marks: from the end of the step-0 hook to the start of
        the step-N hook (N force evaluations and integrations)."""
        path = Path(workdir) / TIMING_FILE
        try:
            wall = json.loads(path.read_text())["wall_s"]
            wall = None if wall is None else float(wall)
        except (OSError, ValueError, KeyError, TypeError):
            return None, f"no wall_s in {TIMING_FILE}"
        if wall is None:
            return None, f"{TIMING_FILE}: the run stopped before its last step"
        return wall, f"perf_counter marks around steps 0..N in the driver ({TIMING_FILE})"

    # --- read ------------------------------------------------------------------------------
    def read(self, workdir: Path) -> Trajectory:
        workdir = Path(workdir)
        scenario = self.scenario_of(workdir)
        evidence = dict(engine=self.name, run_dir=workdir)
        if not (workdir / STATUS_FILE).exists():
            raise ParseError(f"{STATUS_FILE} missing: the YADE script did not finish", **evidence)
        try:
            particles = pd.read_csv(workdir / driver.PARTICLES_FILE)
            contacts = pd.read_csv(workdir / driver.CONTACTS_FILE)
            bonds = pd.read_csv(workdir / driver.BONDS_FILE)
            energy_raw = pd.read_csv(workdir / driver.ENERGY_FILE)
        except (OSError, ValueError, pd.errors.ParserError) as exc:
            raise ParseError(f"unreadable YADE output: {exc}", **evidence) from exc
        bonds["intact"] = bonds["intact"].astype(bool)
        energy = self._energy(particles, energy_raw, scenario)
        cell = None
        if scenario.periodic is not None:
            try:
                cell = pd.read_csv(workdir / driver.CELL_FILE)
            except (OSError, ValueError, pd.errors.ParserError) as exc:
                raise ParseError(f"unreadable YADE cell table: {exc}", **evidence) from exc
            if tuple(cell.columns) != driver.CELL_COLUMNS or cell.empty:
                raise ParseError(f"{driver.CELL_FILE} holds no rows of the columns "
                                 f"{', '.join(driver.CELL_COLUMNS)}", **evidence)
        return Trajectory(particles=particles, contacts=contacts, bonds=bonds, energy=energy,
                          cell=cell)

    @staticmethod
    def _energy(particles: pd.DataFrame, raw: pd.DataFrame, scenario: Scenario) -> pd.DataFrame:
        """Kinetic, rotational and gravity potential from the particle rows; the elastic energy
        stored in the contacts and bonds and the work of the loads as the driver summed them.
        Dissipation is not reported by YADE's laws used here, so it is NaN (not a residual)."""
        energy = mechanical_energy(particles, scenario)
        if raw.empty:
            return energy
        raw = raw.groupby("t_s", sort=True).first().reset_index()
        energy = energy.drop(columns=["elastic_J"]).merge(
            raw[["t_s", "elastic_J", "load_work_J"]], on="t_s", how="left")
        return energy.rename(columns={"load_work_J": "external_work_J"})

    def readback(self, workdir: Path) -> dict:
        """The interaction parameters YADE computed for the first contact of each kind
        (sphere_sphere, sphere_wall, bond), as the driver read them back."""
        path = Path(workdir) / READBACK_FILE
        return json.loads(path.read_text()) if path.exists() else {}


ENGINE_CLASS = YadeEngine
