"""The YADE driver: the program that runs inside YADE's Python.

``yade -jN -n -x run.py`` executes the entry script ``run.py`` (rendered from
``templates/yade/run.py.j2``) in YADE's own namespace, on Debian's Python 3, not on the
workbench's interpreter. The entry script loads this file (the adapter writes a copy of it into
the run directory) and calls :func:`main` with that namespace and the data file
(:data:`DATA_FILE`), which holds every number of the adapter's plan in SI (YADE has no units).

So this module uses the standard library only. It never imports the workbench (the run
directory is self-contained) and never imports YADE: YADE's names (``O``, ``Vector3``,
``utils`` and the engine and material classes) come in as the namespace :func:`main` is given.
Its pure parts (the load sum, the leapfrog realignment, the rows, the contact force on the
table's sphere, the elastic energy, the readback, the CSV format, the timing record) work on
plain values and are tested without YADE
(``tests/engines/test_yade_driver.py``); :class:`Driver` applies them to YADE.

What a run does (docs/engines.md#yade-script-conventions):

* materials, spheres, axis-aligned walls, the engine list ``ForceResetter``,
  ``InsertionSortCollider``, ``InteractionLoop`` (the law's functors), a ``PyRunner`` every step
  (:meth:`Driver.step`) and ``NewtonIntegrator``; then the bonds (cohesive interactions created
  at the initial distance);
* ``O.run(N + 1, True)``: the extra step supplies v(N+½) for the last row;
* the tables (``particles.csv``, ``contacts.csv``, ``bonds.csv``, ``energy.csv``, and
  ``cell.csv`` for a periodic cell), the parameters YADE computed for the first contact of each
  kind (``readback.json``), the timing marks (``bench_timing.json``) and, last,
  ``wb_status.json``.

Sampling (docs/engines.md#yade-output-and-realignment): the PyRunner runs after the contact
forces of step n and before the integrator, where pos = x(n), ``O.forces`` = the contact and
bond forces at x(n) (no gravity, loads not yet added) and vel = v(n−½). A row is written with
x(n), F(n) and v(n) = (v(n−½) + v(n+½))/2, completed one step later. At step 0 the scenario's
v(0) becomes v(−½) = v(0) − dt/2 a(0), so the run is velocity Verlet started from v(0).

Applied loads arrive as the scenario's breakpoints; their magnitude is own_solver's own
``loads.piecewise_linear``, imported from the copy of own_solver/loads.py the adapter puts
beside this file (:data:`LOADS_FILE`; it needs numpy, which YADE's Python has), so YADE is given
the very numbers own_solver computes. The driver adds the forces after the sample is taken and
sums their work by the trapezoid rule
(docs/engines.md#yade-local-damping-gravity-loads-and-fixed-spheres).

A periodic cell (the data's ``periodic``, docs/engines.md#periodic-cell-and-stress-servo):
``O.periodic = True``, ``O.cell.setBox(L)`` and ``homoDeform`` 2 (the spheres' velocities carry
the affine field ``velGrad x``). The servo runs in the same hook, after the sample:
p = −tr(``utils.getStress()``)/3 of the contact forces at x(n) in the cell of step n, the
rate from own_solver's ``periodic.servo_strain_rate`` (the bundle's copy of that function,
:data:`SERVO_FILE`), and ``O.cell.velGrad = Matrix3.Identity * rate``: YADE defers the
assignment to this step's integrator, so the rate moves the spheres and the cell from step n to
n + 1, as own_solver's servo does. The cell table holds O.cell.size and −diag(getStress()) of
the same state as the sample's contacts. The particle rows hold the fluctuation velocities
(:func:`fluctuation_velocity`).
"""

from __future__ import annotations

import gc
import json
import math
import socketserver
import threading
import time

#: The data file's format; the adapter writes it, :func:`check_format` refuses another.
FORMAT = 1
DATA_FILE = "yade_input.json"
#: the bundle's copy of own_solver/loads.py (the one definition of a load's magnitude)
LOADS_FILE = "wb_loads.py"
STATUS_FILE = "wb_status.json"
READBACK_FILE = "readback.json"
TIMING_FILE = "bench_timing.json"
PARTICLES_FILE = "particles.csv"
CONTACTS_FILE = "contacts.csv"
BONDS_FILE = "bonds.csv"
ENERGY_FILE = "energy.csv"
CELL_FILE = "cell.csv"
#: the bundle's copy of own_solver.periodic.servo_strain_rate (the one definition of the servo)
SERVO_FILE = "wb_servo.py"

PARTICLE_COLUMNS = ("t_s", "id", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s",
                    "wx_rad_s", "wy_rad_s", "wz_rad_s", "fx_N", "fy_N", "fz_N")
CONTACT_COLUMNS = ("t_s", "i", "j", "overlap_m", "fn_N", "ft_N", "fx_N", "fy_N", "fz_N")
BOND_COLUMNS = ("t_s", "i", "j", "intact")
ENERGY_COLUMNS = ("t_s", "elastic_J", "load_work_J")
#: workbench.trajectory.CELL_COLUMNS (the driver cannot import the workbench; a test ties them)
CELL_COLUMNS = ("t_s", "lx_m", "ly_m", "lz_m", "sxx_Pa", "syy_Pa", "szz_Pa")
#: A ViscEl spring this close (relative, in |F_s|²) to its Coulomb cap is a sliding one: YADE
#: rescaled it onto the cap, which leaves it there to a few roundings (viscel_shear_dashpot).
SLIDING_TOLERANCE = 1e-12
#: Where a particle row holds v and ω (PARTICLE_COLUMNS).
VELOCITY_COLUMN, ANGULAR_VELOCITY_COLUMN = 5, 8

#: The contact law of each of the adapter's laws (the Law2 functor of the InteractionLoop).
CONTACT_LAW = {"hertz": "Law2_ScGeom_MindlinPhys_Mindlin",
               "hooke": "Law2_ScGeom_ViscElPhys_Basic",
               "cohfrict": "Law2_ScGeom6D_CohFrictPhys_CohesionMoment"}
#: The numbers read back from the first interaction of each kind, and the flags.
READBACK_KEYS = ("kno", "kso", "betan", "betas", "kn", "ks", "cn", "cs", "kr", "ktw",
                 "tangensOfFrictionAngle", "normalAdhesion", "shearAdhesion", "unp")
READBACK_FLAGS = ("cohesionBroken", "cohesionDisablesFriction", "momentRotationLaw", "fragile")


# --- pure parts (no YADE) ---------------------------------------------------------------------

def check_format(data):
    """The data file is the one this driver reads (its ``format``), else ValueError."""
    if data.get("format") != FORMAT:
        raise ValueError(f"yade driver: data format {data.get('format')!r}, this driver "
                         f"reads {FORMAT!r}")


def load_magnitude_function():
    """``piecewise_linear`` of the bundle's copy of own_solver/loads.py (:data:`LOADS_FILE`)."""
    import importlib

    return importlib.import_module(LOADS_FILE[:-3]).piecewise_linear


def applied_forces(loads, t, zero, magnitude):
    """{body: Σ direction F(t)} of ``loads`` = ((body, direction, times, forces), ...) at t; loads
    on one body add. ``magnitude(times, forces, count, t)`` is own_solver.loads.piecewise_linear
    (imported from the bundle's copy, :data:`LOADS_FILE`); ``zero`` the zero vector (a Vector3 in
    YADE)."""
    out = {}
    for body, direction, times, forces in loads:
        out[body] = out.get(body, zero) + direction * magnitude(times, forces, len(times), t)
    return out


def load_work_step(force_before, force_now, position_now, position_before):
    """Work of a load over one step: the trapezoid of F(n−1) and F(n) over x(n) − x(n−1)."""
    return 0.5 * (force_before + force_now).dot(position_now - position_before)


def half_step_back(velocity, force, mass, gravity, dt):
    """v(−½) = v(0) − dt/2 (F/m + g): YADE's leapfrog holds v(n−½)."""
    return velocity - 0.5 * dt * (force / mass + gravity)


def half_step_back_angular(angular_velocity, torque, inertia, dt, vector):
    """ω(−½) = ω(0) − dt/2 T/I (principal moments ``inertia``); ``vector`` builds a vector."""
    return angular_velocity - 0.5 * dt * vector(torque[0] / inertia[0], torque[1] / inertia[1],
                                                torque[2] / inertia[2])


def servo_function():
    """``servo_strain_rate`` of the bundle's copy of own_solver.periodic's servo law
    (:data:`SERVO_FILE`): ε̇ = clip(g (p − p*)/p*, −ε̇_max, ε̇_max)."""
    import importlib

    return importlib.import_module(SERVO_FILE[:-3]).servo_strain_rate


def fluctuation_velocity(velocity, position, rate, dt):
    """ṽ(n−½) = v(n−½) − ε̇ x(n−1), x(n−1) = x(n) − v(n−½) dt: the velocity YADE holds at the
    hook of step n (position x(n)) less the affine field at the position it moved from.
    ``rate`` is the strain rate of the step that just ended (velGrad = rate I). With homoDeform
    2 the integrator keeps v = ṽ + velGrad x of the step's start position (it adds
    Δ(velGrad) x when the gradient changes and velGrad v dt as a sphere moves), so this is the
    fluctuation to rounding (measured on 2023.02a with a free sphere under a rate changed every
    step: 1e-16 m/s); velGrad x(n) would be off by ε̇ dt v."""
    return velocity - rate * (position - dt * velocity)


def mean_stress(stress):
    """p = −tr σ/3 of YADE's ``utils.getStress()`` (tension positive): compression positive."""
    return -(stress[0, 0] + stress[1, 1] + stress[2, 2]) / 3.0


def cell_row(t, size, stress):
    """A cell row (CELL_COLUMNS): the cell's lengths and −diag(``utils.getStress()``), the
    stress its servo acts on, compression positive."""
    return (t, size[0], size[1], size[2], -stress[0, 0], -stress[1, 1], -stress[2, 2])


def particle_row(t, sphere_id, position, velocity, angular_velocity, force):
    """A particle row (PARTICLE_COLUMNS) with v(n−½) and ω(n−½), completed by
    :func:`complete_row` one step later."""
    return [t, sphere_id, position[0], position[1], position[2],
            velocity[0], velocity[1], velocity[2],
            angular_velocity[0], angular_velocity[1], angular_velocity[2],
            force[0], force[1], force[2]]


def complete_row(row, velocity, angular_velocity):
    """v(n) = (v(n−½) + v(n+½))/2 and the same for ω, in place: the row holds the velocities of
    half a step before, ``velocity`` and ``angular_velocity`` are those of half a step after."""
    v, w = VELOCITY_COLUMN, ANGULAR_VELOCITY_COLUMN
    for c in range(3):
        row[v + c] = 0.5 * (row[v + c] + velocity[c])
        row[w + c] = 0.5 * (row[w + c] + angular_velocity[c])


def row_is_finite(row):
    return all(math.isfinite(c) for c in row)


def table_pair(a, b):
    """The scenario ids of an interaction in the tables' order: a wall (negative id) second,
    else the smaller sphere id first."""
    if b > 0 and (a < 0 or b < a):
        a, b = b, a
    return a, b


def force_on_table_i(i_is_id1, force_on_id2):
    """The contact force on the table's sphere ``i`` by body ``j`` from the force YADE applies
    on the interaction's body ``id2``: every law used here puts F on id2 and −F on id1
    (Law2_ScGeom_MindlinPhys_Mindlin and Law2_ScGeom6D_CohFrictPhys_CohesionMoment call
    applyForceAtContactPoint(−F, …, id1, …, id2), which adds its force to id1 and the opposite
    to id2; Law2_ScGeom_ViscElPhys_Basic adds −F to id1 and F to id2). ``i_is_id1``: the
    table's ``i`` (:func:`table_pair`) is the interaction's id1."""
    return -force_on_id2 if i_is_id1 else force_on_id2


def viscel_shear_dashpot(phys, geom, state1, state2, zero):
    """The tangential dashpot force Law2_ScGeom_ViscElPhys_Basic applies on body id2 but does
    not store (its ``shearForce`` is the spring alone; pkg/dem/ViscoelasticPM.cpp,
    computeForceTorqueViscEl): cs v_s while the contact sticks, nothing while it slides. v_s is
    the shear part of the contact point's relative velocity (v1 + ω1 × (c − x1)) − (v2 + ω2 ×
    (c − x2)), formed as the law forms it and from the same state (the sample is taken after the
    InteractionLoop, before the integrator). A sliding spring was rescaled onto the Coulomb cap
    |F_s|² = tan²φ |F_n|², so a spring on the cap to SLIDING_TOLERANCE is taken as sliding."""
    cap = phys.normalForce.squaredNorm() * phys.tangensOfFrictionAngle ** 2
    if phys.cs == 0.0 or phys.shearForce.squaredNorm() >= cap * (1.0 - SLIDING_TOLERANCE):
        return zero
    c = geom.contactPoint
    relative = ((state1.vel + state1.angVel.cross(c - state1.pos))
                - (state2.vel + state2.angVel.cross(c - state2.pos)))
    return phys.cs * (relative - geom.normal.dot(relative) * geom.normal)


def interaction_kind(law, other_id, phys):
    """'sphere_wall', 'bond' (an intact CohFrict bond) or 'sphere_sphere': the readback key of
    an interaction whose second body (in :func:`table_pair` order) is ``other_id``."""
    if other_id < 0:
        return "sphere_wall"
    if law == "cohfrict" and not phys.cohesionBroken:
        return "bond"
    return "sphere_sphere"


def elastic_energy(law, phys, geom):
    """Elastic energy stored in one interaction from YADE's own stiffnesses: Hertz
    2/5 k_no δ^{5/2} (k_no δ^{3/2} integrated) and the Mindlin spring |F_s|²/(2 k_s); Hooke
    k_n δ²/2 and |F_s|²/(2 k_s); a CohFrict bond |F|²/(2k) of its four springs."""
    energy = 0.0
    if law == "hertz":
        if geom.penetrationDepth > 0:
            energy += 0.4 * phys.kno * geom.penetrationDepth ** 2.5
        if phys.ks > 0:
            energy += 0.5 * phys.shearElastic.squaredNorm() / phys.ks
    elif law == "hooke":
        energy += 0.5 * phys.kn * max(geom.penetrationDepth, 0.0) ** 2
        if phys.ks > 0:
            energy += 0.5 * phys.shearForce.squaredNorm() / phys.ks
    else:
        energy += 0.5 * phys.normalForce.squaredNorm() / phys.kn
        energy += 0.5 * phys.shearForce.squaredNorm() / phys.ks
        if phys.kr > 0:
            energy += 0.5 * phys.moment_bending.squaredNorm() / phys.kr
        if phys.ktw > 0:
            energy += 0.5 * phys.moment_twist.squaredNorm() / phys.ktw
    return energy


def readback_entry(values):
    """The readback of one interaction from its ``phys.dict()``: the numbers of READBACK_KEYS
    and the flags of READBACK_FLAGS it has."""
    out = {k: float(values[k]) for k in READBACK_KEYS
           if k in values and isinstance(values[k], (int, float))}
    for k in READBACK_FLAGS:
        if k in values:
            out[k] = bool(values[k])
    return out


def csv_field(value):
    """A bool as 0/1, an int as itself, anything else as its float's repr (exact)."""
    if isinstance(value, bool):
        return str(int(value))
    if isinstance(value, int):
        return str(value)
    return repr(float(value))


def csv_text(header, rows):
    lines = [",".join(header)]
    lines += [",".join(csv_field(c) for c in row) for row in rows]
    return "\n".join(lines) + "\n"


def timing_record(marks, n_steps):
    """What ``workbench bench`` reads: the perf_counter seconds from the end of the step-0 hook
    to the start of the step-N hook (N force evaluations and integrations), None when the run
    stopped before step N."""
    start, end = marks.get("start"), marks.get("end")
    wall = end - start if start is not None and end is not None else None
    return {"wall_s": wall, "steps": n_steps, "start_s": start, "end_s": end}


def status_record(stopped, iterations, rows):
    return {"completed": not stopped, "iterations": iterations, "stopped": stopped,
            "rows": rows}


def close_servers():
    """``yade`` starts a TCP Python prompt (port 9000 and up) and an XMLRPC info server (21000
    and up) before it runs the script, and no option or environment variable turns them off.
    Shut both down at once, so concurrent runs hold no ports while they compute."""
    for obj in gc.get_objects():
        if issubclass(type(obj), socketserver.BaseServer):  # not a proxy's __class__
            def stop(server=obj):
                server.shutdown()
                server.server_close()
            threading.Thread(target=stop, daemon=True).start()


# --- the run (on YADE) ------------------------------------------------------------------------

class Driver:
    """One run: :meth:`build`, :meth:`run`, :meth:`write`. ``yade`` is the namespace YADE runs
    the entry script in (``globals()`` there): ``O``, ``Vector3``, ``utils`` and the classes."""

    def __init__(self, data, yade):
        check_format(data)
        self.data = data
        self.yade = yade
        self.O = yade["O"]
        self.vector = yade["Vector3"]
        self.law = data["law"]
        self.dt = data["dt_s"]
        self.n_steps = data["n_steps"]
        self.every = data["output_every"]
        self.gravity = self.vector(*data["gravity_m_s2"])
        self.materials = []     # material key -> YADE material id
        self.body = {}          # scenario sphere id -> YADE body id
        self.scenario_id = {}   # YADE body id -> scenario id (spheres >= 1, walls < 0)
        self.ids, self.bids, self.mobile = [], [], []
        self.bonds = []
        self.loads = []         # (body, direction, times, forces)
        self.magnitude = None   # own_solver.loads.piecewise_linear (the bundle's copy)
        self.rows, self.contact_rows, self.bond_rows, self.energy_rows = [], [], [], []
        self.periodic = data.get("periodic")  # the cell and its servo, or None
        self.servo = None       # own_solver.periodic.servo_strain_rate (the bundle's copy)
        self.rate = 0.0         # the cell's strain rate over the step that just ended
        self.cell_rows = []
        self.readback = {}
        self.pending = None     # index of the first row waiting for v(n+1/2)
        self.load_work = 0.0
        self.previous_loads = []
        self.stopped = ""
        self.marks = {}

    # --- set-up ---------------------------------------------------------------------------
    def build(self):
        self.O.dt = self.dt
        if self.periodic is not None:
            self.build_cell()
        self.build_materials()
        self.build_bodies()
        self.build_engines()
        self.build_bonds()
        self.build_loads()

    def build_cell(self):
        """The periodic cell [0, L) at rest; its spheres follow velGrad through their
        velocities (homoDeform)."""
        cell = self.periodic
        self.O.periodic = True
        self.O.cell.setBox(*cell["lengths_m"])
        self.O.cell.homoDeform = cell["homoDeform"]
        self.servo = servo_function()

    def build_materials(self):
        """One YADE material per entry (kind, keyword arguments in order); its key is its
        index."""
        for material in self.data["materials"]:
            kind = self.yade[material["kind"]]
            self.materials.append(self.O.materials.append(kind(**dict(material["args"]))))

    def build_bodies(self):
        O, utils, vector = self.O, self.yade["utils"], self.vector
        for s in self.data["spheres"]:
            bid = O.bodies.append(utils.sphere(tuple(s["center_m"]), s["radius_m"],
                                               material=self.materials[s["material"]],
                                               fixed=s["fixed"]))
            if not s["fixed"]:
                O.bodies[bid].state.vel = vector(*s["velocity_m_s"])
                O.bodies[bid].state.angVel = vector(*s["angular_velocity_rad_s"])
            self.body[s["id"]] = bid
            self.scenario_id[bid] = s["id"]
        # an infinite plane at ``position`` along ``axis``, acting on the side ``sense`` points to
        for w in self.data["walls"]:
            bid = O.bodies.append(utils.wall(w["position_m"], axis=w["axis"], sense=w["sense"],
                                             material=self.materials[w["material"]]))
            self.scenario_id[bid] = w["id"]
        self.ids = [s["id"] for s in self.data["spheres"]]
        self.bids = [self.body[sid] for sid in self.ids]
        self.mobile = [not s["fixed"] for s in self.data["spheres"]]

    def build_engines(self):
        y = self.yade
        # The PyRunner's command runs in the entry script's namespace.
        y["wb_step"] = self.step
        self.O.engines = [
            y["ForceResetter"](),
            y["InsertionSortCollider"](self.bounding_functors()),
            y["InteractionLoop"](*self.interaction_functors()),
            # after the contact forces of step n (positions x(n)), before the integrator:
            # sample, apply the loads of t(n) and set the cell's rate for the step to n + 1
            y["PyRunner"](command="wb_step()", iterPeriod=1, initRun=True, updateGlobals=False,
                          label="wb_runner"),
            y["NewtonIntegrator"](damping=self.data["local_damping"], gravity=self.gravity,
                                  label="newton"),
        ]

    def bounding_functors(self):
        y = self.yade
        return [y["Bo1_Sphere_Aabb"]()] + ([y["Bo1_Wall_Aabb"]()] if self.data["walls"] else [])

    def interaction_functors(self):
        """The InteractionLoop's geometry, physics and law functors of the law."""
        y, law = self.yade, self.law
        if law == "hertz":
            # a naive input (no "en" for a faithful one): the default Wall and YADE's en fit
            en = self.data.get("en")
            phys = (y["Ip2_FrictMat_FrictMat_MindlinPhys"](en=y["MatchMaker"](algo="val", val=en))
                    if en is not None else
                    y["Ip2_FrictMat_FrictMat_MindlinPhys"](betan=self.data["betan"],
                                                           betas=self.data["betas"]))
            return ([y["Ig2_Sphere_Sphere_ScGeom"](),
                     y["Ig2_Wall_Sphere_ScGeom"](hertzian=self.data.get("wall_hertzian", True))],
                    [phys], [y[CONTACT_LAW[law]]()])
        if law == "hooke":
            return ([y["Ig2_Sphere_Sphere_ScGeom"](), y["Ig2_Wall_Sphere_ScGeom"](hertzian=True)],
                    [y["Ip2_ViscElMat_ViscElMat_ViscElPhys"]()],
                    [y[CONTACT_LAW[law]]()])
        if law == "cohfrict":
            return ([y["Ig2_Sphere_Sphere_ScGeom6D"]()],
                    [y["Ip2_CohFrictMat_CohFrictMat_CohFrictPhys"]()],
                    [y[CONTACT_LAW[law]]()])
        raise ValueError(f"yade driver: unknown law {law!r}")

    def build_bonds(self):
        """Cohesive CohFrictPhys created now, with the initial distance as the equilibrium; the
        shear strength is the cohesion alone while the bond is intact."""
        utils = self.yade["utils"]
        for si, sj in self.data["bonds"]:
            inter = utils.createInteraction(self.body[si], self.body[sj])
            inter.phys.initCohesion = True
            inter.phys.unp = inter.geom.penetrationDepth
            inter.phys.cohesionDisablesFriction = True
            self.bonds.append((si, sj))

    def build_loads(self):
        self.loads = [(self.body[ld["sphere_id"]], self.vector(*ld["direction"]),
                       tuple(ld["times_s"]), tuple(ld["forces_N"]))
                      for ld in self.data["loads"]]
        if self.loads and self.magnitude is None:
            self.magnitude = load_magnitude_function()

    # --- the per-step hook ----------------------------------------------------------------
    def step(self):
        """The PyRunner's hook, with the timing marks around steps 0..N_STEPS."""
        s = self.O.iter
        if s == self.n_steps:
            self.marks["end"] = time.perf_counter()
        self.sample_and_load(s)
        if s == 0:
            self.marks["start"] = time.perf_counter()

    def sample_and_load(self, s):
        O, vector = self.O, self.vector
        t = s * self.dt
        loads = (applied_forces(self.loads, t, vector(0, 0, 0), self.magnitude)
                 if self.loads else {})
        if s == 0:
            self.first_half_step(loads)
        if self.pending is not None:
            self.complete_pending()
        for bid, force, x_before in self.previous_loads:
            force_now = loads.get(bid, vector(0, 0, 0))
            self.load_work += load_work_step(force, force_now, O.bodies[bid].state.pos, x_before)
        output = s % self.every == 0 and s <= self.n_steps
        if output:
            self.pending = len(self.rows)
            finite = True
            for sid, bid in zip(self.ids, self.bids, strict=True):
                st = O.bodies[bid].state
                row = particle_row(t, sid, st.pos, self.velocity(st), st.angVel,
                                   O.forces.f(bid))
                finite = finite and row_is_finite(row)
                self.rows.append(row)
            self.sample_interactions(t)
            if not finite:
                self.stopped = f"non-finite state at step {s}"
                O.pause()
        if self.periodic is not None:
            self.servo_step(t, output)
        for bid, force in loads.items():
            O.forces.addF(bid, force, permanent=False)
        self.previous_loads = [(bid, force, vector(O.bodies[bid].state.pos))
                               for bid, force in loads.items()]

    def servo_step(self, t, output):
        """The cell row of an output step and the servo: p of the contact forces at x(n) in the
        cell of step n (``utils.getStress()`` over the cell's volume), the rate the integrator
        of this step then applies (YADE defers a velGrad assignment to it), so the step to
        n + 1 deforms at the rate of p(n), as own_solver's servo."""
        O, cell = self.O, self.periodic
        stress = self.yade["utils"].getStress()
        if output:
            self.cell_rows.append(cell_row(t, O.cell.size, stress))
        self.rate = self.servo(mean_stress(stress), cell["target_mean_stress_Pa"],
                               cell["servo_gain_1_s"], cell["max_strain_rate_1_s"])
        O.cell.velGrad = self.yade["Matrix3"].Identity * self.rate

    def velocity(self, state):
        """The velocity a row takes: YADE's, or its fluctuation in a periodic cell (v(n−½) at
        the hook, :func:`fluctuation_velocity` with the rate of the step that led to it)."""
        if self.periodic is None:
            return state.vel
        return fluctuation_velocity(state.vel, state.pos, self.rate, self.dt)

    def first_half_step(self, loads):
        O, vector = self.O, self.vector
        for bid, mobile in zip(self.bids, self.mobile, strict=True):
            if not mobile:
                continue
            st = O.bodies[bid].state
            force = O.forces.f(bid) + loads.get(bid, vector(0, 0, 0))
            st.vel = half_step_back(st.vel, force, st.mass, self.gravity, self.dt)
            st.angVel = half_step_back_angular(st.angVel, O.forces.t(bid), st.inertia, self.dt,
                                               vector)

    def complete_pending(self):
        for k, bid in enumerate(self.bids):
            st = self.O.bodies[bid].state
            complete_row(self.rows[self.pending + k], self.velocity(st), st.angVel)
        self.pending = None

    def sample_interactions(self, t):
        """The contacts, bonds and energy rows of time t; a contact's force is the one on the
        table's ``i`` by ``j``, spring and dashpots (:func:`force_on_table_i`)."""
        O = self.O
        zero = self.vector(0, 0, 0)
        elastic = 0.0
        for i in O.interactions:
            if not i.isReal:
                continue
            first = self.scenario_id[i.id1]
            a, b = table_pair(first, self.scenario_id[i.id2])
            p, g = i.phys, i.geom
            # g.normal points from id1 to id2, so fn > 0 pushes them apart
            fn = p.normalForce.dot(g.normal)
            shear = p.shearForce
            if self.law == "hooke":
                shear = shear + viscel_shear_dashpot(p, g, O.bodies[i.id1].state,
                                                     O.bodies[i.id2].state, zero)
            f = force_on_table_i(a == first, p.normalForce + shear)
            self.contact_rows.append((t, a, b, g.penetrationDepth, fn, shear.norm(),
                                      f[0], f[1], f[2]))
            elastic += elastic_energy(self.law, p, g)
            kind = interaction_kind(self.law, b, p)
            if kind not in self.readback:
                self.readback[kind] = readback_entry(p.dict())
        for si, sj in self.bonds:
            bi, bj = self.body[si], self.body[sj]
            i = O.interactions[bi, bj] if O.interactions.has(bi, bj) else None
            intact = i is not None and i.isReal and not i.phys.cohesionBroken
            self.bond_rows.append((t, si, sj, intact))
        self.energy_rows.append((t, elastic, self.load_work))

    # --- run and write --------------------------------------------------------------------
    def run(self):
        """N_STEPS + 1 integrator steps: the last row (step N_STEPS) takes its velocity from
        v(N+1/2). ``wait=True`` matters: without it O.run returns at once."""
        self.O.run(self.n_steps + 1, True)
        if self.pending is not None:
            self.complete_pending()

    def write(self):
        for name, header, rows in ((PARTICLES_FILE, PARTICLE_COLUMNS, self.rows),
                                   (CONTACTS_FILE, CONTACT_COLUMNS, self.contact_rows),
                                   (BONDS_FILE, BOND_COLUMNS, self.bond_rows),
                                   (ENERGY_FILE, ENERGY_COLUMNS, self.energy_rows)):
            with open(name, "w") as out:
                out.write(csv_text(header, rows))
        if self.periodic is not None:
            with open(CELL_FILE, "w") as out:
                out.write(csv_text(CELL_COLUMNS, self.cell_rows))
        with open(READBACK_FILE, "w") as out:
            json.dump(self.readback, out, indent=1, sort_keys=True)
        with open(TIMING_FILE, "w") as out:
            json.dump(timing_record(self.marks, self.n_steps), out)
        # last: its presence says the script finished
        with open(STATUS_FILE, "w") as out:
            json.dump(status_record(self.stopped, self.O.iter, len(self.rows)), out)


def main(yade, data_file=DATA_FILE):
    """Run the scenario of ``data_file`` in YADE's namespace ``yade`` (the entry script's
    ``globals()``), writing the tables into the current directory."""
    close_servers()
    with open(data_file) as f:
        data = json.load(f)
    driver = Driver(data, yade)
    driver.build()
    driver.run()
    driver.write()
    return driver
