"""The run loop: velocity Verlet over the force evaluation, the ledger, the tables.

``run`` refuses a time step above the critical one (:class:`TimeStepError`) unless
``force_dt=True``. A blow-up — a non-finite number, or mechanical energy (kinetic + rotational +
stored) above ten times everything the system was ever given (initial energy, the work of the
loads, the potential energy released) — stops the run with :class:`InstabilityError`, which
carries the tables up to the last output step before it (``error.result``, status
``"unstable"``). The command line turns that into exit status 3 and still writes the tables.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from . import fast
from .bonds import initial_bond_state
from .energy import (
    DISSIPATED_TERMS,
    ELASTIC_TERMS,
    kinetic_energy,
    potential_energy,
    rotational_energy,
    trapezoid,
)
from .errors import InstabilityError, ModelError, TimeStepError
from .integrator import (
    acceleration,
    drift,
    half_kick,
    local_damping,
    viscous_damping,
)
from .interactions import Evaluation, dashpot_power, empty_history
from .interactions import evaluate as evaluate_reference
from .loads import load_forces
from .neighbours import build_neighbour_list, needs_rebuild
from .system import System, build_system
from .timestep import TimeStepEstimate, critical_time_step

PARTICLE_COLUMNS = (
    "t_s",
    "id",
    "x_m",
    "y_m",
    "z_m",
    "vx_m_s",
    "vy_m_s",
    "vz_m_s",
    "wx_rad_s",
    "wy_rad_s",
    "wz_rad_s",
    "fx_N",
    "fy_N",
    "fz_N",
)
CONTACT_COLUMNS = ("t_s", "i", "j", "overlap_m", "fn_N", "ft_N", "capillary_N")
BOND_COLUMNS = (
    "t_s",
    "i",
    "j",
    "intact",
    "fn_N",
    "fs_N",
    "twist_N_m",
    "bend_N_m",
    "sigma_Pa",
    "tau_Pa",
)
ENERGY_COLUMNS = (
    (
        "t_s",
        "kinetic_J",
        "rotational_J",
        "potential_J",
        "elastic_J",
        "dissipated_J",
        "external_work_J",
        "balance_error_J",
    )
    + tuple(f"elastic_{name}_J" for name in ELASTIC_TERMS)
    + tuple(f"dissipated_{name}_J" for name in DISSIPATED_TERMS)
)
GROWTH_FACTOR = 10.0
KERNELS = ("auto", "numpy", "numba")
#: kernel="auto" takes the compiled path from this much work on: importing numba and loading
#: the cached kernels costs 0.5-0.8 s per process, which the compiled loop wins back from
#: about 1-3e6 particle-steps in a bed (0.03-0.04 µs per particle-step against the reference's
#: 0.17-0.5 µs) and from about 1 000 steps of a few spheres (the reference's numpy calls cost
#: ~0.3 ms a step whatever N; measured: 2 000 steps of an impact 0.66 s numpy, 0.20 s numba
#: with the import); below both, the numpy reference runs.
AUTO_NUMBA_MIN_PARTICLE_STEPS = 2_000_000
AUTO_NUMBA_MIN_STEPS = 1_000


@dataclass
class Result:
    """The four tables (pandas DataFrames, SI) and how the run went.

    ``wall_s`` is the time spent stepping (set-up and table building excluded).
    """

    particles: pd.DataFrame
    contacts: pd.DataFrame
    bonds: pd.DataFrame
    energy: pd.DataFrame
    dt_s: float
    n_steps: int
    time_step: TimeStepEstimate
    status: str = "ok"
    reason: str = ""
    wall_s: float = 0.0
    kernel: str = "numpy"  # the force evaluation that ran: "numpy" (reference) or "numba"


class _Recorder:
    """Collects output steps as arrays and turns them into tables at the end."""

    def __init__(self, system: System):
        self.system = system
        self.particles, self.contacts, self.bonds, self.energy = [], [], [], []

    def record(self, t, position, velocity, spin, evaluation: Evaluation, ledger_row):
        s = self.system
        n = s.n_spheres
        self.particles.append(
            np.column_stack(
                [np.full(n, t), s.ids, position, velocity, spin, evaluation.reported_force]
            )
        )
        partner = evaluation.contact_partner
        partner_id = np.where(partner < n, s.ids[np.minimum(partner, n - 1)], -(partner - n + 1))
        self.contacts.append(
            (
                np.full(partner.size, t),
                s.ids[evaluation.contact_i],
                partner_id,
                np.column_stack(
                    [
                        evaluation.overlap,
                        evaluation.normal_force,
                        evaluation.tangential_force,
                        evaluation.capillary_force,
                    ]
                ),
            )
        )
        if s.bonds is not None:
            b = evaluation.bond_forces
            self.bonds.append(
                (
                    np.full(b.normal_force_N.size, t),
                    s.ids[s.bonds.i],
                    s.ids[s.bonds.j],
                    evaluation.bond_state.intact.copy(),
                    np.column_stack(
                        [
                            b.normal_force_N,
                            b.shear_force_N,
                            b.twisting_moment_N_m,
                            b.bending_moment_N_m,
                            b.sigma_Pa,
                            b.tau_Pa,
                        ]
                    ),
                )
            )
        self.energy.append(ledger_row)

    def tables(self):
        particles = (
            np.concatenate(self.particles)
            if self.particles
            else np.zeros((0, len(PARTICLE_COLUMNS)))
        )
        particles = pd.DataFrame(particles, columns=list(PARTICLE_COLUMNS))
        particles["id"] = particles["id"].astype(np.int64)
        contacts = pd.DataFrame(
            {
                "t_s": np.concatenate([c[0] for c in self.contacts])
                if self.contacts
                else np.zeros(0),
                "i": np.concatenate([c[1] for c in self.contacts]).astype(np.int64)
                if self.contacts
                else np.zeros(0, np.int64),
                "j": np.concatenate([c[2] for c in self.contacts]).astype(np.int64)
                if self.contacts
                else np.zeros(0, np.int64),
            }
        )
        values = (
            np.concatenate([c[3] for c in self.contacts]) if self.contacts else np.zeros((0, 4))
        )
        for k, name in enumerate(CONTACT_COLUMNS[3:]):
            contacts[name] = values[:, k]
        if self.bonds:
            bonds = pd.DataFrame(
                {
                    "t_s": np.concatenate([b[0] for b in self.bonds]),
                    "i": np.concatenate([b[1] for b in self.bonds]).astype(np.int64),
                    "j": np.concatenate([b[2] for b in self.bonds]).astype(np.int64),
                    "intact": np.concatenate([b[3] for b in self.bonds]).astype(bool),
                }
            )
            values = np.concatenate([b[4] for b in self.bonds])
        else:
            bonds = pd.DataFrame(
                {
                    "t_s": np.zeros(0),
                    "i": np.zeros(0, np.int64),
                    "j": np.zeros(0, np.int64),
                    "intact": np.zeros(0, bool),
                }
            )
            values = np.zeros((0, 6))
        for k, name in enumerate(BOND_COLUMNS[4:]):
            bonds[name] = values[:, k]
        energy = (
            pd.DataFrame(self.energy, columns=list(ENERGY_COLUMNS))
            if self.energy
            else pd.DataFrame(columns=list(ENERGY_COLUMNS), dtype=np.float64)
        )
        return particles, contacts, bonds, energy


class _Watch:
    """The bookkeeping both step loops share: the ledger's balance relative to t = 0, and the
    blow-up test. Passive contacts and bonds cannot create energy, so the mechanical energy
    (kinetic + rotational + stored) may exceed what was given (initial kinetic and stored
    energy, work of the loads, potential energy released, energy uncovered by breaking bonds,
    capillary energy) only by a blow-up; beyond GROWTH_FACTOR times it the run stops at the
    last sound output time."""

    def __init__(self, first_row, recorder, dt, n_steps, estimate, kernel):
        self.initial_total = first_row[7]
        self.potential0 = first_row[3]
        self.given0 = first_row[1] + first_row[2] + max(first_row[4], 0.0)
        self.recorder, self.dt, self.n_steps = recorder, dt, n_steps
        self.estimate, self.kernel = estimate, kernel
        self.started = time.perf_counter()
        self.t_sound = 0.0

    def balanced(self, row):
        """The ledger row with its balance error relative to the start."""
        row = list(row)
        row[7] = row[7] - self.initial_total
        return tuple(row)

    def stop(self, reason):
        particles, contacts, bonds, energy = self.recorder.tables()
        result = Result(
            particles,
            contacts,
            bonds,
            energy,
            self.dt,
            self.n_steps,
            self.estimate,
            "unstable",
            reason,
            time.perf_counter() - self.started,
            self.kernel,
        )
        raise InstabilityError(reason, self.t_sound, result)

    def check(self, t, row, elastic, supplied_work):
        """Stop on energy growth; else ``t`` becomes the last sound time."""
        mechanical = row[1] + row[2] + sum(max(value, 0.0) for value in elastic.values())
        given = (
            self.given0
            + supplied_work
            + max(self.potential0 - row[3], 0.0)
            + max(-elastic["capillary"], 0.0)
        )
        if mechanical > GROWTH_FACTOR * given and mechanical > 0.0:
            self.stop(
                f"mechanical energy {mechanical:.3g} J exceeds {GROWTH_FACTOR:g} x "
                f"the energy supplied ({given:.3g} J)"
            )
        self.t_sound = t

    def result(self):
        wall = time.perf_counter() - self.started
        particles, contacts, bonds, energy = self.recorder.tables()
        return Result(
            particles,
            contacts,
            bonds,
            energy,
            self.dt,
            self.n_steps,
            self.estimate,
            "ok",
            "",
            wall,
            self.kernel,
        )


def _check_run_arguments(dt_s, duration_s, output_every, skin_m):
    if not (isinstance(dt_s, (int, float, np.floating)) and math.isfinite(dt_s) and dt_s > 0):
        raise ModelError("dt_s", dt_s, "must be finite and > 0")
    if not (
        isinstance(duration_s, (int, float, np.floating))
        and math.isfinite(duration_s)
        and duration_s >= 0
    ):
        raise ModelError("duration_s", duration_s, "must be finite and >= 0")
    if (
        isinstance(output_every, bool)
        or not isinstance(output_every, (int, np.integer))
        or output_every < 1
    ):
        raise ModelError("output_every", output_every, "must be an integer >= 1")
    if skin_m is not None and not (math.isfinite(skin_m) and skin_m > 0):
        raise ModelError("skin_m", skin_m, "must be None or finite and > 0")


def choose_kernel(kernel: str, system: System, n_steps: int) -> str:
    """The step loop a run uses: ``"numpy"`` (this module's loop over interactions.evaluate, the
    reference, every scenario) or ``"numba"`` (the steps compiled, fast.Driver: every scenario
    but liquid bridges). ``"auto"`` takes numba
    when it is installed, covers the scenario and the run has at least
    ``AUTO_NUMBA_MIN_PARTICLE_STEPS`` sphere-steps or ``AUTO_NUMBA_MIN_STEPS`` steps; asking
    for ``"numba"`` where it cannot run is an error."""
    if kernel not in KERNELS:
        raise ModelError("kernel", kernel, f"must be one of {KERNELS}")
    if kernel == "numpy":
        return "numpy"
    reason = fast.covers(system)
    if kernel == "numba":
        if not fast.available():
            raise ModelError("kernel", kernel, "needs numba (pip install numba)")
        if reason:
            raise ModelError("kernel", kernel, f"not available for this model: {reason}")
        return "numba"
    work = system.n_spheres * n_steps
    worth = work >= AUTO_NUMBA_MIN_PARTICLE_STEPS or n_steps >= AUTO_NUMBA_MIN_STEPS
    use = not reason and worth and fast.available()
    return "numba" if use else "numpy"


def run(
    model,
    dt_s: float,
    duration_s: float,
    output_every: int = 1,
    force_dt: bool = False,
    max_overlap_m: float | None = None,
    skin_m: float | None = None,
    max_contacts: int | None = None,
    progress=None,
    kernel: str = "auto",
) -> Result:
    """Integrate ``model`` for ``duration_s`` with step ``dt_s``; output at t = 0, every
    ``output_every`` steps and at the end. ``max_overlap_m`` and ``max_contacts`` are passed
    to :func:`critical_time_step`; ``skin_m`` is the Verlet skin (default 0.2 × the mean radius);
    ``progress(step, n_steps, t_s)`` is called about a hundred times if given. ``kernel``
    chooses the step loop (:func:`choose_kernel`): ``"numpy"`` the readable reference,
    ``"numba"`` the compiled loop (the same forces, trajectory and ledger to round-off),
    ``"auto"`` numba where it covers the scenario and the run is long enough to repay loading
    it."""
    _check_run_arguments(dt_s, duration_s, output_every, skin_m)
    dt = float(dt_s)
    estimate = critical_time_step(model, max_overlap_m, max_contacts)
    if dt > estimate.dt_crit_s and not force_dt:
        raise TimeStepError(dt, estimate.dt_crit_s)
    system = build_system(model)
    n_steps = int(math.ceil(float(duration_s) / dt - 1e-9)) if duration_s > 0 else 0
    kernel = choose_kernel(kernel, system, n_steps)
    skin = 0.2 * float(np.mean(system.radius)) if skin_m is None else float(skin_m)
    reach = system.rupture_distance
    if kernel == "numba":
        return _run_compiled(model, system, estimate, dt, n_steps, output_every, skin, progress)
    evaluate = evaluate_reference

    spheres = model.spheres
    position = spheres.position_m.copy()
    velocity = spheres.velocity_m_s.copy()
    spin = spheres.angular_velocity_rad_s.copy()
    bond_state = initial_bond_state(system.bonds, position) if system.bonds is not None else None
    neighbours = build_neighbour_list(
        position, system.radius, system.wall_point, system.wall_normal, reach, skin
    )
    gravity_force = system.mass[:, None] * system.gravity[None, :]

    def total(evaluation, t, v_half, w_half):
        """Unbalanced force (contacts, bonds, bridges, gravity, loads) with global damping."""
        applied = (
            load_forces(system.loads, t, system.n_spheres) if system.loads.sphere.size else 0.0
        )
        force = evaluation.force + gravity_force + applied
        torque = evaluation.torque
        damp_f = np.zeros_like(force)
        damp_t = np.zeros_like(torque)
        if system.local_damping > 0.0:
            damp_f += local_damping(force, v_half, system.local_damping)
            damp_t += local_damping(torque, w_half, system.local_damping)
        if system.viscous_damping > 0.0:
            damp_f += viscous_damping(v_half, system.inertial_mass[:, None],
                                      system.viscous_damping)
            damp_t += viscous_damping(w_half, system.inertial_inertia[:, None],
                                      system.viscous_damping)
        return force + damp_f, torque + damp_t, damp_f, damp_t, applied

    evaluation = evaluate(
        system,
        position,
        velocity,
        spin,
        neighbours,
        empty_history(),
        bond_state,
        0.0,
    )
    force, torque, damp_f, damp_t, applied = total(evaluation, 0.0, velocity, spin)
    acc = acceleration(force, system.inertial_mass, system.fixed)
    ang = acceleration(torque, system.inertial_inertia, system.fixed)

    def powers(evaluation, damp_f, damp_t, applied, velocity, spin):
        external = float((applied * velocity).sum()) if np.ndim(applied) else 0.0
        damping = -float((damp_f * velocity).sum() + (damp_t * spin).sum())
        return {**dashpot_power(evaluation.dashpots, velocity, spin), "global_damping": damping,
                "external": external}

    dissipated = dict.fromkeys(DISSIPATED_TERMS, 0.0)
    external_work = 0.0
    supplied_work = 0.0  # ∫ |P_ext| dt and energy uncovered by breaking bonds, for the blow-up test
    power = powers(evaluation, damp_f, damp_t, applied, velocity, spin)

    def ledger(t, evaluation):
        kinetic = kinetic_energy(system.inertial_mass, velocity)
        rotational = rotational_energy(system.inertial_inertia, spin)
        potential = potential_energy(system.mass, system.gravity, position)
        elastic = sum(evaluation.elastic.values())
        lost = sum(dissipated.values())
        return (
            t,
            kinetic,
            rotational,
            potential,
            elastic,
            lost,
            external_work,
            kinetic + rotational + potential + elastic + lost - external_work,
            *(evaluation.elastic[name] for name in ELASTIC_TERMS),
            *(dissipated[name] for name in DISSIPATED_TERMS),
        )

    recorder = _Recorder(system)
    first = ledger(0.0, evaluation)
    watch = _Watch(first, recorder, dt, n_steps, estimate, kernel)
    recorder.record(0.0, position, velocity, spin, evaluation, watch.balanced(first))
    report_every = max(1, n_steps // 100)

    watch.started = time.perf_counter()
    for step in range(1, n_steps + 1):
        t = step * dt
        v_half, w_half = half_kick(velocity, acc, dt), half_kick(spin, ang, dt)
        position = drift(position, v_half, dt)
        rebuild = needs_rebuild(position, neighbours)
        if rebuild:
            neighbours = build_neighbour_list(
                position, system.radius, system.wall_point, system.wall_normal, reach, skin
            )
        evaluation = evaluate(
            system,
            position,
            v_half,
            w_half,
            neighbours,
            evaluation.history,
            evaluation.bond_state,
            dt,
        )
        force, torque, damp_f, damp_t, applied = total(evaluation, t, v_half, w_half)
        acc = acceleration(force, system.inertial_mass, system.fixed)
        ang = acceleration(torque, system.inertial_inertia, system.fixed)
        velocity, spin = half_kick(v_half, acc, dt), half_kick(w_half, ang, dt)

        if not math.isfinite(float(position.sum() + velocity.sum() + spin.sum())):
            watch.stop("non-finite position or velocity")

        new_power = powers(evaluation, damp_f, damp_t, applied, velocity, spin)
        for name in ("contact_damping", "friction", "global_damping"):
            dissipated[name] += trapezoid(power[name], new_power[name], dt)
        external_work += trapezoid(power["external"], new_power["external"], dt)
        supplied_work += trapezoid(abs(power["external"]), abs(new_power["external"]), dt)
        power = new_power
        for name in ("friction", "rolling", "bond_breakage", "capillary"):
            dissipated[name] += evaluation.loss[name]
        supplied_work += evaluation.revealed

        output = step % output_every == 0 or step == n_steps
        if output or step % 100 == 0:
            row = ledger(t, evaluation)
            watch.check(t, row, evaluation.elastic, supplied_work)
            if output:
                recorder.record(t, position, velocity, spin, evaluation, watch.balanced(row))
        if progress is not None and (step % report_every == 0 or step == n_steps):
            progress(step, n_steps, t)
    return watch.result()


def _run_compiled(model, system, estimate, dt, n_steps, output_every, skin, progress) -> Result:
    """run(kernel="numba"): the reference loop's steps compiled (:class:`fast.Driver`), the
    bookkeeping here the same as in :func:`run` — output rows, the energy ledger and the
    blow-up test every 100 steps and at every output step, progress — done at the steps where
    the compiled loop returns (those, and neighbour-list rebuilds)."""
    spheres = model.spheres
    driver = fast.Driver(
        system,
        spheres.position_m,
        spheres.velocity_m_s,
        spheres.angular_velocity_rad_s,
        dt,
        skin,
        system.rupture_distance,
    )
    position, velocity, spin = driver.position, driver.velocity, driver.spin  # advanced in place
    evaluation = driver.initial()
    recorder = _Recorder(system)

    def ledger(t, elastic, dissipated, external_work):
        kinetic = kinetic_energy(system.inertial_mass, velocity)
        rotational = rotational_energy(system.inertial_inertia, spin)
        potential = potential_energy(system.mass, system.gravity, position)
        stored = sum(elastic.values())
        lost = sum(dissipated.values())
        return (
            t,
            kinetic,
            rotational,
            potential,
            stored,
            lost,
            external_work,
            kinetic + rotational + potential + stored + lost - external_work,
            *(elastic[name] for name in ELASTIC_TERMS),
            *(dissipated[name] for name in DISSIPATED_TERMS),
        )

    first = ledger(0.0, evaluation.elastic, dict.fromkeys(DISSIPATED_TERMS, 0.0), 0.0)
    watch = _Watch(first, recorder, dt, n_steps, estimate, "numba")
    recorder.record(0.0, position, velocity, spin, evaluation, watch.balanced(first))
    report_every = max(1, n_steps // 100)

    def next_stop(step):
        """The first step after ``step`` with Python work: output, ledger check, progress."""
        candidates = [n_steps, (step // output_every + 1) * output_every, (step // 100 + 1) * 100]
        if progress is not None:
            candidates.append((step // report_every + 1) * report_every)
        return min(candidates)

    watch.started = time.perf_counter()
    step = 0
    while step < n_steps:
        target = next_stop(step)
        output = target % output_every == 0 or target == n_steps
        reached, code = driver.advance(step + 1, target, target if output else -1)
        while code == fast.REBUILD:
            if not np.isfinite(position).all():
                watch.stop("non-finite position or velocity")
            driver.rebuild()
            reached, code = driver.advance(reached, target, target if output else -1)
        if code == fast.NON_FINITE:
            watch.stop("non-finite position or velocity")
        step = target
        t = step * dt
        if output or step % 100 == 0:
            elastic = driver.elastic()
            row = ledger(t, elastic, driver.dissipated(), driver.external_work())
            watch.check(t, row, elastic, driver.supplied_work())
            if output:
                recorder.record(
                    t, position, velocity, spin, driver.evaluation(), watch.balanced(row)
                )
        if progress is not None and (step % report_every == 0 or step == n_steps):
            progress(step, n_steps, t)
    return watch.result()
