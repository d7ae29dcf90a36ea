"""Inputs of the bearing model: frozen dataclasses in SI units.

Every assumption that docs/model.md marks **[A]** is a named field here, with its default and the
reason in the field's comment. Nothing in the numerics uses a buried constant instead.

The defaults are the paper's simulation bearing (the paper's Table 1); the product layer
(``wlbfmu.config``) builds these objects from presets, TOML files and ``KEY=VALUE`` overrides.
Each field carries its unit in its metadata (:data:`UNIT`), and, where it is fixed, its valid range
(:data:`RANGE`), checked on construction. A range that depends on another field (the clearance on
the radius, the groove width on the count, ...) is checked in the class's ``__post_init__``.

Over 450 lines because it is the whole configuration: twelve sections, each a class whose
docstring documents every field's meaning, unit and [A] reason. Split, one configuration
would be read across several files.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any, ClassVar

from .constants import FRICTION_RANGE, LOAD_RANGE_N, RAD_S_PER_RPM, SPEED_CHECK_RPM, SPEED_RANGE_RAD_S
from .errors import InputError, check_finite

# Bush deformation models: none; the local thin layer (Winkler, consistent with Eq. 38); the
# paper's influence-function method (IFM): a layer bonded to a rigid housing (docs/model.md).
DEFORMATION_MODELS = ("rigid", "winkler", "ifm")
# The bush row of the 3-DOF stiffness matrix: as Eq. 31, as Eq. 30, or the passive spring.
BUSH_COUPLINGS = ("eq31", "eq30", "passive")

__all__ = [
    "BUSH_COUPLINGS", "DEFORMATION_MODELS", "RANGE", "UNIT", "Bearing", "Bush", "ContactModel", "Dynamics",
    "FilmModel", "Geometry", "Grid", "Grooves", "Journal", "Lubricant", "OperatingPoint", "Regime",
    "Surface", "Tolerances",
]

#: Where a field keeps its unit: ``dataclasses.fields(cls)[i].metadata[UNIT]``. SI symbols
#: (``"m"``, ``"Pa"``, ``"rad"`` ...), ``"-"`` dimensionless, ``""`` for text and switches. The
#: configuration (``wlbfmu config``) lists it, showing radian fields in degrees.
UNIT = "unit"
#: Where a field keeps its fixed valid range, when it has one: ``metadata[RANGE]`` is
#: ``(lo, hi, lo_open, hi_open, unit shown in the error message)``; ``int`` fields take integers
#: only.
RANGE = "range"


def _field(default: object, unit: str, valid: tuple[float, float] | None = None, *,
           lo_open: bool = False, hi_open: bool = False, shown: str | None = None) -> Any:
    """A field with its default, its unit and its fixed valid range.

    Parameters
    ----------
    default : object
        Default value.
    unit : str
        Unit (metadata :data:`UNIT`).
    valid : (float, float), optional
        Inclusive bounds ``(lo, hi)`` of a finite value (``lo`` exclusive when ``lo_open``,
        ``hi`` when ``hi_open``), checked on construction (:class:`_Section`; metadata
        :data:`RANGE`). None: no fixed range.
    shown : str, optional
        The unit as the error message writes it (default ``unit``, nothing for ``"-"``).
    """
    metadata: dict[str, object] = {UNIT: unit}
    if valid is not None:
        shown = ("" if unit == "-" else unit) if shown is None else shown
        metadata[RANGE] = (*valid, lo_open, hi_open, shown)
    return field(default=default, metadata=metadata)


def _check_int(name: str, value: object, lo: int, hi: int) -> None:
    if not isinstance(value, int) or isinstance(value, bool) or not lo <= value <= hi:
        raise InputError(name, value, f"an integer in [{lo}, {hi}]")


class _Section:
    """Base of the configuration sections: construction checks every fixed range (:data:`RANGE`).

    A subclass names its section, the prefix of its fields in error messages
    (``class Grid(_Section, section="grid")``); one with rules across fields (a range that
    depends on another field) checks them in its ``__post_init__`` after ``super().__post_init__()``.
    """

    _section: ClassVar[str]

    def __init_subclass__(cls, *, section: str, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls._section = section

    def __post_init__(self) -> None:
        for f in fields(self):  # type: ignore[arg-type]  # (every subclass is a dataclass)
            if RANGE not in f.metadata:
                continue
            lo, hi, lo_open, hi_open, shown = f.metadata[RANGE]
            name, value = f"{self._section}.{f.name}", getattr(self, f.name)
            if f.type in ("int", int):
                _check_int(name, value, lo, hi)
                continue
            x = check_finite(name, value, lo, hi, lo_open=lo_open, unit=shown)
            if hi_open and x >= hi:  # check_finite's bounds are inclusive: the open end here
                left, unit = "(" if lo_open else "[", f" {shown}" if shown else ""
                raise InputError(name, value, f"a number in {left}{lo:g}, {hi:g}){unit}")


@dataclass(frozen=True)
class Geometry(_Section, section="geometry"):
    """Bore geometry.

    Parameters
    ----------
    radius : float
        Bush inner radius R_B [m].
    length : float
        Bearing width L [m].
    clearance : float
        Radial clearance C [m].
    """

    radius: float = _field(45e-3, "m", (0.0, 10.0), lo_open=True)
    length: float = _field(90e-3, "m", (0.0, 10.0), lo_open=True)
    clearance: float = _field(0.1e-3, "m")  # below 0.1 R: checked in __post_init__

    def __post_init__(self) -> None:
        super().__post_init__()
        check_finite("geometry.clearance", self.clearance, 0.0, 0.1 * self.radius,
                     lo_open=True, unit="m")


@dataclass(frozen=True)
class Grooves(_Section, section="grooves"):
    """Straight axial grooves with a semi-elliptical bottom (docs/model.md §3, Eq. 24–29).

    Parameters
    ----------
    count : int
        Number of equally spaced grooves (0 = plain bore).
    depth : float
        Groove depth h_gro at the groove centre line [m].
    width : float
        **[A]** Full angular width θ_gro of one groove [rad] (paper: "angular amplitude").
    offset : float or None
        **[A]** Angle of the first groove's centre line from the load line, in the sense of
        rotation [rad]. ``None`` puts a land centre on the load line: offset = π / count.
    """

    count: int = _field(8, "-", (0, 64))
    depth: float = _field(2.0e-3, "m", (0.0, 0.1))
    width: float = _field(math.radians(10.5), "rad")  # below the pitch: checked in __post_init__
    offset: float | None = _field(None, "rad")  # may be None: checked in __post_init__

    def __post_init__(self) -> None:
        super().__post_init__()
        limit = 2 * math.pi / self.count if self.count else math.pi
        check_finite("grooves.width", self.width, 0.0, limit, lo_open=self.count > 0,
                     unit="rad (less than the groove pitch)")
        if self.count and self.width >= limit:
            raise InputError("grooves.width", self.width, f"< groove pitch {limit:.12g} rad")
        if self.offset is not None:
            check_finite("grooves.offset", self.offset, -2 * math.pi, 2 * math.pi, unit="rad")

    @property
    def first_centre(self) -> float:
        """Angle of the first groove centre from the load line [rad]."""
        if self.offset is not None:
            return self.offset
        return math.pi / self.count if self.count else 0.0


@dataclass(frozen=True)
class Surface(_Section, section="surface"):
    """Composite roughness and asperity population (Greenwood–Williamson, Gaussian summits).

    Parameters
    ----------
    roughness : float
        Composite RMS roughness σ [m]. 0 = smooth: no flow factors and no contact.
    summit_std_ratio : float
        **[A]** σ_s/σ, summit-height standard deviation over σ (paper: ≈ 1).
    asperity_radius : float
        **[A]** Asperity summit radius β [m]. Not in the paper; 20 µm gives σ/β = 0.05, inside
        the 0.01–0.1 range usual for machined and polymer surfaces.
    asperity_density : float
        **[A]** Summit density D [1/m²]. 2e9 with σ = 1 µm and β = 20 µm gives σβD = 0.04, the
        middle of the 0.03–0.05 range of docs/model.md §6 (Greenwood–Williamson 1966).
    """

    roughness: float = _field(1.0e-6, "m", (0.0, 1e-3))
    summit_std_ratio: float = _field(1.0, "-", (0.0, 10.0), lo_open=True)
    asperity_radius: float = _field(20e-6, "m", (0.0, 1.0), lo_open=True)
    asperity_density: float = _field(2.0e9, "1/m²", (0.0, 1e16), shown="1/m^2")

    @property
    def smooth(self) -> bool:
        """True when σ = 0 (plain Reynolds equation, no contact)."""
        return self.roughness == 0.0


@dataclass(frozen=True)
class Bush(_Section, section="bush"):
    """Bush (bearing liner) material and deformation model.

    Parameters
    ----------
    modulus : float
        Elastic modulus E_B [Pa].
    poisson : float
        Poisson's ratio ν_B.
    thickness : float
        Liner thickness h_1 [m].
    hardness : float
        **[A]** Hardness H_B [Pa] of the softer (bush) material for Kogut–Etsion. 0.12 GPa:
        Vickers hardness of polyamide-type polymers (about 12 HV) with E ≈ 2–3 GPa.
    deformation : str
        **[A]** ``"ifm"`` (the default: influence coefficients of a layer bonded to a rigid
        housing, the paper's IFM, docs/model.md §14), ``"winkler"`` (local thin layer,
        consistent with Eq. 38; about 0.7 × the cost per point) or ``"rigid"``.
    """

    modulus: float = _field(2.32e9, "Pa", (0.0, 1e13), lo_open=True)
    poisson: float = _field(0.27, "-", (0.0, 0.5), hi_open=True)
    thickness: float = _field(3e-3, "m", (0.0, 1.0), lo_open=True)
    hardness: float = _field(0.12e9, "Pa", (0.0, 1e12), lo_open=True)
    deformation: str = _field("ifm", "")

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.deformation not in DEFORMATION_MODELS:
            raise InputError("bush.deformation", self.deformation,
                             " or ".join(repr(m) for m in DEFORMATION_MODELS))

    @property
    def compliance(self) -> float:
        """Winkler compliance (1 − ν²) h_1 / E [m/Pa]; 0 for a rigid bush.

        For ``"ifm"`` this is only Winkler's value, for comparison: the film solve takes the
        bonded layer's influence coefficients (:mod:`solver.deformation`).
        """
        if self.deformation == "rigid":
            return 0.0
        return (1.0 - self.poisson**2) * self.thickness / self.modulus


@dataclass(frozen=True)
class Journal(_Section, section="journal"):
    """**[A]** Journal (shaft) material, not given in the paper: steel."""

    modulus: float = _field(210e9, "Pa", (0.0, 1e13), lo_open=True)
    poisson: float = _field(0.3, "-", (0.0, 0.499))


@dataclass(frozen=True)
class Lubricant(_Section, section="lubricant"):
    """Isoviscous lubricant (water at 20 °C by default).

    Parameters
    ----------
    viscosity : float
        Dynamic viscosity η [Pa·s].
    density : float
        Density ρ [kg/m³] (cancels in the Reynolds equation; kept for reporting).
    """

    viscosity: float = _field(1.0e-3, "Pa·s", (0.0, 10.0), lo_open=True, shown="Pa*s")
    density: float = _field(1000.0, "kg/m³", (0.0, 1e5), lo_open=True, shown="kg/m^3")


@dataclass(frozen=True)
class Grid(_Section, section="grid"):
    """Finite-difference grid of the film (docs/model.md §4).

    Parameters
    ----------
    n_theta : int
        Circumferential nodes (periodic) [-]. Paper: 160.
    n_axial : int
        Axial nodes including both ends (where p = 0) [-]. Paper: 41. With an odd count the
        solver uses the mid-plane symmetry of the aligned bearing and solves one half exactly.
    theta_start : float
        Angle of the first circumferential node from the load line [rad] (for invariance tests).
    symmetry : bool
        Solve one half about the mid-plane when n_axial is odd (exact for the aligned journal and
        straight grooves of this model; about 3× faster). False solves the full width.
    """

    n_theta: int = _field(160, "-", (16, 4096))
    n_axial: int = _field(41, "-", (5, 1025))
    theta_start: float = _field(0.0, "rad", (-2 * math.pi, 2 * math.pi))
    symmetry: bool = _field(True, "")


@dataclass(frozen=True)
class FilmModel(_Section, section="film"):
    """Average-Reynolds options (docs/model.md §4).

    Parameters
    ----------
    gap_floor : float
        **[A]** Smallest gap, in units of σ, used in the Poiseuille term h³ (where the film is
        thinner or the surfaces interfere the asperities carry the load and the film conducts
        through the roughness valleys). 0.5: the lower end of Patir & Cheng's fits.
    smooth_gap_floor : float
        **[A]** The same floor for smooth surfaces, as a fraction of C (never reached unless the
        load is extreme).
    """

    gap_floor: float = _field(0.5, "-", (0.0, 10.0), lo_open=True, shown="sigma")
    smooth_gap_floor: float = _field(1e-3, "-", (0.0, 0.5), lo_open=True, shown="C")


@dataclass(frozen=True)
class ContactModel(_Section, section="contact"):
    """Kogut–Etsion regime bounds (docs/model.md §6).

    Parameters
    ----------
    ep1_bound : float
        ω/ω_c where elastic-plastic range 1 ends (KE 2003: 6).
    plastic_bound : float
        **[A]** ω/ω_c where full plasticity starts. KE 2003: 110 (the paper's Eq. 16 prints 10).
    """

    ep1_bound: float = _field(6.0, "-", (1.0, 1e4), lo_open=True)
    plastic_bound: float = _field(110.0, "-")  # above ep1_bound: checked in __post_init__

    def __post_init__(self) -> None:
        super().__post_init__()
        check_finite("contact.plastic_bound", self.plastic_bound, self.ep1_bound, 1e6, lo_open=True)


@dataclass(frozen=True)
class Regime(_Section, section="regime"):
    """**[A]** Lubrication-regime thresholds on the contact load fraction (docs/model.md §1)."""

    hydrodynamic: float = _field(1e-3, "-", (0.0, 1.0), lo_open=True, hi_open=True)  # boundary lies above
    boundary: float = _field(0.9, "-")  # above hydrodynamic: checked in __post_init__

    def __post_init__(self) -> None:
        super().__post_init__()
        check_finite("regime.boundary", self.boundary, self.hydrodynamic, 1.0, lo_open=True)

    def classify(self, contact_fraction: float) -> str:
        """Return ``"hydrodynamic"``, ``"mixed"`` or ``"boundary"``."""
        if contact_fraction < self.hydrodynamic:
            return "hydrodynamic"
        if contact_fraction > self.boundary:
            return "boundary"
        return "mixed"


@dataclass(frozen=True)
class Tolerances(_Section, section="tolerances"):
    """Convergence tolerances (docs/model.md §1: Reynolds 1e-6, forces 1e-4 relative)."""

    reynolds: float = _field(1e-6, "-", (0.0, 1e-2), lo_open=True)
    force: float = _field(1e-4, "-", (0.0, 1e-1), lo_open=True)
    max_reynolds_iterations: int = _field(60, "-", (1, 10000))
    max_equilibrium_iterations: int = _field(60, "-", (1, 10000))


@dataclass(frozen=True)
class Dynamics(_Section, section="dynamics"):
    """3-DOF journal/bush model parameters (docs/model.md §7, Table 1).

    Parameters
    ----------
    journal_mass : float
        m_j [kg].
    bush_mass : float
        m_b [kg].
    support_stiffness : float
        k_s [N/m].
    damping_ratio : float
        δ of the bush support, c_s = 2 δ sqrt(k_s m_b) **[A]**.
    friction : float
        **[A]** Boundary friction coefficient μ_c (paper §3.5 uses 0.2).
    bush_coupling : str
        **[A]** The bush row of K (the paper prints two): ``"eq31"`` (−k_c cos φ, 0,
        k_s − k_c cos φ), ``"eq30"`` (−μ_c k_c cos φ, 0, k_s − μ_c k_c cos φ), or ``"passive"``
        (default: the normal contact as a spring between journal and bush, k_c u uᵀ with
        u = (cos φ, sin φ, cos φ): symmetric and positive semi-definite, only the friction
        terms non-symmetric; derivation in docs/model.md §7). Why passive: with Eq. 31's row
        the bush diverges without any friction once k_c cos φ > k_s (7–8 kN on Table 1), which
        the paper's Fig. 9 contradicts; ``"eq31"`` reproduces Eq. 39–40 most closely.
    """

    journal_mass: float = _field(50.0, "kg", (0.0, 1e7), lo_open=True)
    bush_mass: float = _field(100.0, "kg", (0.0, 1e7), lo_open=True)
    support_stiffness: float = _field(5.18e9, "N/m", (0.0, 1e14), lo_open=True)
    damping_ratio: float = _field(0.01, "-", (0.0, 10.0))
    friction: float = _field(0.2, "-", FRICTION_RANGE)
    bush_coupling: str = _field("passive", "")

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.bush_coupling not in BUSH_COUPLINGS:
            raise InputError("dynamics.bush_coupling", self.bush_coupling,
                             " or ".join(repr(m) for m in BUSH_COUPLINGS))


@dataclass(frozen=True)
class Bearing:
    """A complete bearing configuration (all SI)."""

    geometry: Geometry = field(default_factory=Geometry)
    grooves: Grooves = field(default_factory=Grooves)
    surface: Surface = field(default_factory=Surface)
    bush: Bush = field(default_factory=Bush)
    journal: Journal = field(default_factory=Journal)
    lubricant: Lubricant = field(default_factory=Lubricant)
    grid: Grid = field(default_factory=Grid)
    film: FilmModel = field(default_factory=FilmModel)
    contact: ContactModel = field(default_factory=ContactModel)
    regime: Regime = field(default_factory=Regime)
    tolerances: Tolerances = field(default_factory=Tolerances)
    dynamics: Dynamics = field(default_factory=Dynamics)

    def __post_init__(self) -> None:
        # The one check across sections: a roughness as large as the clearance leaves no film
        # for the model to describe (the flow factors' fits end at h/σ = 0.5, and the
        # asperities would fill the bore); σ = 0.5 mm in a 0.1 mm clearance gave h_min 580 µm.
        C, sigma = self.geometry.clearance, self.surface.roughness
        if sigma >= C:
            raise InputError("surface.roughness", sigma, f"< geometry.clearance = {C:g} m")

    def with_(self, **sections: object) -> Bearing:
        """Return a copy with whole sections replaced (``bearing.with_(grid=Grid(80, 21))``)."""
        return replace(self, **sections)

    @property
    def composite_modulus(self) -> float:
        """E_c from 1/E_c = (1 − ν_B²)/E_B + (1 − ν_j²)/E_j [Pa] (docs/model.md §6)."""
        b, j = self.bush, self.journal
        return 1.0 / ((1 - b.poisson**2) / b.modulus + (1 - j.poisson**2) / j.modulus)


@dataclass(frozen=True)
class OperatingPoint:
    """Load and speed of one steady operating point.

    Parameters
    ----------
    load : float
        External radial load W on the journal [N], acting along +ξ.
    speed : float
        Journal angular speed ω_j [rad/s], positive in the +θ sense (from ξ towards κ).
    """

    load: float
    speed: float

    def __post_init__(self) -> None:
        check_finite("load", self.load, *LOAD_RANGE_N, lo_open=True, unit="N")
        check_finite("speed", self.speed, *SPEED_RANGE_RAD_S, unit="rad/s")

    @classmethod
    def from_rpm(cls, load: float, rpm: float) -> OperatingPoint:
        """Build from a speed in revolutions per minute."""
        rpm_f = check_finite("speed", rpm, *SPEED_CHECK_RPM, unit="r/min")
        return cls(load=load, speed=rpm_f * RAD_S_PER_RPM)

    @property
    def rpm(self) -> float:
        """Speed in revolutions per minute."""
        return self.speed / RAD_S_PER_RPM
