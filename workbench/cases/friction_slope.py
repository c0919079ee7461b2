"""``friction_slope``: a sphere released on an incline rolls or slides
(docs/theory.md#friction-slope-and-rolling).

The wall is the plane z = 0 (normal +z); gravity is tilted by ``slope_deg`` about the y axis,
g (sin θ, 0, −cos θ), so "down the slope" is +x and the rolling axis +y. The sphere starts at
rest at its static overlap δ₀ (Hertz: 4/3 E* √R δ₀^{3/2} = m g cos θ; Hooke: k δ₀ = m g cos θ).

Defaults: glass (Chung test-1 material, R = 10 mm) on a rigid wall, θ = 30°, μ = 0.5, e = 0.5:
tan θ = 0.577 ≤ 3.5 μ, so it rolls at 5/7 g sin θ = 3.5036 m/s². The time step resolves half a
period of the fastest contact mode (normal, or the tangential–rotational mode ω² = 3.5 k_t/m)
with 100 steps; the run lasts 50 periods of the slowest one (about 17 000 steps), so the start-up
transient of the tangential spring has decayed (by e^-19 at e = 0.5) before the fit window
(the last 70 % of the run) begins. The stiff material keeps the lever-arm effect (R − δ₀/2)
below 1e-5.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from comparisons import observables as obs
from comparisons.declarations import Curve, Notes
from own_solver.normal import hertz_tangent_stiffness
from own_solver.tangential import mindlin_stiffness

from ..errors import InputError
from ..scenario import Scenario, Sphere, Wall
from ..trajectory import Trajectory
from . import theory as th
from .base import (
    Case,
    Observable,
    Parameter,
    Reference,
    Tolerance,
    contact_constants,
    contact_law,
    sphere_mass,
    sphere_material,
    wall_material,
)

#: The fits use rows with FIT_WINDOW[0]·duration ≤ t ≤ FIT_WINDOW[1]·duration.
FIT_WINDOW = (0.3, 1.0)
#: The run lasts this many periods of the slowest contact mode.
N_PERIODS = 50
#: Slip tolerance (abs): this fraction of the reference along-slope speed at the end.
SLIP_TOLERANCE_FRACTION = 0.005
#: The teaching sweep's friction coefficients (at 30°: rolling for μ ≥ tan θ / 3.5 = 0.165).
FRICTION_VALUES = ("0.05", "0.1", "0.15", "0.2", "0.3", "0.5")


class FrictionSlope(Case):
    name = "friction_slope"
    order = 30
    description = ("A sphere released at rest on an incline: it rolls (5/7 g sin θ) or slides "
                   "(g(sin θ − μ cos θ)); acceleration, spin-up and contact-point slip.")
    common_defaults = {"radius_m": 0.01, "density_kg_m3": 2800.0, "youngs_modulus_Pa": 4.8e10,
                       "poisson_ratio": 0.2, "wall_poisson_ratio": 0.2, "restitution": 0.5,
                       "friction": 0.5, "gravity_m_s2": 9.81}
    own_parameters = (
        Parameter("slope_deg", 30.0, "deg", "inclination of gravity from the wall normal",
                  low=0.0, high=90.0, low_open=True, high_open=True),
    )
    observables = (
        Observable("acceleration_m_s2", "m/s2", "slope of a linear fit of the along-slope "
                   "velocity over the last 70 % of the run"),
        Observable("angular_acceleration_rad_s2", "rad/s2", "slope of a linear fit of the "
                   "angular velocity about the rolling axis over the same window"),
        Observable("slip_velocity_m_s", "m/s", "along-slope velocity of the contact point "
                   "(v − R ω) at the end of the run"),
    )
    tolerances = {"acceleration_m_s2": Tolerance(0.005),
                  "angular_acceleration_rad_s2": Tolerance(0.005),
                  # the value is replaced by SLIP_TOLERANCE_FRACTION · a t_end (tolerance_for)
                  "slip_velocity_m_s": Tolerance(0.0, "abs")}
    steps_per_contact = 100
    teaching_variants = ({"friction": "0.1"}, {"rolling_friction": "0.1"})
    notes = Notes(
        physics="A sphere starts at rest on a flat wall under tilted gravity. It rolls without "
                "slip while the friction it needs, 2/7 m g sin θ, is available; otherwise it "
                "slides and spins up.",
        formula="a = 5/7 g sin θ  if tan θ ≤ 3.5 μ;   a = g (sin θ − μ cos θ) otherwise "
                "(α = 5/2 μ g cos θ / R)")

    def teaching_sweeps(self):
        """Acceleration against friction across the roll/slide threshold tan θ = 3.5 μ."""
        return [{"friction": mu} for mu in FRICTION_VALUES]

    def theory_curves(self, params, scenario, focus):
        """The elastic law of the resting contact, and v = a t down the slope (the sphere
        starts at rest)."""
        curves = super().theory_curves(params, scenario, focus)
        a = self.theory(params)["acceleration_m_s2"]
        if a.valid and math.isfinite(a.value):
            t = [scenario.duration_s * k / 99 for k in range(100)]
            curves.append(Curve("velocity-time", f"theory a = {a.value:.5g} m/s²", t,
                                [a.value * x for x in t],
                                f"theory: v = a t with a = {a.value:.6g} m/s²"))
        return curves

    def validate(self, p: dict[str, Any]) -> None:
        if p["gravity_m_s2"] <= 0.0:
            raise InputError("gravity_m_s2", p["gravity_m_s2"], "a positive number (gravity "
                             "drives the sphere down the slope)")

    # --- contact dynamics ------------------------------------------------------------------
    def static_overlap(self, p: Mapping[str, Any]) -> float:
        weight_n = sphere_mass(p) * p["gravity_m_s2"] * math.cos(math.radians(p["slope_deg"]))
        if p["normal_model"] == "hooke":
            return weight_n / p["normal_stiffness_N_m"]
        c = contact_constants(p, "sphere_wall")
        return th.hertz_static_overlap(weight_n, c.e_star, c.r_star)

    def mode_frequencies(self, p: Mapping[str, Any]) -> tuple[float, float]:
        """(normal, tangential–rotational) angular frequencies of the resting contact:
        ω_n² = S_n/m, ω_t² = k_t (1/m + R²/I) = 3.5 k_t/m."""
        m = sphere_mass(p)
        if p["normal_model"] == "hooke":
            s_n = k_t = p["normal_stiffness_N_m"]
        else:
            c = contact_constants(p, "sphere_wall")
            overlap = self.static_overlap(p)
            s_n = hertz_tangent_stiffness(c.e_star, c.r_star, overlap)
            k_t = mindlin_stiffness(c.g_star, c.r_star, overlap)
        return math.sqrt(s_n / m), math.sqrt(3.5 * k_t / m)

    def time_scale(self, params):
        return math.pi / max(self.mode_frequencies(params))

    def default_duration(self, params, dt_s):
        return N_PERIODS * 2.0 * math.pi / min(self.mode_frequencies(params))

    def output_every(self, params, dt_s):
        return 10

    def _scenario(self, p, dt_s, duration_s, output_every) -> Scenario:
        r, th_ = p["radius_m"], math.radians(p["slope_deg"])
        g = p["gravity_m_s2"]
        sphere = Sphere(1, (0.0, 0.0, r - self.static_overlap(p)), radius_m=r,
                        density_kg_m3=p["density_kg_m3"], material="sphere")
        return Scenario(
            name=self.name, spheres=(sphere,), materials=(sphere_material(p), wall_material(p)),
            contact=contact_law(p), dt_s=dt_s, duration_s=duration_s,
            output_every=output_every,
            walls=(Wall(-1, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "wall"),),
            gravity_m_s2=(g * math.sin(th_), 0.0, -g * math.cos(th_)),
            max_overlap_m=self.static_overlap(p), force_dt=p["force_dt"],
            translation=p["translation"],
            labels=(("case", self.name),))

    # --- observables and references ---------------------------------------------------------
    def observe(self, trajectory: Trajectory, scenario: Scenario,
                params: Mapping[str, Any]) -> dict[str, float]:
        return slope_observables(trajectory, scenario)

    def _duration(self, p: Mapping[str, Any]) -> float:
        dt, _, _ = self.time_step(p)
        return self.run_duration(p, dt)

    def theory(self, params):
        p = self.resolve(params)
        inc = th.incline(p["slope_deg"], p["friction"], p["rolling_friction"],
                         p["gravity_m_s2"], p["radius_m"])
        t_end = self._duration(p)
        values = {"acceleration_m_s2": inc.acceleration_m_s2,
                  "angular_acceleration_rad_s2": inc.angular_acceleration_rad_s2,
                  "slip_velocity_m_s": inc.slip_acceleration_m_s2 * t_end}
        if inc.regime == "static":
            return {k: Reference(v, valid=False, reason=inc.reason) for k, v in values.items()}
        refs = {k: Reference(v) for k, v in values.items()}
        if not math.isfinite(inc.angular_acceleration_rad_s2):
            for k in ("angular_acceleration_rad_s2", "slip_velocity_m_s"):
                refs[k] = Reference(math.nan, valid=False, reason=inc.reason)
        return refs

    def tolerance_for(self, observable, params):
        if observable != "slip_velocity_m_s":
            return self.tolerances[observable]
        p = self.resolve(params)
        inc = th.incline(p["slope_deg"], p["friction"], p["rolling_friction"],
                         p["gravity_m_s2"], p["radius_m"])
        return Tolerance(SLIP_TOLERANCE_FRACTION * abs(inc.acceleration_m_s2) * self._duration(p),
                         "abs")


def slope_frame(scenario: Scenario) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(wall normal n, down-slope direction s, rolling axis n × s) of the first wall."""
    n = np.asarray(scenario.walls[0].normal, dtype=float)
    g = np.asarray(scenario.gravity_m_s2, dtype=float)
    s = g - (g @ n) * n
    s = s / np.linalg.norm(s)
    return n, s, np.cross(n, s)


def slope_observables(trajectory: Trajectory, scenario: Scenario) -> dict[str, float]:
    sphere = scenario.spheres[0]
    _, s, axis = slope_frame(scenario)
    rows = obs.sphere_rows(trajectory.particles, sphere.id)
    t = rows["t_s"].to_numpy()
    v = obs.along(rows, obs.VELOCITY, s)
    w = obs.along(rows, obs.ANGULAR_VELOCITY, axis)
    t0, t1 = FIT_WINDOW[0] * scenario.duration_s, FIT_WINDOW[1] * scenario.duration_s
    return {"acceleration_m_s2": obs.linear_fit(t, v, t0, t1).slope,
            "angular_acceleration_rad_s2": obs.linear_fit(t, w, t0, t1).slope,
            "slip_velocity_m_s": float(v[-1] - sphere.radius_m * w[-1])}
