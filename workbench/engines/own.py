"""The ``own`` engine: this project's numpy solver (own_solver/), run as a subprocess like the
others (``python -m own_solver MODEL.json OUTDIR``), so timeouts, process groups and the run
directory work the same way and ``comparisons`` never special-cases it.

``plan`` translates the scenario into own_solver's model (``workbench.scenario.to_model``) and
reports the contact constants own_solver derives from it through its own law modules
(docs/engines.md#own-solver); ``render_plan`` writes that model as ``model.json``.
"""

from __future__ import annotations

import json
import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import own_solver as dem
from own_solver import io as own_io
from own_solver.materials import (
    contact_moduli,
    effective_mass,
    effective_modulus,
    effective_radius,
)
from own_solver.normal import normal_dashpot_coefficient, normal_spring
from own_solver.system import build_system
from own_solver.tangential import mindlin_stiffness, rule_parameters

from .. import __version__
from ..damping import damping_ratio
from ..digest import tree_digest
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
)
from ..errors import ParseError, UnstableRun
from ..scenario import Scenario, to_model
from ..trajectory import Trajectory
from . import get_engine, naive
from .base import (
    Availability,
    Engine,
    InputBundle,
    ModelChoice,
    Plan,
    history_of,
    periodic_native,
    scenario_file,
)
from .process import RunRecord

MODEL_FILE = "model.json"
STATUS_FILE = "status.json"


@dataclass(frozen=True)
class OwnPlan(Plan):
    """own_solver's model of the scenario (written as ``model.json`` by render)."""

    model: dem.Model


def _native(scenario: Scenario) -> dict[str, float | str]:
    law = scenario.contact
    out: dict[str, float | str] = {
        "normal_model": law.normal_model,
        "restitution": law.restitution,
        "damping_law": law.damping_law,
        "damping_ratio_zeta": damping_ratio(law.restitution, law.damping_law),
        "tension_at_separation": str(law.tension_at_separation).lower(),
        "friction": law.friction,
        "rolling_friction": law.rolling_friction,
        "tangential_damping": str(law.tangential_damping).lower(),
        "dt_s": scenario.dt_s,
        "local_damping": scenario.local_damping,
    }
    for m in scenario.materials:
        out[f"youngs_modulus_Pa[{m.name}]"] = (
            "inf" if math.isinf(m.youngs_modulus_Pa) else m.youngs_modulus_Pa)
        out[f"poisson_ratio[{m.name}]"] = m.poisson_ratio
    out.update(_contact_constants(scenario))
    if scenario.periodic is not None:
        out.update(periodic_native(scenario.periodic))
    return out


def _contact_constants(scenario: Scenario) -> dict[str, float]:
    """E*, G*, R*, m*, the normal stiffness and the dashpot own_solver uses for the first
    sphere against the first wall and against a sphere like itself, at the case's expected
    overlap (own_solver.normal and own_solver.tangential: the Hertz tangent stiffness S_n and
    Mindlin k_t, or the Hooke k_n; docs/theory.md#normal-contact)."""
    law = scenario.contact
    zeta = damping_ratio(law.restitution, law.damping_law)
    s = scenario.spheres[0]
    mat = scenario.material(s.material)
    overlap = scenario.max_overlap_m or 0.01 * s.radius_m
    partners = [("sphere_wall", scenario.material(w.material), math.inf, math.inf)
                for w in scenario.walls[:1]]
    partners.append(("sphere_sphere", mat, s.radius_m, s.mass_kg))
    out: dict[str, float] = {"expected_overlap_m": overlap}
    hooke = law.normal_model == "hooke"
    for label, other, radius, mass in partners:
        e_star, g_star = contact_moduli(mat.youngs_modulus_Pa, mat.poisson_ratio,
                                        other.youngs_modulus_Pa, other.poisson_ratio)
        r_star = float(effective_radius(1.0 / s.radius_m, 1.0 / radius))
        m_star = float(effective_mass(1.0 / s.mass_kg, 1.0 / mass, 0.0, 0.0))
        out.update({f"E_star_Pa[{label}]": e_star, f"G_star_Pa[{label}]": g_star,
                    f"R_star_m[{label}]": r_star, f"m_star_kg[{label}]": m_star})
        _, _, stiffness = normal_spring(hooke, law.normal_stiffness_N_m, e_star, r_star,
                                        overlap)
        out[f"{'k_n' if hooke else 'S_n'}_N_m[{label}]"] = float(stiffness)
        out[f"c_n_N_s_m[{label}]"] = float(
            normal_dashpot_coefficient(hooke, zeta, stiffness, m_star))
        if not hooke:
            out[f"k_t_N_m[{label}]"] = float(mindlin_stiffness(g_star, r_star, overlap))
    return out


def _equivalents(p: OwnPlan, contact: Contact) -> Equivalents:
    """What own_solver builds from the model it is given for one contact: its System's
    compliances, inverse radii and inverse masses (own_solver.system.build_system: a wall and
    a fixed sphere have 1/R or 1/m = 0) combined by own_solver.materials, and the ζ it derives
    from the model's restitution and damping law itself."""
    system = build_system(p.model)
    i = [int(k) for k in p.model.spheres.id].index(contact.sphere_id)
    if contact.with_wall:
        j = system.n_spheres + [w.id for w in p.scenario.walls].index(contact.wall_id)
    else:
        j = [int(k) for k in p.model.spheres.id].index(contact.partner_id)
    law = p.model.contact
    hooke = system.law.hooke
    e_star = float(effective_modulus(system.body_normal_compliance[i],
                                     system.body_normal_compliance[j]))
    g_star = float(effective_modulus(system.body_shear_compliance[i],
                                     system.body_shear_compliance[j]))
    r_star = float(effective_radius(system.body_inverse_radius[i], system.body_inverse_radius[j]))
    m_star = float(effective_mass(system.body_inverse_mass[i], system.body_inverse_mass[j],
                                  system.body_true_inverse_mass[i],
                                  system.body_true_inverse_mass[j]))
    values = contact_values(hooke, evaluation_overlap(p.scenario, contact), e_star=e_star,
                            g_star=g_star, r_star=r_star, m_star=m_star, zeta=system.law.zeta,
                            stiffness=system.law.normal_stiffness if hooke else None)
    materials = [p.model.materials[k] for k in (
        p.model.spheres.material[i],
        p.model.walls[j - system.n_spheres].material if contact.with_wall
        else p.model.spheres.material[j])]
    moduli = " against ".join("rigid" if math.isinf(m.youngs_modulus_Pa) else
                              f"E = {m.youngs_modulus_Pa:.6g} Pa, ν = {m.poisson_ratio:g}"
                              for m in materials)
    rules = {
        E_STAR: f"own_solver.materials.contact_moduli of the model's materials ({moduli})",
        G_STAR: "the shear compliances of the same materials",
        R_STAR: "own_solver.materials.effective_radius (a wall: 1/R = 0)",
        M_STAR: "own_solver.materials.effective_mass (a wall or a fixed sphere: 1/m = 0)",
        STIFFNESS: ("the model's k_n" if hooke else
                    "own_solver.normal.hertz_tangent_stiffness of its E*, R*"),
        DAMPING: "own_solver.normal.normal_dashpot_coefficient of its ζ",
        ZETA: (f"is handed restitution = {law.restitution:g} with damping_law="
               f"{law.damping_law} and computes ζ = {system.law.zeta:.6g} itself "
               "(own_solver.damping.damping_ratio)"),
    }
    return Equivalents(values, {"restitution": float(law.restitution)}, rules)


class OwnEngine(Engine):
    name = "own"
    display_name = "own_solver"
    install_hint = "own_solver ships with the workbench"
    style = ("black", "-")
    periodic_cell = True
    models = {"bond_failure": ModelChoice(
        "potyondy_cundall",
        "own_solver's parallel bond breaks when σ = F_n/A + |M_b| R̄/I ≥ σ_c or "
        "τ = |F_s|/A + |M_t| R̄/J ≥ τ_c (Potyondy & Cundall 2004)")}

    def estimated_run_s(self, scenario: Scenario) -> float:
        """Measured here: start-up about 0.25 s (``workbench bench`` startup_s, a small
        scenario, the kernels' cache warm); the compiled loop (everything but liquid
        bridges) about 2 µs a step plus 0.4 µs a bond plus 3e6 particle-steps/s (a 10-sphere
        cantilever: 5.7 µs a step), the numpy reference about 0.4 ms a step plus 3e6
        particle-steps/s; a periodic cell (stepped in Python, its contact forces compiled)
        about 1.2 ms a step at 128 spheres."""
        compiled = scenario.capillary is None
        per_step = 2e-6 + 4e-7 * len(scenario.bonds) if compiled else 4e-4
        if scenario.periodic is not None:
            per_step = 1.2e-3
        return 0.25 + scenario.n_steps * (per_step + len(scenario.spheres) / 3e6)

    def executable(self) -> str:
        """The Python that runs ``-m own_solver``: the configured one, else this interpreter."""
        return self.profile.executable or sys.executable

    def _probe(self) -> Availability:
        exe = self.executable()
        if not (os.path.isfile(exe) and os.access(exe, os.X_OK)):
            return Availability(False, reason=f"executable {exe} (configured in "
                                f"{self.profile.source}) does not exist or is not executable; "
                                "own runs as `PYTHON -m own_solver`, so give a Python "
                                "interpreter that has the workbench installed", executable=exe)
        return Availability(True, version=__version__, executable=exe)

    def identity(self) -> dict[str, str]:
        """The Python that runs the solver and the digest of own_solver's source: a changed
        law changes the run key although the version string stays."""
        out = super().identity()
        out["own_solver sources"] = tree_digest(Path(dem.__file__).parent)
        return out

    def capabilities(self) -> list[str]:
        return super().capabilities() + [
            "hertz", "hooke", "tension-or-clamp", "mindlin-tangential", "rolling-epsd",
            "parallel-bonds", "capillary-willett", "local-damping", "any-wall-orientation",
            "energy-ledger", "periodic-cell"]

    # --- plan and render (pure) ----------------------------------------------------------------
    def naive_input(self, scenario: Scenario) -> naive.NaiveInput:
        """What a student writes from the course notes: the lecture's printed Hertz stiffness
        and e through the standard ln-e law (the clamp as the scenario says)."""
        return naive.combine(scenario, naive.lecture_hertz, naive.standard_damping)

    def plan(self, scenario: Scenario) -> OwnPlan:
        """own_solver runs every scenario the workbench can state, under its own tangential
        rule or the one an engine adapter declares (``tangential_rule=NAME``); it refuses only
        a history that engine's code lacks."""
        return naive.translate(scenario, self.naive_input, self._plan)

    def _plan(self, scenario: Scenario) -> OwnPlan:
        law = scenario.contact
        # the rule is the adapter's: an alias of own (own-b) runs own's rule, not a rule "own-b"
        name = self.adapter if law.tangential_rule == "native" else law.tangential_rule
        engine = self if name == self.adapter else get_engine(name)
        history = history_of(engine.tangential_rule, law.tangential_history,
                             engine.display_name, engine.tangential_source)
        rule = engine.tangential_rule
        native = {**_native(scenario), "tangential_rule": name,
                  **rule_parameters(rule, history)}
        return OwnPlan(scenario=scenario, native=native, model=to_model(scenario, rule))

    def contact_equivalents(self, plan: OwnPlan, contact: Contact) -> Equivalents:
        return _equivalents(plan, contact)

    def render_plan(self, plan: OwnPlan) -> InputBundle:
        files = {MODEL_FILE: own_io.model_to_json(plan.model)}
        files.update(scenario_file(plan.scenario))
        return InputBundle(self.name, files, MODEL_FILE)

    # --- run -------------------------------------------------------------------------------
    def command(self, bundle: InputBundle, workdir: Path) -> list[str]:
        scenario = Scenario.from_json(bundle.files["scenario.json"])
        argv = [self.profile.executable or sys.executable, "-m", "own_solver", MODEL_FILE, ".",
                "--dt", repr(scenario.dt_s), "--duration", repr(scenario.n_steps * scenario.dt_s),
                "--output-every", str(scenario.output_every)]
        if scenario.force_dt:
            argv.append("--force-dt")
        if scenario.max_overlap_m:
            argv += ["--max-overlap", repr(scenario.max_overlap_m)]
        if scenario.max_contacts:
            argv += ["--max-contacts", str(int(scenario.max_contacts))]
        return argv

    def check_output(self, record: RunRecord) -> None:
        """own_solver exits 3 after detecting a blow-up (status.json says why)."""
        status_file = record.workdir / STATUS_FILE
        if record.returncode == 3 and status_file.exists():
            status = json.loads(status_file.read_text())
            if status.get("status") == "unstable":
                raise UnstableRun(f"own_solver detected a blow-up: {status.get('reason', '')}",
                                  **self.evidence(record))
        super().check_output(record)

    # --- read ------------------------------------------------------------------------------
    def read(self, workdir: Path) -> Trajectory:
        workdir = Path(workdir)
        if not (workdir / "particles.parquet").exists():
            raise ParseError("own_solver wrote no particles.parquet", engine=self.name,
                             run_dir=workdir)
        return Trajectory.load(workdir)

    def stepping_time(self, workdir: Path) -> tuple[float | None, str]:
        """``wall_s`` of own_solver's status.json: the stepping alone (set-up and table
        building excluded)."""
        path = Path(workdir) / STATUS_FILE
        try:
            wall = float(json.loads(path.read_text())["wall_s"])
        except (OSError, ValueError, KeyError, TypeError):
            return None, f"no wall_s in {path.name}"
        return wall, "own_solver status.json wall_s"


ENGINE_CLASS = OwnEngine
