"""The compiled kernel (own_solver.fast, numba) against the numpy reference
(own_solver.interactions.evaluate, solver.run's loop): the same forces and torques for the same
state, the same history carried across neighbour-list rebuilds, the same neighbour list, the
same loads, the same trajectory and ledger over a run, the same blow-up, and the same settled
bed."""


import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from own_solver_helpers import RIGID

import own_solver as dem
from own_solver import fast
from own_solver.interactions import empty_history
from own_solver.interactions import evaluate as evaluate_reference
from own_solver.loads import load_forces
from own_solver.neighbours import build_neighbour_list
from own_solver.system import build_system

pytestmark = pytest.mark.skipif(not fast.available(), reason="numba is not installed")

RADIUS, DENSITY = 1e-3, 2500.0
MATERIAL = dem.Material(youngs_modulus_Pa=1e7, poisson_ratio=0.3)
WALL = dem.Material(youngs_modulus_Pa=5e7, poisson_ratio=0.25)
LAWS = {
    "hertz clamped": dict(normal_model="hertz"),
    "hertz tension": dict(normal_model="hertz", tension_at_separation=True, damping_law="standard"),
    "hooke clamped": dict(normal_model="hooke", normal_stiffness_N_m=2e3),
    "hooke tension, given k_t": dict(
        normal_model="hooke",
        normal_stiffness_N_m=2e3,
        tangential_stiffness_N_m=1.5e3,
        tension_at_separation=True,
        damping_law="standard",
    ),
    "hertz, no tangential dashpot": dict(normal_model="hertz", tangential_damping=False),
}


def dense_packing(seed, law, count=150):
    """Random spheres in a box 5 R wide, squeezed so that many overlap, with random velocities
    and spins; one fixed sphere; a rigid floor and a compliant tilted side wall."""
    rng = np.random.default_rng(seed)
    position = rng.uniform(
        [RADIUS, RADIUS, RADIUS], [11 * RADIUS, 11 * RADIUS, 6 * RADIUS], (count, 3)
    )
    velocity = rng.normal(0.0, 0.05, (count, 3))
    spin = rng.normal(0.0, 50.0, (count, 3))
    fixed = np.zeros(count, dtype=bool)
    fixed[7] = True
    velocity[7] = spin[7] = 0.0
    radius = RADIUS * rng.uniform(0.8, 1.2, count)
    position[:, 2] = np.maximum(position[:, 2], 0.85 * radius)  # some press into the floor
    model = dem.Model(
        spheres=dem.Spheres(
            position_m=position,
            velocity_m_s=velocity,
            angular_velocity_rad_s=spin,
            radius_m=radius,
            density_kg_m3=DENSITY,
            fixed=fixed,
        ),
        materials=(MATERIAL, RIGID, WALL),
        walls=(
            dem.Wall(point_m=(0, 0, 0), normal=(0, 0, 1), material=1),
            dem.Wall(point_m=(-0.1 * RADIUS, 0, 0), normal=(1, 0.2, 0.1), material=2),
        ),
        contact=dem.ContactLaw(restitution=0.4, friction=0.5, rolling_friction=0.1, **law),
    )
    return model


def relative_difference(a, b):
    scale = np.max(np.abs(b))
    assert scale > 0
    return float(np.max(np.abs(a - b)) / scale)


@pytest.mark.parametrize("law", list(LAWS))
def test_numba_and_numpy_give_the_same_forces_and_torques_for_the_same_state(law, measured):
    model = dense_packing(3, LAWS[law])
    system = build_system(model)
    s = model.spheres
    position, velocity, spin = (
        s.position_m.copy(),
        s.velocity_m_s.copy(),
        s.angular_velocity_rad_s.copy(),
    )
    rng = np.random.default_rng(11)
    dt = 2e-6
    history = {"numpy": empty_history(), "numba": empty_history()}
    worst = 0.0
    touching_steps = 0
    neighbours = None
    for step in range(12):
        if step % 4 == 0:  # a rebuild every 4 steps: the fast history is carried by key
            neighbours = build_neighbour_list(
                position, system.radius, system.wall_point, system.wall_normal, 0.0, 0.3 * RADIUS
            )
        v_half = velocity + rng.normal(0.0, 0.01, velocity.shape) * ~s.fixed[:, None]
        w_half = spin + rng.normal(0.0, 5.0, spin.shape) * ~s.fixed[:, None]
        args = (system, position, v_half, w_half, neighbours)
        ref = evaluate_reference(*args, history["numpy"], None, dt)
        got = fast.evaluate(*args, history["numba"], None, dt)
        history = {"numpy": ref.history, "numba": got.history}
        for name in ("force", "torque", "reported_force"):
            difference = relative_difference(getattr(got, name), getattr(ref, name))
            worst = max(worst, difference)
            assert difference <= 1e-12, (step, name, difference)
        # the contacts table and the ledger terms as well
        assert np.array_equal(got.contact_i, ref.contact_i)
        assert np.array_equal(got.contact_partner, ref.contact_partner)
        for name in ("overlap", "normal_force", "tangential_force", "contact_force"):
            assert relative_difference(getattr(got, name), getattr(ref, name)) <= 1e-12, name
        for evaluation in (ref, got):
            # each row's force on i, and its reaction on a sphere partner, sum to every
            # sphere's reported force: none missing, none counted twice, the sign right
            summed, f = np.zeros_like(evaluation.reported_force), evaluation.contact_force
            on_sphere = evaluation.contact_partner < system.n_spheres
            np.add.at(summed, evaluation.contact_i, f)
            np.subtract.at(summed, evaluation.contact_partner[on_sphere], f[on_sphere])
            assert relative_difference(summed, evaluation.reported_force) <= 1e-12
        for group in ("elastic", "loss"):
            for key, value in getattr(ref, group).items():
                assert getattr(got, group)[key] == pytest.approx(value, rel=1e-11, abs=1e-300), (
                    group,
                    key,
                )
        for key, parts in ref.dashpots.items():  # the dashpots' share of force and torque
            for got_part, ref_part in zip(got.dashpots[key], parts, strict=True):
                if np.any(ref_part):
                    assert relative_difference(got_part, ref_part) <= 1e-12, key
                else:  # no such dashpot in this law (no tangential damping, nothing sliding)
                    assert not np.any(got_part), key
        touching_steps += ref.contact_i.size > 0
        position = position + dt * velocity * ~s.fixed[:, None] * 50  # contacts change
    assert touching_steps == 12
    assert ref.elastic["tangential"] > 0 and ref.elastic["rolling"] > 0  # springs loaded
    assert ref.loss["friction"] > 0  # some slide
    measured(f"max relative difference numba vs numpy ({law})", worst, 0.0)


#: What the workbench's settling case tells dt_crit about such a bed: at most 8 contacts per
#: sphere, at most 8.6 µm overlap (workbench/cases/settling.py).
BED = {"max_contacts": 8, "max_overlap_m": 8.6e-6}


def settling_model(count=343, seed=2):
    side = round(count ** (1 / 3))
    rng = np.random.default_rng(seed)
    grid = np.stack(np.meshgrid(*[np.arange(side)] * 3, indexing="ij"), -1).reshape(-1, 3)
    spacing = 2.2e-3
    position = (grid + 0.5) * spacing + rng.uniform(-0.09e-3, 0.09e-3, grid.shape)
    width = side * spacing
    walls = tuple(
        dem.Wall(point_m=point, normal=normal, material=1)
        for point, normal in (
            ((0, 0, 0), (0, 0, 1)),
            ((0, 0, 0), (1, 0, 0)),
            ((width, 0, 0), (-1, 0, 0)),
            ((0, 0, 0), (0, 1, 0)),
            ((0, width, 0), (0, -1, 0)),
        )
    )
    return dem.Model(
        spheres=dem.Spheres(position_m=position, radius_m=RADIUS, density_kg_m3=DENSITY),
        materials=(MATERIAL, RIGID),
        walls=walls,
        contact=dem.ContactLaw(
            normal_model="hertz", restitution=0.5, friction=0.5, rolling_friction=0.05
        ),
    )


@pytest.mark.slow
def test_a_settling_bed_comes_out_the_same_with_both_kernels(measured):
    model = settling_model()
    runs = {
        kernel: dem.run(model, 1e-5, 0.06, output_every=1000, skin_m=5e-4, kernel=kernel, **BED)
        for kernel in ("numpy", "numba")
    }
    assert runs["numba"].kernel == "numba" and runs["numpy"].kernel == "numpy"
    last = {k: r.particles[r.particles.t_s == r.particles.t_s.max()] for k, r in runs.items()}
    for column in ("z_m",):
        a, b = (last[k][column].to_numpy() for k in ("numba", "numpy"))
        measured("mean height numba / numpy", a.mean() / b.mean(), 1.0)
        assert a.mean() == pytest.approx(b.mean(), rel=5e-3)
    contacts = {k: (r.contacts.t_s == r.contacts.t_s.max()).sum() for k, r in runs.items()}
    assert contacts["numba"] == pytest.approx(contacts["numpy"], rel=0.05)
    energy = {k: r.energy.iloc[-1] for k, r in runs.items()}
    for column in ("potential_J", "dissipated_J"):
        assert energy["numba"][column] == pytest.approx(energy["numpy"][column], rel=1e-2)
    # the ledger closes on the fast path as on the reference (the same balance error)
    released = energy["numpy"].potential_J - runs["numpy"].energy.potential_J.iloc[0]
    error = {k: e.balance_error_J for k, e in energy.items()}
    assert abs(error["numba"] - error["numpy"]) < 1e-3 * abs(released)


def test_fast_kernel_reruns_are_bit_identical():
    model = settling_model(count=216)
    a, b = (dem.run(model, 1e-5, 0.01, output_every=250, kernel="numba", **BED) for _ in range(2))
    assert a.particles.equals(b.particles) and a.contacts.equals(b.contacts)
    assert a.energy.equals(b.energy)


def test_kernel_choice_is_explicit():
    model = settling_model(count=216)
    system = build_system(model)
    assert dem.solver.choose_kernel("auto", system, 10_000) == "numba"
    assert dem.solver.choose_kernel("numpy", system, 10_000) == "numpy"
    with pytest.raises(dem.ModelError, match="kernel"):
        dem.solver.choose_kernel("fortran", system, 10_000)
    # a short run is not worth loading numba: below AUTO_NUMBA_MIN_PARTICLE_STEPS and _STEPS
    assert dem.solver.choose_kernel("auto", system, 100) == "numpy"
    wet = dataclasses_replace(
        model,
        capillary=dem.Capillary(volume_m3=1e-12, surface_tension_N_m=0.072, contact_angle_rad=0.3),
    )
    with pytest.raises(dem.ModelError, match="liquid bridges"):
        dem.solver.choose_kernel("numba", build_system(wet), 10_000)
    assert dem.solver.choose_kernel("auto", build_system(wet), 10**9) == "numpy"
    assert dem.solver.choose_kernel("auto", build_system(bonded_chain()), 10**9) == "numba"


def bonded_chain(count=8):
    """A cantilever of slightly overlapping spheres (the first fixed) under gravity, a tip load
    that rises until bonds break (their overlapping pairs then touch: contacts uncovered), a
    sideways load that bends and twists it, and a compliant floor it falls onto."""
    spacing = 1.96 * RADIUS
    position = np.zeros((count, 3))
    position[:, 0] = spacing * np.arange(count)
    position[:, 2] = 3 * RADIUS
    fixed = np.zeros(count, dtype=bool)
    fixed[0] = True
    return dem.Model(
        spheres=dem.Spheres(position_m=position, radius_m=RADIUS, density_kg_m3=DENSITY,
                            fixed=fixed),
        materials=(MATERIAL, WALL),
        walls=(dem.Wall(point_m=(0, 0, 0), normal=(0, 0, 1), material=1),),
        contact=dem.ContactLaw(normal_model="hertz", restitution=0.5, friction=0.4,
                               rolling_friction=0.05),
        bonds=dem.Bonds(
            i=np.arange(count - 1),
            j=np.arange(1, count),
            youngs_modulus_Pa=1e7,
            poisson_ratio=0.3,
            radius_m=0.5 * RADIUS,
            tensile_strength_Pa=2e5,
            shear_strength_Pa=3e5,
        ),
        loads=(
            dem.Load(sphere=count - 1, direction=(0, 0, -1), times_s=(0.0, 4e-3),
                     forces_N=(0.0, 0.05)),
            dem.Load(sphere=count - 1, direction=(0, 1, 0), times_s=(0.0, 2e-3),
                     forces_N=(0.0, 0.01)),
        ),
        gravity_m_s2=(0.0, 0.0, -9.81),
    )


def test_the_compiled_loop_follows_the_reference_loop_through_bond_failure(measured):
    """A bonded chain loaded until it breaks: the same trajectory, the same bonds table (which
    bond, when), and the same ledger — bond energy, breakage loss, uncovered contacts."""
    model = bonded_chain()
    dt = 0.5 * dem.critical_time_step(model).dt_crit_s
    runs = {kernel: dem.run(model, dt, 6e-3, output_every=200, skin_m=0.2 * RADIUS,
                            kernel=kernel)
            for kernel in ("numpy", "numba")}
    ref, got = runs["numpy"], runs["numba"]
    assert got.kernel == "numba" and ref.kernel == "numpy"
    broken = ~ref.bonds.intact[ref.bonds.t_s == ref.bonds.t_s.max()]
    assert broken.any() and not broken.all()  # the test exercises failure, and intact bonds
    assert np.array_equal(got.bonds[["t_s", "i", "j", "intact"]],
                          ref.bonds[["t_s", "i", "j", "intact"]])
    for column in ref.bonds.columns[4:]:
        a, b = got.bonds[column].to_numpy(), ref.bonds[column].to_numpy()
        assert relative_difference(a, b) <= 1e-9, column
    xyz = ["x_m", "y_m", "z_m"]
    start = np.tile(model.spheres.position_m, (len(ref.particles) // 8, 1))
    worst = relative_difference(got.particles[xyz].to_numpy() - start,
                                ref.particles[xyz].to_numpy() - start)  # the displacements
    assert worst <= 1e-11
    for columns in (("vx_m_s", "vy_m_s", "vz_m_s"), ("wx_rad_s", "wy_rad_s", "wz_rad_s")):
        a, b = got.particles[list(columns)].to_numpy(), ref.particles[list(columns)].to_numpy()
        assert relative_difference(a, b) <= 1e-9, columns
    scale = float(ref.energy[["kinetic_J", "dissipated_J", "external_work_J"]].abs().max().max())
    for column in ref.energy.columns[1:]:
        difference = float(np.max(np.abs(got.energy[column] - ref.energy[column])))
        assert difference <= 1e-9 * scale, (column, difference, scale)
    for column in ("elastic_bond_J", "dissipated_bond_breakage_J"):
        assert abs(ref.energy[column]).max() > 1e-6 * scale, column  # exercised
    measured("max rel. difference numba vs numpy bonded run, x", worst, 0.0)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_compiled_neighbour_list_is_the_reference_one(seed):
    rng = np.random.default_rng(seed)
    count = (1, 2, 40, 600)[seed % 4] if seed else 600
    model = dense_packing(seed, LAWS["hertz clamped"], count=max(count, 8))
    system = build_system(model)
    position = model.spheres.position_m.copy()
    if seed == 1:  # a sparse cloud: a few far-away spheres (the grid coarsens)
        position[:3] += rng.uniform(-1.0, 1.0, (3, 3))
        position[:3, 2] = np.abs(position[:3, 2]) + 1.0
    for skin in (0.05 * RADIUS, 0.3 * RADIUS, 3 * RADIUS):
        ref = build_neighbour_list(
            position, system.radius, system.wall_point, system.wall_normal, 0.0, skin
        )
        got = fast.build_neighbour_list(
            position, system.radius, system.wall_point, system.wall_normal, 0.0, skin
        )
        assert ref.pair_count == got.pair_count
        for name in ("i", "partner", "key"):
            assert np.array_equal(getattr(ref, name), getattr(got, name)), (skin, name)
    one = fast.build_neighbour_list(
        position[:1], system.radius[:1], system.wall_point, system.wall_normal, 0.0, RADIUS
    )
    assert one.pair_count == 0 and np.all(one.partner >= 1)


def test_the_compiled_loads_are_the_reference_ones():
    from own_solver import _fast_kernel

    loads = (
        dem.Load(sphere=0, direction=(1, 0, 0), times_s=(0.0, 1e-3, 2e-3), forces_N=(0, 2, 2)),
        dem.Load(sphere=2, direction=(0, 1, 1), times_s=(5e-4,), forces_N=(0.3,)),
        dem.Load(sphere=0, direction=(0, 0, -1), times_s=(1e-3, 3e-3), forces_N=(1.0, -1.0)),
    )
    model = dataclasses_replace(dense_packing(0, LAWS["hertz clamped"], count=10), loads=loads)
    table = build_system(model).loads
    applied = np.zeros((10, 3))
    for t in (-1.0, 0.0, 2e-4, 1e-3, 1.5e-3, 2e-3, 2.5e-3, 4e-3, 1.0):
        _fast_kernel.applied_forces(
            t, (table.sphere, table.direction, table.times_s, table.forces_N, table.count, applied)
        )
        np.testing.assert_allclose(applied, load_forces(table, t, 10), rtol=1e-15, atol=0)


def dataclasses_replace(model, **changes):
    import dataclasses

    return dataclasses.replace(model, **changes)


def busy_model(seed=4, count=120):
    """A dense frictional packing (rolling resistance, a fixed sphere, a compliant tilted wall)
    with everything the compiled loop covers: gravity, piecewise-linear loads, Cundall and
    viscous global damping."""
    model = dense_packing(seed, LAWS["hertz clamped"], count=count)
    loads = (
        dem.Load(sphere=3, direction=(1, 0, 0), times_s=(0.0, 2e-4), forces_N=(0.0, 2e-3)),
        dem.Load(sphere=3, direction=(0, 1, 0), times_s=(1e-4,), forces_N=(1e-3,)),
        dem.Load(sphere=11, direction=(0, 0, -1), times_s=(0.0, 1e-4), forces_N=(0.0, 5e-3)),
    )
    return dataclasses_replace(
        model,
        loads=loads,
        gravity_m_s2=(0.0, -2.0, -9.81),
        global_damping=dem.GlobalDamping(local=0.05, viscous_1_s=20.0),
    )


@pytest.mark.parametrize("extras", [True, False], ids=["loads and damping", "gravity only"])
def test_the_compiled_loop_follows_the_reference_loop(extras, measured):
    """run(kernel="numba") — the steps compiled — against run(kernel="numpy") on a dense
    frictional packing, with rebuilds of the neighbour list every few steps: the same
    trajectory (to round-off grown over the steps) and the same ledger. Without loads and
    global damping the compiled loop takes its branch-free kick (kick_plain)."""
    model = busy_model() if extras else dense_packing(4, LAWS["hertz clamped"], count=120)
    dt = 0.2 * dem.critical_time_step(model).dt_crit_s
    runs = {
        kernel: dem.run(model, dt, 300 * dt, output_every=50, skin_m=0.02 * RADIUS, kernel=kernel)
        for kernel in ("numpy", "numba")
    }
    ref, got = runs["numpy"], runs["numba"]
    assert got.kernel == "numba" and ref.kernel == "numpy"
    assert list(got.particles.columns) == list(ref.particles.columns)
    assert list(got.energy.columns) == list(ref.energy.columns)
    assert np.array_equal(got.particles[["t_s", "id"]], ref.particles[["t_s", "id"]])
    worst = {}
    for columns in (("x_m", "y_m", "z_m"), ("vx_m_s", "vy_m_s", "vz_m_s"),
                    ("wx_rad_s", "wy_rad_s", "wz_rad_s"), ("fx_N", "fy_N", "fz_N")):  # fmt: skip
        a, b = got.particles[list(columns)].to_numpy(), ref.particles[list(columns)].to_numpy()
        if columns[0] == "x_m":  # positions: relative to the displacement
            a, b = a - model.spheres.position_m[0], b - model.spheres.position_m[0]
            a = a - np.tile(model.spheres.position_m - model.spheres.position_m[0], (7, 1))
            b = b - np.tile(model.spheres.position_m - model.spheres.position_m[0], (7, 1))
        worst[columns[0]] = relative_difference(a, b)
        assert worst[columns[0]] <= 1e-11, (columns, worst)
    # the contacts table: the same pairs at every output step, the same values
    assert np.array_equal(got.contacts[["t_s", "i", "j"]], ref.contacts[["t_s", "i", "j"]])
    assert len(ref.contacts) > 100
    for column in ("overlap_m", "fn_N", "ft_N", "fx_N", "fy_N", "fz_N"):
        a, b = got.contacts[column].to_numpy(), ref.contacts[column].to_numpy()
        assert relative_difference(a, b) <= 1e-7, column
    # the ledger: every column close, relative to the energy that went through the system
    scale = float(ref.energy[["kinetic_J", "dissipated_J", "external_work_J"]].abs().max().max())
    for column in ref.energy.columns[1:]:
        difference = float(np.max(np.abs(got.energy[column] - ref.energy[column])))
        assert difference <= 1e-9 * scale, (column, difference, scale)
    exercised = ("dissipated_friction_J", "dissipated_rolling_J", "elastic_rolling_J")
    if extras:
        exercised += ("dissipated_global_damping_J", "external_work_J")
    for column in exercised:
        assert abs(ref.energy[column].iloc[-1]) > 1e-10 * scale, column  # exercised
    assert abs(got.energy.balance_error_J.iloc[-1]) < 0.05 * scale
    measured(f"max rel. difference numba vs numpy run, x (extras {extras})", worst["x_m"], 0.0)
    measured(f"max rel. difference numba vs numpy run, v (extras {extras})", worst["vx_m_s"], 0.0)


def test_the_compiled_loop_stops_a_blow_up_like_the_reference():
    model = busy_model(count=60)
    # dt_crit bounds every sphere with twelve damped contacts at once at the largest overlap;
    # this scene's spheres have a few shallow ones and only blow up beyond 12 dt_crit
    dt = 20 * dem.critical_time_step(model).dt_crit_s
    errors = {}
    for kernel in ("numpy", "numba"):
        with pytest.raises(dem.InstabilityError) as caught:
            dem.run(model, dt, 400 * dt, output_every=10, force_dt=True, kernel=kernel)
        errors[kernel] = caught.value
    assert errors["numba"].t_s == pytest.approx(errors["numpy"].t_s, rel=1e-12)
    assert errors["numba"].reason.split()[:2] == errors["numpy"].reason.split()[:2]
    assert len(errors["numba"].result.energy) == len(errors["numpy"].result.energy)


def test_the_compiled_loop_reports_progress_and_stops_where_asked():
    model = settling_model(count=64)
    calls = []
    result = dem.run(model, 1e-5, 0.00333, output_every=7, kernel="numba", **BED,
                     progress=lambda *a: calls.append(a))  # fmt: skip
    assert result.n_steps == 333
    steps = sorted(set(result.particles.t_s.round(12)))
    assert len(steps) == 1 + 333 // 7 + 1  # t = 0, every 7 steps, the last step
    reference_calls = []
    reference = dem.run(model, 1e-5, 0.00333, output_every=7, kernel="numpy", **BED,
                        progress=lambda *a: reference_calls.append(a))  # fmt: skip
    assert calls == reference_calls and calls[-1][0] == 333
    np.testing.assert_allclose(result.energy.to_numpy(), reference.energy.to_numpy(),
                               rtol=1e-8, atol=1e-15)  # fmt: skip


THREADED_RUN = """
import sys
sys.path.insert(0, {here!r})
import own_solver as dem
from own_solver import fast
import test_fast as t
from own_solver.system import build_system
fast.PARALLEL_MIN_CANDIDATES = 0  # small lists to the threads too
for extras in (True, False):
    model = (t.busy_model(count=200) if extras
             else t.dense_packing(5, t.LAWS["hertz clamped"], count=200))
    dt = 0.2 * dem.critical_time_step(model).dt_crit_s
    runs = []
    for threads, partitions in ((1, 0), (2, 0), (2, 3)):
        fast.PARTITIONS = partitions  # 0: one per thread
        runs.append(dem.run(model, dt, 300 * dt, output_every=30, skin_m=0.02 * t.RADIUS,
                            kernel="numba", threads=threads))
    one = runs[0]
    assert [r.threads for r in runs] == [1, 2, 2], [r.threads for r in runs]
    for other in runs[1:]:
        assert one.particles.equals(other.particles)
        assert one.contacts.equals(other.contacts) and len(one.contacts) > 100
        assert one.energy.equals(other.energy)
    assert one.energy.dissipated_friction_J.iloc[-1] > 0.0  # springs slipped on the way
    # the partitioned runs had pairs across partitions (their laws buffered in the cross pass)
    system = build_system(model)
    listed = fast.build_neighbour_list(model.spheres.position_m, system.radius, system.wall_point,
                                       system.wall_normal, 0.0, 0.02 * t.RADIUS)
    for count in (2, 3):
        parts, cross = fast.partitions(listed, len(system.radius), count)[0:4:3]
        assert len(set(parts)) == count + 1 and cross.size > 0, (parts, cross.size)
print("bit-identical")
"""


def test_threads_give_the_same_run_to_the_last_bit():
    """The contact forces and the kick on two threads, in two and in three partitions of the
    spheres (_fast_kernel.contact_forces_parallel: each candidate's law once, the pairs across
    partitions in a first pass, then each sphere's sum in candidate order; the energy and power
    sums by block) against one thread (the serial loop):
    the same trajectory, contacts table and ledger, bit for bit, through rebuilds of the list,
    new and broken contacts, slipping and rolling springs, loads and global damping. In a
    child process: one that has started numba's thread pool must not fork, and later tests in
    this worker run the workbench's forking runner."""
    here = str(Path(__file__).resolve().parent)
    done = subprocess.run([sys.executable, "-c", THREADED_RUN.format(here=here)],
                          capture_output=True, text=True, timeout=900,
                          env={**os.environ, "NUMBA_NUM_THREADS": "2"})
    assert done.returncode == 0 and "bit-identical" in done.stdout, done.stderr[-3000:]


def test_a_thread_count_is_checked():
    model = dense_packing(5, LAWS["hertz clamped"], count=20)
    with pytest.raises(dem.ModelError, match="threads"):
        dem.run(model, 1e-7, 1e-6, kernel="numba", threads=0)



def test_preparing_the_step_kernel_changes_nothing():
    """Driver.prepare advances over an empty range of steps (solver.run calls it before its
    clock starts): a run prepared first gives the same state, ledger and contact history to the
    last bit as one that is not, and prepare alone moves nothing."""
    model = settling_model(count=64)
    system = build_system(model)
    spheres = model.spheres

    def driver():
        d = fast.Driver(system, spheres.position_m, spheres.velocity_m_s,
                        spheres.angular_velocity_rad_s, 1e-6, 0.2e-3, system.rupture_distance)
        d.initial()
        return d

    prepared, plain = driver(), driver()
    before = [a.copy() for a in (prepared.position, prepared.velocity, prepared.ledger)]
    prepared.prepare()
    assert all(np.array_equal(a, b) for a, b in
               zip(before, (prepared.position, prepared.velocity, prepared.ledger), strict=True))
    assert not prepared.drifted
    for d in (prepared, plain):
        step, code = d.advance(1, 200, -1)
        while code == fast.REBUILD:
            d.rebuild()
            step, code = d.advance(step, 200, -1)
    for name in ("position", "velocity", "spin", "ledger"):
        assert np.array_equal(getattr(prepared, name), getattr(plain, name)), name
    assert np.array_equal(prepared.history.rows, plain.history.rows)
