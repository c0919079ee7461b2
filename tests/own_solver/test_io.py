"""Serialisation: exact JSON round trip, Parquet tables, and the command line the workbench runs."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from own_solver_helpers import RIGID

import own_solver as dem
from own_solver.solver import BOND_COLUMNS, CONTACT_COLUMNS, ENERGY_COLUMNS, PARTICLE_COLUMNS

REPO = Path(__file__).resolve().parents[2]


def full_model():
    """Every part of a model, with awkward floats and infinities."""
    return dem.Model(
        spheres=dem.Spheres(
            position_m=[[0.1, 0.2, 0.3], [0.1 + 2 * 0.01, 0.2, 0.3 + 1e-17], [0.5, 0.5, 0.011]],
            velocity_m_s=[[1 / 3, 0, -0.7], [0, 0, 0], [0, 0, 0]],
            angular_velocity_rad_s=[[0, math.pi, 0], [0, 0, 0], [0, 0, 0]],
            radius_m=[0.01, 0.01, 0.0105],
            density_kg_m3=[2500.0, 2500.0, 7800.5],
            material=[0, 0, 2],
            fixed=[False, False, True],
            id=[7, 8, 9],
        ),
        materials=(
            dem.Material(youngs_modulus_Pa=7e10, poisson_ratio=0.28),
            RIGID,
            dem.Material(youngs_modulus_Pa=2.1e11, poisson_ratio=0.3),
        ),
        walls=(
            dem.Wall(point_m=(0, 0, 0), normal=(0, 0, 1), material=1),
            dem.Wall(point_m=(-1, 0, 0), normal=(1, 0.1, 0), material=0),
        ),
        contact=dem.ContactLaw(
            normal_model="hooke",
            normal_stiffness_N_m=1.2345678901234567e5,
            tangential_stiffness_N_m=1e5,
            restitution=0.35,
            friction=0.4,
            rolling_friction=0.01,
            tension_at_separation=True,
            damping_law="standard",
            tangential_damping=False,
        ),
        bonds=dem.Bonds(
            i=[0],
            j=[1],
            youngs_modulus_Pa=1e9,
            poisson_ratio=0.25,
            radius_m=0.005,
            tensile_strength_Pa=1e6,
            shear_strength_Pa=math.inf,
        ),
        capillary=dem.Capillary(volume_m3=1e-10, surface_tension_N_m=0.072, contact_angle_rad=0.1),
        loads=(
            dem.Load(sphere=1, direction=(0, 0, 1), times_s=(0, 0.1, 0.2), forces_N=(0, 1.5, 1.5)),
        ),
        gravity_m_s2=(0, 0, -9.81),
        global_damping=dem.GlobalDamping(local=0.1, viscous_1_s=0.5),
        density_scaling=10.0,
    )


def test_model_json_round_trip_is_exact():
    model = full_model()
    text = dem.io.model_to_json(model)
    again = dem.io.model_from_json(text)
    assert again == model
    assert dem.io.model_to_json(again) == text
    assert (
        again.spheres.position_m[1, 2] == 0.3 + 1e-17 and again.spheres.velocity_m_s[0, 0] == 1 / 3
    )


def test_model_json_is_strict_and_writes_infinity_as_a_string():
    data = json.loads(dem.io.model_to_json(full_model()))  # strict parse succeeds
    assert data["materials"][1]["youngs_modulus_Pa"] == "inf"
    assert data["bonds"]["shear_strength_Pa"] == ["inf"]
    assert "Infinity" not in dem.io.model_to_json(full_model())
    with pytest.raises(dem.ModelError, match="json"):
        dem.io.model_from_json('{"format": "own_solver.model", "x": Infinity}')


def test_model_json_errors_name_the_field():
    data = json.loads(dem.io.model_to_json(full_model()))
    data["spheres"]["radius_m"][1] = -0.01
    with pytest.raises(dem.ModelError, match=r"spheres\.radius_m\[1\]"):
        dem.io.model_from_dict(data)
    data = json.loads(dem.io.model_to_json(full_model()))
    data["contact"]["colour"] = "red"
    with pytest.raises(dem.ModelError, match=r"contact\.colour"):
        dem.io.model_from_dict(data)


def small_run():
    model = dem.Model(
        spheres=dem.Spheres(
            position_m=[[0, 0, 0.0101], [0.0, 0.0, 0.031]],
            velocity_m_s=[[0.1, 0, -0.5], [0, 0, -0.5]],
            radius_m=0.01,
            density_kg_m3=2500.0,
        ),
        materials=(dem.Material(youngs_modulus_Pa=1e7, poisson_ratio=0.3), RIGID),
        walls=(dem.Wall(point_m=(0, 0, 0), normal=(0, 0, 1), material=1),),
        bonds=dem.Bonds(
            i=[0],
            j=[1],
            youngs_modulus_Pa=1e6,
            poisson_ratio=0.3,
            radius_m=0.005,
            tensile_strength_Pa=math.inf,
            shear_strength_Pa=math.inf,
        ),
    )
    return model, 2e-5, 0.004


def test_tables_have_the_contract_columns_and_round_trip_through_parquet(tmp_path):
    model, dt, duration = small_run()
    result = dem.run(model, dt, duration, output_every=10)
    paths = dem.io.write_tables(result, tmp_path)
    assert sorted(p.name for p in paths.values()) == [
        "bonds.parquet",
        "contacts.parquet",
        "energy.parquet",
        "particles.parquet",
    ]
    tables = dem.io.read_tables(tmp_path)
    for name, columns in (
        ("particles", PARTICLE_COLUMNS),
        ("contacts", CONTACT_COLUMNS),
        ("bonds", BOND_COLUMNS),
        ("energy", ENERGY_COLUMNS),
    ):
        assert tuple(tables[name].columns) == columns
        pd.testing.assert_frame_equal(tables[name], getattr(result, name), check_exact=True)
        metadata = pq.read_schema(tmp_path / f"{name}.parquet").metadata
        assert metadata[b"own_solver.schema_version"] == b"1"
    # the design's fixed columns come first
    assert PARTICLE_COLUMNS == (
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
    assert CONTACT_COLUMNS[:6] == ("t_s", "i", "j", "overlap_m", "fn_N", "ft_N")
    assert BOND_COLUMNS[:4] == ("t_s", "i", "j", "intact")
    assert ENERGY_COLUMNS[:8] == (
        "t_s",
        "kinetic_J",
        "rotational_J",
        "potential_J",
        "elastic_J",
        "dissipated_J",
        "external_work_J",
        "balance_error_J",
    )
    assert tables["particles"].id.dtype == np.int64 and tables["bonds"].intact.dtype == bool


def run_cli(*args):
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run(
        [sys.executable, "-m", "own_solver", *map(str, args)],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
        check=False,
    )


def test_command_line_writes_the_four_parquet_tables_and_a_status(tmp_path):
    model, dt, duration = small_run()
    source = tmp_path / "model.json"
    source.write_text(dem.io.model_to_json(model))
    done = run_cli(
        source, tmp_path / "out", "--dt", dt, "--duration", duration, "--output-every", 10
    )
    assert done.returncode == 0, done.stderr
    for name in ("particles", "contacts", "bonds", "energy"):
        assert (tmp_path / "out" / f"{name}.parquet").stat().st_size > 0
    status = json.loads((tmp_path / "out" / "status.json").read_text())
    assert (
        status["status"] == "ok"
        and status["n_steps"] == round(duration / dt)
        and status["wall_s"] > 0
    )
    direct = dem.run(model, dt, duration, output_every=10)
    pd.testing.assert_frame_equal(
        pd.read_parquet(tmp_path / "out" / "particles.parquet"), direct.particles, check_exact=True
    )


def test_command_line_refuses_a_supercritical_step_with_exit_2_and_reports_a_blow_up_with_exit_3(
    tmp_path,
):
    model, _, _ = small_run()
    source = tmp_path / "model.json"
    source.write_text(dem.io.model_to_json(model))
    dt_crit = dem.critical_time_step(model).dt_crit_s
    refused = run_cli(source, tmp_path / "a", "--dt", 3 * dt_crit, "--duration", 100 * dt_crit)
    assert refused.returncode == 2 and "critical time step" in refused.stderr
    assert not (tmp_path / "a" / "particles.parquet").exists()
    blown = run_cli(
        source, tmp_path / "b", "--dt", 3 * dt_crit, "--duration", 1000 * dt_crit, "--force-dt"
    )
    assert blown.returncode == 3, blown.stderr
    assert json.loads((tmp_path / "b" / "status.json").read_text())["status"] == "unstable"
    assert (tmp_path / "b" / "particles.parquet").exists()


def test_command_line_names_the_field_of_bad_input(tmp_path):
    data = json.loads(dem.io.model_to_json(small_run()[0]))
    data["materials"][0]["poisson_ratio"] = 0.5
    source = tmp_path / "model.json"
    source.write_text(json.dumps(data))
    done = run_cli(source, tmp_path / "out", "--dt", 1e-5, "--duration", 1e-4)
    assert done.returncode == 2 and "poisson_ratio" in done.stderr
