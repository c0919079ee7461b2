"""The ``own`` engine: this project's numpy solver (own_solver/), run as a subprocess like the
others (``python -m own_solver MODEL.json OUTDIR``), so timeouts, process groups and the run
directory work the same way and ``comparisons`` never special-cases it.
"""

from __future__ import annotations

import json
import math
import os
import sys
from pathlib import Path

import own_solver as dem
from own_solver import io as own_io
from own_solver.materials import contact_moduli

from .. import __version__
from ..damping import damping_ratio
from ..digest import tree_digest
from ..errors import ParseError, UnstableRun
from ..scenario import Scenario, to_model
from ..trajectory import Trajectory
from .base import Availability, Engine, InputBundle, RunRecord, Support, scenario_file

MODEL_FILE = "model.json"


class OwnEngine(Engine):
    name = "own"
    install_hint = "own_solver ships with the workbench"

    def estimated_run_s(self, scenario: Scenario) -> float:
        """Measured here: start-up about 1.5 s; the compiled loop (no bonds, no liquid bridges)
        about 2 µs a step plus 3e6 particle-steps/s, the numpy reference about 0.4 ms a step
        plus 3e6 particle-steps/s."""
        compiled = not scenario.bonds and scenario.capillary is None
        per_step = 2e-6 if compiled else 4e-4
        return 1.5 + scenario.n_steps * (per_step + len(scenario.spheres) / 3e6)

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
        return ["hertz", "hooke", "tension-or-clamp", "mindlin-tangential", "rolling-epsd",
                "parallel-bonds", "capillary-willett", "local-damping", "any-wall-orientation",
                "energy-ledger"]

    def supports(self, scenario: Scenario) -> Support:
        return Support(True)

    def render(self, scenario: Scenario) -> InputBundle:
        files = {MODEL_FILE: own_io.model_to_json(to_model(scenario))}
        files.update(scenario_file(scenario))
        return InputBundle(self.name, files, MODEL_FILE)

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
        status_file = record.workdir / "status.json"
        if record.returncode == 3 and status_file.exists():
            status = json.loads(status_file.read_text())
            if status.get("status") == "unstable":
                raise UnstableRun(f"own_solver detected a blow-up: {status.get('reason', '')}",
                                  **self.evidence(record))
        super().check_output(record)

    def read(self, workdir: Path) -> Trajectory:
        workdir = Path(workdir)
        scenario = self.scenario_of(workdir)
        if not (workdir / "particles.parquet").exists():
            raise ParseError("own_solver wrote no particles.parquet", engine=self.name,
                             run_dir=workdir)
        traj = Trajectory.load(workdir)
        return self.check_trajectory(traj, workdir, scenario)

    def native_parameters(self, scenario: Scenario) -> dict[str, float | str]:
        law = scenario.contact
        out: dict[str, float | str] = {
            "normal_model": law.normal_model,
            "restitution": law.restitution,
            "damping_law": law.damping_law,
            "damping_ratio_zeta": damping_ratio(law.restitution, law.damping_law),
            "tension_at_separation": str(law.tension_at_separation).lower(),
            "friction": law.friction,
            "rolling_friction": law.rolling_friction,
            "dt_s": scenario.dt_s,
            "local_damping": scenario.local_damping,
        }
        for m in scenario.materials:
            out[f"youngs_modulus_Pa[{m.name}]"] = (
                "inf" if math.isinf(m.youngs_modulus_Pa) else m.youngs_modulus_Pa)
            out[f"poisson_ratio[{m.name}]"] = m.poisson_ratio
        out.update(self._contact_constants(scenario))
        return out

    @staticmethod
    def _contact_constants(scenario: Scenario) -> dict[str, float]:
        """E*, G*, R*, m*, the normal stiffness and the dashpot own_solver uses for the first
        sphere against the first wall and against a sphere like itself, at the case's expected
        overlap (Hertz: tangent stiffness S_n = 2 E* sqrt(R* delta), c_n = 2 sqrt(5/6) zeta
        sqrt(m* S_n); Hooke: c_n = 2 zeta sqrt(m* k_n))."""
        law = scenario.contact
        zeta = damping_ratio(law.restitution, law.damping_law)
        s = scenario.spheres[0]
        mat = scenario.material(s.material)
        overlap = scenario.max_overlap_m or 0.01 * s.radius_m
        partners = [("sphere_wall", scenario.material(w.material), math.inf, math.inf)
                    for w in scenario.walls[:1]]
        partners.append(("sphere_sphere", mat, s.radius_m, s.mass_kg))
        out: dict[str, float] = {"expected_overlap_m": overlap}
        for label, other, radius, mass in partners:
            e_star, g_star = contact_moduli(mat.youngs_modulus_Pa, mat.poisson_ratio,
                                            other.youngs_modulus_Pa, other.poisson_ratio)
            r_star = s.radius_m if math.isinf(radius) else s.radius_m * radius / (
                s.radius_m + radius)
            m_star = s.mass_kg if math.isinf(mass) else s.mass_kg * mass / (s.mass_kg + mass)
            out.update({f"E_star_Pa[{label}]": e_star, f"G_star_Pa[{label}]": g_star,
                        f"R_star_m[{label}]": r_star, f"m_star_kg[{label}]": m_star})
            if law.normal_model == "hooke":
                k_n = float(law.normal_stiffness_N_m)
                out[f"k_n_N_m[{label}]"] = k_n
                out[f"c_n_N_s_m[{label}]"] = 2.0 * zeta * math.sqrt(m_star * k_n)
            else:
                s_n = 2.0 * e_star * math.sqrt(r_star * overlap)
                out[f"S_n_N_m[{label}]"] = s_n
                out[f"c_n_N_s_m[{label}]"] = (
                    2.0 * math.sqrt(5.0 / 6.0) * zeta * math.sqrt(m_star * s_n))
                out[f"k_t_N_m[{label}]"] = 8.0 * g_star * math.sqrt(r_star * overlap)
        return out


ENGINE_CLASS = OwnEngine
