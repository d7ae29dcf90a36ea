"""Numerical core of wlbfmu: mixed-lubrication film, contact, coefficients (pure numerics).

Knows nothing of FMI, CAN, files or the command line. Coordinates and sign conventions are
fixed in :mod:`solver.geometry`; all quantities are SI.

==================  =========================================================================
module              owns
==================  =========================================================================
``constants``       limits, defaults and unit factors: each number in one place
``params``          the inputs: frozen dataclasses (``Bearing`` and its parts, ``OperatingPoint``)
``errors``          the exception tree (``BearingError`` and below), picklable
``geometry``        grid, grooves, rigid film thickness, sign conventions
``flow_factors``    Patir–Cheng pressure and shear flow factors
``contact``         Kogut–Etsion asperities on a Gaussian surface; the contact table
``deformation``     the bonded-layer influence operator of the bush (the paper's IFM)
``reynolds``        the film equation at one journal position: ``FilmProblem``
``film_state``      the solved film: forces, linearisation, k_c (``FilmState``)
``film_ifm``        the film solve with the influence bush (Newton–Krylov)
``linesearch``      the film Newton's line search, shared by both film solves
``sparse_lu``       the Reynolds Jacobian's sparse LU, its fill-reducing order once per grid
``start``           the equilibrium search's starts: short-bearing and dry-contact positions
``equilibrium``     the journal position where film and contact carry the load
``coefficients``    film stiffness and damping (Eq. 5–9)
``stability``       the 3-DOF model and its eigenvalues (Eq. 31–37)
``excitation``      the asperity excitation q(t) (Table 2)
``response``        the forced response of the 3-DOF model
``point``           one operating point: equilibrium, coefficients, k_c
``sweep``           sweeps over operating points and parameters
``results``         result records: frozen dataclasses
``_*_jit``          numba kernels, each with a NumPy twin in its public module (the Reynolds
                    assembly's in ``_film_numpy``, re-exported by ``reynolds``)
==================  =========================================================================
"""



def lazy_exports(package: str, table: dict[str, str], namespace: dict):
    """PEP 562 ``__getattr__`` and ``__dir__`` of a package whose names load on first use.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    table : dict
        Exported name → submodule (relative to ``package``) that defines it.
    namespace : dict
        The package's ``globals()``: a loaded name is stored there, so it loads once.

    Returns
    -------
    (callable, callable)
        The module-level ``__getattr__`` and ``__dir__`` (``wlbfmu`` uses them too).
    """

    def load(name: str):
        module = table.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        import importlib

        value = getattr(importlib.import_module(f".{module}", package), name)
        namespace[name] = value
        return value

    def names() -> list[str]:
        return sorted([*namespace, *table])

    return load, names


# Names load on first use: ``import solver.errors`` (the error tree, used by the CAN command line)
# must not pay for scipy, numba and the film kernels.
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
__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())

__all__ = [
    "AsperityModel", "Bearing", "BearingError", "Bush", "Coefficients", "ContactModel",
    "ConvergenceError", "Dynamics", "Equilibrium", "EquilibriumConvergenceError", "FilmModel",
    "FilmProblem", "FilmSolution", "Geometry", "Grid", "Grooves", "InputError", "Journal",
    "Lubricant", "OperatingPoint", "PointResult", "Regime", "ReynoldsConvergenceError", "Surface",
    "Tolerances", "asperity_load", "asperity_stiffness", "build_contact_table",
    "film_coefficients", "solve_equilibrium", "solve_film", "solve_point",
]
