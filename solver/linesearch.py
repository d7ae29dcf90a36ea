"""The film Newton's line search on the complementarity merit, shared by both film solves.

:meth:`solver.reynolds.FilmProblem.solve` (Winkler or rigid bush) and
:func:`solver.film_ifm.solve_ifm` (influence bush) step along the semismooth Newton direction of
the Swift–Stieber complementarity problem (docs/model.md §4). Their iterates are judged by one
merit (the norm of the complementarity residual, plus the deformation residual for the influence
bush) and by one rule, kept here:

- non-monotone while the ruptured sets keep changing: the active-set steps of a (near-)linear
  problem may raise the merit on the way to the right ruptured set, so only a step that raises it
  more than ``MERIT_GROWTH`` times is halved, down to ``MIN_STEP``;
- monotone once a ruptured set comes back (the active-set iteration cycles: a degenerate
  cavitation boundary, p ≈ 0 and R ≈ 0 at once, under a deforming, non-M-matrix operator): a
  step must then lower the merit by the Armijo fraction ``ARMIJO`` × step.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["ARMIJO", "MERIT_GROWTH", "MIN_STEP", "MeritLineSearch"]

MIN_STEP = 1.0 / 64.0
MERIT_GROWTH = 10.0
ARMIJO = 1e-4


class MeritLineSearch:
    """State of the line search of one film solve.

    Attributes
    ----------
    step : float
        Fraction of the current Newton direction taken (1 for a new direction, halved on
        each backtrack).
    monotone : bool
        Whether a ruptured set has come back (the Armijo rule is then in force).
    """

    def __init__(self) -> None:
        self.step = 1.0
        self.monotone = False
        self._merit_prev = math.inf
        self._has_prev = False
        self._seen: set[bytes] = set()

    def backtrack(self, merit: float) -> bool:
        """Whether the iterate of merit ``merit`` is rejected; if so, ``step`` is halved."""
        if self.monotone:
            bound = (1.0 - ARMIJO * self.step) * self._merit_prev
        else:
            bound = MERIT_GROWTH * self._merit_prev
        if self._has_prev and merit > bound and self.step > MIN_STEP:
            self.step *= 0.5
            return True
        return False

    def new_direction(self, ruptured: np.ndarray) -> None:
        """Record the ruptured set at which a new Newton direction is formed."""
        key = np.packbits(ruptured).tobytes()
        self.monotone = self.monotone or key in self._seen
        self._seen.add(key)

    def accept(self, merit: float, step: float) -> None:
        """The iterate of merit ``merit`` is kept; the new direction is taken with ``step``."""
        self._merit_prev = merit
        self._has_prev = True
        self.step = step
