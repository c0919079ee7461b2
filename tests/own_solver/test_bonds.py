"""Parallel-bond chains against docs/theory.md#bonded-chain-as-a-cantilever: the exact discrete
cantilever, tension and
bending failure, density scaling, and rigid rotation of a bonded pair."""

import math

import numpy as np
import pytest
from own_solver_helpers import sphere_mass

import own_solver as dem

RADIUS, DENSITY = 0.01, 1000.0
YOUNGS, POISSON = 1.0e8, 0.25
LENGTH = 2 * RADIUS  # bond length L_b (touching spheres)
AREA = math.pi * RADIUS**2  # bond radius R̄ = R
INERTIA = math.pi * RADIUS**4 / 4
SHEAR_STIFFNESS = YOUNGS / (2 * (1 + POISSON)) * AREA / LENGTH
ALPHA = 0.7  # Cundall local damping for the quasi-static runs


def chain(
    n_bonds, times, forces, direction=(0.0, 0.0, 1.0), tensile=math.inf, shear=math.inf, scaling=1.0
):
    """A straight chain along x, root sphere fixed, a load on the tip sphere."""
    n = n_bonds + 1
    position = np.zeros((n, 3))
    position[:, 0] = LENGTH * np.arange(n)
    fixed = np.zeros(n, dtype=bool)
    fixed[0] = True
    return dem.Model(
        spheres=dem.Spheres(
            position_m=position, radius_m=RADIUS, density_kg_m3=DENSITY, fixed=fixed
        ),
        materials=(dem.Material(youngs_modulus_Pa=YOUNGS, poisson_ratio=POISSON),),
        bonds=dem.Bonds(
            i=np.arange(n_bonds),
            j=np.arange(1, n),
            youngs_modulus_Pa=YOUNGS,
            poisson_ratio=POISSON,
            radius_m=RADIUS,
            tensile_strength_Pa=tensile,
            shear_strength_Pa=shear,
        ),
        loads=(dem.Load(sphere=n_bonds, direction=direction, times_s=times, forces_N=forces),),
        gravity_m_s2=(0, 0, 0),
        global_damping=dem.GlobalDamping(local=ALPHA),
        density_scaling=scaling,
    )


def exact_tip_deflection(load, n_bonds):
    """δ = P (N L_b)³/(3 E I) (1 − 1/(4N²)) + N P/K_s
    (docs/theory.md#bonded-chain-as-a-cantilever)."""
    return (
        load * (n_bonds * LENGTH) ** 3 / (3 * YOUNGS * INERTIA) * (1 - 1 / (4 * n_bonds**2))
        + n_bonds * load / SHEAR_STIFFNESS
    )


def first_mode_period(n_bonds, scaling=1.0):
    """Euler–Bernoulli cantilever with the chain's mass per length (for sizing ramps)."""
    per_length = scaling * sphere_mass(RADIUS, DENSITY) / LENGTH
    return (
        2
        * math.pi
        / (1.875**2 * math.sqrt(YOUNGS * INERTIA / (per_length * (n_bonds * LENGTH) ** 4)))
    )


def static_tip_deflection(n_bonds, load, scaling=1.0):
    """Ramp the tip load over 2 first-mode periods, hold 12 more, return (deflection, dt_crit)."""
    period = first_mode_period(n_bonds, scaling)
    model = chain(n_bonds, (0.0, 2 * period, 14 * period), (0.0, load, load), scaling=scaling)
    dt_crit = dem.critical_time_step(model).dt_crit_s
    result = dem.run(model, 0.8 * dt_crit, 14 * period, output_every=50)
    tip = result.particles[result.particles.id == n_bonds + 1]
    # settled: a residual kinetic energy ε of the work done leaves a deflection error of
    # order √ε, here ≤ 1e-5, far below the 1e-3 the deflection is checked to
    assert result.energy.kinetic_J.iloc[-1] < 1e-10 * result.energy.external_work_J.iloc[-1]
    # the fixed root never moves, and its reported force is the reaction: the tip load
    root = result.particles[result.particles.id == 1]
    assert (root.z_m == 0).all() and (root.wy_rad_s == 0).all()
    assert root.fz_N.iloc[-1] == pytest.approx(load, rel=1e-5)
    return float(tip.z_m.iloc[-1]), dt_crit


@pytest.mark.parametrize("n_bonds", [3, 5])
def test_cantilever_tip_deflection_equals_the_exact_discrete_formula(n_bonds, measured):
    load = 0.01  # deflection ~ 1e-4 of the length: geometric nonlinearity far below 0.1 %
    deflection, _ = static_tip_deflection(n_bonds, load)
    measured("tip deflection (m)", deflection, exact_tip_deflection(load, n_bonds))
    assert deflection == pytest.approx(exact_tip_deflection(load, n_bonds), rel=1e-3)
    # and it is not the continuous Euler–Bernoulli answer (the chain is discrete)
    assert abs(deflection / (load * (n_bonds * LENGTH) ** 3 / (3 * YOUNGS * INERTIA)) - 1) > 5e-3


def test_density_scaling_keeps_the_static_deflection_and_grows_dt_crit_as_sqrt_factor(measured):
    n_bonds, load, factor = 5, 0.01, 100.0
    plain, dt_plain = static_tip_deflection(n_bonds, load)
    scaled, dt_scaled = static_tip_deflection(n_bonds, load, scaling=factor)
    measured("scaled deflection (m)", scaled, plain)
    measured("dt_crit ratio", dt_scaled / dt_plain, math.sqrt(factor))
    assert scaled == pytest.approx(plain, rel=1e-3)
    assert scaled == pytest.approx(exact_tip_deflection(load, n_bonds), rel=1e-3)
    assert dt_scaled / dt_plain == pytest.approx(math.sqrt(factor), rel=1e-12)


def first_break(result):
    """(time, [(i, j), ...]) of the first output step with a broken bond."""
    bonds = result.bonds
    broken = bonds[~bonds.intact]
    assert len(broken), "no bond broke"
    t = broken.t_s.min()
    pairs = sorted(map(tuple, broken[broken.t_s == t][["i", "j"]].to_numpy().tolist()))
    assert (bonds[bonds.t_s > t].groupby(["i", "j"]).intact.last().loc[pairs] == False).all()  # noqa: E712
    return t, pairs


def test_axial_tension_breaks_the_chain_at_sigma_c_times_area(measured):
    n_bonds, strength = 5, 1000.0
    critical = strength * AREA
    dt = 0.8 * dem.critical_time_step(chain(n_bonds, (0.0,), (0.0,))).dt_crit_s
    # the axial modes are the fast ones: a ramp over ~2000 steps is quasi-static for them
    rate = critical / (1500 * dt)
    model = chain(n_bonds, (0.0, 1.0), (0.0, rate), direction=(1.0, 0.0, 0.0), tensile=strength)
    result = dem.run(model, dt, 1.2 * critical / rate)
    t, _ = first_break(result)
    measured("tension break load (N)", rate * t, critical)
    assert rate * t == pytest.approx(critical, rel=2e-2)


def test_bending_breaks_the_root_bond_first_at_the_potyondy_cundall_load(measured):
    n_bonds = 5
    critical = 0.05  # N: P = σ_c I/(R̄ (N − ½) L_b) -> σ_c
    strength = critical * (n_bonds - 0.5) * LENGTH * RADIUS / INERTIA
    period = first_mode_period(n_bonds)
    # quickly to 90 %, hold one period, then creep on at 1 % of the load per period
    rate = 0.01 * critical / period
    model = chain(
        n_bonds,
        (0.0, 3 * period, 4 * period, 5 * period),
        (0.0, 0.9 * critical, 0.9 * critical, 0.9 * critical + rate * period),
        tensile=strength,
    )
    dt = 0.8 * dem.critical_time_step(model).dt_crit_s
    result = dem.run(model, dt, 4 * period + 0.15 * critical / rate)
    t, pairs = first_break(result)
    load = 0.9 * critical + rate * (t - 4 * period)
    measured("bending break load (N)", load, critical)
    assert pairs == [(1, 2)]  # ids: the root bond
    assert load == pytest.approx(critical, rel=2e-2)


def test_a_tumbling_bonded_pair_conserves_energy_and_angular_momentum_through_several_turns(
    measured,
):
    """A free bonded pair, one sphere kicked sideways: the pair turns several times while its bond
    vibrates in shear and bending. The stored shear force and bending moment must turn with the
    bond (a frame that did not would do spurious work), so energy and angular momentum stay."""
    youngs, kick = 1.0e6, 2.0
    model = dem.Model(
        spheres=dem.Spheres(
            position_m=[[0, 0, 0], [LENGTH, 0, 0]],
            velocity_m_s=[[0, 0, 0], [0, kick, 0.2 * kick]],
            angular_velocity_rad_s=[[0, 0, 0], [20.0, 10.0, 60.0]],
            radius_m=RADIUS,
            density_kg_m3=DENSITY,
        ),
        materials=(dem.Material(youngs_modulus_Pa=youngs, poisson_ratio=POISSON),),
        bonds=dem.Bonds(
            i=[0],
            j=[1],
            youngs_modulus_Pa=youngs,
            poisson_ratio=POISSON,
            radius_m=RADIUS,
            tensile_strength_Pa=math.inf,
            shear_strength_Pa=math.inf,
        ),
        gravity_m_s2=(0, 0, 0),
    )
    dt = 0.1 * dem.critical_time_step(model).dt_crit_s
    result = dem.run(model, dt, 0.25, output_every=20)
    p = result.particles
    first, last = p[p.id == 1], p[p.id == 2]
    axis = last[["x_m", "y_m", "z_m"]].to_numpy() - first[["x_m", "y_m", "z_m"]].to_numpy()
    turned = np.abs(np.diff(np.unwrap(np.arctan2(axis[:, 1], axis[:, 0])))).sum()
    assert turned > 4 * math.pi
    bonds = result.bonds
    assert bonds.fs_N.max() > 0 and bonds.bend_N_m.max() > 0 and bonds.twist_N_m.abs().max() > 0
    energy = result.energy
    total = energy.kinetic_J + energy.rotational_J + energy.elastic_J
    measured("energy after 3 turns (J)", total.iloc[-1], total.iloc[0])
    assert np.abs(total / total.iloc[0] - 1).max() < 2e-3  # velocity Verlet at ω_max dt = 0.2
    mass = sphere_mass(RADIUS, DENSITY)
    x = p[["x_m", "y_m", "z_m"]].to_numpy()
    v = p[["vx_m_s", "vy_m_s", "vz_m_s"]].to_numpy()
    w = p[["wx_rad_s", "wy_rad_s", "wz_rad_s"]].to_numpy()
    momentum = mass * np.cross(x, v) + 0.4 * mass * RADIUS**2 * w
    per_step = momentum.reshape(-1, 2, 3).sum(axis=1)
    assert np.abs(per_step - per_step[0]).max() < 1e-9 * np.linalg.norm(per_step[0])


def test_a_broken_bond_stays_broken_and_its_pair_becomes_a_frictional_contact():
    """Two overlapping bonded spheres twisted apart: the bond fails in shear (torsion); from then
    on the pair is an ordinary contact (their overlap pushes them apart)."""
    distance = 1.98 * RADIUS
    model = dem.Model(
        spheres=dem.Spheres(
            position_m=[[0, 0, 0], [distance, 0, 0]],
            radius_m=RADIUS,
            density_kg_m3=DENSITY,
            angular_velocity_rad_s=[[-5.0, 0, 0], [5.0, 0, 0]],
        ),
        materials=(dem.Material(youngs_modulus_Pa=YOUNGS, poisson_ratio=POISSON),),
        bonds=dem.Bonds(
            i=[0],
            j=[1],
            youngs_modulus_Pa=YOUNGS,
            poisson_ratio=POISSON,
            radius_m=RADIUS,
            tensile_strength_Pa=math.inf,
            shear_strength_Pa=2.0e3,
        ),
        contact=dem.ContactLaw(friction=0.5),
        gravity_m_s2=(0, 0, 0),
    )
    result = dem.run(model, 0.5 * dem.critical_time_step(model).dt_crit_s, 0.02)
    bonds, contacts = result.bonds, result.contacts
    t_break = bonds[~bonds.intact].t_s.min()
    assert bonds[bonds.t_s >= t_break].intact.sum() == 0
    assert contacts[contacts.t_s < t_break].empty
    after = contacts[contacts.t_s >= t_break]
    assert (
        not after.empty and (after.i == 1).all() and (after.j == 2).all() and after.fn_N.max() > 0
    )
    assert bonds[bonds.t_s == bonds.t_s[bonds.t_s < t_break].max()].tau_Pa.iloc[0] < 2.0e3
