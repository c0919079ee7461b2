"""Fixtures: the synthetic results directory of :mod:`synthetic_results` (no engine runs)."""

from __future__ import annotations

import pytest
from synthetic_results import build_results


@pytest.fixture
def results(tmp_path):
    out = tmp_path / "results"
    return out, build_results(out)


@pytest.fixture
def disagreeing_results(tmp_path):
    out = tmp_path / "results"
    return out, build_results(out, disagree=True)
