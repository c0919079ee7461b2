"""Naive translations (``translation=naive``): the input a user would write from an engine's
manual for the scenario's physical words, so the pitfalls suite can run it beside the faithful
one (docs/engines.md#naive-translations).

A naive translation is stated as the *scenario the engine then effectively runs* (a wall given
the sphere's own material, e handed through the standard ln-e law, the manual's default clamping)
plus one sentence per manual default that changed something. The adapter plans that effective
scenario exactly as it plans a faithful one, so the native parameters it reports are the ones
the naive input really carries; the run keeps the scenario as written (its observables are
measured on the geometry the user meant), and its theory checks are ``not-comparable``: the
pitfalls table judges the run against the faithful variant's reference.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

from comparisons.pitfalls import NAIVE_NOTE_KEY
from own_solver.materials import lecture_normal_modulus, normal_compliance

from ..scenario import Material, Scenario

P = TypeVar("P")

#: native_parameters key of a naive run: what the naive input changed, sentence by sentence
#: (the pitfalls table reads it).
NAIVE_KEY = NAIVE_NOTE_KEY


@dataclass(frozen=True)
class NaiveInput:
    """The scenario a naive input makes the engine run, and why it differs (``notes``; empty
    when the engine's manual defaults already mean the scenario)."""

    scenario: Scenario
    notes: tuple[str, ...] = ()


def translate(scenario: Scenario, naive: Callable[[Scenario], NaiveInput],
              plan: Callable[[Scenario], P]) -> P:
    """``plan(scenario)``, or for ``translation=naive`` the plan of the effective scenario
    ``naive(scenario)`` with the scenario as written and the notes in its native parameters."""
    if scenario.translation != "naive":
        return plan(scenario)
    effective = naive(scenario)
    result: Any = plan(effective.scenario)
    notes = "; ".join(effective.notes) or "the manual's defaults mean this scenario"
    return dataclasses.replace(result, scenario=scenario,
                               native={**result.native, NAIVE_KEY: notes})


def _sphere_material(scenario: Scenario) -> Material:
    return scenario.material(scenario.spheres[0].material)


def wall_of_sphere_material(scenario: Scenario, rigid_only: bool = False) -> NaiveInput:
    """Every wall given the (first) sphere's own material, as a user does who writes one
    material for all types: against a rigid wall E* = E/(2(1−ν²)), half the rigid E/(1−ν²),
    so t_c is 2^{2/5} = 1.32 × and F_max 0.76 × the rigid-wall values (docs/engines.md
    #rigid-and-finite-walls)."""
    mat = _sphere_material(scenario)
    walls = tuple(w for w in scenario.walls
                  if w.material != mat.name and (scenario.material(w.material).rigid
                                                 or not rigid_only))
    if not walls:
        return NaiveInput(scenario)
    changed = {w.id for w in walls}
    new_walls = tuple(dataclasses.replace(w, material=mat.name) if w.id in changed else w
                      for w in scenario.walls)
    return NaiveInput(dataclasses.replace(scenario, walls=new_walls),
                      ("the wall is given the sphere's own E and ν (one material for every "
                       "type), so E* is half the rigid wall's",))


def standard_damping(scenario: Scenario) -> NaiveInput:
    """e handed over as it is: the engine's ln-e law ζ = −ln e/√(π² + ln²e), whatever the
    scenario's damping law (a clamped contact then rebounds with 0.5503 for 0.5)."""
    law = scenario.contact
    if law.damping_law == "standard" or law.restitution >= 1.0:
        return NaiveInput(scenario)
    return NaiveInput(dataclasses.replace(scenario, contact=dataclasses.replace(
        law, damping_law="standard")), (f"e = {law.restitution:g} is handed over as it is, so "
                                        "the standard ln-e law sets the damping",))


def default_tension(scenario: Scenario, switch: str) -> NaiveInput:
    """The manual's default: the dashpot may pull at the end of contact unless ``switch`` is
    given, so a scenario that clamps the force runs unclamped."""
    law = scenario.contact
    if law.tension_at_separation or law.restitution >= 1.0:
        return NaiveInput(scenario)
    return NaiveInput(dataclasses.replace(scenario, contact=dataclasses.replace(
        law, tension_at_separation=True)), (f"{switch} is left out (its default), so the "
                                            "dashpot pulls at the end of contact",))


def lecture_hertz(scenario: Scenario) -> NaiveInput:
    """The course's Hertz stiffness as printed, K_n = 2G*√(2R*)/(3(1−2ν*))√δ (docs/theory.md
    #lecture-stiffness-against-hertz-and-mindlin): standard Hertz with E* = G/(1−2ν) for two
    bodies of one material, expressed as each sphere material's E' = 2(1−ν²)·G/(1−2ν); a wall
    takes the sphere's material (averaging with a rigid wall's infinite G is impossible)."""
    if scenario.contact.normal_model != "hertz":
        return NaiveInput(scenario)
    sphere_names = {s.material for s in scenario.spheres}
    materials = tuple(
        dataclasses.replace(m, youngs_modulus_Pa=float(  # E' with (1−ν²)/E' = 1/(2 E*_lecture)
            2.0 * normal_compliance(1.0, m.poisson_ratio)
            * lecture_normal_modulus(m.youngs_modulus_Pa, m.poisson_ratio)))
        if m.name in sphere_names else m for m in scenario.materials)
    walls = wall_of_sphere_material(dataclasses.replace(scenario, materials=materials))
    return NaiveInput(walls.scenario, ("the lecture's Hertz stiffness with (1−2ν*) in the "
                                       "denominator (stiffer by (1−ν)/(1−2ν))", *walls.notes))


def combine(scenario: Scenario, *steps: Callable[[Scenario], NaiveInput]) -> NaiveInput:
    """The steps applied one after another, their notes in order."""
    notes: list[str] = []
    for step in steps:
        result = step(scenario)
        scenario, notes = result.scenario, notes + list(result.notes)
    return NaiveInput(scenario, tuple(notes))
