"""``workbench explain`` teaches (issue 13, item 3): the equivalent quantities each engine's input
implies for the case's first contact equal the scenario's (the agreement claim), a naive
translation shows where they do not, the e handed to a standard-law engine is explained, and a
time step above dt_crit is explained with a warning instead of refused.

Plans only (no engine runs), on the engines installed here: a missing one fails, it is not
skipped, since the agreement is the claim under test.
"""

from __future__ import annotations

import math
import re

import pytest

from comparisons.checks import relative_difference
from own_solver.normal import hertz_tangent_stiffness
from workbench import cli, damping
from workbench.cases import get_case
from workbench.cases.base import contact_constants
from workbench.engines import ENGINE_NAMES, get_engine
from workbench.engines.yade import WALL_RADIUS_FACTOR
from workbench.equivalents import (
    AGREEMENT_RTOL,
    E_STAR,
    G_STAR,
    M_STAR,
    R_STAR,
    STIFFNESS,
    ZETA,
    Contact,
    disagrees,
    scenario_equivalents,
)
from workbench.errors import InputError
from workbench.explain import Column, table_lines

#: the quantities whose agreement is the claim (G* and c_n follow from them)
CLAIMED = (E_STAR, R_STAR, M_STAR, STIFFNESS, ZETA)
VARIANTS = {
    "elastic_impact sphere_wall": ("elastic_impact", {"geometry": "sphere_wall"}),
    "restitution_drop default": ("restitution_drop", {}),
}


@pytest.fixture(scope="module")
def engines():
    """Every built-in engine; each must be available here."""
    found = {name: get_engine(name) for name in ENGINE_NAMES}
    missing = {n: e.availability().reason for n, e in found.items() if not e.available()}
    assert not missing, f"engines missing on this machine: {missing}"
    return found


def _scenario(case_name: str, sets: dict[str, str]):
    case = get_case(case_name)
    params = case.resolve(sets)
    scenario = case.build(params)
    focus = case.focus(scenario, params)
    return case, params, scenario, Contact(focus.sphere_id, focus.wall_id, focus.partner_id)


def _equivalents(engine, scenario, contact):
    return engine.contact_equivalents(engine.plan(scenario), contact)


def _explain(argv, capsys) -> tuple[int, str]:
    rc = cli.main(["explain", *argv])
    return rc, capsys.readouterr().out


def _flat(text: str) -> str:
    """The text with its wrapping undone (runs of whitespace as one space)."""
    return re.sub(r"\s+", " ", text)


@pytest.mark.parametrize("variant", VARIANTS)
def test_the_scenario_column_is_the_case_physics(variant):
    """The scenario's column is the case's own contact constants (cases.base.contact_constants,
    which its theory uses), the tangent stiffness at the δ_max it expects and the ζ of its
    damping law."""
    case_name, sets = VARIANTS[variant]
    _, params, scenario, contact = _scenario(case_name, sets)
    values = scenario_equivalents(scenario, contact).values
    c = contact_constants(params, "sphere_wall" if contact.with_wall else "sphere_sphere")
    for key, expected in ((E_STAR, c.e_star), (G_STAR, c.g_star), (R_STAR, c.r_star),
                          (M_STAR, c.m_star)):
        assert values[key] == pytest.approx(expected, rel=1e-12), key
    assert values[STIFFNESS] == pytest.approx(float(hertz_tangent_stiffness(
        c.e_star, c.r_star, scenario.max_overlap_m)), rel=1e-12)
    assert values[ZETA] == damping.damping_ratio(params["restitution"], params["damping_law"])


@pytest.mark.parametrize("variant", VARIANTS)
def test_every_engine_input_implies_the_scenario_contact(engines, variant):
    """Each engine's documented rules, applied to what its plan hands it, give the scenario's
    E*, R*, m*, S_n and ζ to AGREEMENT_RTOL; YADE's hertzian Wall has a radius of 1e8 R, so
    its R* (and S_n ∝ √R*) sits exactly that factor below, inside the tolerance and stated."""
    case_name, sets = VARIANTS[variant]
    _, _, scenario, contact = _scenario(case_name, sets)
    reference = scenario_equivalents(scenario, contact).values
    for name, engine in engines.items():
        values = _equivalents(engine, scenario, contact).values
        assert set(CLAIMED) <= set(values), name
        for key in CLAIMED:
            if name == "yade" and contact.with_wall and key in (R_STAR, STIFFNESS):
                factor = WALL_RADIUS_FACTOR / (WALL_RADIUS_FACTOR + 1.0)
                expected = reference[key] * (factor if key == R_STAR else math.sqrt(factor))
                assert values[key] == pytest.approx(expected, rel=1e-14), (name, key)
                assert not disagrees(values[key], reference[key])  # 1e-8: not flagged
                continue
            assert abs(relative_difference(values[key], reference[key])) <= AGREEMENT_RTOL, \
                (name, key, values[key], reference[key])


def test_a_naive_translation_shows_half_the_rigid_wall_modulus_and_yades_default_wall(engines):
    """translation=naive: LIGGGHTS and LAMMPS give the wall the sphere's own material, so their
    E* is half the rigid wall's; YADE's default Wall takes the sphere's radius, R* = R/2."""
    _, params, scenario, contact = _scenario(
        "elastic_impact", {"geometry": "sphere_wall", "translation": "naive"})
    rigid = scenario_equivalents(scenario, contact).values
    for name in ("liggghts", "lammps"):
        e_star = _equivalents(engines[name], scenario, contact).values[E_STAR]
        assert e_star == pytest.approx(rigid[E_STAR] / 2.0, rel=AGREEMENT_RTOL), name
    r_star = _equivalents(engines["yade"], scenario, contact).values[R_STAR]
    assert r_star == pytest.approx(params["radius_m"] / 2.0, rel=AGREEMENT_RTOL)


def test_explain_flags_the_naive_differences_and_prints_the_naive_note(capsys):
    rc, out = _explain(["elastic_impact", "--set", "geometry=sphere_wall", "--set",
                        "translation=naive"], capsys)
    assert rc == 0
    table = out.split("## What each engine receives")[1].split("## Why")[0]
    header, e_row = table.splitlines()[1], table.splitlines()[2]
    assert e_row.split()[:2] == ["E*", "[Pa]"]
    cells = re.split(r"\s{2,}", e_row.strip())
    columns = re.split(r"\s{2,}", header.strip())
    assert dict(zip(columns, cells, strict=True))["liggghts"].endswith("≠ -50.00%")
    assert "≠" not in dict(zip(columns, cells, strict=True))["scenario"]
    assert "naive translation: the wall is given the sphere's own E and ν" in _flat(out)


def test_the_e_handed_for_a_clamp_corrected_restitution_is_explained(engines, capsys):
    """restitution_drop's default (clamp_corrected e = 0.5): LIGGGHTS is handed the e whose
    standard ζ is ζ*(0.5), and both the scenario's reason and LIGGGHTS's line say so."""
    _, params, scenario, contact = _scenario("restitution_drop", {})
    assert params["restitution"] == 0.5 and params["damping_law"] == "clamp_corrected"
    zeta_star = damping.zeta_clamp_corrected(0.5)
    e_engine = damping.engine_restitution(zeta_star)
    handed = _equivalents(engines["liggghts"], scenario, contact).handed
    assert handed["coefficientRestitution"] == pytest.approx(e_engine, rel=1e-15)
    assert e_engine < 0.5  # a clamped standard-law contact would rebound above 0.5 otherwise
    rc, out = _explain(["restitution_drop"], capsys)
    assert rc == 0
    text = _flat(out)
    assert (f"liggghts is handed coefficientRestitution = {e_engine:.6g} for the requested "
            f"e = 0.5; its standard ln-e law of that e gives ζ = {zeta_star:.6g} — agrees") in text
    assert f"is therefore handed e = {e_engine:.6g}" in text
    assert "damping_law=clamp_corrected" in text


def test_a_step_above_the_critical_one_is_explained_with_a_warning(capsys):
    """dt_fraction=1.5 without force_dt: run refuses it, explain warns and explains the rest."""
    case = get_case("elastic_impact")
    with pytest.raises(InputError, match="force_dt=true"):
        case.build(case.resolve({"dt_fraction": "1.5"}))
    rc, out = _explain(["elastic_impact", "--set", "dt_fraction=1.5"], capsys)
    assert rc == 0
    warning = next(line.strip() for line in out.splitlines() if "warning:" in line)
    dt, crit = (float(x) for x in re.findall(r"= ([0-9.e+-]+) s", warning))
    assert dt / crit == pytest.approx(1.5, rel=1e-5)
    assert "1.5 × dt_crit" in warning and "refuses it unless force_dt=true" in warning
    assert "## What each engine receives" in out and "## Why they agree" in out


def test_native_parameters_are_counted_by_default_and_listed_with_native(engines, capsys):
    _, out = _explain(["restitution_drop"], capsys)
    _, full = _explain(["restitution_drop", "--native"], capsys)
    _, _, scenario, _ = _scenario("restitution_drop", {})
    native = engines["liggghts"].native_parameters(scenario)
    assert f"liggghts {engines['liggghts'].version()}: {len(native)} parameters" in out
    assert "coefficientRestitution = " not in out.split("## Native")[1]
    assert f"coefficientRestitution = {native['coefficientRestitution']}" in full


def test_a_cell_is_flagged_only_beyond_the_agreement_tolerance():
    """The table marks a cell ≠ with its relative difference only beyond AGREEMENT_RTOL."""
    _, _, scenario, contact = _scenario("restitution_drop", {})
    reference = scenario_equivalents(scenario, contact)
    near = {k: v * (1.0 + 0.5 * AGREEMENT_RTOL) for k, v in reference.values.items()}
    far = {k: v * (1.0 + 4.0 * AGREEMENT_RTOL) for k, v in reference.values.items()}
    lines = table_lines([Column("scenario", reference),
                         Column("near", type(reference)(near)),
                         Column("far", type(reference)(far))], hooke=False)
    e_row = next(line for line in lines if line.strip().startswith("E*"))
    assert e_row.count("≠") == 1 and e_row.rstrip().endswith("≠ +4.0e-06")
