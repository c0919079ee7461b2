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

``pitfalls``: each case's pitfalls (``Case.pitfalls``, :mod:`.cases.pitfall`): the input a user
would write from an engine's manual, or a modelling shortcut, beside the faithful variant.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from .cases import all_cases
from .cases.published import (
    CHUNG_OOI_MATERIALS,
    CHUNG_OOI_SETUPS,
    TEST3_RESTITUTIONS,
    TEST4_ANGLES_DEG,
    TEST4_SPEED_M_S,
    TEST5_PSI,
    TEST6_X,
    TEST7_SPINS,
)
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


def _setup(test: int, k: int, **varied: Any) -> dict[str, str]:
    """Test ``test`` on its material ``k`` with the ``varied`` values, as ``--set`` strings."""
    _, e, nu, rho = CHUNG_OOI_MATERIALS[test][k]
    values = {**CHUNG_OOI_SETUPS[test], "youngs_modulus_Pa": e, "poisson_ratio": nu,
              "density_kg_m3": rho, **varied}
    if values.get("geometry", "sphere_wall") == "sphere_wall":
        values["wall_poisson_ratio"] = nu  # a rigid plane: its ν does not enter
    return {key: (str(v).lower() if isinstance(v, bool) else v if isinstance(v, str)
                  else _r(v)) for key, v in values.items()}


def _spin(test: int, x: float) -> float:
    """ω₀ of X = 3.5 μ (1+e) v_n / (R ω₀) in Test 6 or 8."""
    s = CHUNG_OOI_SETUPS[test]
    return (3.5 * s["friction"] * (1 + s["restitution"]) * s["normal_velocity_m_s"]
            / (s["radius_m"] * x))


def chung_ooi_suite() -> Suite:
    """Tests 1–8 of Chung & Ooi (2011), each on both of its materials (module docstring;
    the tests' numbers: :mod:`workbench.cases.published`)."""
    both = (0, 1)
    test1 = [_setup(1, k) for k in both]
    test2 = [_setup(2, k) for k in both]
    test3 = [_setup(3, k, restitution=e) for k in both for e in TEST3_RESTITUTIONS]
    test4 = [_setup(4, k, normal_velocity_m_s=TEST4_SPEED_M_S * math.cos(math.radians(a)),
                    tangential_velocity_m_s=TEST4_SPEED_M_S * math.sin(math.radians(a)))
             for k in both for a in TEST4_ANGLES_DEG]
    v_n5 = CHUNG_OOI_SETUPS[5]["normal_velocity_m_s"]
    test5 = [_setup(5, k, tangential_velocity_m_s=psi * CHUNG_OOI_SETUPS[5]["friction"] * v_n5)
             for k in both for psi in TEST5_PSI]
    test6 = [_setup(6, k, angular_velocity_rad_s=_spin(6, x)) for k in both for x in TEST6_X]
    test7 = [_setup(7, k, angular_velocity_rad_s=w, partner_angular_velocity_rad_s=-w)
             for k in both for w in TEST7_SPINS]
    test8 = [_setup(8, k, angular_velocity_rad_s=_spin(8, x)) for k in both for x in TEST6_X]
    return [("elastic_impact", test1 + test2), ("restitution_drop", test3),
            ("oblique_impact", test4 + test5 + test6 + test7 + test8)]


def pitfalls_suite() -> Suite:
    """Every case's pitfalls (``Case.pitfalls``), each as its faithful and its naive variant
    side by side; a variant two pitfalls share runs once."""
    suite = []
    for case in all_cases():
        variants: list[dict[str, Any]] = []
        seen: set[str] = set()
        for pitfall in case.pitfalls:
            for overrides in case.pitfall_variants(pitfall):
                label = case.variant(case.resolve(overrides))
                if label not in seen:
                    seen.add(label)
                    variants.append(dict(overrides))
        if variants:
            suite.append((case.name, variants))
    return suite


SUITES: dict[str, Callable[[], Suite]] = {"default": default_suite, "chung-ooi": chung_ooi_suite,
                                          "pitfalls": pitfalls_suite}


def named_suite(name: str) -> Suite:
    """The suite called ``name`` (InputError naming ``--suite`` and the known names)."""
    if name not in SUITES:
        raise InputError("--suite", name, f"one of {', '.join(SUITES)}")
    return SUITES[name]()
