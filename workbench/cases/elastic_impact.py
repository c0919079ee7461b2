"""``elastic_impact``: a head-on normal impact against the Hertz (or Hooke) closed forms.

Geometry ``sphere_sphere``: two identical spheres on the x axis approach head-on, **each** at
``velocity_m_s`` (relative speed 2v). ``sphere_wall``: one sphere falls along −z onto the
plane z = 0 at ``velocity_m_s``. Both start with a gap closed in a tenth of the contact time.

Defaults: Chung & Ooi (2011) test 1, glass (E = 4.8e10 Pa, ν = 0.2, ρ = 2800 kg/m³, R = 10 mm,
±10 m/s): δ_max = 274.11 µm, F_max = 10.697 kN, t_c = 40.34 µs
(docs/theory.md#chung-and-ooi-normal-impact-numbers). The time step
is t_c/200 (F_max sampled to 0.002 %, docs/theory.md#achievable-accuracy-of-a-sampled-impact), the
run 1.3 t_c: about 260 steps.

References (docs/theory.md#elastic-normal-impact,
docs/theory.md#damping-from-the-coefficient-of-restitution): elastic Hertz/Hooke closed forms; with
e < 1
the exact damped
impact of :func:`theory.scaled_contact` (the same damping law the engines are given, clamped or
not). With gravity on the wall geometry the reference includes it (the impact speed includes the
fall through the gap, and gravity acts during the contact).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from comparisons import observables as obs
from comparisons.declarations import Curve, Notes

from ..scenario import Scenario, Sphere, Wall
from ..trajectory import Trajectory
from . import theory as th
from .base import (
    PHYSICAL,
    Case,
    Observable,
    Parameter,
    Tolerance,
    contact_constants,
    contact_law,
    impact_numbers,
    impact_omega,
    impact_references,
    sphere_material,
    wall_material,
)
from .pitfall import Pitfall, naive_translation

#: The gap at release is closed in this fraction of the contact time.
PRE_CONTACT = 0.1
#: The run continues this fraction of the contact time after the contact ends.
POST_CONTACT = 0.2
#: The teaching sweeps: impact speeds (m/s) and time-step fractions of dt_crit.
IMPACT_SPEEDS = ("0.1", "0.3", "1.0", "3.0", "10.0")
DT_FRACTIONS = ("0.1", "0.05", "0.025", "0.0125")


class ElasticImpact(Case):
    name = "elastic_impact"
    order = 10
    description = ("Head-on normal impact, sphere-sphere or sphere-wall, against the Hertz "
                   "(Hooke) closed forms: contact time, largest overlap and force, rebound.")
    common_defaults = {"radius_m": 0.01, "density_kg_m3": 2800.0, "youngs_modulus_Pa": 4.8e10,
                       "poisson_ratio": 0.2, "wall_poisson_ratio": 0.2, "restitution": 1.0,
                       "friction": 0.0, "gravity_m_s2": 0.0}
    own_parameters = (
        Parameter("geometry", "sphere_sphere", "", "sphere_sphere: two identical spheres "
                  "approach head-on, each at velocity_m_s; sphere_wall: one sphere hits the "
                  "wall at velocity_m_s", kind="choice",
                  choices=("sphere_sphere", "sphere_wall")),
        Parameter("velocity_m_s", 10.0, "m/s", "approach speed of each sphere", low=0.0,
                  low_open=True, high=PHYSICAL["speed"]),
        Parameter("global_damping", 0.0, "1", "Cundall local damping coefficient of the "
                  "spheres (an impact has none: the pitfalls suite sets one to show why)",
                  low=0.0, high=1.0, high_open=True),
    )
    observables = (
        Observable("contact_time_s", "s", "time between the interpolated zero crossings of "
                   "the overlap (from positions)"),
        Observable("max_overlap_m", "m", "largest overlap during the contact (parabolic "
                   "refinement of the samples)"),
        Observable("max_normal_force_N", "N", "largest contact force along the normal during "
                   "the contact"),
        Observable("rebound_ratio", "1", "normal relative speed at the end of contact over "
                   "that at its start (each from the free-flight rows outside the contact)"),
    )
    tolerances = {"contact_time_s": Tolerance(0.01), "max_overlap_m": Tolerance(0.005),
                  "max_normal_force_N": Tolerance(0.005), "rebound_ratio": Tolerance(0.001)}
    not_measured = {k: "no complete contact in the run (the overlap did not rise above zero "
                       "and return)" for k in ("contact_time_s", "max_overlap_m",
                                               "max_normal_force_N", "rebound_ratio")}
    teaching_variants = (
        {"geometry": "sphere_wall"},
        {"normal_model": "hooke", "normal_stiffness_N_m": "30000000.0"},
        {"dt_fraction": "1.5", "force_dt": "true"},
    )
    pitfalls = (
        Pitfall("lecture-hertz", "the lecture's Hertz stiffness: (1−2ν*) for (1−ν*)",
                ("contact_time_s", "max_normal_force_N"),
                "the course notes print K_n = 2G*√(2R*)/(3(1−2ν*))√δ, stiffer than Hertz by "
                "(1−ν)/(1−2ν) (1.33 at ν = 0.2: t_c 0.89×, F_max 1.12×); an engine whose "
                "manual states Hertz is right here", naive_translation),
        Pitfall("wall-material", "a wall given the sphere's own material, or a default wall "
                "geometry", ("contact_time_s", "max_normal_force_N"),
                "a wall of the sphere's own E has half the rigid wall's E*: t_c 2^(2/5) = 1.32×"
                "; a wall geometry that takes the sphere's radius for its own (R* = R/2): t_c "
                "2^(1/5) = 1.149×", naive_translation, {"geometry": "sphere_wall"}),
        Pitfall("hooke-from-hertz", "a Hooke spring k_n from a Hertz E",
                ("contact_time_s", "max_normal_force_N"),
                "k_n chosen so that the linear spring reaches the Hertz overlap at the impact "
                "speed (a Hooke model's k from E at that characteristic velocity) still lasts "
                "π/2.943 = 1.067× as long and peaks at 0.8× the force: a linear law is not "
                "Hertz at any k", lambda p: {"normal_model": "hooke",
                                             "normal_stiffness_N_m": _hooke_from_hertz(p)}),
        Pitfall("step-above-critical", "a time step above the critical one",
                ("contact_time_s", "rebound_ratio"),
                "above dt_crit = 2/ω the Verlet step amplifies the contact's oscillation: the "
                "run blows up (or, on an engine that does not stop, returns garbage)",
                lambda p: {"dt_fraction": "1.5", "force_dt": "true"}),
        Pitfall("global-damping", "global damping on an impact",
                ("rebound_ratio", "contact_time_s"),
                "Cundall's local damping (0.2, a DEM integrator's common default) removes a "
                "share of every force's work: it is for quasi-static loading and takes an "
                "impact's rebound with it", lambda p: {"global_damping": "0.2"}),
        Pitfall("density-scaling", "density scaling on a dynamic case",
                ("contact_time_s", "max_normal_force_N"),
                "density scaling ×30 (the quasi-static trick that buys a 5.5× time step) "
                "multiplies the inertia: an impact's t_c grows by 30^(2/5) = 3.9× and its peak "
                "force by 30^(3/5) = 7.7×; only a quasi-static load may be scaled",
                lambda p: {"density_kg_m3": repr(30.0 * p["density_kg_m3"])}),
    )
    notes = Notes(
        physics="Two identical spheres approach head-on, each at v (relative speed 2v), or one "
                "sphere hits a rigid wall at v. Without damping the Hertz contact is a nonlinear "
                "elastic spring: the sphere comes back at the speed it arrived, and the "
                "force–time curve is symmetric about its peak at t_c/2.",
        formula="F = 4/3 E* √R* δ^{3/2};  δ_max = (15 m* v² / (16 E* √R*))^{2/5};  "
                "F_max = 4/3 E* √R* δ_max^{3/2};  t_c = 2.868 (m*² / (R* E*² v))^{1/5}")

    def teaching_sweeps(self):
        """Hertz contact time against impact speed (t_c ∝ v^(−1/5)), and the time-step
        convergence of the impact (velocity Verlet's second order in F_max and δ_max)."""
        speed = [{"geometry": "sphere_wall", "velocity_m_s": v} for v in IMPACT_SPEEDS]
        convergence = [{"geometry": "sphere_wall", "dt_fraction": f} for f in DT_FRACTIONS]
        return speed + convergence

    def theory_curves(self, params, scenario, focus):
        """The elastic law over the expected overlaps and, for an undamped Hertz impact without
        gravity, its force–time curve from the first touch (theory.hertz_impact_history)."""
        curves = super().theory_curves(params, scenario, focus)
        if (params["normal_model"] == "hertz" and params["restitution"] == 1.0
                and params["gravity_m_s2"] == 0.0):
            speed, gap = self._speeds(params)
            c = contact_constants(params, params["geometry"])
            t, _, force = th.hertz_impact_history(c.e_star, c.r_star, c.m_star, speed)
            touch = gap / speed
            curves.append(Curve("force-time", "Hertz (undamped ODE)", [touch + x for x in t],
                                force, "theory: undamped Hertz impact from the first touch"))
        return curves

    # --- geometry ------------------------------------------------------------------------
    def _speeds(self, p: Mapping[str, Any]) -> tuple[float, float]:
        """(relative normal speed at first touch, gap at release)."""
        v = p["velocity_m_s"]
        if p["geometry"] == "sphere_sphere":
            t_c = impact_numbers(p, "sphere_sphere", 2 * v).contact_time_s
            return 2 * v, 2 * v * PRE_CONTACT * t_c
        t_c = impact_numbers(p, "sphere_wall", v).contact_time_s
        gap = v * PRE_CONTACT * t_c
        return math.sqrt(v * v + 2.0 * p["gravity_m_s2"] * gap), gap

    def time_scale(self, params):
        speed, _ = self._speeds(params)
        return impact_numbers(params, params["geometry"], speed).contact_time_s

    def impact_omega(self, params):
        speed, _ = self._speeds(params)
        return impact_omega(params, params["geometry"], speed)

    def default_duration(self, params, dt_s):
        return (PRE_CONTACT * 1.1 + 1.0 + POST_CONTACT) * self.time_scale(params)

    def _scenario(self, p, dt_s, duration_s, output_every) -> Scenario:
        v, r = p["velocity_m_s"], p["radius_m"]
        speed, gap = self._speeds(p)
        common = dict(radius_m=r, density_kg_m3=p["density_kg_m3"], material="sphere")
        if p["geometry"] == "sphere_sphere":
            spheres = (Sphere(1, (-(r + gap / 2), 0.0, 0.0), velocity_m_s=(v, 0.0, 0.0),
                              **common),
                       Sphere(2, (r + gap / 2, 0.0, 0.0), velocity_m_s=(-v, 0.0, 0.0),
                              **common))
            walls, materials = (), (sphere_material(p),)
        else:
            spheres = (Sphere(1, (0.0, 0.0, r + gap), velocity_m_s=(0.0, 0.0, -v), **common),)
            walls = (Wall(-1, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "wall"),)
            materials = (sphere_material(p), wall_material(p))
        return Scenario(
            name=self.name, spheres=spheres, materials=materials, contact=contact_law(p),
            dt_s=dt_s, duration_s=duration_s, output_every=output_every, walls=walls,
            gravity_m_s2=(0.0, 0.0, -p["gravity_m_s2"]),
            max_overlap_m=impact_numbers(p, p["geometry"], speed).max_overlap_m,
            force_dt=p["force_dt"], local_damping=p["global_damping"],
            translation=p["translation"], labels=(("case", self.name),))

    def outside_theory(self, params):
        p = self.resolve(params)
        if p["global_damping"] > 0.0:
            return (f"global_damping = {p['global_damping']:g}: the closed forms have no "
                    "global damping")
        return super().outside_theory(p)

    # --- observables ---------------------------------------------------------------------
    def observe(self, trajectory: Trajectory, scenario: Scenario,
                params: Mapping[str, Any]) -> dict[str, float]:
        return impact_observables(trajectory, scenario)

    def theory(self, params):
        p = self.resolve(params)
        speed, _ = self._speeds(p)
        return impact_references(p, p["geometry"], speed)


def _hooke_from_hertz(p: Mapping[str, Any]) -> str:
    """The ``hooke-from-hertz`` pitfall's k_n (``--set`` text) for the resolved parameters:
    the linear spring that stores the impact's energy ½ m* v² at the Hertz impact's largest
    overlap, k_n = m* v²/δ_max² (what LIGGGHTS ``model hooke`` derives from E at its
    characteristic velocity, docs/engines.md#liggghts-hooke-model)."""
    speed, _ = ElasticImpact()._speeds(p)
    m_star = contact_constants(p, p["geometry"]).m_star
    overlap = impact_numbers(p, p["geometry"], speed).max_overlap_m
    return repr(float(m_star * speed**2 / overlap**2))


def normal_series(trajectory: Trajectory, scenario: Scenario) -> obs.NormalSeries:
    """The contact's overlap, overlap rate and normal force: sphere 1 with the first wall,
    else the pair of the first two spheres."""
    s1 = scenario.spheres[0]
    if scenario.walls:
        w = scenario.walls[0]
        return obs.wall_series(trajectory.particles, s1.id, s1.radius_m, w.point_m, w.normal)
    s2 = scenario.spheres[1]
    return obs.pair_series(trajectory.particles, s1.id, s2.id, s1.radius_m, s2.radius_m)


def impact_observables(trajectory: Trajectory, scenario: Scenario,
                       series: obs.NormalSeries | None = None) -> dict[str, float]:
    """contact_time_s, max_overlap_m, max_normal_force_N, rebound_ratio of the first contact
    (``series``: its :func:`normal_series`, where the caller has it)."""
    ser = series if series is not None else normal_series(trajectory, scenario)
    t0, t1 = obs.contact_interval(ser.t_s, ser.overlap_m)
    nan = math.nan
    if not (math.isfinite(t0) and math.isfinite(t1)):
        return {"contact_time_s": nan, "max_overlap_m": nan, "max_normal_force_N": nan,
                "rebound_ratio": nan}
    rate_in = obs.value_outside(ser.t_s, ser.overlap_rate_m_s, t0, "before")
    rate_out = obs.value_outside(ser.t_s, ser.overlap_rate_m_s, t1, "after")
    return {"contact_time_s": t1 - t0,
            "max_overlap_m": obs.peak(ser.t_s, ser.overlap_m, t0, t1)[1],
            "max_normal_force_N": obs.peak(ser.t_s, ser.normal_force_N, t0, t1)[1],
            "rebound_ratio": -rate_out / rate_in if rate_in else nan}
