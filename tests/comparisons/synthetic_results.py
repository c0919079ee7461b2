"""A synthetic results directory: summary.json plus run directories with small Parquet tables
(written by Trajectory.write) and scenario.json (from a Scenario) — no engine is run.

Cases in it:

* ``elastic_impact`` default (Hertz sphere on a rigid wall, integrated here): ``own`` and
  ``liggghts`` identical, ``lammps`` unsupported; ``yade`` optional — identical, or with every
  force and the peak force 5 % too high (``disagree=True``);
* ``restitution_drop`` sweep restitution = 0.2, 0.5, 0.8 on ``own`` and ``liggghts`` (summary
  rows only);
* ``friction_slope`` default on ``own`` only (a run directory with a rolling sphere);
* ``bonded_beam_break`` on ``own`` and ``yade``, yade's ``broken_bond_index`` theory check
  not-comparable (bonds do not break by bending moment in YADE).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from workbench.scenario import (
    Bond,
    BondMaterial,
    ContactLaw,
    Load,
    Material,
    Scenario,
    Sphere,
    Wall,
)
from workbench.trajectory import Trajectory

R, RHO, E, NU, V0, GAP = 0.005, 2500.0, 1.0e8, 0.3, 1.0, 2.0e-4
MASS = 4.0 / 3.0 * math.pi * R**3 * RHO
E_STAR = E / (1 - NU**2)
K_HERTZ = 4.0 / 3.0 * E_STAR * math.sqrt(R)
DELTA_MAX = (15 * MASS * V0**2 / (16 * E_STAR * math.sqrt(R))) ** 0.4
F_MAX = K_HERTZ * DELTA_MAX**1.5
T_C = 2.86827 * (MASS**2 / (R * E_STAR**2 * V0)) ** 0.2
DT = T_C / 200
REBOUND_TOL = 0.005
YADE_NOT_COMPARABLE = "YADE bonds do not break by bending moment"


def impact_scenario() -> Scenario:
    return Scenario(
        name="elastic_impact",
        spheres=(Sphere(id=1, position_m=(0.0, 0.0, R + GAP), radius_m=R, density_kg_m3=RHO,
                        material="sphere", velocity_m_s=(0.0, 0.0, -V0)),),
        materials=(Material("sphere", E, NU), Material("wall", math.inf, NU)),
        contact=ContactLaw(normal_model="hertz", restitution=1.0),
        walls=(Wall(id=-1, point_m=(0.0, 0.0, 0.0), normal=(0.0, 0.0, 1.0), material="wall"),),
        dt_s=DT, duration_s=GAP / V0 + 1.6 * T_C, output_every=1)


def impact_particles(force_scale: float = 1.0) -> pd.DataFrame:
    """Velocity Verlet of the Hertz impact; ``force_scale`` scales the *reported* force."""
    n = round((GAP / V0 + 1.6 * T_C) / DT) + 1
    z, v = R + GAP, -V0
    rows = []

    def force(z):
        return K_HERTZ * max(R - z, 0.0) ** 1.5

    f = force(z)
    for k in range(n):
        rows.append((k * DT, z, v, f * force_scale))
        v_half = v + 0.5 * DT * f / MASS
        z = z + DT * v_half
        f = force(z)
        v = v_half + 0.5 * DT * f / MASS
    t, zz, vz, fz = (np.array(c) for c in zip(*rows, strict=True))
    zeros = np.zeros_like(t)
    return pd.DataFrame({"t_s": t, "id": 1, "x_m": zeros, "y_m": zeros, "z_m": zz,
                         "vx_m_s": zeros, "vy_m_s": zeros, "vz_m_s": vz, "wx_rad_s": zeros,
                         "wy_rad_s": zeros, "wz_rad_s": zeros, "fx_N": zeros, "fy_N": zeros,
                         "fz_N": fz})


def impact_observables(p: pd.DataFrame, force_scale: float = 1.0) -> dict[str, float]:
    delta = R - p["z_m"].to_numpy()
    on = delta > 0
    t = p["t_s"].to_numpy()
    return {"contact_time_s": float(t[on][-1] - t[on][0] + DT),
            "max_overlap_m": float(delta.max()),
            "max_normal_force_N": float(p["fz_N"].max()),
            "rebound_ratio": float(p["vz_m_s"].iloc[-1] / V0)}


IMPACT_THEORY = {"contact_time_s": (T_C, 0.01, "rel"), "max_overlap_m": (DELTA_MAX, 0.005, "rel"),
                 "max_normal_force_N": (F_MAX, 0.005, "rel"),
                 "rebound_ratio": (1.0, REBOUND_TOL, "rel")}


def theory_row(case, variant, engine, obs, value, ref, tol, kind, *, valid=True, why=""):
    from comparisons.checks import Reference, Tolerance, make_check

    return make_check(case=case, variant=variant, engine=engine, observable=obs, value=value,
                      reference=Reference(ref, valid=valid, reason=why),
                      tolerance=Tolerance(tol, kind)).to_dict()


def run_record(case, variant, engine, params, run_dir, observables, status="ok", reason="",
               native=None):
    return {"case": case, "variant": variant, "params": params, "engine": engine,
            "engine_version": {"own": "0.1.0", "liggghts": "3.8.0", "yade": "2023.02a",
                               "lammps": "22 Jul 2025"}.get(engine, "?"),
            "status": status, "reason": reason, "wall_s": 0.5,
            "run_dir": None if run_dir is None else str(run_dir),
            "native_parameters": native or {}, "observables": observables}


def write_run(out: Path, name: str, scenario: Scenario, traj: Trajectory) -> Path:
    d = out / "runs" / name
    traj.write(d)
    (d / "scenario.json").write_text(scenario.canonical_json())
    (d / "run.json").write_text(json.dumps({"done": True, "status": "ok"}))
    return d


IMPACT_PARAMS = {"geometry": "sphere_wall", "velocity_m_s": V0, "radius_m": R,
                 "density_kg_m3": RHO, "youngs_modulus_Pa": E, "poisson_ratio": NU,
                 "wall_youngs_modulus_Pa": math.inf, "restitution": 1.0, "dt_s": DT}

NATIVE = {"own": {"E_star_Pa": E_STAR, "dt_s": DT},
          "liggghts": {"youngsModulus": E, "youngsModulus_wall": 1e6 * E,
                       "coefficientRestitution": 1.0, "dt": DT},
          "yade": {"young": E, "betan": 0.0, "dt": DT},
          "lammps": {"E_wall": 2 * E, "dt": DT}}


ENGINES = [{"name": name, "version": version, "style": {"color": color, "linestyle": ls},
            "models": {}} for name, version, color, ls in (
    ("own", "0.1.0", "black", "-"), ("liggghts", "3.8.0", "tab:blue", "--"),
    ("yade", "2023.02a", "tab:orange", "-."), ("lammps", "22 Jul 2025", "tab:green", ":"))]


def declarations(slope_acceleration: float) -> list[dict]:
    """What the cases would declare for these runs (comparisons.declarations), written out."""
    from comparisons.declarations import (
        CaseDeclaration,
        Curve,
        Focus,
        Notes,
        SweepDeclaration,
        VariantDeclaration,
    )

    overlap = np.linspace(0.0, 1.05 * DELTA_MAX, 50)
    up = (0.0, 0.0, 1.0)
    impact = CaseDeclaration("elastic_impact", "impact", Notes("A sphere hits a wall.", "F_max"),
                             (VariantDeclaration("default", Focus(1, up, up, wall_id=-1), (
                                 Curve("force-overlap", "theory (elastic)", overlap,
                                       K_HERTZ * overlap**1.5, "theory: Hertz"),)),))
    e = np.linspace(0.2, 0.8, 25)
    drop = CaseDeclaration("restitution_drop", "drop", Notes("A sphere is dropped."), (), (
        SweepDeclaration("restitution", "restitution_measured",
                         {"drop_height_m": 0.05, "damping_law": "clamp_corrected"},
                         "e_in (requested restitution)", "e_out (measured)",
                         (Curve("sweep", "identity e_out = e_in", e, e, "grey: identity",
                                "identity"),)),))
    t = np.linspace(0.0, 0.2, 20)
    slope = CaseDeclaration("friction_slope", "slope", Notes("A sphere rolls."), (
        VariantDeclaration("default", Focus(1, up, (1.0, 0.0, 0.0), wall_id=-1), (
            Curve("velocity-time", "theory", t, slope_acceleration * t, "theory: v = a t"),)),))
    loads = np.linspace(0.0, 2.0, 10)
    beam = CaseDeclaration("bonded_beam_break", "beam", Notes("A chain is bent."), (
        VariantDeclaration("default", Focus(3, (0.0, 1.0, 0.0), (0.0, 1.0, 0.0)), (
            Curve("load-deflection", "theory (static, linear)", loads / 2000.0, loads,
                  "theory: δ = P/2000 N/m"),)),))
    return [d.to_dict() for d in (impact, drop, slope, beam)]


def build_results(out: Path, *, with_yade: bool = True, disagree: bool = False,
                  yade_scale: float = 1.05) -> dict:
    """Write the synthetic results directory and summary.json; return the summary."""
    out.mkdir(parents=True, exist_ok=True)
    runs, checks = [], []
    case, variant = "elastic_impact", "default"
    scen = impact_scenario()
    engines = ["own", "liggghts"] + (["yade"] if with_yade else [])
    for eng in engines:
        scale = yade_scale if (eng == "yade" and disagree) else 1.0
        p = impact_particles(scale)
        d = write_run(out, f"{case}-{eng}-default-abc", scen, Trajectory(particles=p))
        obs = impact_observables(p, scale)
        runs.append(run_record(case, variant, eng, IMPACT_PARAMS, d, obs, native=NATIVE[eng]))
        for name, (ref, tol, kind) in IMPACT_THEORY.items():
            checks.append(theory_row(case, variant, eng, name, obs[name], ref, tol, kind))
    runs.append(run_record(case, variant, "lammps", IMPACT_PARAMS, None, {},
                           status="unsupported", reason="no wall material of that kind",
                           native=NATIVE["lammps"]))
    for name in IMPACT_THEORY:
        checks.append({"case": case, "variant": variant, "engine": "lammps", "observable": name,
                       "value": None, "reference": None, "reference_kind": "theory",
                       "abs_error": None, "rel_error": None, "tolerance": None,
                       "tolerance_kind": "rel", "verdict": "unsupported",
                       "reason": "no wall material of that kind"})

    # restitution sweep, summary rows only
    for e in (0.2, 0.5, 0.8):
        variant = f"restitution={e!r}"
        params = {"restitution": e, "drop_height_m": 0.05, "damping_law": "clamp_corrected"}
        for eng, bias in (("own", 1.0001), ("liggghts", 0.9996)):
            obs = {"restitution_measured": e * bias, "contact_time_s": 1e-3}
            runs.append(run_record("restitution_drop", variant, eng, params, None, obs,
                                   native={"coefficientRestitution": e}))
            checks.append(theory_row("restitution_drop", variant, eng, "restitution_measured",
                                     obs["restitution_measured"], e, 0.005, "rel"))

    # friction slope: a rolling sphere on a flat wall, tilted gravity
    g, theta = 9.81, 30.0
    gvec = (g * math.sin(math.radians(theta)), 0.0, -g * math.cos(math.radians(theta)))
    a = 5.0 / 7.0 * gvec[0]
    slope = Scenario(
        name="friction_slope",
        spheres=(Sphere(id=1, position_m=(0.0, 0.0, R), radius_m=R, density_kg_m3=RHO,
                        material="sphere"),),
        materials=(Material("sphere", E, NU), Material("wall", math.inf, NU)),
        contact=ContactLaw(friction=0.5, restitution=0.5),
        walls=(Wall(id=-1, point_m=(0.0, 0.0, 0.0), normal=(0.0, 0.0, 1.0), material="wall"),),
        gravity_m_s2=gvec, dt_s=1e-5, duration_s=0.2, output_every=100)
    t = np.linspace(0.0, 0.2, 201)
    zeros = np.zeros_like(t)
    fz = MASS * g * math.cos(math.radians(theta))
    p = pd.DataFrame({"t_s": t, "id": 1, "x_m": 0.5 * a * t**2, "y_m": zeros,
                      "z_m": R - (fz / K_HERTZ) ** (2 / 3), "vx_m_s": a * t, "vy_m_s": zeros,
                      "vz_m_s": zeros, "wx_rad_s": zeros, "wy_rad_s": a * t / R,
                      "wz_rad_s": zeros, "fx_N": MASS * (a - gvec[0]) + zeros, "fy_N": zeros,
                      "fz_N": fz + zeros})
    energy = pd.DataFrame({"t_s": t, "kinetic_J": 0.5 * MASS * (a * t) ** 2,
                           "rotational_J": 0.2 * MASS * (a * t) ** 2,
                           "potential_J": -MASS * gvec[0] * 0.5 * a * t**2, "elastic_J": zeros,
                           "dissipated_J": zeros})
    d = write_run(out, "friction_slope-own-default-def", slope,
                  Trajectory(particles=p, energy=energy))
    params = {"slope_deg": theta, "friction": 0.5, "gravity_m_s2": g}
    runs.append(run_record("friction_slope", "default", "own", params, d,
                           {"acceleration_m_s2": a}, native={"mu": 0.5}))
    checks.append(theory_row("friction_slope", "default", "own", "acceleration_m_s2", a,
                             5 / 7 * g * math.sin(math.radians(theta)), 0.005, "rel"))

    # bonded beam: own + yade, summary rows; a 3-sphere chain run dir for own
    beam = Scenario(
        name="bonded_beam_break",
        spheres=tuple(Sphere(id=i + 1, position_m=(2 * R * i, 0.0, 0.0), radius_m=R,
                             density_kg_m3=RHO, material="sphere", fixed=(i == 0))
                      for i in range(3)),
        materials=(Material("sphere", E, NU),),
        contact=ContactLaw(),
        bonds=(Bond(1, 2), Bond(2, 3)),
        bond_material=BondMaterial(1e8, 0.3, 1e6, 1e6),
        loads=(Load(sphere_id=3, direction=(0.0, 1.0, 0.0), times_s=(0.0, 0.1),
                    forces_N=(0.0, 1.0)),),
        dt_s=1e-5, duration_s=0.2, output_every=100)
    k_tip = 2000.0
    rows = []
    for tt in t:
        force = 10.0 * tt
        for i in range(3):
            y = force / k_tip * (i / 2) ** 2
            rows.append({"t_s": tt, "id": i + 1, "x_m": 2 * R * i, "y_m": y, "z_m": 0.0,
                         "vx_m_s": 0.0, "vy_m_s": 0.0, "vz_m_s": 0.0, "wx_rad_s": 0.0,
                         "wy_rad_s": 0.0, "wz_rad_s": 0.0, "fx_N": 0.0, "fy_N": 0.0,
                         "fz_N": 0.0})
    d = write_run(out, "bonded_beam_break-own-default-ghi", beam,
                  Trajectory(particles=pd.DataFrame(rows)))
    bparams = {"n_spheres": 3, "tip_load_N": 1.0, "load_mode": "cantilever"}
    for eng in ("own", "yade"):
        obs = {"tip_deflection_m": 1.0 / k_tip, "break_load_N": 1.5, "broken_bond_index": 0.0}
        runs.append(run_record("bonded_beam_break", "default", eng, bparams,
                               d if eng == "own" else None, obs,
                               native={"k_n": 1e6} if eng == "own" else {"alphaKr": 2.0}))
        checks.append(theory_row("bonded_beam_break", "default", eng, "tip_deflection_m",
                                 1.0 / k_tip, 1.0 / k_tip, 0.01, "rel"))
        checks.append(theory_row("bonded_beam_break", "default", eng, "broken_bond_index", 0.0,
                                 0.0, 0.5, "abs", valid=eng != "yade",
                                 why=YADE_NOT_COMPARABLE if eng == "yade" else ""))
    summary = {"schema_version": 1, "runs": runs, "checks": checks,
               "cases": declarations(a), "engines": ENGINES}
    from workbench.store import atomic_write_json

    atomic_write_json(out / "summary.json", json.loads(json.dumps(summary, default=str)
                                                       .replace("Infinity", '"inf"')))
    return json.loads((out / "summary.json").read_text())


