"""``oblique_impact``: a sphere strikes a wall (or its mirror image) obliquely, with or without
spin; its rebound against the rigid-body impulse solution where the contact slides throughout.

Geometry ``sphere_wall``: the wall is the plane z = 0 with normal +z; sphere 1 approaches it at
``normal_velocity_m_s`` with centre velocity ``tangential_velocity_m_s`` along +x and spin
``angular_velocity_rad_s`` about +y, so its contact point moves at v_c = v_t − R ω.
``sphere_sphere``: the partner is the point reflection of sphere 1 through the contact point
(velocity negated, the same spin), so the contact point is at rest and each sphere meets the
same impulses as on a wall (R* = R/2 and m* = m/2 set the contact time only). The pair starts
offset along x so that its line of centres is vertical at the centroid of the normal force
(e t_c/(1+e) after the first touch; the point of reflection is the contact point then).

Defaults: Chung & Ooi (2011) Test 4 — alumina (E = 3.8e11 Pa, ν = 0.23, ρ = 4000 kg/m³,
R = 2.5 mm, μ = 0.092, e = 0.98) on a rigid wall at 3.9 m/s — at 45° incidence, which slides
throughout (sliding ratio 1.57). The time step is t_c/200 (or finer, as the damping needs), the
run 1.3 t_c.

References (docs/theory.md#oblique-impact-in-gross-sliding): while the contact point slides
for the whole contact (|v_c| ≥ 3.5 μ (1 + e) v_n) the impulse solution of
:func:`sliding_impact` for the tangential observables, with e the normal restitution the
damping law gives (:func:`base.expected_restitution`); outside that regime the tangential
references are not comparable (the rebound depends on each engine's tangential rule; their
kind ``theory:rule`` compares runs that name the same rule in their native parameters, and
between runs of different rules the reason names the parts that differ:
comparisons.pairwise.rule_difference). The normal restitution and the contact time are
those of the damped normal impact at v_n, in either regime.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from comparisons import observables as obs
from comparisons.checks import Reference
from comparisons.declarations import (
    SCORE_VARIANT_PREFIX,
    Curve,
    FigureDeclaration,
    FigureScore,
    Notes,
)
from comparisons.pairwise import PUBLISHED_PREFIX, RULE_KIND
from own_solver.materials import sphere_inertia
from own_solver.tangential import DEFAULT_RULE

from ..engines import ENGINE_NAMES, get_engine
from ..errors import InputError
from ..scenario import Material, Scenario, Sphere, Wall
from ..trajectory import Trajectory
from .base import (
    PHYSICAL,
    Case,
    Observable,
    Parameter,
    Tolerance,
    contact_constants,
    contact_law,
    expected_restitution,
    impact_numbers,
    impact_omega,
    impact_references,
    partner_sphere,
    sphere_mass,
    sphere_material,
    wall_material,
)

# the same approach and follow-up as the head-on impacts
from .elastic_impact import POST_CONTACT, PRE_CONTACT, impact_observables, normal_series
from .published import (
    CHUNG_OOI_BLOCKS,
    CHUNG_OOI_KIND,
    CHUNG_OOI_MATERIALS,
    CHUNG_OOI_SCORED_BLOCKS,
    CHUNG_OOI_SETUPS,
    CHUNG_OOI_STICK_REASONS,
    KRATOS_PASS_MARK,
    TEST4_ANGLE_MATCH_DEG,
    TEST4_SPEED_M_S,
    chung_ooi_test4,
    published_blocks,
)

#: Chung & Ooi Test 4's impact speed, here at 45° incidence
TEST4_SPEED = TEST4_SPEED_M_S
DEFAULT_COMPONENT = TEST4_SPEED * math.cos(math.radians(45.0))
#: The teaching sweep: incident angles of Chung & Ooi Test 4 (degrees from the normal) at 3.9 m/s,
#: from the sticking start (5°) through the transition (~32.5°) into gross sliding.
INCIDENT_ANGLES_DEG = (5.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0)
#: A mirrored pair's head-on normal references hold while (v_t t_c)²/(R δ_max) stays below
#: this (their error is about a fifth of it: ``ObliqueImpact.passage``).
MAX_PASSAGE = 0.02
#: judged on the scale of the larger of the rebound value and its change (``tolerance_for``)
CHANGE_SCALED = ("tangential_restitution", "rebound_tangential_velocity_m_s",
                 "rebound_angular_velocity_rad_s")
TANGENTIAL = ("tangential_restitution", "rebound_tangential_velocity_m_s",
              "rebound_angular_velocity_rad_s", "contact_tangential_restitution",
              "rebound_angle_deg")
PARTNER_OPTIONS = ("partner_radius_m", "partner_density_kg_m3", "partner_youngs_modulus_Pa",
                   "partner_poisson_ratio")
#: Chung & Ooi's figures (data/chung_ooi_2011/README.md): test -> the x it plots, and per
#: graph the file, the quantity (an observable, or a normalised one: ``ObliqueImpact._paper_y``),
#: its label and the file's sign against the case's convention. A group of runs is drawn in the
#: paper's axes where it has the test's set-up (published.CHUNG_OOI_SETUPS) on one of its
#: materials (published.CHUNG_OOI_BLOCKS).
PAPER_FIGURES = {
    4: ("incident angle θ (deg)",
        (("benchmark4_graph1.dat", "tangential_restitution", "tangential restitution e_t", 1.0),
         ("benchmark4_graph2.dat", "rebound_angular_velocity_rad_s", "rebound spin ω′ (rad/s)",
          -1.0),
         ("benchmark4_graph3.dat", "rebound_angle_deg", "rebound angle at the contact point "
          "(deg)", 1.0))),
    5: ("ψ₁ = v_t/(μ v_n)",
        (("benchmark5_graph1.dat", "normalised_recoil", "ψ₂ = v_c′/(μ v_n′)", 1.0),
         ("benchmark5_graph2.dat", "normalised_spin", "−R ω′/(μ v_n)", 1.0))),
    6: ("X = 3.5 μ (1+e) v_n/(R ω₀)",
        (("benchmark6_graph1.dat", "contact_tangential_restitution", "β = −v_c′/v_c", 1.0),)),
    8: ("X = 3.5 μ (1+e) v_n/(R ω₀)",
        (("benchmark8_graph1.dat", "contact_tangential_restitution", "β = −v_c′/v_c", 1.0),)),
}
#: the references the lever arm enters (``ObliqueImpact.lever_spread``)
SPIN = ("rebound_angular_velocity_rad_s", "contact_tangential_restitution", "rebound_angle_deg")


# --- the impulse solution, docs/theory.md#oblique-impact-in-gross-sliding -------------------
#: κ = I/(m R²) of a solid sphere (own_solver.materials.sphere_inertia): 2/5.
SOLID_SPHERE_INERTIA = float(sphere_inertia(1.0, 1.0))


@dataclass(frozen=True)
class SlidingImpact:
    """The rebound of a sphere whose contact point slides through the whole impact (centre
    velocity v_t along +x, spin ω about +y, normal speed v_n towards the wall or mirror plane;
    contact point v_c = v_t − R ω)."""

    sliding_ratio: float  # |v_c| / (3.5 μ (1 + e) v_n): gross sliding while ≥ 1
    tangential_velocity_m_s: float  # v_t′
    angular_velocity_rad_s: float  # ω′
    contact_velocity_m_s: float  # v_c′ = v_t′ − R ω′


def sliding_impact(normal_velocity_m_s: float, tangential_velocity_m_s: float,
                   angular_velocity_rad_s: float, radius_m: float, friction: float,
                   restitution: float, contact_velocity_m_s: float | None = None,
                   mass_share: float = 1.0) -> SlidingImpact:
    """The rigid-body impulse solution (Maw, Barber & Fawcett 1976; Wu, Thornton & Li 2009):
    the normal impulse is J_n = m (1 + e) v_n and, while the contact point slides, the
    tangential one is J_t = μ J_n against the slip s = sign(v_c), so

        v_t′ = v_t − s μ (1 + e) v_n,   ω′ = ω + s (μ (1 + e) v_n) / (κ R),  κ = 2/5,

    and v_c′ = v_c − s (1 + 1/κ) μ (1 + e) v_n. The slip never stops (gross sliding) while
    |v_c| ≥ (1 + 1/κ) μ (1 + e) v_n = 3.5 μ (1 + e) v_n, i.e. sliding_ratio ≥ 1 (infinite for
    μ = 0 or v_c = 0, where no tangential impulse arises). The same per
    sphere for two identical spheres mirrored through the contact point (each sees the contact
    point at rest: R* = R/2, m* = m/2 set the contact time, not the impulses). The lever arm is
    R: R − δ/2 lowers the spin-up by the force-weighted mean overlap over 2R, about 0.4 δ_max/R
    (1.0e-3 at the default), inside the tolerances.

    Two unequal spheres (sphere 1 of mass m against a partner of m_p, m* = m m_p/(m + m_p)):
    ``normal_velocity_m_s`` is then the relative normal speed v_n, ``contact_velocity_m_s`` the
    relative slip of the contact point v_c = (v_t − R ω) − (v_t,p + R_p ω_p) and ``mass_share``
    m*/m. J_n = m* (1 + e) v_n; sphere 1's v_t and ω change by the same formulas times m*/m, the
    partner's by m*/m_p, and the slip by (1 + 1/κ) μ (1 + e) v_n, whatever the masses (both
    spheres solid): gross sliding while |v_c| ≥ 3.5 μ (1 + e) v_n. The result's
    ``contact_velocity_m_s`` is the relative slip after the impact."""
    v_c = (tangential_velocity_m_s - radius_m * angular_velocity_rad_s
           if contact_velocity_m_s is None else contact_velocity_m_s)
    step = friction * (1.0 + restitution) * normal_velocity_m_s
    lock = (1.0 + 1.0 / SOLID_SPHERE_INERTIA) * step
    # no friction, or no slip at all (v_c = 0: no tangential force arises): exact as well
    ratio = abs(v_c) / lock if lock > 0.0 and v_c != 0.0 else math.inf
    s = math.copysign(1.0, v_c) if v_c != 0.0 else 0.0
    v_t = tangential_velocity_m_s - s * step * mass_share
    omega = angular_velocity_rad_s + s * step * mass_share / (SOLID_SPHERE_INERTIA * radius_m)
    after = (v_t - radius_m * omega if contact_velocity_m_s is None
             else v_c - s * lock)
    return SlidingImpact(ratio, v_t, omega, after)


def _paper_scores(test: int, k: int, quantity: str, key: str,
                  blocks: Mapping[str, tuple[Any, Any]]) -> tuple[FigureScore, ...]:
    """How the figure of ``quantity`` of Test ``test`` on material ``k`` is scored against the
    published curves (comparisons.published), as Kratos scores it: Test 4 on aluminium oxide
    against the ``_ref`` curve with Kratos's tolerances (the alloy's curve informative, at its
    older 10 % mark); Tests 5, 6 and 8 on their sliding parts against the material's curve at
    10 %, and their stick parts informative (published.CHUNG_OOI_STICK_REASONS)."""
    observable = f"{PUBLISHED_PREFIX}{quantity}"

    def score(suffix, label, curve, tolerance, **kw):
        x, y = curve
        return FigureScore(f"{SCORE_VARIANT_PREFIX}{key}{suffix}", observable, CHUNG_OOI_KIND,
                           f"Chung & Ooi 2011: {label}", x, y, tolerance, **kw)

    if test == 4:
        if k == 0:
            ref = chung_ooi_test4()[quantity]
            return (score("", "Test 4, aluminium oxide (Kratos's _ref curve)",
                          (ref.x, ref.y), ref.tolerance, match=TEST4_ANGLE_MATCH_DEG),)
        # the alloy's curve ("Alloy" in one file, "Al. alloy" in the others)
        name = next((n for n in CHUNG_OOI_BLOCKS[4, 1] if n in blocks), None)
        if name is None:
            return ()
        return (score("", name, blocks[name], KRATOS_PASS_MARK, match=TEST4_ANGLE_MATCH_DEG,
                      informative=True, reason="Kratos scores Test 4 on the aluminium-oxide "
                      "curve only"),)
    sliding, stick = CHUNG_OOI_SCORED_BLOCKS[test, k]
    # the two parts meet at the boundary, which belongs to the sliding part (there the contact
    # point just stops at separation): the stick part ends at the float next to it
    if test == 5:
        # the contact point slides throughout for ψ₁ ≥ 3.5 (1 + e): the ψ₁ = 1 impact's
        # sliding ratio is 1/(3.5 (1 + e))
        boundary = 1.0 / sliding_impact(1.0, 1.0, 0.0, 1.0, 1.0,
                                        CHUNG_OOI_SETUPS[5]["restitution"]).sliding_ratio
        parts = (dict(x_min=boundary), dict(x_max=math.nextafter(boundary, -math.inf)))
        texts = (f"sliding part ψ₁ ≥ {boundary:g}", f"stick part ψ₁ < {boundary:g}")
    else:
        # X ≤ 1: the back-spin is not reversed before the contact ends
        parts = (dict(x_max=1.0), dict(x_min=math.nextafter(1.0, math.inf)))
        texts = ("sliding part X ≤ 1", "stick part X > 1")
    return (score("-sliding", f"{sliding}, {texts[0]}", blocks[sliding], KRATOS_PASS_MARK,
                  **parts[0]),
            score("-stick", f"{stick}, {texts[1]}", blocks[stick], KRATOS_PASS_MARK,
                  **parts[1], informative=True, reason=CHUNG_OOI_STICK_REASONS[test]))


def _component(x: float) -> str:
    return repr(round(x, 12))


class ObliqueImpact(Case):
    name = "oblique_impact"
    order = 50
    description = ("Oblique impact with spin, sphere-wall or sphere-sphere: normal and "
                   "tangential restitution, rebound spin and angle against the impulse solution "
                   "of a contact that slides throughout.")
    common_defaults = {"radius_m": 0.0025, "density_kg_m3": 4000.0, "youngs_modulus_Pa": 3.8e11,
                       "poisson_ratio": 0.23, "wall_poisson_ratio": 0.23, "restitution": 0.98,
                       "friction": 0.092, "gravity_m_s2": 0.0}
    own_parameters = (
        Parameter("geometry", "sphere_wall", "", "sphere_wall: sphere 1 hits the wall z = 0; "
                  "sphere_sphere: its point reflection through the contact point is the partner "
                  "(velocity negated, same spin)", kind="choice",
                  choices=("sphere_wall", "sphere_sphere")),
        Parameter("normal_velocity_m_s", DEFAULT_COMPONENT, "m/s", "approach speed along the "
                  "normal", low=0.0, low_open=True, high=PHYSICAL["speed"]),
        Parameter("tangential_velocity_m_s", DEFAULT_COMPONENT, "m/s", "centre velocity along "
                  "+x", low=-PHYSICAL["speed"], high=PHYSICAL["speed"]),
        Parameter("angular_velocity_rad_s", 0.0, "rad/s", "spin about +y (the contact point "
                  "moves at v_t − R ω)", low=-1e6, high=1e6),
        Parameter("partner_radius_m", None, "m", "sphere_sphere: the partner's radius (auto: "
                  "the sphere's)", low=0.0, low_open=True, high=PHYSICAL["length"],
                  optional=True),
        Parameter("partner_density_kg_m3", None, "kg/m3", "sphere_sphere: the partner's "
                  "density (auto: the sphere's)", low=0.0, low_open=True,
                  high=PHYSICAL["density"], optional=True),
        Parameter("partner_youngs_modulus_Pa", None, "Pa", "sphere_sphere: the partner's "
                  "Young's modulus (auto: the sphere's)", low=0.0, low_open=True,
                  high=PHYSICAL["modulus"], optional=True),
        Parameter("partner_poisson_ratio", None, "1", "sphere_sphere: the partner's Poisson's "
                  "ratio (auto: the sphere's)", low=-1.0, high=0.5, low_open=True,
                  high_open=True, optional=True),
        Parameter("partner_angular_velocity_rad_s", None, "rad/s", "sphere_sphere: the "
                  "partner's spin about +y (auto: sphere 1's, or 0 when held at rest; −ω for "
                  "Chung & Ooi Test 7, where the surfaces roll on each other)", low=-1e6,
                  high=1e6, optional=True),
        Parameter("partner_at_rest", False, "", "sphere_sphere: the partner is held at rest "
                  "(fixed, like a curved wall: Chung & Ooi Test 8) and sphere 1 brings the "
                  "whole approach (else the partner moves as sphere 1's point reflection)",
                  kind="bool"),
    )
    observables = (
        Observable("normal_restitution", "1", "normal speed of sphere 1 relative to the wall "
                   "(or partner) after the contact over that before (free-flight rows)"),
        Observable("tangential_restitution", "1", "v_t′/v_t of the centre (undefined for "
                   "v_t = 0)"),
        Observable("rebound_tangential_velocity_m_s", "m/s", "centre velocity along +x after "
                   "the contact"),
        Observable("rebound_angular_velocity_rad_s", "rad/s", "spin about +y after the "
                   "contact"),
        Observable("contact_tangential_restitution", "1", "β = −v_c′/v_c of the contact point "
                   "(undefined for v_c = 0)"),
        Observable("rebound_angle_deg", "deg", "atan2(v_c′, v_n′) of the contact point after "
                   "the contact"),
        Observable("contact_time_s", "s", "time between the interpolated zero crossings of "
                   "the overlap"),
    )
    tolerances = {"normal_restitution": Tolerance(0.005),
                  "tangential_restitution": Tolerance(0.005),
                  "rebound_tangential_velocity_m_s": Tolerance(0.005),
                  "rebound_angular_velocity_rad_s": Tolerance(0.005),
                  # β passes through 0 where the slip just stops: its error is judged on the
                  # scale of the incoming slip, 0.5 % of |v_c| (|Δv_c′|/|v_c| = |Δβ|)
                  "contact_tangential_restitution": Tolerance(0.005, "abs"),
                  "rebound_angle_deg": Tolerance(0.3, "abs"),
                  "contact_time_s": Tolerance(0.01)}
    not_measured = {
        **{k: "no complete contact in the run" for k in
           ("normal_restitution", "rebound_tangential_velocity_m_s",
            "rebound_angular_velocity_rad_s", "rebound_angle_deg", "contact_time_s")},
        "tangential_restitution": "v_t = 0 (undefined), or no complete contact in the run",
        "contact_tangential_restitution": "v_c = 0 (undefined), or no complete contact in the "
                                          "run",
    }
    @property
    def teaching_variants(self):
        """The mirrored pair, a back-spin, and Test 4 at 5° (stick) with own_solver under each
        engine's tangential rule beside that engine (the engines whose rule is not own's)."""
        stick = {"normal_velocity_m_s": _component(TEST4_SPEED * math.cos(math.radians(5))),
                 "tangential_velocity_m_s": _component(TEST4_SPEED
                                                       * math.sin(math.radians(5)))}
        emulated = [name for name in ENGINE_NAMES
                    if get_engine(name).tangential_rule != DEFAULT_RULE]
        return ({"geometry": "sphere_sphere"}, {"angular_velocity_rad_s": "-1200.0"},
                *({**stick, "tangential_rule": name} for name in emulated))
    notes = Notes(
        physics="A sphere strikes a wall obliquely. Friction acts against the slip of the "
                "contact point v_c = v_t − R ω: it slows the centre and spins the sphere up. If "
                "the slip lasts through the whole contact (gross sliding), rigid-body impulses "
                "give the rebound exactly, whatever the tangential spring; at small incidence "
                "the contact point sticks and the rebound depends on each engine's tangential "
                "rule, so runs are compared with each other only where they run the same rule "
                "(otherwise the reason names the parts of the two rules that differ). The "
                "variants with tangential_rule=ENGINE run own_solver under that engine's rule "
                "(its history, Coulomb cap and lever arms) beside the engine: where they agree, "
                "the rule is what makes that engine differ from the others "
                "(docs/engines.md#tangential-rules).",
        formula="gross sliding while |v_c| ≥ 3.5 μ (1+e) v_n;  v_t′ = v_t − s μ (1+e) v_n,  "
                "ω′ = ω + s 2.5 μ (1+e) v_n / R,  s = sign(v_c)  (Maw, Barber & Fawcett 1976)")

    def teaching_sweeps(self):
        """Chung & Ooi Test 4: 3.9 m/s at incident angles 5°–80° (stick, then sliding)."""
        return [{"normal_velocity_m_s": _component(TEST4_SPEED * math.cos(math.radians(a))),
                 "tangential_velocity_m_s": _component(TEST4_SPEED * math.sin(math.radians(a)))}
                for a in INCIDENT_ANGLES_DEG]

    # --- geometry ------------------------------------------------------------------------
    def validate(self, params):
        if params["geometry"] != "sphere_sphere":
            for name in (*PARTNER_OPTIONS, "partner_angular_velocity_rad_s", "partner_at_rest"):
                if params[name] not in (None, False):
                    raise InputError(name, params[name], "auto (false) unless "
                                     "geometry=sphere_sphere", "a wall has no partner sphere")
        spin = params["partner_angular_velocity_rad_s"]
        if params["partner_at_rest"] and spin not in (None, 0.0):
            raise InputError("partner_angular_velocity_rad_s", spin, "auto or 0 with "
                             "partner_at_rest=true", "a partner held at rest does not spin")

    def _normal_speed(self, p: Mapping[str, Any]) -> float:
        """Relative normal speed at first touch (twice v_n for the mirrored pair)."""
        moving = p["geometry"] == "sphere_sphere" and not p["partner_at_rest"]
        return (2.0 if moving else 1.0) * p["normal_velocity_m_s"]

    def _partner(self, p: Mapping[str, Any]) -> tuple[float, float, float, float]:
        """(R_p, ρ_p, E_p, ν_p) of the partner sphere."""
        return partner_sphere(p) or (p["radius_m"], p["density_kg_m3"], p["youngs_modulus_Pa"],
                                     p["poisson_ratio"])

    def _partner_motion(self, p: Mapping[str, Any]) -> tuple[float, float]:
        """The partner's (v_t, ω) before the impact: at rest, or sphere 1's reflection, its spin
        ``partner_angular_velocity_rad_s`` where that is given."""
        v_t, omega = ((0.0, 0.0) if p["partner_at_rest"]
                      else (-p["tangential_velocity_m_s"], p["angular_velocity_rad_s"]))
        given = p["partner_angular_velocity_rad_s"]
        return v_t, omega if given is None else float(given)

    def time_scale(self, params):
        return impact_numbers(params, params["geometry"],
                              self._normal_speed(params)).contact_time_s

    def impact_omega(self, params):
        return impact_omega(params, params["geometry"], self._normal_speed(params))

    def default_duration(self, params, dt_s):
        return (PRE_CONTACT * 1.1 + 1.0 + POST_CONTACT) * self.time_scale(params)

    def _scenario(self, p, dt_s, duration_s, output_every) -> Scenario:
        r, v_n = p["radius_m"], p["normal_velocity_m_s"]
        v_t, omega = p["tangential_velocity_m_s"], p["angular_velocity_rad_s"]
        t_c = self.time_scale(p)
        gap = v_n * PRE_CONTACT * t_c  # each sphere's gap to the contact plane
        # The pair's line of centres turns as the spheres pass each other (by v_t t / R): they
        # start offset along x so that it is vertical at the centroid of the normal force,
        # ∫F t dt / ∫F dt = e t_c/(1 + e) after the first touch (m δ'' = −F, δ'(0) = v,
        # δ'(t_c) = −e v), where the turn's share of the normal impulse along x cancels.
        shift = 0.0
        if p["geometry"] == "sphere_sphere":
            e = expected_restitution(p)
            shift = v_t * (PRE_CONTACT + e / (1.0 + e)) * t_c
        common = dict(radius_m=r, density_kg_m3=p["density_kg_m3"], material="sphere")
        at_rest = p["partner_at_rest"]
        # (a partner at rest stays at x = 0, where sphere 1 alone closes the offset at v_t)
        first = Sphere(1, (-shift, 0.0, r + gap), velocity_m_s=(v_t, 0.0, -v_n),
                       angular_velocity_rad_s=(0.0, omega, 0.0), **common)
        if p["geometry"] == "sphere_sphere":
            r_p, rho_p, e_p, nu_p = self._partner(p)
            v_tp, omega_p = self._partner_motion(p)
            materials = (sphere_material(p),)
            name = "sphere"
            if (e_p, nu_p) != (p["youngs_modulus_Pa"], p["poisson_ratio"]):
                name = "partner"
                materials += (Material(name, e_p, nu_p),)
            partner = Sphere(2, (0.0 if at_rest else shift, 0.0, -(r_p + (0.0 if at_rest
                                                                           else gap))),
                             velocity_m_s=(v_tp, 0.0, 0.0 if at_rest else v_n),
                             angular_velocity_rad_s=(0.0, omega_p, 0.0), radius_m=r_p,
                             density_kg_m3=rho_p, material=name, fixed=at_rest)
            spheres, walls = (first, partner), ()
        else:
            spheres = (first,)
            walls = (Wall(-1, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "wall"),)
            materials = (sphere_material(p), wall_material(p))
        return Scenario(
            name=self.name, spheres=spheres, materials=materials, contact=contact_law(p),
            dt_s=dt_s, duration_s=duration_s, output_every=output_every, walls=walls,
            gravity_m_s2=(0.0, 0.0, -p["gravity_m_s2"]),
            max_overlap_m=impact_numbers(p, p["geometry"], self._normal_speed(p)).max_overlap_m,
            force_dt=p["force_dt"], translation=p["translation"], labels=(("case", self.name),))

    # --- observables ---------------------------------------------------------------------
    def observe(self, trajectory: Trajectory, scenario: Scenario,
                params: Mapping[str, Any]) -> dict[str, float]:
        nan = math.nan
        series = normal_series(trajectory, scenario)  # the wall's, or the pair's
        normal = impact_observables(trajectory, scenario, series)
        out = dict.fromkeys((o.name for o in self.observables), nan)
        out["normal_restitution"] = normal["rebound_ratio"]
        out["contact_time_s"] = normal["contact_time_s"]
        sphere = scenario.spheres[0]
        rows = trajectory.sphere(sphere.id)
        t0, t1 = obs.contact_interval(series.t_s, series.overlap_m)
        if not (math.isfinite(t0) and math.isfinite(t1)):
            return out

        def at(table, column, instant, side):
            return obs.value_outside(table["t_s"].to_numpy(), table[column].to_numpy(),
                                     instant, side)

        def surface(table, radius, instant, side, sign):
            """(the contact point's velocity along x on this body's surface, its v_z)."""
            return (at(table, "vx_m_s", instant, side)
                    + sign * radius * at(table, "wy_rad_s", instant, side),
                    at(table, "vz_m_s", instant, side))

        v_t = at(rows, "vx_m_s", t0, "before")
        v_t1, w1 = at(rows, "vx_m_s", t1, "after"), at(rows, "wy_rad_s", t1, "after")
        # the slip and normal speed of the contact point relative to the partner's surface
        # (below sphere 1: its lever −R ẑ, the partner's +R_p ẑ)
        (v_c, _), (v_c1, v_n1) = (surface(rows, sphere.radius_m, instant, side, -1.0)
                                  for instant, side in ((t0, "before"), (t1, "after")))
        if len(scenario.spheres) > 1:
            other = scenario.spheres[1]
            prow = trajectory.sphere(other.id)
            (p_c, _), (p_c1, p_n1) = (surface(prow, other.radius_m, instant, side, 1.0)
                                      for instant, side in ((t0, "before"), (t1, "after")))
            v_c, v_c1, v_n1 = v_c - p_c, v_c1 - p_c1, v_n1 - p_n1
        out["rebound_tangential_velocity_m_s"] = v_t1
        out["rebound_angular_velocity_rad_s"] = w1
        out["tangential_restitution"] = v_t1 / v_t if v_t != 0.0 else nan
        out["contact_tangential_restitution"] = -v_c1 / v_c if v_c != 0.0 else nan
        out["rebound_angle_deg"] = math.degrees(math.atan2(v_c1, v_n1))
        return out

    # --- the paper's figures ---------------------------------------------------------------
    def _paper_x(self, test: int, p: Mapping[str, Any]) -> float:
        if test == 4:
            return math.degrees(math.atan2(p["tangential_velocity_m_s"],
                                           p["normal_velocity_m_s"]))
        if test == 5:
            return p["tangential_velocity_m_s"] / (p["friction"] * p["normal_velocity_m_s"])
        return (3.5 * p["friction"] * (1.0 + p["restitution"]) * p["normal_velocity_m_s"]
                / (p["radius_m"] * abs(p["angular_velocity_rad_s"])))

    def _paper_y(self, quantity: str, p: Mapping[str, Any], o: Mapping[str, Any]):
        """The quantity a paper figure plots, from a run's observables: an observable, or
        Test 5's normalised recoil ψ₂ = tan(rebound angle)/μ and spin −R ω′/(μ v_n)."""
        if quantity == "normalised_recoil":
            angle = o.get("rebound_angle_deg")
            return None if angle is None else math.tan(math.radians(angle)) / p["friction"]
        if quantity == "normalised_spin":
            spin = o.get("rebound_angular_velocity_rad_s")
            return (None if spin is None
                    else -p["radius_m"] * spin / (p["friction"] * p["normal_velocity_m_s"]))
        return o.get(quantity)

    def paper_figures(self, runs):
        """Chung & Ooi's figures of Tests 4, 5, 6 and 8 (``PAPER_FIGURES``) for each group of
        runs with that test's set-up on one of its materials: every engine's points over the
        published curves, each engine with the paper's input (its own tangential rule and
        history, the faithful translation: a run emulating another engine's rule, or a pitfall
        demonstration, is not that engine's point)."""
        out = []
        resolved = [(r, p) for r, p in ((r, self.resolve(r["params"])) for r in runs)
                    if (p["tangential_rule"], p["tangential_history"], p["translation"])
                    == ("native", "native", "faithful")]
        for test, (x_label, graphs) in PAPER_FIGURES.items():
            materials = {m[1:]: k for k, m in enumerate(CHUNG_OOI_MATERIALS[test])
                         if (test, k) in CHUNG_OOI_BLOCKS}
            groups: dict[int, list] = {}
            for r, p in resolved:
                k = materials.get((p["youngs_modulus_Pa"], p["poisson_ratio"],
                                   p["density_kg_m3"]))
                if k is not None and all(p.get(key) == v
                                         for key, v in CHUNG_OOI_SETUPS[test].items()):
                    groups.setdefault(k, []).append((r, p))
            for k, members in groups.items():
                if len({self._paper_x(test, p) for _, p in members}) < 2:
                    continue
                modulus = CHUNG_OOI_MATERIALS[test][k][1]
                for file, quantity, y_label, sign in graphs:
                    blocks = {name: (x, sign * y) for name, (x, y)
                              in published_blocks(file).items()}
                    curves = tuple(
                        Curve("paper", f"Chung & Ooi 2011: {name}", tuple(blocks[name][0]),
                              tuple(blocks[name][1]), style="published")
                        for name in CHUNG_OOI_BLOCKS[test, k] if name in blocks)
                    points = tuple((self._paper_x(test, p), r["engine"],
                                    self._paper_y(quantity, p, r.get("observables") or {}))
                                   for r, p in members)
                    key = f"chung-ooi-test{test}-{modulus:g}-{quantity}".replace("+", "")
                    out.append(FigureDeclaration(
                        key, f"Chung & Ooi Test {test} (E = {modulus:g} Pa): {y_label}",
                        x_label, y_label, points, curves,
                        "published curves digitised by Kratos "
                        "(workbench/cases/data/chung_ooi_2011)",
                        _paper_scores(test, k, quantity, key, blocks)))
        return out

    def tolerance_for(self, observable, params):
        """0.5 % of the larger of the rebound value and the impact's change of it, for the
        values that may pass through zero in the sliding regime (a back-spin the impact just
        cancels, a centre the friction just stops): the change is the physics being checked."""
        tolerance = self.tolerances[observable]
        if observable not in CHANGE_SCALED:
            return tolerance
        p = self.resolve(params)
        v_t, omega = p["tangential_velocity_m_s"], p["angular_velocity_rad_s"]
        s = self.sliding(p)
        if s.sliding_ratio < 1.0:
            return tolerance
        after, before = {"rebound_tangential_velocity_m_s": (s.tangential_velocity_m_s, v_t),
                         "rebound_angular_velocity_rad_s": (s.angular_velocity_rad_s, omega),
                         "tangential_restitution": (s.tangential_velocity_m_s / v_t, 1.0)
                         if v_t != 0.0 else (math.nan, math.nan)}[observable]
        if not math.isfinite(after):
            return tolerance
        return Tolerance(tolerance.value * max(abs(after), abs(after - before)), "abs")

    def passage(self, p: Mapping[str, Any]) -> float:
        """(v_t t_c)²/(R δ_max) of a mirrored pair (0 on a wall): the centres' lateral
        offset during the contact shortens the overlap of the head-on impact by about this
        fraction. Measured on own: the contact time comes out 0.14–0.18 of it short and e
        0.08–0.10 of it high (at 0.011 and 0.065)."""
        if p["geometry"] != "sphere_sphere":
            return 0.0
        impact = impact_numbers(p, "sphere_sphere", self._normal_speed(p))
        # the relative lateral travel L over twice the radii sum: (v_t t_c)²/(R δ) for the
        # mirrored pair (L = 2 v_t t_c)
        lateral = (p["tangential_velocity_m_s"] - self._partner_motion(p)[0]) \
            * impact.contact_time_s
        radii = p["radius_m"] + self._partner(p)[0]
        return lateral * lateral / (2.0 * radii * impact.max_overlap_m)

    def slip(self, p: Mapping[str, Any]) -> float:
        """The contact point's slip before the impact: v_t − R ω on a wall, relative to the
        partner's surface for a pair, (v_t − R ω) − (v_t,p + R_p ω_p)."""
        v_c = p["tangential_velocity_m_s"] - p["radius_m"] * p["angular_velocity_rad_s"]
        if p["geometry"] != "sphere_sphere":
            return v_c
        v_tp, omega_p = self._partner_motion(p)
        return v_c - (v_tp + self._partner(p)[0] * omega_p)

    def sliding(self, p: Mapping[str, Any], normal: Mapping[str, Reference] | None = None
                ) -> SlidingImpact:
        """The impulse solution for these (resolved) parameters, e the normal reference's
        (the damping law's where that reference is not valid); ``normal``: the normal impact's
        references (:func:`impact_references`) where the caller has them."""
        if normal is None:
            normal = impact_references(p, p["geometry"], self._normal_speed(p))
        rebound = normal["rebound_ratio"]
        e = rebound.value if rebound.valid else expected_restitution(p)
        if p["geometry"] == "sphere_wall":
            v_n = p["normal_velocity_m_s"]
            # the normal impulse per unit mass: (1 + e) v_n, plus g t_c where the wall also
            # holds the sphere up against gravity during the contact
            held = 0.0
            if normal["contact_time_s"].valid:
                held = p["gravity_m_s2"] * normal["contact_time_s"].value / v_n
            return sliding_impact(v_n, p["tangential_velocity_m_s"],
                                  p["angular_velocity_rad_s"], p["radius_m"], p["friction"],
                                  e + held)
        share = contact_constants(p, "sphere_sphere").m_star / sphere_mass(p)
        return sliding_impact(self._normal_speed(p), p["tangential_velocity_m_s"],
                              p["angular_velocity_rad_s"], p["radius_m"], p["friction"], e,
                              contact_velocity_m_s=self.slip(p), mass_share=share)

    def theory(self, params):
        p = self.resolve(params)
        normal = impact_references(p, p["geometry"], self._normal_speed(p))
        refs = {"normal_restitution": normal["rebound_ratio"],
                "contact_time_s": normal["contact_time_s"]}
        passage = self.passage(p)
        if passage > MAX_PASSAGE:
            why = (f"the spheres pass each other during the contact: (v_t t_c)²/(R δ_max) = "
                   f"{passage:.3g} > {MAX_PASSAGE:g}, which changes the overlap the head-on "
                   "impact has by about that fraction")
            refs = {k: Reference(math.nan, valid=False, reason=why) for k in refs}
        rebound = normal["rebound_ratio"]
        e = rebound.value if rebound.valid else expected_restitution(p)
        v_t = p["tangential_velocity_m_s"]
        s = self.sliding(p, normal)
        # without a closed form the tangential observables depend on the rule: compared only
        # between runs of one rule (comparisons.pairwise.RULE_KIND), such as own_solver under an
        # engine's rule beside that engine; between other runs the reason names what differs
        between = ("; compared only between runs of the same tangential rule "
                   "(tangential_rule=ENGINE runs own_solver under that engine's)")
        if p["tension_at_separation"] and p["restitution"] < 1.0:
            why = ("with tension allowed the dashpot pulls at the end of the contact, where the "
                   "friction limit (μ|F_n| or μ max(F_n, 0)) is each rule's choice: the "
                   "impulse solution's J_t = μ J_n does not hold (own, which takes "
                   "μ max(F_n, 0): "
                   "J_t = 1.023 μ J_n at e = 0.57)" + between)
            return {**refs, **{k: Reference(math.nan, kind=RULE_KIND, valid=False, reason=why)
                               for k in TANGENTIAL}}
        if s.sliding_ratio < 1.0:
            why = (f"the contact point sticks before the contact ends (sliding ratio "
                   f"|v_c| / (3.5 μ (1+e) v_n) = {s.sliding_ratio:.3g} < 1): the rebound "
                   "depends on the tangential rule" + between)
            return {**refs, **{k: Reference(math.nan, kind=RULE_KIND, valid=False, reason=why)
                               for k in TANGENTIAL}}
        v_c = self.slip(p)
        undefined = "undefined for a zero incoming value"
        refs.update(
            rebound_tangential_velocity_m_s=Reference(s.tangential_velocity_m_s),
            rebound_angular_velocity_rad_s=Reference(s.angular_velocity_rad_s),
            tangential_restitution=(Reference(s.tangential_velocity_m_s / v_t) if v_t != 0.0
                                    else Reference(math.nan, valid=False, reason=undefined)),
            contact_tangential_restitution=(
                Reference(-s.contact_velocity_m_s / v_c) if v_c != 0.0
                else Reference(math.nan, valid=False, reason=undefined)),
            rebound_angle_deg=Reference(math.degrees(math.atan2(
                s.contact_velocity_m_s, e * self._normal_speed(p)))))
        spread = self.lever_spread(p)
        if spread > self.tolerances["rebound_angular_velocity_rad_s"].value:
            why = (f"the overlap is large (δ_max/R = {spread / 0.8:.3g}): the engines' lever "
                   f"arms R, R − δ/2 and R − δ set the spin-up {spread:.3g} apart, beyond the "
                   "tolerance; the centre's rebound still holds")
            refs.update({k: Reference(math.nan, valid=False, reason=why) for k in SPIN})
        return refs

    def lever_spread(self, p: Mapping[str, Any]) -> float:
        """How far apart the lever arms R (LAMMPS), R − δ/2 (own_solver, LIGGGHTS) and R − δ
        (YADE on a wall) put the spin-up: the force-weighted mean overlap of a Hertz impact is
        about 0.8 δ_max, so R − δ lowers it by 0.8 δ_max/R relative to R (measured: 2.0e-3 at
        Test 4's 45°, docs/engines.md#oblique-impact)."""
        impact = impact_numbers(p, p["geometry"], self._normal_speed(p))
        return 0.8 * impact.max_overlap_m / p["radius_m"]
