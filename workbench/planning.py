"""Planning: case variants resolved, built and checked against dt_crit once each, before any
engine runs (bad input fails here, exit 2), then paired with the engines."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from .cases import get_case
from .engines import Engine
from .errors import InputError
from .scenario import Scenario


@dataclass(frozen=True)
class RunSpec:
    """One case variant on one engine, fully resolved and validated."""

    case: str
    variant: str
    params: dict[str, Any]
    engine: str
    scenario: Scenario
    expect_unstable: bool = False


@dataclass(frozen=True)
class RunSettings:
    """Runner settings that can change a run's numbers; they are part of the run key."""

    mpi_ranks: int = 1

    def __post_init__(self) -> None:
        if not isinstance(self.mpi_ranks, int) or isinstance(self.mpi_ranks, bool) \
                or self.mpi_ranks < 1:
            raise InputError("--mpi-ranks", self.mpi_ranks, "an integer >= 1")


@dataclass(frozen=True)
class Variant:
    """One case variant, resolved, built and checked against dt_crit (no engine yet)."""

    case: str
    variant: str
    params: dict[str, Any]
    scenario: Scenario
    expect_unstable: bool


#: Planning many variants says how far it got every this many.
PLAN_PROGRESS_EVERY = 500


def plan_variants(case_names: Sequence[str], variants: Callable[[Any], list[dict[str, Any]]],
                  progress: Callable[[str], None] | None = None) -> list[Variant]:
    """Every variant of the cases, in the order requested, each built once; raises InputError
    on bad input, including two requested variants that are the same run (``0`` and ``-0``)."""
    out = []
    for name in case_names:
        case = get_case(name)
        requested = variants(case)
        seen: dict[str, dict[str, Any]] = {}
        for k, overrides in enumerate(requested):
            if progress and len(requested) > PLAN_PROGRESS_EVERY and k % PLAN_PROGRESS_EVERY == 0:
                progress(f"workbench: planning {case.name}: {k}/{len(requested)} variants")
            try:
                params = case.resolve(overrides)
                scenario, est = case.plan(params)
            except InputError:
                raise
            except (ArithmeticError, ValueError, RuntimeError) as exc:
                # a value inside a parameter's declared range that the case still cannot
                # compute with (an overflow): bad input naming what was set, not a traceback
                raise InputError(", ".join(sorted(overrides)) or "(defaults)",
                                 ", ".join(f"{k}={v}" for k, v in sorted(overrides.items())),
                                 f"values case {case.name} can compute a scenario from",
                                 f"{type(exc).__name__}: {exc}") from exc
            variant = case.variant(params)
            if variant in seen:
                raise InputError("--sweep/--set", f"{seen[variant]} and {overrides}",
                                 "distinct variants of a case",
                                 f"both are the variant {variant!r} of {case.name}")
            seen[variant] = overrides
            out.append(Variant(case.name, variant, params, scenario,
                               bool(scenario.force_dt and scenario.dt_s > est.dt_crit_s)))
    return out


def expand(variants: Sequence[Variant], engines: Sequence[Engine]) -> list[RunSpec]:
    """Every (variant, engine) pair, variants in order, engines in the order given."""
    return [RunSpec(v.case, v.variant, v.params, engine.name, v.scenario, v.expect_unstable)
            for v in variants for engine in engines]


def plan(case_names: Sequence[str], engines: Sequence[Engine],
         variants: Callable[[Any], list[dict[str, Any]]]) -> list[RunSpec]:
    """Every (variant, engine) pair, in the order requested; raises InputError on bad input."""
    return expand(plan_variants(case_names, variants), engines)


def mpi_capable(engine: Engine) -> bool:
    """The engine can run one scenario on several MPI ranks (its ``mpi`` flag)."""
    return bool(engine.mpi)
