"""What ``restitution`` and ``damping_law`` mean, as a damping ratio every engine can be given.

The formulas live in one place, :mod:`own_solver.damping` (the reference solver's own contact
physics, with derivations): zeta(e) = -ln e / sqrt(pi^2 + ln^2 e) for the ``standard`` law, the
exact clamped restitution e_clamped(zeta) of a linear dashpot whose force cannot pull, and its
inverse zeta*(e) for ``clamp_corrected``. By the exact equivalence of Hertz with delta^(1/4)
damping and the linear dashpot (docs/theory.md#hertz-with-the-tangent-stiffness-dashpot) the same
zeta in
gamma_n = 2 sqrt(5/6) zeta sqrt(S_n m*) gives the same restitution at every impact speed.

This module states them in the workbench's terms: which zeta a scenario means, which e a correct
engine produces, and which e to hand an engine that derives its damping by the standard law.
"""

from __future__ import annotations

from own_solver import damping as _solver


def zeta_standard(restitution: float) -> float:
    """zeta(e) = -ln e / sqrt(pi^2 + ln^2 e); 0 at e = 1."""
    if not 0.0 < restitution <= 1.0:
        raise ValueError(f"restitution must be in (0, 1], got {restitution!r}")
    return float(_solver.zeta_from_restitution(restitution))


def restitution_standard(zeta: float) -> float:
    """Inverse of :func:`zeta_standard`: e = exp(-pi zeta / sqrt(1 - zeta^2)), zeta < 1."""
    if not 0.0 <= zeta < 1.0:
        raise ValueError(f"an underdamped zeta in [0, 1) is needed, got {zeta!r}")
    return float(_solver.restitution_from_zeta(zeta))


def clamped_restitution(zeta: float) -> float:
    """Restitution of a linear dashpot whose force is clamped at zero (no attraction):
    e = exp(-zeta omega_0 t_sep); 0.5503 for zeta(0.5), exp(-2) = 0.1353 at zeta = 1."""
    if zeta < 0.0:
        raise ValueError(f"zeta must be >= 0, got {zeta!r}")
    return float(_solver.clamped_restitution(zeta))


def zeta_clamp_corrected(restitution: float) -> float:
    """zeta* with clamped_restitution(zeta*) = e to machine precision; 0 at e = 1."""
    return float(_solver.zeta_clamp_corrected(restitution))


def damping_ratio(restitution: float, damping_law: str) -> float:
    """The damping ratio zeta that ``damping_law`` assigns to ``restitution``."""
    return _solver.damping_ratio(restitution, damping_law)


def expected_restitution(restitution: float, damping_law: str,
                         tension_at_separation: bool) -> float:
    """The coefficient of restitution a correct engine produces with these settings: e itself
    for clamp_corrected (its definition), e_clamped(zeta(e)) for a clamped standard law."""
    if damping_law == "clamp_corrected" and not tension_at_separation:
        return float(restitution)
    zeta = damping_ratio(restitution, damping_law)
    if tension_at_separation:
        return restitution_standard(zeta) if zeta < 1.0 else float("nan")
    return clamped_restitution(zeta)


def engine_restitution(zeta: float) -> float | None:
    """The e to give an engine that derives its damping from e by the standard law so that it
    uses damping ratio ``zeta``; None when zeta >= 1 (no e expresses an overdamped contact)."""
    if zeta >= 1.0:
        return None
    return restitution_standard(zeta)


def thornton_gamma(restitution: float) -> float:
    """Thornton et al. (2013) polynomial fit of the clamped-Hertz damping (YADE ``en=``); a fit,
    not the exact inverse (e = 1 gives 0.985), kept for comparison."""
    return float(_solver.thornton_gamma(restitution))
