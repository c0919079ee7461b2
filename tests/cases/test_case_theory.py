"""The references against the numbers printed in docs/theory.md (and
docs/engines.md#friction-slope)."""

from __future__ import annotations

import math

import pytest

from workbench import damping
from workbench.cases import get_case
from workbench.cases import theory as th


def sphere_mass(r, rho):
    return 4.0 / 3.0 * math.pi * r**3 * rho


# docs/theory.md#chung-and-ooi-normal-impact-numbers: (E, nu, rho, R, geometry, v_rel) ->
# (delta_max um, F_max kN, t_c us)
CHUNG = {
    "T1 glass": ((4.8e10, 0.20, 2800, 0.01, "pair", 20.0), (274.11, 10.697, 40.34)),
    "T1 limestone": ((2.0e10, 0.25, 2500, 0.01, "pair", 20.0), (368.30, 7.108, 54.20)),
    "T2 Al alloy": ((7.0e10, 0.30, 2699, 0.10, "wall", 0.2), (49.72, 11.370, 731.7)),
    "T2 Mg alloy": ((4.0e10, 0.35, 1800, 0.10, "wall", 0.2), (52.12, 7.233, 767.1)),
    "T3 Al oxide": ((3.8e11, 0.23, 4000, 0.0025, "wall", 3.9), (8.089, 0.6154, 6.105)),
    "T3 cast iron": ((1.0e11, 0.25, 7000, 0.0025, "wall", 3.9), (17.19, 0.5068, 12.97)),
}


@pytest.mark.parametrize("name", list(CHUNG))
def test_hertz_impact_reproduces_the_chung_ooi_table(name):
    (e, nu, rho, r, geometry, v), (d_um, f_kn, t_us) = CHUNG[name]
    m = sphere_mass(r, rho)
    if geometry == "pair":
        e_star, r_star, m_star = th.contact_moduli(e, nu, e, nu)[0], r / 2, m / 2
    else:
        e_star, r_star, m_star = th.contact_moduli(e, nu, math.inf, nu)[0], r, m
    imp = th.hertz_impact(e_star, r_star, m_star, v)
    assert imp.max_overlap_m * 1e6 == pytest.approx(d_um, rel=2e-4)
    assert imp.max_normal_force_N * 1e-3 == pytest.approx(f_kn, rel=2e-4)
    assert imp.contact_time_s * 1e6 == pytest.approx(t_us, rel=3e-4)


def test_the_hertz_contact_time_constants():
    assert th.HERTZ_TC_CONSTANT == pytest.approx(2.9432, abs=1e-4)
    # t_c = 2.86827 (m*^2 / (R* E*^2 v))^(1/5)
    e_star, r_star, m_star, v = 2.5e10, 0.005, 5.8643e-3, 20.0
    t_c = th.hertz_impact(e_star, r_star, m_star, v).contact_time_s
    assert t_c == pytest.approx(2.86827 * (m_star**2 / (r_star * e_star**2 * v)) ** 0.2,
                                rel=2e-6)


def test_the_elastic_impact_default_is_chung_test_1_glass():
    refs = get_case("elastic_impact").theory({})
    assert refs["max_overlap_m"].value == pytest.approx(274.11e-6, rel=2e-4)
    assert refs["max_normal_force_N"].value == pytest.approx(10.697e3, rel=2e-4)
    assert refs["contact_time_s"].value == pytest.approx(40.34e-6, rel=3e-4)
    assert refs["rebound_ratio"].value == 1.0


def test_hooke_elastic_closed_forms():
    imp = th.hooke_impact(1e5, 0.01, 1.0)
    w0 = math.sqrt(1e5 / 0.01)
    assert imp.contact_time_s == pytest.approx(math.pi / w0)
    assert imp.max_overlap_m == pytest.approx(1.0 / w0)
    assert imp.max_normal_force_N == pytest.approx(1e5 / w0)


# docs/theory.md#hertz-with-the-tangent-stiffness-dashpot: t_c(e)/t_c(1) for Hertz with the
# sqrt(5/6) law, tension allowed
TC_RATIO = {0.2: 1.2959, 0.4: 1.1342, 0.5: 1.0934, 0.6: 1.0640, 0.8: 1.0247, 0.9: 1.0111,
            0.98: 1.0020}
# ... and clamped (overlap zero crossing), e = 0.2, 0.4, 0.5, 0.6, 0.8
TC_RATIO_CLAMPED = {0.2: 1.2151, 0.4: 1.1175, 0.5: 1.0859, 0.6: 1.0609, 0.8: 1.0244}


@pytest.mark.parametrize("e", list(TC_RATIO))
def test_damped_hertz_contact_time_ratio_table(e):
    s = th.scaled_contact("hertz", damping.zeta_standard(e), False)
    assert s.contact_time / th.HERTZ_TC_CONSTANT == pytest.approx(TC_RATIO[e], abs=6e-5)
    assert s.restitution == pytest.approx(e, abs=1e-9)  # the law gives e exactly


@pytest.mark.parametrize("e", list(TC_RATIO_CLAMPED))
def test_clamped_hertz_contact_time_ratio_table(e):
    zeta = damping.zeta_standard(e)
    s = th.scaled_contact("hertz", zeta, True)
    assert s.contact_time / th.HERTZ_TC_CONSTANT == pytest.approx(TC_RATIO_CLAMPED[e], abs=6e-5)
    # Hertz clamped = linear dashpot clamped (the phase-plane equivalence of
    # docs/theory.md#hertz-with-the-tangent-stiffness-dashpot)
    assert s.restitution == pytest.approx(damping.clamped_restitution(zeta), abs=1e-9)


def test_damped_hooke_contact_time_with_tension_is_the_ln_e_closed_form():
    m_star, k = 0.01, 1e5
    for e in (0.2, 0.5, 0.9):
        imp = th.damped_impact("hooke", damping.zeta_standard(e), False, m_star=m_star, v=1.0,
                               k=k)
        assert imp.contact_time_s == pytest.approx(
            math.sqrt(m_star / k) * math.sqrt(math.pi**2 + math.log(e) ** 2), rel=1e-10)
        assert imp.rebound_ratio == pytest.approx(e, abs=1e-9)


def test_clamped_standard_restitution_numbers():
    assert damping.expected_restitution(0.5, "standard", False) == pytest.approx(0.5503,
                                                                                 abs=5e-5)
    assert damping.expected_restitution(0.2, "standard", False) == pytest.approx(0.3249,
                                                                                 abs=5e-5)
    free = {"gravity_m_s2": "0", "drop_height_m": "0"}
    refs = get_case("restitution_drop").theory({"damping_law": "standard", **free})
    assert refs["restitution_measured"].value == pytest.approx(0.5503, abs=5e-5)
    assert get_case("restitution_drop").theory(free)["restitution_measured"].value == 0.5
    # the default drop has gravity: its reference includes it (g t_c / v = 1.7e-5)
    assert get_case("restitution_drop").theory({})["restitution_measured"].value == (
        pytest.approx(0.5, abs=2e-5))


def test_clamp_corrected_hertz_rebounds_with_e_even_overdamped():
    for e in (0.05, 0.1, 0.5, 0.9):
        s = th.scaled_contact("hertz", damping.zeta_clamp_corrected(e), True)
        assert s.restitution == pytest.approx(e, abs=1e-9)


# docs/theory.md#the-linear-spring-dashpot: (input e) -> (t_c sqrt(k/m*) with tension, t_sep
# sqrt(k/m*) clamped)
LSD = {0.1: (3.895, 2.327), 0.3: (3.364, 2.581), 0.5: (3.217, 2.772), 0.7: (3.162, 2.934),
       0.9: (3.143, 3.076)}


@pytest.mark.parametrize("e", list(LSD))
def test_linear_dashpot_table_and_closed_forms(e):
    zeta = damping.zeta_standard(e)
    free, clamped = th.scaled_contact("hooke", zeta, False), th.scaled_contact("hooke", zeta, True)
    assert free.contact_time == pytest.approx(LSD[e][0], abs=6e-4)
    assert clamped.separation_time == pytest.approx(LSD[e][1], abs=6e-4)
    assert free.contact_time == pytest.approx(th.lsd_contact_time(zeta, False), rel=1e-10)
    assert clamped.contact_time == pytest.approx(th.lsd_contact_time(zeta, True), rel=1e-10)
    assert clamped.restitution == pytest.approx(damping.clamped_restitution(zeta), abs=1e-10)
    s = math.sqrt(1 - zeta**2)  # largest overlap of the LSD, closed form
    tau = math.atan2(s, zeta) / s
    assert free.max_overlap == pytest.approx(math.exp(-zeta * tau) * math.sin(s * tau) / s,
                                             rel=1e-9)


def test_restitution_drop_defaults_feel_little_gravity():
    case = get_case("restitution_drop")
    p = case.resolve({})
    v = case.impact_speed(p)
    t_c = case.theory(p)["contact_time_s"].value
    assert 9.81 * t_c / v < 5e-5
    # T3 alumina, elastic t_c = 6.105 us; e = 0.5 clamp-corrected and clamped lengthens it
    elastic = th.hertz_impact(th.contact_moduli(3.8e11, 0.23, math.inf, 0.23)[0], 0.0025,
                              sphere_mass(0.0025, 4000), 3.9).contact_time_s
    assert elastic == pytest.approx(6.105e-6, rel=3e-4)
    assert 1.08 < t_c / elastic < 1.12


def test_a_slow_drop_reference_includes_gravity_and_grows_with_g_t_c_over_e_v():
    """The drop of issue 10: e = 0.05 at 0.48 m/s, g t_c/v = 4.6e-4. Gravity slows the rebound
    by about 0.8 g t_c / v in e (absolute), −0.73 % of e here, so the gravity-free e = 0.05
    would fail a correct solver (measured 0.04964)."""
    case = get_case("restitution_drop")
    slow = {"restitution": "0.05", "drop_height_m": "0", "velocity_m_s": "0.48"}
    ref = case.theory(slow)["restitution_measured"]
    free = case.theory({**slow, "gravity_m_s2": "0"})["restitution_measured"]
    assert ref.valid and free.value == 0.05
    t_c = case.theory(slow)["contact_time_s"].value
    shift = 9.81 * t_c / 0.48
    assert ref.value == pytest.approx(0.04964, abs=2e-5)
    assert (free.value - ref.value) / shift == pytest.approx(0.8, abs=0.05)


def test_a_drop_gravity_holds_on_the_wall_is_not_comparable_and_says_why():
    refs = get_case("restitution_drop").theory({"velocity_m_s": "0.001", "drop_height_m": "0",
                                                "youngs_modulus_Pa": "1e7"})
    for ref in refs.values():
        assert not ref.valid and "stays on the wall" in ref.reason


# docs/engines.md#friction-slope / docs/theory.md#sphere-on-an-incline
def test_incline_rolling_sliding_and_rolling_resistance():
    roll = th.incline(30.0, 0.5, 0.0, 9.81, 0.01)
    assert roll.regime == "rolling"
    assert roll.acceleration_m_s2 == pytest.approx(3.50357, abs=1e-5)
    assert roll.angular_acceleration_rad_s2 == pytest.approx(350.357, abs=1e-3)
    slide = th.incline(30.0, 0.1, 0.0, 9.81, 0.01)
    assert slide.regime == "sliding"
    assert slide.acceleration_m_s2 == pytest.approx(4.05543, abs=1e-5)
    assert slide.angular_acceleration_rad_s2 == pytest.approx(212.39, abs=1e-2)
    rr = th.incline(30.0, 0.5, 0.1, 9.81, 0.01)
    assert rr.regime == "rolling" and rr.acceleration_m_s2 == pytest.approx(2.89674, abs=1e-5)
    assert th.incline(5.0, 0.5, 0.1, 9.81, 0.01).regime == "static"
    # threshold tan(theta) = 3.5 mu
    mu = math.tan(math.radians(30.0)) / 3.5
    assert th.incline(30.0, mu * 1.001, 0.0, 9.81, 0.01).regime == "rolling"
    assert th.incline(30.0, mu * 0.999, 0.0, 9.81, 0.01).regime == "sliding"


def test_friction_slope_slip_reference_grows_with_time_when_sliding():
    case = get_case("friction_slope")
    p = case.resolve({"friction": "0.1"})
    refs = case.theory(p)
    t_end = case.build(p).duration_s
    assert refs["slip_velocity_m_s"].value == pytest.approx(
        9.81 * (0.5 - 3.5 * 0.1 * math.cos(math.radians(30))) * t_end)
    assert case.tolerance_for("slip_velocity_m_s", p).kind == "abs"


@pytest.mark.parametrize("n", [1, 2, 3, 5, 9, 20, 50])
def test_chain_formula_matches_a_direct_linear_solve(n):
    args = (2.0, n, 0.02, 1e9, 0.25, 0.01)
    assert th.chain_tip_deflection(*args) == pytest.approx(th.chain_direct_solve(*args),
                                                           rel=1e-10)


def test_chain_over_euler_bernoulli_is_one_plus_0_219_over_n_squared():
    for n, ratio in ((10, 1.0022), (20, 1.00055)):
        d = th.chain_tip_deflection(1.0, n, 0.02, 1e9, 0.25, 0.01)
        eb = th.euler_bernoulli_tip_deflection(1.0, n * 0.02, 1e9, 0.01)
        assert d / eb == pytest.approx(1 + (3 * 1.25 / 8 - 0.25) / n**2, rel=1e-12)
        assert d / eb == pytest.approx(ratio, abs=5e-5)


def test_chain_first_bending_mode_tends_to_euler_bernoulli():
    # EB cantilever: omega_1 = 1.8751^2 sqrt(EI/(mu L^4)), mu = m / L_b; rotary inertia and
    # shear lower the discrete chain's frequency by a few per cent at N = 40.
    n, lb, e, r = 40, 0.02, 1e9, 0.01
    m = sphere_mass(r, 2500.0)
    w = th.chain_natural_frequency("cantilever", n, lb, e, 0.25, r, m, 0.4 * m * r * r)
    inertia = math.pi * r**4 / 4
    w_eb = 1.8751**2 * math.sqrt(e * inertia / (m / lb * (n * lb) ** 4))
    assert 0.95 < w / w_eb < 1.01


def test_chain_first_axial_mode_of_n_springs():
    # N equal springs k, N masses m, clamped at one end: omega_1 = 2 sqrt(k/m) sin(pi/(2(2N+1)))
    n, lb, e, r, m = 9, 0.02, 1e9, 0.01, 0.0104719755
    k = e * math.pi * r * r / lb
    w = th.chain_natural_frequency("tension", n, lb, e, 0.25, r, m, 0.4 * m * r * r)
    assert w == pytest.approx(2 * math.sqrt(k / m) * math.sin(math.pi / (2 * (2 * n + 1))),
                              rel=1e-10)


def test_beam_break_loads_and_the_governing_criterion():
    case = get_case("bonded_beam_break")
    refs = case.theory({})
    # sigma_c I / (R (N - 1/2) L_b) = 1e6 * pi 1e-8 / 4 / (0.01 * 8.5 * 0.02)
    assert refs["break_load_N"].value == pytest.approx(1e6 * math.pi * 1e-8 / 4 / 0.0017)
    assert refs["broken_bond_index"].value == 0.0
    assert case.break_load(case.resolve({}))[1] == "bending"
    # the shear criterion does not govern with the defaults (68x higher)
    assert th.shear_break_load(1e6, 0.01) / refs["break_load_N"].value == pytest.approx(68.0)
    tension = case.theory({"load_mode": "tension"})
    assert tension["break_load_N"].value == pytest.approx(1e6 * math.pi * 1e-4)
    assert not tension["broken_bond_index"].valid and "ties" in \
        tension["broken_bond_index"].reason
    weak_shear = case.theory({"bond_shear_strength_Pa": "1e4"})
    assert weak_shear["break_load_N"].value == pytest.approx(1e4 * math.pi * 1e-4)
    assert not weak_shear["broken_bond_index"].valid


def test_beam_deflection_references():
    case = get_case("bonded_beam_break")
    p = case.resolve({})
    hold = case.load_program(p)["hold_N"]
    assert case.theory(p)["tip_deflection_m"].value == pytest.approx(
        th.chain_direct_solve(hold, 9, 0.02, 1e9, 0.25, 0.01), rel=1e-10)
    (name, eb), = case.extra_references(p)
    assert name == "tip_deflection_m" and eb.kind == "theory:euler-bernoulli"
    assert eb.value == pytest.approx(hold * 0.18**3 / (3e9 * math.pi * 1e-8 / 4))
    tension = case.resolve({"load_mode": "tension"})
    hold_t = case.load_program(tension)["hold_N"]
    assert case.theory(tension)["tip_deflection_m"].value == pytest.approx(
        9 * hold_t * 0.02 / (1e9 * math.pi * 1e-4))


def test_the_additive_criterion_is_quoted_in_its_not_comparable_reason():
    """The engines' declared bond models (their adapters' ``models``) decide what the case
    compares: LAMMPS BPM's additive criterion with its predicted load, YADE's force-only bonds
    on both break observables, own_solver's Potyondy-Cundall bonds on none."""
    from workbench.engines import get_engine

    case = get_case("bonded_beam_break")
    models = {name: get_engine(name).models for name in ("own", "yade", "lammps")}
    reasons = case.model_differences({}, models["lammps"])
    expected = 1 / (1 / (1e6 * math.pi * 1e-4) + 1 / case.theory({})["break_load_N"].value)
    assert f"{expected:.6g} N" in reasons["break_load_N"]
    assert set(case.model_differences({}, models["yade"])) == {"break_load_N",
                                                                 "broken_bond_index"}
    assert case.model_differences({"load_mode": "tension"}, models["lammps"]) == {}
    assert case.model_differences({}, models["own"]) == {}
