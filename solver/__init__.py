"""Numerical core of wlbfmu: mixed-lubrication film, contact, coefficients (pure numerics).

Knows nothing of FMI, CAN, files or the command line. Coordinates and sign conventions are
fixed in :mod:`solver.geometry`; all quantities are SI.
"""

from .coefficients import film_coefficients
from .contact import AsperityModel, asperity_load, asperity_stiffness, build_contact_table
from .equilibrium import solve_equilibrium
from .errors import (
    BearingError,
    ConvergenceError,
    EquilibriumConvergenceError,
    InputError,
    ReynoldsConvergenceError,
)
from .params import (
    Bearing,
    Bush,
    ContactModel,
    Dynamics,
    FilmModel,
    Geometry,
    Grid,
    Grooves,
    Journal,
    Lubricant,
    OperatingPoint,
    Regime,
    Surface,
    Tolerances,
)
from .point import solve_point
from .results import Coefficients, Equilibrium, FilmSolution, PointResult
from .reynolds import FilmProblem, solve_film

__all__ = [
    "AsperityModel", "Bearing", "BearingError", "Bush", "Coefficients", "ContactModel",
    "ConvergenceError", "Dynamics", "Equilibrium", "EquilibriumConvergenceError", "FilmModel",
    "FilmProblem", "FilmSolution", "Geometry", "Grid", "Grooves", "InputError", "Journal",
    "Lubricant", "OperatingPoint", "PointResult", "Regime", "ReynoldsConvergenceError", "Surface",
    "Tolerances", "asperity_load", "asperity_stiffness", "build_contact_table",
    "film_coefficients", "solve_equilibrium", "solve_film", "solve_point",
]
