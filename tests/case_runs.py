"""What the engine test files share: a scenario or a case variant run as the runner runs it
(render, run, read and the sanity stage), the case's own theory check of the result, the
set-up of docs/engines.md#clamped-restitution-check, the check that a run's contact force
vectors sum to each sphere's contact force (docs/engines.md#per-contact-forces), and the
acceptance of periodic_compression on any engine."""

from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np
import pandas as pd

from comparisons.checks import compare
from workbench.cases import get_case
from workbench.cases import theory as th
from workbench.cases.base import contact_constants
from workbench.engines.sanity import check_trajectory

#: wall time of each real-engine run of this test session, by label (printed as it ends)
TIMINGS: dict[str, float] = {}


def run(engine, scenario, tmp_path, label):
    """render, run, read and the sanity stage (the runner's steps), timed."""
    bundle = engine.render(scenario)
    t0 = time.perf_counter()
    record = engine.run(bundle, tmp_path / label)
    traj = check_trajectory(engine.read(record.workdir), record.workdir, scenario, engine.name)
    TIMINGS[label] = time.perf_counter() - t0
    print(f"[{engine.name} timing] {label}: {TIMINGS[label]:.3f} s")
    return traj


def run_case(engine, tmp_path, case_name, overrides, label, change=None):
    """A case variant run as the runner runs it (``change``: a function of its scenario, for a
    set-up the case does not offer): the scenario, trajectory and the case's observables."""
    case = get_case(case_name)
    params = case.resolve(overrides)
    scenario = case.build(params)
    if change is not None:
        scenario = change(scenario)
    traj = run(engine, scenario, tmp_path, label)
    return SimpleNamespace(case=case, params=params, scenario=scenario, traj=traj,
                           observed=case.observe(traj, scenario, params))


def assert_within(case, params, observed, references, tighter=None):
    """Each observed value against its reference within the case's tolerance, or the ``tighter``
    one given for it (the runner's comparison, comparisons.checks.compare)."""
    for name, reference in references.items():
        tolerance = (tighter or {}).get(name) or case.tolerance_for(name, params)
        _, rel_error, verdict, why = compare(observed[name], reference, tolerance)
        print(f"{case.name} {name}: {observed[name]!r} vs {reference.value!r} ({rel_error:.2e})")
        assert verdict == "pass", (name, why)


def assert_meets_theory(r, tighter=None):
    """Every observable of the case run ``r`` against its case's theory (:func:`assert_within`)."""
    assert_within(r.case, r.params, r.observed, r.case.theory(r.params), tighter)


def clamped_restitution_check(density_kg_m3):
    """restitution_drop in the set-up of docs/engines.md#clamped-restitution-check: R = 4 mm,
    E = 70 GPa, nu = 0.28, e = 0.35 with the standard law and the force clamped, at zero gravity
    from a gap of R/1000 at 1 m/s, dt = t_c/200 of the elastic impact (e does not depend on the
    density)."""
    radius = 0.004
    overrides = {"radius_m": radius, "density_kg_m3": density_kg_m3, "youngs_modulus_Pa": 7.0e10,
                 "poisson_ratio": 0.28, "restitution": 0.35, "damping_law": "standard",
                 "gravity_m_s2": 0.0, "drop_height_m": 1e-3 * radius, "velocity_m_s": 1.0}
    c = contact_constants(get_case("restitution_drop").resolve(overrides), "sphere_wall")
    elastic = th.hertz_impact(c.e_star, c.r_star, c.m_star, 1.0)
    return {**overrides, "dt_s": elastic.contact_time_s / 200}


def contact_force_balance(traj, scenario):
    """The contacts table's force vectors (``fx_N, fy_N, fz_N``: on sphere i by body j) against
    the particles table, every output time. Per (time, sphere) row of ``spheres``: ``residual``
    = |Σ contact forces on it − its particle force| (a contact counts +f for i and −f for a
    sphere j), ``scale`` = its largest contact force (0 with no contact), ``force`` = |particle
    force|, ``n`` = its number of contacts. Per contact row of ``contacts``: the normal n from j's
    centre to i's (a wall: its normal), ``fn_error`` = f·n − fn_N, ``ft_error`` = |f − (f·n) n|
    − ft_N, ``magnitude`` = |f|."""
    xyz, force = ["x_m", "y_m", "z_m"], ["fx_N", "fy_N", "fz_N"]
    p, c = traj.particles, traj.contacts
    at = p[["t_s", "id", *xyz]]
    c = c.merge(at.rename(columns={"id": "i"}), on=["t_s", "i"], how="left",
                validate="many_to_one")
    c = c.merge(at.rename(columns={"id": "j"}), on=["t_s", "j"], how="left",
                suffixes=("", "_j"), validate="many_to_one")
    f = c[force].to_numpy(dtype=float)
    wall = c["j"].to_numpy() < 0
    branch = c[xyz].to_numpy() - c[[f"{a}_j" for a in xyz]].to_numpy()
    normal = np.empty_like(f)
    normal[~wall] = branch[~wall] / np.linalg.norm(branch[~wall], axis=1)[:, None]
    walls = {w.id: np.asarray(w.normal, dtype=float) / np.linalg.norm(w.normal)
             for w in scenario.walls}
    normal[wall] = np.reshape([walls[int(j)] for j in c["j"].to_numpy()[wall]], (-1, 3))
    fn = np.einsum("ij,ij->i", f, normal)
    contacts = c.assign(fn_error=fn - c["fn_N"],
                        ft_error=np.linalg.norm(f - fn[:, None] * normal, axis=1) - c["ft_N"],
                        magnitude=np.linalg.norm(f, axis=1))
    on_i = pd.DataFrame({"t_s": c["t_s"], "id": c["i"], **dict(zip(force, f.T, strict=True)),
                         "magnitude": contacts["magnitude"]})
    on_j = pd.DataFrame({"t_s": c["t_s"][~wall], "id": c["j"][~wall],
                         **dict(zip(force, -f[~wall].T, strict=True)),
                         "magnitude": contacts["magnitude"][~wall]})
    both = pd.concat([on_i, on_j], ignore_index=True).groupby(["t_s", "id"])
    per = both[force].sum().join(both["magnitude"].max().rename("scale")).join(
        both.size().rename("n"))
    spheres = p[["t_s", "id", *force]].merge(per.reset_index(), on=["t_s", "id"], how="left",
                                             suffixes=("", "_sum")).fillna(
        {**{f"{a}_sum": 0.0 for a in force}, "scale": 0.0, "n": 0})
    residual = spheres[[f"{a}_sum" for a in force]].to_numpy() - spheres[force].to_numpy()
    spheres = spheres.assign(residual=np.linalg.norm(residual, axis=1),
                             force=np.linalg.norm(spheres[force].to_numpy(), axis=1))
    return SimpleNamespace(spheres=spheres, contacts=contacts)


#: The runs of the engines' contact-force test: where LAMMPS and LIGGGHTS report the force of
#: the step itself for every contact (docs/engines.md#per-contact-forces). A sphere pair's force
#: is recomputed at the output step, so it is that only without a dashpot (e = 1: no normal and
#: no tangential damping); a wall's is stored in the step, dashpot or not.
CONTACT_FORCE_RUNS = {
    # 64 spheres poured into the five-wall box, μ = 0.5: walls, pairs, up to 7 contacts each
    "bed_without_dashpot": ("settling", {"n_particles": 64, "restitution": 1.0,
                                         "duration_s": 0.1}),
    # μ = 0.3: the contact point slides, then sticks
    "oblique_pair_without_dashpot": ("oblique_impact", {"geometry": "sphere_sphere",
                                                        "restitution": 1.0, "friction": 0.3}),
    "oblique_wall_with_dashpot": ("oblique_impact", {"geometry": "sphere_wall",
                                                     "restitution": 0.5, "friction": 0.3}),
}
#: Both dumps print %.17g, which reads back every double exactly; a sphere's ≤ 12 contact
#: forces summed in double (by the engine, and here) round to ≤ 12·2⁻⁵³ ≈ 1.3e-15 of the
#: largest. A contact left out or of the wrong sign is an error of order 1.
SUM_RTOL = 1e-12
#: f·n against fn_N and |f_t| against ft_N, relative to |f|: LIGGGHTS' are computed from f
#: (exact); LAMMPS reports its own normal force and tangential vector, and its Mindlin spring
#: keeps a normal part below 1e-10 of the Coulomb limit μ F_n (it is rotated back into the
#: tangent plane only above that: EPSILON in gran_sub_mod_tangential.cpp), μ ≤ 0.5 here.
PROJECTION_RTOL = 1e-9


def assert_contact_forces_complete(r):
    """The run ``r`` (:func:`run_case`) of a CONTACT_FORCE_RUNS entry: its contacts table has
    finite fx_N, fy_N, fz_N; at every output step each sphere's contact forces sum to its
    particle force (SUM_RTOL of its largest contact force; a sphere with none has no force);
    f·n = fn_N and |f − (f·n) n| = ft_N with n from j to i (a wall: its normal)."""
    c = r.traj.contacts
    assert len(c) and {"fx_N", "fy_N", "fz_N"} <= set(c.columns)
    assert all(c[k].dtype.kind == "f" and np.isfinite(c[k]).all()
               for k in ("fx_N", "fy_N", "fz_N"))
    balance = contact_force_balance(r.traj, r.scenario)
    s, per_contact = balance.spheres, balance.contacts
    touched = s["scale"] > 0.0
    worst = (s["residual"][touched] / s["scale"][touched]).max()
    print(f"{r.scenario.name}: {len(c)} contacts, max |Σf − f_p| / max|f| = {worst:.2e}")
    assert worst <= SUM_RTOL
    assert (s["force"][~touched] == 0.0).all()
    for error in ("fn_error", "ft_error"):
        assert (per_contact[error].abs() <= PROJECTION_RTOL * per_contact["magnitude"]).all()
    if r.case.name == "settling":
        assert (c["j"] < 0).any() and (c["j"] > 0).any() and s["n"].max() >= 3
    else:  # the tangential force matters: it reaches the Coulomb limit while sliding
        mu = r.params["friction"]
        assert c["ft_N"].max() >= 0.9 * mu * c["fn_N"].max()


#: periodic_compression at 32 spheres: a few seconds on every engine (a small cell takes a servo
#: twice as quick as the default one)
PERIODIC_32 = {"n_particles": 32, "initial_packing_fraction": 0.35, "hold_time_s": 0.012,
               "servo_gain_1_s": 20.0, "max_strain_rate_1_s": 20.0}


def periodic_compression_acceptance(engine, tmp_path, label="periodic-32"):
    """The case's acceptance on ``engine`` at ``PERIODIC_32``: both stresses within 1 % of the
    target, the Love–Weber stress of the contacts table equal to the engine's cell stress within
    0.1 %, every theory check passing (or not comparable), a jammed packing fraction, and a cell
    row at every output time from t = 0, where the gas is at rest in its initial cell. Returns
    the run (``run_case``) for an engine's own further checks."""
    r = run_case(engine, tmp_path, "periodic_compression", PERIODIC_32, label)
    target = r.params["target_mean_stress_Pa"]
    for name in ("mean_stress_Pa", "boundary_stress_Pa"):
        assert abs(r.observed[name] / target - 1) < 0.01, (name, r.observed[name])
    rows = r.case.checks(r.params, r.observed, engine.name)
    identity = next(x for x in rows if x.reference_kind == "theory:love-weber")
    assert identity.verdict == "pass" and identity.rel_error < 1e-3
    assert all(x.verdict in ("pass", "not-comparable") for x in rows)
    assert 0.5 < r.observed["packing_fraction"] < 0.66
    cell = r.traj.cell
    assert list(cell["t_s"]) == sorted(r.traj.particles["t_s"].unique())
    assert tuple(cell[["lx_m", "ly_m", "lz_m"]].iloc[0]) == r.scenario.periodic.lengths_m
    assert (cell[["sxx_Pa", "syy_Pa", "szz_Pa"]].iloc[0] == 0.0).all()
    return r
