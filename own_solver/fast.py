"""The compiled fast path: the run loop's steps and the force evaluation as numba loops.

This is the same physics as :func:`own_solver.interactions.evaluate` and the step loop of
:func:`own_solver.solver.run` — which stay the readable reference — for every scenario without
liquid bridges (:func:`covers`), bonds included. ``_fast_kernel.py`` compiles the law modules'
own functions (contact.contact_response, bonds.bond_response, loads.piecewise_linear, ...) and
mirrors the loops around them in the same order of operations where that is cheap. The
deliberate differences are each one rounding: accelerations are force × inverse mass (not
force / mass), a small twist angle's cos/sin are Taylor polynomials, per-sphere forces are
summed straight into one accumulator, and the ledger's energy and power sums are added by block
of 64 spheres, then block by block (numpy sums pairwise). Tests hold the two to the same
forces and torques to 1e-12 relative for the same state, and to the same trajectory (~1e-14
after 300 steps of a dense frictional packing, and through the failure of a bonded chain) and
ledger over a run (tests/own_solver/test_fast.py).
Runs of the compiled path are bit-identical from run to run.

Two entry points:

* :func:`evaluate` — a drop-in for ``interactions.evaluate`` (one force evaluation);
* :class:`Driver` — what ``run(kernel="numba")`` uses: the whole velocity-Verlet step (half kick,
  drift, skin check, contact forces, gravity and loads, global damping, closing half kick, the
  ledger's power integrals) runs inside one compiled function for many steps, returning to
  Python only to rebuild the neighbour list, to write an output row, to check the energy (every
  100 steps, as the reference does) and to report progress.

Layout (no allocation per step, no Python per step):

* The contact history is one array *aligned with the neighbour list* (:class:`AlignedHistory`,
  row c = candidate c, 12 columns) plus a ``touching`` flag per candidate. Rows of candidates
  that do not touch are zero, so a candidate that is not touching costs a distance test and
  nothing else; the kernel updates rows in place. When the list is rebuilt the rows of touching
  contacts are carried over by merging the sorted pair keys (:func:`carry_history`).
* The list itself is built by a compiled cell grid (:func:`build_neighbour_list`), the same
  candidates, in the same key order, as :func:`own_solver.neighbours.build_neighbour_list`.
* Forces and torques are summed per sphere serially, in candidate order; per-sphere arrays are
  reused from step to step (the contact accumulators are zeroed by the pass that consumes them).
* With more than one thread asked for (``Driver(threads=...)``) and a list of at least
  PARALLEL_MIN_CANDIDATES candidates, the spheres are cut into one partition per thread
  (:func:`partitions`: runs of whole blocks of spheres with about the same number of candidates)
  and each thread adds loads to its own spheres only (_fast_kernel.contact_forces_parallel). A
  sphere pair whose partner lies in a later partition (a *cross* pair, 3.5 % of the pairs of the
  settled 8000 bed on two threads) has its law run in a first pass, into a buffer, the cross
  pairs shared out evenly over the threads (a law writes only its buffer and history rows); in
  the second pass each partition adds to each of its spheres first what earlier partitions'
  cross pairs put on it, then its own candidates in list order (the cross pairs from the
  buffer). That is the order of the serial loop's additions to every sphere, and the energy sums
  (and the kick's power sums) are added by block of spheres, then block by block, on any number
  of threads; so a run gives the same result to the last bit on any number of threads and
  partitions (tests/own_solver/test_fast.py). The kick and drift of the plain step run on the
  same partitions, so a thread's spheres stay in its core's cache; the neighbour list and the
  bonds stay serial.
  The table values (fn, |ft|, the reported force) are computed only at output steps.

Compiled with ``cache=True``: the machine code is written to disk (``_kernel_cache`` says where
and what it is keyed by), so the many short ``python -m own_solver`` processes of the workbench
load it instead of compiling. numba is imported lazily, only when this path runs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .bonds import BondConstants, BondForces, BondState, initial_bond_state
from .neighbours import NeighbourList
from .system import System


def available() -> bool:
    """numba can be imported (the fast path needs it)."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def covers(system: System) -> str:
    """'' if the fast kernel covers the scenario, else the reason it does not."""
    if system.capillary is not None:
        return "liquid bridges are evaluated by the numpy path only"
    if system.periodic is not None:
        # the cell's images, affine velocities and servo live in solver._run_periodic, which
        # gives the kernel the cell's pairs as image bodies (own_solver.periodic_images)
        return "a periodic cell is stepped by solver._run_periodic, not by the compiled loop"
    return ""


#: what Driver.advance returns with the step it stopped at (_fast_kernel.DONE, ...)
DONE, REBUILD, NON_FINITE = 0, 1, 2


def _kernels():
    from . import _fast_kernel

    return _fast_kernel


# --------------------------------------------------------------------------------------------
# history aligned with the neighbour list

_H_COLUMNS = 12  # _fast_kernel.H_COLUMNS (not imported here: that would load numba)


@dataclass
class AlignedHistory:
    """Per-candidate contact history, row c = candidate c of ``neighbours``: ``rows`` (C, 12) =
    normal (3), tangential spring force (3), k_t, rolling moment (3), tangential and rolling
    spring energy; all zero where ``touching`` is False."""

    neighbours: NeighbourList
    rows: np.ndarray  # (C, 12)
    touching: np.ndarray  # (C,) bool

    @property
    def normal(self):
        return self.rows[:, 0:3]

    @property
    def tangential_force(self):
        return self.rows[:, 3:6]

    @property
    def tangential_stiffness(self):
        return self.rows[:, 6]

    @property
    def rolling_moment(self):
        return self.rows[:, 7:10]

    @property
    def tangential_energy(self):
        return self.rows[:, 10]

    @property
    def rolling_energy(self):
        return self.rows[:, 11]


def _empty_aligned(neighbours: NeighbourList) -> AlignedHistory:
    c = neighbours.key.size
    return AlignedHistory(neighbours, np.zeros((c, _H_COLUMNS)), np.zeros(c, dtype=bool))


def carry_history(history: AlignedHistory, neighbours: NeighbourList):
    """The history of the old list carried to a rebuilt one by key matching (both sorted).

    Returns (new history, (tangential, rolling) energy of touching contacts that the new list no
    longer holds — they are deleted, as the reference deletes springs whose pair is gone)."""
    carried = _empty_aligned(neighbours)
    lost = _kernels().carry_rows(
        history.neighbours.key,
        history.rows,
        history.touching,
        neighbours.key,
        carried.rows,
        carried.touching,
    )
    return carried, (float(lost[0]), float(lost[1]))


def build_neighbour_list(
    position, radius, wall_point, wall_normal, reach_m: float, skin_m: float
) -> NeighbourList:
    """neighbours.build_neighbour_list compiled (a cell grid instead of scipy's k-d tree): the
    same candidates in the same (key) order."""
    i, partner, key, pair_count = _kernels().build_candidates(
        position, radius, wall_point, wall_normal, float(reach_m + skin_m)
    )
    return NeighbourList(
        i=i,
        partner=partner,
        key=key,
        pair_count=int(pair_count),
        reference_position=position.copy(),
        skin_m=float(skin_m),
    )


class Bodies(NamedTuple):
    """The per-body arrays of the mixing rules (spheres 0..N−1, walls N..N+W−1) and the walls
    (the spheres' radii are in Motion.rows)."""

    inverse_radius: np.ndarray  # (N+W,)
    inverse_mass: np.ndarray
    true_inverse_mass: np.ndarray
    normal_compliance: np.ndarray
    shear_compliance: np.ndarray
    wall_point: np.ndarray  # (W, 3)
    wall_normal: np.ndarray


class Candidates(NamedTuple):
    """The neighbour list as the kernel reads it: sphere pairs first, then sphere–wall pairs;
    ``bond``: the bond of the candidate's pair, −1 for none; ``constants``: (C, 4) R*, m*, E*,
    G* of each pair (_fast_kernel.pair_constants)."""

    i: np.ndarray
    partner: np.ndarray
    pair_count: int
    bond: np.ndarray
    constants: np.ndarray


class Motion(NamedTuple):
    """The state the kernel advances in place, (N, 3) each: column views of ``rows``
    (:func:`sphere_rows`)."""

    position: np.ndarray
    velocity: np.ndarray
    spin: np.ndarray
    acc: np.ndarray
    ang: np.ndarray
    rows: np.ndarray  # (N, _fast_kernel.M_COLUMNS), one row per sphere


def sphere_rows(radius, position, velocity, spin):
    """(Motion, loads): the per-sphere arrays of the compiled loops as column views of
    two arrays with one row per sphere, rather than ten arrays of their own. ``Motion.rows``
    holds position, velocity, spin, the two accelerations (zero) and the radius; ``loads`` is
    (force, torque, dashpot, their rows): the contact force and torque and the dashpots'
    shares, zero (_fast_kernel: M_* and F_* columns).

    What a contact reads of a sphere then lies in one row of the one, and what it adds in one
    row of the other. That matters most where the spheres' data outgrows the L3 cache: against
    ten arrays, a step of the settled 64 000 bed takes 11 % less time (its contact pass a fifth
    less), the 8000 bed's about 5 % less, the 1000 bed's the same
    (docs/engines.md#settled-bed-bench-all-four-engines). The kick, the drift and
    the contact loop index the rows themselves (numba compiles a view's strided indexing into
    code a quarter slower: measured on the kick); the views serve Python and the bonds. Only
    the layout changes, not a number."""
    k = _kernels()
    n = radius.shape[0]
    state, loads = np.zeros((n, k.M_COLUMNS)), np.zeros((n, k.F_COLUMNS))
    motion = Motion(*(state[:, c:c + 3] for c in (k.M_POSITION, k.M_VELOCITY, k.M_SPIN,
                                                   k.M_ACC, k.M_ANG)), state)
    motion.position[:], motion.velocity[:], motion.spin[:] = position, velocity, spin
    state[:, k.M_RADIUS] = radius
    return motion, (loads[:, k.F_FORCE:k.F_TORQUE], loads[:, k.F_TORQUE:k.F_DASHPOT],
                    loads[:, k.F_DASHPOT:], loads)


class Inertia(NamedTuple):
    """(N,) true and inertial (density-scaled) masses, moments of inertia, their inverses (0 for
    fixed spheres) and the fixed flags."""

    mass: np.ndarray
    inertial_mass: np.ndarray
    inertial_inertia: np.ndarray
    inverse_mass: np.ndarray
    inverse_inertia: np.ndarray
    fixed: np.ndarray


def _bodies(system: System) -> Bodies:
    return Bodies(
        system.body_inverse_radius,
        system.body_inverse_mass,
        system.body_true_inverse_mass,
        system.body_normal_compliance,
        system.body_shear_compliance,
        np.ascontiguousarray(system.wall_point, dtype=np.float64).reshape(-1, 3),
        np.ascontiguousarray(system.wall_normal, dtype=np.float64).reshape(-1, 3),
    )


def _candidates(neighbours: NeighbourList, system: System) -> Candidates:
    """The list with each candidate's bond (its pair key among the bonds' keys)."""
    bond = np.full(neighbours.key.size, -1, dtype=np.int64)
    if system.bonds is not None and neighbours.pair_count:
        order = np.argsort(system.bond_keys, kind="stable")
        keys = system.bond_keys[order]
        pairs = neighbours.key[:neighbours.pair_count]
        at = np.minimum(np.searchsorted(keys, pairs), keys.size - 1)
        hit = keys[at] == pairs
        bond[:neighbours.pair_count][hit] = order[at[hit]]
    constants = _kernels().pair_constants(neighbours.i, neighbours.partner, _bodies(system))
    return Candidates(neighbours.i, neighbours.partner, int(neighbours.pair_count), bond,
                      constants)


class BondArrays(NamedTuple):
    """What the bonds remember (own_solver.bonds.BondState as arrays the kernel updates) and
    their table values at a report step (_fast_kernel.B_* columns)."""

    intact: np.ndarray
    normal: np.ndarray
    shear_force: np.ndarray
    twisting_moment: np.ndarray
    bending_moment: np.ndarray


def _bond_arrays(system: System, position, bond_state: BondState | None = None) -> tuple:
    """(constants, state arrays, table) of the system's bonds (empty ones without bonds); the
    state a copy of ``bond_state``, or the unloaded one at ``position``."""
    if system.bonds is None:
        empty = np.zeros(0)
        constants = BondConstants(np.zeros(0, np.int64), np.zeros(0, np.int64),
                                  *([empty] * (len(BondConstants._fields) - 2)))
        state = BondArrays(np.zeros(0, bool), np.zeros((0, 3)), np.zeros((0, 3)), empty,
                           np.zeros((0, 3)))
        return constants, state, np.zeros((0, 6))
    constants = BondConstants(*(np.ascontiguousarray(field) for field in system.bonds))
    start = bond_state if bond_state is not None else initial_bond_state(system.bonds, position)
    state = BondArrays(*(np.array(getattr(start, name)) for name in BondArrays._fields))
    return constants, state, np.zeros((constants.i.shape[0], 6))


def _bond_views(state: BondArrays, table: np.ndarray):
    """(BondState, BondForces) views of the kernel's arrays, as the recorder reads them."""
    bond_state = BondState(state.intact.copy(), state.normal, state.shear_force,
                           state.twisting_moment, state.bending_moment)
    forces = BondForces(None, None, None, table[:, 0].copy(), table[:, 1].copy(),
                        table[:, 2].copy(), table[:, 3].copy(), table[:, 4].copy(),
                        table[:, 5].copy(), 0.0, 0.0)
    return bond_state, forces


# --------------------------------------------------------------------------------------------
# the evaluation as the run loop and the recorder see it


class _Candidates:
    """Per-candidate table buffers (gap, fn, |ft|, and fx, fy, fz of the force on i by the
    partner), grown when the list grows; ``tables`` is the tuple the kernel writes them
    through (_fast_kernel._contact_loop)."""

    def __init__(self):
        self.capacity = -1

    def fit(self, size: int):
        if size > self.capacity:
            self.capacity = int(size * 1.25) + 16
            self.gap_buffer = np.zeros(self.capacity)
            self.fn_buffer = np.zeros(self.capacity)
            self.ft_buffer = np.zeros(self.capacity)
            self.force_buffers = tuple(np.zeros(self.capacity) for _ in range(3))
        self.gap = self.gap_buffer[:size]
        self.fn = self.fn_buffer[:size]
        self.ft = self.ft_buffer[:size]
        self.fx, self.fy, self.fz = (buffer[:size] for buffer in self.force_buffers)
        self.tables = (self.gap, self.fn, self.ft, self.fx, self.fy, self.fz)


class FastEvaluation:
    """The fields of :class:`own_solver.interactions.Evaluation` the run loop and the recorder
    read (duck-typed); the contacts table fields are selected from the per-candidate arrays when
    asked for. Valid until the state it views is advanced."""

    bond_state = None
    bond_forces = None
    revealed = 0.0

    def __init__(self, force, torque, reported, history, candidates, elastic, dashpots, loss,
                 bonds=None):
        if bonds is not None:
            self.bond_state, self.bond_forces = bonds
        self.force = force
        self.torque = torque
        self.reported_force = reported
        self.history = history
        self.elastic = elastic
        self.dashpots = dashpots
        self.loss = loss
        self._candidates = candidates
        self._live = np.flatnonzero(history.touching)

    @property
    def contact_i(self):
        return self.history.neighbours.i[self._live]

    @property
    def contact_partner(self):
        return self.history.neighbours.partner[self._live]

    @property
    def overlap(self):
        return -self._candidates.gap[self._live]

    @property
    def normal_force(self):
        return self._candidates.fn[self._live]

    @property
    def tangential_force(self):
        return self._candidates.ft[self._live]

    @property
    def capillary_force(self):
        return np.zeros(self._live.size)

    @property
    def contact_force(self):
        c = self._candidates
        return np.column_stack([c.fx[self._live], c.fy[self._live], c.fz[self._live]])


def _elastic(sums, bond=0.0):
    """The elastic energies from the kernel's sums (S_NORMAL, S_TANGENTIAL, S_ROLLING first)."""
    return {
        "normal": float(sums[0]),
        "tangential": float(sums[1]),
        "rolling": float(sums[2]),
        "capillary": 0.0,
        "bond": float(bond),
    }


def evaluate(
    system: System,
    position,
    velocity,
    spin,
    neighbours: NeighbourList,
    history,
    bond_state,
    dt: float,
) -> FastEvaluation:
    """Drop-in for :func:`own_solver.interactions.evaluate` (same arguments, same results to
    round-off) for the scenarios :func:`covers` accepts. ``history`` is an :class:`AlignedHistory`
    (updated in place and returned as the new history) or, on the first call, the reference's
    (empty) ``ContactHistory``."""
    if covers(system):
        raise ValueError(f"the fast kernel does not cover this scenario: {covers(system)}")
    deleted_t = deleted_r = 0.0
    if not isinstance(history, AlignedHistory):
        if history.key.size:
            raise ValueError("the fast kernel starts from an empty history")
        history = _empty_aligned(neighbours)
    elif history.neighbours is not neighbours:
        history, (deleted_t, deleted_r) = carry_history(history, neighbours)
    n = system.n_spheres
    # the velocity arrays hold the half-step velocities (derived=False below)
    motion, (force, torque, dashpot, load_rows) = sphere_rows(system.radius, position, velocity,
                                                              spin)
    reported = np.zeros((n, 3))
    candidates = _Candidates()
    candidates.fit(neighbours.key.size)
    k = _kernels()
    sums = np.zeros(k.S_SIZE)
    constants, state, table = _bond_arrays(system, motion.position, bond_state)
    loads_on = (force, torque, dashpot, reported, sums, load_rows)
    k.contact_forces(_candidates(neighbours, system), _bodies(system), system.law, motion,
                     False, float(dt), history.rows, history.touching, state.intact, loads_on,
                     True, candidates.tables)
    if system.bonds is not None:
        k.bond_forces(constants, state, motion, False, float(dt), loads_on, True, table)
    dashpots = {"contact_damping": (dashpot[:, 0:3], dashpot[:, 3:6]),
                "friction": (dashpot[:, 6:9], dashpot[:, 9:12])}
    loss = {
        "friction": float(sums[k.S_FRICTION_LOSS]) + deleted_t,
        "rolling": float(sums[k.S_ROLLING_LOSS]) + deleted_r,
        "capillary": 0.0,
        "bond_breakage": float(sums[k.S_BREAKAGE] - sums[k.S_REVEALED]),
    }
    bonds = _bond_views(state, table) if system.bonds is not None else None
    evaluation = FastEvaluation(force, torque, reported, history, candidates,
                                _elastic(sums, sums[k.S_BOND_ENERGY]), dashpots, loss, bonds)
    evaluation.revealed = float(sums[k.S_REVEALED])
    return evaluation


# --------------------------------------------------------------------------------------------
# the compiled step loop


#: the smallest neighbour list whose contact forces go to the threads: a step on threads starts
#: three parallel regions, ~2 µs each on OpenMP's pool (_fast_kernel: the thread pool), and a
#: list of 1024 candidates takes ~0.1 ms serially; the settled 1000-sphere bed (3500
#: candidates) steps in 0.24 ms on two threads against 0.32 ms on one
PARALLEL_MIN_CANDIDATES = 1024


#: partitions of the spheres for the threads (contact_forces_parallel); 0: one per thread
#: (the tests ask for others: the numbers do not depend on it)
PARTITIONS = 0


def partitions(neighbours: NeighbourList, n_spheres: int, count: int):
    """contact_forces_parallel's ``work`` for ``count`` partitions of the spheres: consecutive
    runs of whole _fast_kernel.BLOCKs with about the same number of candidates (by their sphere
    i) each; where each partition's sphere pairs and sphere–wall pairs start in the list; its
    *cross* pairs — sphere pairs whose partner lies beyond the partition — sorted, where each
    partition's start, and their buffer rows; the blocks' energy sums.

    Only the cross pairs need the buffer, and spheres that are near in space should be near in
    index for them to be few (a bed built layer by layer: 3.5 % of the pairs for two
    partitions of the settled 8000 bed); any order gives the same numbers."""
    k = _kernels()
    block = k.BLOCK
    cand_i, partner, pairs = neighbours.i, neighbours.partner, neighbours.pair_count
    blocks = -(-n_spheres // block)
    per_block = np.bincount(cand_i // block, minlength=blocks).cumsum()
    shares = np.arange(1, count) * (cand_i.size / count)
    inner = np.minimum(np.searchsorted(per_block, shares) + 1, blocks) * block
    parts = np.concatenate(([0], np.minimum(inner, n_spheres), [n_spheres])).astype(np.int64)
    pair_i, wall_i = cand_i[:pairs], cand_i[pairs:]
    pair_start = np.searchsorted(pair_i, parts).astype(np.int64)
    wall_start = (pairs + np.searchsorted(wall_i, parts)).astype(np.int64)
    owner = np.searchsorted(parts, pair_i, side="right") - 1
    cross = np.flatnonzero(partner[:pairs] >= parts[owner + 1]).astype(np.int64)
    cross_start = np.searchsorted(cross, pair_start).astype(np.int64)
    return (parts, pair_start, wall_start, cross, cross_start, np.zeros((cross.size, k.W_COLUMNS)),
            np.zeros((blocks, k.T_SIZE)), np.zeros((blocks, k.K_SIZE)))


def _threads(asked: int | None) -> int:
    """The threads a run's parallel loops take: ``asked`` (default 1: threads are asked for,
    never assumed — a process that has started numba's thread pool must not fork, and the
    workbench's runner forks), at most numba's pool (``NUMBA_NUM_THREADS``, else every core)."""
    import numba

    pool = int(numba.config.NUMBA_NUM_THREADS)
    return 1 if asked is None else max(1, min(int(asked), pool))


class Driver:
    """The state of a compiled run and the steps that advance it (solver.run, kernel="numba").

    ``position``, ``velocity``, ``spin`` (and ``acc``, ``ang``) start as copies of the given
    arrays and are advanced in place; between calls of :meth:`advance` they hold the state after
    a whole step, as in the reference loop. ``threads`` (default 1; at most numba's
    ``NUMBA_NUM_THREADS``): above 1 the contact forces run on that many threads
    (_fast_kernel.contact_forces_parallel), with the same numbers to the last bit."""

    def __init__(
        self, system: System, position, velocity, spin, dt: float, skin_m: float, reach_m: float,
        threads: int | None = None,
    ):
        if covers(system):
            raise ValueError(f"the fast kernel does not cover this scenario: {covers(system)}")
        k = self._k = _kernels()
        n = system.n_spheres
        self.system = system
        self.dt = float(dt)
        self.motion, (self.force, self.torque, self.dashpot, load_rows) = sphere_rows(
            system.radius, position, velocity, spin)
        self.position, self.velocity, self.spin, self.acc, self.ang = self.motion[:5]
        self.reported = np.zeros((n, 3))
        self.bodies = _bodies(system)
        self.applied = np.zeros((n, 3))
        self.gravity = np.ascontiguousarray(system.gravity, dtype=np.float64)
        fixed = np.ascontiguousarray(system.fixed, dtype=bool)
        # zero for fixed spheres (kick_plain relies on it; kick tests ``fixed``)
        self.inertia = Inertia(system.mass, system.inertial_mass, system.inertial_inertia,
                               np.where(fixed, 0.0, 1.0 / system.inertial_mass),
                               np.where(fixed, 0.0, 1.0 / system.inertial_inertia), fixed)
        self.sums, self.out, self.ledger = np.zeros(k.S_SIZE), np.zeros(k.O_SIZE), np.zeros(
            k.L_SIZE)
        self.loads_on = (self.force, self.torque, self.dashpot, self.reported, self.sums,
                         load_rows)
        self.global_damping = (float(system.local_damping), float(system.viscous_damping))
        self.skin_m, self.reach_m = float(skin_m), float(reach_m)
        self.rebuild_squared = (0.5 * self.skin_m) ** 2
        self.candidates = _Candidates()
        self.bond_constants, self.bond_state, self.bond_table = _bond_arrays(system,
                                                                             self.position)
        self.threads = _threads(threads)
        self.neighbours = self._build()
        self.pairs = _candidates(self.neighbours, system)
        self.history = _empty_aligned(self.neighbours)
        self.candidates.fit(self.neighbours.key.size)
        self.work = self._work()
        self.drifted = False
        self.rebuilds = 0
        loads = system.loads
        self.applied_loads = (
            np.ascontiguousarray(loads.sphere, dtype=np.int64),
            np.ascontiguousarray(loads.direction, dtype=np.float64).reshape(-1, 3),
            np.ascontiguousarray(np.atleast_2d(loads.times_s), dtype=np.float64),
            np.ascontiguousarray(np.atleast_2d(loads.forces_N), dtype=np.float64),
            np.ascontiguousarray(loads.count, dtype=np.int64),
            self.applied,
        )

    @property
    def _tables(self):
        return self.candidates.tables

    def _build(self) -> NeighbourList:
        s = self.system
        return build_neighbour_list(
            np.ascontiguousarray(self.position), s.radius, s.wall_point, s.wall_normal,
            self.reach_m, self.skin_m
        )

    def rebuild(self):
        """A new neighbour list for the current positions, the history carried over (the
        energy of springs it drops goes into the next step's losses)."""
        neighbours = self._build()
        self.history, (lost_t, lost_r) = carry_history(self.history, neighbours)
        self.ledger[self._k.L_PENDING_T] += lost_t
        self.ledger[self._k.L_PENDING_R] += lost_r
        self.neighbours = neighbours
        self.pairs = _candidates(neighbours, self.system)
        self.candidates.fit(neighbours.key.size)
        self.work = self._work()
        self.rebuilds += 1

    def _work(self):
        """contact_forces_parallel's partitions and buffers (:func:`partitions`) for the
        current list when the run steps on threads (:meth:`_on_threads`), else the one
        partition of the serial loops (which the serial kernel ignores: the same numbers)."""
        k, nb, n = self._k, self.neighbours, self.system.n_spheres
        if not self._on_threads():
            return k.single_partition(nb.i, nb.pair_count, n)
        return partitions(nb, n, PARTITIONS or self.threads)

    def _on_threads(self) -> bool:
        """The run has more than one thread and the list at least PARALLEL_MIN_CANDIDATES
        candidates."""
        return self.threads > 1 and self.neighbours.key.size >= PARALLEL_MIN_CANDIDATES

    def initial(self) -> FastEvaluation:
        """The evaluation at t = 0 (dt = 0, velocities as given), the accelerations from it and
        the powers the ledger's first trapezoid starts from; loads numba's compiled code."""
        k, s, nb = self._k, self.system, self.neighbours
        if self.system.loads.sphere.size:
            k.applied_forces(0.0, self.applied_loads)
        k.contact_forces(self.pairs, self.bodies, s.law, self.motion, True, 0.0,
                         self.history.rows, self.history.touching, self.bond_state.intact,
                         self.loads_on, True, self._tables)
        if s.bonds is not None:
            k.bond_forces(self.bond_constants, self.bond_state, self.motion, True, 0.0,
                          self.loads_on, True, self.bond_table)
        force, torque, dashpot = self.force.copy(), self.torque.copy(), self.dashpot.copy()
        k.kick(0.0, False, self.motion, self.loads_on, self.inertia, self.gravity, self.applied,
               bool(s.loads.sphere.size), self.global_damping, nb.reference_position, self.out)
        ledger = self.ledger
        ledger[k.L_P_DAMPING], ledger[k.L_P_FRICTION] = self.out[k.O_DAMPING], self.out[
            k.O_FRICTION]
        ledger[k.L_P_GLOBAL], ledger[k.L_P_EXTERNAL] = -self.out[k.O_GLOBAL], self.out[
            k.O_EXTERNAL]
        ledger[k.L_E_NORMAL : k.L_E_ROLLING + 1] = self.sums[0:3]
        ledger[k.L_E_BOND] = self.sums[k.S_BOND_ENERGY] if s.bonds is not None else 0.0
        dashpots = {"contact_damping": (dashpot[:, 0:3], dashpot[:, 3:6]),
                    "friction": (dashpot[:, 6:9], dashpot[:, 9:12])}
        loss = {"friction": 0.0, "rolling": 0.0, "capillary": 0.0, "bond_breakage": 0.0}
        evaluation = FastEvaluation(
            force, torque, self.reported, self.history, self.candidates,
            self.elastic(), dashpots, loss, self._bonds(),
        )  # fmt: skip
        # load the remaining compiled functions now (nothing is advanced), not inside wall_s
        self.advance(1, 0, -1)
        carry_history(self.history, self.neighbours)
        return evaluation

    def advance(self, first_step: int, last_step: int, report_step: int):
        """Steps first_step..last_step; returns (step, code) as _fast_kernel.advance. On
        REBUILD the positions of ``step`` are drifted: call :meth:`rebuild`, then advance again
        from ``step``."""
        s, nb = self.system, self.neighbours
        k = self._k
        run = k.advance
        if self._on_threads():
            k.set_threads(self.threads)
            run = k.threaded_advance()
        step, code = run(
            first_step, last_step, report_step, self.drifted, self.dt, self.rebuild_squared,
            self.pairs, nb.reference_position, self.bodies, s.law, self.motion,
            self.inertia, self.gravity, self.applied_loads, self.global_damping,
            self.history.rows, self.history.touching, self.bond_constants, self.bond_state,
            self.bond_table, self.loads_on, self._tables, self.out, self.ledger, self.work)
        self.drifted = code == k.REBUILD
        return int(step), int(code)

    def prepare(self) -> None:
        """Load (or, the first time on a machine, compile) the step kernel this run uses, by
        advancing over an empty range of steps (the kernel returns at once and changes nothing):
        solver.run calls it before its clock starts, so that ``wall_s`` times the stepping and
        not the compilation (about 40 s for the threaded kernel)."""
        drifted = self.drifted
        self.advance(1, 0, -1)
        self.drifted = drifted

    def evaluation(self) -> FastEvaluation:
        """The contacts of the last step (its table values if it was the report step)."""
        return FastEvaluation(
            None, None, self.reported, self.history, self.candidates,
            self.elastic(), None, None, self._bonds(),
        )  # fmt: skip

    def _bonds(self):
        if self.system.bonds is None:
            return None
        return _bond_views(self.bond_state, self.bond_table)

    def elastic(self) -> dict:
        k = self._k
        return _elastic(self.ledger[k.L_E_NORMAL : k.L_E_ROLLING + 1], self.ledger[k.L_E_BOND])

    def dissipated(self) -> dict:
        k, ledger = self._k, self.ledger
        return {
            "contact_damping": float(ledger[k.L_CONTACT_DAMPING]),
            "friction": float(ledger[k.L_FRICTION]),
            "rolling": float(ledger[k.L_ROLLING]),
            "global_damping": float(ledger[k.L_GLOBAL]),
            "bond_breakage": float(ledger[k.L_BREAKAGE]),
            "capillary": 0.0,
        }

    def external_work(self) -> float:
        return float(self.ledger[self._k.L_EXTERNAL_WORK])

    def supplied_work(self) -> float:
        return float(self.ledger[self._k.L_SUPPLIED])
