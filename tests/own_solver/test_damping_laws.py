"""The pure damping functions against the closed forms and tables of
docs/theory.md#damping-from-the-coefficient-of-restitution."""

import math

import numpy as np
import pytest

from own_solver import damping

# docs/theory.md#the-linear-spring-dashpot: input e -> e with the force clamped at >= 0; separation
# time t_sep √(k/m*)
CLAMPED_TABLE = [
    (0.1, 0.2527, 2.327),
    (0.2, 0.3249, 2.466),
    (0.3, 0.3971, 2.581),
    (0.4, 0.4720, 2.681),
    (0.5, 0.5503, 2.772),
    (0.6, 0.6323, 2.856),
    (0.7, 0.7182, 2.934),
    (0.8, 0.8081, 3.007),
    (0.9, 0.9020, 3.076),
    (0.98, 0.98008, 3.129),
]
# docs/theory.md#hertz-with-the-tangent-stiffness-dashpot: the e to give a clamping engine with the
# standard law, to get e_target
INPUT_FOR_TARGET = [
    (0.3, 0.1652),
    (0.4, 0.3039),
    (0.5, 0.4363),
    (0.6, 0.5612),
    (0.7, 0.6792),
    (0.8, 0.7912),
    (0.9, 0.8979),
    (0.95, 0.9495),
]
# docs/theory.md#hertz-with-the-tangent-stiffness-dashpot: Thornton et al. (2013) γ(e)
THORNTON = [(0.2, 0.66681), (0.4, 0.32376), (0.6, 0.16511), (0.8, 0.06790), (0.9, 0.03131)]


def test_zeta_from_restitution_is_the_lsd_formula_and_inverts_the_tension_allowed_cor():
    e = np.linspace(0.05, 1.0, 40)
    zeta = damping.zeta_from_restitution(e)
    np.testing.assert_allclose(zeta, -np.log(e) / np.sqrt(np.pi**2 + np.log(e) ** 2), rtol=1e-15)
    np.testing.assert_allclose(damping.restitution_from_zeta(zeta), e, rtol=1e-13)
    assert damping.zeta_from_restitution(1.0) == 0.0


@pytest.mark.parametrize(("e_in", "e_clamped", "separation_time"), CLAMPED_TABLE)
def test_clamped_restitution_of_the_standard_damping_matches_the_table(
    e_in, e_clamped, separation_time
):
    zeta = damping.zeta_from_restitution(e_in)
    assert float(damping.clamped_restitution(zeta)) == pytest.approx(e_clamped, abs=6e-5)
    assert float(damping.clamped_contact_duration(zeta)) == pytest.approx(separation_time, abs=6e-4)


def test_clamped_restitution_is_continuous_and_monotonic_through_critical_damping():
    zeta = np.concatenate(
        [np.linspace(0.0, 0.999, 500), [1.0 - 1e-12, 1.0, 1.0 + 1e-12], np.linspace(1.001, 30, 500)]
    )
    e = damping.clamped_restitution(zeta)
    assert np.all(np.diff(e) < 0)
    assert float(damping.clamped_restitution(1.0)) == pytest.approx(math.exp(-2.0), rel=1e-15)
    assert float(damping.clamped_restitution(1.0 - 1e-9)) == pytest.approx(math.exp(-2.0), rel=1e-8)
    assert float(damping.clamped_restitution(1.0 + 1e-9)) == pytest.approx(math.exp(-2.0), rel=1e-8)
    assert float(damping.clamped_restitution(0.0)) == 1.0
    # far overdamped e -> 1/(4 ζ²)
    assert float(damping.clamped_restitution(1e4)) == pytest.approx(1.0 / (4.0 * 1e8), rel=1e-3)


def test_overdamped_branch_matches_the_exponential_solution():
    # with ω₀ = 1 the force of x'' + 2ζx' + x = 0 vanishes at
    # e^{(λ+ − λ−) t} = (1 + 2ζλ−)/(1 + 2ζλ+)
    for zeta in (1.2, 2.0, 5.0):
        root = math.sqrt(zeta**2 - 1)
        plus, minus = -zeta + root, -zeta - root
        t = math.log((1 + 2 * zeta * minus) / (1 + 2 * zeta * plus)) / (plus - minus)
        speed = (plus * math.exp(plus * t) - minus * math.exp(minus * t)) / (plus - minus)
        assert float(damping.clamped_restitution(zeta)) == pytest.approx(-speed, rel=1e-12)
        assert float(damping.clamped_contact_duration(zeta)) == pytest.approx(t, rel=1e-12)


@pytest.mark.parametrize("e", [0.01, 0.05, 0.1, 0.1353, 0.2, 0.5, 0.8, 0.99, 0.999999, 1.0])
def test_zeta_clamp_corrected_inverts_the_clamped_cor_exactly(e):
    zeta = damping.zeta_clamp_corrected(e)
    assert float(damping.clamped_restitution(zeta)) == pytest.approx(e, rel=1e-14)
    assert (zeta > 1.0) == (e < math.exp(-2.0))


def test_zeta_clamp_corrected_is_zero_at_e_one_and_vectorised():
    assert damping.zeta_clamp_corrected(1.0) == 0.0
    values = damping.zeta_clamp_corrected(np.array([0.3, 0.6]))
    assert values.shape == (2,)
    assert values[0] == damping.zeta_clamp_corrected(0.3)
    with pytest.raises(ValueError):
        damping.zeta_clamp_corrected(0.0)


@pytest.mark.parametrize(("e_target", "e_in"), INPUT_FOR_TARGET)
def test_standard_input_for_a_clamped_target_matches_the_table(e_target, e_in):
    assert float(damping.standard_input_for_clamped_target(e_target)) == pytest.approx(
        e_in, abs=6e-5
    )


def test_standard_input_is_refused_where_only_an_overdamped_dashpot_would_do():
    with pytest.raises(ValueError, match="overdamped"):
        damping.standard_input_for_clamped_target(0.1)


@pytest.mark.parametrize(("e", "gamma"), THORNTON)
def test_thornton_fit_matches_its_table_and_approximates_the_exact_inverse(e, gamma):
    assert float(damping.thornton_gamma(e)) == pytest.approx(gamma, abs=6e-6)
    # c_n = 2γ√(m S_n) against our exact 2√(5/6) ζ*√(m S_n): close, not equal
    assert float(damping.thornton_gamma(e)) == pytest.approx(
        math.sqrt(5 / 6) * damping.zeta_clamp_corrected(e), rel=2e-3
    )


def test_damping_coefficients_are_the_lsd_and_tangent_hertz_forms():
    zeta, k, m = 0.3, 2.0e4, 0.01
    assert damping.hooke_damping_coefficient(zeta, k, m) == pytest.approx(
        2 * zeta * math.sqrt(m * k)
    )
    assert damping.hertz_damping_coefficient(zeta, k, m) == pytest.approx(
        2 * math.sqrt(5 / 6) * zeta * math.sqrt(m * k)
    )
    assert damping.damping_ratio(0.5, "standard") == pytest.approx(
        float(damping.zeta_from_restitution(0.5))
    )
    assert damping.damping_ratio(0.5, "clamp_corrected") == damping.zeta_clamp_corrected(0.5)
