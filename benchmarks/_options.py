"""Option types of the benchmarks' command lines: argparse reports a bad value as a usage error
(exit 2), not a traceback. No side effects on import (unlike :mod:`benchmarks._harness`)."""

from __future__ import annotations

from pathlib import Path


def positive_int(text: str) -> int:
    """An integer ≥ 1 (--repeat 0 failed in statistics.median, --loads 0 in max())."""
    import argparse

    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected an integer ≥ 1, got {text!r}")
    return n


def positive_float(text: str) -> float:
    """A finite number > 0 (the solver's own check)."""
    import argparse
    import math

    from solver.errors import InputError, check_finite

    try:
        return check_finite("value", text, 0.0, math.inf, lo_open=True)
    except InputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def existing_file(text: str) -> Path:
    """A path to a file that exists."""
    import argparse

    path = Path(text)
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"no such file: {text!r}")
    return path
