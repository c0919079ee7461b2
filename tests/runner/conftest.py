"""Fixtures for the runner tests: a TOML profile that makes a fake engine executable stand in
for LAMMPS (it answers the version probe with the real ``lmp -h`` and misbehaves as its
environment says)."""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import pytest

_spec = importlib.util.spec_from_file_location(
    "workbench_fakecfg", Path(__file__).resolve().parents[1] / "faults" / "fakes" / "fakecfg.py")
fakecfg = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fakecfg)


@pytest.fixture(scope="session")
def fake():
    """The fake-engine helpers; skips when the real LAMMPS is missing (the fake wraps it)."""
    if fakecfg.real_lmp() is None:
        pytest.skip("the lammps wheel is not installed (pip install lammps==2025.7.22.4.0)")
    if not os.access(fakecfg.FAKE_LAMMPS, os.X_OK):
        pytest.fail(f"{fakecfg.FAKE_LAMMPS} must be executable")
    return fakecfg
