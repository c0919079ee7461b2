"""``restitution_drop``: a sphere dropped on a rigid wall; the first impact's restitution and
contact time against the damping law it was given.

The sphere starts ``drop_height_m`` above the plane z = 0 (the gap between sphere and wall)
moving down at ``velocity_m_s``, under gravity along −z. Impact speed v = √(v₀² + 2 g h).

Defaults: Chung & Ooi (2011) test 3, alumina (E = 3.8e11 Pa, ν = 0.23, ρ = 4000 kg/m³,
R = 2.5 mm) at 3.9 m/s with e = 0.5, released 0.1 mm above the wall: the elastic contact time is
6.105 µs (physics.md §1.1), the damped one about 6.6 µs; the time step is t_c/200 and the whole
run (fall through the gap, contact, 20 % more) about 1 300 steps. (A drop from centimetres at
rest is a valid teaching variant but costs millions of steps at this stiffness.)

References: e itself where the engine reproduces it (``clamp_corrected``, or ``standard`` with
tension), the clamped value of the standard law otherwise (damping.expected_restitution:
0.5 → 0.5503); the contact time of the exact damped impact (Hertz: the scaled ODE solved to
1e-12, reproducing physics.md §2.2's t_c(e)/t_c(1); Hooke: the linear dashpot). Gravity acts
during the contact and slows the rebound, by about 0.8 g t_c / v in e (physics.md §2.2: the
measured e becomes velocity dependent), so with gravity both references are those of the same
impact ODE with gravity included; without gravity e is the closed form.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from ..errors import InputError
from ..scenario import Scenario, Sphere, Wall
from ..trajectory import Trajectory
from .base import (
    PHYSICAL,
    Case,
    Observable,
    Parameter,
    Tolerance,
    contact_law,
    impact_numbers,
    impact_omega,
    impact_references,
    sphere_material,
    wall_material,
)
from .elastic_impact import impact_observables

POST_CONTACT = 0.2


class RestitutionDrop(Case):
    name = "restitution_drop"
    description = ("A sphere dropped onto a rigid wall: restitution and contact time of the "
                   "first impact against the damping law it was given.")
    common_defaults = {"radius_m": 0.0025, "density_kg_m3": 4000.0, "youngs_modulus_Pa": 3.8e11,
                       "poisson_ratio": 0.23, "wall_poisson_ratio": 0.23, "restitution": 0.5,
                       "friction": 0.0, "gravity_m_s2": 9.81}
    own_parameters = (
        Parameter("drop_height_m", 1e-4, "m", "gap between sphere and wall at release",
                  low=0.0, high=PHYSICAL["length"]),
        Parameter("velocity_m_s", 3.9, "m/s", "initial downward speed", low=0.0,
                  high=PHYSICAL["speed"]),
    )
    observables = (
        Observable("restitution_measured", "1", "first impact: normal speed at the "
                   "interpolated end of contact over that at its start (each from the "
                   "free-flight rows outside the contact)"),
        Observable("contact_time_s", "s", "time between the interpolated zero crossings of "
                   "the overlap"),
    )
    tolerances = {"restitution_measured": Tolerance(0.005), "contact_time_s": Tolerance(0.01)}
    not_measured = {k: "no complete first impact in the run" for k in
                    ("restitution_measured", "contact_time_s")}
    teaching_variants = (
        {"damping_law": "standard"},
        {"damping_law": "standard", "tension_at_separation": "true"},
        {"restitution": "0.2"},
        {"restitution": "0.8"},
        {"normal_model": "hooke", "normal_stiffness_N_m": "60000000.0"},
    )

    def validate(self, p: dict[str, Any]) -> None:
        if p["velocity_m_s"] == 0.0 and (p["drop_height_m"] == 0.0 or p["gravity_m_s2"] == 0.0):
            raise InputError("velocity_m_s", 0.0, "a positive speed when drop_height_m = 0 or "
                             "gravity_m_s2 = 0 (else the sphere never hits the wall)")

    def impact_speed(self, p: Mapping[str, Any]) -> float:
        return math.sqrt(p["velocity_m_s"] ** 2 + 2.0 * p["gravity_m_s2"] * p["drop_height_m"])

    def time_to_impact(self, p: Mapping[str, Any]) -> float:
        v0, g, h = p["velocity_m_s"], p["gravity_m_s2"], p["drop_height_m"]
        if g == 0.0:
            return h / v0
        return (self.impact_speed(p) - v0) / g

    def time_scale(self, params):
        return impact_numbers(params, "sphere_wall", self.impact_speed(params)).contact_time_s

    def impact_omega(self, params):
        return impact_omega(params, "sphere_wall", self.impact_speed(params))

    def default_duration(self, params, dt_s):
        return self.time_to_impact(params) + (1.0 + POST_CONTACT) * self.time_scale(params)

    def _scenario(self, p, dt_s, duration_s, output_every) -> Scenario:
        r = p["radius_m"]
        sphere = Sphere(1, (0.0, 0.0, r + p["drop_height_m"]), radius_m=r,
                        density_kg_m3=p["density_kg_m3"], material="sphere",
                        velocity_m_s=(0.0, 0.0, -p["velocity_m_s"]))
        imp = impact_numbers(p, "sphere_wall", self.impact_speed(p))
        return Scenario(
            name=self.name, spheres=(sphere,), materials=(sphere_material(p), wall_material(p)),
            contact=contact_law(p), dt_s=dt_s, duration_s=duration_s,
            output_every=output_every,
            walls=(Wall(-1, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "wall"),),
            gravity_m_s2=(0.0, 0.0, -p["gravity_m_s2"]), max_overlap_m=imp.max_overlap_m,
            force_dt=p["force_dt"], labels=(("case", self.name),))

    def observe(self, trajectory: Trajectory, scenario: Scenario,
                params: Mapping[str, Any]) -> dict[str, float]:
        o = impact_observables(trajectory, scenario)
        return {"restitution_measured": o["rebound_ratio"], "contact_time_s": o["contact_time_s"]}

    def theory(self, params):
        p = self.resolve(params)
        refs = impact_references(p, "sphere_wall", self.impact_speed(p))
        return {"restitution_measured": refs["rebound_ratio"],
                "contact_time_s": refs["contact_time_s"]}
