"""The equivalent quantities of one contact: what the scenario means, and what each engine's input
implies (``workbench explain``, docs/guide.md#reading-workbench-explain).

No engine is handed E*, R*, m* or ζ. Each is handed its own parameters (atom types and their
moduli, a wall fix's E and ν, a wall radius, a coefficient of restitution) and applies its own
documented rules to them (docs/engines.md). An adapter's ``contact_equivalents`` applies those
rules to its plan and says in one sentence per quantity how; :func:`scenario_equivalents` states
what the physics means. The two agree to rounding (``AGREEMENT_RTOL``) where the translation is
faithful; where they do not, the difference is what the engine will really run.

Every formula is own_solver's (materials: E*, G*, R*, m*; normal: the Hertz tangent stiffness and
the dashpot; damping: ζ from e), so a column can differ from another only through the numbers an
engine is given and the rule it applies to them, never through a restated formula.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from comparisons.checks import relative_difference
from own_solver.materials import contact_moduli, effective_mass, effective_radius
from own_solver.normal import hertz_tangent_stiffness, normal_dashpot_coefficient

from . import damping
from .scenario import Scenario

#: A cell farther than this (relative) from the scenario's value is flagged: the engine runs
#: another contact than the scenario means. Below it: rounding of the engines' own arithmetic
#: (1e-15), a rigid wall built from a finite modulus (1e16 or 1e18 times E), and YADE's
#: hertzian Wall, whose radius of 1e8 R leaves R* 1e-8 below R (docs/engines.md
#: #yade-walls-and-facets) — a thousand times below the tightest tolerance of any check.
AGREEMENT_RTOL = 1e-6
#: The overlap at which the Hertz stiffness is evaluated when the case states no expected one,
#: as a fraction of the sphere's radius (the convention of own's and LAMMPS's native reports).
FALLBACK_OVERLAP_FRACTION = 0.01

E_STAR = "e_star_Pa"
G_STAR = "g_star_Pa"
R_STAR = "r_star_m"
M_STAR = "m_star_kg"
STIFFNESS = "normal_stiffness_N_m"
DAMPING = "normal_damping_N_s_m"
ZETA = "damping_ratio"


@dataclass(frozen=True)
class Quantity:
    """One row of the table: its key, the label and unit shown, the formula it follows (the
    Hooke variants where the linear law differs)."""

    key: str
    label: str
    unit: str
    formula: str
    hooke_label: str = ""
    hooke_formula: str = ""

    def shown(self, hooke: bool) -> tuple[str, str]:
        """(label, formula) for the normal model."""
        if hooke and self.hooke_label:
            return self.hooke_label, self.hooke_formula
        return self.label, self.formula


QUANTITIES: tuple[Quantity, ...] = (
    Quantity(E_STAR, "E*", "Pa", "E* = [(1−ν₁²)/E₁ + (1−ν₂²)/E₂]⁻¹"),
    Quantity(G_STAR, "G*", "Pa", "G* = [(2−ν₁)/G₁ + (2−ν₂)/G₂]⁻¹, G = E/(2(1+ν))"),
    Quantity(R_STAR, "R*", "m", "R* = (1/R₁ + 1/R₂)⁻¹ (a flat wall: 1/R = 0)"),
    Quantity(M_STAR, "m*", "kg", "m* = (1/m₁ + 1/m₂)⁻¹ (a wall or a fixed sphere: 1/m = 0)"),
    Quantity(STIFFNESS, "S_n", "N/m", "S_n = dF/dδ = 2E*√(R*δ) at δ = δ_max, the largest "
             "overlap the case expects", "k_n", "F = k_n δ: k_n as given"),
    Quantity(DAMPING, "c_n", "N s/m", "c_n = 2√(5/6)·ζ·√(m* S_n): exactly a linear dashpot of "
             "ratio ζ at every impact speed", "c_n", "c_n = 2ζ√(m* k_n)"),
    Quantity(ZETA, "ζ", "1", "ζ(e) = −ln e/√(π² + ln²e) (damping_law=standard), or ζ*(e) with "
             "e_clamped(ζ*) = e (damping_law=clamp_corrected)"),
)


@dataclass(frozen=True)
class Contact:
    """The contact the table follows: a sphere against a wall or a partner sphere (by id)."""

    sphere_id: int
    wall_id: int | None = None
    partner_id: int | None = None

    @property
    def with_wall(self) -> bool:
        return self.wall_id is not None

    def describe(self) -> str:
        other = f"wall {self.wall_id}" if self.with_wall else f"sphere {self.partner_id}"
        return f"sphere {self.sphere_id} against {other}"


@dataclass(frozen=True)
class Equivalents:
    """One column: the quantities (``QUANTITIES`` keys) one set of rules gives a contact, the
    damping input handed over (the engine's own parameter names), and per quantity the sentence
    of the rule that gave it. Empty: the adapter states none."""

    values: Mapping[str, float] = field(default_factory=dict)
    handed: Mapping[str, float] = field(default_factory=dict)
    rules: Mapping[str, str] = field(default_factory=dict)

    @property
    def stated(self) -> bool:
        return bool(self.values)


NOT_STATED = Equivalents()


def evaluation_overlap(scenario: Scenario, contact: Contact) -> float:
    """δ of the stiffness row: the largest overlap the case expects, else a fixed fraction of
    the sphere's radius (``FALLBACK_OVERLAP_FRACTION``)."""
    if scenario.max_overlap_m:
        return float(scenario.max_overlap_m)
    return FALLBACK_OVERLAP_FRACTION * scenario.sphere(contact.sphere_id).radius_m


def contact_values(hooke: bool, overlap_m: float, *, r_star: float, m_star: float,
                   e_star: float | None = None, g_star: float | None = None,
                   zeta: float | None = None, stiffness: float | None = None,
                   damping_N_s_m: float | None = None) -> dict[str, float]:
    """Every quantity of a column from what a set of rules fixes: the effective properties, and
    either ζ (the dashpot follows) or, for a linear spring given k_n and c_n, the dashpot (ζ
    follows). Hertz: S_n at ``overlap_m`` from E*, R*. Hooke columns state no E*, G* (the
    linear spring does not use them)."""
    if stiffness is None:
        if hooke:
            raise ValueError("a linear spring's column needs its k_n")
        stiffness = float(hertz_tangent_stiffness(e_star, r_star, overlap_m))
    if damping_N_s_m is None:
        damping_N_s_m = float(normal_dashpot_coefficient(hooke, zeta, stiffness, m_star))
    if zeta is None:
        # c_n is linear in ζ: the ratio to the dashpot of ζ = 1 is ζ
        zeta = damping_N_s_m / float(normal_dashpot_coefficient(hooke, 1.0, stiffness, m_star))
    out = {} if hooke else {E_STAR: float(e_star), G_STAR: float(g_star)}
    out.update({R_STAR: float(r_star), M_STAR: float(m_star), STIFFNESS: float(stiffness),
                DAMPING: float(damping_N_s_m) + 0.0, ZETA: float(zeta) + 0.0})
    return out


def pair_effective_mass(m_i: float, fixed_i: bool, m_j: float | None = None,
                        fixed_j: bool = False) -> float:
    """m* of a sphere of mass m_i against a wall (``m_j`` None) or a sphere of mass m_j, a wall
    or a fixed sphere being infinitely heavy (1/m = 0); two fixed spheres fall back to their
    true masses (own_solver.materials.effective_mass)."""
    inverse_i = 1.0 / m_i
    inverse_j = 0.0 if m_j is None else 1.0 / m_j
    return float(effective_mass(0.0 if fixed_i else inverse_i, 0.0 if fixed_j else inverse_j,
                                inverse_i, inverse_j))


def disagrees(value: float, reference: float) -> bool:
    """The cell is flagged: farther than ``AGREEMENT_RTOL`` from the scenario's value."""
    return abs(relative_difference(value, reference)) > AGREEMENT_RTOL


def restitution_rule(parameter: str, handed: float, scenario: Scenario) -> str:
    """The ζ sentence of an engine that derives its dashpot from a handed e by the standard law
    (LAMMPS-family ``coefficientRestitution``/``coeff_restitution``)."""
    law = scenario.contact
    zeta = damping.zeta_standard(handed) + 0.0
    if handed == law.restitution:
        given = f"is handed {parameter} = {handed:.6g}, the requested e itself"
    else:
        given = f"is handed {parameter} = {handed:.6g} for the requested e = {law.restitution:g}"
    return f"{given}; its standard ln-e law of that e gives ζ = {zeta:.6g}"


def damping_story(scenario: Scenario) -> str:
    """What ζ the scenario means and why, and hence which e an engine that takes e by the
    standard law must be handed."""
    law = scenario.contact
    e = law.restitution
    if e >= 1.0:
        return "e = 1: no damping (ζ = 0), whatever the damping law"
    zeta = damping.damping_ratio(e, law.damping_law)
    clamped = not law.tension_at_separation
    if law.damping_law == "clamp_corrected":
        standard = damping.zeta_standard(e)
        text = (f"the scenario clamps the force at zero (damping_law=clamp_corrected): ζ*(e = "
                f"{e:g}) = {zeta:.6g} is the ratio that makes a clamped contact rebound with "
                f"exactly {e:g}, where the standard ζ({e:g}) = {standard:.6g} would rebound "
                f"clamped with {damping.clamped_restitution(standard):.4f}")
    else:
        text = f"damping_law=standard: ζ(e = {e:g}) = −ln e/√(π² + ln²e) = {zeta:.6g}"
        if clamped:
            text += (f"; with the force clamped at zero the contact rebounds with "
                     f"{damping.clamped_restitution(zeta):.4f}, not {e:g}")
    handed = damping.engine_restitution(zeta)
    if handed is None:
        return text + "; ζ ≥ 1 is overdamped: no e handed to a standard-law engine expresses it"
    return (text + f". An engine that derives its dashpot from e by the standard law is "
            f"therefore handed e = {handed:.6g}, the e whose standard ζ is {zeta:.6g}")


def scenario_equivalents(scenario: Scenario, contact: Contact) -> Equivalents:
    """The column of the physics: the scenario's materials, radii, masses and damping law
    through own_solver's functions (docs/theory.md#effective-properties-of-a-contact)."""
    sphere = scenario.sphere(contact.sphere_id)
    mine = scenario.material(sphere.material)
    law = scenario.contact
    hooke = law.normal_model == "hooke"
    if contact.with_wall:
        wall = next(w for w in scenario.walls if w.id == contact.wall_id)
        other = scenario.material(wall.material)
        inverse_radius, m_partner, partner_fixed = 0.0, None, False
        r_rule = "a flat wall (1/R = 0): R* = R"
        m_rule = "a wall does not move (1/m = 0): m* = m"
        other_text = (f"wall material {other.name} (rigid)" if other.rigid else
                      f"wall material {other.name} (E = {other.youngs_modulus_Pa:.6g} Pa, "
                      f"ν = {other.poisson_ratio:g})")
    else:
        partner = scenario.sphere(contact.partner_id)
        other = scenario.material(partner.material)
        inverse_radius, m_partner, partner_fixed = (1.0 / partner.radius_m, partner.mass_kg,
                                                    partner.fixed)
        r_rule = f"radii {sphere.radius_m:g} m and {partner.radius_m:g} m"
        m_rule = ("the partner is held fixed (1/m = 0): m* = m" if partner.fixed else
                  f"masses {sphere.mass_kg:.6g} kg and {partner.mass_kg:.6g} kg")
        other_text = (f"sphere {partner.id}'s material {other.name} (E = "
                      f"{other.youngs_modulus_Pa:.6g} Pa, ν = {other.poisson_ratio:g})")
    e_star, g_star = contact_moduli(mine.youngs_modulus_Pa, mine.poisson_ratio,
                                    other.youngs_modulus_Pa, other.poisson_ratio)
    r_star = float(effective_radius(1.0 / sphere.radius_m, inverse_radius))
    m_star = pair_effective_mass(sphere.mass_kg, sphere.fixed, m_partner, partner_fixed)
    overlap = evaluation_overlap(scenario, contact)
    zeta = damping.damping_ratio(law.restitution, law.damping_law)
    values = contact_values(hooke, overlap, e_star=e_star, g_star=g_star, r_star=r_star,
                            m_star=m_star, zeta=zeta,
                            stiffness=law.normal_stiffness_N_m if hooke else None)
    rules = {
        E_STAR: (f"sphere material {mine.name} (E = {mine.youngs_modulus_Pa:.6g} Pa, ν = "
                 f"{mine.poisson_ratio:g}) against {other_text}"),
        G_STAR: "the shear compliances of the same two materials",
        R_STAR: r_rule,
        M_STAR: m_rule,
        STIFFNESS: (f"the linear spring's k_n = {law.normal_stiffness_N_m:.6g} N/m" if hooke
                    else f"at δ = {overlap:.6g} m"),
        DAMPING: f"ζ = {zeta:.6g} with that stiffness and m*",
        ZETA: damping_story(scenario),
    }
    return Equivalents(values, {"restitution": float(law.restitution)}, rules)
