"""The three ways own_solver refuses or stops: bad input, a too-large time step, a blow-up."""

from __future__ import annotations


class ModelError(ValueError):
    """Bad input, found before anything runs.

    The message names the field, the value that was given and what is allowed, e.g.
    ``spheres.radius_m[3] = -0.001: must be finite and > 0``.
    """

    def __init__(self, field: str, value: object, allowed: str):
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {value!r}: {allowed}")


class TimeStepError(ValueError):
    """The requested time step exceeds the critical one (velocity Verlet would be unstable)."""

    def __init__(self, dt_s: float, dt_crit_s: float):
        self.dt_s = float(dt_s)
        self.dt_crit_s = float(dt_crit_s)
        super().__init__(
            f"dt_s = {self.dt_s:.6g} s exceeds the critical time step dt_crit = "
            f"{self.dt_crit_s:.6g} s (ratio {self.dt_s / self.dt_crit_s:.3g}); "
            "pass force_dt=True (command line: --force-dt) to run anyway"
        )


class InstabilityError(RuntimeError):
    """A run blew up: non-finite numbers or mechanical energy growing without a source.

    ``t_s`` is the time of the last state that was still finite and plausible, ``reason`` says
    what was detected, and ``result`` holds the tables up to the last output step before it
    (a :class:`own_solver.solver.Result` with ``status == "unstable"``).
    """

    def __init__(self, reason: str, t_s: float, result=None):
        self.reason = reason
        self.t_s = float(t_s)
        self.result = result
        super().__init__(
            f"run became unstable: {reason} (last sound state at t = {self.t_s:.6g} s)"
        )
