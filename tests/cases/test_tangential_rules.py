"""The tangential history and rule parameters: each history's closed form, each Coulomb-cap
rule, the inputs no engine's code has, how each adapter maps them, and own_solver emulating
each engine's rule against that real engine in the stick regime of Chung & Ooi Tests 4 and 6
(docs/engines.md#tangential-rules)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from case_runs import run_case

from comparisons.published import normalised_l1_error
from own_solver import tangential as tr
from workbench.cases import get_case
from workbench.cases.published import (
    TEST4_ANGLE_MATCH_DEG,
    TEST4_ANGLES_DEG,
    TEST4_SPEED_M_S,
    chung_ooi_test4,
)
from workbench.engines import get_engine
from workbench.engines.base import Unsupported
from workbench.engines.lammps import LammpsEngine
from workbench.engines.liggghts import LiggghtsEngine
from workbench.engines.own import OwnEngine
from workbench.engines.yade import YadeEngine
from workbench.errors import InputError

CASE = get_case("oblique_impact")


# --- the histories and the caps, elementwise -------------------------------------------------
def _load(history, stiffnesses, increments):
    """A spring carried through stiffnesses k_1..k_n, loaded by one increment each."""
    grow, shrink = tr.history_powers(history)
    force, k_old = (0.0, 0.0, 0.0), 0.0
    for k, ds in zip(stiffnesses, increments, strict=True):
        force, _ = tr.rescale_spring(force, k_old, k, grow, shrink)
        force = (force[0] - k * ds, force[1], force[2])
        k_old = k
    return force[0]


K = [1.0, 2.0, 4.0, 3.0, 1.5]
DS = [1e-3, 2e-3, -5e-4, 1e-3, 2e-4]


def test_a_displacement_spring_is_the_current_stiffness_times_the_summed_displacement():
    assert _load("displacement", K, DS) == pytest.approx(-K[-1] * sum(DS), rel=1e-12)


def test_a_force_spring_sums_each_increment_at_its_own_stiffness():
    assert _load("force", K, DS) == pytest.approx(-sum(k * d for k, d in zip(K, DS,
                                                                              strict=True)),
                                                  rel=1e-12)


def test_the_rescaled_histories_shrink_with_the_contact_on_unloading_only():
    # force_rescaled: f scaled by k/k_old whenever k falls; displacement_rescaled: ξ too
    f = 0.0
    for k_old, k, ds in zip([0.0, *K[:-1]], K, DS, strict=True):
        f = f * (k / k_old if 0 < k < k_old else 1.0) - k * ds
    assert _load("force_rescaled", K, DS) == pytest.approx(f, rel=1e-12)
    xi = 0.0
    for k_old, k, ds in zip([0.0, *K[:-1]], K, DS, strict=True):
        xi = xi * (k / k_old if 0 < k < k_old else 1.0) + ds
    assert _load("displacement_rescaled", K, DS) == pytest.approx(-K[-1] * xi, rel=1e-12)


SPRING, INCREMENT, DASHPOT = (0.8, 0.0, 0.0), (-0.5, 0.0, 0.0), (0.6, 0.0, 0.0)


def test_the_own_cap_scales_spring_and_dashpot_together():
    force, spring, share, slipping, _ = tr.coulomb_spring(SPRING, 1.0, INCREMENT, DASHPOT, 1.0,
                                                          tr.CAP_TOGETHER)
    assert slipping and force[0] == pytest.approx(1.0)
    assert spring[0] / share[0] == pytest.approx(1.3 / 0.6)


def test_the_liggghts_and_yade_cap_sees_the_spring_alone_and_drops_the_dashpot_in_slip():
    force, spring, share, slipping, _ = tr.coulomb_spring(SPRING, 1.0, INCREMENT, DASHPOT, 1.0,
                                                          tr.CAP_SPRING)
    assert slipping and force[0] == spring[0] == pytest.approx(1.0) and share[0] == 0.0
    # sticking, the dashpot is added on top and the total is not capped again
    force, spring, share, slipping, _ = tr.coulomb_spring(SPRING, 1.0, (-0.1, 0, 0), DASHPOT,
                                                          1.0, tr.CAP_SPRING)
    assert not slipping and force[0] == pytest.approx(1.5) and spring[0] == pytest.approx(0.9)


def test_the_lammps_cap_scales_the_total_and_resets_the_spring_to_cap_minus_dashpot():
    force, spring, share, slipping, _ = tr.coulomb_spring(SPRING, 1.0, INCREMENT, DASHPOT, 1.0,
                                                          tr.CAP_TOTAL)
    assert slipping and force[0] == pytest.approx(1.0) and share[0] == 0.6
    assert spring[0] == pytest.approx(0.4)


def test_each_frame_update_keeps_the_spring_in_the_plane_as_its_engine_does():
    old, new = (0.0, 0.0, 1.0), (math.sin(0.1), 0.0, math.cos(0.1))
    stored = (1.0, 0.0, 0.0)
    projected = tr.carry_frame(stored, old, new, 0.0, tr.FRAME_PROJECT)
    kept = tr.carry_frame(stored, old, new, 0.0, tr.FRAME_PROJECT_KEEP_LENGTH)
    rotated = tr.carry_frame(stored, old, new, 0.0, tr.FRAME_ROTATE)
    small = tr.carry_frame(stored, old, new, 0.0, tr.FRAME_SMALL_ANGLE)
    for v in (projected, kept, rotated):
        assert np.dot(v, new) == pytest.approx(0.0, abs=1e-15)
    assert np.linalg.norm(projected) == pytest.approx(math.cos(0.1), rel=1e-12)
    assert np.linalg.norm(kept) == pytest.approx(1.0, rel=1e-12)
    assert np.linalg.norm(rotated) == pytest.approx(1.0, rel=1e-12)
    # YADE's first-order turn: right to first order, off the plane at second order
    assert np.allclose(small, rotated, atol=0.01) and abs(np.dot(small, new)) > 1e-4


def test_each_lever_rule_takes_its_engines_levers():
    r, p, d = 1.0, 2.0, 0.01
    middle = (r - d / 2, p - d / 2, r - d / 2, p - d / 2)
    assert tr.contact_levers(tr.LEVERS_MIDDLE, r, p, d) == middle
    assert tr.contact_levers(tr.LEVERS_FULL_RADIUS, r, 0.0, d) == (r, 0.0, r, 0.0)
    assert tr.contact_levers(tr.LEVERS_FULL_RADIUS_PLANE, r, 0.0, d) == (r, 0.0, r - d, 0.0)
    assert tr.contact_levers(tr.LEVERS_FULL_RADIUS_PLANE, r, p, d) == (r, p, r - d / 2,
                                                                       p - d / 2)


# --- inputs and adapters -----------------------------------------------------------------------
def test_a_rule_or_history_no_engine_has_is_refused_naming_the_field():
    with pytest.raises(InputError) as info:
        CASE.resolve({"tangential_rule": "pfc"})
    assert info.value.field == "tangential_rule" and "lammps" in str(info.value)
    with pytest.raises(InputError) as info:
        get_case("friction_slope").resolve({"normal_model": "hooke",
                                            "normal_stiffness_N_m": "1e5",
                                            "tangential_history": "force_rescaled"})
    assert info.value.field == "tangential_history"


def _scenario(**overrides):
    return CASE.build(CASE.resolve({k: str(v) for k, v in overrides.items()}))


@pytest.mark.parametrize(("history", "word"), [
    ("native", "tangential mindlin NULL"), ("displacement", "tangential mindlin NULL"),
    ("force", "tangential mindlin/force NULL"),
    ("displacement_rescaled", "tangential mindlin_rescale NULL"),
    ("force_rescaled", "tangential mindlin_rescale/force NULL")])
def test_lammps_renders_each_history_as_its_mindlin_variant(history, word):
    engine = LammpsEngine()
    plan = engine.plan(_scenario(tangential_history=history))
    text = engine.render_plan(plan).files["in.lammps"]
    assert word in text


@pytest.mark.parametrize(("engine", "overrides", "words"), [
    (LiggghtsEngine, {"tangential_history": "force"}, "only as displacement"),
    (OwnEngine, {"tangential_rule": "liggghts", "tangential_history": "force"},
     "LIGGGHTS keeps the tangential spring only as displacement"),
    (YadeEngine, {"tangential_history": "displacement"}, "only as force"),
    (LammpsEngine, {"tangential_rule": "yade"}, "only own_solver emulates"),
    (YadeEngine, {"tangential_rule": "liggghts"}, "only own_solver emulates")])
def test_an_engine_refuses_a_rule_it_does_not_run_with_the_reason(engine, overrides, words):
    with pytest.raises(Unsupported, match=words):
        engine().plan(_scenario(**overrides))


@pytest.mark.parametrize(("engine", "overrides", "rule", "history"), [
    (OwnEngine, {}, tr.DEFAULT_RULE, "displacement"),
    (OwnEngine, {"tangential_rule": "lammps", "tangential_history": "force"},
     LammpsEngine.tangential_rule, "force"),
    (LiggghtsEngine, {}, LiggghtsEngine.tangential_rule, "displacement"),
    (LammpsEngine, {"tangential_history": "displacement_rescaled"},
     LammpsEngine.tangential_rule, "displacement_rescaled"),
    (YadeEngine, {}, YadeEngine.tangential_rule, "force")])
def test_every_engine_names_the_rule_it_runs_in_the_same_native_parameters(
        engine, overrides, rule, history):
    """The five RULE_PARAMETERS, in own_solver's terms, are what the cross-engine checks of a
    rule-dependent observable compare (comparisons.pairwise.rule_difference)."""
    native = engine().plan(_scenario(**overrides)).native
    assert {k: native[k] for k in tr.RULE_PARAMETERS} == dict(
        tangential_history=history, tangential_cap=rule.cap, tangential_frame=rule.frame,
        tangential_levers=rule.levers, friction_limit=rule.limit)


# --- own_solver's emulations against the real engines ------------------------------------------
def _test4(angle_deg):
    a = math.radians(angle_deg)
    return {"normal_velocity_m_s": repr(round(TEST4_SPEED_M_S * math.cos(a), 6)),
            "tangential_velocity_m_s": repr(round(TEST4_SPEED_M_S * math.sin(a), 6))}


#: Chung & Ooi Test 6: Al alloy sphere R = 0.1 m at 0.2 m/s with pure spin on a rigid wall,
#: μ = 0.4, e = 0.5; ω₀ = 1 rad/s is X = 3.5 μ (1+e) v_n/(R ω₀) = 4.2, the stick regime
TEST6 = {"radius_m": "0.1", "density_kg_m3": "2700", "youngs_modulus_Pa": "7e10",
         "poisson_ratio": "0.33", "wall_poisson_ratio": "0.33", "friction": "0.4",
         "restitution": "0.5", "normal_velocity_m_s": "0.2", "tangential_velocity_m_s": "0",
         "angular_velocity_rad_s": "1.0"}
#: the observables of a stick-regime rebound the rule decides (Test 6 starts with v_t = 0: v_t′)
STICK = {"test4": ("tangential_restitution", "rebound_angular_velocity_rad_s"),
         "test6": ("rebound_tangential_velocity_m_s", "rebound_angular_velocity_rad_s")}


def _emulation_runs(cli, tmp_path, engine, histories, setting):
    sets = [a for k, v in setting.items() for a in ("--set", f"{k}={v}")]
    proc = cli("run", "oblique_impact", "--engine", "own", "--engine", engine, *sets,
               "--set", f"tangential_rule={engine}", "--sweep",
               "tangential_history=" + ",".join(histories), "--out", str(tmp_path), timeout=900)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    runs = json.loads((tmp_path / "summary.json").read_text())["runs"]
    assert len(runs) == 2 * len(histories) and all(r["status"] == "ok" for r in runs)
    return runs


@pytest.mark.engine
@pytest.mark.parametrize("engine", ["liggghts", "lammps", "yade"])
@pytest.mark.parametrize("setting", ["test4 5deg", "test4 10deg", "test6"])
def test_own_with_an_engines_rule_rebounds_as_that_engine_in_the_stick_regime(
        cli, tmp_path, engine, setting, measured):
    """own_solver with ``tangential_rule=ENGINE`` and each history that engine offers: e_t (v_t′
    for Test 6) and ω′ within 0.5 % of the real engine, where the rules differ by up to 2.8× in
    ω′ at 5° (16.9 rad/s under LIGGGHTS's, 47.1 under LAMMPS's mindlin_rescale/force)."""
    test = setting.split()[0]
    overrides = TEST6 if test == "test6" else _test4(float(setting.split()[1][:-3]))
    histories = get_engine(engine).tangential_rule.histories
    runs = _emulation_runs(cli, tmp_path, engine, histories, overrides)
    for history in histories:
        pair = {r["engine"]: r["observables"] for r in runs
                if r["params"]["tangential_history"] == history}
        for name in STICK[test]:
            mine, theirs = pair["own"][name], pair[engine][name]
            measured(f"{engine} {history} {setting}: {name}", mine, theirs)
            assert mine == pytest.approx(theirs, rel=0.005), (history, name)


#: a damped impact in gross sliding (sliding ratio 1.5): the friction impulse is μ J_n exactly
#: under own's rule; the engines' caps let the dashpot add to it or take from it
DAMPED_SLIDING = {"restitution": "0.71", "friction": "0.3", "normal_velocity_m_s": "1.5",
                  "tangential_velocity_m_s": "4.0"}


def _impulse_ratio(run):
    """J_t/(μ J_n) of a run: the tangential impulse over μ times the normal one it measured."""
    o, p = run["observables"], run["params"]
    return ((p["tangential_velocity_m_s"] - o["rebound_tangential_velocity_m_s"])
            / (p["friction"] * (1 + o["normal_restitution"]) * p["normal_velocity_m_s"]))


@pytest.mark.engine
@pytest.mark.parametrize("engine", ["liggghts", "lammps", "yade"])
def test_each_engines_cap_explains_its_friction_impulse_in_damped_sliding(cli, tmp_path, engine,
                                                                         measured):
    """At e = 0.71 the engine's J_t/(μ J_n) is off 1 by more than 2 % (the dashpot added on top
    of a sticking spring, or subtracted from the cap), own's rule gives 1, and own with the
    engine's rule gives the engine's ratio and rebound within 0.5 %."""
    sets = [a for k, v in DAMPED_SLIDING.items() for a in ("--set", f"{k}={v}")]
    proc = cli("run", "oblique_impact", "--engine", "own", "--engine", engine, *sets, "--sweep",
               f"tangential_rule=native,{engine}", "--out", str(tmp_path), timeout=900)
    assert proc.returncode == 1, proc.stdout[-3000:] + proc.stderr[-2000:]  # the engine fails
    runs = json.loads((tmp_path / "summary.json").read_text())["runs"]
    by = {(r["engine"], r["params"]["tangential_rule"]): r for r in runs}
    assert len(by) == 4 and all(r["status"] == "ok" for r in runs)
    own = _impulse_ratio(by["own", "native"])
    theirs = _impulse_ratio(by[engine, engine])
    emulated = _impulse_ratio(by["own", engine])
    measured(f"{engine}: J_t/(mu J_n) of own with its rule", emulated, theirs)
    assert own == pytest.approx(1.0, abs=1e-3)
    assert abs(theirs - 1.0) > 0.02
    assert emulated == pytest.approx(theirs, rel=1e-3)
    for name in ("tangential_restitution", "rebound_angular_velocity_rad_s"):
        assert (by["own", engine]["observables"][name]
                == pytest.approx(by[engine, engine]["observables"][name], rel=0.005)), name


def test_owns_default_rule_meets_the_published_test4_curves(tmp_path, measured):
    """own_solver's default (displacement history, own's cap) over the 13 angles of the
    published Test 4 curves: the normalised L1 error of e_t, ω′ and the rebound angle within the
    tolerances the source (Kratos's digitisation) uses, and e_t and ω′ within 2 %."""
    engine = OwnEngine()
    curves = chung_ooi_test4()
    values = {name: [] for name in curves}
    for angle in TEST4_ANGLES_DEG:
        r = run_case(engine, tmp_path, "oblique_impact", _test4(angle), f"test4_{angle}")
        assert (r.params["tangential_history"], r.params["tangential_rule"]) == ("native",) * 2
        for name in curves:
            values[name].append(r.observed[name])
    for name, curve in curves.items():
        error = normalised_l1_error(curve.x, curve.y, TEST4_ANGLES_DEG, values[name],
                                    TEST4_ANGLE_MATCH_DEG)
        measured(f"Test 4 {name}: normalised L1 error", error, 0.0)
        assert error < curve.tolerance, name
        if name != "rebound_angle_deg":
            assert error < 0.02, name
