"""LAMMPS adapter: the PyPI wheel ``lammps`` (GRANULAR + BPM packages) run as ``lmp``.

How the Scenario maps onto LAMMPS (units si; the numbers it was given are in
:meth:`LammpsEngine.native_parameters`):

* Spheres: ``atom_style sphere`` (``bpm/sphere`` when there are bonds), read from a data file with
  one atom type per sphere material; fixed spheres are left out of the integrator group (no
  ``setforce``, so their contact force is still reported) and get zero velocities.
* Contacts: ``pair_style granular`` with ``hertz/material E e nu`` or ``hooke k_n e``, ALWAYS
  ``damping coeff_restitution`` (the default ``viscoelastic`` does not read e). LAMMPS derives the
  dashpot from e by the standard ln-e law, so it is given ``e_engine =
  engine_restitution(damping_ratio(e, law))``: the same damping ratio zeta as every other engine
  (gamma_n = 2 sqrt(5/6) zeta sqrt(S_n m*) for Hertz, 2 zeta sqrt(k_n m*) for Hooke).
  ``tension_at_separation=false`` -> ``limit_damping``.
* Moduli: LAMMPS computes a contact's E* = E/(2(1-nu^2)) and G* = E/(4(2-nu)(1+nu)) from ONE
  (E, nu) pair, as if both bodies were that material (pair_coeff I J and every wall fix alike).
  For a contact of materials 1, 2 the adapter gives the "same-material partner" (E_x, nu_x) that
  reproduces both the true E* and the true G* exactly: with r = G*/E*,
  nu_x = (1 - 4r)/(1 - 2r) and E_x = 2(1 - nu_x^2) E*. For a rigid wall this is E_x = 2E,
  nu_x = nu; for identical materials E_x = E, nu_x = nu. (r lies between the two materials'
  (1 - nu)/(2(2 - nu)), so nu_x lies between their Poisson ratios: always a valid material.)
* Tangential: Hertz -> ``mindlin NULL`` (k_t = 8 G* a); Hooke -> ``linear_history k_n`` (k_t = k_n).
  LAMMPS's tangential damping is x_gamma_t times the normal damping coefficient; the workbench
  means the same zeta with k_t, i.e. eta_t = 2 sqrt(5/6) zeta sqrt(k_t m*), so
  x_gamma_t = sqrt(k_t/S_n) = 2 sqrt(G*/E*) for Hertz (constant for given materials) and 1 for
  Hooke; 0 when ``tangential_damping`` is false.
* Rolling resistance: ``rolling sds k_roll 0 mu_r`` (torque = R* x spring force, capped at
  mu_r R* F_n). k_roll is constant in LAMMPS; it is set to the EPSD2 value k_t (k_roll R*^2 =
  k_t R*^2) at the overlap the case expects (``max_overlap_m``, else 1 % of the radius).
* Walls: axis-aligned planes -> ``fix wall/gran granular ... xplane|yplane|zplane``, any other
  plane -> ``fix wall/gran/region granular ... region`` with a ``region plane`` (side in = the
  side the normal points to). One fix per (wall, sphere material), each with its partner E_x, nu_x.
* Bonds: ``bond_style bpm/rotational smooth no`` from the data file, ``special_bonds lj 0 1 1
  coul 1 1 1`` (intact bonds exclude the pair contact; a broken bond's pair is left to pair
  granular), coefficient order k_r k_s k_t k_b f_rc f_sc tau_tc tau_bc (read in the installed
  version's source ``coeff()``; its doc page lists tau_bc before tau_tc) with the parallel-bond
  beam mapping k_r = E A/L, k_s = G A/L, k_t = G J/L, k_b = E I/L, f_rc = sigma_c A,
  f_sc = tau_c A, tau_tc = tau_c J/R, tau_bc = sigma_c I/R, R = radius_ratio min(R_i, R_j).
  LAMMPS breaks a bond when f_r/f_rc + |f_s|/f_sc + |tau_b|/tau_bc + |tau_t|/tau_tc >= 1 (additive),
  so only single-mode loading (pure tension) is comparable with Potyondy-Cundall.
* Loads: ``fix addforce`` with an equal-style variable of ``time`` (piecewise linear as a sum of
  ramps ``(time - t_k)*(time > t_k)``); gravity: ``fix gravity``; Cundall local damping:
  ``fix damping/cundall alpha alpha`` (f_k *= 1 - alpha sign(f_k v_k), forces and torques).
* Output: ``fix store/force`` is defined after the walls and before gravity, loads and damping,
  so it holds exactly the contact + bond force at the step's positions; dumped with
  ``%.17g`` every ``output_every`` steps from step 0, with velocities at the same step (velocity
  Verlet: no realignment needed). Wall contacts from the wall fixes' ``contacts`` arrays, sphere
  contacts from ``compute pair/local`` + ``property/local``, broken bonds from the BPM
  ``store/local`` fix.
"""

from __future__ import annotations

import importlib.metadata
import importlib.resources
import importlib.util
import math
import os
import re
import sys
from pathlib import Path

import jinja2
import numpy as np
import pandas as pd

from own_solver.materials import contact_moduli

from .. import damping
from ..errors import InputError, ParseError, UnstableRun
from ..scenario import Material, Scenario, Wall
from ..trajectory import Trajectory, mechanical_energy
from .base import (
    STDERR_FILE,
    STDOUT_FILE,
    SUPPORTED,
    Engine,
    InputBundle,
    RunRecord,
    Support,
    output_tail,
    probe,
    scenario_file,
    template_environment,
)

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
            "fixed_spheres", "local_damping", "bonds", "contacts_table", "bonds_table", "mpi")


def num(value: float) -> str:
    """A float exactly, in Python's shortest round-trip form (LAMMPS reads it as a double)."""
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"a finite number is needed in a LAMMPS input, got {value!r}")
    return repr(value)


# --- contact mechanics shared by render and native_parameters ---------------------------------

def partner_material(e1: float, nu1: float, e2: float, nu2: float) -> tuple[float, float]:
    """The (E_x, nu_x) of the 'same-material' contact LAMMPS computes that has the true E* and G*.

    LAMMPS uses E* = E_x / (2(1 - nu_x^2)), G* = E_x / (4 (2 - nu_x)(1 + nu_x)). With r = G*/E*,
    nu_x = (1 - 4r)/(1 - 2r) and E_x = 2 (1 - nu_x^2) E*. Exact special cases: identical
    materials give (E1, nu1); a rigid partner (e2 = inf) with any nu gives (2 E1, nu1).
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
    return e_x / (2.0 * (1.0 - nu_x**2)), e_x / (4.0 * (2.0 - nu_x) * (1.0 + nu_x))


def _expected_overlap(scenario: Scenario) -> float:
    if scenario.max_overlap_m:
        return float(scenario.max_overlap_m)
    return 0.01 * min(s.radius_m for s in scenario.spheres)


def _environment_template() -> jinja2.Environment:
    return template_environment("lammps", trim_blocks=False)


def _axis_of(normal) -> tuple[str, float] | None:
    """('x'|'y'|'z', +-1) when the unit normal is exactly a coordinate axis, else None."""
    nonzero = [k for k, c in enumerate(normal) if c != 0.0]
    if len(nonzero) == 1 and abs(normal[nonzero[0]]) == 1.0:
        k = nonzero[0]
        return "xyz"[k], math.copysign(1.0, normal[k])
    return None


def load_expression(times: tuple[float, ...], forces: tuple[float, ...]) -> str:
    """``Load.magnitude_N`` as a LAMMPS equal-style formula of ``time``: a sum of ramps.

    F(t) = F_0 + s_1 (t - t_0)[t > t_0] + sum_{k=1}^{K-2} (s_{k+1} - s_k)(t - t_k)[t > t_k]:
    the first value before t_0, linear between the points, the last segment extended after the
    last one.
    """
    terms = [f"({num(forces[0])})"]
    slopes = [(forces[k] - forces[k - 1]) / (times[k] - times[k - 1])
              for k in range(1, len(times))]
    previous = 0.0
    for k, slope in enumerate(slopes):
        change = slope - previous
        previous = slope
        if change != 0.0:
            t_k = num(times[k])
            terms.append(f"({num(change)})*(time-({t_k}))*(time>({t_k}))")
    return "+".join(terms)


class LammpsEngine(Engine):
    name = "lammps"
    executable_names = ("lmp",)
    install_hint = ("install the PyPI wheels lammps==2025.7.22.4.0 and mpich==5.0.2 into the "
                    "Python environment that runs the workbench, or set [engines.lammps] "
                    "executable in the workbench config")
    default_timeout_s = 600.0
    max_steps = 2**31 - 1  # "run N": "Invalid run command N value" beyond a 32-bit integer
    #: measured here: start-up 0.25 s, 22 µs per step of a sphere pair, 1.5e6 particle-steps/s
    #: in a settled bed
    speed = (0.25, 2.2e-5, 1.5e6)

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
        """A launcher prefix for the profile (``launcher = [...]``): the mpich wheel's mpiexec."""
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

    def environment(self) -> dict[str, str]:
        """The profile environment plus the wheel's library path (never the user's job)."""
        env = self.profile.environment()
        dirs = [str(self.mpi_library_dir())]
        pkg = self.wheel_package_dir()
        if pkg is not None:
            dirs.append(str(pkg))
        if env.get("LD_LIBRARY_PATH"):
            dirs.append(env["LD_LIBRARY_PATH"])
        env["LD_LIBRARY_PATH"] = os.pathsep.join(dirs)
        return env

    def _detect_version(self, exe: str) -> str:
        out = probe([exe, "-h"], env=self.environment(), timeout_s=self.probe_timeout_s)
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

    def capabilities(self) -> list[str]:
        if not self.available():
            return []
        caps = [p for p in ("GRANULAR", "BPM") if p in self._packages]
        return caps + [f for f in FEATURES if f != "bonds" or "BPM" in self._packages]

    # --- support ---------------------------------------------------------------------------
    def supports(self, scenario: Scenario) -> Support:
        law = scenario.contact
        if scenario.capillary is not None:
            return Support(False, "LAMMPS pair granular has no liquid-bridge (capillary) model")
        zeta = damping.damping_ratio(law.restitution, law.damping_law)
        if damping.engine_restitution(zeta) is None:
            return Support(False, f"restitution {law.restitution!r} with damping_law "
                           f"{law.damping_law} needs damping ratio {zeta:.4g} >= 1 (overdamped); "
                           "LAMMPS takes the damping only as a coefficient of restitution "
                           "(damping coeff_restitution), which cannot express it. Use a larger "
                           "restitution (a clamped contact cannot rebound below e^-2 = 0.135 "
                           "unless overdamped)")
        if scenario.bonds:
            self.availability()
            if self._packages and "BPM" not in self._packages:
                return Support(False, "this LAMMPS build lacks the BPM package (bonds)")
        return SUPPORTED

    # --- render ----------------------------------------------------------------------------
    def _types(self, scenario: Scenario) -> dict[str, int]:
        used = {s.material for s in scenario.spheres}
        names = [m.name for m in scenario.materials if m.name in used]
        return {name: k + 1 for k, name in enumerate(names)}

    def _contact_model(self, scenario: Scenario, sphere_mat: Material, other: Material,
                       r_star: float) -> dict:
        """The granular model arguments of one contact class (numbers already formatted)."""
        law = scenario.contact
        zeta = damping.damping_ratio(law.restitution, law.damping_law)
        e_engine = damping.engine_restitution(zeta)
        if e_engine is None:
            raise InputError("restitution", law.restitution, self.supports(scenario).reason)
        e_x, nu_x = partner_material(sphere_mat.youngs_modulus_Pa, sphere_mat.poisson_ratio,
                                     other.youngs_modulus_Pa, other.poisson_ratio)
        e_star, g_star = lammps_moduli(e_x, nu_x)
        overlap = _expected_overlap(scenario)
        model = {"normal": law.normal_model, "restitution": e_engine,
                 "limit_damping": not law.tension_at_separation, "friction": law.friction,
                 "youngs_modulus": e_x, "poisson_ratio": nu_x, "E_eff": e_star, "G_eff": g_star,
                 "zeta": zeta}
        if law.normal_model == "hertz":
            x_gamma_t = 2.0 * math.sqrt(g_star / e_star)
            k_t_expected = 8.0 * g_star * math.sqrt(r_star * overlap)
            model.update(normal_stiffness=None, tangential_stiffness=None)
        else:
            x_gamma_t = 1.0
            k_t_expected = float(law.normal_stiffness_N_m)
            model.update(normal_stiffness=float(law.normal_stiffness_N_m),
                         tangential_stiffness=float(law.normal_stiffness_N_m))
        model["x_gamma_t"] = x_gamma_t if law.tangential_damping else 0.0
        model["rolling"] = ({"k_roll": k_t_expected, "gamma_roll": 0.0,
                             "mu_roll": law.rolling_friction}
                            if law.rolling_friction > 0.0 else None)
        return model

    @staticmethod
    def _format(model: dict) -> dict:
        out = {}
        for key, value in model.items():
            if isinstance(value, bool) or isinstance(value, str) or value is None:
                out[key] = value
            elif isinstance(value, dict):
                out[key] = {k: num(v) for k, v in value.items()}
            else:
                out[key] = num(value)
        return out

    def _pair_models(self, scenario: Scenario) -> list[tuple[int, int, dict]]:
        types = self._types(scenario)
        radius = {}
        for s in scenario.spheres:
            radius.setdefault(s.material, []).append(s.radius_m)
        out = []
        names = list(types)
        for a_i, a in enumerate(names):
            for b in names[a_i:]:
                ra, rb = min(radius[a]), min(radius[b])
                model = self._contact_model(scenario, scenario.material(a), scenario.material(b),
                                            ra * rb / (ra + rb))
                out.append((types[a], types[b], model))
        return out

    def _wall_models(self, scenario: Scenario) -> list[dict]:
        types = self._types(scenario)
        out = []
        for k, w in enumerate(scenario.walls):
            for name, t in types.items():
                r_min = min(s.radius_m for s in scenario.spheres if s.material == name)
                model = self._contact_model(scenario, scenario.material(name),
                                            scenario.material(w.material), r_min)
                out.append({"wall": w, "index": k + 1, "type": t, "model": model,
                            "fix_id": f"wall{k + 1}_type{t}", "group": f"type{t}"})
        return out

    @staticmethod
    def _bond_geometry(scenario: Scenario) -> list[dict]:
        """Per bond: the beam coefficients of the parallel bond (physics.md section 5.4)."""
        bm = scenario.bond_material
        out = []
        for b in scenario.bonds:
            si, sj = scenario.sphere(b.i), scenario.sphere(b.j)
            length = math.dist(si.position_m, sj.position_m)
            rb = bm.radius_ratio * min(si.radius_m, sj.radius_m)
            area, inertia, polar = math.pi * rb**2, math.pi * rb**4 / 4.0, math.pi * rb**4 / 2.0
            e_b, g_b = bm.youngs_modulus_Pa, bm.shear_modulus_Pa
            sig, tau = bm.tensile_strength_Pa, bm.shear_strength_Pa
            def strength(x: float) -> float:
                return UNBREAKABLE if math.isinf(x) else x

            out.append({
                "i": b.i, "j": b.j, "L_b": length, "R_b": rb, "A": area, "I": inertia, "J": polar,
                "k_r": e_b * area / length, "k_s": g_b * area / length,
                "k_t": g_b * polar / length, "k_b": e_b * inertia / length,
                "f_rc": strength(sig * area), "f_sc": strength(tau * area),
                "tau_tc": strength(tau * polar / rb), "tau_bc": strength(sig * inertia / rb)})
        return out

    @staticmethod
    def _box(scenario: Scenario) -> list[float]:
        """A fixed box around everything the run can reach (atoms leaving it are 'lost')."""
        r_max = max(s.radius_m for s in scenario.spheres)
        m_min = min(s.mass_kg for s in scenario.spheres)
        t = scenario.n_steps * scenario.dt_s
        v_max = max(math.hypot(*s.velocity_m_s) for s in scenario.spheres)
        f_max = sum(max(abs(f) for f in ld.forces_N) + abs(
            (ld.forces_N[-1] - ld.forces_N[-2]) / (ld.times_s[-1] - ld.times_s[-2]) * t
            if len(ld.times_s) > 1 else 0.0) for ld in scenario.loads)
        a_max = math.hypot(*scenario.gravity_m_s2) + f_max / m_min
        margin = max(10.0 * r_max, 2.0 * (v_max * t + 0.5 * a_max * t * t) + 4.0 * r_max)
        box = []
        for k in range(3):
            coords = [s.position_m[k] for s in scenario.spheres]
            coords += [w.point_m[k] for w in scenario.walls]
            box += [min(coords) - margin, max(coords) + margin]
        return box

    def render(self, scenario: Scenario) -> InputBundle:
        support = self.supports(scenario)
        if not support:
            raise InputError("scenario", scenario.name,
                             f"something LAMMPS can run: {support.reason}")
        env = _environment_template()
        types = self._types(scenario)
        bonded = bool(scenario.bonds)
        atom_style = "bpm/sphere" if bonded else "sphere"
        ordered = sorted(scenario.spheres, key=lambda s: s.id)

        spheres = []
        for s in ordered:
            v = (0.0, 0.0, 0.0) if s.fixed else s.velocity_m_s
            w = (0.0, 0.0, 0.0) if s.fixed else s.angular_velocity_rad_s
            spheres.append({"id": s.id, "type": types[s.material], "diameter": num(2 * s.radius_m),
                            "density": num(s.density_kg_m3),
                            "x": num(s.position_m[0]), "y": num(s.position_m[1]),
                            "z": num(s.position_m[2]), "vx": num(v[0]), "vy": num(v[1]),
                            "vz": num(v[2]), "wx": num(w[0]), "wy": num(w[1]), "wz": num(w[2])})

        bond_types, bonds = [], []
        if bonded:
            keys: dict[tuple, int] = {}
            for g in self._bond_geometry(scenario):
                coeff = tuple(g[k] for k in ("k_r", "k_s", "k_t", "k_b", "f_rc", "f_sc",
                                             "tau_tc", "tau_bc"))
                if coeff not in keys:
                    keys[coeff] = len(keys) + 1
                    bond_types.append(dict(type=keys[coeff], **{
                        k: num(v) for k, v in zip(("k_r", "k_s", "k_t", "k_b", "f_rc", "f_sc",
                                                   "tau_tc", "tau_bc"), coeff, strict=True)}))
                bonds.append({"type": keys[coeff], "i": g["i"], "j": g["j"]})
        bm = scenario.bond_material
        bond_break = "yes" if bonded and not (math.isinf(bm.tensile_strength_Pa)
                                              and math.isinf(bm.shear_strength_Pa)) else "no"

        walls = []
        for wm in self._wall_models(scenario):
            w: Wall = wm["wall"]
            axis = _axis_of(w.normal)
            entry = {"fix_id": wm["fix_id"], "group": wm["group"],
                     "model": self._format(wm["model"])}
            if axis is not None:
                pos = num(w.point_m["xyz".index(axis[0])])
                entry.update(style="plane", axis=axis[0], lo=pos if axis[1] > 0 else "NULL",
                             hi="NULL" if axis[1] > 0 else pos)
            else:
                entry.update(style="region", region_id=f"{wm['fix_id']}_plane",
                             point=[num(c) for c in w.point_m],
                             normal=[num(c) for c in w.normal])
            walls.append(entry)

        g = scenario.gravity_m_s2
        g_mag = math.sqrt(sum(c * c for c in g))
        gravity = ({"magnitude": num(g_mag), "direction": [num(c / g_mag) for c in g]}
                   if g_mag > 0.0 else None)
        loads = [{"sphere_id": ld.sphere_id, "direction": [num(c) for c in ld.direction],
                  "expression": load_expression(ld.times_s, ld.forces_N)}
                 for ld in scenario.loads]

        columns = ["id", "x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz",
                   "f_contact_force[1]", "f_contact_force[2]", "f_contact_force[3]"]
        if bonded:
            columns.append("c_nbond")
        for w in walls:
            columns += [f"f_{w['fix_id']}[{k}]" for k in (1, 2, 3, 4)]

        mobile = [s.id for s in ordered if not s.fixed]
        fixed = [s.id for s in ordered if s.fixed]
        r_max = max(s.radius_m for s in scenario.spheres)
        context = {
            "atom_style": atom_style, "bonded": bonded, "data_file": DATA_FILE,
            "mobile_ids": _id_list(mobile) if mobile else "0",
            "fixed_ids": _id_list(fixed) if fixed else "",
            "types": [{"type": t} for t in types.values()],
            "pair_coeffs": [{"i": i, "j": j, "model": self._format(m)}
                            for i, j, m in self._pair_models(scenario)],
            "skin": num(0.5 * r_max),
            "neighbor_style": "nsq" if len(ordered) <= NSQ_MAX_SPHERES else "bin",
            "bond_types": bond_types, "bond_break": bond_break, "walls": walls,
            # ghosts must reach across the longest bond, stretched (LAMMPS warns otherwise)
            "comm_cutoff": num(2.0 * max(g["L_b"] for g in self._bond_geometry(scenario))
                               + 0.5 * r_max) if bonded else None,
            "gravity": gravity, "loads": loads,
            "local_damping": num(scenario.local_damping) if scenario.local_damping > 0 else None,
            "integrator": "nve/bpm/sphere" if bonded else "nve/sphere",
            "pair_contacts": len(ordered) > 1, "output_every": int(scenario.output_every),
            "contacts_file": CONTACTS_FILE, "broken_file": BROKEN_FILE,
            "particles_file": PARTICLES_FILE, "particle_columns": " ".join(columns),
            "dt": num(scenario.dt_s), "n_steps": int(scenario.n_steps),
            "thermo_every": max(int(scenario.output_every), int(scenario.n_steps) // 100, 1),
        }
        data_context = {"spheres": spheres, "n_types": len(types), "bonded": bonded,
                        "bonds": bonds, "bond_types": bond_types, "atom_style": atom_style,
                        "box": [num(b) for b in self._box(scenario)]}
        files = {INPUT_FILE: env.get_template("in.lammps.j2").render(**context),
                 DATA_FILE: env.get_template("spheres.data.j2").render(**data_context)}
        files.update(scenario_file(scenario))
        return InputBundle(engine=self.name, files=files, entry=INPUT_FILE)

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
        contacts = self._read_contacts(workdir, scenario, table, bonds)
        energy = mechanical_energy(particles, scenario)
        traj = Trajectory(particles=particles, contacts=contacts, bonds=bonds, energy=energy)
        return self.check_trajectory(traj, workdir, scenario)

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

    def _read_contacts(self, workdir, scenario, table, bonds) -> pd.DataFrame:
        rows = []
        radius = {s.id: s.radius_m for s in scenario.spheres}
        dt = scenario.dt_s
        wall_models = self._wall_models(scenario)
        for step, col in table:
            ids = col["id"].astype(int)
            pos = np.column_stack([col["x"], col["y"], col["z"]])
            for wm in wall_models:
                w: Wall = wm["wall"]
                fid = wm["fix_id"]
                flag = col[f"f_{fid}[1]"]
                force = np.column_stack([col[f"f_{fid}[{k}]"] for k in (2, 3, 4)])
                n = np.asarray(w.normal)
                for k in np.nonzero(flag != 0.0)[0]:
                    fn = float(force[k] @ n)
                    ft = float(np.linalg.norm(force[k] - fn * n))
                    overlap = radius[ids[k]] - float((pos[k] - np.asarray(w.point_m)) @ n)
                    rows.append((step * dt, int(ids[k]), w.id, overlap, fn, ft))
        path = workdir / CONTACTS_FILE
        if path.exists() and len(scenario.spheres) > 1:
            intact = set()
            if bonds is not None:
                for t, i, j, ok in bonds.itertuples(index=False):
                    if ok:
                        intact.add((round(t / dt), min(i, j), max(i, j)))
            for step, _, data in read_dump(path, local=True):
                for a, b, dist, force, ft in data:
                    i, j = int(min(a, b)), int(max(a, b))
                    overlap = radius[i] + radius[j] - dist
                    if overlap <= 0.0 or (step, i, j) in intact:
                        continue
                    rows.append((step * dt, i, j, overlap, force, ft))
        return pd.DataFrame(rows, columns=["t_s", "i", "j", "overlap_m", "fn_N", "ft_N"]
                            ).sort_values(["t_s", "i", "j"], kind="stable")

    # --- native parameters -----------------------------------------------------------------
    def native_parameters(self, scenario: Scenario) -> dict[str, float | str]:
        law = scenario.contact
        zeta = damping.damping_ratio(law.restitution, law.damping_law)
        e_engine = damping.engine_restitution(zeta)
        out: dict[str, float | str] = {
            "dt": scenario.dt_s, "run_steps": float(scenario.n_steps),
            "damping": "coeff_restitution", "damping_ratio": zeta,
            "coeff_restitution": e_engine if e_engine is not None else "unsupported (zeta >= 1)",
            "limit_damping": "no" if law.tension_at_separation else "yes",
        }
        if e_engine is None:
            return out
        types = self._types(scenario)

        def put(prefix: str, m: dict) -> None:
            if m["normal"] == "hertz":
                out[f"{prefix}_E"] = m["youngs_modulus"]
                out[f"{prefix}_nu"] = m["poisson_ratio"]
                out[f"{prefix}_E_eff"] = m["E_eff"]
                out[f"{prefix}_G_eff"] = m["G_eff"]
            else:
                out[f"{prefix}_k_n"] = m["normal_stiffness"]
                out[f"{prefix}_k_t"] = m["tangential_stiffness"]
            out[f"{prefix}_x_gamma_t"] = m["x_gamma_t"]
            out[f"{prefix}_mu"] = m["friction"]
            if m["rolling"]:
                out[f"{prefix}_k_roll"] = m["rolling"]["k_roll"]
                out[f"{prefix}_gamma_roll"] = m["rolling"]["gamma_roll"]
                out[f"{prefix}_mu_roll"] = m["rolling"]["mu_roll"]

        for name, t in types.items():
            out[f"type{t}_material"] = name
        for i, j, m in self._pair_models(scenario):
            put(f"pair_{i}_{j}", m)
        for wm in self._wall_models(scenario):
            put(f"wall{wm['index']}_type{wm['type']}", wm["model"])
        if scenario.bonds:
            for k, g in enumerate(self._bond_geometry(scenario)):
                for key in ("k_r", "k_s", "k_t", "k_b", "f_rc", "f_sc", "tau_tc", "tau_bc"):
                    out[f"bond{k + 1}_{key}"] = g[key]
                out[f"bond{k + 1}_r0"] = g["L_b"]
            out["bond_smooth"] = "no"
            out["bond_criterion"] = "f_r/f_rc + |f_s|/f_sc + |tau_b|/tau_bc + |tau_t|/tau_tc >= 1"
        if scenario.local_damping > 0:
            out["damping_cundall_gamma_lin"] = scenario.local_damping
            out["damping_cundall_gamma_ang"] = scenario.local_damping
        return out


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
