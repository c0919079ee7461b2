"""Observables extracted from synthetic trajectories built from exact curves: the extraction is
verified to a known precision, far inside the tolerances, with no engine involved."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from _case_synthetic import (
    normal_motion,
    output_grid,
    pair_impact_trajectory,
    particles_frame,
    wall_impact_trajectory,
)

from comparisons import observables as obs
from workbench import damping
from workbench.cases import get_case
from workbench.cases.base import contact_constants
from workbench.engines.base import ModelChoice
from workbench.trajectory import Trajectory

IMPACT = get_case("elastic_impact")
DROP = get_case("restitution_drop")
SLOPE = get_case("friction_slope")
BEAM = get_case("bonded_beam_break")


# --- generic functions --------------------------------------------------------------------
def test_zero_crossings_are_linearly_interpolated():
    t = np.linspace(0.0, 1.0, 11)
    y = t - 0.33
    up, down = obs.zero_crossings(t, y)
    assert up == pytest.approx([0.33]) and len(down) == 0
    up, down = obs.zero_crossings(t, -y)
    assert down == pytest.approx([0.33]) and len(up) == 0


def test_contact_interval_of_a_sine_and_of_a_series_starting_in_contact():
    t = np.linspace(0.0, 2.0, 2001)
    y = np.sin(2 * np.pi * (t - 0.25))  # positive on (0.25, 0.75), (1.25, 1.75)
    assert obs.contact_interval(t, y) == pytest.approx((0.25, 0.75), abs=1e-6)
    assert obs.contact_interval(t, y, occurrence=1) == pytest.approx((1.25, 1.75), abs=1e-6)
    assert all(math.isnan(v) for v in obs.contact_interval(t, y, occurrence=2))
    t2 = np.linspace(0.1, 1.0, 10)  # already in contact: extrapolated back to zero
    start, end = obs.contact_interval(t2, np.where(t2 < 0.5, t2, 1.0 - t2))
    assert start == pytest.approx(0.0, abs=1e-12) and end == pytest.approx(1.0, abs=1e-12)


def test_value_outside_extrapolates_from_one_side_only():
    t = np.arange(10.0)
    y = np.where(t <= 4.0, 2.0 * t, 100.0)  # a kink after t = 4
    assert obs.value_outside(t, y, 4.5, "before") == pytest.approx(9.0)
    assert obs.value_at(t, y, 4.5) == pytest.approx(54.0)
    assert obs.value_outside(t, y, 4.0, "before") == 8.0
    assert obs.value_outside(t, y, 5.5, "after") == 100.0
    assert math.isnan(obs.value_outside(t, y, 9.5, "after"))


def test_peak_is_exact_for_a_parabola_and_refines_a_cosine():
    t = np.linspace(0.0, 1.0, 21)
    tv, yv = obs.peak(t, 3.0 - (t - 0.4321) ** 2)
    assert tv == pytest.approx(0.4321, abs=1e-12) and yv == pytest.approx(3.0, abs=1e-12)
    t = np.linspace(0.0, np.pi, 41)
    _, yv = obs.peak(t, np.sin(t + 0.01))
    assert yv == pytest.approx(1.0, abs=1e-6)
    assert obs.peak(t, t)[1] == pytest.approx(np.pi)  # a maximum at the end: the sample


def test_linear_fit_recovers_a_line_under_a_decaying_oscillation():
    t = np.linspace(0.0, 1.0, 2001)
    y = 2.5 * t + 0.1 + 1e-3 * np.exp(-20 * t) * np.sin(300 * t)
    fit = obs.linear_fit(t, y, 0.3, 1.0)
    assert fit.slope == pytest.approx(2.5, rel=1e-6) and fit.n_points == 1401
    assert math.isnan(obs.linear_fit(t, y, 2.0, 3.0).slope)


def test_first_break_finds_the_earliest_not_intact_row_and_ties():
    rows = []
    for t in (0.0, 0.1, 0.2, 0.3):
        for i, j in ((1, 2), (2, 3), (3, 4)):
            rows.append((t, j if i == 2 else i, i if i == 2 else j,
                         not (t >= 0.2 and i in (2, 3))))
    bonds = pd.DataFrame(rows, columns=["t_s", "i", "j", "intact"])
    t_break, pairs = obs.first_break(bonds)
    assert t_break == 0.2 and pairs == [(2, 3), (3, 4)]
    assert math.isnan(obs.first_break(bonds[bonds["intact"]])[0])


# --- impacts from the exact equation of motion ---------------------------------------------
def impact_synthetic(case, overrides):
    p = case.resolve(overrides)
    scenario = case.build(p)
    geometry = "sphere_wall" if scenario.walls else "sphere_sphere"
    c = contact_constants(p, geometry)
    s1 = scenario.spheres[0]
    if scenario.walls:
        gap = s1.position_m[2] - s1.radius_m
        speed = -s1.velocity_m_s[2]
    else:
        s2 = scenario.spheres[1]
        gap = s2.position_m[0] - s1.position_m[0] - 2 * s1.radius_m
        speed = s1.velocity_m_s[0] - s2.velocity_m_s[0]
    t = output_grid(scenario)
    d, dd, f = normal_motion(model=p["normal_model"], m_star=c.m_star, e_star=c.e_star,
                             r_star=c.r_star, k=p["normal_stiffness_N_m"],
                             zeta=damping.damping_ratio(p["restitution"], p["damping_law"]),
                             clamped=not p["tension_at_separation"], gap=gap, speed=speed,
                             gravity=p["gravity_m_s2"], t_grid=t)
    make = wall_impact_trajectory if scenario.walls else pair_impact_trajectory
    return p, scenario, make(s1.radius_m, t, d, dd, f)


IMPACT_VARIANTS = [
    {},
    {"geometry": "sphere_wall"},
    {"geometry": "sphere_wall", "restitution": "0.5"},
    {"restitution": "0.3", "damping_law": "standard"},
    {"normal_model": "hooke", "normal_stiffness_N_m": "3e7"},
    {"normal_model": "hooke", "normal_stiffness_N_m": "3e7", "restitution": "0.5",
     "damping_law": "standard", "tension_at_separation": "true"},
    # time steps that put neither the contact's start nor its peak on an output row
    {"dt_s": "1.7e-7"},
    {"dt_s": "1.13e-6"},  # only 36 rows per contact
    {"geometry": "sphere_wall", "restitution": "0.5", "dt_s": "3.1e-7"},
    {"normal_model": "hooke", "normal_stiffness_N_m": "3e7", "restitution": "0.5",
     "damping_law": "standard", "tension_at_separation": "true", "dt_s": "1.9e-7"},
]


@pytest.mark.parametrize("overrides", IMPACT_VARIANTS,
                         ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()) or "default")
def test_impact_observables_of_an_exact_impact_match_the_theory(overrides):
    p, scenario, traj = impact_synthetic(IMPACT, overrides)
    measured = IMPACT.observe(traj, scenario, p)
    refs = IMPACT.theory(p)
    precision = {"contact_time_s": 2e-5, "max_overlap_m": 1e-5, "max_normal_force_N": 1e-4,
                 "rebound_ratio": 1e-6}
    for name, rel in precision.items():
        assert measured[name] == pytest.approx(refs[name].value, rel=rel), name
    assert all(c.verdict == "pass" for c in IMPACT.checks(p, measured, "own"))


def test_drop_with_gravity_measures_e_and_passes_its_checks():
    p, scenario, traj = impact_synthetic(DROP, {})
    measured = DROP.observe(traj, scenario, p)
    assert measured["restitution_measured"] == pytest.approx(0.5, rel=1e-4)
    assert measured["contact_time_s"] == pytest.approx(
        DROP.theory(p)["contact_time_s"].value, rel=1e-4)
    checks = DROP.checks(p, measured, "own")
    assert [c.verdict for c in checks] == ["pass", "pass"]


def test_drop_standard_law_clamped_rebounds_at_the_clamped_value():
    p, scenario, traj = impact_synthetic(DROP, {"damping_law": "standard"})
    measured = DROP.observe(traj, scenario, p)
    assert measured["restitution_measured"] == pytest.approx(0.5503, abs=2e-4)


def test_an_impact_that_never_happens_is_not_measured():
    p, scenario, traj = impact_synthetic(IMPACT, {})
    early = Trajectory(particles=traj.particles[traj.particles["t_s"] < 1e-6])
    measured = IMPACT.observe(early, scenario, p)
    assert all(math.isnan(v) for v in measured.values())
    checks = IMPACT.checks(p, measured, "own")
    assert all(c.verdict == "fail" and c.reason.startswith("not measured") for c in checks)


# --- slope --------------------------------------------------------------------------------
def test_slope_observables_of_a_synthetic_rolling_run():
    p = SLOPE.resolve({})
    scenario = SLOPE.build(p)
    t = output_grid(scenario)
    a, r = 3.5035714285714286, p["radius_m"]
    osc = 2e-5 * np.exp(-t / (0.05 * scenario.duration_s)) * np.sin(2.5e4 * t)
    n = len(t)
    vel = np.column_stack([a * t + osc, np.zeros(n), np.zeros(n)])
    omega = np.column_stack([np.zeros(n), (a * t + osc / 2) / r, np.zeros(n)])
    pos = np.column_stack([a * t**2 / 2, np.zeros(n), np.full(n, r)])
    traj = Trajectory(particles=particles_frame(t, 1, pos, vel, np.zeros((n, 3)), omega))
    measured = SLOPE.observe(traj, scenario, p)
    assert measured["acceleration_m_s2"] == pytest.approx(a, rel=1e-6)
    assert measured["angular_acceleration_rad_s2"] == pytest.approx(a / r, rel=1e-6)
    assert measured["slip_velocity_m_s"] == pytest.approx(osc[-1] / 2, abs=1e-15)
    assert [c.verdict for c in SLOPE.checks(p, measured, "own")] == ["pass"] * 3


def test_slope_frame_follows_the_tilted_gravity():
    from workbench.cases.friction_slope import slope_frame
    n, s, axis = slope_frame(SLOPE.build(SLOPE.resolve({})))
    assert n == pytest.approx([0, 0, 1]) and s == pytest.approx([1, 0, 0])
    assert axis == pytest.approx([0, 1, 0])


# --- beam ---------------------------------------------------------------------------------
def beam_synthetic(overrides, broken_index=0, stiffness=None):
    p = BEAM.resolve(overrides)
    scenario = BEAM.build(p)
    load = scenario.loads[0]
    refs = BEAM.theory(p)
    hold = BEAM.load_program(p)["hold_N"]
    k = stiffness or hold / refs["tip_deflection_m"].value
    t = output_grid(scenario)
    t_break = BEAM.load_program(p)["break_s"]
    mag = np.array([load.magnitude_N(x) for x in t])
    frames, bonds = [], []
    for s in scenario.spheres:
        n = len(t)
        pos = np.tile(np.asarray(s.position_m), (n, 1))
        if s.id == load.sphere_id:
            pos = pos + np.outer(mag / k, np.asarray(load.direction))
        frames.append(particles_frame(t, s.id, pos, np.zeros((n, 3)), np.zeros((n, 3))))
    for idx, b in enumerate(scenario.bonds):
        for x in t:
            bonds.append((x, b.i, b.j, not (idx == broken_index and x >= t_break)))
    traj = Trajectory(particles=pd.concat(frames, ignore_index=True),
                      bonds=pd.DataFrame(bonds, columns=["t_s", "i", "j", "intact"]))
    return p, scenario, traj, t_break


def test_beam_observables_of_a_synthetic_quasi_static_run():
    p, scenario, traj, t_break = beam_synthetic({})
    measured = BEAM.observe(traj, scenario, p)
    refs = BEAM.theory(p)
    assert measured["tip_deflection_m"] == pytest.approx(refs["tip_deflection_m"].value,
                                                         rel=1e-9)
    # the break is seen at the first output row at or after t_break
    dt_out = scenario.dt_s * scenario.output_every
    rate = BEAM.load_program(p)["rate_N_s"]
    assert 0.0 <= measured["break_load_N"] - refs["break_load_N"].value <= rate * dt_out * 1.0001
    assert rate * dt_out / refs["break_load_N"].value < 1e-3
    assert measured["broken_bond_index"] == 0.0
    verdicts = [(c.observable, c.reference_kind, c.verdict) for c in
                BEAM.checks(p, measured, "own")]
    assert verdicts == [("tip_deflection_m", "theory", "pass"),
                        ("break_load_N", "theory", "pass"),
                        ("broken_bond_index", "theory", "pass"),
                        ("tip_deflection_m", "theory:euler-bernoulli", "pass")]


FORCE_ONLY = {"bond_failure": ModelChoice(
    "force_only", "these bonds break on normal and shear force only, never by bending moment")}
ADDITIVE = {"bond_failure": ModelChoice("additive", "an additive break criterion")}
POTYONDY_CUNDALL = {"bond_failure": ModelChoice("potyondy_cundall", "separate σ and τ")}


def test_beam_break_in_the_middle_fails_the_index_and_force_only_bonds_are_not_comparable():
    """Which observables an engine's declared bond model can reproduce is decided by the
    model, never by the engine's name."""
    p, scenario, traj, _ = beam_synthetic({}, broken_index=4)
    measured = BEAM.observe(traj, scenario, p)
    assert measured["broken_bond_index"] == 4.0
    for models in ({}, POTYONDY_CUNDALL):
        by = {c.observable: c for c in BEAM.checks(p, measured, "own", models=models)}
        assert by["broken_bond_index"].verdict == "fail"
    force_only = {c.observable: c for c in BEAM.checks(p, measured, "any", models=FORCE_ONLY)}
    assert force_only["broken_bond_index"].verdict == "not-comparable"
    assert "bending moment" in force_only["break_load_N"].reason
    additive = {c.observable: c for c in BEAM.checks(p, measured, "any", models=ADDITIVE)}
    assert additive["break_load_N"].verdict == "not-comparable"
    assert "the additive criterion predicts" in additive["break_load_N"].reason
    assert additive["broken_bond_index"].verdict == "fail"  # the root still breaks first


def test_beam_tension_index_is_not_compared():
    p, scenario, traj, _ = beam_synthetic({"load_mode": "tension"}, broken_index=7)
    measured = BEAM.observe(traj, scenario, p)
    by = {c.observable: c for c in BEAM.checks(p, measured, "any", models=ADDITIVE)}
    assert by["broken_bond_index"].verdict == "not-comparable"  # ties: theory has no index
    assert by["break_load_N"].verdict == "pass" and by["tip_deflection_m"].verdict == "pass"


def test_beam_load_program_is_one_piecewise_linear_load():
    p = BEAM.resolve({})
    scenario = BEAM.build(p)
    (load,) = scenario.loads
    prog = BEAM.load_program(p)
    assert load.direction == (0.0, 1.0, 0.0) and load.sphere_id == 10
    assert load.magnitude_N(prog["ramp_end_s"]) == pytest.approx(prog["hold_N"])
    assert load.magnitude_N(prog["hold_end_s"]) == pytest.approx(prog["hold_N"])
    assert load.magnitude_N(prog["break_s"]) == pytest.approx(BEAM.break_load(p)[0])
    assert scenario.duration_s == pytest.approx(prog["end_s"])
    assert prog["hold_end_s"] - prog["ramp_end_s"] >= 10 * prog["period_s"] * 0.999
    assert prog["ramp_end_s"] >= 20 * prog["period_s"]
    assert scenario.spheres[0].fixed and not any(s.fixed for s in scenario.spheres[1:])
    assert scenario.local_damping == 0.7 and scenario.n_steps <= 120_000
