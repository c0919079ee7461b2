"""What the engine test files share: a scenario or a case variant run as the runner runs it
(render, run, read and the sanity stage), the case's own theory check of the result, and the
set-up of docs/engines.md#clamped-restitution-check."""

from __future__ import annotations

import time
from types import SimpleNamespace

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
