"""Check rows: verdict logic, reasons, strict JSON, and the case-level check table."""

from __future__ import annotations

import json
import math

import pytest

from comparisons.checks import (
    CHECK_FIELDS,
    Check,
    Reference,
    Tolerance,
    compare,
    error_check,
    error_checks,
    make_check,
    unsupported_checks,
)
from workbench.cases import get_case

REL = Tolerance(0.01)
ABS = Tolerance(1e-3, "abs")


def test_within_a_relative_tolerance_passes_and_outside_fails_with_the_error():
    assert compare(1.005, Reference(1.0), REL)[2:] == ("pass", "")
    abs_e, rel_e, verdict, reason = compare(1.02, Reference(1.0), REL)
    assert verdict == "fail" and abs_e == pytest.approx(0.02) and rel_e == pytest.approx(0.02)
    assert "0.02" in reason and "0.01" in reason


def test_the_tolerance_boundary_passes():
    assert compare(1.25, Reference(1.0), Tolerance(0.25))[2] == "pass"


def test_absolute_tolerance_for_a_zero_reference():
    abs_e, rel_e, verdict, _ = compare(5e-4, Reference(0.0), ABS)
    assert verdict == "pass" and math.isinf(rel_e)
    assert compare(2e-3, Reference(0.0), ABS)[2] == "fail"
    assert compare(0.0, Reference(0.0), ABS)[1] == 0.0


def test_an_out_of_validity_reference_is_not_comparable_with_its_reason():
    _, _, verdict, reason = compare(1.0, Reference(1.0, valid=False, reason="g t_c/v = 0.1"),
                                    REL)
    assert verdict == "not-comparable" and reason == "g t_c/v = 0.1"
    assert compare(1.0, Reference(math.nan), REL)[2] == "not-comparable"


def test_a_nan_value_fails_as_not_measured():
    _, _, verdict, reason = compare(math.nan, Reference(1.0), REL)
    assert verdict == "fail" and reason.startswith("not measured")
    row = make_check(case="c", variant="v", engine="e", observable="o", value=None,
                     reference=Reference(1.0), tolerance=REL,
                     not_measured_reason="no bond broke")
    assert row.verdict == "fail" and row.reason == "not measured: no bond broke"


def test_an_engine_model_difference_turns_pass_or_fail_into_not_comparable():
    row = make_check(case="c", variant="v", engine="yade", observable="o", value=3.0,
                     reference=Reference(1.0), tolerance=REL,
                     not_comparable_reason="bonds do not break in bending")
    assert row.verdict == "not-comparable" and row.reason == "bonds do not break in bending"
    assert row.rel_error == pytest.approx(2.0)  # the numbers are still reported


def test_every_verdict_but_pass_needs_a_reason():
    with pytest.raises(ValueError):
        Check("c", "v", "e", "o", 1.0, 1.0, "theory", 0.0, 0.0, 0.01, "rel", "fail", "")
    with pytest.raises(ValueError):
        Check("c", "v", "e", "o", 1.0, 1.0, "theory", 0.0, 0.0, 0.01, "rel", "maybe", "x")


def test_to_dict_has_exactly_the_design_fields_and_is_strict_json():
    row = make_check(case="c", variant="v", engine="e", observable="o", value=math.inf,
                     reference=Reference(0.0), tolerance=ABS)
    d = row.to_dict()
    assert tuple(d) == CHECK_FIELDS
    text = json.dumps(d, allow_nan=False)
    assert json.loads(text)["value"] is None and json.loads(text)["rel_error"] is None


def test_unsupported_and_error_rows_carry_the_reason_for_every_observable():
    rows = unsupported_checks(case="c", variant="v", engine="liggghts", observables=["a", "b"],
                              reason="no breakable bonds in LIGGGHTS-PUBLIC",
                              references={"a": Reference(2.0)}, tolerances={"a": REL})
    assert [r.verdict for r in rows] == ["unsupported"] * 2
    assert rows[0].reference == 2.0 and rows[0].tolerance == 0.01 and rows[1].reference is None
    rows = error_checks(case="c", variant="v", engine="lammps", observables=["a"],
                        reason="timeout after 600 s")
    assert rows[0].verdict == "error" and rows[0].reason == "timeout after 600 s"
    assert error_check(case="c", variant="v", engine="e", observable="a",
                       reason="x").to_dict()["value"] is None


def test_a_case_reports_a_missing_observable_as_an_error_row():
    case = get_case("restitution_drop")
    rows = case.checks({}, {"contact_time_s": case.theory({})["contact_time_s"].value}, "own")
    by = {r.observable: r for r in rows}
    assert by["restitution_measured"].verdict == "error"
    assert by["contact_time_s"].verdict == "pass"
    assert all(r.case == "restitution_drop" and r.variant == "default" for r in rows)


def test_case_checks_use_the_variant_name_and_the_case_tolerances():
    case = get_case("elastic_impact")
    p = case.resolve({"velocity_m_s": "5"})
    refs = case.theory(p)
    values = {k: r.value * 1.004 for k, r in refs.items()}
    by = {r.observable: r for r in case.checks(p, values, "lammps")}
    assert by["contact_time_s"].variant == "velocity_m_s=5.0"
    assert by["contact_time_s"].verdict == "pass"  # 1 %
    assert by["max_overlap_m"].verdict == "pass"  # 0.5 %
    assert by["rebound_ratio"].verdict == "fail"  # 0.1 %
    assert by["rebound_ratio"].tolerance == 0.001 and by["rebound_ratio"].tolerance_kind == "rel"


def test_a_drop_without_rebound_gives_not_comparable_rows_saying_why():
    case = get_case("restitution_drop")
    p = case.resolve({"velocity_m_s": "0.001", "drop_height_m": "0", "youngs_modulus_Pa": "1e7"})
    rows = case.checks(p, {"restitution_measured": 0.4, "contact_time_s": 1.0}, "own")
    assert all(r.verdict == "not-comparable" and "stays on the wall" in r.reason for r in rows)


def test_an_informative_reference_outside_its_tolerance_is_not_comparable_never_fail():
    case = get_case("bonded_beam_break")
    p = case.resolve({"n_spheres": "3"})
    exact = case.theory(p)["tip_deflection_m"].value
    rows = [r for r in case.checks(p, {"tip_deflection_m": exact}, "own")
            if r.reference_kind == "theory:euler-bernoulli"]
    (eb,) = rows
    assert eb.rel_error > eb.tolerance  # 1 + 0.219/N² is 2.4 % off at N = 2 bonds
    assert eb.verdict == "not-comparable" and "informative" in eb.reason
