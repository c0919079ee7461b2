"""Published reference curves shipped with the workbench (``workbench/cases/data``), each with
its source and the tolerance that source uses.

Chung & Ooi (2011) (``data/chung_ooi_2011/README.md``), as digitised by Kratos: Test 4's
tangential restitution, rebound spin and rebound angle against the incident angle (the
``_ref`` curves, in the sign convention of the ``oblique_impact`` case: :func:`chung_ooi_test4`)
and every block of the figures of Tests 4, 5, 6 and 8 (:func:`published_blocks`, the file's own
signs); which curve each figure is scored against, and with what pass mark
(``oblique_impact.paper_figures`` declares the scores; comparisons.published computes them).
"""

from __future__ import annotations

import importlib.resources
from dataclasses import dataclass

import numpy as np

from comparisons.pairwise import PUBLISHED_PREFIX

#: Chung & Ooi's materials (name, E Pa, ν, ρ kg/m³) by test, as the public re-implementations
#: of the paper give them (docs/theory.md: YADE Test1–4.py, LIGGGHTS-PFM chung/test01–08, Kratos)
CHUNG_OOI_MATERIALS = {
    1: (("glass", 4.8e10, 0.20, 2800.0), ("limestone", 2.0e10, 0.25, 2500.0)),
    2: (("aluminium alloy", 7.0e10, 0.30, 2699.0), ("magnesium alloy", 4.0e10, 0.35, 1800.0)),
    3: (("aluminium oxide", 3.8e11, 0.23, 4000.0), ("cast iron", 1.0e11, 0.25, 7000.0)),
    4: (("aluminium oxide", 3.8e11, 0.23, 4000.0), ("aluminium alloy", 7.0e10, 0.33, 2700.0)),
    5: (("steel", 2.08e11, 0.30, 7850.0), ("polyethylene", 1.0e9, 0.40, 1400.0)),
    6: (("aluminium alloy", 7.0e10, 0.33, 2700.0), ("nylon", 2.5e9, 0.40, 1000.0)),
    7: (("aluminium alloy", 7.0e10, 0.33, 2700.0), ("copper", 1.2e11, 0.35, 8900.0)),
    8: (("aluminium alloy", 7.0e10, 0.33, 2700.0), ("nylon", 2.5e9, 0.40, 1000.0)),
}
#: each test's geometry, contact and the kinematics it holds fixed (the case's parameters);
#: Test 8 holds the large sphere at rest where LIGGGHTS-PFM and PySPH make it 1000× denser
CHUNG_OOI_SETUPS = {
    1: {"geometry": "sphere_sphere", "radius_m": 0.01, "velocity_m_s": 10.0, "friction": 0.35},
    2: {"geometry": "sphere_wall", "radius_m": 0.1, "velocity_m_s": 0.2},
    3: {"radius_m": 0.0025, "velocity_m_s": 3.9, "gravity_m_s2": 0.0},
    4: {"geometry": "sphere_wall", "radius_m": 0.0025, "friction": 0.092, "restitution": 0.98,
        "angular_velocity_rad_s": 0.0},
    5: {"geometry": "sphere_wall", "radius_m": 1e-05, "friction": 0.3, "restitution": 1.0,
        "normal_velocity_m_s": 5.0, "angular_velocity_rad_s": 0.0},
    6: {"geometry": "sphere_wall", "radius_m": 0.1, "friction": 0.4, "restitution": 0.5,
        "normal_velocity_m_s": 0.2, "tangential_velocity_m_s": 0.0},
    7: {"geometry": "sphere_sphere", "radius_m": 0.1, "friction": 0.4, "restitution": 0.5,
        "normal_velocity_m_s": 0.2, "tangential_velocity_m_s": 0.0},
    8: {"geometry": "sphere_sphere", "radius_m": 0.1, "partner_radius_m": 0.5,
        "partner_at_rest": True, "friction": 0.4, "restitution": 0.5,
        "normal_velocity_m_s": 0.2, "tangential_velocity_m_s": 0.0},
}
#: what each test varies
TEST3_RESTITUTIONS = (0.2, 0.4, 0.6, 0.8, 1.0)
TEST4_SPEED_M_S = 3.9
TEST4_ANGLES_DEG = (5, 10, 15, 20, 25, 30, 35, 40, 50, 60, 70, 80, 85)
#: Test 5: ψ₁ = v_t/(μ v_n), the normalised incident angle
TEST5_PSI = (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 14.0)
#: Tests 6 and 8: X = 3.5 μ (1+e) v_n / (R ω₀) (sliding throughout for X < 1)
TEST6_X = (0.2, 0.5, 0.8, 1.0, 1.5, 2.0, 4.0, 8.0, 24.0)
#: Test 7: the spins ω₀ (rad/s) of the two spheres, opposite
TEST7_SPINS = (0.175, 0.5, 1.0, 2.0, 4.0, 8.0, 12.0, 16.0, 21.0)
#: the blocks of the digitised figures that belong to each (test, material index)
CHUNG_OOI_BLOCKS = {
    (4, 0): ("Oxide", "Al. oxide", "Experiment"), (4, 1): ("Alloy", "Al. alloy"),
    (5, 0): ("Steel", "FEM"), (5, 1): ("Polyethylene", "FEM"),
    (6, 0): ("Al. alloy",), (6, 1): ("Nylon",),
    (8, 0): ("Two spheres impact (case A)", "Two spheres impact (case B)",
             "Sphere vs rigid surface (Test 6)"),
}

#: Kratos's Test 4 tolerances on Σ|ref − DEM| / Σ|ref| (data/chung_ooi_2011/README.md)
TEST4_TOLERANCES = {"tangential_restitution": 0.016, "rebound_angular_velocity_rad_s": 0.022,
                    "rebound_angle_deg": 0.025}
#: points are paired with a run when their angles agree within this (deg), as in Kratos
TEST4_ANGLE_MATCH_DEG = 0.5
#: Kratos's pass mark on the same error for the sliding parts of Tests 5, 6 and 8 (and, in its
#: older nightly benchmark, for Test 4)
KRATOS_PASS_MARK = 0.10
#: the reference_kind of the check rows against these curves (comparisons.published)
CHUNG_OOI_KIND = f"{PUBLISHED_PREFIX}chung-ooi-2011"
#: the blocks the figures of Tests 5, 6 and 8 are scored against, per (test, material index):
#: (the sliding part's, the stick part's). Kratos scores the sliding parts, against the
#: material's curve; the stick part is scored as informative, against the finite-element
#: solution where the paper has one (Test 5)
CHUNG_OOI_SCORED_BLOCKS = {
    (5, 0): ("Steel", "FEM"), (5, 1): ("Polyethylene", "FEM"),
    (6, 0): ("Al. alloy", "Al. alloy"), (6, 1): ("Nylon", "Nylon"),
    (8, 0): ("Two spheres impact (case A)", "Two spheres impact (case A)"),
}
#: why the stick parts are informative (docs/theory.md#the-stick-regime-of-chung-and-ooi)
_SPIN_REVERSAL = ("no no-slip Mindlin rule gives the paper's reversal for X > 1 (its tangential "
                  "law and damping are not stated); Kratos scores the sliding part only")
CHUNG_OOI_STICK_REASONS = {
    5: "the paper's finite-element solution slips over part of the contact area "
       "(Mindlin–Deresiewicz micro-slip), which no engine here models; a no-slip spring with a "
       "Coulomb cap recoils differently at small ψ₁",
    6: _SPIN_REVERSAL,
    8: _SPIN_REVERSAL,
}
_TEST4_FILES = {"tangential_restitution": ("benchmark4_graph1_ref.dat", 1.0),
                # Kratos's axes give the file's ω′ the opposite sign of the case's
                "rebound_angular_velocity_rad_s": ("benchmark4_graph2_ref.dat", -1.0),
                "rebound_angle_deg": ("benchmark4_graph3_ref.dat", 1.0)}


@dataclass(frozen=True)
class PublishedCurve:
    """y(x) of a published figure: ``x`` and ``y`` arrays, the source and its tolerance."""

    observable: str
    x: np.ndarray
    y: np.ndarray
    source: str
    tolerance: float


def _data(name: str) -> str:
    return (importlib.resources.files("workbench.cases") / "data" / "chung_ooi_2011" / name
            ).read_text(encoding="utf-8")


def chung_ooi_test4() -> dict[str, PublishedCurve]:
    """The aluminium-oxide curves of Test 4 against the incident angle (deg), by observable."""
    out = {}
    for observable, (name, sign) in _TEST4_FILES.items():
        table = np.loadtxt(_data(name).splitlines())
        out[observable] = PublishedCurve(
            observable, table[:, 0], sign * table[:, 1],
            f"Chung & Ooi 2011, Test 4, digitised by Kratos ({name})",
            TEST4_TOLERANCES[observable])
    return out


def published_blocks(name: str) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The curves of one digitised figure file, by block name (``#Name`` headers; x, y
    comma-separated; blank lines between blocks)."""
    blocks: dict[str, list[tuple[float, float]]] = {}
    current = None
    for line in _data(name).splitlines():
        line = line.strip()
        if line.startswith("#"):
            current = line.lstrip("#").split("#")[0].strip()
            blocks[current] = []
        elif line and current is not None:
            x, y = (float(v) for v in line.replace(",", " ").split())
            blocks[current].append((x, y))
    return {k: (np.array([p[0] for p in v]), np.array([p[1] for p in v]))
            for k, v in blocks.items() if v}
