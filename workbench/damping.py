"""What ``restitution`` and ``damping_law`` mean, as a damping ratio every engine can be given.

Linear spring–dashpot m x'' + c x' + k x = 0 with zeta = c / (2 sqrt(m k)) (physics.md §2.1):

* tension allowed: e = exp(-pi zeta / sqrt(1 - zeta^2)), so zeta(e) = -ln e / sqrt(pi^2 + ln^2 e)
  — the ``standard`` law used by LIGGGHTS, LAMMPS and the lecture.
* force clamped at zero: the sphere leaves when k x + c x' = 0, before the overlap closes, and
  rebounds faster: :func:`clamped_restitution` (Schwager & Pöschel 2007), closed form below,
  including the overdamped branch; e_clamped(zeta) -> e^-2 = 0.1353 at zeta = 1.
* ``clamp_corrected``: zeta*(e), the inverse of the clamped restitution, restores e exactly.

By the exact phase-plane equivalence of Hertz with delta^(1/4) damping and the linear dashpot
(physics.md §2.2), the same zeta in gamma_n = 2 sqrt(5/6) zeta sqrt(S_n m*) (tangent stiffness
S_n = 2 E* sqrt(R* delta)) gives the same restitution, clamped or not, at every impact speed.
"""

from __future__ import annotations

import math
from functools import lru_cache


def zeta_standard(restitution: float) -> float:
    """zeta(e) = -ln e / sqrt(pi^2 + ln^2 e); 0 at e = 1."""
    if not 0.0 < restitution <= 1.0:
        raise ValueError(f"restitution must be in (0, 1], got {restitution!r}")
    ln_e = math.log(restitution)
    return -ln_e / math.sqrt(math.pi**2 + ln_e**2)


def restitution_standard(zeta: float) -> float:
    """Inverse of :func:`zeta_standard`: e = exp(-pi zeta / sqrt(1 - zeta^2)), zeta < 1."""
    if not 0.0 <= zeta < 1.0:
        raise ValueError(f"an underdamped zeta in [0, 1) is needed, got {zeta!r}")
    return math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta * zeta))


def clamped_restitution(zeta: float) -> float:
    """Restitution of a linear dashpot whose force is clamped at zero (no attraction).

    With tau = omega_0 t and x(0) = 0, x'(0) = v0, the contact ends when omega_0 x + 2 zeta x' = 0;
    e = -x'(t_sep) / v0. Underdamped (s = sqrt(1 - zeta^2)): the phase at separation is
    phi = pi - atan2(2 zeta s, 1 - 2 zeta^2) and e = -exp(-zeta phi / s)(cos phi - zeta/s sin phi).
    Critical: tau = 2, e = exp(-2). Overdamped (s' = sqrt(zeta^2 - 1), lambda = -zeta ± s'):
    exp(2 s' tau) = (1 + 2 zeta lambda_-) / (1 + 2 zeta lambda_+).
    """
    if zeta < 0.0:
        raise ValueError(f"zeta must be >= 0, got {zeta!r}")
    if zeta == 0.0:
        return 1.0
    if zeta < 1.0:
        s = math.sqrt(1.0 - zeta * zeta)
        phi = math.pi - math.atan2(2.0 * zeta * s, 1.0 - 2.0 * zeta * zeta)
        return -math.exp(-zeta * phi / s) * (math.cos(phi) - zeta / s * math.sin(phi))
    if zeta == 1.0:
        return math.exp(-2.0)
    sp = math.sqrt(zeta * zeta - 1.0)
    lam_p, lam_m = -zeta + sp, -zeta - sp
    tau = math.log((1.0 + 2.0 * zeta * lam_m) / (1.0 + 2.0 * zeta * lam_p)) / (2.0 * sp)
    # x'(tau)/v0 = (lam_p e^{lam_p tau} - lam_m e^{lam_m tau}) / (2 s')
    return -(lam_p * math.exp(lam_p * tau) - lam_m * math.exp(lam_m * tau)) / (2.0 * sp)


@lru_cache(maxsize=1024)
def zeta_clamp_corrected(restitution: float) -> float:
    """zeta* with clamped_restitution(zeta*) = e exactly (to 1e-15); 0 at e = 1."""
    if not 0.0 < restitution <= 1.0:
        raise ValueError(f"restitution must be in (0, 1], got {restitution!r}")
    if restitution == 1.0:
        return 0.0
    from scipy.optimize import brentq  # lazy: keeps `workbench cases` start-up fast

    hi = 1.0
    while clamped_restitution(hi) > restitution:
        hi *= 2.0
        if hi > 1e12:
            raise ValueError(f"no clamped damping ratio gives e = {restitution!r}")
    return brentq(lambda z: clamped_restitution(z) - restitution, 0.0, hi, xtol=1e-15,
                  rtol=8.9e-16, maxiter=500)


def damping_ratio(restitution: float, damping_law: str) -> float:
    """The damping ratio zeta that ``damping_law`` assigns to ``restitution``."""
    if damping_law == "standard":
        return zeta_standard(restitution)
    if damping_law == "clamp_corrected":
        return zeta_clamp_corrected(restitution)
    raise ValueError(f"unknown damping_law {damping_law!r}")


def expected_restitution(restitution: float, damping_law: str,
                         tension_at_separation: bool) -> float:
    """The coefficient of restitution a correct engine produces with these settings."""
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
    """Thornton et al. (2013) App. B polynomial fit of the clamped-Hertz damping (YADE ``en=``).

    Kept for comparison only: it is a fit, not the exact inverse (e = 1 gives 0.985).
    """
    h = (-6.918798, -16.41105, 146.8049, -796.4559, 2928.711, -7206.864, 11494.29,
         -11342.18, 6276.757, -1489.915)
    e = restitution
    alpha = 0.0
    for coeff in reversed(h):
        alpha = e * (coeff + alpha)
    return math.sqrt(1.0 / (1.0 - (1.0 + e) ** 2 * math.exp(alpha)) - 1.0)
