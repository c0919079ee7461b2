"""``settling``: N spheres dropped from a jittered cubic lattice settle under gravity in an open
box; the bed they form is compared between engines statistically
(docs/engines.md#throughput-benchmark set-up).

Geometry. n = the smallest integer with n³ ≥ ``n_particles``; the spheres fill an n × n × n cubic
lattice of spacing a = ``lattice_spacing_m`` from the bottom layer up, row by row (so N = n³ is
the full cube of docs/engines.md#throughput-benchmark and any other N leaves the top layer partly
filled). Centres sit at
((i + ½) a, (j + ½) a, (k + ½) a), each coordinate jittered uniformly by ±``jitter`` (a − 2R)/2
(numpy's default generator seeded with ``seed``), so no two spheres and no sphere and wall touch
at the start. The box is five rigid planar walls, axis-aligned: the floor z = 0 and the side walls
x = 0, x = n a, y = 0, y = n a; the top is open. Gravity is −z.

Defaults (docs/engines.md#throughput-benchmark): R = 1 mm, ρ = 2500 kg/m³, E = 1e7 Pa, ν = 0.3, e =
0.5, μ = 0.5, Hertz,
rigid walls, a = 2.2 mm, N = 1000; dt = 1e-5 s (see ``default_dt``); the run lasts the free-fall
time of the top of the lattice plus ``SETTLE_TIME_S`` (0.25 s at N = 1000); a frame every 10 ms.

Expected overlap (for the Hertz stiffness in dt_crit, ``max_overlap_m``): the static overlap of a
sphere–sphere contact carrying ``FORCE_CHAIN_FACTOR`` (4) times the weight of the sphere column
above a floor sphere (n_z m g, n_z the number of lattice layers): 8.6 µm at N = 1000, 13.6 µm at
N = 8000. The factor is measured: the largest sphere–sphere overlap in the settled beds at
N = 1000 (LAMMPS and YADE contact tables, seeds 1–4) is 6.7–8.3 µm, i.e. a contact under up to
3.9 column weights (force chains); sphere–wall overlaps are half that. The default time step
stays within half of dt_crit up to N ≈ 10^4 and is reduced beyond (``default_dt``).

Observables (from the last frame, walls excluded, the same code for every engine):

* ``bed_height_m`` — the 0.95 quantile of the sphere tops z + R (the free surface is rough, so a
  quantile, not the maximum);
* ``mean_height_m`` — the mean centre height (half the height of a uniform bed; it averages
  every sphere, so it is the least noisy measure of the bed's compaction);
* ``packing_fraction`` — solid volume fraction in the interior box two diameters from every wall
  and from the floor, up to two diameters below ``bed_height_m`` (each sphere's share inside the
  box counted by a regular 24³ grid over the sphere); NaN when that box is empty (a lattice
  narrower than about 5 diameters);
* ``coordination_number`` — sphere–sphere contacts (centre distance < R_i + R_j) per sphere,
  2 N_c / N over all spheres (rattlers and the free surface included);
* ``settling_time_s`` — the first time the kinetic energy (translational + rotational) falls
  below 1 % of the potential energy released by the whole settling, log-interpolated between the
  10 ms frames (the collapse of the bed; it is about 0.075 s at N = 1000);
* ``kinetic_energy_ratio`` — kinetic energy at the end over the potential energy released,
  KE(t_end) / (PE(0) − PE(t_end)): how settled the bed is.

References: there is no closed form for a poured bed, so the bed observables have a
``theory:none`` reference (not-comparable against theory; compared between engines with the
tolerances below, comparisons/pairwise.py); ``packing_fraction`` is also checked against the
random-packing range 0.55–0.64 (random loose to random close packing of frictional spheres,
``theory:random-packing``), and ``kinetic_energy_ratio`` against 0 (at rest). Single-sphere
curves are not compared (the case declares its focus not comparable: ``Settling.focus``).

Tolerances (statistical). The engines' beds diverge from round-off on (a chaotic many-body
system), so two engines' runs of the same seed are as different as two seeds: each run is an
independent sample of the same bed statistics. Measured at N = 1000 on LIGGGHTS, LAMMPS and YADE
with seeds 1-4 (12 runs), the pooled relative standard deviations σ are: bed height 0.51 %, mean
height 0.34 %, packing fraction 0.85 %, coordination number 0.89 %, settling time 3.0 % (the
largest difference of any two of the 12 runs: 1.9 %, 1.2 %, 2.6 %, 3.2 %, 11.9 %). A difference
of two independent samples has σ√2, so each tolerance is 3√2 σ rounded up: bed height 2.5 %,
mean height 1.5 %, packing fraction 4 %, coordination number 5 %, settling time 15 % (σ from 12
samples is itself uncertain by about 20 %). Tighter bounds (1 % on the bed height) would fail
between correct engines about one pair in ten. The residual kinetic energy at the end spans two
decades between seeds and engines (1e-6 to 1.3e-4 of the energy released): it is checked only
against "at rest" (reference 0, abs tolerance 1e-3, which also checks that the run was long
enough), and between engines with the same abs tolerance.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from comparisons.checks import Check, make_check
from comparisons.declarations import Notes
from own_solver.materials import sphere_volume

from ..errors import InputError
from ..scenario import Scenario, Sphere, Wall
from ..trajectory import Trajectory
from . import theory as th
from .base import (
    PHYSICAL,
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

#: docs/engines.md#throughput-benchmark: the throughput set-up's time step.
DEFAULT_DT_S = 1e-5
#: ... within this fraction of dt_crit (``Settling.default_dt`` says why it is not 0.5).
DT_FRACTION = 0.9
#: Simulated time after the top of the lattice would have reached the floor in free fall.
SETTLE_TIME_S = 0.2
#: Seconds of simulated time between frames.
FRAME_INTERVAL_S = 0.01
#: The most loaded static contact carries this multiple of the column weight (force chains;
#: measured up to 3.9 at N = 1000, see the module docstring).
FORCE_CHAIN_FACTOR = 4.0
#: The most contacts (walls included) one sphere carries in the bed (measured: 8 in the settled
#: beds of seeds 1 and 2 at N = 1000, own_solver; an impact during the fall has fewer).
MAX_CONTACTS = 8
#: The packing-fraction box keeps this many diameters from every wall, the floor and the top.
WALL_MARGIN_DIAMETERS = 2.0
#: Bed height: this quantile of the sphere tops.
BED_QUANTILE = 0.95
#: Grid points per axis over a sphere's bounding cube for its share inside the sampling box.
VOLUME_GRID = 24
#: settling_time_s: KE below this fraction of the released potential energy.
SETTLED_FRACTION = 0.01
#: kinetic_energy_ratio: the bed counts as settled (at rest) below this.
AT_REST_RATIO = 1e-3
#: Random packing of equal frictional spheres: random loose (0.55) to random close (0.64).
RANDOM_PACKING_RANGE = (0.55, 0.64)
MAX_PARTICLES = 1_000_000

CURVES_NOT_COMPARABLE = (
    "one sphere's force, overlap and velocity in a settling bed are chaotic: engines diverge "
    "from round-off on, so single-sphere curves are not compared; the bed statistics are")
NO_THEORY = ("no closed form for a poured bed; compared between engines only, with a "
             "statistical tolerance")


def lattice_size(n_particles: int) -> int:
    """The smallest n with n³ ≥ n_particles (integer arithmetic, no cube-root round-off)."""
    n = max(1, round(n_particles ** (1.0 / 3.0)))
    while n ** 3 < n_particles:
        n += 1
    while n > 1 and (n - 1) ** 3 >= n_particles:
        n -= 1
    return n


class Settling(Case):
    name = "settling"
    order = 90
    description = ("N spheres dropped from a jittered cubic lattice settle under gravity in an "
                   "open box of five walls; bed height, packing, coordination and kinetic "
                   "energy compared between engines (statistically). Also the `bench` scenario.")
    common_defaults = {"radius_m": 0.001, "density_kg_m3": 2500.0, "youngs_modulus_Pa": 1e7,
                       "poisson_ratio": 0.3, "wall_poisson_ratio": 0.3, "restitution": 0.5,
                       "friction": 0.5, "gravity_m_s2": 9.81}
    own_parameters = (
        Parameter("n_particles", 1000, "1", "number of spheres; they fill the smallest n x n x "
                  "n lattice with n^3 >= N from the bottom layer up", kind="int", low=1,
                  high=MAX_PARTICLES, high_open=False),
        Parameter("lattice_spacing_m", 0.0022, "m", "centre spacing of the initial cubic "
                  "lattice (> 2 radius_m); the box is n spacings wide", low=0.0, low_open=True,
                  high=PHYSICAL["length"]),
        Parameter("jitter", 0.9, "1", "each initial coordinate is jittered uniformly by "
                  "+-jitter (spacing - 2 radius)/2", low=0.0, high=1.0, high_open=True),
        Parameter("seed", 1, "1", "seed of the jitter (numpy default_rng)", kind="int", low=0,
                  high=2**32 - 1, high_open=False),
    )
    observables = (
        Observable("bed_height_m", "m", f"{BED_QUANTILE:g} quantile of the sphere tops z + R "
                   "at the end (floor at z = 0)"),
        Observable("mean_height_m", "m", "mean sphere centre height at the end"),
        Observable("packing_fraction", "1", "solid fraction at the end in the box "
                   f"{WALL_MARGIN_DIAMETERS:g} diameters inside the side walls, above the floor "
                   "and below the bed height"),
        Observable("coordination_number", "1", "sphere-sphere contacts (overlap > 0) per "
                   "sphere at the end, 2 N_c / N, walls excluded, every sphere counted"),
        Observable("settling_time_s", "s", "first time the kinetic (incl. rotational) "
                   f"energy falls below {SETTLED_FRACTION:g} of the potential energy released, "
                   "KE(t) < f (PE(0) - PE(end)), log-interpolated between frames"),
        Observable("kinetic_energy_ratio", "1", "kinetic (incl. rotational) energy at the end "
                   "over the potential energy released, KE(end) / (PE(0) - PE(end))"),
    )
    # 3 sqrt(2) sigma, rounded up, sigma the pooled relative spread of 12 runs at N = 1000
    # (LIGGGHTS, LAMMPS, YADE x seeds 1-4); see the module docstring.
    tolerances = {"bed_height_m": Tolerance(0.025), "mean_height_m": Tolerance(0.015),
                  "packing_fraction": Tolerance(0.04),
                  "coordination_number": Tolerance(0.05),
                  "settling_time_s": Tolerance(0.15),
                  "kinetic_energy_ratio": Tolerance(AT_REST_RATIO, "abs")}
    not_measured = {"packing_fraction": "the interior sampling box is empty (lattice too "
                                        "narrow or bed too low)",
                    "settling_time_s": "the kinetic energy never fell below the threshold"}
    notes = Notes(
        physics="N spheres fall from a jittered cubic lattice into an open box and settle "
                "into a random bed. The bed is chaotic: engines diverge from round-off on, so "
                "each run is an independent sample of the same bed statistics, and they are "
                "compared statistically (tolerances 3√2 σ of 12 measured runs), not sphere by "
                "sphere.",
        formula="no closed form for a poured bed; packing fraction within random loose to "
                "random close packing, 0.55–0.64; kinetic energy at the end ≈ 0 (at rest)")

    def focus(self, scenario, params):
        """The first sphere, its curves declared not comparable between engines (chaos)."""
        focus = super().focus(scenario, params)
        return None if focus is None else dataclasses.replace(
            focus, not_comparable=CURVES_NOT_COMPARABLE)

    # --- parameters ----------------------------------------------------------------------
    def validate(self, p: dict[str, Any]) -> None:
        if p["lattice_spacing_m"] <= 2.0 * p["radius_m"]:
            raise InputError("lattice_spacing_m", p["lattice_spacing_m"],
                             f"more than 2 radius_m = {2.0 * p['radius_m']!r} m (the spheres "
                             "must not touch at the start)")
        if p["gravity_m_s2"] <= 0.0:
            raise InputError("gravity_m_s2", p["gravity_m_s2"], "a positive number (the "
                             "spheres settle under gravity)")

    # --- geometry ------------------------------------------------------------------------
    @staticmethod
    def layers(p: Mapping[str, Any]) -> tuple[int, int]:
        """(n, n_z): lattice size and the number of (partly) filled layers."""
        n = lattice_size(p["n_particles"])
        return n, -(-p["n_particles"] // (n * n))

    def box_width(self, p: Mapping[str, Any]) -> float:
        return self.layers(p)[0] * p["lattice_spacing_m"]

    def positions(self, p: Mapping[str, Any]) -> np.ndarray:
        n, _ = self.layers(p)
        a, r = p["lattice_spacing_m"], p["radius_m"]
        k, j, i = np.unravel_index(np.arange(p["n_particles"]), (n, n, n))  # bottom up
        centres = (np.column_stack([i, j, k]).astype(float) + 0.5) * a
        amplitude = p["jitter"] * (a - 2.0 * r) / 2.0
        rng = np.random.default_rng(p["seed"])
        return centres + rng.uniform(-amplitude, amplitude, size=centres.shape)

    def expected_overlap(self, p: Mapping[str, Any]) -> float:
        """Static sphere-sphere overlap under FORCE_CHAIN_FACTOR x the column weight."""
        _, n_z = self.layers(p)
        force = FORCE_CHAIN_FACTOR * n_z * sphere_mass(p) * p["gravity_m_s2"]
        c = contact_constants(p, "sphere_sphere")
        return th.hertz_static_overlap(force, c.e_star, c.r_star)

    def fall_time(self, p: Mapping[str, Any]) -> float:
        """Free-fall time of the top of the lattice to the floor."""
        _, n_z = self.layers(p)
        top = (n_z - 0.5) * p["lattice_spacing_m"] + p["radius_m"]
        return math.sqrt(2.0 * top / p["gravity_m_s2"])

    def _scenario(self, p, dt_s, duration_s, output_every) -> Scenario:
        r, rho = p["radius_m"], p["density_kg_m3"]
        spheres = tuple(Sphere(k + 1, tuple(x), radius_m=r, density_kg_m3=rho,
                               material="sphere")
                        for k, x in enumerate(self.positions(p).tolist()))
        width = self.box_width(p)
        walls = (Wall(-1, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "wall"),
                 Wall(-2, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), "wall"),
                 Wall(-3, (width, 0.0, 0.0), (-1.0, 0.0, 0.0), "wall"),
                 Wall(-4, (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), "wall"),
                 Wall(-5, (0.0, width, 0.0), (0.0, -1.0, 0.0), "wall"))
        return Scenario(
            name=self.name, spheres=spheres, materials=(sphere_material(p), wall_material(p)),
            contact=contact_law(p), dt_s=dt_s, duration_s=duration_s,
            output_every=output_every, walls=walls,
            gravity_m_s2=(0.0, 0.0, -p["gravity_m_s2"]),
            max_overlap_m=self.expected_overlap(p), max_contacts=MAX_CONTACTS,
            force_dt=p["force_dt"], translation=p["translation"],
            labels=(("case", self.name),))

    # --- time ----------------------------------------------------------------------------
    def time_scale(self, params):
        """Contact time of two spheres meeting at the free-fall speed of the lattice top."""
        p = params
        v = p["gravity_m_s2"] * self.fall_time(p)
        c = contact_constants(p, "sphere_sphere")
        if p["normal_model"] == "hooke":
            return th.hooke_impact(p["normal_stiffness_N_m"], c.m_star, v).contact_time_s
        return th.hertz_impact(c.e_star, c.r_star, c.m_star, v).contact_time_s

    def default_dt(self, params, estimate):
        """docs/engines.md#throughput-benchmark 1e-5 s, or ``DT_FRACTION`` of the critical step
        when that is smaller.

        1e-5 s resolves the hardest settling impact (the lattice top's free-fall speed,
        about 0.66 m/s at N = 1000) with ~25 steps, fewer than the 100 the impact cases use:
        the observables here are bed statistics, not contact histories. Measured (LIGGGHTS,
        N = 1000, seed 1): dt = 5e-6 s changes the bed height by -1.2 %, the mean height by
        -0.7 %, the packing fraction by +2.1 %, the coordination number by 0.0 % and the
        settling time by +2 %, each within about two seed-to-seed standard deviations and
        within the tolerances; own_solver gives the same bed statistics at 3e-6 s.

        The fraction is larger than the impact cases' 0.5: dt_crit here (1.18e-5 s at
        N = 1000) assumes every sphere carries ``MAX_CONTACTS`` contacts at the largest overlap
        of the most loaded force chain, with their dashpots summed (damping ratio 1.2 of the
        tangential–rotational mode), while the real bed is stable far beyond it — measured on
        own_solver, seed 1: the same bed statistics, no blow-up, at 1e-5, 2e-5, 3e-5 and 4e-5 s.
        """
        return min(DEFAULT_DT_S, DT_FRACTION * estimate.dt_crit_s)

    def default_duration(self, params, dt_s):
        return self.fall_time(params) + SETTLE_TIME_S

    def output_every(self, params, dt_s):
        return max(1, round(FRAME_INTERVAL_S / dt_s))

    def bench_scenario(self, n_particles: int, steps: int, overrides: Mapping[str, Any] | None
                       = None) -> Scenario:
        """The `workbench bench` scenario: this case with ``n_particles`` spheres run for
        exactly ``steps`` steps of the case's time step, output at the first and last step
        only (output_every = steps). The time step is checked against dt_crit as in build."""
        params = self.resolve({**(overrides or {}), "n_particles": n_particles})
        dt, _, _ = self.time_step(params)
        params = self.resolve({**params, "dt_s": dt, "dt_fraction": None,
                               "duration_s": steps * dt})
        scenario = self._scenario(params, dt, steps * dt, steps)
        from .. import timestep
        timestep.check_time_step(scenario)
        if scenario.n_steps != steps:
            raise AssertionError(f"bench scenario has {scenario.n_steps} steps, not {steps}")
        return scenario

    # --- observables ---------------------------------------------------------------------
    def observe(self, trajectory: Trajectory, scenario: Scenario,
                params: Mapping[str, Any]) -> dict[str, float]:
        return settling_observables(trajectory, scenario, self.box_width(self.resolve(params)))

    def theory(self, params):
        refs = {o.name: Reference(math.nan, kind="theory:none", valid=False, reason=NO_THEORY)
                for o in self.observables}
        # A settled bed is at rest: the residual kinetic energy must be a small fraction of
        # the energy released (this checks that the run lasted long enough).
        refs["kinetic_energy_ratio"] = Reference(0.0)
        return refs

    def checks(self, params, observables, engine, variant=None, models=None) -> list[Check]:
        """The theory:none rows, plus the packing fraction against the random-packing range."""
        rows = super().checks(params, observables, engine, variant, models)
        p = self.resolve(params)
        low, high = RANDOM_PACKING_RANGE
        interior = self.box_width(p) - 2 * WALL_MARGIN_DIAMETERS * 2 * p["radius_m"]
        reason = "" if interior > 0 else (
            f"the lattice is too narrow for an interior sampling box ({self.layers(p)[0]} "
            f"spacings wide, {WALL_MARGIN_DIAMETERS:g} diameters kept from each wall)")
        if p["friction"] == 0.0 and not reason:
            reason = ("frictionless spheres pack denser than random loose packing; the "
                      "0.55-0.64 range is for frictional spheres")
        ref = Reference(0.5 * (low + high), kind="theory:random-packing", valid=not reason,
                        reason=reason or "random loose to random close packing of frictional "
                        "spheres, an empirical range a poured bed need not fall in",
                        informative=True)
        rows.append(make_check(case=self.name, variant=variant or self.variant(p),
                               engine=engine, observable="packing_fraction",
                               value=observables.get("packing_fraction", math.nan),
                               reference=ref, tolerance=Tolerance(0.5 * (high - low), "abs"),
                               not_measured_reason=self.not_measured["packing_fraction"]))
        return rows


# --- observables from positions ----------------------------------------------------------------
def _last_frame(trajectory: Trajectory):
    p = trajectory.particles
    t_end = p["t_s"].max()
    return p[p["t_s"] == t_end].sort_values("id")


def coordination_number(pos: np.ndarray, radius: np.ndarray) -> float:
    """2 N_c / N with N_c the pairs whose centre distance is below R_i + R_j."""
    if len(pos) < 2:
        return 0.0
    tree = cKDTree(pos)
    pairs = tree.query_pairs(2.0 * float(radius.max()), output_type="ndarray")
    if len(pairs) == 0:
        return 0.0
    d = np.linalg.norm(pos[pairs[:, 0]] - pos[pairs[:, 1]], axis=1)
    n_contacts = int(np.count_nonzero(d < radius[pairs[:, 0]] + radius[pairs[:, 1]]))
    return 2.0 * n_contacts / len(pos)


def _unit_ball_grid(n: int) -> np.ndarray:
    h = 2.0 / n
    axis = -1.0 + h * (np.arange(n) + 0.5)
    g = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
    return g[(g * g).sum(axis=1) <= 1.0]


def volume_in_box(pos: np.ndarray, radius: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """Total sphere volume inside the axis-aligned box [lo, hi]: whole spheres exactly, cut ones
    by the fraction of a regular grid over the sphere that falls inside."""
    vol = sphere_volume(radius)
    inside = np.all((pos - radius[:, None] >= lo) & (pos + radius[:, None] <= hi), axis=1)
    outside = np.any((pos + radius[:, None] <= lo) | (pos - radius[:, None] >= hi), axis=1)
    total = float(vol[inside].sum())
    cut = np.nonzero(~inside & ~outside)[0]
    grid = _unit_ball_grid(VOLUME_GRID)
    for start in range(0, len(cut), 256):
        idx = cut[start:start + 256]
        pts = pos[idx, None, :] + radius[idx, None, None] * grid[None, :, :]
        frac = np.all((pts >= lo) & (pts <= hi), axis=2).mean(axis=1)
        total += float((frac * vol[idx]).sum())
    return total


def settling_observables(trajectory: Trajectory, scenario: Scenario,
                         box_width_m: float) -> dict[str, float]:
    last = _last_frame(trajectory)
    radius_of = {s.id: s.radius_m for s in scenario.spheres}
    pos = last[["x_m", "y_m", "z_m"]].to_numpy()
    radius = np.array([radius_of[i] for i in last["id"]])
    tops = pos[:, 2] + radius
    bed = float(np.quantile(tops, BED_QUANTILE))
    margin = WALL_MARGIN_DIAMETERS * 2.0 * float(radius.max())
    lo = np.array([margin, margin, margin])
    hi = np.array([box_width_m - margin, box_width_m - margin, bed - margin])
    if np.all(hi > lo):
        packing = volume_in_box(pos, radius, lo, hi) / float(np.prod(hi - lo))
    else:
        packing = math.nan
    energy = trajectory.energy.sort_values("t_s")
    t = energy["t_s"].to_numpy()
    ke = (energy["kinetic_J"] + energy["rotational_J"]).to_numpy()
    pe = energy["potential_J"].to_numpy()
    released = pe[0] - pe[-1]
    ratio = ke / released if released > 0 else np.full_like(ke, math.nan)
    return {"bed_height_m": bed, "mean_height_m": float(pos[:, 2].mean()),
            "packing_fraction": packing,
            "coordination_number": coordination_number(pos, radius),
            "settling_time_s": crossing_time(t, ratio, SETTLED_FRACTION),
            "kinetic_energy_ratio": float(ratio[-1])}


def crossing_time(t: np.ndarray, ratio: np.ndarray, level: float) -> float:
    """The first time after the peak of ``ratio`` at which it falls below ``level``, with
    log(ratio) interpolated linearly between the two frames around the crossing; NaN when it
    never rises to ``level`` or never falls below it again."""
    if len(ratio) < 2 or not np.isfinite(ratio).all():
        return math.nan
    peak = int(np.argmax(ratio))
    if ratio[peak] < level:
        return math.nan
    after = np.nonzero(ratio[peak:] < level)[0]
    if len(after) == 0:
        return math.nan
    k = peak + int(after[0])
    lo, hi = ratio[k - 1], ratio[k]
    if not hi > 0.0:
        return float(t[k])
    w = (math.log(level) - math.log(lo)) / (math.log(hi) - math.log(lo))
    return float(t[k - 1] + w * (t[k] - t[k - 1]))


__all__ = ["Settling", "coordination_number", "lattice_size", "settling_observables",
           "volume_in_box"]
