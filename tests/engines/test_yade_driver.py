"""The YADE driver (workbench/engines/yade_driver.py) without YADE: its pure parts (loads,
the leapfrog realignment, rows, elastic energy, readback, CSV, timing), that it is standard
library only and runs on the system Python, and the Driver's flow on a small fake of YADE's
Python namespace (a leapfrog integrator, no contacts)."""

from __future__ import annotations

import ast
import itertools
import json
import math
import shutil
import subprocess
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

import own_solver
from own_solver.loads import piecewise_linear
from own_solver.normal import hertz_energy, hertz_force, hooke_energy
from own_solver.periodic import servo_strain_rate
from own_solver.tangential import spring_energy
from workbench.engines import yade_driver as drv
from workbench.engines.yade import loads_source, plan, plan_data, servo_source
from workbench.scenario import ContactLaw, Load, Material, Scenario, Sphere
from workbench.trajectory import CELL_COLUMNS

DRIVER = Path(drv.__file__)
STDLIB = {"__future__", "gc", "importlib", "json", "math", "socketserver", "threading", "time"}


def vec(*c):
    """A Vector3 stand-in: Vector3(x, y, z) or Vector3(other)."""
    return np.array(c[0] if len(c) == 1 else c, dtype=float)


# --- self-contained ---------------------------------------------------------------------------

def test_the_driver_imports_the_standard_library_only():
    tree = ast.parse(DRIVER.read_text())
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            imported.add((node.module or "").split(".")[0])
    assert imported <= STDLIB, imported - STDLIB


@pytest.mark.skipif(not Path("/usr/bin/python3").exists(), reason="no system python3")
def test_a_copy_of_the_driver_imports_on_the_system_python_alone(tmp_path):
    """YADE runs the driver on Debian's python3, from the run directory, without the venv."""
    shutil.copy(DRIVER, tmp_path / "yade_driver.py")
    (tmp_path / drv.LOADS_FILE).write_text(loads_source())
    code = ("import sys; sys.path.insert(0, '.'); import yade_driver as d; "
            "f = d.load_magnitude_function(); print(f((0.0, 1.0), (1.0, 3.0), 2, 1.5), d.FORMAT)")
    out = subprocess.run(["/usr/bin/python3", "-I", "-c", code], cwd=tmp_path, text=True,
                         capture_output=True, timeout=60, stdin=subprocess.DEVNULL)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["4.0", str(drv.FORMAT)]


def test_the_data_format_is_checked():
    drv.check_format({"format": drv.FORMAT})
    with pytest.raises(ValueError, match="format"):
        drv.check_format({"format": drv.FORMAT + 1})


# --- loads ------------------------------------------------------------------------------------

def test_the_bundle_carries_own_solvers_load_function_itself():
    """YADE is given the very magnitudes own_solver computes: the driver evaluates
    own_solver.loads.piecewise_linear from the bundle's verbatim copy of the module."""
    assert loads_source() == (Path(own_solver.__file__).parent / "loads.py").read_text()


def test_applied_forces_add_the_loads_on_one_body():
    loads = [(7, vec(1.0, 0.0, 0.0), (0.0,), (2.0,)),
             (7, vec(0.0, 0.0, 1.0), (0.0, 1.0), (0.0, 4.0)),
             (3, vec(0.0, 1.0, 0.0), (0.0,), (-1.0,))]
    out = drv.applied_forces(loads, 0.5, vec(0, 0, 0), piecewise_linear)
    assert set(out) == {3, 7}
    np.testing.assert_array_equal(out[7], [2.0, 0.0, 2.0])
    np.testing.assert_array_equal(out[3], [0.0, -1.0, 0.0])
    assert drv.applied_forces([], 0.5, vec(0, 0, 0), piecewise_linear) == {}


def test_load_work_is_the_trapezoid_of_the_forces_over_the_step():
    w = drv.load_work_step(vec(1.0, 0.0, 0.0), vec(3.0, 0.0, 0.0), vec(0.5, 1.0, 0.0),
                           vec(0.0, 0.0, 0.0))
    assert w == 0.5 * (1.0 + 3.0) * 0.5


# --- the periodic cell ------------------------------------------------------------------------

def test_the_bundle_carries_own_solvers_servo_law_and_the_copy_runs_alone():
    """The servo is own_solver.periodic.servo_strain_rate itself: the bundle's copy, executed
    with nothing else in its namespace, gives the same rate for errors on both sides of the
    target, within and beyond the clip."""
    namespace: dict = {}
    exec(compile(servo_source(), drv.SERVO_FILE, "exec"), namespace)
    copy = namespace["servo_strain_rate"]
    for args in itertools.product((0.0, 5e3, 9.99e3, 1e4, 1.2e4, 1e6), (1e4, 3.0),
                                  (10.0, 0.5), (10.0, 2.0)):
        assert copy(*args) == servo_strain_rate(*args)
    assert copy(0.0, 1e4, 10.0, 4.0) == -4.0 and copy(1.1e4, 1e4, 10.0, 4.0) == 1.0


@pytest.mark.skipif(not Path("/usr/bin/python3").exists(), reason="no system python3")
def test_the_driver_imports_the_servo_copy_on_the_system_python(tmp_path):
    shutil.copy(DRIVER, tmp_path / "yade_driver.py")
    (tmp_path / drv.SERVO_FILE).write_text(servo_source())
    code = ("import sys; sys.path.insert(0, '.'); import yade_driver as d; "
            "print(d.servo_function()(5e3, 1e4, 10.0, 10.0))")
    out = subprocess.run(["/usr/bin/python3", "-I", "-c", code], cwd=tmp_path, text=True,
                         capture_output=True, timeout=60, stdin=subprocess.DEVNULL)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["-5.0"]


def test_the_cell_table_has_the_trajectorys_columns_and_compression_is_positive():
    assert drv.CELL_COLUMNS == CELL_COLUMNS
    stress = np.array([[-3.0, 0.5, 0.0], [0.5, -6.0, 0.0], [0.0, 0.0, -9.0]])  # tension +
    assert drv.mean_stress(stress) == 6.0
    assert drv.cell_row(0.5, vec(1.0, 2.0, 3.0), stress) == (0.5, 1.0, 2.0, 3.0, 3.0, 6.0, 9.0)


def test_the_fluctuation_velocity_is_exact_under_yades_homothetic_integration():
    """A free sphere under a strain rate changed every step, integrated as NewtonIntegrator
    does with homoDeform 2 (pkg/dem/NewtonIntegrator.cpp: v += dt (F/m + G_prev v), then
    v += (G − G_prev) x, x += v dt; measured the same on 2023.02a): its fluctuation velocity
    is its initial velocity at every hook; the affine field of the current position instead
    is off by ε̇ dt v."""
    dt, u = 1e-3, vec(0.1, -0.2, 0.05)
    x, v, previous = vec(0.7, 0.3, 0.55), u.copy(), 0.0
    worst_exact = worst_current = 0.0
    for rate in (-1.0, -2.0, 0.5, 3.0, 3.0, -0.7, 0.0, 2.0, -5.0, 1.0, -1.0):
        v = v + dt * previous * v + (rate - previous) * x    # the integrator of this step
        x = x + dt * v
        previous = rate                                       # the next hook
        worst_exact = max(worst_exact, np.abs(drv.fluctuation_velocity(v, x, rate, dt)
                                              - u).max())
        worst_current = max(worst_current, np.abs(v - rate * x - u).max())
    assert worst_exact < 1e-15
    assert worst_current > 1e-3


# --- the leapfrog realignment -----------------------------------------------------------------

def test_half_step_back_gives_v_minus_half_from_v0():
    v = drv.half_step_back(vec(1.0, 0.0, 0.0), vec(0.0, 4.0, 0.0), 2.0, vec(0.0, 0.0, -10.0),
                           0.5)
    np.testing.assert_array_equal(v, [1.0, -0.5, 2.5])
    w = drv.half_step_back_angular(vec(1.0, 1.0, 1.0), vec(2.0, 4.0, 8.0), vec(1.0, 2.0, 4.0),
                                   0.5, vec)
    np.testing.assert_array_equal(w, [0.5, 0.5, 0.5])


def test_particle_rows_follow_the_columns_and_are_completed_with_the_next_half_step():
    row = drv.particle_row(0.25, 3, vec(1, 2, 3), vec(4, 5, 6), vec(7, 8, 9), vec(10, 11, 12))
    assert len(row) == len(drv.PARTICLE_COLUMNS)
    named = dict(zip(drv.PARTICLE_COLUMNS, row, strict=True))
    assert (named["t_s"], named["id"], named["z_m"], named["vx_m_s"], named["wz_rad_s"],
            named["fy_N"]) == (0.25, 3, 3.0, 4.0, 9.0, 11.0)
    drv.complete_row(row, vec(6, 7, 8), vec(9, 10, 11))
    named = dict(zip(drv.PARTICLE_COLUMNS, row, strict=True))
    assert [named[c] for c in ("vx_m_s", "vy_m_s", "vz_m_s")] == [5.0, 6.0, 7.0]
    assert [named[c] for c in ("wx_rad_s", "wy_rad_s", "wz_rad_s")] == [8.0, 9.0, 10.0]
    assert [named[c] for c in ("x_m", "fx_N", "fz_N")] == [1.0, 10.0, 12.0]   # untouched
    assert drv.row_is_finite(row)
    row[4] = math.nan
    assert not drv.row_is_finite(row)


def test_realigned_leapfrog_is_velocity_verlet_from_v0():
    """A harmonic oscillator integrated as YADE does (leapfrog, v(n−½) held), sampled and
    realigned as the driver does, gives velocity Verlet's x(n), v(n) started from x0, v0."""
    k, m, dt, n = 3.0, 0.7, 0.01, 400
    x0, v0 = 0.2, -1.1

    def accel(x):
        return -k * x / m

    # velocity Verlet
    xv, vv = [x0], [v0]
    for _ in range(n):
        v_half = vv[-1] + 0.5 * dt * accel(xv[-1])
        xv.append(xv[-1] + dt * v_half)
        vv.append(v_half + 0.5 * dt * accel(xv[-1]))
    # leapfrog with the driver's start and realignment
    x = x0
    v = float(drv.half_step_back(vec(v0, 0, 0), vec(-k * x0, 0, 0), m, vec(0, 0, 0), dt)[0])
    rows = []
    for step in range(n + 1):
        if rows:
            drv.complete_row(rows[-1], (v, 0.0, 0.0), (0.0, 0.0, 0.0))
        rows.append(drv.particle_row(step * dt, 1, (x, 0, 0), (v, 0, 0), (0, 0, 0),
                                     (-k * x, 0, 0)))
        v += dt * accel(x)
        x += dt * v
    drv.complete_row(rows[-1], (v, 0.0, 0.0), (0.0, 0.0, 0.0))
    np.testing.assert_allclose([r[2] for r in rows], xv, rtol=0, atol=1e-13)
    np.testing.assert_allclose([r[5] for r in rows], vv, rtol=0, atol=1e-13)


# --- interactions -----------------------------------------------------------------------------

def test_table_pairs_put_walls_second_and_the_smaller_sphere_first():
    assert drv.table_pair(2, 1) == (1, 2)
    assert drv.table_pair(1, 2) == (1, 2)
    assert drv.table_pair(-1, 3) == (3, -1)
    assert drv.table_pair(3, -1) == (3, -1)


def test_interaction_kinds_of_the_readback():
    intact, broken = SimpleNamespace(cohesionBroken=False), SimpleNamespace(cohesionBroken=True)
    assert drv.interaction_kind("hertz", -1, object()) == "sphere_wall"
    assert drv.interaction_kind("hertz", 2, object()) == "sphere_sphere"
    assert drv.interaction_kind("cohfrict", 2, intact) == "bond"
    assert drv.interaction_kind("cohfrict", 2, broken) == "sphere_sphere"


class V3(np.ndarray):
    """A vector with YADE's squaredNorm."""

    def __new__(cls, *c):
        return np.asarray(c, dtype=float).view(cls)

    def squaredNorm(self):  # noqa: N802 (YADE's name)
        return float(self @ self)

    def cross(self, other):
        return np.cross(self, other).view(V3)


def test_the_force_on_the_tables_sphere_is_the_force_on_id2_or_its_reaction():
    """YADE's laws put F on id2 and −F on id1; the table's i is whichever table_pair puts
    first."""
    on_id2 = V3(1.0, -2.0, 3.0)
    assert np.array_equal(drv.force_on_table_i(False, on_id2), on_id2)
    assert np.array_equal(drv.force_on_table_i(True, on_id2), -on_id2)


def test_the_viscel_tangential_dashpot_is_cs_times_the_slip_velocity_while_sticking():
    """The shear part of the contact point's relative velocity (body 1 minus body 2, spins
    included), times cs; nothing once the spring sits on its Coulomb cap, or without cs."""
    normal = V3(0.0, 0.0, 1.0)
    geom = SimpleNamespace(contactPoint=V3(0.0, 0.0, 1.0), normal=normal)
    body1 = SimpleNamespace(pos=V3(0.0, 0.0, 0.0), vel=V3(1.0, 2.0, 5.0),
                            angVel=V3(0.0, 3.0, 0.0))
    body2 = SimpleNamespace(pos=V3(0.0, 0.0, 2.0), vel=V3(0.5, 0.0, -1.0),
                            angVel=V3(7.0, 0.0, 0.0))
    # contact point velocities: body 1 (1, 2, 5) + (0, 3, 0) × (0, 0, 1) = (4, 2, 5), body 2
    # (0.5, 0, -1) + (7, 0, 0) × (0, 0, -1) = (0.5, 7, -1); relative (3.5, -5, 6), whose shear
    # part is (3.5, -5, 0)
    sticking = SimpleNamespace(cs=0.2, normalForce=V3(0.0, 0.0, 10.0), shearForce=V3(1.0, 0, 0),
                               tangensOfFrictionAngle=0.5)
    zero = V3(0.0, 0.0, 0.0)
    got = drv.viscel_shear_dashpot(sticking, geom, body1, body2, zero)
    assert np.allclose(got, [0.7, -1.0, 0.0], rtol=1e-15, atol=0.0)
    on_cap = SimpleNamespace(**{**vars(sticking), "shearForce": V3(3.0, 4.0, 0.0)})  # |F_s| = 5
    assert drv.viscel_shear_dashpot(on_cap, geom, body1, body2, zero) is zero
    no_cs = SimpleNamespace(**{**vars(sticking), "cs": 0.0})
    assert drv.viscel_shear_dashpot(no_cs, geom, body1, body2, zero) is zero


def test_elastic_energy_is_the_laws_energy_from_yades_stiffnesses():
    e_star, r_star, delta = 5e9, 2e-3, 1e-5
    kno = float(hertz_force(e_star, r_star, 1.0))
    shear = V3(3.0, 4.0, 0.0)
    hertz = SimpleNamespace(kno=kno, ks=2e5, shearElastic=shear)
    energy = drv.elastic_energy("hertz", hertz, SimpleNamespace(penetrationDepth=delta))
    expected = hertz_energy(e_star, r_star, delta) + spring_energy(np.array(shear), 2e5)
    assert energy == pytest.approx(float(expected), rel=1e-13)
    assert drv.elastic_energy("hertz", hertz, SimpleNamespace(penetrationDepth=-1e-6)) == \
        pytest.approx(12.5 / 2e5, rel=1e-15)
    hooke = SimpleNamespace(kn=1e6, ks=0.0, shearForce=shear)
    assert drv.elastic_energy("hooke", hooke, SimpleNamespace(penetrationDepth=delta)) == \
        pytest.approx(hooke_energy(1e6, delta), rel=1e-15)
    bond = SimpleNamespace(kn=2.0, ks=4.0, kr=1.0, ktw=0.0, normalForce=V3(0.0, 0.0, 2.0),
                           shearForce=V3(4.0, 0.0, 0.0), moment_bending=V3(1.0, 1.0, 0.0),
                           moment_twist=V3(5.0, 0.0, 0.0))
    assert drv.elastic_energy("cohfrict", bond, None) == 0.5 * 4 / 2 + 0.5 * 16 / 4 + 0.5 * 2


def test_readback_keeps_the_numbers_and_flags_it_knows():
    values = {"kno": 3, "betan": 0.25, "cn": "x", "other": 1.0, "cohesionBroken": 0,
              "fragile": 1}
    assert drv.readback_entry(values) == {"kno": 3.0, "betan": 0.25, "cohesionBroken": False,
                                          "fragile": True}


# --- files ------------------------------------------------------------------------------------

def test_csv_rows_are_exact_and_bools_are_zero_one(tmp_path):
    rows = [(0.1, 1, -1, 1e-300, 2.0 / 3.0, np.float32(0.5), True),
            (0.30000000000000004, 2, 3, 0.0, -1.5, np.float64(7.25), False)]
    text = drv.csv_text(("t", "i", "j", "a", "b", "c", "flag"), rows)
    assert text.splitlines()[0] == "t,i,j,a,b,c,flag"
    assert text.splitlines()[1].endswith(",0.5,1")
    path = tmp_path / "x.csv"
    path.write_text(text)
    back = pd.read_csv(path)
    assert back["t"].tolist() == [0.1, 0.30000000000000004]
    assert back["b"].tolist() == [2.0 / 3.0, -1.5] and back["flag"].tolist() == [1, 0]
    assert drv.csv_text(("t",), []) == "t\n"


def test_timing_and_status_records():
    assert drv.timing_record({"start": 1.0, "end": 4.5}, 10) == {
        "wall_s": 3.5, "steps": 10, "start_s": 1.0, "end_s": 4.5}
    assert drv.timing_record({"start": 1.0}, 10)["wall_s"] is None
    assert drv.status_record("", 11, 4) == {"completed": True, "iterations": 11,
                                            "stopped": "", "rows": 4}
    assert drv.status_record("why", 3, 1)["completed"] is False


# --- the Driver on a fake YADE ----------------------------------------------------------------

class _Registry(list):
    """O.materials / O.bodies: append returns the new id."""

    def append(self, item):
        super().append(item)
        return len(self) - 1


class _Forces:
    def __init__(self):
        self.applied: dict[int, np.ndarray] = {}

    def f(self, bid):
        return self.applied.get(bid, vec(0, 0, 0)).copy()

    def t(self, bid):
        return vec(0, 0, 0)

    def addF(self, bid, force, permanent):  # noqa: N802 (YADE's name)
        assert permanent is False
        self.applied[bid] = self.f(bid) + force


class _Omega:
    """A fake of YADE's ``O``: run(n, True) resets the forces and calls the engines n times."""

    def __init__(self):
        self.iter, self.dt, self.engines, self.paused = 0, None, [], False
        self.materials, self.bodies, self.interactions = _Registry(), _Registry(), []
        self.forces = _Forces()

    def run(self, n, wait):
        assert wait is True
        for _ in range(n):
            if self.paused:
                break
            self.forces.applied.clear()
            for engine in self.engines:
                engine(self)
            self.iter += 1

    def pause(self):
        self.paused = True


class FakeYade(dict):
    """The names the driver takes from YADE's namespace, with a leapfrog NewtonIntegrator (no
    contacts, no local damping) and the PyRunner evaluating its command in this namespace."""

    def __init__(self):
        super().__init__()
        self.calls: list[str] = []
        o = self["O"] = _Omega()
        self["Vector3"] = vec

        def sphere(center, radius, material, fixed):
            mass = o.materials[material].density * 4.0 / 3.0 * math.pi * radius**3
            return SimpleNamespace(fixed=fixed, state=SimpleNamespace(
                pos=vec(center), vel=vec(0, 0, 0), angVel=vec(0, 0, 0), mass=mass,
                inertia=vec(*[0.4 * mass * radius**2] * 3)))

        self["utils"] = SimpleNamespace(sphere=sphere)
        self["FrictMat"] = lambda **kw: SimpleNamespace(**kw)
        for name in ("ForceResetter", "InsertionSortCollider", "InteractionLoop",
                     "Bo1_Sphere_Aabb", "Bo1_Wall_Aabb", "Ig2_Sphere_Sphere_ScGeom",
                     "Ig2_Wall_Sphere_ScGeom", "Ip2_FrictMat_FrictMat_MindlinPhys",
                     "Law2_ScGeom_MindlinPhys_Mindlin"):
            self[name] = self._noop(name)
        self["PyRunner"] = lambda command, **kw: (lambda o: eval(command, self))
        self["NewtonIntegrator"] = self._newton

    def _noop(self, name):
        def make(*args, **kwargs):
            self.calls.append(name)
            return lambda o: None
        return make

    @staticmethod
    def _newton(damping, gravity, label):
        assert damping == 0.0

        def integrate(o):
            for bid, b in enumerate(o.bodies):
                if b.fixed:
                    continue
                st = b.state
                st.vel = st.vel + o.dt * (o.forces.f(bid) / st.mass + gravity)
                st.pos = st.pos + o.dt * st.vel
        return integrate


GLASS = Material("glass", 7e10, 0.28)


def _data(scenario):
    return json.loads(json.dumps(plan_data(plan(scenario))))


def _drive(data, workdir, monkeypatch):
    monkeypatch.chdir(workdir)
    fake = FakeYade()
    (workdir / drv.DATA_FILE).write_text(json.dumps(data))
    monkeypatch.setattr(drv, "close_servers", lambda: None)
    driver = drv.main(fake, drv.DATA_FILE)
    return fake, driver


def test_the_driver_runs_free_flight_and_a_ramp_load_on_a_leapfrog(tmp_path, monkeypatch):
    c, dt, g = 3.0, 1e-3, -9.81
    sphere = Sphere(1, (0.0, 0.0, 0.0), 0.004, 2500.0, "glass", velocity_m_s=(0.3, 0.0, 0.1))
    sc = Scenario(name="free", spheres=(sphere,), materials=(GLASS,), contact=ContactLaw(),
                  gravity_m_s2=(0.0, 0.0, g), dt_s=dt, duration_s=0.05, output_every=5,
                  loads=(Load(1, (1.0, 0.0, 0.0), (0.0, 1.0), (0.0, c)),))
    # the run directory holds the bundle's copy of own_solver/loads.py, as a real run's does
    (tmp_path / drv.LOADS_FILE).write_text(loads_source())
    monkeypatch.syspath_prepend(str(tmp_path))
    fake, driver = _drive(_data(sc), tmp_path, monkeypatch)
    assert fake.calls[0] == "ForceResetter" and "InteractionLoop" in fake.calls
    assert fake["O"].iter == sc.n_steps + 1
    p = pd.read_csv(tmp_path / drv.PARTICLES_FILE)
    assert list(p.columns) == list(drv.PARTICLE_COLUMNS)
    t = p["t_s"].to_numpy()
    assert len(t) == sc.n_steps // 5 + 1 and t[0] == 0.0
    m = sphere.mass_kg
    np.testing.assert_allclose(p["vz_m_s"], 0.1 + g * t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(p["z_m"], 0.1 * t + 0.5 * g * t**2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(p["vx_m_s"], 0.3 + c * t**2 / (2 * m), rtol=1e-9)
    assert (p[["fx_N", "fy_N", "fz_N"]].to_numpy() == 0.0).all()   # loads are not in f
    e = pd.read_csv(tmp_path / drv.ENERGY_FILE)
    kinetic_x = 0.5 * m * (p["vx_m_s"] ** 2 - 0.3**2)
    assert np.abs(e["load_work_J"] - kinetic_x).max() < 1e-3 * kinetic_x.iloc[-1]
    status = json.loads((tmp_path / drv.STATUS_FILE).read_text())
    assert status == {"completed": True, "iterations": sc.n_steps + 1, "stopped": "",
                      "rows": len(t)}
    timing = json.loads((tmp_path / drv.TIMING_FILE).read_text())
    assert timing["steps"] == sc.n_steps and timing["wall_s"] > 0.0
    assert json.loads((tmp_path / drv.READBACK_FILE).read_text()) == {}


def test_a_non_finite_state_stops_the_run_and_says_so(tmp_path, monkeypatch):
    sphere = Sphere(1, (0.0, 0.0, 0.0), 0.004, 2500.0, "glass")
    sc = Scenario(name="nan", spheres=(sphere,), materials=(GLASS,), contact=ContactLaw(),
                  dt_s=1e-3, duration_s=0.02, output_every=2)
    data = _data(sc)
    data["spheres"][0]["velocity_m_s"] = [math.inf, 0.0, 0.0]
    fake, _ = _drive(data, tmp_path, monkeypatch)
    status = json.loads((tmp_path / drv.STATUS_FILE).read_text())
    assert status["completed"] is False and "non-finite state at step 0" in status["stopped"]
    assert fake["O"].iter == 1
    assert json.loads((tmp_path / drv.TIMING_FILE).read_text())["wall_s"] is None


@pytest.mark.skipif(not Path("/usr/bin/python3").exists(), reason="no system python3")
def test_close_servers_shuts_down_the_socket_servers_yade_starts(tmp_path):
    """yade opens a Python prompt and an XMLRPC server before the script; close_servers stops
    every socketserver of the process (here one TCP server serving in a thread)."""
    shutil.copy(DRIVER, tmp_path / "yade_driver.py")
    code = """
import socketserver, sys, threading
sys.path.insert(0, '.')
import yade_driver
server = socketserver.TCPServer(('127.0.0.1', 0), socketserver.BaseRequestHandler)
thread = threading.Thread(target=server.serve_forever, daemon=True)
thread.start()
yade_driver.close_servers()
thread.join(timeout=20)
print(thread.is_alive())
"""
    out = subprocess.run(["/usr/bin/python3", "-I", "-c", code], cwd=tmp_path, text=True,
                         capture_output=True, timeout=60, stdin=subprocess.DEVNULL)
    assert out.returncode == 0 and out.stderr == "", out.stderr
    assert out.stdout.split() == ["False"]
