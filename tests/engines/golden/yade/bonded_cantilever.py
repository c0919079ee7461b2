# YADE script rendered by the DEM cross-validation workbench (engine adapter "yade").
# Run as: yade -j1 -n -x run.py, stdin /dev/null. YADE is unitless: every value here is SI.
# It runs on YADE's own Python (Debian's /usr/bin/python3), not the workbench's.
import gc
import json
import math
import socketserver
import threading


def wb_close_servers():
    """`yade` starts a TCP Python prompt (port 9000 and up) and an XMLRPC info server (21000
    and up) before it runs the script, and no option or environment variable turns them off.
    Shut both down at once, so concurrent runs hold no ports while they compute."""
    for obj in gc.get_objects():
        if isinstance(obj, socketserver.BaseServer):
            def stop(server=obj):
                server.shutdown()
                server.server_close()
            threading.Thread(target=stop, daemon=True).start()


wb_close_servers()
DT = 2e-05
N_STEPS = 500
EVERY = 50
GRAVITY = Vector3(0.0, 0.0, 0.0)
LOCAL_DAMPING = 0.7
LAW = 'cohfrict'
O.dt = DT
# Materials: one YADE material per (scenario material, density) of the spheres and one per
# wall material (a rigid wall is a much stiffer material, see native_parameters).
MATERIALS = {}
MATERIALS[0] = O.materials.append(CohFrictMat(young=157079632.67948964, poisson=0.4, density=2500.0, frictionAngle=0.0, isCohesive=True, fragile=True, momentRotationLaw=True, alphaKr=0.625, alphaKtw=0.5, normalCohesion=314159.2653589793, shearCohesion=3141592653589.793, etaRoll=-1.0, etaTwist=-1.0))
# Spheres: (scenario id, centre, radius, material key, velocity, angular velocity, fixed).
SPHERES = [
    (1, (0.0, 0.0, 0.0), 0.01, 0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), True),
    (2, (0.02, 0.0, 0.0), 0.01, 0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), False),
    (3, (0.04, 0.0, 0.0), 0.01, 0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), False),
    (4, (0.06, 0.0, 0.0), 0.01, 0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), False),
]
BODY = {}      # scenario sphere id -> YADE body id
SCEN = {}      # YADE body id -> scenario id (spheres >= 1, walls < 0)
for sid, centre, radius, mkey, vel, angvel, fixed in SPHERES:
    bid = O.bodies.append(utils.sphere(centre, radius, material=MATERIALS[mkey], fixed=fixed))
    if not fixed:
        O.bodies[bid].state.vel = Vector3(*vel)
        O.bodies[bid].state.angVel = Vector3(*angvel)
    BODY[sid] = bid
    SCEN[bid] = sid
# Walls: (scenario id, position along the axis, axis, sense, material key); an infinite plane
# that interacts on the side its normal points to.
WALLS = [
]
for wid, position, axis, sense, mkey in WALLS:
    bid = O.bodies.append(utils.wall(position, axis=axis, sense=sense, material=MATERIALS[mkey]))
    SCEN[bid] = wid
IDS = [s[0] for s in SPHERES]
BIDS = [BODY[sid] for sid in IDS]
MOBILE = [not s[6] for s in SPHERES]
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb()]),
    InteractionLoop(
        [Ig2_Sphere_Sphere_ScGeom6D()],
        [Ip2_CohFrictMat_CohFrictMat_CohFrictPhys()],
        [Law2_ScGeom6D_CohFrictPhys_CohesionMoment()],
    ),
    # After the contact forces of step n (positions x(n)), before the integrator: sample and
    # apply the loads of t(n).
    PyRunner(command='wb_step()', iterPeriod=1, initRun=True, updateGlobals=False,
             label='wb_runner'),
    NewtonIntegrator(damping=LOCAL_DAMPING, gravity=GRAVITY, label='newton'),
]
# Bonds (scenario sphere ids): cohesive CohFrictPhys created now, with the initial distance as
# the equilibrium state; the shear strength is the cohesion alone while the bond is intact.
BONDS = [
    (1, 2),
    (2, 3),
    (3, 4),
]
for si, sj in BONDS:
    inter = utils.createInteraction(BODY[si], BODY[sj])
    inter.phys.initCohesion = True
    inter.phys.unp = inter.geom.penetrationDepth
    inter.phys.cohesionDisablesFriction = True
# Applied loads: (YADE body id, direction, times, forces); piecewise linear in time, first
# value before the first point, last segment extended after the last point.
LOADS = [
    (BODY[4], Vector3(0.0, 0.0, 1.0), (0.0, 0.05, 1.0), (0.0, 0.2, 0.2)),
]


def load_magnitude(times, forces, t):
    if len(times) == 1 or t <= times[0]:
        return forces[0]
    for k in range(1, len(times)):
        if t <= times[k] or k == len(times) - 1:
            slope = (forces[k] - forces[k - 1]) / (times[k] - times[k - 1])
            return forces[k - 1] + slope * (t - times[k - 1])


def applied_forces(t):
    out = {}
    for bid, direction, times, forces in LOADS:
        out[bid] = out.get(bid, Vector3(0, 0, 0)) + direction * load_magnitude(times, forces, t)
    return out
# Sampling. At the runner (step n, before NewtonIntegrator): pos = x(n), O.forces = contact
# and bond forces at x(n) (no gravity, loads not yet added), vel = v(n-1/2). A row is written
# with x(n), F(n) and v(n) = (v(n-1/2) + v(n+1/2))/2, completed one step later.
ROWS = []          # t_s, id, x, y, z, vx, vy, vz, wx, wy, wz, fx, fy, fz
CONTACT_ROWS = []  # t_s, i, j, overlap, fn, ft
BOND_ROWS = []     # t_s, i, j, intact
ENERGY_ROWS = []   # t_s, elastic_J, load_work_J
READBACK = {}
STATE = {'pending': None, 'load_work': 0.0, 'previous_loads': [], 'stopped': ''}


def first_half_step(loads):
    """YADE is leapfrog: the velocity it holds is v(n-1/2). Turn the scenario's v(0) into
    v(-1/2) = v(0) - dt/2 a(0), so the run is velocity Verlet started from v(0)."""
    for bid, mobile in zip(BIDS, MOBILE):
        if not mobile:
            continue
        st = O.bodies[bid].state
        force = O.forces.f(bid) + loads.get(bid, Vector3(0, 0, 0))
        st.vel = st.vel - 0.5 * DT * (force / st.mass + GRAVITY)
        torque = O.forces.t(bid)
        st.angVel = st.angVel - 0.5 * DT * Vector3(torque[0] / st.inertia[0],
                                                   torque[1] / st.inertia[1],
                                                   torque[2] / st.inertia[2])


def elastic_energy(i):
    p, g = i.phys, i.geom
    energy = 0.0
    if LAW == 'hertz':
        if g.penetrationDepth > 0:
            energy += 0.4 * p.kno * g.penetrationDepth ** 2.5
        if p.ks > 0:
            energy += 0.5 * p.shearElastic.squaredNorm() / p.ks
    elif LAW == 'hooke':
        energy += 0.5 * p.kn * max(g.penetrationDepth, 0.0) ** 2
        if p.ks > 0:
            energy += 0.5 * p.shearForce.squaredNorm() / p.ks
    else:
        energy += 0.5 * p.normalForce.squaredNorm() / p.kn
        energy += 0.5 * p.shearForce.squaredNorm() / p.ks
        if p.kr > 0:
            energy += 0.5 * p.moment_bending.squaredNorm() / p.kr
        if p.ktw > 0:
            energy += 0.5 * p.moment_twist.squaredNorm() / p.ktw
    return energy


def readback(kind, p):
    if kind in READBACK:
        return
    keys = ('kno', 'kso', 'betan', 'betas', 'kn', 'ks', 'cn', 'cs', 'kr', 'ktw',
            'tangensOfFrictionAngle', 'normalAdhesion', 'shearAdhesion', 'unp')
    values = p.dict()
    READBACK[kind] = {k: float(values[k]) for k in keys
                      if k in values and isinstance(values[k], (int, float))}
    for k in ('cohesionBroken', 'cohesionDisablesFriction', 'momentRotationLaw', 'fragile'):
        if k in values:
            READBACK[kind][k] = bool(values[k])


def sample_interactions(t):
    elastic = 0.0
    for i in O.interactions:
        if not i.isReal:
            continue
        a, b = SCEN[i.id1], SCEN[i.id2]
        if b > 0 and (a < 0 or b < a):
            a, b = b, a
        p, g = i.phys, i.geom
        fn = p.normalForce.dot(g.normal)
        CONTACT_ROWS.append((t, a, b, g.penetrationDepth, fn, p.shearForce.norm()))
        elastic += elastic_energy(i)
        if b < 0:
            readback('sphere_wall', p)
        elif LAW == 'cohfrict' and not p.cohesionBroken:
            readback('bond', p)
        else:
            readback('sphere_sphere', p)
    for si, sj in BONDS:
        i = O.interactions[BODY[si], BODY[sj]] if O.interactions.has(BODY[si], BODY[sj]) else None
        intact = (i is not None and i.isReal and not i.phys.cohesionBroken)
        BOND_ROWS.append((t, si, sj, intact))
    ENERGY_ROWS.append((t, elastic, STATE['load_work']))


def wb_step():
    s = O.iter
    t = s * DT
    loads = applied_forces(t) if LOADS else {}
    if s == 0:
        first_half_step(loads)
    pending = STATE['pending']
    if pending is not None:
        for k, bid in enumerate(BIDS):
            st = O.bodies[bid].state
            row = ROWS[pending + k]
            v, w = st.vel, st.angVel
            row[5], row[6], row[7] = 0.5 * (row[5] + v[0]), 0.5 * (row[6] + v[1]), 0.5 * (row[7] + v[2])
            row[8], row[9], row[10] = 0.5 * (row[8] + w[0]), 0.5 * (row[9] + w[1]), 0.5 * (row[10] + w[2])
        STATE['pending'] = None
    # Work of the loads over the last step, trapezoid of F(n-1) and F(n) over x(n) - x(n-1).
    for bid, force, x_before in STATE['previous_loads']:
        force_now = loads.get(bid, Vector3(0, 0, 0))
        STATE['load_work'] += 0.5 * (force + force_now).dot(O.bodies[bid].state.pos - x_before)
    if s % EVERY == 0 and s <= N_STEPS:
        STATE['pending'] = len(ROWS)
        finite = True
        for sid, bid in zip(IDS, BIDS):
            st = O.bodies[bid].state
            x, v, w, f = st.pos, st.vel, st.angVel, O.forces.f(bid)
            row = [t, sid, x[0], x[1], x[2], v[0], v[1], v[2], w[0], w[1], w[2], f[0], f[1], f[2]]
            finite = finite and all(math.isfinite(c) for c in row)
            ROWS.append(row)
        sample_interactions(t)
        if not finite:
            STATE['stopped'] = 'non-finite state at step %d' % s
            O.pause()
    for bid, force in loads.items():
        O.forces.addF(bid, force, permanent=False)
    STATE['previous_loads'] = [(bid, force, Vector3(O.bodies[bid].state.pos))
                               for bid, force in loads.items()]
# N_STEPS + 1 integrator steps: the last row (step N_STEPS) takes its velocity from v(N+1/2).
O.run(N_STEPS + 1, True)
if STATE['pending'] is not None:
    for k, bid in enumerate(BIDS):
        st = O.bodies[bid].state
        row = ROWS[STATE['pending'] + k]
        for c in range(3):
            row[5 + c] = 0.5 * (row[5 + c] + st.vel[c])
            row[8 + c] = 0.5 * (row[8 + c] + st.angVel[c])


def write_csv(name, header, rows):
    with open(name, 'w') as out:
        out.write(','.join(header) + '\n')
        for row in rows:
            out.write(','.join(str(int(c)) if isinstance(c, bool) else repr(c) if isinstance(c, (int, float)) else repr(float(c)) for c in row) + '\n')


write_csv('particles.csv', ('t_s', 'id', 'x_m', 'y_m', 'z_m', 'vx_m_s', 'vy_m_s', 'vz_m_s',
                            'wx_rad_s', 'wy_rad_s', 'wz_rad_s', 'fx_N', 'fy_N', 'fz_N'), ROWS)
write_csv('contacts.csv', ('t_s', 'i', 'j', 'overlap_m', 'fn_N', 'ft_N'), CONTACT_ROWS)
write_csv('bonds.csv', ('t_s', 'i', 'j', 'intact'), BOND_ROWS)
write_csv('energy.csv', ('t_s', 'elastic_J', 'load_work_J'), ENERGY_ROWS)
with open('readback.json', 'w') as out:
    json.dump(READBACK, out, indent=1, sort_keys=True)
with open('wb_status.json', 'w') as out:
    json.dump({'completed': not STATE['stopped'], 'iterations': O.iter,
               'stopped': STATE['stopped'], 'rows': len(ROWS)}, out)
