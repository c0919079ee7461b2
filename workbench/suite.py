"""The named suites of ``workbench run --suite NAME`` (docs/contracts.md#suites).

``default``: every case's default variant, its teaching variants and its teaching sweeps (each
case declares them: ``Case.teaching_variants``, ``Case.teaching_sweeps``), in the order a reader
meets them in the report.

``chung-ooi``: the benchmark tests of Chung & Ooi (2011) with the paper's parameters (docs/
theory.md, the Chung & Ooi sources), both materials of each: Test 1 (two spheres, head-on),
Test 2 (a sphere on a rigid plane), Test 3 (restitution 0.2–1.0), Test 4 (3.9 m/s at 5°–85°),
Test 5 (5 m/s normal, tangential speed over μ v_n from 0.5 to 14), Test 6 (pure spin,
X = 3.5 μ (1+e) v_n/(R ω₀) from 0.2 to 24), Test 7 (two spheres head-on with opposite spins,
0.175–21 rad/s: their surfaces roll on each other), Test 8 (Test 6's spinning sphere against a
sphere five times its radius held at rest).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from .cases import all_cases
from .errors import InputError

Suite = list[tuple[str, list[dict[str, Any]]]]


def default_suite() -> Suite:
    """(case name, list of parameter overrides), one entry per case; ``{}`` is the default.
    A sweep point equal to a variant already listed is not run twice."""
    suite = []
    for case in all_cases():
        variants: list[dict[str, Any]] = []
        seen: set[str] = set()
        for overrides in [{}, *case.teaching_variants, *case.teaching_sweeps()]:
            label = case.variant(case.resolve(overrides))
            if label not in seen:
                seen.add(label)
                variants.append(dict(overrides))
        suite.append((case.name, variants))
    return suite


def _r(x: float) -> str:
    """A parameter value as ``--set`` would give it (12 significant digits)."""
    return repr(float(f"{x:.12g}"))


#: Chung & Ooi's materials (E Pa, ν, ρ kg/m³) by test, as the public re-implementations of the
#: paper give them (docs/theory.md: YADE Test1–4.py, LIGGGHTS-PFM chung/test01–08, Kratos).
CHUNG_OOI_MATERIALS = {
    1: (("glass", 4.8e10, 0.20, 2800.0), ("limestone", 2.0e10, 0.25, 2500.0)),
    2: (("aluminium alloy", 7.0e10, 0.30, 2699.0), ("magnesium alloy", 4.0e10, 0.35, 1800.0)),
    3: (("aluminium oxide", 3.8e11, 0.23, 4000.0), ("cast iron", 1.0e11, 0.25, 7000.0)),
    4: (("aluminium oxide", 3.8e11, 0.23, 4000.0), ("aluminium alloy", 7.0e10, 0.33, 2700.0)),
    5: (("steel", 2.08e11, 0.30, 7850.0), ("polyethylene", 1.0e9, 0.40, 1400.0)),
    6: (("aluminium alloy", 7.0e10, 0.33, 2700.0), ("nylon", 2.5e9, 0.40, 1000.0)),
    7: (("aluminium alloy", 7.0e10, 0.33, 2700.0), ("copper", 1.2e11, 0.35, 8900.0)),
    8: (("aluminium alloy", 7.0e10, 0.33, 2700.0), ("nylon", 2.5e9, 0.40, 1000.0)),
}
TEST3_RESTITUTIONS = (0.2, 0.4, 0.6, 0.8, 1.0)
TEST4_ANGLES_DEG = (5, 10, 15, 20, 25, 30, 35, 40, 50, 60, 70, 80, 85)
#: Test 5: ψ₁ = v_t/(μ v_n), the normalised incident angle
TEST5_PSI = (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 14.0)
#: Tests 6 and 8: X = 3.5 μ (1+e) v_n / (R ω₀) (sliding throughout for X < 1)
TEST6_X = (0.2, 0.5, 0.8, 1.0, 1.5, 2.0, 4.0, 8.0, 24.0)
#: Test 7: the spins ω₀ (rad/s) of the two spheres, opposite
TEST7_SPINS = (0.175, 0.5, 1.0, 2.0, 4.0, 8.0, 12.0, 16.0, 21.0)


def _material(test: int, k: int, wall: bool) -> dict[str, str]:
    _, e, nu, rho = CHUNG_OOI_MATERIALS[test][k]
    out = {"youngs_modulus_Pa": _r(e), "poisson_ratio": _r(nu), "density_kg_m3": _r(rho)}
    if wall:  # a rigid plane: its ν does not enter (E* = E/(1−ν²), G* = G/(2−ν))
        out["wall_poisson_ratio"] = _r(nu)
    return out


def chung_ooi_suite() -> Suite:
    """Tests 1–6 of Chung & Ooi (2011), each on both of its materials (module docstring)."""
    test1 = [{**_material(1, k, False), "geometry": "sphere_sphere", "radius_m": "0.01",
              "velocity_m_s": "10.0", "friction": "0.35"} for k in (0, 1)]
    test2 = [{**_material(2, k, True), "geometry": "sphere_wall", "radius_m": "0.1",
              "velocity_m_s": "0.2"} for k in (0, 1)]
    test3 = [{**_material(3, k, True), "radius_m": "0.0025", "velocity_m_s": "3.9",
              "gravity_m_s2": "0.0", "restitution": _r(e)}
             for k in (0, 1) for e in TEST3_RESTITUTIONS]
    test4 = [{**_material(4, k, True), "radius_m": "0.0025", "friction": "0.092",
              "restitution": "0.98",
              "normal_velocity_m_s": _r(3.9 * math.cos(math.radians(a))),
              "tangential_velocity_m_s": _r(3.9 * math.sin(math.radians(a)))}
             for k in (0, 1) for a in TEST4_ANGLES_DEG]
    test5 = [{**_material(5, k, True), "radius_m": "1e-05", "friction": "0.3",
              "restitution": "1.0", "normal_velocity_m_s": "5.0",
              "tangential_velocity_m_s": _r(psi * 0.3 * 5.0)}
             for k in (0, 1) for psi in TEST5_PSI]
    test6 = [{**_material(6, k, True), "radius_m": "0.1", "friction": "0.4",
              "restitution": "0.5", "normal_velocity_m_s": "0.2",
              "tangential_velocity_m_s": "0.0",
              "angular_velocity_rad_s": _r(3.5 * 0.4 * 1.5 * 0.2 / (0.1 * x))}
             for k in (0, 1) for x in TEST6_X]
    test7 = [{**_material(7, k, False), "geometry": "sphere_sphere", "radius_m": "0.1",
              "friction": "0.4", "restitution": "0.5", "normal_velocity_m_s": "0.2",
              "tangential_velocity_m_s": "0.0", "angular_velocity_rad_s": _r(w),
              "partner_angular_velocity_rad_s": _r(-w)}
             for k in (0, 1) for w in TEST7_SPINS]
    # the larger sphere (R₂ = 5 R₁) held at rest, as LIGGGHTS-PFM's test08 and PySPH make it
    # quasi-fixed (ρ₂ = 1000 ρ₁), of the same material
    test8 = [{**_material(8, k, False), "geometry": "sphere_sphere", "radius_m": "0.1",
              "partner_radius_m": "0.5", "partner_at_rest": "true", "friction": "0.4",
              "restitution": "0.5", "normal_velocity_m_s": "0.2",
              "tangential_velocity_m_s": "0.0",
              "angular_velocity_rad_s": _r(3.5 * 0.4 * 1.5 * 0.2 / (0.1 * x))}
             for k in (0, 1) for x in TEST6_X]
    return [("elastic_impact", test1 + test2), ("restitution_drop", test3),
            ("oblique_impact", test4 + test5 + test6 + test7 + test8)]


SUITES: dict[str, Callable[[], Suite]] = {"default": default_suite, "chung-ooi": chung_ooi_suite}


def named_suite(name: str) -> Suite:
    """The suite called ``name`` (InputError naming ``--suite`` and the known names)."""
    if name not in SUITES:
        raise InputError("--suite", name, f"one of {', '.join(SUITES)}",
                         "pitfalls (naive and faithful translations) is planned")
    return SUITES[name]()
