"""The bearing as an FMI 2.0 co-simulation FMU: operating table, NumPy run time, builder.

``runtime`` is copied into each FMU and must import only NumPy; ``builder`` (this side) makes the
table with the solver and packs the FMU with pythonfmu.
"""
