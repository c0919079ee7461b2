"""``periodic_compression``: a gas of spheres in a periodic cell is compressed isotropically by
a stress servo to a target mean stress and held there; the packing it jams into is compared
with the target and between engines (docs/contracts.md#periodic-cell).

Geometry. N spheres of radius R are placed at random (random sequential addition: uniform
centres, a proposal that overlaps a placed sphere through any periodic image is drawn again;
numpy's default generator seeded with ``seed``) in a cubic periodic cell whose side L₀ makes the
solid fraction ``initial_packing_fraction``, at rest, no gravity, no walls.

Loading. The scenario's servo (``Scenario.periodic``): every step the cell deforms on its three
axes at ε̇ = clip(g (p − p*)/p*, −ε̇_max, ε̇_max), p the mean Love–Weber stress of the contacts,
p* = ``target_mean_stress_Pa``, g = ``servo_gain_1_s``, ε̇_max = ``max_strain_rate_1_s``. The gas
is squeezed at min(g, ε̇_max) until it jams; the rate then falls with the error and the servo
holds the cell at p* to the end. The contact dashpots (``restitution``) bring the jammed packing
to rest; Cundall's local damping (``global_damping``) is off by default, since LIGGGHTS has
none (measured on own, seeds 1 and 3: the same target and statistics with 0.3). The run lasts
the time the gas needs at the top rate to reach random close packing,
ln(0.64/φ₀)/(3 min(g, ε̇_max)), plus ``hold_time_s``.

Observables (last frame, the same code for every engine; comparisons/homogenisation.py with the
cell's lengths, so a pair's branch is its minimum image whether or not the engine wrapped its
centres into the cell):

* ``mean_stress_Pa`` — the mean Love–Weber stress tr(Σ_c f_c ⊗ l_c)/(3V) of the contacts table,
  V = L_x L_y L_z from the cell table (the trace needs only the normal forces: a tangential
  force is normal to its branch);
* ``boundary_stress_Pa`` — the cell's stress as the engine's own boundary (its servo) measures
  it: the mean of ``sxx_Pa, syy_Pa, szz_Pa`` in the cell table;
* ``packing_fraction`` — Σ 4/3 π R_i³ / V (exact in a periodic cell);
* ``coordination_number`` — the mechanical coordination number 2 C'/N' after removing the
  rattlers (fewer than 2 contacts) iteratively (Thornton 2000; homogenisation.coordination);
* ``fabric_anisotropy`` — A = √(3/2 φ':φ') of the contact normals (homogenisation.fabric).

References. ``mean_stress_Pa`` and ``boundary_stress_Pa``: the target p* (1 %). The two must
also agree with each other, the Love–Weber identity of a cell in equilibrium (a row of kind
``theory:love-weber`` with ``boundary_stress_Pa`` as the reference, 0.1 %: the contacts table's
forces are the reported ones, k δ + c δ̇, the servo's the integrated ones, which differ only
while a dashpot works). ``fabric_anisotropy``: 0 — an isotropic compression of an isotropic gas
gives an isotropic fabric up to the sampling noise of C contact normals, whose RMS is exactly
1/√C (E[A²] = 3/2 · E[φ':φ'] and E[(n⊗n − I/3):(n⊗n − I/3)] = 2/3 for a uniform n); the
tolerance is three times that for the fewest contacts a jammed packing has, C = 2N (Z = 4).
``packing_fraction`` and ``coordination_number`` have no closed form (``theory:none``: compared
between engines); they are also shown against the random loose to random close packing range
0.55–0.64 and the isostatic bounds 4 (frictional, μ → ∞) to 6 (frictionless), both informative.

Cross-engine tolerances, from the spread over seeds (as ``settling``): the jammed packing is a
chaotic many-body state, so two engines' runs of one seed are as different as two seeds (own's
numpy and compiled paths, identical to round-off, end 1.3 % apart in packing fraction). Measured
on own_solver at the defaults (N = 128), seeds 1-8 (``SEED_SPREAD``): the relative standard
deviation σ of the packing fraction is 1.40 % (0.573-0.595), of the coordination number 2.45 %
(5.02-5.37), and the fabric anisotropy's standard deviation 0.0081 (0.027-0.052, mean 0.041).
Each tolerance is 3√2 σ rounded up, the bound a difference of two independent samples stays
within: packing fraction 6 %, coordination number 11 %; the fabric's is the larger of that
(0.035) and its theory tolerance (0.19 at N = 128). The mean stress ended at 9999.7-10000.2 Pa
(target 1e4) on all eight, within 1.1e-4 of it over the last five frames, the Love–Weber stress
equal to the boundary's to 1e-15. With ``global_damping=0.3`` (seeds 1-8) the packing fraction
was 0.568-0.592 and the coordination number 4.91-5.20; at 0.45 dt_crit (seeds 1-4, with it)
0.581-0.584 and 5.02-5.18: the same statistics. The other engines' adapters should re-measure
σ over their own runs when they add the case. Measured on YADE 2023.02a at the defaults, seeds
1-8: σ of the packing fraction 1.56 % (0.572-0.598), of the coordination number 1.82 %
(4.98-5.24), the fabric anisotropy's standard deviation 0.0106 (0.024-0.052, mean 0.040); the
mean stress ended at 10000.00-10001.3 Pa, the Love–Weber stress equal to the boundary's to
5.5e-16; every cross-engine check against own passed on all eight seeds. Its packing
fraction followed own's seed by seed (within 0.55 %, correlation 0.99 over the eight: the gas
sets much of it), its coordination and fabric did not (up to 5 % and 0.022 apart), so the
statement above holds for those two and is conservative for the first. Measured on LAMMPS
(22 Jul 2025, the PyPI wheel) at the defaults, seeds 1-8: σ of the packing fraction 1.55 %
(0.570-0.597), of the coordination number 2.51 % (4.99-5.37), the fabric anisotropy's standard
deviation 0.0178 (0.017-0.066, mean 0.041); the mean stress ended at 9999.9-10000.5 Pa, the
Love–Weber stress equal to the boundary's to 2e-8-5e-7 (its contacts table is recomputed after
the step's deformation, docs/engines.md#lammps-periodic-box); every cross-engine check against
own passed on all eight seeds. Measured on LIGGGHTS-PUBLIC 3.8.0 at the defaults, seeds 1-8: σ
of the packing fraction 1.06 % (0.576-0.593), of the coordination number 1.64 % (5.02-5.29),
the fabric anisotropy's standard deviation 0.0100 (0.026-0.051, mean 0.036); the mean stress
ended at 9999.87-10000.07 Pa, the Love–Weber stress equal to the boundary's to 2e-9-1e-7 (its
contacts table is recomputed after the step's deformation, as LAMMPS's,
docs/engines.md#liggghts-periodic-box); every cross-engine check against own passed on all
eight seeds.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from functools import lru_cache
from typing import Any

import numpy as np

from comparisons import homogenisation as hg
from comparisons.checks import Check, make_check
from comparisons.declarations import Notes
from own_solver.materials import sphere_volume
from own_solver.normal import hertz_tangent_stiffness
from own_solver.periodic import minimum_image

from ..errors import InputError
from ..scenario import PeriodicCell, Scenario, Sphere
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
    sphere_material,
    wall_material,
)

#: Random close packing of equal spheres: the densest a compressed gas jams into, which sets
#: the compression time of the run (the gas reaches it at the servo's top rate).
RANDOM_CLOSE_PACKING = 0.64
#: Random loose (0.55) to random close (0.64) packing of equal frictional spheres.
RANDOM_PACKING_RANGE = (0.55, 0.64)
#: Isostatic coordination numbers: d + 1 = 4 (infinite friction) and 2d = 6 (frictionless).
ISOSTATIC_RANGE = (4.0, 6.0)
#: Random sequential addition jams near 0.38; this keeps the placement quick.
MAX_INITIAL_PACKING_FRACTION = 0.35
#: Proposals per sphere before the placement gives up.
MAX_PROPOSALS = 100_000
#: The most loaded contact carries this multiple of the mean contact force of the loosest
#: jammed packing (force chains; measured up to 3.7, see ``default_dt``).
FORCE_CHAIN_FACTOR = 4.0
#: Contacts per sphere in the critical time step, all at the force-chain overlap (a bound
#: above the measured 9 at the mean overlap, see ``default_dt``).
MAX_CONTACTS = 8
#: The default time step, as a fraction of dt_crit (``default_dt`` says why not 0.5).
DT_FRACTION = 0.9
#: Frames per run (the observables use the last one; the cell table shows the compression).
FRAMES = 20
#: The expected mean overlap at the target may not exceed this fraction of R (Hertz with
#: small overlaps; beyond it the engines' laws part).
MAX_OVERLAP_RATIO = 0.05
#: The Love–Weber identity: the contacts table's stress against the boundary's (module
#: docstring: the reported and the integrated forces differ only while a dashpot works).
LOVE_WEBER_TOLERANCE = 1e-3
#: Pooled relative standard deviations over seeds 1-8 at the defaults, own_solver (measured,
#: module docstring); fabric_anisotropy: its standard deviation (it is checked as abs).
SEED_SPREAD = {"packing_fraction": 0.0140, "coordination_number": 0.0245,
               "fabric_anisotropy": 0.0081}

NO_THEORY = ("no closed form for the packing a compressed gas jams into; compared between "
             "engines only, with a statistical tolerance")
NO_CELL = "the engine wrote no cell table (its cell's lengths and stress)"


def _tolerance(sigma: float, kind: str = "rel") -> Tolerance:
    """3√2 σ rounded up to two significant figures."""
    value = 3.0 * math.sqrt(2.0) * sigma
    digits = 10.0 ** (math.floor(math.log10(value)) - 1)
    return Tolerance(math.ceil(value / digits) * digits, kind)


def mean_contact_force(mean_stress_Pa: float, radius_m: float, coordination: float,
                       packing_fraction: float) -> float:
    """The mean normal contact force of equal spheres at a mean stress p: from Love–Weber,
    p = tr(Σ f l)/(3V) with |l| = 2R, C = Z N/2 contacts and N = φ V/(4/3 π R³),
    f = 4π R² p / (Z φ)."""
    return 4.0 * math.pi * radius_m ** 2 * mean_stress_Pa / (coordination * packing_fraction)


def cell_length(n_particles: int, radius_m: float, packing_fraction: float) -> float:
    """The side of the cubic cell in which N spheres of radius R fill ``packing_fraction``."""
    return (n_particles * float(sphere_volume(radius_m)) / packing_fraction) ** (1.0 / 3.0)


@lru_cache(maxsize=8)
def random_gas(n_particles: int, radius_m: float, length_m: float, seed: int) -> np.ndarray:
    """N non-overlapping centres (N, 3) in the periodic cube [0, L)³ by random sequential
    addition (module docstring); None of them touch, through any image."""
    rng = np.random.default_rng(seed)
    placed = np.empty((n_particles, 3))
    reach2 = (2.0 * radius_m) ** 2
    for k in range(n_particles):
        for _ in range(MAX_PROPOSALS):
            x = rng.uniform(0.0, length_m, 3)
            d = minimum_image(placed[:k] - x, length_m)[0]
            if k == 0 or float(np.min(np.einsum("ij,ij->i", d, d))) > reach2:
                placed[k] = x
                break
        else:
            raise InputError("initial_packing_fraction", n_particles * float(
                sphere_volume(radius_m)) / length_m ** 3, "a gas loose enough to place every "
                f"sphere at random (at most {MAX_INITIAL_PACKING_FRACTION:g})")
    placed.flags.writeable = False
    return placed


class PeriodicCompression(Case):
    name = "periodic_compression"
    order = 95
    description = ("A gas of spheres in a periodic cell compressed isotropically by a stress "
                   "servo to a target mean stress, then held; the Love–Weber stress against "
                   "the target and the boundary's, packing, coordination and fabric compared "
                   "between engines (statistically).")
    common_defaults = {"radius_m": 0.001, "density_kg_m3": 2500.0, "youngs_modulus_Pa": 1e8,
                       "poisson_ratio": 0.3, "wall_poisson_ratio": 0.3, "restitution": 0.5,
                       "friction": 0.3, "gravity_m_s2": 0.0}
    own_parameters = (
        Parameter("n_particles", 128, "1", "number of spheres in the periodic cell",
                  kind="int", low=32, high=20_000, high_open=False),
        Parameter("target_mean_stress_Pa", 1e4, "Pa", "mean stress p* the servo compresses "
                  "the cell to and holds (compression positive)", low=0.0, low_open=True,
                  high=1e9, high_open=False),
        Parameter("initial_packing_fraction", 0.3, "1", "solid fraction of the random gas "
                  "the cell starts from", low=0.0, low_open=True,
                  high=MAX_INITIAL_PACKING_FRACTION, high_open=False),
        Parameter("servo_gain_1_s", 10.0, "1/s", "servo gain g: the strain rate is g (p - p*) "
                  "/ p*, at most max_strain_rate_1_s; too high a gain for the packing's wave "
                  "transit time oscillates", low=0.0, low_open=True, high=1e4),
        Parameter("max_strain_rate_1_s", 10.0, "1/s", "largest strain rate of the servo (the "
                  "gas is compressed at min(gain, this))", low=0.0, low_open=True, high=1e4),
        Parameter("hold_time_s", 0.02, "s", "time after the gas would reach random close "
                  "packing at the top rate: the servo's approach to p* and the hold",
                  low=0.0, low_open=True, high=100.0),
        Parameter("global_damping", 0.0, "1", "Cundall local damping coefficient (0: the "
                  "contact dashpots alone bring the packing to rest)", low=0.0, high=1.0,
                  high_open=True),
        Parameter("seed", 1, "1", "seed of the random gas (numpy default_rng)", kind="int",
                  low=0, high=2**32 - 1, high_open=False),
    )
    observables = (
        Observable("mean_stress_Pa", "Pa", "mean Love-Weber stress of the contacts at the end, "
                   "tr(sum f x l)/(3V), minimum-image branches, V the cell's volume"),
        Observable("boundary_stress_Pa", "Pa", "mean of the cell's diagonal stress as the "
                   "engine's boundary (servo) measures it at the end (cell table)"),
        Observable("packing_fraction", "1", "solid volume over the cell's volume at the end"),
        Observable("coordination_number", "1", "mechanical coordination number at the end: "
                   "2 C'/N' after removing rattlers (< 2 contacts) iteratively"),
        Observable("fabric_anisotropy", "1", "sqrt(3/2 phi':phi') of the contact normals' "
                   "fabric tensor at the end (0: isotropic)"),
    )
    tolerances = {"mean_stress_Pa": Tolerance(0.01), "boundary_stress_Pa": Tolerance(0.01),
                  "packing_fraction": _tolerance(SEED_SPREAD["packing_fraction"]),
                  "coordination_number": _tolerance(SEED_SPREAD["coordination_number"]),
                  "fabric_anisotropy": _tolerance(SEED_SPREAD["fabric_anisotropy"], "abs")}
    not_measured = {name: NO_CELL for name in ("mean_stress_Pa", "boundary_stress_Pa",
                                               "packing_fraction", "coordination_number",
                                               "fabric_anisotropy")}
    notes = Notes(
        physics="A random gas in a periodic cell is squeezed isotropically by a stress servo "
                "until it jams, then held at the target mean stress. The servo measures the "
                "contacts' Love–Weber stress; the packing is chaotic, so packing fraction, "
                "coordination and fabric are compared statistically between engines.",
        formula="p = tr(Σ_c f_c ⊗ l_c)/(3V) = p* (the target); Love–Weber stress = the "
                "boundary's; fabric anisotropy 0 ± 3/√(2N); packing 0.55–0.64 and "
                "coordination 4–6 (informative)")

    def focus(self, scenario, params):
        """None: one sphere of a random gas has no curve worth drawing or comparing (its
        trajectory is chaotic and its partners arbitrary); the cell's stress is the
        observable."""
        return None

    def theory_curves(self, params, scenario, focus):
        """None: the focus sphere's partner is arbitrary in a random gas."""
        return []

    # --- parameters ----------------------------------------------------------------------
    def validate(self, p: dict[str, Any]) -> None:
        if p["gravity_m_s2"] != 0.0:
            raise InputError("gravity_m_s2", p["gravity_m_s2"], "0 (a periodic cell has no "
                             "floor to settle on)")
        ratio = self.expected_mean_overlap(p) / p["radius_m"]
        if ratio > MAX_OVERLAP_RATIO:
            raise InputError("target_mean_stress_Pa", p["target_mean_stress_Pa"],
                             f"a stress whose mean Hertz overlap is at most "
                             f"{MAX_OVERLAP_RATIO:g} R (it is {ratio:.3g} R)",
                             "lower the target or stiffen the spheres (youngs_modulus_Pa)")

    # --- geometry ------------------------------------------------------------------------
    @staticmethod
    def initial_length(p: Mapping[str, Any]) -> float:
        return cell_length(p["n_particles"], p["radius_m"], p["initial_packing_fraction"])

    def expected_mean_overlap(self, p: Mapping[str, Any]) -> float:
        """The Hertz overlap of the mean contact force at the target, for the loosest jammed
        packing (Z = 4, φ = 0.55)."""
        c = contact_constants(p, "sphere_sphere")
        force = mean_contact_force(p["target_mean_stress_Pa"], p["radius_m"],
                                   ISOSTATIC_RANGE[0], RANDOM_PACKING_RANGE[0])
        return th.hertz_static_overlap(force, c.e_star, c.r_star)

    def expected_overlap(self, p: Mapping[str, Any]) -> float:
        """The largest overlap: ``FORCE_CHAIN_FACTOR`` times the mean contact force."""
        c = contact_constants(p, "sphere_sphere")
        force = FORCE_CHAIN_FACTOR * mean_contact_force(
            p["target_mean_stress_Pa"], p["radius_m"], ISOSTATIC_RANGE[0],
            RANDOM_PACKING_RANGE[0])
        return th.hertz_static_overlap(force, c.e_star, c.r_star)

    def _scenario(self, p, dt_s, duration_s, output_every) -> Scenario:
        length = self.initial_length(p)
        centres = random_gas(p["n_particles"], p["radius_m"], length, p["seed"])
        spheres = tuple(Sphere(k + 1, tuple(x), radius_m=p["radius_m"],
                               density_kg_m3=p["density_kg_m3"], material="sphere")
                        for k, x in enumerate(centres.tolist()))
        cell = PeriodicCell(lengths_m=(length, length, length),
                            target_mean_stress_Pa=p["target_mean_stress_Pa"],
                            servo_gain_1_s=p["servo_gain_1_s"],
                            max_strain_rate_1_s=p["max_strain_rate_1_s"])
        return Scenario(
            name=self.name, spheres=spheres, materials=(sphere_material(p), wall_material(p)),
            contact=contact_law(p), dt_s=dt_s, duration_s=duration_s,
            output_every=output_every, local_damping=p["global_damping"],
            max_overlap_m=self.expected_overlap(p), max_contacts=MAX_CONTACTS,
            force_dt=p["force_dt"], translation=p["translation"], periodic=cell,
            labels=(("case", self.name),))

    # --- time ----------------------------------------------------------------------------
    def time_scale(self, params):
        """The period of one sphere on one contact at the mean force of the target,
        π √(m*/S_n) (S_n the Hertz tangent stiffness; Hooke: k_n)."""
        p = params
        c = contact_constants(p, "sphere_sphere")
        if p["normal_model"] == "hooke":
            stiffness = p["normal_stiffness_N_m"]
        else:
            stiffness = float(hertz_tangent_stiffness(c.e_star, c.r_star,
                                                      self.expected_mean_overlap(p)))
        return math.pi * math.sqrt(c.m_star / stiffness)

    def default_dt(self, params, estimate):
        """``DT_FRACTION`` of dt_crit, which here assumes every sphere carries
        ``MAX_CONTACTS`` contacts at the force-chain overlap with their dashpots summed, while
        the packing has fewer on average (about 5) and most at the mean overlap. Measured on
        own_solver at the defaults (seeds 1-8): at most 9 contacts on a sphere, at the mean
        overlap about 8e-6 m — softer than the bound's 8 at 2.7e-5 m (Hertz stiffness grows as
        √δ: Σ √δ is 0.026 against 0.042 √m) —, the largest overlap 1.8-2.4e-5 m, and the same
        packing statistics at 0.45 dt_crit (module docstring)."""
        return DT_FRACTION * estimate.dt_crit_s

    def compression_time(self, p: Mapping[str, Any]) -> float:
        """The time the gas needs at the servo's top rate to reach random close packing."""
        rate = min(p["servo_gain_1_s"], p["max_strain_rate_1_s"])
        return math.log(RANDOM_CLOSE_PACKING / p["initial_packing_fraction"]) / (3.0 * rate)

    def default_duration(self, params, dt_s):
        return self.compression_time(params) + params["hold_time_s"]

    def output_every(self, params, dt_s):
        duration = self.run_duration(params, dt_s)
        return max(1, round(duration / dt_s / FRAMES))

    # --- observables ---------------------------------------------------------------------
    def observe(self, trajectory: Trajectory, scenario: Scenario,
                params: Mapping[str, Any]) -> dict[str, float]:
        return compression_observables(trajectory, scenario)

    def tolerance_for(self, observable: str, params: Mapping[str, Any]) -> Tolerance:
        """The fabric's: three times the RMS sampling noise of the fewest contacts (module
        docstring), or the spread over seeds where that is larger."""
        if observable == "fabric_anisotropy":
            noise = 3.0 / math.sqrt(2.0 * self.resolve(params)["n_particles"])
            return Tolerance(max(noise, self.tolerances[observable].value), "abs")
        return self.tolerances[observable]

    def theory(self, params):
        p = self.resolve(params)
        target = p["target_mean_stress_Pa"]
        none = Reference(math.nan, kind="theory:none", valid=False, reason=NO_THEORY)
        return {"mean_stress_Pa": Reference(target), "boundary_stress_Pa": Reference(target),
                "packing_fraction": none, "coordination_number": none,
                "fabric_anisotropy": Reference(0.0, reason="isotropic compression of an "
                                               "isotropic gas: an isotropic fabric up to the "
                                               "sampling noise 1/sqrt(C) of C contacts")}

    def checks(self, params, observables, engine, variant=None, models=None) -> list[Check]:
        """The rows against the references, the Love–Weber stress against the boundary's, and
        the informative packing and isostatic ranges."""
        rows = super().checks(params, observables, engine, variant, models)
        p = self.resolve(params)
        variant = variant or self.variant(p)
        outside = self.outside_theory(p)
        boundary = observables.get("boundary_stress_Pa")
        identity = Reference(math.nan if boundary is None else boundary,
                             kind="theory:love-weber", valid=not outside,
                             reason=outside or "the Love-Weber stress of a cell in equilibrium "
                             "is its boundary stress")
        rows.append(make_check(case=self.name, variant=variant, engine=engine,
                               observable="mean_stress_Pa",
                               value=observables.get("mean_stress_Pa", math.nan),
                               reference=identity, tolerance=Tolerance(LOVE_WEBER_TOLERANCE),
                               not_measured_reason=NO_CELL))
        for name, (low, high), kind, what in (
                ("packing_fraction", RANDOM_PACKING_RANGE, "theory:random-packing",
                 "random loose to random close packing of equal spheres"),
                ("coordination_number", ISOSTATIC_RANGE, "theory:isostatic",
                 "isostatic bounds, d + 1 (infinite friction) to 2d (frictionless)")):
            ref = Reference(0.5 * (low + high), kind=kind, valid=not outside,
                            reason=outside or f"{what}, a range a packing need not fall in",
                            informative=True)
            rows.append(make_check(case=self.name, variant=variant, engine=engine,
                                   observable=name, value=observables.get(name, math.nan),
                                   reference=ref, tolerance=Tolerance(0.5 * (high - low), "abs"),
                                   not_measured_reason=NO_CELL))
        return rows


# --- observables from the tables ---------------------------------------------------------------
def _last(table, t_s: float):
    return table[table["t_s"] == t_s]


def compression_observables(trajectory: Trajectory, scenario: Scenario) -> dict[str, float]:
    """The case's observables at the last time the cell table and the particles share
    (module docstring); NaN for all of them without a cell table."""
    nan = dict.fromkeys(("mean_stress_Pa", "boundary_stress_Pa", "packing_fraction",
                         "coordination_number", "fabric_anisotropy"), math.nan)
    cell = trajectory.cell
    if cell.empty:
        return nan
    common = set(cell["t_s"]) & set(trajectory.particles["t_s"])
    if not common:
        return nan
    t = max(common)
    row = _last(cell, t).iloc[-1]
    lengths = (float(row["lx_m"]), float(row["ly_m"]), float(row["lz_m"]))
    volume = lengths[0] * lengths[1] * lengths[2]
    particles = _last(trajectory.particles, t)
    contacts = hg.contact_set(particles, _last(trajectory.contacts, t), cell_m=lengths)
    radius = {s.id: s.radius_m for s in scenario.spheres}
    solid = float(sum(sphere_volume(radius[int(i)]) for i in particles["id"]))
    ids = particles["id"].to_numpy()
    fabric = hg.fabric(contacts)
    return {
        "mean_stress_Pa": hg.love_weber(contacts, volume).mean_Pa,
        "boundary_stress_Pa": float(row[["sxx_Pa", "syy_Pa", "szz_Pa"]].mean()),
        "packing_fraction": solid / volume,
        "coordination_number": hg.coordination(ids, contacts).mechanical,
        "fabric_anisotropy": fabric.anisotropy,
    }


__all__ = ["PeriodicCompression", "cell_length", "compression_observables",
           "mean_contact_force", "random_gas"]
