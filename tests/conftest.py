"""Shared fixtures: run the workbench CLI as a user would, in a subprocess."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def run_cli(*args: str, cwd: Path | None = None, env: dict[str, str] | None = None,
            timeout: float = 600) -> subprocess.CompletedProcess:
    """``python -m workbench ARGS`` with this interpreter; returns the completed process."""
    full_env = dict(os.environ)
    full_env.pop("WORKBENCH_CONFIG", None)
    if env:
        full_env.update(env)
    return subprocess.run([sys.executable, "-m", "workbench", *args], cwd=cwd or ROOT,
                          env=full_env, capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL)


@pytest.fixture(scope="session")
def cli():
    """Run the workbench CLI in a subprocess: ``cli("run", "elastic_impact", ...)``."""
    return run_cli
