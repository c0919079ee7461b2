"""``bonded_beam_break``: a straight chain of bonded spheres, loaded at the tip until the first
bond breaks (docs/theory.md#parallel-bonds).

``n_spheres`` spheres of radius R touch along +x (bond length L_b = 2R, N = n_spheres − 1
parallel bonds of radius R̄ = ``bond_radius_ratio``·R); sphere 1 (the root) is fixed (clamped).
One piecewise-linear Load on the tip sphere — along +y (``cantilever``) or +x (``tension``) —
ramps from 0 to ``tip_load_N`` at ``load_rate_N_s``, is held for HOLD_PERIODS periods of the
chain's first natural mode (the local damping ``global_damping`` has then removed the kinetic
energy), and then ramps on at the same rate until the first bond breaks; the run ends when the
force is BREAK_MARGIN above the predicted break load. No gravity.

Automatic defaults (``auto``): ``tip_load_N`` = half the predicted first-break load;
``load_rate_N_s`` = that load over RAMP_PERIODS first-mode periods (a quasi-static ramp: the
lag of a damped oscillator behind a ramp is 2ζ/(ω T_ramp) ≈ 0.1 %). The time step is half the
critical step (bond stiffness, Gershgorin); with the defaults (10 glass-sized spheres, E_b = 1 GPa,
σ_c = τ_c = 1 MPa) the cantilever takes about 110 000 steps, the tension run far fewer. The
number of steps grows as n_spheres² in bending.

References: the exact discrete chain formula (and, informative, Euler–Bernoulli) for the tip
deflection at the end of the hold; the first-break load σ_c A in tension, the
Potyondy–Cundall bending break σ_c I/(R̄ (N − ½) L_b) at the root in bending (the shear
criterion τ_c A does not govern with the defaults: 68× higher); the root bond (index 0) breaks
first in bending, while in tension every bond carries the same force (ties: not compared).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from comparisons import observables as obs
from comparisons.declarations import Curve, Notes
from own_solver.bonds import section_properties

from ..errors import InputError
from ..scenario import Bond, BondMaterial, Load, Scenario, Sphere
from ..trajectory import Trajectory
from . import theory as th
from .base import (
    PHYSICAL,
    Case,
    Observable,
    Parameter,
    Reference,
    Tolerance,
    contact_law,
    sphere_mass,
    sphere_material,
)

HOLD_FRACTION = 0.5  # auto tip_load_N = HOLD_FRACTION × predicted first-break load
RAMP_PERIODS = 45.0  # auto rate: 0 → predicted break load in RAMP_PERIODS first-mode periods
HOLD_PERIODS = 10.0  # hold at tip_load_N for this many first-mode periods
BREAK_MARGIN = 0.15  # the run ends when the load is (1 + BREAK_MARGIN) × the break load
DT_FRACTION = 0.5  # default time step as a fraction of dt_crit
OUTPUTS_PER_PERIOD = 25

#: The engines' bond failure models (Engine.models["bond_failure"]) this case knows: the
#: Potyondy–Cundall criterion of its reference, an additive interaction of the loads (LAMMPS
#: BPM), or force-only failure (the bending moment never breaks a bond: YADE CohFrictPhys).
REFERENCE_BOND_FAILURE = "potyondy_cundall"


class BondedBeamBreak(Case):
    name = "bonded_beam_break"
    order = 40
    description = ("A clamped chain of parallel-bonded spheres loaded at the tip (bending or "
                   "tension): static tip deflection, then the load and place of the first "
                   "bond break.")
    common_defaults = {"radius_m": 0.01, "density_kg_m3": 2500.0, "youngs_modulus_Pa": 1e9,
                       "poisson_ratio": 0.25, "wall_poisson_ratio": 0.25, "restitution": 1.0,
                       "friction": 0.0, "gravity_m_s2": 0.0}
    own_parameters = (
        Parameter("n_spheres", 10, "1", "number of spheres in the chain (n_spheres − 1 bonds)",
                  kind="int", low=2, high=200, high_open=False),
        Parameter("bond_youngs_modulus_Pa", 1e9, "Pa", "Young's modulus of the bond beam "
                  "(k_n = E_b/L_b per area)", low=0.0, low_open=True,
                  high=PHYSICAL["modulus"]),
        Parameter("bond_poisson_ratio", 0.25, "1", "Poisson's ratio of the bond beam "
                  "(k_s = G_b/L_b per area)", low=-1.0, high=0.5, low_open=True),
        Parameter("bond_tensile_strength_Pa", 1e6, "Pa", "tensile strength sigma_c: break when "
                  "F_n/A + |M_b| R/I >= sigma_c", low=0.0, low_open=True,
                  high=PHYSICAL["modulus"]),
        Parameter("bond_shear_strength_Pa", 1e6, "Pa", "shear strength tau_c: break when "
                  "|F_s|/A + |M_t| R/J >= tau_c", low=0.0, low_open=True,
                  high=PHYSICAL["modulus"]),
        Parameter("bond_radius_ratio", 1.0, "1", "bond radius over sphere radius", low=0.0,
                  high=1.0, low_open=True, high_open=False),
        Parameter("load_mode", "cantilever", "", "cantilever: transverse tip force; tension: "
                  "tip force along the chain", kind="choice", choices=("cantilever", "tension")),
        Parameter("tip_load_N", None, "N", "force held while the deflection is measured (auto: "
                  "half the predicted first-break load)", low=0.0, low_open=True,
                  high=PHYSICAL["force"], optional=True),
        Parameter("load_rate_N_s", None, "N/s", "rate of both load ramps (auto: quasi-static, "
                  "from the chain's first natural frequency)", low=0.0, low_open=True,
                  high=PHYSICAL["force"], optional=True),
        Parameter("global_damping", 0.7, "1", "Cundall local damping coefficient of the "
                  "spheres", low=0.0, high=1.0, high_open=True),
    )
    observables = (
        Observable("tip_deflection_m", "m", "tip displacement along the load at the last "
                   "output row of the hold (cantilever: deflection; tension: elongation)"),
        Observable("break_load_N", "N", "applied tip force at the first bonds-table time with "
                   "a bond not intact"),
        Observable("broken_bond_index", "1", "index of the first broken bond, 0 at the root"),
    )
    tolerances = {"tip_deflection_m": Tolerance(0.01), "break_load_N": Tolerance(0.02),
                  "broken_bond_index": Tolerance(0.0, "abs")}
    not_measured = {"tip_deflection_m": "the run did not reach the end of the hold",
                    "break_load_N": "no bond broke before the end of the run",
                    "broken_bond_index": "no bond broke before the end of the run"}
    teaching_variants = ({"load_mode": "tension"},)
    notes = Notes(
        physics="A straight chain of N spheres joined by parallel bonds (Potyondy & Cundall "
                "2004), root clamped. The tip force ramps up, is held until the motion has died "
                "out (tip deflection), then ramps on until the first bond breaks.",
        formula="δ_tip = P (N L_b)³ / (3 E I) · (1 − 1/(4N²)) + N P / (G A / L_b);  "
                "tension: F_break = σ_c A;  bending: σ = F_n/A + |M| R̄ / I ≥ σ_c at the root")

    def validate(self, p: dict[str, Any]) -> None:
        if p["gravity_m_s2"] != 0.0:
            raise InputError("gravity_m_s2", p["gravity_m_s2"], "0 in bonded_beam_break (the "
                             "references are for the tip load alone)")
        if p["tip_load_N"] is not None and p["tip_load_N"] >= self.break_load(p)[0]:
            raise InputError("tip_load_N", p["tip_load_N"],
                             f"less than the predicted first-break load "
                             f"{self.break_load(p)[0]:.6g} N (the deflection is measured "
                             "before the break)")

    # --- the chain -----------------------------------------------------------------------
    def chain(self, p: Mapping[str, Any]) -> dict[str, float]:
        r = p["radius_m"]
        return {"n_bonds": p["n_spheres"] - 1, "bond_length_m": 2.0 * r,
                "bond_radius_m": p["bond_radius_ratio"] * r,
                "E": p["bond_youngs_modulus_Pa"], "nu": p["bond_poisson_ratio"]}

    def break_load(self, p: Mapping[str, Any]) -> tuple[float, str]:
        """(predicted first-break load, governing criterion: tension | bending | shear)."""
        c = self.chain(p)
        if p["load_mode"] == "tension":
            return th.tension_break_load(p["bond_tensile_strength_Pa"], c["bond_radius_m"]), \
                "tension"
        bend = th.bending_break_load(p["bond_tensile_strength_Pa"], c["bond_radius_m"],
                                     c["n_bonds"], c["bond_length_m"])
        shear = th.shear_break_load(p["bond_shear_strength_Pa"], c["bond_radius_m"])
        return (bend, "bending") if bend <= shear else (shear, "shear")

    def first_mode(self, p: Mapping[str, Any]) -> float:
        """First natural angular frequency (rad/s) of the chain in the load's mode."""
        c = self.chain(p)
        m = sphere_mass(p)
        return th.chain_natural_frequency(p["load_mode"], c["n_bonds"], c["bond_length_m"],
                                          c["E"], c["nu"], c["bond_radius_m"], m,
                                          0.4 * m * p["radius_m"] ** 2)

    def load_program(self, p: Mapping[str, Any]) -> dict[str, float]:
        """hold load, rate, end of the first ramp, end of the hold, predicted break time, end."""
        period = 2.0 * math.pi / self.first_mode(p)
        p_break, _ = self.break_load(p)
        hold = p["tip_load_N"] if p["tip_load_N"] is not None else HOLD_FRACTION * p_break
        rate = p["load_rate_N_s"] or p_break / (RAMP_PERIODS * period)
        t_ramp = hold / rate
        t_hold = t_ramp + HOLD_PERIODS * period
        t_break = t_hold + (p_break - hold) / rate
        return {"hold_N": hold, "rate_N_s": rate, "ramp_end_s": t_ramp, "hold_end_s": t_hold,
                "break_s": t_break, "end_s": t_break + BREAK_MARGIN * p_break / rate,
                "period_s": period}

    def time_scale(self, params):
        return 2.0 * math.pi / self.first_mode(params)

    def default_dt(self, params, estimate):
        return DT_FRACTION * estimate.dt_crit_s

    def default_duration(self, params, dt_s):
        return self.load_program(params)["end_s"]

    def output_every(self, params, dt_s):
        return max(1, int(self.time_scale(params) / (OUTPUTS_PER_PERIOD * dt_s)))

    def _scenario(self, p, dt_s, duration_s, output_every) -> Scenario:
        n, r = p["n_spheres"], p["radius_m"]
        spheres = tuple(Sphere(k + 1, (2.0 * r * k, 0.0, 0.0), radius_m=r,
                               density_kg_m3=p["density_kg_m3"], material="sphere",
                               fixed=(k == 0)) for k in range(n))
        bonds = tuple(Bond(k, k + 1) for k in range(1, n))
        prog = self.load_program(p)
        t_end = max(duration_s, prog["hold_end_s"] * (1.0 + 1e-9))
        load = Load(sphere_id=n,
                    direction=(0.0, 1.0, 0.0) if p["load_mode"] == "cantilever"
                    else (1.0, 0.0, 0.0),
                    times_s=(0.0, prog["ramp_end_s"], prog["hold_end_s"], t_end),
                    forces_N=(0.0, prog["hold_N"], prog["hold_N"],
                              prog["hold_N"] + prog["rate_N_s"] * (t_end - prog["hold_end_s"])))
        bm = BondMaterial(p["bond_youngs_modulus_Pa"], p["bond_poisson_ratio"],
                          p["bond_tensile_strength_Pa"], p["bond_shear_strength_Pa"],
                          p["bond_radius_ratio"])
        return Scenario(
            name=self.name, spheres=spheres, materials=(sphere_material(p),),
            contact=contact_law(p), dt_s=dt_s, duration_s=duration_s, output_every=output_every,
            bonds=bonds, bond_material=bm, loads=(load,), local_damping=p["global_damping"],
            max_overlap_m=p["bond_tensile_strength_Pa"] / p["bond_youngs_modulus_Pa"] * 2.0 * r,
            force_dt=p["force_dt"], translation=p["translation"], labels=(("case", self.name),))

    # --- observables and references ------------------------------------------------------
    def observe(self, trajectory: Trajectory, scenario: Scenario,
                params: Mapping[str, Any]) -> dict[str, float]:
        return beam_observables(trajectory, scenario)

    def theory(self, params):
        p = self.resolve(params)
        c = self.chain(p)
        hold = self.load_program(p)["hold_N"]
        if p["load_mode"] == "cantilever":
            delta = th.chain_tip_deflection(hold, c["n_bonds"], c["bond_length_m"], c["E"],
                                            c["nu"], c["bond_radius_m"])
        else:
            area = section_properties(c["bond_radius_m"])[0]
            delta = c["n_bonds"] * hold * c["bond_length_m"] / (c["E"] * area)
        p_break, criterion = self.break_load(p)
        if criterion == "bending":
            index = Reference(0.0)
        else:
            index = Reference(math.nan, valid=False, reason=(
                f"ties: in {criterion} every bond carries the same force, so theory does not "
                "fix which bond breaks first"))
        return {"tip_deflection_m": Reference(delta), "break_load_N": Reference(p_break),
                "broken_bond_index": index}

    def extra_references(self, params):
        p = self.resolve(params)
        if p["load_mode"] != "cantilever":
            return []
        c = self.chain(p)
        hold = self.load_program(p)["hold_N"]
        eb = th.euler_bernoulli_tip_deflection(hold, c["n_bonds"] * c["bond_length_m"], c["E"],
                                               c["bond_radius_m"])
        exact = th.chain_tip_deflection(hold, c["n_bonds"], c["bond_length_m"], c["E"], c["nu"],
                                        c["bond_radius_m"])
        why = (f"the continuum beam is only the limit of the {c['n_bonds']}-bond chain, whose "
               f"exact deflection (discreteness and shear included) is {exact / eb:.5g} x "
               "delta_EB")
        return [("tip_deflection_m", Reference(eb, kind="theory:euler-bernoulli",
                                               informative=True, reason=why))]

    def model_differences(self, params, models):
        """The bending break and the bond that breaks are Potyondy–Cundall's: an engine whose
        bonds fail otherwise (its declared ``bond_failure``) is not comparable there. Tension
        breaks every criterion alike (σ = F_n/A)."""
        p = self.resolve(params)
        failure = models.get("bond_failure")
        if p["load_mode"] != "cantilever" or failure is None \
                or failure.name == REFERENCE_BOND_FAILURE:
            return {}
        why = (f"{failure.description}; the reference is the Potyondy–Cundall bending break "
               "(separate σ and τ limits)")
        if failure.name == "additive":
            c = self.chain(p)
            additive = th.additive_break_load(p["bond_tensile_strength_Pa"],
                                              p["bond_shear_strength_Pa"], c["bond_radius_m"],
                                              c["n_bonds"], c["bond_length_m"])
            return {"break_load_N": f"{why}; the additive criterion predicts {additive:.6g} N "
                                    "here"}
        return {"break_load_N": why,
                "broken_bond_index": f"{failure.description}; every bond carries the same "
                                     "shear force, so theory does not fix which breaks first"}

    def theory_curves(self, params, scenario, focus):
        """The static load–deflection line of the reference, δ = P · δ_ref/P_hold."""
        p = self.resolve(params)
        reference = self.theory(p)["tip_deflection_m"].value
        hold = self.load_program(p)["hold_N"]
        if not (math.isfinite(reference) and hold > 0):
            return []
        top = (1.0 + BREAK_MARGIN) * self.break_load(p)[0]
        loads = [top * k / 49 for k in range(50)]
        label = "exact discrete chain" if p["load_mode"] == "cantilever" else "N L_b / (E A)"
        return [Curve("load-deflection", "theory (static, linear)",
                      [x * reference / hold for x in loads], loads,
                      f"theory: δ = P·{reference / hold:.4g} m/N ({label}, {reference:.4g} m at "
                      f"{hold:.4g} N)")]


def beam_observables(trajectory: Trajectory, scenario: Scenario) -> dict[str, float]:
    load = scenario.loads[0]
    hold_end = load.times_s[2]
    # the last row at or before the end of the hold (the load is constant over the hold;
    # interpolating across its end would mix in the second ramp)
    rows = obs.sphere_rows(trajectory.particles, load.sphere_id)
    held = rows[rows["t_s"] <= hold_end * (1.0 + 1e-12)]
    deflection = (obs.displacement(trajectory.particles, load.sphere_id,
                                   float(held["t_s"].iloc[-1]), load.direction)
                  if len(held) else math.nan)
    t_break, pairs = obs.first_break(trajectory.bonds)
    index = {(min(b.i, b.j), max(b.i, b.j)): k for k, b in enumerate(scenario.bonds)}
    found = [index[pair] for pair in pairs if pair in index]
    return {"tip_deflection_m": deflection,
            "break_load_N": load.magnitude_N(t_break) if math.isfinite(t_break) else math.nan,
            "broken_bond_index": float(min(found)) if found else math.nan}
