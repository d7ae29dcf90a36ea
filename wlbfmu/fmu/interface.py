"""The bearing FMU's variables: one declarative table.

Every place that names an FMU variable derives from :data:`VARIABLES`: the pythonfmu slave
(registration, checked ranges, which variables may be set when), the builder (units, display
units, ``min``/``max``, ``initial``, ``<ModelStructure>`` dependencies, OSP-IS variable groups) and,
through the model description, the README table (:mod:`wlbfmu.fmu.variables`). Adding an output is
one row here plus its value in :meth:`wlbfmu.fmu.runtime.BearingRuntime.point_outputs` or the state.

Standard library only: this file is copied into every FMU (as ``<module>_interface.py``) and
imported by the slave in the importing process.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["DYNAMICS", "VARIABLES", "Variable", "by_name", "checked", "outputs"]

#: Parameters whose start is the build configuration's (``meta["dynamics"]`` of the table).
DYNAMICS = ("mu_c", "m_j", "m_b", "k_s", "delta")


@dataclass(frozen=True)
class Variable:
    """One FMU variable.

    Attributes
    ----------
    name, causality, variability, type : str
        FMI 2.0 names: causality ``input`` / ``parameter`` / ``output``; variability
        ``continuous`` / ``discrete`` / ``tunable`` / ``fixed``; type ``Real`` / ``Integer`` /
        ``Boolean``.
    unit : str or None
        FMI unit (defined in the builder's ``UNITS``); None: dimensionless.
    description : str
    start : float, int, bool or None
        Start of an input or parameter (None for outputs: calculated). The dynamics parameters
        (``mu_c``, ``m_j``, ``m_b``, ``k_s``, ``delta``) start at the build configuration's values
        (``meta["dynamics"]`` of the table); the defaults here are the paper's (Table 3).
    low, high : float or None
        Valid range (``min``/``max`` in the model description; a step with a value outside is
        refused).
    osp : (str, str) or None
        OSP-IS variable group: (group type, group name).
    depends : tuple of str
        Outputs: the inputs that reach it without a step (direct feedthrough); () none.
    display : str or None
        FMI display unit.
    """

    name: str
    causality: str
    variability: str
    type: str
    unit: str | None
    description: str
    start: float | int | bool | None = None
    low: float | None = None
    high: float | None = None
    osp: tuple[str, str] | None = None
    depends: tuple[str, ...] = ()
    display: str | None = None


_WN = ("W", "n")


def _out(name, unit, description, depends=_WN, osp=None, display=None, kind="Real"):
    variability = "continuous" if kind == "Real" else "discrete"
    return Variable(name, "output", variability, kind, unit, description, osp=osp, depends=depends,
                    display=display)


def _par(name, unit, description, low, high, variability="fixed", start=None, kind="Real"):
    return Variable(name, "parameter", variability, kind, unit, description, start, low, high)


#: In value-reference order (the position is the value reference).
VARIABLES: tuple[Variable, ...] = (
    Variable("W", "input", "continuous", "Real", "N", "radial load on the bearing [N]", 2500.0, 0.0, 1e8,
             osp=("Force", "bearing_load")),
    Variable("n", "input", "continuous", "Real", "rpm", "shaft speed [rpm]", 400.0, 0.0, 1e6,
             osp=("AngularVelocity", "shaft_speed")),
    _par("mu_c", None, "boundary friction coefficient mu_c [-] (enters only K of Eq. 31)", 0.0, 2.0,
         "tunable", 0.2),
    _par("m_j", "kg", "journal mass [kg]", 1e-9, 1e9, start=50.0),
    _par("m_b", "kg", "bush mass [kg]", 1e-9, 1e9, start=100.0),
    _par("k_s", "N/m", "bush support stiffness [N/m]", 1e-9, 1e15, start=5.18e9),
    _par("delta", None, "bush support damping ratio [-] (c_s = 2 delta sqrt(k_s m_b))", 0.0, 10.0,
         start=0.01),
    _par("excitation_scale", None, "factor on the asperity excitation q(t) [-]", 0.0, 1e6, "tunable", 1.0),
    # At most 100 s: a record of 1e4 s took 5.8 GB before the first step (its 1e8 samples and
    # their FFT) and 13 GB more for a long step; 100 s resolves q(t) to 0.01 Hz.
    _par("excitation_period", "s", "length of the periodic q(t) record [s], a whole number of its 0.1 ms "
         "samples", 1e-3, 100.0, start=2.0),
    _par("saturation_limit", "m",
         "bound on |xi|, |kappa|, |zeta| of the linear model [m] (0: radial clearance)", 0.0, 1.0, start=0.0),
    _par("update_tolerance", None, "relative change of W or n that triggers a new operating point [-] "
         "(0: any change; noise below it is held)", 0.0, 0.1, "tunable", 0.0),
    _par("seed", None, "seed of the excitation phases (same seed, same q(t))", 0, 2**31 - 1, start=0,
         kind="Integer"),
    _par("excitation_on", None, "drive the vibration with the asperity excitation q(t)", None, None,
         "tunable", True, "Boolean"),
    _out("xi", "m", "journal displacement along the load (down) about the equilibrium [m]", (),
         ("LinearDisplacement", "journal_displacement")),
    _out("kappa", "m", "journal horizontal displacement about the equilibrium [m]", (),
         ("LinearDisplacement", "journal_displacement")),
    _out("zeta", "m", "bush vertical displacement (up) about the equilibrium [m]", ()),
    _out("v_xi", "m/s", "journal velocity along the load [m/s]", (), ("LinearVelocity", "journal_velocity")),
    _out("v_kappa", "m/s", "journal horizontal velocity [m/s]", (), ("LinearVelocity", "journal_velocity")),
    _out("v_zeta", "m/s", "bush vertical velocity [m/s]", ()),
    _out("a_xi", "m/s2", "journal acceleration along the load [m/s2]", _WN,
         ("LinearAcceleration", "journal_acceleration")),
    _out("a_kappa", "m/s2", "journal horizontal acceleration [m/s2]", _WN,
         ("LinearAcceleration", "journal_acceleration")),
    _out("a_zeta", "m/s2", "bush vertical acceleration [m/s2]"),
    _out("q", "m", "asperity excitation q(t) [m]", ()),
    _out("lambda_max", "1/s",
         "largest real part of the eigenvalues [1/s]; > 0: friction-induced vibration risk",
         osp=("Generic", "stability")),
    _out("frequency", "Hz", "frequency of the least-stable mode [Hz]", osp=("Generic", "stability")),
    _out("eccentricity", None, "eccentricity ratio epsilon [-]"),
    _out("attitude", "rad", "attitude angle phi [rad]", display="deg"),
    _out("h_min", "m", "minimum film thickness [m]", display="um"),
    _out("contact_load", "N", "asperity contact load [N]"),
    _out("k_c", "N/m", "asperity contact stiffness [N/m]"),
    _out("friction_force", "N", "friction force on the journal: film shear + mu_c x contact load [N]",
         osp=("Force", "friction_force")),
    _out("friction_torque", "N.m", "friction torque on the shaft, friction force x radius [N.m]",
         osp=("Torque", "friction_torque")),
    _out("stable", None, "lambda_max <= 0", osp=("Generic", "stability"), kind="Boolean"),
    _out("regime", None, "0 hydrodynamic, 1 mixed, 2 boundary", kind="Integer"),
    _out("out_of_range", None,
         "W or n outside the table: evaluated at the nearest edge (warning logged once per excursion)",
         kind="Boolean"),
    _out("saturated", None,
         "the linear motion reached saturation_limit and was scaled back (not physical; warning logged)", (),
         kind="Boolean"),
)


def by_name() -> dict[str, Variable]:
    """{name: Variable}."""
    return {v.name: v for v in VARIABLES}


def outputs(kind: str | None = None) -> tuple[str, ...]:
    """Names of the outputs (of one type when ``kind`` is given), in value-reference order."""
    return tuple(v.name for v in VARIABLES if v.causality == "output" and kind in (None, v.type))


def checked_integers() -> tuple[tuple[str, int, int], ...]:
    """(name, low, high) of the Integer inputs and parameters with a range."""
    return tuple((v.name, int(v.low), int(v.high)) for v in VARIABLES
                 if v.type == "Integer" and v.causality in ("input", "parameter") and v.low is not None)


def checked() -> tuple[tuple[str, float, float], ...]:
    """(name, low, high) of the Real inputs and parameters with a range, inputs first."""
    return tuple((v.name, v.low, v.high) for v in VARIABLES
                 if v.type == "Real" and v.causality in ("input", "parameter") and v.low is not None)
