"""The engine-neutral scenario: what every engine is told to simulate.

A :class:`Scenario` is frozen, validated when built, and in SI units. Engines translate it into
their own input; nothing engine-specific lives here. Its canonical JSON form (floats written
exactly, infinities as the string ``"inf"``) is part of the identity of a run.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

from own_solver import strict_json
from own_solver.damping import damping_law_conflict
from own_solver.loads import piecewise_linear
from own_solver.materials import sphere_inertia, sphere_mass
from own_solver.tangential import DEFAULT_RULE, TANGENTIAL_HISTORIES, TangentialRule

from .errors import InputError

if TYPE_CHECKING:
    import own_solver as dem

Vector = tuple[float, float, float]

NORMAL_MODELS = ("hertz", "hooke")
#: More steps than any engine can run in a session: a scenario beyond it is bad input.
MAX_STEPS = 1e10
DAMPING_LAWS = ("standard", "clamp_corrected")
#: ``native``: each engine keeps its own tangential spring (own_solver: its default rule)
TANGENTIAL_HISTORY_CHOICES = ("native", *TANGENTIAL_HISTORIES)
#: ``faithful``: each engine gets the input that means the scenario; ``naive``: what a user
#: would write from that engine's manual for the same words (each adapter's ``naive``).
TRANSLATIONS = ("faithful", "naive")


def _vector(name: str, value: Sequence[float]) -> Vector:
    try:
        vec = tuple(float(v) for v in value)
    except (TypeError, ValueError) as exc:
        raise InputError(name, value, "a vector of three finite numbers") from exc
    if len(vec) != 3 or not all(math.isfinite(v) for v in vec):
        raise InputError(name, value, "a vector of three finite numbers")
    return vec  # type: ignore[return-value]


def _unit(name: str, value: Sequence[float]) -> Vector:
    vec = _vector(name, value)
    norm = math.sqrt(sum(v * v for v in vec))
    if norm == 0.0:
        raise InputError(name, value, "a non-zero direction")
    return tuple(v / norm for v in vec)  # type: ignore[return-value]


def _positive(name: str, value: float, *, allow_inf: bool = False) -> float:
    value = float(value)
    if not (value > 0.0) or (math.isinf(value) and not allow_inf) or math.isnan(value):
        allowed = "a positive number (inf allowed)" if allow_inf else "a positive finite number"
        raise InputError(name, value, allowed)
    return value


def _in_range(name: str, value: float, low: float, high: float, *, low_open=False,
              high_open=False) -> float:
    value = float(value)
    ok_low = value > low if low_open else value >= low
    ok_high = value < high if high_open else value <= high
    if not (ok_low and ok_high) or math.isnan(value):
        lb = "(" if low_open else "["
        rb = ")" if high_open else "]"
        raise InputError(name, value, f"a number in {lb}{low:g}, {high:g}{rb}")
    return value


@dataclass(frozen=True)
class Material:
    """An elastic material. ``youngs_modulus_Pa = inf`` is a rigid body (walls only)."""

    name: str
    youngs_modulus_Pa: float
    poisson_ratio: float

    def __post_init__(self) -> None:
        _positive(f"material {self.name}: youngs_modulus_Pa", self.youngs_modulus_Pa,
                  allow_inf=True)
        _in_range(f"material {self.name}: poisson_ratio", self.poisson_ratio, -1.0, 0.5,
                  low_open=True, high_open=True)

    @property
    def rigid(self) -> bool:
        return math.isinf(self.youngs_modulus_Pa)

    @property
    def shear_modulus_Pa(self) -> float:
        return self.youngs_modulus_Pa / (2.0 * (1.0 + self.poisson_ratio))


@dataclass(frozen=True)
class Sphere:
    id: int
    position_m: Vector
    radius_m: float
    density_kg_m3: float
    material: str
    velocity_m_s: Vector = (0.0, 0.0, 0.0)
    angular_velocity_rad_s: Vector = (0.0, 0.0, 0.0)
    fixed: bool = False

    def __post_init__(self) -> None:
        if int(self.id) < 1:
            raise InputError("sphere id", self.id, "an integer >= 1")
        object.__setattr__(self, "position_m", _vector(f"sphere {self.id}: position_m",
                                                       self.position_m))
        object.__setattr__(self, "velocity_m_s", _vector(f"sphere {self.id}: velocity_m_s",
                                                         self.velocity_m_s))
        object.__setattr__(self, "angular_velocity_rad_s",
                           _vector(f"sphere {self.id}: angular_velocity_rad_s",
                                   self.angular_velocity_rad_s))
        _positive("radius_m", self.radius_m)
        _positive("density_kg_m3", self.density_kg_m3)

    @property
    def mass_kg(self) -> float:
        return float(sphere_mass(self.radius_m, self.density_kg_m3))

    @property
    def inertia_kg_m2(self) -> float:
        return float(sphere_inertia(self.mass_kg, self.radius_m))


@dataclass(frozen=True)
class Wall:
    """An infinite plane through ``point_m``; ``normal`` points to the side the spheres live on.

    Walls carry negative ids (-1, -2, ...) in the contact tables.
    """

    id: int
    point_m: Vector
    normal: Vector
    material: str

    def __post_init__(self) -> None:
        if int(self.id) > -1:
            raise InputError("wall id", self.id, "a negative integer")
        object.__setattr__(self, "point_m", _vector(f"wall {self.id}: point_m", self.point_m))
        object.__setattr__(self, "normal", _unit(f"wall {self.id}: normal", self.normal))


def tangential_law_problem(rule: str, history: str, normal_model: str) -> None:
    """Raise InputError for a tangential history no engine's code has (the rule's name, an
    engine's, is checked by the case against the registry and by the engines)."""
    if not isinstance(rule, str) or not rule:
        raise InputError("tangential_rule", rule, "native or an engine's name")
    if history not in TANGENTIAL_HISTORY_CHOICES:
        raise InputError("tangential_history", history, f"one of {TANGENTIAL_HISTORY_CHOICES}")
    if normal_model == "hooke" and history.endswith("_rescaled"):
        raise InputError("tangential_history", history, "native, displacement or force with "
                         "normal_model=hooke", "the _rescaled histories follow the Hertz "
                         "contact radius; a linear spring's k_t is constant")


@dataclass(frozen=True)
class ContactLaw:
    """The particle contact law, the same for sphere–sphere and sphere–wall contacts.

    Hertz: F_n = 4/3 E* sqrt(R*) delta^(3/2), Mindlin k_t = 8 G* sqrt(R* delta).
    Hooke: F_n = k_n delta with ``normal_stiffness_N_m``, k_t = k_n.
    Damping from ``restitution`` by ``damping_law`` (docs/contracts.md): ``standard`` uses
    zeta(e) = -ln e / sqrt(pi^2 + ln^2 e); ``clamp_corrected`` the zeta* that makes a clamped
    contact rebound with exactly e. ``tension_at_separation`` lets the damping force pull.
    """

    normal_model: Literal["hertz", "hooke"] = "hertz"
    restitution: float = 1.0
    friction: float = 0.0
    rolling_friction: float = 0.0
    tension_at_separation: bool = False
    damping_law: Literal["standard", "clamp_corrected"] = "clamp_corrected"
    normal_stiffness_N_m: float | None = None
    tangential_damping: bool = True
    tangential_history: str = "native"
    tangential_rule: str = "native"

    def __post_init__(self) -> None:
        tangential_law_problem(self.tangential_rule, self.tangential_history,
                               self.normal_model)
        if self.normal_model not in NORMAL_MODELS:
            raise InputError("normal_model", self.normal_model, f"one of {NORMAL_MODELS}")
        if self.damping_law not in DAMPING_LAWS:
            raise InputError("damping_law", self.damping_law, f"one of {DAMPING_LAWS}")
        _in_range("restitution", self.restitution, 0.0, 1.0, low_open=True)
        _in_range("friction", self.friction, 0.0, math.inf, high_open=True)
        _in_range("rolling_friction", self.rolling_friction, 0.0, math.inf, high_open=True)
        if self.normal_model == "hooke":
            if self.normal_stiffness_N_m is None:
                raise InputError("normal_stiffness_N_m", None,
                                 "a positive number (required by normal_model=hooke)")
            _positive("normal_stiffness_N_m", self.normal_stiffness_N_m)
        conflict = damping_law_conflict(self.damping_law, self.tension_at_separation)
        if conflict:
            raise InputError("damping_law", self.damping_law,
                             "'standard' when tension_at_separation=true", conflict)


@dataclass(frozen=True)
class BondMaterial:
    """Parallel-bond beam (Potyondy & Cundall 2004) shared by all bonds of a scenario.

    The bond radius is R̄ = ``radius_ratio`` · min(R_i, R_j); stiffness per area
    k̄_n = E_b / L_b, k̄_s = G_b / L_b with L_b the initial centre distance.
    """

    youngs_modulus_Pa: float
    poisson_ratio: float
    tensile_strength_Pa: float
    shear_strength_Pa: float
    radius_ratio: float = 1.0

    def __post_init__(self) -> None:
        _positive("bond_youngs_modulus_Pa", self.youngs_modulus_Pa)
        _in_range("bond_poisson_ratio", self.poisson_ratio, -1.0, 0.5, low_open=True,
                  high_open=True)
        _positive("bond_tensile_strength_Pa", self.tensile_strength_Pa, allow_inf=True)
        _positive("bond_shear_strength_Pa", self.shear_strength_Pa, allow_inf=True)
        _in_range("bond_radius_ratio", self.radius_ratio, 0.0, 1.0, low_open=True)

    @property
    def shear_modulus_Pa(self) -> float:
        return self.youngs_modulus_Pa / (2.0 * (1.0 + self.poisson_ratio))


@dataclass(frozen=True)
class Bond:
    i: int
    j: int


@dataclass(frozen=True)
class Load:
    """An applied force on one sphere: direction times a piecewise-linear magnitude.

    Between the points (``times_s``, ``forces_N``) the magnitude is interpolated linearly;
    before the first point it is the first value, after the last point the last segment is
    extended (so a final ramp keeps ramping).
    """

    sphere_id: int
    direction: Vector
    times_s: tuple[float, ...]
    forces_N: tuple[float, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "direction", _unit("load direction", self.direction))
        times = tuple(float(t) for t in self.times_s)
        forces = tuple(float(f) for f in self.forces_N)
        if len(times) < 1 or len(times) != len(forces):
            raise InputError("load times_s/forces_N", (times, forces),
                             "two sequences of the same non-zero length")
        if any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise InputError("load times_s", times, "strictly increasing times")
        if not all(math.isfinite(v) for v in times + forces):
            raise InputError("load", (times, forces), "finite numbers")
        object.__setattr__(self, "times_s", times)
        object.__setattr__(self, "forces_N", forces)

    def magnitude_N(self, t_s: float) -> float:
        """F(t) (own_solver.loads.piecewise_linear, the one definition every engine is given)."""
        return float(piecewise_linear(self.times_s, self.forces_N, len(self.times_s), t_s))


@dataclass(frozen=True)
class Capillary:
    """Liquid bridge (Willett et al. 2000 force, Lian et al. 1993 rupture distance)."""

    volume_m3: float
    surface_tension_N_m: float
    contact_angle_rad: float = 0.0


@dataclass(frozen=True)
class PeriodicCell:
    """A periodic, orthorhombic cell [0, L_x) × [0, L_y) × [0, L_z) in place of walls, deformed
    homogeneously by an isotropic stress servo (docs/contracts.md#periodic-cell).

    Every step the cell deforms on its three axes at the strain rate
    ε̇ = clip(g (p − p*)/p*, −ε̇_max, ε̇_max), L̇ = ε̇ L, where p is the mean contact stress of the
    cell (Love–Weber, tr(Σ_c f_c ⊗ l_c)/(3V), compression positive, minimum-image branches, no
    kinetic part) at the end of the previous step, p* = ``target_mean_stress_Pa``,
    g = ``servo_gain_1_s``, ε̇_max = ``max_strain_rate_1_s``. The cell starts at rest with
    ``lengths_m`` and the servo stays on to the end of the run (a compression to p*, then a
    hold at it). Sphere velocities are the fluctuations about the cell's affine field ε̇ x.
    """

    lengths_m: Vector
    target_mean_stress_Pa: float
    servo_gain_1_s: float
    max_strain_rate_1_s: float

    def __post_init__(self) -> None:
        lengths = _vector("periodic lengths_m", self.lengths_m)
        for k, length in enumerate(lengths):
            _positive(f"periodic lengths_m[{k}]", length)
        object.__setattr__(self, "lengths_m", lengths)
        _positive("target_mean_stress_Pa", self.target_mean_stress_Pa)
        _positive("servo_gain_1_s", self.servo_gain_1_s)
        _positive("max_strain_rate_1_s", self.max_strain_rate_1_s)

    @property
    def volume_m3(self) -> float:
        return self.lengths_m[0] * self.lengths_m[1] * self.lengths_m[2]


@dataclass(frozen=True)
class Scenario:
    """Everything an engine needs to run one simulation, in SI units.

    ``output_every`` is the number of time steps between output rows. ``max_overlap_m`` is the
    largest overlap the case expects (it sets the Hertz stiffness in the critical time step).
    ``local_damping`` is Cundall's non-viscous global damping coefficient (0 = none).
    ``max_contacts`` is the most contacts one sphere is expected to carry at once (None: 12, the
    most equal spheres that can touch one); with ``max_overlap_m`` it sets the critical step.
    """

    name: str
    spheres: tuple[Sphere, ...]
    materials: tuple[Material, ...]
    contact: ContactLaw
    dt_s: float
    duration_s: float
    output_every: int = 1
    walls: tuple[Wall, ...] = ()
    gravity_m_s2: Vector = (0.0, 0.0, 0.0)
    bonds: tuple[Bond, ...] = ()
    bond_material: BondMaterial | None = None
    loads: tuple[Load, ...] = ()
    capillary: Capillary | None = None
    local_damping: float = 0.0
    max_overlap_m: float | None = None
    max_contacts: int | None = None
    force_dt: bool = False
    labels: tuple[tuple[str, str], ...] = field(default=())
    translation: str = "faithful"
    periodic: PeriodicCell | None = None

    def __post_init__(self) -> None:
        if not self.spheres:
            raise InputError("spheres", (), "at least one sphere")
        if self.translation not in TRANSLATIONS:
            raise InputError("translation", self.translation, f"one of {TRANSLATIONS}")
        names = [m.name for m in self.materials]
        if len(set(names)) != len(names):
            raise InputError("materials", names, "unique material names")
        ids = [s.id for s in self.spheres]
        if len(set(ids)) != len(ids):
            raise InputError("sphere ids", ids, "unique ids")
        for s in self.spheres:
            if s.material not in names:
                raise InputError(f"sphere {s.id}: material", s.material, f"one of {names}")
            if self.material(s.material).rigid:
                raise InputError(f"sphere {s.id}: material", s.material,
                                 "a material with finite youngs_modulus_Pa (only walls may be "
                                 "rigid)")
        for w in self.walls:
            if w.material not in names:
                raise InputError(f"wall {w.id}: material", w.material, f"one of {names}")
        idset = set(ids)
        for b in self.bonds:
            if b.i not in idset or b.j not in idset or b.i == b.j:
                raise InputError("bond", (b.i, b.j), "two different existing sphere ids")
        if self.bonds and self.bond_material is None:
            raise InputError("bond_material", None, "a BondMaterial when bonds are given")
        for ld in self.loads:
            if ld.sphere_id not in idset:
                raise InputError("load sphere_id", ld.sphere_id, f"one of the sphere ids {ids}")
        _positive("dt_s", self.dt_s)
        _positive("duration_s", self.duration_s)
        if not self.duration_s / self.dt_s <= MAX_STEPS:
            raise InputError("n_steps", f"{self.duration_s / self.dt_s:.3g}",
                             f"at most {MAX_STEPS:.0e} steps (duration_s / dt_s = "
                             f"{self.duration_s:.6g} s / {self.dt_s:.6g} s), more than any "
                             "engine runs")
        if int(self.output_every) < 1:
            raise InputError("output_every", self.output_every, "an integer >= 1")
        object.__setattr__(self, "gravity_m_s2", _vector("gravity_m_s2", self.gravity_m_s2))
        _in_range("local_damping", self.local_damping, 0.0, 1.0, high_open=True)
        if self.max_contacts is not None and (isinstance(self.max_contacts, bool)
                                              or int(self.max_contacts) != self.max_contacts
                                              or self.max_contacts < 1):
            raise InputError("max_contacts", self.max_contacts, "an integer >= 1, or None")
        if self.periodic is not None:
            self._check_periodic()

    def _check_periodic(self) -> None:
        """The cell replaces the walls and holds every centre; bonds and gravity (whose laws
        know no images) are refused, and each length must exceed two sphere diameters."""
        cell = self.periodic
        for name, present in (("walls", self.walls), ("bonds", self.bonds),
                              ("gravity_m_s2", any(self.gravity_m_s2))):
            if present:
                raise InputError(name, present, "none (zero gravity) in a periodic cell")
        for s in self.spheres:
            if not all(0.0 <= x < length for x, length in zip(s.position_m, cell.lengths_m,
                                                              strict=True)):
                raise InputError(f"sphere {s.id}: position_m", s.position_m,
                                 f"inside the periodic cell [0, L), L = {cell.lengths_m} m")
        widest = 2.0 * max(s.radius_m for s in self.spheres)
        if min(cell.lengths_m) <= 2.0 * widest:
            raise InputError("periodic lengths_m", cell.lengths_m,
                             f"each more than two sphere diameters ({2.0 * widest:g} m): "
                             "minimum image needs it")

    # --- lookups -------------------------------------------------------------------------
    def material(self, name: str) -> Material:
        for m in self.materials:
            if m.name == name:
                return m
        raise KeyError(name)

    def sphere(self, sphere_id: int) -> Sphere:
        for s in self.spheres:
            if s.id == sphere_id:
                return s
        raise KeyError(sphere_id)

    @property
    def n_steps(self) -> int:
        """Number of time steps: the duration rounded to the nearest whole step."""
        return max(1, round(self.duration_s / self.dt_s))

    # --- canonical form ------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Every field, except ``translation`` when it is the default (``faithful``) and
        ``periodic`` when there is no cell: a scenario without them keeps the form, and so the
        run key, it had before they existed (``from_dict`` reads them as missing)."""
        data = _plain_fields(self)
        if data["translation"] == "faithful":
            del data["translation"]
        if data["periodic"] is None:
            del data["periodic"]
        return data

    def canonical_json(self) -> str:
        """JSON with sorted keys and exact floats (repr), used for hashing and storage."""
        return json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Scenario:
        d = _decode(data)
        return cls(
            name=d["name"],
            spheres=tuple(Sphere(**s) for s in d["spheres"]),
            materials=tuple(Material(**m) for m in d["materials"]),
            contact=ContactLaw(**d["contact"]),
            dt_s=d["dt_s"],
            duration_s=d["duration_s"],
            output_every=d["output_every"],
            walls=tuple(Wall(**w) for w in d["walls"]),
            gravity_m_s2=tuple(d["gravity_m_s2"]),
            bonds=tuple(Bond(**b) for b in d["bonds"]),
            bond_material=BondMaterial(**d["bond_material"]) if d["bond_material"] else None,
            loads=tuple(Load(**ld) for ld in d["loads"]),
            capillary=Capillary(**d["capillary"]) if d["capillary"] else None,
            local_damping=d["local_damping"],
            max_overlap_m=d["max_overlap_m"],
            max_contacts=d.get("max_contacts"),
            force_dt=d["force_dt"],
            labels=tuple(tuple(p) for p in d["labels"]),
            translation=d.get("translation", "faithful"),
            periodic=PeriodicCell(**d["periodic"]) if d.get("periodic") else None,
        )

    @classmethod
    def from_json(cls, text: str) -> Scenario:
        return cls.from_dict(json.loads(text))


def _plain_fields(obj: Any) -> Any:
    """``_encode(dataclasses.asdict(obj))`` in one pass and without asdict's deep copies (the
    fields are immutable: numbers, strings, tuples and frozen dataclasses), which took most of
    the time of a 10⁶-sphere scenario's canonical form: dataclasses become dicts, tuples lists,
    and every other value is encoded as strict JSON."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: _plain_fields(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, tuple | list):
        return [_plain_fields(v) for v in obj]
    if isinstance(obj, dict):
        return {str(k): _plain_fields(v) for k, v in obj.items()}
    return _encode(obj)


def _encode(obj: Any) -> Any:
    """Strict JSON: infinities become the strings "inf"/"-inf" (own_solver.strict_json)."""
    return strict_json.encode(obj)


def _decode(obj: Any) -> Any:
    return strict_json.decode(obj)


def to_model(scenario: Scenario, rule: TangentialRule = DEFAULT_RULE) -> dem.Model:
    """Translate the engine-neutral scenario into own_solver's structure-of-arrays model (the
    physics core: the critical time step and the own engine both work on it), its tangential
    spring following ``rule`` (own_solver's own, or the one an engine adapter declares) with
    the scenario's history (``native``: the rule's)."""
    import numpy as np

    import own_solver as dem

    names = [m.name for m in scenario.materials]
    index = {n: k for k, n in enumerate(names)}
    spheres = scenario.spheres
    model_spheres = dem.Spheres(
        id=np.array([s.id for s in spheres], dtype=np.int64),
        position_m=np.array([s.position_m for s in spheres], dtype=float),
        velocity_m_s=np.array([s.velocity_m_s for s in spheres], dtype=float),
        angular_velocity_rad_s=np.array([s.angular_velocity_rad_s for s in spheres],
                                        dtype=float),
        radius_m=np.array([s.radius_m for s in spheres], dtype=float),
        density_kg_m3=np.array([s.density_kg_m3 for s in spheres], dtype=float),
        material=np.array([index[s.material] for s in spheres], dtype=np.int64),
        fixed=np.array([s.fixed for s in spheres], dtype=bool),
    )
    materials = tuple(dem.Material(youngs_modulus_Pa=m.youngs_modulus_Pa,
                                   poisson_ratio=m.poisson_ratio) for m in scenario.materials)
    walls = tuple(dem.Wall(point_m=w.point_m, normal=w.normal, material=index[w.material])
                  for w in scenario.walls)
    law = scenario.contact
    history = (rule.native_history if law.tangential_history == "native"
               else law.tangential_history)
    contact = dem.ContactLaw(
        normal_model=law.normal_model, normal_stiffness_N_m=law.normal_stiffness_N_m,
        tangential_stiffness_N_m=None, restitution=law.restitution, friction=law.friction,
        rolling_friction=law.rolling_friction,
        tension_at_separation=law.tension_at_separation, damping_law=law.damping_law,
        tangential_damping=law.tangential_damping, tangential_history=history,
        tangential_cap=rule.cap, tangential_frame=rule.frame, tangential_levers=rule.levers,
        friction_limit=rule.limit)
    row = {s.id: k for k, s in enumerate(spheres)}
    bonds = None
    if scenario.bonds:
        bm = scenario.bond_material
        i = np.array([row[b.i] for b in scenario.bonds], dtype=np.int64)
        j = np.array([row[b.j] for b in scenario.bonds], dtype=np.int64)
        radius = model_spheres.radius_m
        n = len(scenario.bonds)
        bonds = dem.Bonds(
            i=i, j=j,
            youngs_modulus_Pa=np.full(n, bm.youngs_modulus_Pa),
            poisson_ratio=np.full(n, bm.poisson_ratio),
            radius_m=bm.radius_ratio * np.minimum(radius[i], radius[j]),
            tensile_strength_Pa=np.full(n, bm.tensile_strength_Pa),
            shear_strength_Pa=np.full(n, bm.shear_strength_Pa))
    capillary = None
    if scenario.capillary is not None:
        c = scenario.capillary
        capillary = dem.Capillary(volume_m3=c.volume_m3,
                                  surface_tension_N_m=c.surface_tension_N_m,
                                  contact_angle_rad=c.contact_angle_rad)
    loads = tuple(dem.Load(sphere=row[ld.sphere_id], direction=ld.direction,
                           times_s=ld.times_s, forces_N=ld.forces_N) for ld in scenario.loads)
    periodic = None
    if scenario.periodic is not None:
        cell = scenario.periodic
        periodic = dem.PeriodicCell(
            lengths_m=cell.lengths_m,
            servo=dem.StressServo(target_mean_stress_Pa=cell.target_mean_stress_Pa,
                                  gain_1_s=cell.servo_gain_1_s,
                                  max_strain_rate_1_s=cell.max_strain_rate_1_s))
    return dem.Model(spheres=model_spheres, materials=materials, walls=walls, contact=contact,
                     bonds=bonds, capillary=capillary, loads=loads,
                     gravity_m_s2=scenario.gravity_m_s2,
                     global_damping=dem.GlobalDamping(local=scenario.local_damping,
                                                      viscous_1_s=0.0),
                     periodic=periodic)
