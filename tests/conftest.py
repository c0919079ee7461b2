"""Shared fixtures: run the workbench CLI as a user would, in a subprocess; ``measured``
figures, printed after the run (value, reference, error), so that a test run doubles as a
verification report."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def run_cli(*args: str, cwd: Path | None = None, env: dict[str, str] | None = None,
            timeout: float = 600) -> subprocess.CompletedProcess:
    """``python -m workbench ARGS`` with this interpreter; returns the completed process. Every
    summary.json a ``run`` or ``report`` writes is validated against the JSON Schema of the
    contract (comparisons/schema/summary.schema.json)."""
    full_env = dict(os.environ)
    full_env.pop("WORKBENCH_CONFIG", None)
    if env:
        full_env.update(env)
    started = time.time()
    proc = subprocess.run([sys.executable, "-m", "workbench", *args], cwd=cwd or ROOT,
                          env=full_env, capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL)
    written = _summary_written(args, Path(cwd or ROOT), started)
    if written is not None:
        from comparisons.schema import validate_summary

        validate_summary(written)
    return proc


def _summary_written(args, cwd: Path, since: float) -> Path | None:
    """The summary.json a run/report command wrote (not one it found and left), or None."""
    args = list(args)
    if not args or args[0] not in ("run", "report"):
        return None
    if args[0] == "run":
        folder = args[args.index("--out") + 1] if "--out" in args[:-1] else None
    else:
        folder = next((a for a in args[1:] if not a.startswith("-")), None)
    if folder is None:
        return None
    path = cwd / folder / "summary.json"
    return path if path.is_file() and path.stat().st_mtime >= since - 1.0 else None


@pytest.fixture(scope="session")
def cli():
    """Run the workbench CLI in a subprocess: ``cli("run", "elastic_impact", ...)``."""
    return run_cli


def pytest_collection_modifyitems(items):
    """The default-suite conformance module first and the pitfalls suite second: they are the
    longest single units of work (one suite run shared by a module's tests), so under ``make
    test``'s two pytest-xdist workers they start at once and the rest fills in beside them."""
    longest = ("tests/test_conformance.py", "tests/test_pitfalls.py")
    items.sort(key=lambda item: (longest.index(item.nodeid.split("::")[0])
                                 if item.nodeid.split("::")[0] in longest else len(longest)))


_FIGURES: dict[str, list[tuple[str, float, float]]] = {}


@pytest.fixture
def measured(request):
    """``measured(quantity, value, reference)`` records one figure for the summary (as a user
    property of the test's report, so it reaches the summary from a pytest-xdist worker too)."""

    def record(quantity: str, value: float, reference: float) -> None:
        request.node.user_properties.append(
            ("measured", (quantity, float(value), float(reference))))

    return record


def pytest_runtest_logreport(report):
    if report.when != "call":
        return
    for name, figure in report.user_properties:
        if name == "measured":
            _FIGURES.setdefault(report.nodeid.split("::")[-1], []).append(tuple(figure))


def pytest_terminal_summary(terminalreporter):
    if not _FIGURES:
        return
    terminalreporter.section("measured figures (value vs closed form or reference run)")
    for test, figures in _FIGURES.items():
        terminalreporter.write_line(test)
        for quantity, value, reference in figures:
            if reference != 0:
                error = f"rel {(value - reference) / reference:+.2e}"
            else:
                error = f"abs {value - reference:+.2e}"
            terminalreporter.write_line(
                f"    {quantity:34s} {value:15.8g} vs {reference:15.8g}  {error}"
            )
