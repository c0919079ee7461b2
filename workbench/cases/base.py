"""What a case is made of: parameters, observables, tolerances and references as data, and a
small :class:`Case` base that turns ``--set`` values into a validated parameter dict, a
Scenario, observables and Check rows.

A case module defines one subclass with its name, description, own parameters, case defaults
of the common parameters (docs/contracts.md), observables and tolerances, and implements
``_scenario`` (the geometry), ``time_scale`` (the contact time the default time step
resolves), ``default_duration``, ``observe`` and ``theory``.

``Tolerance`` and ``Reference`` are defined in :mod:`comparisons.checks` (comparisons/ must not
import workbench/) and re-exported here.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, Literal

from comparisons.checks import Check, Reference, Tolerance, error_check, make_check
from comparisons.declarations import (
    Curve,
    FigureDeclaration,
    Focus,
    Notes,
    SweepDeclaration,
    VariantDeclaration,
)
from own_solver import materials, strict_json
from own_solver.damping import damping_law_conflict, half_step_restitution_error
from own_solver.normal import hertz_tangent_stiffness, normal_spring

from .. import damping, timestep
from ..engines import ENGINE_NAMES
from ..errors import InputError
from ..scenario import (
    TANGENTIAL_HISTORY_CHOICES,
    TRANSLATIONS,
    ContactLaw,
    Material,
    Scenario,
    tangential_law_problem,
)
from ..trajectory import Trajectory
from . import theory as th
from .pitfall import Pitfall

__all__ = ["Parameter", "Observable", "Tolerance", "Reference", "Case", "common_parameters",
           "COMMON_PARAMETER_NAMES"]

Kind = Literal["float", "int", "bool", "choice"]


def _num(x: float) -> str:
    """A bound as text: inf, -inf, integers without a fraction, else repr."""
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return str(int(x)) if float(x).is_integer() else repr(float(x))


@dataclass(frozen=True)
class Parameter:
    """A case parameter: SI unit in the name, default, allowed range, one-line meaning.

    ``optional`` parameters may be ``None`` (written ``auto``): the case chooses (a time step,
    a duration, a load derived from the theory).
    """

    name: str
    default: Any
    unit: str
    meaning: str
    kind: Kind = "float"
    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = True  # with high = inf: False admits inf (the rigid wall)
    choices: tuple[str, ...] = ()
    optional: bool = False

    @property
    def range(self) -> str:
        """The allowed values as text, e.g. ``(0, 1]``, ``hertz|hooke``, ``true|false``."""
        if self.kind == "bool":
            text = "true|false"
        elif self.kind == "choice":
            text = "|".join(self.choices)
        else:
            lb = "(" if self.low_open or math.isinf(self.low) else "["
            rb = ")" if self.high_open else "]"
            text = f"{lb}{_num(self.low)}, {_num(self.high)}{rb}"
            if self.kind == "int":
                text = "integer in " + text
        return text + (" or auto" if self.optional else "")

    @property
    def _inf_allowed(self) -> bool:
        return self.kind == "float" and math.isinf(self.high) and not self.high_open

    def _error(self, value: Any, hint: str = "") -> InputError:
        what = {"float": "a number in ", "int": "", "bool": "", "choice": "one of "}[self.kind]
        return InputError(self.name, value, what + self.range, hint)

    def parse(self, raw: Any) -> Any:
        """The typed value of a ``--set`` string (or of a value already typed)."""
        if raw is None or isinstance(raw, str) and raw.strip().lower() in ("auto", "none"):
            if self.optional:
                return None
            raise self._error(raw)
        if self.kind == "bool":
            if isinstance(raw, bool):
                return raw
            if isinstance(raw, str) and raw.strip().lower() in ("true", "false"):
                return raw.strip().lower() == "true"
            raise self._error(raw, "booleans are written true or false")
        if self.kind == "choice":
            if isinstance(raw, str) and raw.strip() in self.choices:
                return raw.strip()
            close = difflib.get_close_matches(str(raw), self.choices, n=1)
            raise self._error(raw, f"did you mean {close[0]!r}?" if close else "")
        if isinstance(raw, bool):
            raise self._error(raw)
        if self.kind == "int":
            try:
                if isinstance(raw, str):
                    value = int(raw.strip())
                elif isinstance(raw, float) and raw.is_integer():
                    value = int(raw)
                elif isinstance(raw, int):
                    value = raw
                else:
                    raise ValueError(raw)
            except ValueError as exc:
                raise self._error(raw, "an integer") from exc
        else:
            try:
                value = float(raw.strip() if isinstance(raw, str) else raw)
            except (TypeError, ValueError) as exc:
                raise self._error(raw) from exc
            if math.isnan(value):
                raise self._error(raw)
        ok_low = value > self.low if self.low_open else value >= self.low
        ok_high = value < self.high if self.high_open else value <= self.high
        if math.isinf(value) and not (self._inf_allowed and value > 0):
            ok_high = ok_low = False
        if not (ok_low and ok_high):
            raise self._error(raw)
        return value

    def format(self, value: Any) -> str:
        """The value as written in a variant name: floats in repr, inf, true/false, auto."""
        if value is None:
            return "auto"
        if self.kind == "bool":
            return "true" if value else "false"
        if self.kind == "float":
            return "inf" if math.isinf(value) and value > 0 else repr(float(value))
        return str(value)

    def to_dict(self) -> dict[str, Any]:
        """The ``workbench cases --json`` entry (strict JSON: inf is the string "inf")."""
        return {"name": self.name, "default": strict_json.encode(self.default),
                "unit": self.unit, "range": self.range, "meaning": self.meaning}


@dataclass(frozen=True)
class Observable:
    name: str
    unit: str
    meaning: str

    def to_dict(self) -> dict[str, str]:
        return {"name": self.name, "unit": self.unit, "meaning": self.meaning}


#: Upper bounds of the physical parameters: far beyond any DEM material or geometry (diamond
#: has E = 1.2e12 Pa, osmium rho = 22 600 kg/m3), and small enough that no derived quantity
#: (a mass R^3 rho, a Hertz contact time) overflows a float.
PHYSICAL = {"length": 100.0, "density": 1e5, "modulus": 1e13, "stiffness": 1e15,
            "friction": 100.0, "acceleration": 1e5, "speed": 1e4, "force": 1e12}


def _p(name, default, unit, meaning, **kw) -> Parameter:
    return Parameter(name, default, unit, meaning, **kw)


def common_parameters(**defaults: Any) -> tuple[Parameter, ...]:
    """The parameters common to all cases (docs/contracts.md), with the case's defaults."""
    base = (
        _p("radius_m", 0.01, "m", "sphere radius", low=0.0, low_open=True, high=PHYSICAL["length"]),
        _p("density_kg_m3", 2500.0, "kg/m3", "sphere density", low=0.0, low_open=True,
           high=PHYSICAL["density"]),
        _p("youngs_modulus_Pa", 7e10, "Pa", "sphere Young's modulus", low=0.0, low_open=True,
           high=PHYSICAL["modulus"]),
        _p("poisson_ratio", 0.25, "1", "sphere Poisson's ratio", low=-1.0, high=0.5,
           low_open=True, high_open=True),
        _p("wall_youngs_modulus_Pa", math.inf, "Pa",
           "wall Young's modulus; inf is a rigid wall (E* = E/(1-nu^2))", low=0.0,
           low_open=True, high_open=False),
        _p("wall_poisson_ratio", 0.25, "1", "wall Poisson's ratio", low=-1.0, high=0.5,
           low_open=True, high_open=True),
        _p("normal_model", "hertz", "", "normal contact law: Hertz or linear (Hooke) spring",
           kind="choice", choices=("hertz", "hooke")),
        _p("normal_stiffness_N_m", None, "N/m", "linear normal stiffness k_n (hooke only; "
           "required there)", low=0.0, low_open=True, high=PHYSICAL["stiffness"], optional=True),
        _p("restitution", 1.0, "1", "coefficient of restitution e the damping is derived from",
           low=0.0, high=1.0, low_open=True, high_open=False),
        _p("friction", 0.0, "1", "Coulomb friction coefficient mu", low=0.0,
           high=PHYSICAL["friction"]),
        _p("rolling_friction", 0.0, "1", "rolling friction coefficient mu_r (torque "
           "mu_r R* F_n)", low=0.0, high=PHYSICAL["friction"]),
        _p("gravity_m_s2", 0.0, "m/s2", "magnitude of gravity (direction set by the case)",
           low=0.0, high=PHYSICAL["acceleration"]),
        _p("tension_at_separation", False, "", "let the damping force pull at the end of "
           "contact (false: the normal force is clamped at zero)", kind="bool"),
        _p("damping_law", "clamp_corrected", "", "how the damping follows from e: standard "
           "ln-e law, or the zeta* that makes a clamped contact rebound with exactly e",
           kind="choice", choices=("standard", "clamp_corrected")),
        _p("tangential_damping", True, "", "the tangential dashpot (same zeta as the normal "
           "one, with k_t) on or off", kind="bool"),
        _p("tangential_history", "native", "", "how the tangential spring remembers: the "
           "accumulated displacement or the force, each optionally rescaled on unloading "
           "(native: each engine's own)", kind="choice", choices=TANGENTIAL_HISTORY_CHOICES),
        _p("tangential_rule", "native", "", "whose Coulomb cap and frame update the tangential "
           "spring follows: own_solver's, or the engine it emulates (only own runs another "
           "engine's; native: each engine's own)", kind="choice",
           choices=("native", *ENGINE_NAMES)),
        _p("dt_s", None, "s", "time step (auto: the case's choice, >= 100 steps per contact)",
           low=0.0, low_open=True, optional=True),
        _p("dt_fraction", None, "1", "time step as a fraction of the critical step dt_crit",
           low=0.0, low_open=True, optional=True),
        _p("force_dt", False, "", "run even with a time step above dt_crit (expect an "
           "instability)", kind="bool"),
        _p("duration_s", None, "s", "simulated time (auto: the case's choice)", low=0.0,
           low_open=True, optional=True),
        _p("translation", "faithful", "", "faithful: each engine is given the input that means "
           "this scenario; naive: the input a user would write from that engine's manual for "
           "the same words (its default wall, damping mapping, clamping; the pitfalls suite)",
           kind="choice", choices=TRANSLATIONS),
    )
    unknown = set(defaults) - {p.name for p in base}
    if unknown:
        raise ValueError(f"not common parameters: {sorted(unknown)}")
    return tuple(replace(p, default=defaults[p.name]) if p.name in defaults else p
                 for p in base)


COMMON_PARAMETER_NAMES = tuple(p.name for p in common_parameters())

#: Why a naive run's theory checks are not pass/fail: the pitfalls table judges it instead.
NAIVE_REASON = ("naive translation (each engine's manual defaults): a pitfall demonstration, "
                "judged against the faithful variant in the report's pitfalls table")
#: A naive translation's run lasts this many times the case's default duration.
NAIVE_DURATION_FACTOR = 2.0
#: The default time step never exceeds this fraction of dt_crit.
MAX_DEFAULT_DT_FRACTION = 0.5
#: The default time step keeps the half-step dashpot's error in e below this (``default_dt``).
RESTITUTION_RESOLUTION = 1e-3
#: A sweep's theory curve samples the case's reference at this many parameter values.
SWEEP_POINTS = 25


def _label(name: str, unit: str) -> str:
    return f"{name} [{unit}]" if unit and unit != "1" else name


class Case:
    """A named benchmark. Subclasses set the class attributes and implement the hooks."""

    name: str = ""
    description: str = ""
    #: Where the case comes in the default suite and the report (lower first).
    order: float = 100.0
    #: Case defaults of the common parameters.
    common_defaults: Mapping[str, Any] = {}
    own_parameters: tuple[Parameter, ...] = ()
    observables: tuple[Observable, ...] = ()
    tolerances: Mapping[str, Tolerance] = {}
    #: observable -> why it can be missing from a run (the reason of a "not measured" fail).
    not_measured: Mapping[str, str] = {}
    #: Teaching variants (``--set`` overrides) the default suite may add to the default one.
    teaching_variants: tuple[Mapping[str, str], ...] = ()
    #: What the pitfalls suite runs: naive inputs beside faithful ones (:mod:`.pitfall`).
    pitfalls: tuple[Pitfall, ...] = ()
    #: The report's physics notes: what happens, and the formulas of the references.
    notes: Notes = Notes("")
    #: The default time step resolves ``time_scale(params)`` with this many steps.
    steps_per_contact: int = 200

    def __init__(self) -> None:
        self.parameters: tuple[Parameter, ...] = (common_parameters(**self.common_defaults)
                                                  + self.own_parameters)
        names = [p.name for p in self.parameters]
        if len(set(names)) != len(names):
            raise ValueError(f"{self.name}: duplicate parameter names")
        self._by_name = {p.name: p for p in self.parameters}

    def __repr__(self) -> str:
        return f"<case {self.name}>"

    # --- parameters ----------------------------------------------------------------------
    def parameter(self, name: str, value: Any = None) -> Parameter:
        """The parameter called ``name``; an unknown name (given with ``value``) lists the
        known ones with a did-you-mean."""
        try:
            return self._by_name[name]
        except KeyError:
            close = difflib.get_close_matches(name, list(self._by_name), n=3)
            hint = f"did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
            raise InputError(name, value, f"a parameter of case {self.name}: "
                             + ", ".join(self._by_name), hint) from None

    @property
    def defaults(self) -> dict[str, Any]:
        return {p.name: p.default for p in self.parameters}

    def resolve(self, overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """Every parameter with its typed value: the defaults, then ``overrides`` (strings
        from ``--set P=V`` or typed values), validated one by one and in combination."""
        params = self.defaults
        for key, raw in (overrides or {}).items():
            params[key] = self.parameter(key, raw).parse(raw)
        self._validate_common(params)
        self.validate(params)
        return params

    def _validate_common(self, p: dict[str, Any]) -> None:
        if p["normal_model"] == "hooke" and p["normal_stiffness_N_m"] is None:
            raise InputError("normal_stiffness_N_m", None, "a positive number in N/m "
                             "(normal_model=hooke needs it)")
        if p["normal_model"] == "hertz" and p["normal_stiffness_N_m"] is not None:
            raise InputError("normal_stiffness_N_m", p["normal_stiffness_N_m"],
                             "auto unless normal_model=hooke (Hertz derives its stiffness from "
                             "the moduli)", "set normal_model=hooke to use a linear spring")
        tangential_law_problem(p["tangential_rule"], p["tangential_history"], p["normal_model"])
        conflict = damping_law_conflict(p["damping_law"], p["tension_at_separation"])
        if conflict:
            raise InputError("tension_at_separation", True,
                             "false with damping_law=clamp_corrected", conflict)
        if p["dt_s"] is not None and p["dt_fraction"] is not None:
            raise InputError("dt_fraction", p["dt_fraction"],
                             f"auto when dt_s is given (dt_s={p['dt_s']!r}); give one of them")

    def validate(self, params: dict[str, Any]) -> None:
        """Case-specific checks of combinations; raise InputError naming the parameter."""

    def variant(self, params: Mapping[str, Any]) -> str:
        """``default``, or the parameters that differ from the defaults as ``name=value``,
        sorted by name, comma-joined, floats in repr (docs/contracts.md)."""
        params = self.resolve(params)
        diff = [f"{p.name}={p.format(params[p.name])}" for p in
                sorted(self.parameters, key=lambda q: q.name) if params[p.name] != p.default]
        return ",".join(diff) or "default"

    # --- scenario ------------------------------------------------------------------------
    def _scenario(self, params: dict[str, Any], dt_s: float, duration_s: float,
                  output_every: int) -> Scenario:
        raise NotImplementedError

    def time_scale(self, params: dict[str, Any]) -> float:
        """The contact time the default time step resolves with ``steps_per_contact`` steps."""
        raise NotImplementedError

    def impact_omega(self, params: dict[str, Any]) -> float | None:
        """The angular frequency of the damped impact the observables come from (Hertz: the
        tangent stiffness at the elastic δ_max, √(S_n/m*); Hooke: √(k_n/m*)), or None when the
        case measures no impact."""
        return None

    def default_dt(self, params: dict[str, Any], estimate: timestep.TimeStepEstimate) -> float:
        """``time_scale / steps_per_contact``, finer where the dashpot needs it, at most
        ``MAX_DEFAULT_DT_FRACTION`` of dt_crit.

        Every engine here evaluates the dashpot with the half-step velocity, which is first
        order in dt: e is off by about ζ² (ω dt)/2 |d ln e/dζ|
        (:func:`own_solver.damping.half_step_restitution_error`). For a measured impact the step
        keeps that estimate below ``RESTITUTION_RESOLUTION`` (a fifth of the restitution
        tolerance). Steps per contact that gives on a Hertz drop: 200 at e = 0.9, about 340
        at e = 0.5, 1 200 at e = 0.3, 6 400 at e = 0.1 and 14 000–16 000 at e = 0.05
        (clamp_corrected, or standard with tension). Measured on own_solver over those 15
        variants (three damping arms, e = 0.05…0.9): every error in e below 6.7e-4, 0.05–0.85
        of the estimate; with the former 200 (1 + 10 ζ²) steps e = 0.05 with tension was
        −0.65 % off, beyond the tolerance.
        """
        dt = self.time_scale(params) / self.steps_per_contact
        omega = self.impact_omega(params)
        if omega:
            per_omega_dt = half_step_restitution_error(
                damping_ratio(params), 1.0, clamped=not params["tension_at_separation"])
            if per_omega_dt > 0.0:
                dt = min(dt, RESTITUTION_RESOLUTION / (per_omega_dt * omega))
        return min(dt, MAX_DEFAULT_DT_FRACTION * estimate.dt_crit_s)

    def default_duration(self, params: dict[str, Any], dt_s: float) -> float:
        raise NotImplementedError

    def output_every(self, params: dict[str, Any], dt_s: float) -> int:
        return 1

    def time_step(self, params: Mapping[str, Any]) -> tuple[float, timestep.TimeStepEstimate,
                                                            str | None]:
        """(dt, critical-step estimate, the parameter that set dt or None for the default)."""
        params = self.resolve(params)
        provisional = self._scenario(params, 1.0, 1.0, 1)
        est = timestep.critical_time_step(provisional)
        if params["dt_s"] is not None:
            return params["dt_s"], est, "dt_s"
        if params["dt_fraction"] is not None:
            return params["dt_fraction"] * est.dt_crit_s, est, "dt_fraction"
        return self.default_dt(params, est), est, None

    def build(self, params: Mapping[str, Any]) -> Scenario:
        """The Scenario of these parameters; a time step above dt_crit is refused (naming the
        parameter that set it) unless ``force_dt=true``."""
        return self.plan(params)[0]

    def run_duration(self, params: Mapping[str, Any], dt_s: float) -> float:
        """``duration_s``, else the case's default — doubled for a naive translation, whose
        contact may last longer than the physics it misses (a wall of half the stiffness:
        1.32 × t_c) and must still end inside the run."""
        if params["duration_s"]:
            return params["duration_s"]
        factor = NAIVE_DURATION_FACTOR if params["translation"] == "naive" else 1.0
        return factor * self.default_duration(params, dt_s)

    def plan(self, params: Mapping[str, Any]) -> tuple[Scenario, timestep.TimeStepEstimate]:
        """:meth:`build` and the critical-step estimate it checked against (computed once)."""
        params = self.resolve(params)
        source = None
        try:
            dt, est, source = self.time_step(params)
            duration = self.run_duration(params, dt)
            scenario = self._scenario(params, dt, duration, self.output_every(params, dt))
        except InputError as exc:
            raise self._blame(exc, params, source) from exc
        except (ArithmeticError, ValueError, RuntimeError) as exc:
            # Values inside each parameter's range whose combination the case cannot compute
            # with (e.g. a 1e-310 Young's modulus: a contact time of zero): bad input naming
            # what was set, never a traceback. Every command builds through here.
            raise InputError(self._set_names(params), self.variant(params),
                             f"values case {self.name} can compute a scenario from",
                             f"{type(exc).__name__}: {exc}") from exc
        if dt > est.dt_crit_s and not params["force_dt"]:
            raise InputError(source or "dt_s", params[source] if source else dt,
                             f"at most the critical time step dt_crit = {est.dt_crit_s:.6g} s "
                             f"(limited by the {est.limited_by})",
                             "set force_dt=true to run above it anyway")
        return scenario, est

    def _set_names(self, params: Mapping[str, Any]) -> str:
        """The parameters set away from their defaults, comma-joined (for error messages)."""
        names = [p.name for p in self.parameters if params[p.name] != p.default]
        return ", ".join(names) or "(the defaults)"

    def _blame(self, exc: InputError, params: Mapping[str, Any], source: str | None
               ) -> InputError:
        """The error named after what the user set: a run with too many steps is the fault of
        ``duration_s`` when it was given, else of the time step's parameter, else of the
        parameters that set the time scale."""
        if exc.field == "n_steps":
            if params["duration_s"] is not None:
                return InputError("duration_s", params["duration_s"], exc.allowed, exc.hint)
            if source is not None:
                return InputError(source, params[source], exc.allowed, exc.hint)
            return InputError(self._set_names(params), self.variant(params), exc.allowed,
                              exc.hint or "the case's time step and duration follow from them")
        if exc.field == "dt_s" and source not in (None, "dt_s"):
            return InputError(source, params[source], exc.allowed, exc.hint)
        return exc

    def expected_status(self, params: Mapping[str, Any]) -> str:
        """``unstable`` for a teaching variant run above dt_crit with force_dt, else ``ok``."""
        dt, est, _ = self.time_step(params)
        return "unstable" if dt > est.dt_crit_s else "ok"

    # --- observables and references ------------------------------------------------------
    def observe(self, trajectory: Trajectory, scenario: Scenario,
                params: Mapping[str, Any]) -> dict[str, float]:
        raise NotImplementedError

    def theory(self, params: Mapping[str, Any]) -> dict[str, Reference]:
        raise NotImplementedError

    def extra_references(self, params: Mapping[str, Any]) -> list[tuple[str, Reference]]:
        """Second, informative references (``kind`` ``theory:<name>``) as (observable, ref)."""
        return []

    def tolerance_for(self, observable: str, params: Mapping[str, Any]) -> Tolerance:
        return self.tolerances[observable]

    def outside_theory(self, params: Mapping[str, Any]) -> str:
        """Why no observable of this variant is judged against its closed form ('' when they
        are): a naive translation, or a case's parameter its references do not cover."""
        return NAIVE_REASON if self.resolve(params)["translation"] == "naive" else ""

    def model_differences(self, params: Mapping[str, Any],
                          models: Mapping[str, Any]) -> Mapping[str, str]:
        """observable -> reason, for the observables an engine with these declared models
        (``Engine.models``: key -> ModelChoice) cannot reproduce against the reference."""
        return {}

    def checks(self, params: Mapping[str, Any], observables: Mapping[str, float | None],
               engine: str, variant: str | None = None,
               models: Mapping[str, Any] | None = None) -> list[Check]:
        """One Check row per observable against its reference (plus the extra references);
        ``models`` are the engine's declared models (:meth:`model_differences`)."""
        params = self.resolve(params)
        variant = variant or self.variant(params)
        refs = self.theory(params)
        diffs = dict(self.model_differences(params, models or {}))
        outside = self.outside_theory(params)
        if outside:
            diffs = {o.name: outside for o in self.observables}
        pairs = [(o.name, refs.get(o.name, Reference(math.nan, valid=False,
                                                     reason="no reference")))
                 for o in self.observables] + self.extra_references(params)
        rows = []
        for name, ref in pairs:
            tol = self.tolerance_for(name, params)
            common = dict(case=self.name, variant=variant, engine=engine, observable=name)
            if name not in observables:
                rows.append(error_check(**common, reason="observable not produced by the run's "
                                        "analysis", reference=ref, tolerance=tol))
                continue
            rows.append(make_check(**common, value=observables[name], reference=ref,
                                   tolerance=tol, not_comparable_reason=diffs.get(name, ""),
                                   not_measured_reason=self.not_measured.get(name, "")))
        return rows

    # --- what the reports draw (comparisons.declarations) ------------------------------------
    def teaching_sweeps(self) -> list[dict[str, str]]:
        """The classic sweeps the default suite runs (lists of ``--set`` overrides)."""
        return []

    def focus(self, scenario: Scenario, params: Mapping[str, Any]) -> Focus | None:
        """The sphere whose curves the figures and the curve checks follow
        (:func:`default_focus`; a case overrides it when it knows better)."""
        return default_focus(scenario)

    def theory_curves(self, params: Mapping[str, Any], scenario: Scenario,
                      focus: Focus | None) -> list[Curve]:
        """The theory curves of a variant's figures: by default the elastic normal law of the
        focus contact over the overlaps the case expects."""
        curve = elastic_law_curve(scenario, focus)
        return [curve] if curve is not None else []

    def sweep_curves(self, param: str, fixed: Mapping[str, Any], values: Sequence[Any]
                     ) -> list[SweepDeclaration]:
        """For each observable, axis labels and the theory curves across a sweep of ``param``
        over ``values`` (the other parameters ``fixed``): by default the case's own reference
        (:meth:`theory`) on ``SWEEP_POINTS`` values spanning the sweep, where ``param`` is a
        number; cases add the curves of alternative models."""
        parameter = self._by_name.get(param)
        numbers = sorted({float(v) for v in values if isinstance(v, int | float)
                          and not isinstance(v, bool) and math.isfinite(float(v))})
        curves: dict[str, list[Curve]] = {o.name: [] for o in self.observables}
        if parameter is not None and parameter.kind == "float" and len(numbers) >= 2:
            grid = [numbers[0] + (numbers[-1] - numbers[0]) * k / (SWEEP_POINTS - 1)
                    for k in range(SWEEP_POINTS)]
            ys: dict[str, list[float]] = {name: [] for name in curves}
            for x in grid:
                try:
                    refs = self.theory({**fixed, param: x})
                except (InputError, ArithmeticError, ValueError):
                    refs = {}
                for name in curves:
                    ref = refs.get(name)
                    ys[name].append(ref.value if ref is not None and ref.valid else math.nan)
            for name, y in ys.items():
                if any(math.isfinite(v) for v in y):
                    curves[name].append(Curve("sweep", "theory (the case's reference)", grid, y,
                                              "theory: the case's reference at each value"))
        units = {o.name: o.unit for o in self.observables}
        unit = parameter.unit if parameter is not None else ""
        return [SweepDeclaration(param, name, dict(fixed), _label(param, unit),
                                 _label(name, units[name]), tuple(found))
                for name, found in curves.items()]

    def pitfall_variants(self, pitfall: Pitfall) -> tuple[dict[str, Any], dict[str, Any]]:
        """The (faithful, naive) ``--set`` overrides of one of the case's pitfalls."""
        faithful = dict(pitfall.faithful)
        return faithful, {**faithful, **pitfall.naive(self.resolve(faithful))}

    def paper_figures(self, runs: Sequence[Mapping[str, Any]]) -> list[FigureDeclaration]:
        """Figures in a published paper's axes across the runs (summary rows of this case):
        every engine's points over the published curve. None by default."""
        return []

    def declare_variant(self, params: Mapping[str, Any], variant: str,
                        scenario: Scenario | None = None) -> VariantDeclaration:
        """Focus and theory curves of one variant (built from ``params`` unless its scenario is
        given), as data for the results."""
        scenario = scenario if scenario is not None else self.build(params)
        focus = self.focus(scenario, params)
        if focus is not None and self.resolve(params)["translation"] == "naive":
            focus = replace(focus, not_comparable=NAIVE_REASON)
        return VariantDeclaration(variant, focus,
                                  tuple(self.theory_curves(self.resolve(params), scenario, focus)))

    # --- descriptions --------------------------------------------------------------------
    def describe(self) -> dict[str, Any]:
        """The ``workbench cases --json`` entry."""
        return {"name": self.name, "description": self.description,
                "parameters": [p.to_dict() for p in self.parameters],
                "observables": [o.to_dict() for o in self.observables]}

    def explain(self, params: Mapping[str, Any]) -> dict[str, Any]:
        """Derived numbers for ``workbench explain``: time step, critical step, steps, theory."""
        params = self.resolve(params)
        dt, est, source = self.time_step(params)
        duration = self.run_duration(params, dt)
        refs = self.theory(params)
        return _json_safe({
            "case": self.name, "variant": self.variant(params),
            "dt_s": dt, "dt_source": source or "case default",
            "dt_crit_s": est.dt_crit_s, "dt_crit_limited_by": est.limited_by,
            "rayleigh_time_s": est.rayleigh_s, "time_scale_s": self.time_scale(params),
            "steps_per_time_scale": self.time_scale(params) / dt,
            "duration_s": duration, "n_steps": max(1, round(duration / dt)),
            "output_every": self.output_every(params, dt),
            "expected_status": "unstable" if dt > est.dt_crit_s else "ok",
            "references": {k: {"value": r.value, "kind": r.kind, "valid": r.valid,
                               "reason": r.reason} for k, r in refs.items()},
        })


def _json_safe(obj: Any) -> Any:
    """Strict JSON: NaN becomes None, infinities the strings "inf" / "-inf"."""
    return strict_json.encode(obj)


# --- helpers shared by the contact cases ------------------------------------------------------
def sphere_material(p: Mapping[str, Any]) -> Material:
    return Material("sphere", p["youngs_modulus_Pa"], p["poisson_ratio"])


def wall_material(p: Mapping[str, Any]) -> Material:
    return Material("wall", p["wall_youngs_modulus_Pa"], p["wall_poisson_ratio"])


def contact_law(p: Mapping[str, Any]) -> ContactLaw:
    return ContactLaw(normal_model=p["normal_model"], restitution=p["restitution"],
                      friction=p["friction"], rolling_friction=p["rolling_friction"],
                      tension_at_separation=p["tension_at_separation"],
                      damping_law=p["damping_law"],
                      normal_stiffness_N_m=p["normal_stiffness_N_m"],
                      tangential_damping=p["tangential_damping"],
                      tangential_history=p["tangential_history"],
                      tangential_rule=p["tangential_rule"])


def sphere_mass(p: Mapping[str, Any]) -> float:
    return float(materials.sphere_mass(p["radius_m"], p["density_kg_m3"]))


@dataclass(frozen=True)
class ContactConstants:
    """E*, G*, R*, m* of one contact (docs/theory.md#effective-properties-of-a-contact)."""

    e_star: float
    g_star: float
    r_star: float
    m_star: float


def contact_constants(p: Mapping[str, Any], geometry: str) -> ContactConstants:
    """``sphere_wall``: the sphere against the wall material; ``sphere_sphere``: two identical
    spheres (R* = R/2, m* = m/2), or the sphere and the partner a case gives
    (:func:`partner_sphere`: R* = R R_p/(R + R_p), m* = m m_p/(m + m_p))."""
    e, nu, r, m = p["youngs_modulus_Pa"], p["poisson_ratio"], p["radius_m"], sphere_mass(p)
    if geometry == "sphere_wall":
        ew, nuw = p["wall_youngs_modulus_Pa"], p["wall_poisson_ratio"]
        return ContactConstants(*th.contact_moduli(e, nu, ew, nuw), r, m)
    partner = partner_sphere(p)
    if partner is None:
        return ContactConstants(*th.contact_moduli(e, nu, e, nu), r / 2.0, m / 2.0)
    r_p, rho_p, e_p, nu_p = partner
    m_p = float(materials.sphere_mass(r_p, rho_p))
    m_star = m if p.get("partner_at_rest") else m * m_p / (m + m_p)  # a fixed partner: m* = m
    return ContactConstants(*th.contact_moduli(e, nu, e_p, nu_p), r * r_p / (r + r_p), m_star)


PARTNER_PARAMETERS = ("partner_radius_m", "partner_density_kg_m3", "partner_youngs_modulus_Pa",
                      "partner_poisson_ratio")


def partner_sphere(p: Mapping[str, Any]) -> tuple[float, float, float, float] | None:
    """(R_p, ρ_p, E_p, ν_p) of a case's partner sphere where one of them differs from the
    sphere's (the ``partner_*`` parameters, ``auto``: the sphere's) or it is held at rest
    (``partner_at_rest``), else None (an identical free partner)."""
    given = [p.get(k) for k in PARTNER_PARAMETERS]
    if all(v is None for v in given) and not p.get("partner_at_rest"):
        return None
    own = (p["radius_m"], p["density_kg_m3"], p["youngs_modulus_Pa"], p["poisson_ratio"])
    return tuple(float(o if v is None else v) for v, o in zip(given, own, strict=True))


def damping_ratio(p: Mapping[str, Any]) -> float:
    """ζ of these parameters (damping.damping_ratio)."""
    return damping.damping_ratio(p["restitution"], p["damping_law"])


def impact_numbers(p: Mapping[str, Any], geometry: str, speed_m_s: float,
                   gravity_m_s2: float = 0.0) -> th.ImpactNumbers:
    """The exact (damped) impact at relative normal speed ``speed_m_s``, with gravity
    ``gravity_m_s2`` pressing a sphere onto the wall (raises theory.NoRebound if it holds it)."""
    c = contact_constants(p, geometry)
    return th.damped_impact(p["normal_model"], damping_ratio(p),
                            not p["tension_at_separation"], m_star=c.m_star, v=speed_m_s,
                            e_star=c.e_star, r_star=c.r_star, k=p["normal_stiffness_N_m"],
                            gravity_m_s2=gravity_m_s2)


def impact_references(p: Mapping[str, Any], geometry: str, speed_m_s: float
                      ) -> dict[str, Reference]:
    """contact_time_s, max_overlap_m, max_normal_force_N and rebound_ratio of the impact, as
    measured at the overlap's zero crossings: the damped impact with the gravity of a
    ``sphere_wall`` drop included (two spheres' relative motion feels none); the rebound ratio
    in closed form without gravity. Not comparable when gravity holds the sphere on the wall."""
    g = p["gravity_m_s2"] if geometry == "sphere_wall" else 0.0
    names = ("contact_time_s", "max_overlap_m", "max_normal_force_N", "rebound_ratio")
    try:
        imp = impact_numbers(p, geometry, speed_m_s, g)
    except th.NoRebound as exc:
        return {k: Reference(math.nan, valid=False, reason=str(exc)) for k in names}
    rebound = expected_restitution(p) if g == 0.0 else imp.rebound_ratio
    return dict(zip(names, (Reference(imp.contact_time_s), Reference(imp.max_overlap_m),
                            Reference(imp.max_normal_force_N), Reference(rebound)), strict=True))


def impact_omega(p: Mapping[str, Any], geometry: str, speed_m_s: float) -> float:
    """√(S_n(δ_max)/m*) of an elastic Hertz impact at ``speed_m_s`` (√(k_n/m*) for Hooke)."""
    c = contact_constants(p, geometry)
    if p["normal_model"] == "hooke":
        return math.sqrt(p["normal_stiffness_N_m"] / c.m_star)
    d_max = th.hertz_impact(c.e_star, c.r_star, c.m_star, speed_m_s).max_overlap_m
    return math.sqrt(float(hertz_tangent_stiffness(c.e_star, c.r_star, d_max)) / c.m_star)


def expected_restitution(p: Mapping[str, Any]) -> float:
    return damping.expected_restitution(p["restitution"], p["damping_law"],
                                        p["tension_at_separation"])


# --- the curves of interest and the elastic law, for the reports --------------------------------
def _unit(vector) -> tuple[float, float, float]:
    norm = math.sqrt(sum(float(c) * float(c) for c in vector))
    return tuple(float(c) / norm for c in vector) if norm > 0 else (0.0, 0.0, 1.0)


def _dot(a, b) -> float:
    return sum(float(x) * float(y) for x, y in zip(a, b, strict=True))


def default_focus(scenario: Scenario) -> Focus | None:
    """The loaded sphere (the beam tip) when there are loads, else the first sphere that is not
    fixed; along the load direction when it is loaded, else the normal of the nearest wall or
    the line from the nearest unbonded sphere at t = 0 (whichever is closer), else against
    gravity. On a slope (gravity not along the wall normal) the velocity is followed down the
    slope. Cundall-damped (quasi-static) runs follow the displacement instead of the velocity."""
    if not scenario.spheres:
        return None
    loaded = {ld.sphere_id for ld in scenario.loads}
    sphere = next((s for s in scenario.spheres if s.id in loaded),
                  next((s for s in scenario.spheres if not s.fixed), scenario.spheres[0]))
    x0 = sphere.position_m
    loads = [ld for ld in scenario.loads if ld.sphere_id == sphere.id]
    wall = partner = None
    best = math.inf
    if not loads:
        for w in scenario.walls:
            gap = _dot([a - b for a, b in zip(x0, w.point_m, strict=True)],
                       _unit(w.normal)) - sphere.radius_m
            if gap < best:
                best, wall = gap, w
        bonded = {(b.i, b.j) for b in scenario.bonds} | {(b.j, b.i) for b in scenario.bonds}
        for p in scenario.spheres:
            if p.id == sphere.id or (sphere.id, p.id) in bonded:
                continue
            gap = math.dist(x0, p.position_m) - sphere.radius_m - p.radius_m
            if gap < best:
                best, wall, partner = gap, None, p
    gravity = scenario.gravity_m_s2
    g_norm = math.sqrt(_dot(gravity, gravity))
    if wall is not None:
        n = _unit(wall.normal)
    elif partner is not None:
        n = _unit([a - b for a, b in zip(x0, partner.position_m, strict=True)])
    elif loads:
        n = _unit(loads[0].direction)
    elif g_norm > 0:
        n = _unit([-g for g in gravity])
    else:
        n = (0.0, 0.0, 1.0)
    v_dir = n
    if wall is not None and g_norm > 0:
        along = _dot(gravity, n)
        tangential = [g - along * c for g, c in zip(gravity, n, strict=True)]
        if math.sqrt(_dot(tangential, tangential)) > 1e-9 * g_norm:
            v_dir = _unit(tangential)
    return Focus(sphere.id, n, v_dir, wall_id=None if wall is None else wall.id,
                 partner_id=None if partner is None else partner.id,
                 quantity="displacement" if scenario.local_damping > 0.0 else "velocity")


def focus_contact(scenario: Scenario, focus: Focus | None):
    """(E*, R*) of the focus sphere's contact with its wall or partner, or None."""
    if focus is None or (focus.wall_id is None and focus.partner_id is None):
        return None
    sphere = scenario.sphere(focus.sphere_id)
    mine = scenario.material(sphere.material)
    if focus.wall_id is not None:
        other_material = next(w.material for w in scenario.walls if w.id == focus.wall_id)
        other, r_star = scenario.material(other_material), sphere.radius_m
    else:
        partner = scenario.sphere(focus.partner_id)
        other = scenario.material(partner.material)
        r_star = float(materials.effective_radius(1.0 / sphere.radius_m, 1.0 / partner.radius_m))
    e_star, _ = materials.contact_moduli(mine.youngs_modulus_Pa, mine.poisson_ratio,
                                         other.youngs_modulus_Pa, other.poisson_ratio)
    return e_star, r_star


def elastic_law_curve(scenario: Scenario, focus: Focus | None, n: int = 200) -> Curve | None:
    """F_el(δ) of the focus contact (own_solver.normal.normal_spring) over 0 ≤ δ ≤ 1.05 δ_max,
    δ_max the largest overlap the case expects."""
    contact = focus_contact(scenario, focus)
    if contact is None or not scenario.max_overlap_m:
        return None
    e_star, r_star = contact
    law = scenario.contact
    hooke = law.normal_model == "hooke"
    overlap = [1.05 * scenario.max_overlap_m * k / (n - 1) for k in range(n)]
    k_n = law.normal_stiffness_N_m if hooke else math.nan
    force = [float(normal_spring(hooke, k_n, e_star, r_star, d)[0]) for d in overlap]
    formula = (f"Hooke F = k_n δ, k_n = {k_n:.4g} N/m" if hooke else
               f"Hertz F = 4/3 E* √R* δ^3/2, E* = {e_star:.4g} Pa, R* = {r_star:.4g} m")
    return Curve("force-overlap", "theory (elastic)", overlap, force, f"theory: {formula}")
