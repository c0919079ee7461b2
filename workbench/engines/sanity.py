"""The sanity stage: what every engine's tables must satisfy before anything is measured from
them (the runner applies it after ``read``, the same test for every engine)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import ParseError, UnstableRun
from ..scenario import Scenario
from ..trajectory import Trajectory
from .process import output_tail


def check_trajectory(traj: Trajectory, workdir: Path, scenario: Scenario, engine: str
                     ) -> Trajectory:
    """Output present, every sphere present to the end of the run, finite numbers, no energy
    growth (:func:`energy_growth`), a periodic cell that still admits minimum image
    (:func:`cell_too_small`); raises ParseError or UnstableRun with the evidence."""
    evidence = dict(engine=engine, run_dir=workdir, stderr_tail=output_tail(workdir))
    if traj.particles.empty:
        raise ParseError("the engine wrote no particle output", **evidence)
    ids = set(traj.particles["id"].unique())
    expected = {s.id for s in scenario.spheres}
    if ids != expected:
        raise UnstableRun(f"spheres lost or unknown in the output: expected ids "
                          f"{sorted(expected)[:10]}, got {sorted(ids)[:10]}", **evidence)
    bad = traj.non_finite_columns()
    if bad:
        raise UnstableRun(f"non-finite values in {', '.join(bad)}", **evidence)
    n_out = traj.particles.groupby("id").size()
    if n_out.nunique() != 1:
        raise UnstableRun("spheres have different numbers of output rows "
                          "(atoms lost mid-run)", **evidence)
    # A sphere whose rows stop before the end was lost mid-run (also when it is the only
    # one): every engine writes a row at least every output_every steps up to the end.
    last = traj.particles.groupby("id")["t_s"].max()
    t_end = (scenario.n_steps - scenario.output_every) * scenario.dt_s
    short = last[last < t_end * (1.0 - 1e-9) - 1e-300]
    if len(short):
        raise UnstableRun(f"output of sphere(s) {list(short.index[:10])} stops at "
                          f"t = {short.min():.6g} s, before the end of the run "
                          f"({scenario.n_steps * scenario.dt_s:.6g} s): atoms lost",
                          **evidence)
    growth = energy_growth(traj, scenario)
    if growth:
        raise UnstableRun(growth, **evidence)
    shrunk = cell_too_small(traj, scenario)
    if shrunk:
        raise UnstableRun(shrunk, **evidence)
    return traj


def cell_too_small(traj: Trajectory, scenario: Scenario) -> str:
    """Why a periodic run's cell no longer admits minimum image ("" when it does): a length of
    the cell table at or below two sphere diameters, the bound Scenario holds the cell to at the
    start (beyond it a pair may meet two images of each other and the branches the
    observables take are wrong, whatever the engine did)."""
    if scenario.periodic is None or traj.cell.empty:
        return ""
    bound = 4.0 * max(s.radius_m for s in scenario.spheres)
    lengths = traj.cell[["lx_m", "ly_m", "lz_m"]].to_numpy()
    small = lengths.min(axis=1) <= bound
    if not small.any():
        return ""
    k = int(np.argmax(small))
    return (f"the periodic cell shrank to {lengths[k].min():.6g} m at t = "
            f"{traj.cell['t_s'].iloc[k]:.6g} s, at most two sphere diameters ({bound:.6g} m): "
            "minimum image no longer holds")


def energy_growth(traj: Trajectory, scenario: Scenario, factor: float = 10.0) -> str:
    """Detect a numerical blow-up from the particle table alone (the same test for every engine).

    Passive contacts and bonds cannot create energy, so at every output time
    KE(t) <= KE(0) + PE(0) - PE(t) + W_loads(t) + E_elastic(0). The elastic energy at the start
    and the load work are not in the tables, so the budget adds a generous scale — each sphere
    lifted by its radius, each load's largest force over its sphere's displacement plus a
    radius, a periodic cell's target stress times its initial volume — and a blow-up must
    exceed ``factor`` times that. An exploding explicit integrator
    exceeds it by orders of magnitude within a few steps; a correct run never comes near.
    Returns a description of the growth, or "" when there is none.
    """
    p = traj.particles.sort_values(["id", "t_s"])
    spheres = {s.id: s for s in scenario.spheres}
    ids = p["id"].to_numpy()
    mass = np.array([spheres[i].mass_kg for i in ids])
    inertia = np.array([spheres[i].inertia_kg_m2 for i in ids])
    radius = np.array([spheres[i].radius_m for i in ids])
    v2 = (p[["vx_m_s", "vy_m_s", "vz_m_s"]].to_numpy() ** 2).sum(axis=1)
    w2 = (p[["wx_rad_s", "wy_rad_s", "wz_rad_s"]].to_numpy() ** 2).sum(axis=1)
    x = p[["x_m", "y_m", "z_m"]].to_numpy()
    g = np.asarray(scenario.gravity_m_s2)
    frame = pd.DataFrame({
        "t_s": p["t_s"].to_numpy(),
        "ke": 0.5 * mass * v2 + 0.5 * inertia * w2,
        "pe": -mass * (x @ g),
        "scale": mass * np.linalg.norm(g) * radius,
    })
    for load in scenario.loads:
        sel = ids == load.sphere_id
        disp = np.linalg.norm(x[sel] - x[sel][0], axis=1) + radius[sel]
        f_max = np.maximum.accumulate(np.abs([load.magnitude_N(t) for t in frame["t_s"][sel]]))
        frame.loc[sel, "scale"] += f_max * disp
    if scenario.periodic is not None:
        # the deforming cell's work on the spheres: at most the servo's target stress over the
        # whole initial volume (a compression from a gas to nothing)
        cell = scenario.periodic
        frame["scale"] += cell.target_mean_stress_Pa * cell.volume_m3 / len(spheres)
    per_t = frame.groupby("t_s").sum().sort_index()
    if per_t.empty:
        return ""
    ke, pe = per_t["ke"].to_numpy(), per_t["pe"].to_numpy()
    budget = ke[0] + np.maximum(pe[0] - pe, 0.0) + per_t["scale"].to_numpy()
    budget = np.maximum(budget, 1e-300)
    ratio = ke / budget
    k = int(np.argmax(ratio))
    if ratio[k] > factor:
        return (f"energy growth: kinetic energy {ke[k]:.6g} J at t = {per_t.index[k]:.6g} s "
                f"exceeds {factor:g} x the energy available ({budget[k]:.6g} J)")
    return ""
