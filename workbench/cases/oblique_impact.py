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
references are not comparable (the rebound depends on each engine's tangential history rule:
the engines are compared with each other). The normal restitution and the contact time are
those of the damped normal impact at v_n, in either regime.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from comparisons import observables as obs
from comparisons.checks import Reference
from comparisons.declarations import Notes
from own_solver.materials import sphere_inertia
from own_solver.tangential import DEFAULT_RULE

from ..engines import ENGINE_NAMES, get_engine
from ..scenario import Scenario, Sphere, Wall
from ..trajectory import Trajectory
from .base import (
    PHYSICAL,
    Case,
    Observable,
    Parameter,
    Tolerance,
    contact_law,
    expected_restitution,
    impact_numbers,
    impact_omega,
    impact_references,
    sphere_material,
    wall_material,
)

# the same approach and follow-up as the head-on impacts
from .elastic_impact import POST_CONTACT, PRE_CONTACT, impact_observables

#: Chung & Ooi Test 4's impact speed (m/s), here at 45° incidence.
TEST4_SPEED = 3.9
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
                   restitution: float) -> SlidingImpact:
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
    (1.0e-3 at the default), inside the tolerances."""
    v_c = tangential_velocity_m_s - radius_m * angular_velocity_rad_s
    step = friction * (1.0 + restitution) * normal_velocity_m_s
    lock = (1.0 + 1.0 / SOLID_SPHERE_INERTIA) * step
    # no friction, or no slip at all (v_c = 0: no tangential force arises): exact as well
    ratio = abs(v_c) / lock if lock > 0.0 and v_c != 0.0 else math.inf
    s = math.copysign(1.0, v_c) if v_c != 0.0 else 0.0
    v_t = tangential_velocity_m_s - s * step
    omega = angular_velocity_rad_s + s * step / (SOLID_SPHERE_INERTIA * radius_m)
    return SlidingImpact(ratio, v_t, omega, v_t - radius_m * omega)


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
                "rule, so the engines are compared with each other. The variants with "
                "tangential_rule=ENGINE run own_solver under that engine's rule (its history, "
                "Coulomb cap and lever arms) beside the engine: where they agree, the rule is "
                "what makes that engine differ from the others (docs/engines.md#tangential-rules).",
        formula="gross sliding while |v_c| ≥ 3.5 μ (1+e) v_n;  v_t′ = v_t − s μ (1+e) v_n,  "
                "ω′ = ω + s 2.5 μ (1+e) v_n / R,  s = sign(v_c)  (Maw, Barber & Fawcett 1976)")

    def teaching_sweeps(self):
        """Chung & Ooi Test 4: 3.9 m/s at incident angles 5°–80° (stick, then sliding)."""
        return [{"normal_velocity_m_s": _component(TEST4_SPEED * math.cos(math.radians(a))),
                 "tangential_velocity_m_s": _component(TEST4_SPEED * math.sin(math.radians(a)))}
                for a in INCIDENT_ANGLES_DEG]

    # --- geometry ------------------------------------------------------------------------
    def _normal_speed(self, p: Mapping[str, Any]) -> float:
        """Relative normal speed at first touch (twice v_n for the mirrored pair)."""
        return (2.0 if p["geometry"] == "sphere_sphere" else 1.0) * p["normal_velocity_m_s"]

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
        first = Sphere(1, (-shift, 0.0, r + gap), velocity_m_s=(v_t, 0.0, -v_n),
                       angular_velocity_rad_s=(0.0, omega, 0.0), **common)
        if p["geometry"] == "sphere_sphere":
            mirror = Sphere(2, (shift, 0.0, -(r + gap)), velocity_m_s=(-v_t, 0.0, v_n),
                            angular_velocity_rad_s=(0.0, omega, 0.0), **common)
            spheres, walls, materials = (first, mirror), (), (sphere_material(p),)
        else:
            spheres = (first,)
            walls = (Wall(-1, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "wall"),)
            materials = (sphere_material(p), wall_material(p))
        return Scenario(
            name=self.name, spheres=spheres, materials=materials, contact=contact_law(p),
            dt_s=dt_s, duration_s=duration_s, output_every=output_every, walls=walls,
            gravity_m_s2=(0.0, 0.0, -p["gravity_m_s2"]),
            max_overlap_m=impact_numbers(p, p["geometry"], self._normal_speed(p)).max_overlap_m,
            force_dt=p["force_dt"], labels=(("case", self.name),))

    # --- observables ---------------------------------------------------------------------
    def observe(self, trajectory: Trajectory, scenario: Scenario,
                params: Mapping[str, Any]) -> dict[str, float]:
        nan = math.nan
        normal = impact_observables(trajectory, scenario)
        out = dict.fromkeys((o.name for o in self.observables), nan)
        out["normal_restitution"] = normal["rebound_ratio"]
        out["contact_time_s"] = normal["contact_time_s"]
        sphere = scenario.spheres[0]
        rows = trajectory.sphere(sphere.id)
        t = rows["t_s"].to_numpy()
        overlap = sphere.radius_m - rows["z_m"].to_numpy()  # to the plane z = 0, both geometries
        t0, t1 = obs.contact_interval(t, overlap)
        if not (math.isfinite(t0) and math.isfinite(t1)):
            return out

        def at(column, instant, side):
            return obs.value_outside(t, rows[column].to_numpy(), instant, side)

        r = sphere.radius_m
        v_t, w = at("vx_m_s", t0, "before"), at("wy_rad_s", t0, "before")
        v_t1, w1, v_n1 = at("vx_m_s", t1, "after"), at("wy_rad_s", t1, "after"), at(
            "vz_m_s", t1, "after")
        v_c, v_c1 = v_t - r * w, v_t1 - r * w1
        out["rebound_tangential_velocity_m_s"] = v_t1
        out["rebound_angular_velocity_rad_s"] = w1
        out["tangential_restitution"] = v_t1 / v_t if v_t != 0.0 else nan
        out["contact_tangential_restitution"] = -v_c1 / v_c if v_c != 0.0 else nan
        out["rebound_angle_deg"] = math.degrees(math.atan2(v_c1, v_n1))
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
        lateral = p["tangential_velocity_m_s"] * impact.contact_time_s
        return lateral * lateral / (p["radius_m"] * impact.max_overlap_m)

    def sliding(self, p: Mapping[str, Any], normal: Mapping[str, Reference] | None = None
                ) -> SlidingImpact:
        """The impulse solution for these (resolved) parameters, e the normal reference's
        (the damping law's where that reference is not valid); ``normal``: the normal impact's
        references (:func:`impact_references`) where the caller has them."""
        if normal is None:
            normal = impact_references(p, p["geometry"], self._normal_speed(p))
        rebound = normal["rebound_ratio"]
        e = rebound.value if rebound.valid else expected_restitution(p)
        v_n = p["normal_velocity_m_s"]
        # the normal impulse per unit mass: (1 + e) v_n, plus g t_c where the wall also holds
        # the sphere up against gravity during the contact
        held = 0.0
        if p["geometry"] == "sphere_wall" and normal["contact_time_s"].valid:
            held = p["gravity_m_s2"] * normal["contact_time_s"].value / v_n
        return sliding_impact(v_n, p["tangential_velocity_m_s"], p["angular_velocity_rad_s"],
                              p["radius_m"], p["friction"], e + held)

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
        v_n, v_t = p["normal_velocity_m_s"], p["tangential_velocity_m_s"]
        s = self.sliding(p, normal)
        # without a closed form, engines are compared with each other only when they run one
        # tangential rule: own_solver under an engine's, beside that engine
        same_rule = p["tangential_rule"] != "native"
        kind = "theory:none" if same_rule else "theory"
        between = ("; compared between the engines that run this rule" if same_rule else
                   "; each engine runs its own rule (set tangential_rule=ENGINE to compare "
                   "own_solver under that engine's rule with it)")
        if p["tension_at_separation"] and p["restitution"] < 1.0:
            why = ("with tension allowed the dashpot pulls at the end of the contact, where the "
                   "friction limit (μ|F_n| or μ max(F_n, 0)) is each engine's choice: the "
                   "impulse solution's J_t = μ J_n does not hold (own, which takes μ|F_n|: "
                   "J_t = 1.023 μ J_n at e = 0.57)" + between)
            return {**refs, **{k: Reference(math.nan, kind=kind, valid=False, reason=why)
                               for k in TANGENTIAL}}
        if s.sliding_ratio < 1.0:
            why = (f"the contact point sticks before the contact ends (sliding ratio "
                   f"|v_c| / (3.5 μ (1+e) v_n) = {s.sliding_ratio:.3g} < 1): the rebound "
                   "depends on the tangential rule" + between)
            return {**refs, **{k: Reference(math.nan, kind=kind, valid=False, reason=why)
                               for k in TANGENTIAL}}
        v_c = v_t - p["radius_m"] * p["angular_velocity_rad_s"]
        undefined = "undefined for a zero incoming value"
        refs.update(
            rebound_tangential_velocity_m_s=Reference(s.tangential_velocity_m_s),
            rebound_angular_velocity_rad_s=Reference(s.angular_velocity_rad_s),
            tangential_restitution=(Reference(s.tangential_velocity_m_s / v_t) if v_t != 0.0
                                    else Reference(math.nan, valid=False, reason=undefined)),
            contact_tangential_restitution=(
                Reference(-s.contact_velocity_m_s / v_c) if v_c != 0.0
                else Reference(math.nan, valid=False, reason=undefined)),
            rebound_angle_deg=Reference(math.degrees(math.atan2(s.contact_velocity_m_s,
                                                                e * v_n))))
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
