"""Closed-form curves drawn under the engines' data in the report (physics.md §1, §2, §4).

These are the *curves*; the scalar references with their validity live next to each case.
Kept free of workbench imports so that comparisons/ stays engine-agnostic.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np


def _material(scenario: Mapping[str, Any], name: str) -> Mapping[str, Any]:
    for m in scenario["materials"]:
        if m["name"] == name:
            return m
    raise KeyError(name)


def effective_modulus(e1: float, nu1: float, e2: float, nu2: float) -> float:
    """E* = [(1−ν₁²)/E₁ + (1−ν₂²)/E₂]⁻¹; a rigid partner (E₂ = inf) gives E₁/(1−ν₁²)."""
    inv = (1.0 - nu1 * nu1) / e1
    if not math.isinf(e2):
        inv += (1.0 - nu2 * nu2) / e2
    return 1.0 / inv


def contact_constants(scenario: Mapping[str, Any], sphere: Mapping[str, Any],
                      wall: Mapping[str, Any] | None,
                      partner: Mapping[str, Any] | None) -> dict[str, float] | None:
    """E*, R*, m* of the sphere's contact with its wall or partner sphere (physics.md §0)."""
    m1 = _material(scenario, sphere["material"])
    r1 = float(sphere["radius_m"])
    mass1 = 4.0 / 3.0 * math.pi * r1**3 * float(sphere["density_kg_m3"])
    if wall is not None:
        m2 = _material(scenario, wall["material"])
        return {"E_star": effective_modulus(m1["youngs_modulus_Pa"], m1["poisson_ratio"],
                                            m2["youngs_modulus_Pa"], m2["poisson_ratio"]),
                "R_star": r1, "m_star": mass1}
    if partner is not None:
        m2 = _material(scenario, partner["material"])
        r2 = float(partner["radius_m"])
        mass2 = 4.0 / 3.0 * math.pi * r2**3 * float(partner["density_kg_m3"])
        m_star = mass1 if partner.get("fixed") else mass1 * mass2 / (mass1 + mass2)
        return {"E_star": effective_modulus(m1["youngs_modulus_Pa"], m1["poisson_ratio"],
                                            m2["youngs_modulus_Pa"], m2["poisson_ratio"]),
                "R_star": r1 * r2 / (r1 + r2), "m_star": m_star}
    return None


def normal_force(scenario: Mapping[str, Any], consts: Mapping[str, float],
                 delta: np.ndarray) -> tuple[np.ndarray, str]:
    """Elastic normal force and its formula: Hertz F = 4/3 E* √R* δ^{3/2}, or Hooke F = k_n δ."""
    delta = np.clip(np.asarray(delta, dtype=float), 0.0, None)
    contact = scenario["contact"]
    if contact.get("normal_model") == "hooke":
        k = float(contact["normal_stiffness_N_m"])
        return k * delta, f"Hooke F = k_n δ, k_n = {k:.4g} N/m"
    e_star, r_star = consts["E_star"], consts["R_star"]
    return (4.0 / 3.0 * e_star * math.sqrt(r_star) * delta**1.5,
            f"Hertz F = 4/3 E* √R* δ^3/2, E* = {e_star:.4g} Pa, R* = {r_star:.4g} m")


def zeta_standard(e: float) -> float:
    """ζ(e) = −ln e / √(π² + ln² e) (physics.md §2.1)."""
    ln_e = math.log(e)
    return -ln_e / math.sqrt(math.pi**2 + ln_e**2)


def clamped_restitution(zeta: float) -> float:
    """Restitution of a linear dashpot whose force is clamped at zero (Schwager & Pöschel
    2007; physics.md §2.1). Underdamped: φ = π − atan2(2ζs, 1 − 2ζ²), s = √(1 − ζ²),
    e = −exp(−ζφ/s)(cos φ − ζ/s sin φ); ζ ≥ 1 is not drawn (NaN)."""
    if zeta <= 0.0:
        return 1.0
    if zeta >= 1.0:
        return math.nan
    s = math.sqrt(1.0 - zeta * zeta)
    phi = math.pi - math.atan2(2.0 * zeta * s, 1.0 - 2.0 * zeta * zeta)
    return -math.exp(-zeta * phi / s) * (math.cos(phi) - zeta / s * math.sin(phi))


def clamped_standard_restitution(e_in: np.ndarray) -> np.ndarray:
    """e_out of the ``standard`` damping law with the force clamped (0.5 → 0.5503)."""
    return np.array([clamped_restitution(zeta_standard(float(e))) for e in e_in])


def slope_acceleration(g: float, slope_deg: float, mu: float) -> float:
    """5/7 g sin θ if tan θ ≤ 3.5 μ (rolling), else g(sin θ − μ cos θ) (physics.md §4.1)."""
    th = math.radians(slope_deg)
    if math.tan(th) <= 3.5 * mu:
        return 5.0 / 7.0 * g * math.sin(th)
    return g * (math.sin(th) - mu * math.cos(th))


def hertz_impact_curve(consts: Mapping[str, float], v_impact: float, n: int = 400
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Undamped Hertz impact from first touch: (t, δ(t), F(t)) by integrating
    m* δ'' = −4/3 E* √R* δ^{3/2}, δ(0) = 0, δ'(0) = v (physics.md §1: t_c = 2.868(...)^{1/5})."""
    from scipy.integrate import solve_ivp

    k = 4.0 / 3.0 * consts["E_star"] * math.sqrt(consts["R_star"])
    m = consts["m_star"]
    d_max = (15.0 * m * v_impact**2 / (16.0 * consts["E_star"] * math.sqrt(consts["R_star"])))**0.4
    t_c = 2.9432 * d_max / v_impact

    def rhs(_t, y):
        return [y[1], -k * max(y[0], 0.0) ** 1.5 / m]

    sol = solve_ivp(rhs, (0.0, 1.05 * t_c), [0.0, v_impact], dense_output=True, rtol=1e-10,
                    atol=1e-14 * max(d_max, 1e-30))
    t = np.linspace(0.0, 1.05 * t_c, n)
    delta = np.clip(sol.sol(t)[0], 0.0, None)
    return t, delta, k * delta**1.5
