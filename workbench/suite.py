"""The default suite: every case's default variant and teaching variants, then the classic
teaching sweeps, in the order a reader meets them in the report.

The sweeps (each a list of parameter overrides of one case):

* restitution in three arms at zero gravity, e = 0.1 ... 1: tension allowed with the standard
  law (measured e = e, the identity), clamped with the standard law (the inflated e of
  physics.md §2: 0.5 -> 0.5503) and clamped with ``clamp_corrected`` (the identity again);
* incline acceleration against friction across the roll/slide threshold tan(theta) = 3.5 mu;
* Hertz contact time against impact speed: t_c ∝ v^(-1/5);
* time-step convergence of the Hertz impact: the error of F_max and delta_max against dt shows
  velocity Verlet's second order;
* a time step above the critical one (a teaching variant of elastic_impact): the run blows up,
  the blow-up is detected, and the variant's check passes because it expects ``unstable``.
"""

from __future__ import annotations

from typing import Any

from .cases import all_cases

RESTITUTION_VALUES = ("0.1", "0.3", "0.5", "0.7", "0.9", "1.0")
RESTITUTION_ARMS = (
    {"damping_law": "standard", "tension_at_separation": "true"},
    {"damping_law": "standard", "tension_at_separation": "false"},
    {"damping_law": "clamp_corrected", "tension_at_separation": "false"},
)
FRICTION_VALUES = ("0.05", "0.1", "0.15", "0.2", "0.3", "0.5")
IMPACT_SPEEDS = ("0.1", "0.3", "1.0", "3.0", "10.0")
DT_FRACTIONS = ("0.1", "0.05", "0.025", "0.0125")


def teaching_sweeps() -> dict[str, list[dict[str, str]]]:
    """case name -> the overrides of its teaching sweeps."""
    restitution = [{"gravity_m_s2": "0.0", "drop_height_m": "0.0", "restitution": e, **arm}
                   for arm in RESTITUTION_ARMS for e in RESTITUTION_VALUES]
    friction = [{"friction": mu} for mu in FRICTION_VALUES]
    speed = [{"geometry": "sphere_wall", "velocity_m_s": v} for v in IMPACT_SPEEDS]
    convergence = [{"geometry": "sphere_wall", "dt_fraction": f} for f in DT_FRACTIONS]
    return {"elastic_impact": speed + convergence, "restitution_drop": restitution,
            "friction_slope": friction}


def default_suite() -> list[tuple[str, list[dict[str, Any]]]]:
    """(case name, list of parameter overrides), one entry per case; ``{}`` is the default.
    A sweep point equal to a variant already listed is not run twice."""
    sweeps = teaching_sweeps()
    suite = []
    for case in all_cases():
        variants: list[dict[str, Any]] = []
        seen: set[str] = set()
        for overrides in [{}, *case.teaching_variants, *sweeps.get(case.name, [])]:
            label = case.variant(case.resolve(overrides))
            if label not in seen:
                seen.add(label)
                variants.append(dict(overrides))
        suite.append((case.name, variants))
    return suite
