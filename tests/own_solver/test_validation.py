"""Bad input fails when the model is built, naming the field, the value and the allowed range."""

import math

import numpy as np
import pytest
from own_solver_helpers import RIGID

import own_solver as dem

MATERIAL = dem.Material(youngs_modulus_Pa=1e7, poisson_ratio=0.3)


def spheres(**overrides):
    arguments = {
        "position_m": [[0, 0, 0.02], [0.03, 0, 0.02]],
        "radius_m": 0.01,
        "density_kg_m3": 2500.0,
    }
    arguments.update(overrides)
    return dem.Spheres(**arguments)


@pytest.mark.parametrize(
    ("build", "field", "allowed"),
    [
        (lambda: spheres(radius_m=[0.01, -0.002]), r"spheres\.radius_m\[1\] = -0\.002", "> 0"),
        (lambda: spheres(radius_m=0.0), r"spheres\.radius_m\[0\] = 0\.0", "> 0"),
        (lambda: spheres(density_kg_m3=math.nan), r"spheres\.density_kg_m3\[0\]", "finite"),
        (
            lambda: spheres(
                position_m=[[0, 0, 0]] * 2, velocity_m_s=[[0, 0, 1]], fixed=[True, False]
            ),
            r"spheres\.velocity_m_s",
            "shape",
        ),
        (
            lambda: spheres(velocity_m_s=[[0, 0, 1], [0, 0, 0]], fixed=[True, False]),
            r"spheres\.velocity_m_s\[0\]",
            "fixed sphere never moves",
        ),
        (lambda: spheres(id=[1, 1]), r"spheres\.id", "unique"),
        (
            lambda: dem.Material(youngs_modulus_Pa=1e7, poisson_ratio=0.5),
            r"poisson_ratio = 0\.5",
            "< 0.5",
        ),
        (
            lambda: dem.Material(youngs_modulus_Pa=1e7, poisson_ratio=0.7),
            r"poisson_ratio = 0\.7",
            "< 0.5",
        ),
        (
            lambda: dem.Material(youngs_modulus_Pa=-1.0, poisson_ratio=0.3),
            r"youngs_modulus_Pa = -1\.0",
            "> 0",
        ),
        (lambda: dem.ContactLaw(restitution=0.0), r"contact\.restitution = 0\.0", "0 < e <= 1"),
        (lambda: dem.ContactLaw(restitution=1.2), r"contact\.restitution = 1\.2", "0 < e <= 1"),
        (lambda: dem.ContactLaw(restitution=-0.5), r"contact\.restitution", "0 < e <= 1"),
        (
            lambda: dem.ContactLaw(damping_law="clamp_corrected", tension_at_separation=True),
            r"contact\.damping_law",
            "tension_at_separation=false",
        ),
        (lambda: dem.ContactLaw(damping_law="magic"), r"contact\.damping_law = 'magic'", "one of"),
        (
            lambda: dem.ContactLaw(normal_model="hooke"),
            r"contact\.normal_stiffness_N_m",
            "required",
        ),
        (
            lambda: dem.ContactLaw(normal_model="hertz", normal_stiffness_N_m=1e4),
            r"contact\.normal_stiffness_N_m",
            "only used",
        ),
        (lambda: dem.ContactLaw(friction=-0.1), r"contact\.friction", ">= 0"),
        (
            lambda: dem.ContactLaw(tension_at_separation="no", damping_law="standard"),
            r"contact\.tension_at_separation",
            "True or False",
        ),
        (lambda: dem.GlobalDamping(local=1.0), r"global_damping\.local = 1\.0", "0 <= α < 1"),
        (
            lambda: dem.Capillary(volume_m3=0.0, surface_tension_N_m=0.07),
            r"capillary\.volume_m3",
            "> 0",
        ),
        (
            lambda: dem.Load(sphere=0, direction=(0, 0, 0), times_s=(0,), forces_N=(1,)),
            r"load\.direction",
            "non-zero",
        ),
        (
            lambda: dem.Load(sphere=0, direction=(0, 0, 1), times_s=(0, 0), forces_N=(1, 2)),
            r"load\.times_s",
            "strictly increasing",
        ),
        (lambda: dem.Wall(point_m=(0, 0, 0), normal=(0, 0, 0)), r"wall\.normal", "non-zero"),
        (
            lambda: dem.Bonds(
                i=[0],
                j=[0],
                youngs_modulus_Pa=1e7,
                poisson_ratio=0.3,
                radius_m=0.01,
                tensile_strength_Pa=1.0,
                shear_strength_Pa=1.0,
            ),
            r"bonds\.j",
            "i != j",
        ),
        (
            lambda: dem.Bonds(
                i=[0],
                j=[1],
                youngs_modulus_Pa=1e7,
                poisson_ratio=0.3,
                radius_m=0.01,
                tensile_strength_Pa=0.0,
                shear_strength_Pa=1.0,
            ),
            r"bonds\.tensile_strength_Pa\[0\]",
            "> 0",
        ),
    ],
)
def test_bad_input_names_the_field_value_and_range(build, field, allowed):
    with pytest.raises(dem.ModelError, match=field) as error:
        build()
    assert allowed in str(error.value)
    assert isinstance(error.value, ValueError)


@pytest.mark.parametrize(
    ("build", "field"),
    [
        (
            lambda: dem.Model(spheres=spheres(material=np.array([0, 3])), materials=(MATERIAL,)),
            r"spheres\.material\[1\]",
        ),
        (
            lambda: dem.Model(spheres=spheres(), materials=(RIGID,)),
            r"materials\[0\]\.youngs_modulus_Pa",
        ),
        (
            lambda: dem.Model(
                spheres=spheres(),
                materials=(MATERIAL,),
                walls=(dem.Wall(point_m=(0, 0, 0.025), normal=(0, 0, 1)),),
            ),
            r"spheres\.position_m\[0\]",
        ),
        (
            lambda: dem.Model(
                spheres=spheres(),
                materials=(MATERIAL,),
                walls=(dem.Wall(point_m=(0, 0, 0), normal=(0, 0, 1), material=2),),
            ),
            r"walls\[0\]\.material",
        ),
        (
            lambda: dem.Model(
                spheres=spheres(),
                materials=(MATERIAL,),
                loads=(dem.Load(sphere=5, direction=(1, 0, 0), times_s=(0,), forces_N=(1,)),),
            ),
            r"loads\[0\]\.sphere",
        ),
        (
            lambda: dem.Model(spheres=spheres(), materials=(MATERIAL,), density_scaling=0.0),
            r"density_scaling",
        ),
        (
            lambda: dem.Model(
                spheres=spheres(),
                materials=(MATERIAL,),
                bonds=dem.Bonds(
                    i=[0],
                    j=[4],
                    youngs_modulus_Pa=1e7,
                    poisson_ratio=0.3,
                    radius_m=0.01,
                    tensile_strength_Pa=1.0,
                    shear_strength_Pa=1.0,
                ),
            ),
            r"bonds\.j\[0\]",
        ),
    ],
)
def test_inconsistent_models_name_the_field(build, field):
    with pytest.raises(dem.ModelError, match=field):
        build()


def test_run_arguments_are_checked():
    model = dem.Model(spheres=spheres(), materials=(MATERIAL,))
    for arguments, field in (
        ({"dt_s": -1.0, "duration_s": 1.0}, "dt_s"),
        ({"dt_s": 1e-5, "duration_s": -1.0}, "duration_s"),
        ({"dt_s": 1e-5, "duration_s": 1e-4, "output_every": 0}, "output_every"),
    ):
        with pytest.raises(dem.ModelError, match=field):
            dem.run(model, **arguments)


def test_models_are_frozen():
    model = dem.Model(spheres=spheres(), materials=(MATERIAL,))
    with pytest.raises(AttributeError):
        model.density_scaling = 2.0
    with pytest.raises(ValueError):
        model.spheres.radius_m[0] = 1.0
