"""The bearing as an FMI 2.0 co-simulation FMU: operating table, NumPy run time, builder.

Copied into each FMU, importing only NumPy: ``runtime`` (the stepping bearing), ``numerics``
(PCHIP, expm, FOH discretisation, the excitation), ``operating`` (the table at run time),
``model`` (Eq. 31 and an analysed point), ``interface`` (the variable table) and ``states``
(what an FMU state holds, checked before it is restored). This side only:
``table`` builds the operating table with the solver, ``builder`` packs the FMU with pythonfmu;
``variables`` and ``runner`` read and step built FMUs.
"""
