"""The compiled fast path: one force evaluation as a numba loop over the neighbour list.

This is the same physics as :func:`own_solver.interactions.evaluate` — which stays the readable
reference, and whose functions (normal.py, tangential.py, rolling.py, geometry.py) each line
below mirrors, in the same order of operations — written as one serial loop over candidate
pairs, for scenarios without bonds and liquid bridges (:func:`covers`). A test holds the two to
the same forces and torques to 1e-12 relative for the same state (tests/own_solver/test_fast.py).

Why a JIT earns its place (measured; docs in the report of the change): the numpy evaluation
costs ~35 array passes over the candidates per step, each allocating its result, plus ~100 µs
of Python per step; at N = 8000 that is 2.1e6 particle-steps/s against LIGGGHTS's 4.6e6. One
compiled pass over the candidates touches each pair once and writes in place.

Layout (no per-step allocation, no np.add.at, no Python loop over contacts):

* The contact history is stored in arrays *aligned with the neighbour list* (one row per
  candidate pair, :class:`AlignedHistory`). While the list lives, row c of the history is row c
  of the list; when the list is rebuilt the history is carried over by key matching
  (``np.searchsorted`` on the sorted pair keys, :func:`carry_history`), once per rebuild.
* Forces and torques are summed per sphere serially, in candidate order, into two accumulators
  (what the pair gives the partner, what it gives sphere i) — the order of the reference's
  ``np.bincount`` sums, so the sums agree to round-off of the per-pair values.
* Two history buffers are swapped every step (read old, write new); the per-sphere and
  per-candidate outputs are buffers reused from step to step. An :class:`FastEvaluation`'s arrays
  are therefore valid until the next :func:`evaluate` call — the run loop consumes them within
  the step (the recorder copies what it keeps).

Compiled with ``cache=True``: the machine code is written next to this file (``__pycache__``),
so the many short ``python -m own_solver`` processes of the workbench load it instead of
compiling (~1 s cold per process otherwise). numba is imported lazily, only when this path runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .neighbours import NeighbourList
from .system import System

_SQRT_5_6 = math.sqrt(5.0 / 6.0)


def available() -> bool:
    """numba can be imported (the fast path needs it)."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def covers(system: System) -> str:
    """'' if the fast kernel covers the scenario, else the reason it does not."""
    if system.bonds is not None:
        return "bonds are evaluated by the numpy path only"
    if system.capillary is not None:
        return "liquid bridges are evaluated by the numpy path only"
    return ""


# --------------------------------------------------------------------------------------------
# history aligned with the neighbour list


@dataclass
class AlignedHistory:
    """Per-candidate contact history, row c = candidate c of ``neighbours``."""

    neighbours: NeighbourList
    normal: np.ndarray  # (C, 3)
    tangential_force: np.ndarray  # (C, 3)
    tangential_stiffness: np.ndarray  # (C,)
    rolling_moment: np.ndarray  # (C, 3)
    touching: np.ndarray  # (C,) bool
    tangential_energy: np.ndarray  # (C,)
    rolling_energy: np.ndarray  # (C,)


def _empty_aligned(neighbours: NeighbourList) -> AlignedHistory:
    c = neighbours.key.size
    return AlignedHistory(
        neighbours,
        np.zeros((c, 3)),
        np.zeros((c, 3)),
        np.zeros(c),
        np.zeros((c, 3)),
        np.zeros(c, dtype=bool),
        np.zeros(c),
        np.zeros(c),
    )


def carry_history(history: AlignedHistory, neighbours: NeighbourList):
    """The history of the old list carried to a rebuilt one by key matching (both sorted).

    Returns (new history, tangential and rolling energy of touching contacts that the new list
    no longer holds — they are deleted, as the reference deletes springs whose pair is gone)."""
    old_keys, keys = history.neighbours.key, neighbours.key
    carried = _empty_aligned(neighbours)
    if old_keys.size == 0 or keys.size == 0:
        lost = history.touching
        return carried, (
            float(history.tangential_energy[lost].sum()),
            float(history.rolling_energy[lost].sum()),
        )
    index = np.minimum(np.searchsorted(old_keys, keys), old_keys.size - 1)
    found = (old_keys[index] == keys) & history.touching[index]
    rows = index[found]
    for name in (
        "normal",
        "tangential_force",
        "tangential_stiffness",
        "rolling_moment",
        "touching",
        "tangential_energy",
        "rolling_energy",
    ):
        getattr(carried, name)[found] = getattr(history, name)[rows]
    kept = np.zeros(old_keys.size, dtype=bool)
    kept[rows] = True
    lost = history.touching & ~kept
    return carried, (
        float(history.tangential_energy[lost].sum()),
        float(history.rolling_energy[lost].sum()),
    )


# --------------------------------------------------------------------------------------------
# the kernel (compiled lazily on first use)

_KERNEL = None


def _kernel():
    global _KERNEL
    if _KERNEL is None:
        from ._fast_kernel import pair_loop

        _KERNEL = pair_loop
    return _KERNEL


def fused_integrator():
    """(kick_drift, accelerate_kick): the integrator's element-wise steps compiled, in place."""
    from ._fast_kernel import accelerate_kick, kick_drift

    return kick_drift, accelerate_kick


class FastEvaluation:
    """The same fields as :class:`own_solver.interactions.Evaluation` (duck-typed); the contacts
    table fields are selected from the per-candidate arrays when asked for."""

    bond_state = None
    bond_forces = None
    revealed = 0.0

    def __init__(self, workspace, history, elastic, power, loss):
        self.force = workspace.force
        self.torque = workspace.torque
        self.reported_force = workspace.reported
        self.history = history
        self.elastic = elastic
        self.power = power
        self.loss = loss
        self._workspace = workspace
        self._live = None

    def _select(self, array):
        if self._live is None:
            self._live = np.flatnonzero(self.history.touching)
        return array[self._live]

    @property
    def contact_i(self):
        return self._select(self.history.neighbours.i)

    @property
    def contact_partner(self):
        return self._select(self.history.neighbours.partner)

    @property
    def overlap(self):
        return -self._select(self._workspace.gap)

    @property
    def normal_force(self):
        return self._select(self._workspace.fn_reported)

    @property
    def tangential_force(self):
        return self._select(self._workspace.ft_reported)

    @property
    def capillary_force(self):
        return np.zeros(self._live.size if self._live is not None else self.contact_i.size)


class _Workspace:
    """Buffers reused from step to step (resized when the neighbour list grows)."""

    def __init__(self, n: int):
        self.force, self.torque, self.reported = (np.zeros((n, 3)) for _ in range(3))
        self.on_partner, self.on_i = np.zeros((n, 3)), np.zeros((n, 3))
        self.torque_i, self.torque_p = np.zeros((n, 3)), np.zeros((n, 3))
        self.reported_p, self.reported_i = np.zeros((n, 3)), np.zeros((n, 3))
        self.sums = np.zeros(8)
        self.capacity = -1
        self.spare = None

    def per_candidate(self, neighbours: NeighbourList):
        c = neighbours.key.size
        if c > self.capacity:
            self.capacity = int(c * 1.25) + 16
            self.gap_buffer = np.zeros(self.capacity)
            self.fn_buffer = np.zeros(self.capacity)
            self.ft_buffer = np.zeros(self.capacity)
            self.spare = None
        self.gap = self.gap_buffer[:c]
        self.fn_reported = self.fn_buffer[:c]
        self.ft_reported = self.ft_buffer[:c]


def _spare_history(workspace: _Workspace, neighbours: NeighbourList, not_this: AlignedHistory):
    """A history buffer for the new values, not the one being read (two are swapped)."""
    spare = workspace.spare
    if (
        spare is None
        or spare is not_this
        or spare.neighbours is not neighbours
        or spare.normal.shape[0] != neighbours.key.size
    ):
        spare = _empty_aligned(neighbours)
    workspace.spare = not_this
    return spare


_WORKSPACES: dict[int, _Workspace] = {}


def evaluate(
    system: System,
    position,
    velocity_half,
    spin_half,
    velocity_pred,
    spin_pred,
    neighbours: NeighbourList,
    history,
    bond_state,
    dt: float,
) -> FastEvaluation:
    """Drop-in for :func:`own_solver.interactions.evaluate` (same arguments, same results to
    round-off) for the scenarios :func:`covers` accepts. ``history`` is an :class:`AlignedHistory`
    or, on the first call, the reference's (empty) ``ContactHistory``."""
    if covers(system):
        raise ValueError(f"the fast kernel does not cover this scenario: {covers(system)}")
    workspace = _WORKSPACES.get(id(system))
    if workspace is None or workspace.force.shape[0] != system.n_spheres:
        workspace = _Workspace(system.n_spheres)
        _WORKSPACES.clear()  # one run at a time per process keeps its buffers
        _WORKSPACES[id(system)] = workspace
    deleted_t = deleted_r = 0.0
    if not isinstance(history, AlignedHistory):
        if history.key.size:
            raise ValueError("the fast kernel starts from an empty history")
        history = _empty_aligned(neighbours)
    elif history.neighbours is not neighbours:
        history, (deleted_t, deleted_r) = carry_history(history, neighbours)
    workspace.per_candidate(neighbours)
    new = _spare_history(workspace, neighbours, history)
    _kernel()(
        neighbours.i,
        neighbours.partner,
        np.int64(neighbours.pair_count),
        position,
        velocity_half,
        spin_half,
        velocity_pred,
        spin_pred,
        system.radius,
        system.body_inverse_radius,
        system.body_inverse_mass,
        system.body_true_inverse_mass,
        system.body_normal_compliance,
        system.body_shear_compliance,
        system.wall_point,
        system.wall_normal,
        np.int64(system.normal_model == "hooke"),
        float(system.normal_stiffness),
        float(system.tangential_stiffness),
        float(system.zeta),
        float(system.friction),
        float(system.rolling_friction),
        bool(system.tension_at_separation),
        bool(system.tangential_damping),
        float(dt),
        history.normal,
        history.tangential_force,
        history.tangential_stiffness,
        history.rolling_moment,
        history.touching,
        history.tangential_energy,
        history.rolling_energy,
        new.normal,
        new.tangential_force,
        new.tangential_stiffness,
        new.rolling_moment,
        new.touching,
        new.tangential_energy,
        new.rolling_energy,
        workspace.gap,
        workspace.fn_reported,
        workspace.ft_reported,
        workspace.on_partner,
        workspace.on_i,
        workspace.torque_i,
        workspace.torque_p,
        workspace.reported_p,
        workspace.reported_i,
        workspace.force,
        workspace.torque,
        workspace.reported,
        workspace.sums,
    )
    s = workspace.sums
    elastic = {"normal": s[0], "tangential": s[1], "rolling": s[2], "capillary": 0.0, "bond": 0.0}
    power = {"contact_damping": s[3], "friction": s[4]}
    loss = {
        "friction": s[5] + deleted_t,
        "rolling": s[6] + deleted_r,
        "capillary": 0.0,
        "bond_breakage": 0.0,
    }
    return FastEvaluation(workspace, new, elastic, power, loss)
