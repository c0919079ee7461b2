"""Invariants: momentum, particle relabelling, rigid rotation of the scenario, determinism."""

import math

import numpy as np
import pandas as pd
import pytest
from own_solver_helpers import RIGID, sphere_mass

import own_solver as dem

RADIUS, DENSITY = 0.01, 2500.0
MATERIAL = dem.Material(youngs_modulus_Pa=1.0e7, poisson_ratio=0.3)
VECTORS = (
    ("x_m", "y_m", "z_m"),
    ("vx_m_s", "vy_m_s", "vz_m_s"),
    ("wx_rad_s", "wy_rad_s", "wz_rad_s"),
    ("fx_N", "fy_N", "fz_N"),
)


def busy_scene():
    """Five spheres, every feature on: a falling bonded pair, a sphere sliding on the floor
    into another, a fifth thrown at a tilted wall; Hertz, damping, friction, rolling friction,
    liquid bridges, a load, gravity (not along an axis)."""
    position = np.array(
        [
            [0.0, 0.0, 0.02],
            [0.02, 0.0, 0.02],
            [0.06, 0.0, 0.999 * RADIUS],
            [0.085, 0.004, 0.999 * 1.2 * RADIUS],
            [-0.04, 0.01, 0.03],
        ]
    )
    velocity = np.array(
        [[0.1, 0.0, -0.8], [0.1, 0.1, -0.8], [0.6, 0.0, 0.0], [0.0, 0.0, 0.0], [-0.5, 0.1, -0.2]]
    )
    spin = np.array([[0, 3.0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 5.0], [10.0, 0, 0]])
    return dem.Model(
        spheres=dem.Spheres(
            position_m=position,
            velocity_m_s=velocity,
            angular_velocity_rad_s=spin,
            radius_m=[RADIUS, RADIUS, RADIUS, 1.2 * RADIUS, 0.8 * RADIUS],
            density_kg_m3=DENSITY,
            id=[11, 12, 13, 14, 15],
        ),
        materials=(MATERIAL, RIGID),
        walls=(
            dem.Wall(point_m=(0, 0, 0), normal=(0, 0, 1), material=1),
            dem.Wall(point_m=(-0.045, 0, 0), normal=(1, 0.2, 0.3), material=0),
        ),
        contact=dem.ContactLaw(restitution=0.6, friction=0.3, rolling_friction=0.02),
        bonds=dem.Bonds(
            i=[0],
            j=[1],
            youngs_modulus_Pa=1e7,
            poisson_ratio=0.25,
            radius_m=0.5 * RADIUS,
            tensile_strength_Pa=math.inf,
            shear_strength_Pa=math.inf,
        ),
        capillary=dem.Capillary(volume_m3=1e-9, surface_tension_N_m=0.072, contact_angle_rad=0.3),
        loads=(dem.Load(sphere=2, direction=(1, 1, 0), times_s=(0.0, 0.01), forces_N=(0.0, 0.05)),),
        gravity_m_s2=(0.5, -0.3, -9.81),
    )


DT, DURATION = 2.0e-5, 0.03


def by_id(frame):
    return frame.sort_values(["t_s", "id"]).reset_index(drop=True)


def assert_close(a, b, columns, rtol=1e-10):
    for column in columns:
        x, y = a[column].to_numpy(), b[column].to_numpy()
        scale = max(np.abs(x).max(), np.abs(y).max(), 1e-300)
        assert np.abs(x - y).max() <= rtol * scale, column


@pytest.fixture(scope="module")
def base_run():
    return dem.run(busy_scene(), DT, DURATION, output_every=10)


def test_the_busy_scene_exercises_every_interaction(base_run):
    result = base_run
    c = result.contacts
    assert (c.j < 0).any() and (c.j > 0).any() and (c.overlap_m < 0).any()  # wall, pair, bridge
    assert (c.ft_N > 0).any() and (result.bonds.fs_N > 0).any()
    assert result.energy.dissipated_rolling_J.iloc[-1] > 0


def test_momentum_and_angular_momentum_are_conserved_by_contacts_bonds_and_bridges():
    scene = busy_scene()
    free = dem.Model(
        spheres=scene.spheres,
        materials=scene.materials,
        contact=scene.contact,
        bonds=scene.bonds,
        capillary=scene.capillary,
        gravity_m_s2=(0, 0, 0),
    )
    # fly the spheres into each other: everything converging on the origin
    spheres = free.spheres
    velocity = -20.0 * (spheres.position_m - spheres.position_m.mean(axis=0))
    free = dem.Model(
        spheres=dem.Spheres(
            position_m=spheres.position_m,
            velocity_m_s=velocity,
            angular_velocity_rad_s=spheres.angular_velocity_rad_s,
            radius_m=spheres.radius_m,
            density_kg_m3=DENSITY,
        ),
        materials=scene.materials,
        contact=scene.contact,
        bonds=scene.bonds,
        capillary=scene.capillary,
        gravity_m_s2=(0, 0, 0),
    )
    result = dem.run(free, DT, 0.03, output_every=25)
    assert len(result.contacts) > 0
    p = result.particles
    mass = np.repeat(
        sphere_mass(spheres.radius_m, DENSITY)[None, :], p.t_s.nunique(), axis=0
    ).ravel()
    inertia = 0.4 * mass * np.tile(spheres.radius_m, p.t_s.nunique()) ** 2
    x, v, w = (p[list(cols)].to_numpy() for cols in VECTORS[:3])
    linear = (mass[:, None] * v).reshape(-1, 5, 3).sum(axis=1)
    angular = (mass[:, None] * np.cross(x, v) + inertia[:, None] * w).reshape(-1, 5, 3).sum(axis=1)
    scale = np.abs(mass[:5, None] * v[:5]).sum()
    assert np.abs(linear - linear[0]).max() < 1e-12 * scale
    assert np.abs(angular - angular[0]).max() < 1e-12 * scale * 0.05


def test_results_do_not_depend_on_the_order_of_the_spheres(base_run):
    scene = busy_scene()
    order = np.array([3, 0, 4, 2, 1])  # new index k holds old sphere order[k]
    new_index = np.argsort(order)  # old index -> new index
    s = scene.spheres
    permuted = dem.Model(
        spheres=dem.Spheres(
            position_m=s.position_m[order],
            velocity_m_s=s.velocity_m_s[order],
            angular_velocity_rad_s=s.angular_velocity_rad_s[order],
            radius_m=s.radius_m[order],
            density_kg_m3=s.density_kg_m3[order],
            id=s.id[order],
        ),
        materials=scene.materials,
        walls=scene.walls,
        contact=scene.contact,
        bonds=dem.Bonds(
            i=new_index[scene.bonds.j],
            j=new_index[scene.bonds.i],
            youngs_modulus_Pa=1e7,
            poisson_ratio=0.25,
            radius_m=0.5 * RADIUS,
            tensile_strength_Pa=math.inf,
            shear_strength_Pa=math.inf,
        ),
        capillary=scene.capillary,
        loads=(
            dem.Load(
                sphere=int(new_index[2]),
                direction=(1, 1, 0),
                times_s=(0.0, 0.01),
                forces_N=(0.0, 0.05),
            ),
        ),
        gravity_m_s2=scene.gravity_m_s2,
    )
    a = by_id(base_run.particles)
    b = by_id(dem.run(permuted, DT, DURATION, output_every=10).particles)
    assert (a.id == b.id).all()
    assert_close(a, b, [c for cols in VECTORS for c in cols])


def rotation_matrix():
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    angle = 1.1
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def test_results_rotate_with_a_rigid_rotation_of_the_whole_scenario(base_run):
    scene = busy_scene()
    rotation = rotation_matrix()
    s = scene.spheres
    turn = lambda vectors: np.asarray(vectors) @ rotation.T  # noqa: E731
    rotated = dem.Model(
        spheres=dem.Spheres(
            position_m=turn(s.position_m),
            velocity_m_s=turn(s.velocity_m_s),
            angular_velocity_rad_s=turn(s.angular_velocity_rad_s),
            radius_m=s.radius_m,
            density_kg_m3=s.density_kg_m3,
            id=s.id,
        ),
        materials=scene.materials,
        contact=scene.contact,
        bonds=scene.bonds,
        capillary=scene.capillary,
        walls=tuple(
            dem.Wall(point_m=turn(w.point_m), normal=turn(w.normal), material=w.material)
            for w in scene.walls
        ),
        loads=tuple(
            dem.Load(
                sphere=load.sphere,
                direction=turn(load.direction),
                times_s=load.times_s,
                forces_N=load.forces_N,
            )
            for load in scene.loads
        ),
        gravity_m_s2=turn(scene.gravity_m_s2),
    )
    turned = dem.run(rotated, DT, DURATION, output_every=10)
    a, b = by_id(base_run.particles), by_id(turned.particles)
    for cols in VECTORS:
        b[list(cols)] = b[list(cols)].to_numpy() @ rotation  # rotate back
    assert_close(a, b, [c for cols in VECTORS for c in cols])
    assert_close(
        base_run.energy,
        turned.energy,
        ["kinetic_J", "rotational_J", "elastic_J", "dissipated_J", "external_work_J"],
    )


def test_reruns_are_bit_identical(base_run):
    first = base_run
    second = dem.run(busy_scene(), DT, DURATION, output_every=10)
    for name in ("particles", "contacts", "bonds", "energy"):
        pd.testing.assert_frame_equal(getattr(first, name), getattr(second, name), check_exact=True)


@pytest.mark.parametrize("output_every", [1, 10])
def test_output_interval_only_thins_the_tables(output_every):
    every = dem.run(busy_scene(), DT, 0.004, output_every=1).particles
    thinned = dem.run(busy_scene(), DT, 0.004, output_every=output_every).particles
    times = thinned.t_s.unique()
    pd.testing.assert_frame_equal(
        every[every.t_s.isin(times)].reset_index(drop=True),
        thinned.reset_index(drop=True),
        check_exact=True,
    )
