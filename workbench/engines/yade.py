"""The ``yade`` engine: YADE 2023.02a (Debian package ``yade``), driven as ``yade -jN -n -x
run.py`` with a Python script rendered from ``templates/yade/``. The script runs on Debian's own
Python 3, not on the workbench's interpreter, and writes CSV tables that :meth:`read` parses.

How the scenario maps onto YADE (measured on the installed 2023.02a, see the tests):

* **Hertz–Mindlin**: ``FrictMat`` + ``Ip2_FrictMat_FrictMat_MindlinPhys`` +
  ``Law2_ScGeom_MindlinPhys_Mindlin``. The installed version mixes E* and G* by the standard
  rules (k_no = 4/3 E* sqrt(R*), k_so = 8 G* sqrt(R*), checked for dissimilar spheres and
  walls), so nothing is overridden. Walls use ``Ig2_Wall_Sphere_ScGeom(hertzian=True)`` (wall
  radius 1e8 R: R* = R (1 - 1e-8)); the default wall radius R gives R* = R/2 (t_c +14.9 %).
  Damping ``betan = sqrt(5/6) zeta`` (c_n = 2 betan sqrt(m* S_n), S_n the tangent stiffness),
  ``betas = betan`` with tangential damping, else 0. YADE clamps the normal force at zero.
* **rigid wall** (E = inf): a wall material with E_w = 1e16 max(E_spheres), nu_w = 0: its share
  of 1/E* is 1e-16 of the sphere's, below double precision, and E_w E stays far below overflow.
* **Hooke**: ``ViscElMat`` with per-material kn, ks, cn, cs, which YADE combines in series
  (measured: k = k1 k2 / (k1 + k2)). All materials get 2 k_n, so every pair has k_n; the sphere
  damping is 2 sqrt(2) zeta sqrt(m k_n) and the wall's (2 + sqrt 2) times the sphere-wall target,
  so sphere pairs get 2 zeta sqrt(m k_n / 2) and sphere-wall contacts 2 zeta sqrt(m k_n). That
  needs equal masses of the moving spheres (a per-material constant cannot carry m*).
* **bonds**: ``CohFrictMat`` + ``Ip2_CohFrictMat_CohFrictMat_CohFrictPhys`` +
  ``Law2_ScGeom6D_CohFrictPhys_CohesionMoment`` with the moment law; the parallel-bond beam
  (bond radius Rb = lambda R, length L_b) maps to young = pi lambda^2 E_b R / L_b (k_n = young R
  = E_b A / L_b), poisson = G_b / E_b (k_s = G_b A / L_b), alphaKr = lambda^2 E_b / (4 G_b)
  (k_r = E_b I / L_b), alphaKtw = lambda^2 / 2 (k_tw = G_b J / L_b), normalCohesion =
  pi lambda^2 sigma_c (tension break at sigma_c A), shearCohesion = pi lambda^2 tau_c. YADE
  breaks a bond on the normal force or the shear force only, never by the bending or twisting
  moment. Unbonded sphere contacts in a bonded scenario are CohFrict's linear frictional
  contact (k_n of the bond, no viscous damping), not Hertz.
* **sampling**: realigned to the same t for x, v and f (the template explains how).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import jinja2
import pandas as pd

from ..damping import damping_ratio
from ..errors import ParseError
from ..scenario import Scenario
from ..trajectory import Trajectory, mechanical_energy
from .base import (
    Engine,
    InputBundle,
    RunRecord,
    Support,
    probe,
    scenario_file,
    template_environment,
)

SCRIPT = "run.py"
STATUS_FILE = "wb_status.json"
READBACK_FILE = "readback.json"
#: A rigid wall's Young's modulus as a multiple of the stiffest sphere material.
RIGID_WALL_FACTOR = 1e16
#: Poisson's ratio given to a rigid wall (its share of E* and G* is negligible anyway).
RIGID_WALL_POISSON = 0.0
#: Relative tolerance for "equal" masses, radii and bond lengths.
EQUAL_RTOL = 1e-9
SQRT_5_6 = math.sqrt(5.0 / 6.0)
#: Tensile or shear strength given for an infinite bond strength (never reached).
UNBREAKABLE = 1e300


def _lit(value) -> str:
    """A Python literal for the YADE script: floats exact (repr), ints, bools."""
    if isinstance(value, bool):
        return "True" if value else "False"
    if isinstance(value, int):
        return repr(value)
    if isinstance(value, float):
        if math.isinf(value):
            raise ValueError("an infinite value cannot be given to YADE")
        if math.isnan(value):
            raise ValueError("NaN cannot be given to YADE")
        return repr(value)
    raise TypeError(f"no YADE literal for {value!r}")


def _vec(v) -> list[str]:
    return [_lit(float(c)) for c in v]


def _tuple_lit(values) -> str:
    inner = ", ".join(_lit(float(v)) for v in values)
    return f"({inner},)" if len(values) == 1 else f"({inner})"


def _environment() -> jinja2.Environment:
    return template_environment("yade")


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


class YadeEngine(Engine):
    name = "yade"
    executable_names = ("yade",)
    install_hint = "install the Debian package: apt-get install --no-install-recommends yade"
    #: measured here: start-up 2.5 s, 160 µs per step of a sphere pair (the per-step Python
    #: sampling), 4e5 particle-steps/s in a settled bed
    speed = (2.5, 1.6e-4, 4e5)
    error_markers = Engine.error_markers + (
        r"^terminate called after throwing",
        r"Undefined or ambiguous IPhys dispatch",
    )

    # --- detection -----------------------------------------------------------------------
    def _detect_version(self, exe: str) -> str:
        out = probe([exe, "--version"], env=self.environment(), timeout_s=self.probe_timeout_s)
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
        return ["hertz-mindlin", "walls-hertzian", "walls-axis-aligned-only", "hooke-viscel",
                "bonds-cohfrict", "bond-break-force-only", "clamped-only", "local-damping",
                "loads", "fixed-spheres", "contacts-table", "energy"]

    # --- support -------------------------------------------------------------------------
    def supports(self, scenario: Scenario) -> Support:
        law = scenario.contact
        if scenario.capillary is not None:
            return Support(False, "liquid bridges are not mapped to YADE's capillary law here")
        if law.tension_at_separation:
            return Support(False, "YADE always clamps the normal contact force at zero (no "
                           "attraction at the end of contact); set tension_at_separation=false")
        if law.rolling_friction > 0.0:
            return Support(False, "YADE's rolling resistance (Mindlin includeMoment: constant "
                           "krot, cap eta*Rmean with Rmean ~ 5e7 R for hertzian walls; ViscElMat "
                           "mR) is not the EPSD model k_r = k_t R*^2 with cap mu_r R* f_n; set "
                           "rolling_friction=0")
        for w in scenario.walls:
            if _axis_of(w.normal) is None:
                return Support(False, f"wall {w.id} is not axis-aligned: YADE's Wall is an "
                               "axis-aligned plane, and Facet meshes double-count contacts on "
                               "shared edges (engines.md 5.2)")
        if scenario.bonds:
            return self._supports_bonds(scenario)
        if law.normal_model == "hooke":
            zeta = damping_ratio(law.restitution, law.damping_law)
            moving = [s.mass_kg for s in scenario.spheres if not s.fixed]
            if zeta > 0.0 and not _rel_equal(moving):
                return Support(False, "YADE's linear law (ViscElMat) combines per-material "
                               "damping constants in series, so c_n = 2 zeta sqrt(m* k_n) is "
                               "exact only when all moving spheres have the same mass")
        return Support(True)

    def _supports_bonds(self, scenario: Scenario) -> Support:
        if scenario.walls:
            return Support(False, "bonded scenarios with walls: the CohFrictMat young is the "
                           "bond's contact modulus, which the sphere-wall Hertz law would mix "
                           "as the sphere's Young's modulus")
        radii = [s.radius_m for s in scenario.spheres]
        if not _rel_equal(radii):
            return Support(False, "YADE CohFrictMat bonds map one beam to one material, which "
                           "needs all spheres of a bonded scenario to have the same radius")
        lengths = [self._bond_length(scenario, b) for b in scenario.bonds]
        if not _rel_equal(lengths):
            return Support(False, "YADE CohFrictPhys stiffness does not depend on the bond "
                           "length, so the beam mapping needs all bonds of the same length")
        return Support(True)

    @staticmethod
    def _bond_length(scenario: Scenario, bond) -> float:
        return math.dist(scenario.sphere(bond.i).position_m, scenario.sphere(bond.j).position_m)

    # --- the mapping -----------------------------------------------------------------------
    def _law(self, scenario: Scenario) -> str:
        if scenario.bonds:
            return "cohfrict"
        return scenario.contact.normal_model

    @staticmethod
    def _zeta(scenario: Scenario) -> float:
        law = scenario.contact
        return damping_ratio(law.restitution, law.damping_law)

    @staticmethod
    def _friction_angle(scenario: Scenario) -> float:
        return math.atan(scenario.contact.friction)

    def _sphere_material_keys(self, scenario: Scenario) -> list[tuple[str, float]]:
        keys: list[tuple[str, float]] = []
        for s in scenario.spheres:
            key = (s.material, s.density_kg_m3)
            if key not in keys:
                keys.append(key)
        return keys

    def _rigid_wall_modulus(self, scenario: Scenario) -> float:
        return RIGID_WALL_FACTOR * max(scenario.material(s.material).youngs_modulus_Pa
                                       for s in scenario.spheres)

    def _wall_material(self, scenario: Scenario, name: str) -> tuple[float, float]:
        """(young, poisson) YADE is given for a wall material."""
        mat = scenario.material(name)
        if mat.rigid:
            return self._rigid_wall_modulus(scenario), RIGID_WALL_POISSON
        return mat.youngs_modulus_Pa, mat.poisson_ratio

    def _hooke_constants(self, scenario: Scenario) -> dict[str, float]:
        """Per-material kn, ks, cn, cs of the ViscElMat mapping (series combination)."""
        law = scenario.contact
        k_n = float(law.normal_stiffness_N_m)
        k_t = k_n
        zeta = self._zeta(scenario)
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

    def _bond_constants(self, scenario: Scenario) -> dict[str, float]:
        bm = scenario.bond_material
        radius = scenario.spheres[0].radius_m
        length = self._bond_length(scenario, scenario.bonds[0])
        lam = bm.radius_ratio
        rb = lam * radius
        area, inertia = math.pi * rb**2, math.pi * rb**4 / 4.0
        polar = 2.0 * inertia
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
            "bond_length_m": length, "bond_radius_m": rb, "bond_area_m2": area,
            "beam_kn": bm.youngs_modulus_Pa * area / length,
            "beam_ks": bm.shear_modulus_Pa * area / length,
            "beam_kr": bm.youngs_modulus_Pa * inertia / length,
            "beam_ktw": bm.shear_modulus_Pa * polar / length,
        }

    def _materials(self, scenario: Scenario) -> tuple[list[dict], dict, dict]:
        """YADE materials: (list for the template, sphere key -> index, wall name -> index)."""
        law = self._law(scenario)
        phi = _lit(self._friction_angle(scenario))
        out: list[dict] = []
        sphere_index: dict = {}
        wall_index: dict = {}
        if law == "hooke":
            hk = self._hooke_constants(scenario)
        if law == "cohfrict":
            bc = self._bond_constants(scenario)
        for name, density in self._sphere_material_keys(scenario):
            key = len(out)
            sphere_index[(name, density)] = key
            mat = scenario.material(name)
            if law == "hertz":
                kind = "FrictMat"
                args = [("young", _lit(mat.youngs_modulus_Pa)),
                        ("poisson", _lit(mat.poisson_ratio)),
                        ("density", _lit(density)), ("frictionAngle", phi)]
            elif law == "hooke":
                kind = "ViscElMat"
                args = [("kn", _lit(hk["kn_material"])), ("ks", _lit(hk["ks_material"])),
                        ("cn", _lit(hk["cn_sphere"])), ("cs", _lit(hk["cs_sphere"])),
                        ("density", _lit(density)), ("frictionAngle", phi)]
            else:
                kind = "CohFrictMat"
                args = [("young", _lit(bc["young"])), ("poisson", _lit(bc["poisson"])),
                        ("density", _lit(density)), ("frictionAngle", phi),
                        ("isCohesive", "True"), ("fragile", "True"),
                        ("momentRotationLaw", "True"),
                        ("alphaKr", _lit(bc["alphaKr"])), ("alphaKtw", _lit(bc["alphaKtw"])),
                        ("normalCohesion", _lit(bc["normalCohesion"])),
                        ("shearCohesion", _lit(bc["shearCohesion"])),
                        ("etaRoll", "-1.0"), ("etaTwist", "-1.0")]
            out.append({"key": key, "kind": kind, "args": args})
        wall_names: list[str] = []
        for w in scenario.walls:
            if w.material not in wall_names:
                wall_names.append(w.material)
        for name in wall_names:
            key = len(out)
            wall_index[name] = key
            if law == "hooke":
                kind = "ViscElMat"
                args = [("kn", _lit(hk["kn_material"])), ("ks", _lit(hk["ks_material"])),
                        ("cn", _lit(hk["cn_wall"])), ("cs", _lit(hk["cs_wall"])),
                        ("density", "1000.0"), ("frictionAngle", phi)]
            else:
                young, poisson = self._wall_material(scenario, name)
                kind = "FrictMat"
                args = [("young", _lit(young)), ("poisson", _lit(poisson)),
                        ("density", "1000.0"), ("frictionAngle", phi)]
            out.append({"key": key, "kind": kind, "args": args})
        return out, sphere_index, wall_index

    def _context(self, scenario: Scenario) -> dict:
        law = self._law(scenario)
        materials, sphere_index, wall_index = self._materials(scenario)
        zeta = self._zeta(scenario)
        betan = SQRT_5_6 * zeta
        betas = betan if scenario.contact.tangential_damping else 0.0
        spheres = []
        # Hooke: a fixed sphere acts like a wall for its moving partner (m* = m), so it gets
        # the wall's damping constants.
        fixed_hooke_key = None
        for s in scenario.spheres:
            key = sphere_index[(s.material, s.density_kg_m3)]
            if law == "hooke" and s.fixed:
                if fixed_hooke_key is None:
                    hk = self._hooke_constants(scenario)
                    fixed_hooke_key = len(materials)
                    materials.append({"key": fixed_hooke_key, "kind": "ViscElMat", "args": [
                        ("kn", _lit(hk["kn_material"])), ("ks", _lit(hk["ks_material"])),
                        ("cn", _lit(hk["cn_wall"])), ("cs", _lit(hk["cs_wall"])),
                        ("density", _lit(s.density_kg_m3)),
                        ("frictionAngle", _lit(self._friction_angle(scenario)))]})
                key = fixed_hooke_key
            spheres.append({
                "id": _lit(int(s.id)), "center": _vec(s.position_m), "radius": _lit(s.radius_m),
                "material": _lit(key), "velocity": _vec(s.velocity_m_s),
                "angular_velocity": _vec(s.angular_velocity_rad_s), "fixed": _lit(bool(s.fixed)),
            })
        walls = []
        for w in scenario.walls:
            axis, sense = _axis_of(w.normal)
            walls.append({"id": _lit(int(w.id)), "position": _lit(float(w.point_m[axis])),
                          "axis": _lit(axis), "sense": _lit(sense),
                          "material": _lit(wall_index[w.material])})
        loads = [{"sphere_id": _lit(int(ld.sphere_id)), "direction": _vec(ld.direction),
                  "times": _tuple_lit(ld.times_s), "forces": _tuple_lit(ld.forces_N)}
                 for ld in scenario.loads]
        return {
            "dt": _lit(scenario.dt_s), "n_steps": _lit(int(scenario.n_steps)),
            "output_every": _lit(int(scenario.output_every)),
            "gravity": _vec(scenario.gravity_m_s2), "local_damping": _lit(scenario.local_damping),
            "law": law, "betan": _lit(betan), "betas": _lit(betas),
            "materials": materials, "spheres": spheres, "walls": walls,
            "bonds": [(_lit(int(b.i)), _lit(int(b.j))) for b in scenario.bonds],
            "loads": loads,
        }

    # --- the three steps -----------------------------------------------------------------
    def render(self, scenario: Scenario) -> InputBundle:
        support = self.supports(scenario)
        if not support:
            raise ValueError(f"yade cannot run this scenario: {support.reason}")
        script = _environment().get_template("run.py.j2").render(**self._context(scenario))
        files = {SCRIPT: script}
        files.update(scenario_file(scenario))
        return InputBundle(engine=self.name, files=files, entry=SCRIPT)

    def command(self, bundle: InputBundle, workdir: Path) -> list[str]:
        exe = self.executable() or "yade"
        return [exe, f"-j{int(self.profile.threads)}", "-n", "-x", bundle.entry]

    def check_output(self, record: RunRecord) -> None:
        super().check_output(record)
        status = record.workdir / STATUS_FILE
        if not status.exists():
            raise ParseError(f"{STATUS_FILE} missing: the YADE script did not finish",
                             **self.evidence(record))

    def read(self, workdir: Path) -> Trajectory:
        workdir = Path(workdir)
        scenario = self.scenario_of(workdir)
        evidence = dict(engine=self.name, run_dir=workdir)
        status_path = workdir / STATUS_FILE
        if not status_path.exists():
            raise ParseError(f"{STATUS_FILE} missing: the YADE script did not finish", **evidence)
        try:
            particles = pd.read_csv(workdir / "particles.csv")
            contacts = pd.read_csv(workdir / "contacts.csv")
            bonds = pd.read_csv(workdir / "bonds.csv")
            energy_raw = pd.read_csv(workdir / "energy.csv")
        except (OSError, ValueError, pd.errors.ParserError) as exc:
            raise ParseError(f"unreadable YADE output: {exc}", **evidence) from exc
        bonds["intact"] = bonds["intact"].astype(bool)
        energy = self._energy(particles, energy_raw, scenario)
        traj = Trajectory(particles=particles, contacts=contacts, bonds=bonds, energy=energy)
        return self.check_trajectory(traj, workdir, scenario)

    @staticmethod
    def _energy(particles: pd.DataFrame, raw: pd.DataFrame, scenario: Scenario) -> pd.DataFrame:
        """Kinetic, rotational and gravity potential from the particle rows; the elastic energy
        stored in the contacts and bonds and the work of the loads as the script summed them.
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
        (sphere_sphere, sphere_wall, bond), as the script read them back."""
        path = Path(workdir) / READBACK_FILE
        return json.loads(path.read_text()) if path.exists() else {}

    # --- native parameters (pure) ----------------------------------------------------------
    def native_parameters(self, scenario: Scenario) -> dict[str, float | str]:
        law = self._law(scenario)
        zeta = self._zeta(scenario)
        out: dict[str, float | str] = {
            "dt": scenario.dt_s,
            "NewtonIntegrator.damping": scenario.local_damping,
            "NewtonIntegrator.dampGravity": "true",
            "contact_law": {"hertz": "Law2_ScGeom_MindlinPhys_Mindlin",
                            "hooke": "Law2_ScGeom_ViscElPhys_Basic",
                            "cohfrict": "Law2_ScGeom6D_CohFrictPhys_CohesionMoment"}[law],
            "zeta": zeta,
            "frictionAngle": self._friction_angle(scenario),
            "normal_force_clamped": "true",
        }
        keys = self._sphere_material_keys(scenario)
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
                young, poisson = self._wall_material(scenario, w.material)
                out[f"young_wall_{w.material}"] = young
                out[f"poisson_wall_{w.material}"] = poisson
            out["wall_refR_factor"] = 1e8
            out.update(self._first_contact_stiffness(scenario))
        elif law == "hooke":
            hk = self._hooke_constants(scenario)
            out.update({f"viscel_{k}": v for k, v in hk.items()})
        else:
            bc = self._bond_constants(scenario)
            out.update({f"cohfrict_{k}": v for k, v in bc.items()})
            out["cohesionDisablesFriction"] = "true"
            out["bond_break"] = ("tension |f_n| > normalAdhesion or shear |f_s| > "
                                 "shearAdhesion; not by bending or twisting moment")
            out["unbonded_contact"] = ("linear CohFrict k_n = cohfrict_kn, k_s = cohfrict_ks, "
                                       "friction, no viscous damping (not Hertz)")
        return out

    def _first_contact_stiffness(self, scenario: Scenario) -> dict[str, float]:
        """kno, kso for the first sphere-wall contact and the first sphere pair, computed as
        YADE does (standard E*, G*; wall radius 1e8 R)."""
        out: dict[str, float] = {}
        s = scenario.spheres[0]
        m1 = scenario.material(s.material)

        def stars(e2, n2):
            e1, n1 = m1.youngs_modulus_Pa, m1.poisson_ratio
            estar = 1.0 / ((1 - n1**2) / e1 + (1 - n2**2) / e2)
            g1, g2 = e1 / (2 * (1 + n1)), e2 / (2 * (1 + n2))
            gstar = 1.0 / ((2 - n1) / g1 + (2 - n2) / g2)
            return estar, gstar

        if scenario.walls:
            young, poisson = self._wall_material(scenario, scenario.walls[0].material)
            estar, gstar = stars(young, poisson)
            rw = 1e8 * s.radius_m
            rstar = rw * s.radius_m / (rw + s.radius_m)
            out["kno_sphere_wall"] = 4.0 / 3.0 * estar * math.sqrt(rstar)
            out["kso_sphere_wall"] = 8.0 * gstar * math.sqrt(rstar)
        if len(scenario.spheres) > 1:
            o = scenario.spheres[1]
            m2 = scenario.material(o.material)
            estar, gstar = stars(m2.youngs_modulus_Pa, m2.poisson_ratio)
            rstar = s.radius_m * o.radius_m / (s.radius_m + o.radius_m)
            out["kno_sphere_sphere"] = 4.0 / 3.0 * estar * math.sqrt(rstar)
            out["kso_sphere_sphere"] = 8.0 * gstar * math.sqrt(rstar)
        return out


ENGINE_CLASS = YadeEngine
