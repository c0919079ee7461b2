"""The critical time step of a scenario: own_solver's (docs/contracts.md "dt_s"), the one
implementation.

The scenario is translated into an own_solver model (:func:`workbench.scenario.to_model`) and
:func:`own_solver.timestep.critical_time_step` bounds every mode — normal, tangential–rotational
with the rolling spring and bond shear/bending, twisting — with the damping each mode has
(dt < 2(√(1+ζ²) − ζ)/ω). The Rayleigh time is reported beside it.
"""

from __future__ import annotations

from own_solver.timestep import TimeStepEstimate
from own_solver.timestep import critical_time_step as _solver_critical_time_step

from .errors import InputError
from .scenario import Scenario, to_model

__all__ = ["TimeStepEstimate", "check_time_step", "critical_time_step"]


def critical_time_step(scenario: Scenario) -> TimeStepEstimate:
    """own_solver's dt_crit for this scenario at the overlap the case expects."""
    return _solver_critical_time_step(to_model(scenario), scenario.max_overlap_m,
                                      scenario.max_contacts)


def check_time_step(scenario: Scenario) -> TimeStepEstimate:
    """Refuse a time step above the critical one unless the scenario says ``force_dt``."""
    est = critical_time_step(scenario)
    if scenario.dt_s > est.dt_crit_s and not scenario.force_dt:
        raise InputError("dt_s", scenario.dt_s,
                         f"at most the critical time step dt_crit = {est.dt_crit_s:.6g} s "
                         f"(limited by the {est.limited_by})",
                         "set force_dt=true to run above it anyway")
    return est
