"""``restitution_drop``: a sphere dropped on a rigid wall; the first impact's restitution and
contact time against the damping law it was given.

The sphere starts ``drop_height_m`` above the plane z = 0 (the gap between sphere and wall)
moving down at ``velocity_m_s``, under gravity along −z. Impact speed v = √(v₀² + 2 g h).

Defaults: Chung & Ooi (2011) test 3, alumina (E = 3.8e11 Pa, ν = 0.23, ρ = 4000 kg/m³,
R = 2.5 mm) at 3.9 m/s with e = 0.5, released 0.1 mm above the wall: the elastic contact time is
6.105 µs (docs/theory.md#chung-and-ooi-normal-impact-numbers), the damped one about 6.6 µs; the
time step is t_c/200 and the whole
run (fall through the gap, contact, 20 % more) about 1 300 steps. (A drop from centimetres at
rest is a valid teaching variant but costs millions of steps at this stiffness.)

References: e itself where the engine reproduces it (``clamp_corrected``, or ``standard`` with
tension), the clamped value of the standard law otherwise (damping.expected_restitution:
0.5 → 0.5503); the contact time of the exact damped impact (Hertz: the scaled ODE solved to
1e-12, reproducing docs/theory.md#hertz-with-the-tangent-stiffness-dashpot's t_c(e)/t_c(1); Hooke:
the linear dashpot). Gravity acts
during the contact and slows the rebound, by about 0.8 g t_c / v in e
(docs/theory.md#hertz-with-the-tangent-stiffness-dashpot: the
measured e becomes velocity dependent), so with gravity both references are those of the same
impact ODE with gravity included; without gravity e is the closed form.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

from comparisons.declarations import Curve, Notes
from own_solver.damping import clamped_restitution, zeta_from_restitution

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
from .pitfall import Pitfall, naive_translation

POST_CONTACT = 0.2
#: The teaching sweep: e = 0.1 ... 1 at zero gravity in three arms — tension allowed with the
#: standard law (measured e = e, the identity), clamped with the standard law (the inflated e
#: of the clamped dashpot: 0.5 → 0.5503) and clamped with clamp_corrected (the identity again).
RESTITUTION_VALUES = ("0.1", "0.3", "0.5", "0.7", "0.9", "1.0")
RESTITUTION_ARMS = (
    {"damping_law": "standard", "tension_at_separation": "true"},
    {"damping_law": "standard", "tension_at_separation": "false"},
    {"damping_law": "clamp_corrected", "tension_at_separation": "false"},
)


class RestitutionDrop(Case):
    name = "restitution_drop"
    order = 20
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
    pitfalls = (
        Pitfall("standard-under-clamp", "standard damping under clamping",
                ("restitution_measured",),
                "the ln-e law ζ(e) assumes the dashpot may pull at the end of contact; clamped "
                "at F_n ≥ 0 the same ζ rebounds with 0.5503 for e = 0.5 (Schwager & Pöschel): "
                "the clamp needs the corrected ζ*",
                lambda p: {"damping_law": "standard"}),
        Pitfall("default-tension", "the dashpot's pull left on (an engine's default without "
                "its clamp switch)", ("restitution_measured",),
                "with the force clamped the standard ζ(0.5) rebounds with 0.5503; an engine "
                "whose default lets the dashpot pull gives 0.5 instead, and an e handed to a "
                "fit of the clamped inverse means the clamp-corrected e",
                naive_translation, {"damping_law": "standard"}),
        Pitfall("naive-drop", "the drop as each manual writes it",
                ("restitution_measured", "contact_time_s"),
                "each engine's manual defaults for the same words (see its row): the wall's "
                "material, the damping mapping, the clamp", naive_translation),
    )
    notes = Notes(
        physics="A sphere falls onto a wall. The dashpot is set from the restitution e by the "
                "damping law; the measured e is the normal speed at the interpolated end of the "
                "first contact over that at its start. With the force clamped at zero (no "
                "attraction) the standard law rebounds too fast; clamp_corrected inverts the "
                "clamped restitution so every engine hits e.",
        formula="standard: ζ(e) = −ln e / √(π² + ln² e), c_n = 2√(5/6) ζ √(m* S_n) (Hertz), "
                "2 ζ √(m* k_n) (Hooke); clamped standard 0.5 → 0.5503; gravity during the "
                "contact included in the reference")

    def teaching_sweeps(self):
        return [{"gravity_m_s2": "0.0", "drop_height_m": "0.0", "restitution": e, **arm}
                for arm in RESTITUTION_ARMS for e in RESTITUTION_VALUES]

    def sweep_curves(self, param, fixed, values):
        """The reference of the sweep's damping arm, and — for e_out against e_in — the
        identity and the clamped standard law's inflated e (damping.clamped_restitution of
        ζ(e)), the two answers an engine can give."""
        declared = super().sweep_curves(param, fixed, values)
        if param != "restitution":
            return declared
        numbers = sorted(float(v) for v in values if isinstance(v, int | float))
        grid = [max(numbers[0], 0.05) + (numbers[-1] - max(numbers[0], 0.05)) * k / 99
                for k in range(100)] if len(numbers) >= 2 else []
        out = []
        for sweep in declared:
            if sweep.observable == "restitution_measured" and grid:
                inflated = [float(clamped_restitution(zeta_from_restitution(e))) for e in grid]
                extra = (Curve("sweep", "identity e_out = e_in", grid, grid,
                               "grey: identity (clamp-corrected or tension allowed)", "identity"),
                         Curve("sweep", "clamped, standard law", grid, inflated,
                               "purple: the standard ln-e law with the force clamped at zero "
                               "(0.5 → 0.5503)", "alternative"))
                sweep = dataclasses.replace(sweep, x_label="e_in (requested restitution)",
                                            y_label="e_out (measured)",
                                            curves=sweep.curves + extra)
            out.append(sweep)
        return out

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
            force_dt=p["force_dt"], translation=p["translation"], labels=(("case", self.name),))

    def observe(self, trajectory: Trajectory, scenario: Scenario,
                params: Mapping[str, Any]) -> dict[str, float]:
        o = impact_observables(trajectory, scenario)
        return {"restitution_measured": o["rebound_ratio"], "contact_time_s": o["contact_time_s"]}

    def theory(self, params):
        p = self.resolve(params)
        refs = impact_references(p, "sphere_wall", self.impact_speed(p))
        return {"restitution_measured": refs["rebound_ratio"],
                "contact_time_s": refs["contact_time_s"]}
