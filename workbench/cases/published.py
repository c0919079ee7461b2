"""Published reference curves shipped with the workbench (``workbench/cases/data``), each with
its source and the tolerance that source uses.

Chung & Ooi (2011) (``data/chung_ooi_2011/README.md``), as digitised by Kratos: Test 4's
tangential restitution, rebound spin and rebound angle against the incident angle (the
``_ref`` curves, in the sign convention of the ``oblique_impact`` case: :func:`chung_ooi_test4`)
and every block of the figures of Tests 4, 5, 6 and 8 (:func:`published_blocks`, the file's own
signs).
"""

from __future__ import annotations

import importlib.resources
from dataclasses import dataclass

import numpy as np

#: Kratos's Test 4 tolerances on Σ|ref − DEM| / Σ|ref| (data/chung_ooi_2011/README.md)
TEST4_TOLERANCES = {"tangential_restitution": 0.016, "rebound_angular_velocity_rad_s": 0.022,
                    "rebound_angle_deg": 0.025}
#: points are paired with a run when their angles agree within this (deg), as in Kratos
TEST4_ANGLE_MATCH_DEG = 0.5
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


def normalised_l1_error(curve: PublishedCurve, x, y, match=TEST4_ANGLE_MATCH_DEG) -> float:
    """Σ|ref − y| / Σ|ref| over the curve's points that have a run within ``match`` of their x
    (Kratos's ComputeRelativeError); NaN if none has."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ref, got = [], []
    for xr, yr in zip(curve.x, curve.y, strict=True):
        near = np.flatnonzero(np.abs(x - xr) <= match)
        if near.size:
            ref.append(yr)
            got.append(y[near[np.argmin(np.abs(x[near] - xr))]])
    if not ref:
        return float("nan")
    ref_a = np.array(ref)
    return float(np.abs(ref_a - np.array(got)).sum() / np.abs(ref_a).sum())
