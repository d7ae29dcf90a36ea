"""Numerical core of wlbfmu: mixed-lubrication film, contact, coefficients (pure numerics).

Knows nothing of FMI, CAN, files or the command line. Coordinates and sign conventions are
fixed in :mod:`solver.geometry`; all quantities are SI.
"""

# Names load on first use (PEP 562): ``import solver.errors`` (the error tree, used by the CAN
# command line) must not pay for scipy, numba and the film kernels.
_LAZY = {
    "film_coefficients": "coefficients",
    **dict.fromkeys(("AsperityModel", "asperity_load", "asperity_stiffness", "build_contact_table"),
                    "contact"),
    "solve_equilibrium": "equilibrium",
    **dict.fromkeys(("BearingError", "ConvergenceError", "EquilibriumConvergenceError", "InputError",
                     "ReynoldsConvergenceError"), "errors"),
    **dict.fromkeys(("Bearing", "Bush", "ContactModel", "Dynamics", "FilmModel", "Geometry", "Grid",
                     "Grooves", "Journal", "Lubricant", "OperatingPoint", "Regime", "Surface", "Tolerances"),
                    "params"),
    "solve_point": "point",
    **dict.fromkeys(("Coefficients", "Equilibrium", "FilmSolution", "PointResult"), "results"),
    **dict.fromkeys(("FilmProblem", "solve_film"), "reynolds"),
}


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'solver' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY])


__all__ = [
    "AsperityModel", "Bearing", "BearingError", "Bush", "Coefficients", "ContactModel",
    "ConvergenceError", "Dynamics", "Equilibrium", "EquilibriumConvergenceError", "FilmModel",
    "FilmProblem", "FilmSolution", "Geometry", "Grid", "Grooves", "InputError", "Journal",
    "Lubricant", "OperatingPoint", "PointResult", "Regime", "ReynoldsConvergenceError", "Surface",
    "Tolerances", "asperity_load", "asperity_stiffness", "build_contact_table",
    "film_coefficients", "solve_equilibrium", "solve_film", "solve_point",
]
