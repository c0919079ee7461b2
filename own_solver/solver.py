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
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from . import fast, periodic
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
from .periodic import CellState
from .system import System, build_system
from .timestep import TimeStepEstimate, critical_time_step

if TYPE_CHECKING:
    import pandas as pd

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
#: fx_N, fy_N, fz_N: the force on sphere i by body j (interactions.Evaluation.contact_force)
CONTACT_COLUMNS = ("t_s", "i", "j", "overlap_m", "fn_N", "ft_N", "capillary_N", "fx_N", "fy_N",
                   "fz_N")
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
#: kernel="auto" takes the compiled path from this much work on: importing numba, its target
#: and the cached kernels costs 0.7 s more start-up per process than the numpy path (1.0 s
#: against 0.3 s), which the compiled loop wins back from about 1-3e6 particle-steps in a bed
#: (0.03-0.04 µs per particle-step against the reference's 0.17-0.5 µs) and from about 3 000
#: steps of a few spheres (the reference's numpy calls cost ~0.3 ms a step whatever N; measured
#: on an impact of two spheres, process wall: 2 000 steps 0.82 s numpy, 1.08 s numba; 3 000
#: steps written every step 1.07 s numpy, 1.35 s numba; 4 000 steps written every tenth step
#: 1.84 s numpy, 1.10 s numba); below both, the numpy reference runs.
AUTO_NUMBA_MIN_PARTICLE_STEPS = 2_000_000
AUTO_NUMBA_MIN_STEPS = 3_000


def _frame(columns: dict) -> pd.DataFrame:
    import pandas as pd  # here: a run and the command line need no pandas (0.35 s of start-up)

    return pd.DataFrame(columns)


@dataclass
class Result:
    """The four tables (SI) and how the run went.

    ``columns`` holds each table as numpy columns, ``{table: {column: 1-D array}}`` (what
    ``io.write_tables`` writes); ``particles``, ``contacts``, ``bonds`` and ``energy`` are the
    same tables as pandas DataFrames, built on first access, so that pandas is imported only by
    a caller that asks for one; a periodic run has a fifth, ``cell``. ``wall_s`` is the time
    spent stepping (set-up and table building excluded).
    """

    columns: dict[str, dict[str, np.ndarray]] = field(repr=False)
    dt_s: float
    n_steps: int
    time_step: TimeStepEstimate
    status: str = "ok"
    reason: str = ""
    wall_s: float = 0.0
    kernel: str = "numpy"  # the force evaluation that ran: "numpy" (reference) or "numba"
    threads: int = 1  # the threads the compiled contact forces ran on

    @cached_property
    def particles(self) -> pd.DataFrame:
        return _frame(self.columns["particles"])

    @cached_property
    def contacts(self) -> pd.DataFrame:
        return _frame(self.columns["contacts"])

    @cached_property
    def bonds(self) -> pd.DataFrame:
        return _frame(self.columns["bonds"])

    @cached_property
    def energy(self) -> pd.DataFrame:
        return _frame(self.columns["energy"])

    @cached_property
    def cell(self) -> pd.DataFrame:
        """A periodic run's cell table (:data:`CELL_COLUMNS`); empty without a cell."""
        return _frame(self.columns.get("cell", dict.fromkeys(CELL_COLUMNS, np.zeros(0))))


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
                        evaluation.contact_force,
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

    def tables(self) -> dict[str, dict[str, np.ndarray]]:
        """The output steps as ``{table: {column: contiguous 1-D array}}`` (Result.columns)."""

        def stacked(rows, part, shape, dtype=np.float64):
            if not rows:
                return np.zeros(shape, dtype)
            return np.concatenate([row[part] for row in rows]).astype(dtype, copy=False)

        def split(values, names):
            return {name: np.ascontiguousarray(values[:, k]) for k, name in enumerate(names)}

        particles = split(
            np.concatenate(self.particles)
            if self.particles
            else np.zeros((0, len(PARTICLE_COLUMNS))),
            PARTICLE_COLUMNS,
        )
        particles["id"] = particles["id"].astype(np.int64)
        contacts = {
            "t_s": stacked(self.contacts, 0, 0),
            "i": stacked(self.contacts, 1, 0, np.int64),
            "j": stacked(self.contacts, 2, 0, np.int64),
            **split(stacked(self.contacts, 3, (0, 7)), CONTACT_COLUMNS[3:]),
        }
        bonds = {
            "t_s": stacked(self.bonds, 0, 0),
            "i": stacked(self.bonds, 1, 0, np.int64),
            "j": stacked(self.bonds, 2, 0, np.int64),
            "intact": stacked(self.bonds, 3, 0, np.bool_),
            **split(stacked(self.bonds, 4, (0, 6)), BOND_COLUMNS[4:]),
        }
        energy = split(
            np.array(self.energy, dtype=np.float64).reshape(-1, len(ENERGY_COLUMNS)),
            ENERGY_COLUMNS,
        )
        return {"particles": particles, "contacts": contacts, "bonds": bonds, "energy": energy}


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
        result = Result(
            self.recorder.tables(),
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
        return Result(
            self.recorder.tables(),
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
    but liquid bridges; a periodic cell steps in Python, :func:`_run_periodic`, its contact
    forces compiled through images, own_solver.periodic_images). ``"auto"`` takes numba
    when it is installed, covers the scenario and the run has at least
    ``AUTO_NUMBA_MIN_PARTICLE_STEPS`` sphere-steps or ``AUTO_NUMBA_MIN_STEPS`` steps; asking
    for ``"numba"`` where it cannot run is an error."""
    if kernel not in KERNELS:
        raise ModelError("kernel", kernel, f"must be one of {KERNELS}")
    if kernel == "numpy":
        return "numpy"
    # a cell's images are a flat pair system: the kernel covers it where it covers that
    reason = fast.covers(system if system.periodic is None else replace(system, periodic=None))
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


def unbalanced(system, evaluation, t, v_half, w_half, gravity_force):
    """(F, T, F_damp, T_damp, F_applied): the unbalanced force and torque on each sphere — the
    evaluation's contacts, bonds and bridges, ``gravity_force``, the loads at ``t`` — with global
    damping (local and viscous) from the half-step velocities, and the damping and applied parts
    (the ledger's powers)."""
    applied = load_forces(system.loads, t, system.n_spheres) if system.loads.sphere.size else 0.0
    force = evaluation.force + gravity_force + applied
    torque = evaluation.torque
    damp_f = np.zeros_like(force)
    damp_t = np.zeros_like(torque)
    if system.local_damping > 0.0:
        damp_f += local_damping(force, v_half, system.local_damping)
        damp_t += local_damping(torque, w_half, system.local_damping)
    if system.viscous_damping > 0.0:
        damp_f += viscous_damping(v_half, system.inertial_mass[:, None], system.viscous_damping)
        damp_t += viscous_damping(w_half, system.inertial_inertia[:, None],
                                  system.viscous_damping)
    return force + damp_f, torque + damp_t, damp_f, damp_t, applied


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
    threads: int | None = None,
) -> Result:
    """Integrate ``model`` for ``duration_s`` with step ``dt_s``; output at t = 0, every
    ``output_every`` steps and at the end. ``max_overlap_m`` and ``max_contacts`` are passed
    to :func:`critical_time_step`; ``skin_m`` is the Verlet skin (default 0.2 × the mean radius);
    ``progress(step, n_steps, t_s)`` is called about a hundred times if given. ``kernel``
    chooses the step loop (:func:`choose_kernel`): ``"numpy"`` the readable reference,
    ``"numba"`` the compiled loop (the same forces, trajectory and ledger to round-off),
    ``"auto"`` numba where it covers the scenario and the run is long enough to repay loading
    it. ``threads``: the compiled loop's contact forces on that many threads (default 1, at most
    numba's ``NUMBA_NUM_THREADS``), with the same numbers to the last bit as on one
    (fast.Driver)."""
    _check_run_arguments(dt_s, duration_s, output_every, skin_m)
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                or threads < 1):
        raise ModelError("threads", threads, "must be an integer >= 1")
    dt = float(dt_s)
    estimate = critical_time_step(model, max_overlap_m, max_contacts)
    if dt > estimate.dt_crit_s and not force_dt:
        raise TimeStepError(dt, estimate.dt_crit_s)
    system = build_system(model)
    n_steps = int(math.ceil(float(duration_s) / dt - 1e-9)) if duration_s > 0 else 0
    kernel = choose_kernel(kernel, system, n_steps)
    skin = 0.2 * float(np.mean(system.radius)) if skin_m is None else float(skin_m)
    reach = system.rupture_distance
    if system.periodic is not None:
        return _run_periodic(model, system, estimate, dt, n_steps, output_every, skin, progress,
                             kernel)
    if kernel == "numba":
        return _run_compiled(model, system, estimate, dt, n_steps, output_every, skin, progress,
                             threads)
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
        return unbalanced(system, evaluation, t, v_half, w_half, gravity_force)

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


def _run_compiled(model, system, estimate, dt, n_steps, output_every, skin, progress,
                  threads=None) -> Result:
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
        threads,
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

    driver.prepare()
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
    return replace(watch.result(), threads=driver.threads)


#: The cell table of a periodic run: t, the cell's lengths, its stress as the servo measures it
#: (the diagonal of σ = W/V, compression positive; own_solver.periodic) and the strain rate of
#: the step that ended at t.
CELL_COLUMNS = ("t_s", "lx_m", "ly_m", "lz_m", "sxx_Pa", "syy_Pa", "szz_Pa", "exx_1_s",
                "eyy_1_s", "ezz_1_s")


class _PeriodicRecorder(_Recorder):
    """:class:`_Recorder` with the cell table of a periodic run."""

    def __init__(self, system: System):
        super().__init__(system)
        self.cell = []

    def record_cell(self, t, lengths, virial, rate):
        sigma = np.diag(periodic.stress(virial, lengths))
        self.cell.append((t, *lengths, *sigma, *rate))

    def tables(self) -> dict[str, dict[str, np.ndarray]]:
        tables = super().tables()
        values = np.array(self.cell, dtype=np.float64).reshape(-1, len(CELL_COLUMNS))
        tables["cell"] = {name: np.ascontiguousarray(values[:, k])
                          for k, name in enumerate(CELL_COLUMNS)}
        return tables


def _run_periodic(model, system, estimate, dt, n_steps, output_every, skin, progress,
                  kernel="numpy") -> Result:
    """run() of a model with a periodic cell (own_solver.periodic), on the numpy path: the
    reference loop of :func:`run` with the cell's part of each step added. Before the half kick
    the servo (if any) sets the strain rate from the mean stress of the last step; the drift
    scales the centres with the cell, L' = L (1 + ε̇ dt), and adds ṽ dt; pairs are minimum
    images, rebuilt (the centres wrapped into the cell first) when the non-affine moves and the
    cell's own deformation may have used up the skin. The ledger books the cell's work on the
    spheres, ∫ −ε̇ : W dt, as external work and the affine part of the dashpots' relative
    velocity as dissipation (both by the trapezoidal rule with the step's rate), so it balances
    to O(dt²) as the reference's does; its kinetic energy is that of the fluctuations. The
    tables hold the centres wrapped into the cell, the fluctuation velocities and the cell
    table (:data:`CELL_COLUMNS`). A cell that shrinks to twice the interaction range stops the
    run (minimum image would fail). ``kernel="numba"``: the contact forces of each step are the
    compiled kernel's, through the pairs' images (own_solver.periodic_images; the same numbers
    to round-off), the rest of the step stays here."""
    cell = model.periodic
    servo = cell.servo
    lengths = np.array(cell.lengths_m, dtype=np.float64)
    rate = np.array(cell.strain_rate_1_s, dtype=np.float64)
    reach = system.rupture_distance
    pair_range = 2.0 * float(system.radius.max()) + reach + skin
    problem = periodic.too_small(lengths, pair_range)
    if problem:
        raise ModelError("periodic.lengths_m", lengths.tolist(), problem)
    spheres = model.spheres
    position = periodic.wrap(spheres.position_m, lengths)
    velocity = spheres.velocity_m_s.copy()
    spin = spheres.angular_velocity_rad_s.copy()
    neighbours = periodic.build_neighbour_list(position, system.radius, lengths, reach, skin)
    if kernel == "numba":
        from . import periodic_images  # here: it loads numba

        def evaluate(position, velocity, spin, neighbours, history, dt, cell):
            nonlocal images
            if images is None or images.periodic is not neighbours:
                images = periodic_images.ImageList.build(system, neighbours)
            return periodic_images.evaluate(system, images, position, velocity, spin, history,
                                            dt, cell)

        images = None
    else:
        def evaluate(position, velocity, spin, neighbours, history, dt, cell):
            return evaluate_reference(system, position, velocity, spin, neighbours, history,
                                      None, dt, cell)

    def total(evaluation, t, v_half, w_half):
        """As run's: the unbalanced force (contacts, loads; a cell has no gravity) with global
        damping on the fluctuation velocities."""
        return unbalanced(system, evaluation, t, v_half, w_half, 0.0)

    def powers(evaluation, damp_f, damp_t, applied):
        """As run's, at the full-step fluctuation velocities."""
        external = float((applied * velocity).sum()) if np.ndim(applied) else 0.0
        damping = -float((damp_f * velocity).sum() + (damp_t * spin).sum())
        return {**dashpot_power(evaluation.dashpots, velocity, spin), "global_damping": damping,
                "external": external}

    def affine(evaluation):
        """The virials whose affine powers the ledger books (:func:`periodic.cell_power`): the
        cell's work on the spheres and, per dashpot, what the affine part of its relative
        velocity adds to what it dissipates."""
        return {"cell": evaluation.virial, **evaluation.dashpot_virials}

    evaluation = evaluate(position, velocity, spin, neighbours, empty_history(), 0.0,
                          CellState(lengths, rate))
    force, torque, damp_f, damp_t, applied = total(evaluation, 0.0, velocity, spin)
    acc = acceleration(force, system.inertial_mass, system.fixed)
    ang = acceleration(torque, system.inertial_inertia, system.fixed)

    dissipated = dict.fromkeys(DISSIPATED_TERMS, 0.0)
    external_work = 0.0
    supplied_work = 0.0  # ∫ |P_ext| dt, for the blow-up test
    power = powers(evaluation, damp_f, damp_t, applied)

    def ledger(t, evaluation):
        kinetic = kinetic_energy(system.inertial_mass, velocity)
        rotational = rotational_energy(system.inertial_inertia, spin)
        elastic = sum(evaluation.elastic.values())
        lost = sum(dissipated.values())
        return (
            t,
            kinetic,
            rotational,
            0.0,  # no gravity in a periodic cell
            elastic,
            lost,
            external_work,
            kinetic + rotational + elastic + lost - external_work,
            *(evaluation.elastic[name] for name in ELASTIC_TERMS),
            *(dissipated[name] for name in DISSIPATED_TERMS),
        )

    recorder = _PeriodicRecorder(system)
    first = ledger(0.0, evaluation)
    watch = _Watch(first, recorder, dt, n_steps, estimate, kernel)
    recorder.record(0.0, position, velocity, spin, evaluation, watch.balanced(first))
    recorder.record_cell(0.0, lengths, evaluation.virial, rate)
    report_every = max(1, n_steps // 100)

    watch.started = time.perf_counter()
    for step in range(1, n_steps + 1):
        t = step * dt
        if servo is not None:
            rate = np.full(3, periodic.servo_strain_rate(
                periodic.mean_stress(evaluation.virial, lengths), servo.target_mean_stress_Pa,
                servo.gain_1_s, servo.max_strain_rate_1_s))
        v_half, w_half = half_kick(velocity, acc, dt), half_kick(spin, ang, dt)
        grown = periodic.grow(lengths, rate, dt)
        position = drift(position * (grown / lengths), v_half, dt)
        lengths = grown
        if periodic.too_small(lengths, pair_range):
            watch.stop(periodic.too_small(lengths, pair_range))
        if periodic.needs_rebuild(position, neighbours, lengths, pair_range):
            position = periodic.wrap(position, lengths)
            neighbours = periodic.build_neighbour_list(position, system.radius, lengths, reach,
                                                       skin)
        previous = evaluation
        evaluation = evaluate(position, v_half, w_half, neighbours, evaluation.history, dt,
                              CellState(lengths, rate))
        force, torque, damp_f, damp_t, applied = total(evaluation, t, v_half, w_half)
        acc = acceleration(force, system.inertial_mass, system.fixed)
        ang = acceleration(torque, system.inertial_inertia, system.fixed)
        velocity, spin = half_kick(v_half, acc, dt), half_kick(w_half, ang, dt)

        if not math.isfinite(float(position.sum() + velocity.sum() + spin.sum())):
            watch.stop("non-finite position or velocity")

        new_power = powers(evaluation, damp_f, damp_t, applied)
        for name in ("contact_damping", "friction", "global_damping"):
            dissipated[name] += trapezoid(power[name], new_power[name], dt)
        external_work += trapezoid(power["external"], new_power["external"], dt)
        supplied_work += trapezoid(abs(power["external"]), abs(new_power["external"]), dt)
        # the affine powers at both ends of the step with this step's rate
        before, after = affine(previous), affine(evaluation)
        affine_work = {name: trapezoid(periodic.cell_power(rate, before[name]),
                                       periodic.cell_power(rate, after[name]), dt)
                       for name in after}
        for name in evaluation.dashpot_virials:
            dissipated[name] += affine_work[name]
        external_work += affine_work["cell"]
        supplied_work += abs(affine_work["cell"])
        power = new_power
        for name in ("friction", "rolling", "capillary"):
            dissipated[name] += evaluation.loss[name]

        output = step % output_every == 0 or step == n_steps
        if output or step % 100 == 0:
            row = ledger(t, evaluation)
            watch.check(t, row, evaluation.elastic, supplied_work)
            if output:
                recorder.record(t, periodic.wrap(position, lengths), velocity, spin, evaluation,
                                watch.balanced(row))
                recorder.record_cell(t, lengths, evaluation.virial, rate)
        if progress is not None and (step % report_every == 0 or step == n_steps):
            progress(step, n_steps, t)
    return watch.result()
