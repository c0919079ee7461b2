"""Collects the figures the own_solver tests measure and prints them after the run
(value, closed form, error), so that a test run doubles as a verification report."""

from __future__ import annotations

import pytest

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
    terminalreporter.section("own_solver: measured figures (value vs closed form)")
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
